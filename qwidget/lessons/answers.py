"""Exercises with their answers kept out of the notebooks.

A lesson asks the student for a number or a word and calls ``check("exercise-name", answer)``.
The expected answer lives here, computed by the engine where it can be, so the notebook shows
the question, not the solution. Each exercise also has a hint for a wrong answer.

To add an exercise, append one ``_add(...)`` call in the section of its lesson.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

__all__ = ["EXERCISES", "Exercise", "check", "solution"]


@dataclass(frozen=True)
class Exercise:
    """One question.

    Attributes
    ----------
    name : str
        The key the notebook passes to ``check``.
    expected : callable
        Returns the right answer: a number, a string, or a tuple of accepted strings.
    hint : str
        What to look at again after a wrong answer.
    explanation : str
        Said after a right answer.
    tolerance : float
        For numbers: how far off an answer may be.
    """

    name: str
    expected: Callable[[], object]
    hint: str
    explanation: str = ""
    tolerance: float = 1e-6


EXERCISES: dict[str, Exercise] = {}


def _add(
    name: str, expected, hint: str, explanation: str = "", tolerance: float = 1e-6
) -> None:
    if name in EXERCISES:
        raise ValueError(f"exercise {name!r} is defined twice")
    value = expected if callable(expected) else (lambda: expected)
    EXERCISES[name] = Exercise(name, value, hint, explanation, tolerance)


def _exercise(name: str) -> Exercise:
    if name not in EXERCISES:
        raise ValueError(f"unknown exercise {name!r}; the exercises are: {', '.join(EXERCISES)}")
    return EXERCISES[name]


def _matches(answer, expected, tolerance: float) -> bool:
    if isinstance(expected, (int, float)) and not isinstance(expected, bool):
        try:
            number = float(answer)
        except (TypeError, ValueError):
            return False
        return math.isfinite(number) and abs(number - expected) <= tolerance
    accepted = expected if isinstance(expected, tuple) else (expected,)
    words = str(answer).strip().lower()
    return any(words == str(option).strip().lower() for option in accepted)


def check(name: str, answer) -> bool:
    """Say whether ``answer`` is right for exercise ``name``, without revealing it if not.

    Prints a short verdict (the explanation, or a hint) and returns True or False.

    Raises
    ------
    ValueError
        If there is no exercise called ``name``.
    """
    exercise = _exercise(name)
    if answer is ...:
        print("✏️  Replace ... with your answer, then run the cell again.")
        return False
    right = _matches(answer, exercise.expected(), exercise.tolerance)
    if right:
        print(f"✅ Right! {exercise.explanation}".rstrip())
    else:
        print(f"❌ Not yet ({answer!r}). Hint: {exercise.hint}")
    return right


def solution(name: str):
    """The expected answer of exercise ``name`` (for teachers and the tests)."""
    return _exercise(name).expected()


# -- Lessons 0-4 ---------------------------------------------------------------------------


# -- Lessons 5-9 ---------------------------------------------------------------------------
