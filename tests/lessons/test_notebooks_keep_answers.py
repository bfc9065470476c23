"""The lesson notebooks keep their answers: no exercise's answer in their text or stored outputs.

These read the committed notebooks (text and stored outputs, as GitHub shows them); nbval checks
separately that the outputs are what the code prints.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from qwidget import lessons
from qwidget.lessons import answers

NOTEBOOKS = sorted((Path(__file__).parents[2] / "notebooks").glob("[0-9][0-9]_*.ipynb"))

CHECK = re.compile(r"""lessons\.check\(\s*["']([^"']+)["']""")
CONFIRM = re.compile(r"""lessons\.confirm\(\s*["']([^"']+)["']""")
GATE = re.compile(r'if lessons\.confirm\("[^"]+"\)( and lessons\.confirm\("[^"]+"\))*:')

# Where an exercise's number necessarily shows, or coincides with another quantity of the same
# lesson, each allowed occurrence is named by a fragment of the text around it. Any other
# occurrence fails.
ALLOWED = {
    # The preset FrozenLake8x8, named in the tour.
    ("00", "welcome-shortest-path"): ["4×4 and 8×8"],
    # The exercise gives the student the four values to read the largest from.
    ("02", "q-lookahead-value"): ["Q((3, 1), down ) =   8.6"],
    # The exercise states the floor it asks about.
    ("06", "epsilon-floor"): ["`epsilon_min = 0.04`"],
    # 0.1 is also this lesson's learning rate.
    ("07", "slip-into-pit"): ["α = 0.1", "alpha=0.1"],
}


def notebook(path: Path) -> dict:
    return json.loads(path.read_text(encoding="utf-8"))


def key(path: Path) -> str:
    return path.name[:2]


def text_outputs(cell: dict) -> str:
    """What a reader sees of a code cell's stored outputs, pictures left out."""
    parts = []
    for output in cell.get("outputs", []):
        if "text" in output:
            parts.append("".join(output["text"]))
        for kind in ("text/plain", "text/markdown", "text/html"):
            if kind in output.get("data", {}):
                parts.append("".join(output["data"][kind]))
    return "".join(parts)


def shown_text(path: Path) -> str:
    """All markdown and all text outputs of a notebook, one piece per cell."""
    pieces = []
    for cell in notebook(path)["cells"]:
        source = "".join(cell["source"])
        pieces.append(source if cell["cell_type"] == "markdown" else text_outputs(cell))
    return "\n\n".join(pieces)


def exercises_in(path: Path) -> list[str]:
    return [
        name
        for cell in notebook(path)["cells"]
        if cell["cell_type"] == "code"
        for name in CHECK.findall("".join(cell["source"]))
    ]


def number_pattern(value: float) -> re.Pattern:
    """``value`` as the lessons would print it (to 3 decimals), not as part of a longer number."""
    digits = re.escape(f"{round(abs(value), 3):g}")
    sign = "[-−]" if value < 0 else "(?<![-−])"
    return re.compile(rf"(?<![\d.]){sign}{digits}(?!\.?\d)")


def test_the_notebooks_are_found():
    assert len(NOTEBOOKS) == 17


@pytest.mark.parametrize("path", NOTEBOOKS, ids=key)
def test_no_answer_is_hidden_in_a_details_block(path):
    for cell in notebook(path)["cells"]:
        assert "<details" not in "".join(cell["source"]).lower()


def test_every_package_exercise_is_asked_in_exactly_one_lesson():
    asked = [name for path in NOTEBOOKS for name in exercises_in(path)]
    builtin = sorted(name for name, ex in lessons.EXERCISES.items() if ex.builtin)
    assert sorted(asked) == builtin


@pytest.mark.parametrize("path", NOTEBOOKS, ids=key)
def test_check_cells_are_stored_unanswered_and_confirm_cells_locked(path):
    checked = set()
    for cell in notebook(path)["cells"]:
        if cell["cell_type"] != "code":
            continue
        source = "".join(cell["source"])
        for name in CHECK.findall(source):
            assert re.search(r"^answer = \.\.\.", source, re.MULTILINE), name
            assert text_outputs(cell).strip() == answers.UNANSWERED.strip(), name
            checked.add(name)
        for name in CONFIRM.findall(source):
            assert name in checked, f"{name} is confirmed before it is checked"
            assert text_outputs(cell).strip() == answers.LOCKED, name
            # The engine's working sits in the body of an `if` on the confirmation(s).
            assert GATE.match(source), name


@pytest.mark.parametrize("path", NOTEBOOKS, ids=key)
def test_no_numeric_answer_shows_in_the_text_or_the_stored_outputs(path):
    text = shown_text(path)
    for name in exercises_in(path):
        expected = answers._solution(name)
        if isinstance(expected, tuple):
            continue  # a word answer (before/after, an action) is common prose
        allowed = ALLOWED.get((key(path), name), [])
        for match in number_pattern(expected).finditer(text):
            context = text[max(0, match.start() - 30) : match.end() + 30]
            assert any(fragment in context for fragment in allowed), (
                f"the answer of {name!r} shows in lesson {key(path)}: ...{context}..."
            )


@pytest.mark.parametrize(("lesson", "name"), sorted(ALLOWED))
def test_every_allowed_occurrence_is_still_there(lesson, name):
    # An allowance whose text has gone should go too, or it could excuse a new leak.
    (path,) = [p for p in NOTEBOOKS if key(p) == lesson]
    assert name in exercises_in(path)
    text = shown_text(path)
    for fragment in ALLOWED[(lesson, name)]:
        assert fragment in text and number_pattern(answers._solution(name)).search(fragment)
