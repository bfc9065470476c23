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


def _bump_into_the_edge(v: Variant) -> dict:
    from ..engine import Action, QLearner  # here, so the sections' imports stay apart

    rng = _draws(v, "check-bump-update")
    while True:
        up = float(rng.integers(-8, 0))
        others = [float(x) for x in rng.integers(-4, 13, size=3)]
        learner = QLearner(1, alpha=v.alpha, gamma=v.gamma)
        learner.q[0] = [up, *others]
        best = float(learner.q[0].max())
        update = learner.update(0, Action.UP, v.rewards.wall, 0, False)
        answer = update.new_q
        printed = {0.0, up, *others, best, v.rewards.wall, update.target, v.alpha, v.gamma}
        if (
            best > 0
            and update.target != up
            and all(abs(abs(answer) - abs(x)) > 0.05 for x in printed)
        ):
            break
    down, left, right = others
    return dict(
        up=up, down=down, left=left, right=right, best=best, target=update.target, answer=answer
    )


_check(
    "check-bump-update",
    "07",
    _bump_into_the_edge,
    "The agent stands on the top edge of its map and explores: it moves UP, into the edge. "
    "The world answers with the wall reward {wall:g}, and the agent stays where it was. Before "
    "the move its Q-values there were UP {up:g}, DOWN {down:g}, LEFT {left:g}, RIGHT {right:g}. "
    "With α = {alpha:g} and γ = {gamma:g}, what is Q(s, UP) after the update?",
    "Go through the six stages of a step: which cell is s' after a bump, and whose Q-values "
    "does the target look up?",
    "After a bump s' = s, so max Q(s', ·) is the largest of the same four values, {best:g}. "
    "The target is {wall:g} + {gamma:g} × {best:g} = {target:.4g}, and the new Q(s, UP) is "
    "old + α × (target − old) with old = {up:g} and α = {alpha:g}.",
    "The wall reward existed for the agent only after the move, and all it keeps of the bump "
    "is this one number: the wall's {wall:g} plus the value of the very cell it is still in.",
)


def _decay_from_wandering(v: Variant) -> dict:
    from ..engine import QLearner  # here, so the sections' imports stay apart

    rng = _draws(v, "check-decay-schedule")
    start = 0.8
    while True:
        decay = float(rng.choice([0.9, 0.93, 0.95, 0.97, 0.98]))
        episodes = int(rng.integers(5, 41))
        learner = QLearner(1, epsilon=start, epsilon_decay=decay, epsilon_min=v.epsilon)
        for _ in range(episodes):
            learner.end_episode()
        if learner.epsilon > v.epsilon + 0.02:  # above the floor, or the answer is printed
            break
    return dict(start=start, decay=decay, episodes=episodes, answer=learner.epsilon)


_check(
    "check-decay-schedule",
    "08",
    _decay_from_wandering,
    "An agent starts out as a wanderer, with ε = {start:g} as in experiment 2, and ends up "
    "cautious: after every episode ε is multiplied by {decay:g}, but never goes below "
    "ε = {epsilon:g}. What is ε after {episodes} episodes? Give it to 3 decimals.",
    "Lesson 6's rule: each episode multiplies ε by the decay once, and the floor only matters "
    "if the product has fallen below it.",
    "After {episodes} episodes the product is {start:g} × {decay:g}^{episodes}; compare it "
    "with the floor {epsilon:g} and keep the larger of the two.",
    "Decay lets one agent wander first and settle down later, instead of choosing one ε for "
    "the whole run.",
    tolerance=0.001,
)


def _sarsa_update(v: Variant) -> dict:
    from ..engine import Action, QLearner  # here, so the sections' imports stay apart

    rng = _draws(v, "check-sarsa-update")
    while True:
        old = float(rng.integers(-6, 11))
        row = [float(x) for x in rng.integers(-5, 21, size=4)]
        if len(set(row)) < 4:
            continue
        greedy = int(np.argmax(row))
        chosen = int(rng.choice([a for a in range(4) if a != greedy]))
        learner = QLearner(2, alpha=v.alpha, gamma=v.gamma, method="sarsa")
        learner.q[0, Action.RIGHT] = old
        learner.q[1] = row
        update = learner.update(0, Action.RIGHT, v.rewards.step, 1, False, next_action=chosen)
        printed = {0.0, old, *row, v.rewards.step, update.target, v.alpha, v.gamma}
        if update.target != old and all(abs(abs(update.new_q) - abs(x)) > 0.05 for x in printed):
            break
    names = {f"q_{a.name.lower()}": row[a] for a in Action}
    value = row[chosen]
    return dict(
        old=old,
        **names,
        chosen=Action(chosen).name,
        next_value=f"({value:g})" if value < 0 else f"{value:g}",
        target=update.target,
        answer=update.new_q,
    )


_check(
    "check-sarsa-update",
    "09",
    _sarsa_update,
    "A Sarsa agent moves RIGHT onto an empty cell s' (reward {step:g}); before the move "
    "Q(s, RIGHT) = {old:g}. In s' its values are UP {q_up:g}, DOWN {q_down:g}, LEFT {q_left:g}, "
    "RIGHT {q_right:g}, and its ε-greedy choice there explores: its next action a' is "
    "{chosen}. With α = {alpha:g} and γ = {gamma:g}, what is Q(s, RIGHT) after Sarsa's update?",
    "Sarsa's target bootstraps from the action the agent will actually take next, not from "
    "the best one.",
    "The target is {step:g} + {gamma:g} × Q(s', {chosen}) = {step:g} + {gamma:g} × "
    "{next_value} = {target:.4g}; the new Q(s, RIGHT) is old + α × (target − old) with "
    "old = {old:g} and α = {alpha:g}.",
    "Q-learning would have used the largest of the four values; Sarsa's exploring a' pulls "
    "the value down, which is how its own exploration enters what it learns.",
)


# -- Lessons 11-16 -------------------------------------------------------------------------
