"""Each lesson's closing check: one short question with the student's own numbers.

A lesson ends with three lines::

    me = lessons.variant()          # in a class: lessons.variant("your id")
    lessons.ask("check-update-rule", me)
    lessons.check("check-update-rule", ..., variant=me)

``ask`` prints the question with the numbers of the student's variant (their α, γ, ε and
rewards, and a few numbers drawn from their id for this question alone), and ``check`` grades
the answer against those numbers, with a hint and then the worked reasoning in the same
numbers. Without an id the numbers are the lesson's own, which the stored outputs show; the
answers stay out of the notebooks as for every exercise (:mod:`~qwidget.lessons.answers`). A
teacher prints a student's answers with ``python -m qwidget answers --student ID``.

Every check is registered below with :func:`_check`, in the section of its lesson: a name, the
lesson it closes, a function of the :class:`~qwidget.lessons.Variant` returning the numbers
the texts quote (``"answer"`` among them, computed by the engine where the engine can), and the
texts as ``str.format`` templates. Besides the function's numbers the templates may use the
variant's ``{alpha}``, ``{gamma}``, ``{epsilon}``, ``{step}``, ``{wall}``, ``{pit}``,
``{goal}``, ``{preset}``, ``{cliff_width}`` and ``{who}``.
"""

from __future__ import annotations

import types
import zlib

import numpy as np

from .answers import _add_varying, _solution
from .variants import Variant, variant

__all__ = ["CLOSING_CHECKS", "answer_key"]

_BY_LESSON: dict[str, str] = {}

#: The closing check of each lesson, by lesson number ("03"), read-only.
CLOSING_CHECKS = types.MappingProxyType(_BY_LESSON)


def _check(
    name: str,
    lesson: str,
    numbers,
    question: str,
    hint: str,
    worked: str,
    explanation: str = "",
    tolerance: float = 0.01,
) -> None:
    """Register lesson ``lesson``'s closing check (one per lesson)."""
    if lesson in _BY_LESSON:
        raise ValueError(f"lesson {lesson} already has a closing check, {_BY_LESSON[lesson]!r}")
    _add_varying(name, numbers, question, hint, worked, explanation, tolerance)
    _BY_LESSON[lesson] = name


def _draws(v: Variant, name: str) -> np.random.Generator:
    """A generator of this student's numbers for question ``name`` alone: the same each time,
    and independent of the other questions' draws."""
    return np.random.default_rng([v.seed, zlib.crc32(name.encode("utf-8"))])


def answer_key(student_id: str | None = None) -> str:
    """Every closing check's answer for one student, one line a lesson, for the teacher.

    Parameters
    ----------
    student_id : str, optional
        The id the student passed to ``lessons.variant``; without it the lesson's own numbers.

    Returns
    -------
    str
        Lines ``lesson  check  answer``.
    """
    chosen = variant(student_id) if student_id is not None else variant()
    lines = [f"Closing checks with {chosen.label}:"]
    for lesson, name in sorted(_BY_LESSON.items()):
        answer = _solution(name, chosen)
        shown = f"{answer:.4g}" if isinstance(answer, float) else str(answer)
        lines.append(f"  lesson {lesson}  {name:<28} {shown}")
    return "\n".join(lines)


# -- Lessons 0-5 ---------------------------------------------------------------------------


def _update_rule(v: Variant) -> dict:
    rng = _draws(v, "check-update-rule")
    target = old = 0.0
    while target == old:  # a target equal to the old value would leave nothing to compute
        old = float(rng.integers(-5, 11))
        best_next = float(rng.integers(1, 21))
        target = v.rewards.step + v.gamma * best_next
    return dict(old=old, best_next=best_next, target=target, answer=old + v.alpha * (target - old))


_check(
    "check-update-rule",
    "03",
    _update_rule,
    "The agent moves onto an empty cell (reward {step:g}). Before the move Q(s, a) = {old:g}, "
    "and the best of the four values of the cell it lands on is {best_next:g}. With α = "
    "{alpha:g} and γ = {gamma:g}, what is Q(s, a) after the update?",
    "The target is the reward plus γ times the best value of the next cell; the update moves "
    "Q(s, a) a fraction α of the way from its old value to the target.",
    "target = {step:g} + {gamma:g} × {best_next:g} = {target:.4g}; the new Q(s, a) is "
    "old + α × (target − old), with old = {old:g} and α = {alpha:g}.",
    "Q moved {alpha:g} of the way from {old:g} towards the target {target:.4g}.",
)


# -- Lessons 6-9 ---------------------------------------------------------------------------


def _explores_at_least_once(v: Variant) -> dict:
    steps = int(_draws(v, "check-exploration").integers(3, 9))
    never = (1 - v.epsilon) ** steps
    return dict(steps=steps, never=never, answer=1 - never)


_check(
    "check-exploration",
    "06",
    _explores_at_least_once,
    "An ε-greedy agent with ε = {epsilon:g} takes {steps} steps. What is the probability that "
    "it explores (rolls below ε) at least once in those {steps} steps? Give it to 3 decimals.",
    "It is easier to work out the opposite first: that it exploits on every one of the steps.",
    "Each step exploits with probability 1 − {epsilon:g}, independently of the others, so all "
    "{steps} exploit with probability (1 − {epsilon:g})^{steps} = {never:.4g}. The answer is "
    "what is left of 1.",
    "Even a small ε explores sooner or later: over enough steps, almost surely.",
    tolerance=0.001,
)


# -- Lessons 11-16 -------------------------------------------------------------------------
