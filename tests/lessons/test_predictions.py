"""Predictions: the question until a letter is given, the letter recorded, the reveal right or
wrong with its reason; the right letter never printed before the reveal; bad letters refused."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from qwidget import lessons
from qwidget.lessons import predictions

NOTEBOOKS = Path(__file__).parents[2] / "notebooks"


@pytest.fixture(autouse=True)
def fresh_session():
    predictions._forget()
    yield
    predictions._forget()
    for name in [n for n, p in lessons.PREDICTIONS.items() if not p.builtin]:
        del predictions._REGISTRY[name]


@pytest.fixture
def coin():
    return lessons.prediction(
        "coin", "Heads or tails?", {"a": "heads", "b": "tails"}, "b", "The coin is bent."
    )


def test_the_placeholder_shows_the_question_and_records_nothing(coin, capsys):
    lessons.predict("coin")
    out = capsys.readouterr().out
    assert "Heads or tails?" in out and "(a) heads" in out and "(b) tails" in out
    assert "The coin is bent" not in out
    lessons.reveal("coin")
    assert capsys.readouterr().out.startswith("🔒")


def test_a_right_prediction_is_said_right_with_its_reason(coin, capsys):
    lessons.predict("coin", "B")  # letters are read without regard to case
    assert "Recorded: (b) tails" in capsys.readouterr().out
    lessons.reveal("coin")
    assert capsys.readouterr().out.strip() == "✅ You predicted (b) tails: right. The coin is bent."


def test_a_wrong_prediction_names_the_right_choice(coin, capsys):
    lessons.predict("coin", "a")
    lessons.reveal("coin")
    out = capsys.readouterr().out
    assert "❌ You predicted (a) heads; it was (b) tails. The coin is bent." in out


def test_the_prediction_can_change_until_the_reveal_and_not_after(coin, capsys):
    lessons.predict("coin", "b")
    lessons.predict("coin", "a")
    lessons.reveal("coin")
    assert "❌ You predicted (a)" in capsys.readouterr().out
    lessons.predict("coin", "b")  # too late: the first committed letter counts
    assert "Already revealed" in capsys.readouterr().out
    lessons.reveal("coin")
    assert "❌ You predicted (a)" in capsys.readouterr().out


def test_bad_letters_and_names_are_refused_and_change_nothing(coin, capsys):
    lessons.predict("coin", "b")
    with pytest.raises(ValueError, match=r"choose one of \['a', 'b'\] for 'coin', got 'z'"):
        lessons.predict("coin", "z")
    lessons.reveal("coin")
    assert "✅" in capsys.readouterr().out
    with pytest.raises(ValueError, match="unknown prediction 'nope'.*walk-td-or-mc"):
        lessons.predict("nope", "a")


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"choices": {"a": "only one"}}, "at least two distinct"),
        ({"right": "c"}, r"right must be one of the choices' letters \['a', 'b'\]"),
        ({"question": " "}, "question must be a non-empty string"),
        ({"choices": 5}, "choices must be"),
    ],
)
def test_malformed_questions_are_refused(kwargs, message):
    fields = {"question": "Q?", "choices": {"a": "x", "b": "y"}, "right": "a", "why": "So."}
    with pytest.raises(ValueError, match=message):
        lessons.prediction("teacher", **(fields | kwargs))
    assert "teacher" not in lessons.PREDICTIONS


def test_the_packages_own_questions_cannot_be_replaced():
    with pytest.raises(ValueError, match="one of qwidget's own predictions"):
        lessons.prediction("walk-td-or-mc", "Q?", {"a": "x", "b": "y"}, "a", "So.")


def stored_text(path: Path) -> str:
    cells = json.loads(path.read_text(encoding="utf-8"))["cells"]
    pieces = []
    for cell in cells:
        pieces.append("".join(cell["source"]))
        for output in cell.get("outputs", []):
            pieces.append("".join(output.get("text", "")))
            pieces.append("".join(output.get("data", {}).get("text/plain", "")))
    return "\n".join(pieces)


def test_every_package_question_is_asked_and_revealed_in_a_lesson_that_keeps_its_answer():
    texts = {path.name: stored_text(path) for path in NOTEBOOKS.glob("[0-9][0-9]_*.ipynb")}
    for name, record in lessons.PREDICTIONS.items():
        asking = [n for n, text in texts.items() if f'lessons.predict("{name}"' in text]
        assert len(asking) == 1, name
        text = texts[asking[0]]
        assert f'lessons.reveal("{name}")' in text
        # Stored outputs show the question, never the verdict or its reason.
        assert record.question in text
        assert record.why not in text and "You predicted" not in text
        assert not re.search(r"Recorded: \(", text)
