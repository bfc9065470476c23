"""Each lesson keeps to one idea: no lesson's prose runs past 2,000 words."""

import json
from pathlib import Path

import pytest

NOTEBOOKS = sorted((Path(__file__).resolve().parents[2] / "notebooks").glob("[0-9][0-9]_*.ipynb"))
MOST_WORDS = 2000


def prose_words(path: Path) -> int:
    """The words of the lesson's markdown cells, as a word processor counts them."""
    cells = json.loads(path.read_text(encoding="utf-8"))["cells"]
    return sum(len("".join(c["source"]).split()) for c in cells if c["cell_type"] == "markdown")


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda path: path.name[:2])
def test_no_lesson_prose_exceeds_two_thousand_words(path):
    words = prose_words(path)
    assert words <= MOST_WORDS, f"{path.name} has {words:,} words of prose; split or trim it"
