"""CS188's discount-grid design questions: several different right answers pass each one, and
wrong ones fail with the reason a student can act on."""

from __future__ import annotations

import pytest

from qwidget.lessons import grade

RIGHT = {
    "discount-close-risky": [(0, 0.1, 0), (-1, 0.3, 0), (0.5, 0.1, 0)],
    "discount-close-safe": [(0, 0.3, 0.2), (-0.5, 0.1, 0.1), (-0.5, 0.5, 0.4)],
    "discount-distant-risky": [(0, 0.9, 0), (-0.5, 0.7, 0.1), (0, 0.5, 0)],
    "discount-distant-safe": [(0, 0.9, 0.2), (0, 0.5, 0.4), (0, 0.7, 0.2)],
    "discount-no-exit": [(1, 0.99, 0), (2, 0.9, 0), (0.5, 0.99, 0)],
}


def answer(step, gamma, slip):
    return {"step": step, "gamma": gamma, "slip": slip}


@pytest.mark.parametrize(
    "name, numbers", [(name, n) for name, answers in RIGHT.items() for n in answers]
)
def test_right_answers_pass(name, numbers):
    result = grade.design(name, answer(*numbers))
    assert result.passed, result.message
    assert result.message.startswith("right: (0, 3) → ")


@pytest.mark.parametrize(
    "name, numbers, reason",
    [
        # The preset's own rules take the distant exit, away from the cliff.
        ("discount-close-risky", (0, 0.9, 0.2), "it ends at (4, 2), not at (2, 2)"),
        ("discount-close-safe", (0, 0.1, 0), "it passes beside the cliff"),
        ("discount-distant-risky", (0, 0.9, 0.2), "it keeps away from the cliff"),
        ("discount-distant-safe", (0, 0.9, 0), "it passes beside the cliff"),
        ("discount-distant-safe", (0, 0.1, 0.1), "not at (4, 2)"),
        # Living pays, but a slip can still carry a walk into an exit.
        ("discount-no-exit", (1, 0.9, 0.2), "can still end at"),
        ("discount-no-exit", (-1, 0.9, 0), "can still end at"),
        ("discount-no-exit", (1, 1.0, 0), "never settle"),
        ("discount-distant-risky", (1, 0.99, 0), "several routes are equally good"),
    ],
)
def test_wrong_answers_fail_with_the_reason(name, numbers, reason):
    result = grade.design(name, answer(*numbers))
    assert not result.passed
    assert reason in result.message


def test_unanswered_and_malformed_answers_say_what_to_write():
    unanswered = grade.design("discount-close-safe", answer(..., ..., ...))
    assert not unanswered.passed and unanswered.message == "not answered yet."
    assert (
        "slip must be between 0 and 0.9"
        in grade.design("discount-close-safe", answer(0, 0.5, 2)).message
    )
    assert (
        'exactly the keys "step", "gamma", "slip"'
        in grade.design("discount-close-safe", {"gamma": 0.5}).message
    )


def test_with_points_a_wrong_answer_raises_for_nbgrader_and_a_right_one_scores():
    with pytest.raises(AssertionError, match="passes beside the cliff"):
        grade.design("discount-close-safe", answer(0, 0.1, 0), points=2)
    assert grade.design("discount-close-safe", answer(0, 0.3, 0.2), points=2) == 2


def test_unknown_questions_list_every_question():
    with pytest.raises(ValueError, match="cliff-hug, cliff-long-way, discount-close-risky"):
        grade.design("discount-far", answer(0, 0.9, 0))
