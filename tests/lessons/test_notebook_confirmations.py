"""The cells that confirm an answer with the engine's working run once the answer is right.

nbval runs every lesson with its exercises unanswered, so these cells only ever print that the
answer must be checked first. Here each lesson's code runs in-process up to its last confirming
cell, with every ``answer = ...`` replaced by the right answer, so a broken working is caught.
"""

from __future__ import annotations

import contextlib
import io
import json
import re
from pathlib import Path

import pytest

from qwidget.lessons import answers

NOTEBOOKS = Path(__file__).parents[2] / "notebooks"
WITH_CONFIRMATIONS = sorted(
    path
    for path in NOTEBOOKS.glob("[0-9][0-9]_*.ipynb")
    if "lessons.confirm(" in path.read_text(encoding="utf-8")
)


def code_cells(path: Path) -> list[str]:
    cells = json.loads(path.read_text(encoding="utf-8"))["cells"]
    return ["".join(cell["source"]) for cell in cells if cell["cell_type"] == "code"]


def answered(source: str) -> str:
    """The cell with the right answer typed in, as a student would."""
    match = re.search(r"""lessons\.check\(\s*["']([^"']+)["']""", source)
    if not match:
        return source
    expected = answers._solution(match.group(1))
    answer = expected[0] if isinstance(expected, tuple) else expected
    return re.sub(r"^answer = \.\.\.", f"answer = {answer!r}", source, flags=re.MULTILINE)


@pytest.fixture
def lesson_session(monkeypatch):
    pytest.importorskip("matplotlib").use("Agg")
    monkeypatch.chdir(NOTEBOOKS)  # where the lessons run
    answers._forget()
    yield
    answers._forget()


def test_lessons_with_confirmations_are_found():
    assert len(WITH_CONFIRMATIONS) == 14


@pytest.mark.parametrize("path", WITH_CONFIRMATIONS, ids=lambda p: p.name[:2])
def test_each_confirmation_shows_the_engines_working_once_answered(path, lesson_session):
    sources = code_cells(path)
    last = max(i for i, source in enumerate(sources) if "lessons.confirm(" in source)
    namespace: dict = {}
    for source in sources[: last + 1]:
        printed = io.StringIO()
        with contextlib.redirect_stdout(printed):
            exec(compile(answered(source), path.name, "exec"), namespace)
        if "lessons.check(" in source:
            assert printed.getvalue().startswith("✅ Right!"), source
        if "lessons.confirm(" in source:
            shown = printed.getvalue()
            assert shown.strip() and answers.LOCKED not in shown, source
