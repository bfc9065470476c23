"""The answer checks: right answers pass, wrong ones get a hint and never the answer."""

import pytest

from qwidget import lessons
from qwidget.lessons import answers


@pytest.mark.parametrize("name", sorted(lessons.EXERCISES))
def test_every_solution_is_accepted(name, capsys):
    expected = lessons.solution(name)
    answer = expected[0] if isinstance(expected, tuple) else expected
    assert lessons.is_right(name, answer)
    lessons.check(name, answer)
    assert capsys.readouterr().out.startswith("✅ Right!")


@pytest.mark.parametrize("name", sorted(lessons.EXERCISES))
def test_a_wrong_answer_gets_the_hint_not_the_solution(name, capsys):
    exercise = lessons.EXERCISES[name]
    lessons.check(name, "surely not this")
    out = capsys.readouterr().out
    assert out.startswith("❌ Not yet")
    assert exercise.hint in out
    assert exercise.explanation not in out or not exercise.explanation


def test_numbers_are_compared_within_the_tolerance():
    assert lessons.is_right("update-second-step", -0.19)
    assert lessons.is_right("update-second-step", "-0.19")  # typed as text
    assert lessons.is_right("update-second-step", -0.192)  # within 0.005
    assert not lessons.is_right("update-second-step", -0.1)
    assert not lessons.is_right("update-second-step", float("nan"))


def test_words_ignore_case_and_spaces():
    assert lessons.is_right("q-lookahead-action", "  RIGHT ")
    assert not lessons.is_right("q-lookahead-action", "left")


def test_the_unanswered_placeholder_asks_for_an_answer(capsys):
    lessons.check("td-error", ...)
    assert "Replace ... with your answer" in capsys.readouterr().out
    assert not lessons.is_right("td-error", ...)


def test_check_returns_nothing_so_a_cell_shows_only_the_verdict():
    assert lessons.check("td-error", -2.4) is None


def test_the_seeds_first_update_is_an_answer_the_engine_computes():
    # -0.1 after one update from zeros, -0.19 after the second identical one.
    assert lessons.solution("update-second-step") == pytest.approx(-0.19)


def test_an_unknown_exercise_lists_the_known_ones():
    with pytest.raises(ValueError, match="unknown exercise 'nope'.*td-error"):
        lessons.check("nope", 1)


def test_an_exercise_cannot_be_defined_twice():
    with pytest.raises(ValueError, match="defined twice"):
        answers._add("td-error", 1, "hint")
