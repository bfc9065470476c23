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

from .. import engine as _engine  # the answers are computed by the engine itself

__all__ = ["EXERCISES", "Exercise", "check", "is_right", "solution"]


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


def _add(name: str, expected, hint: str, explanation: str = "", tolerance: float = 1e-6) -> None:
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


def check(name: str, answer) -> None:
    """Say whether ``answer`` is right for exercise ``name``, without revealing it if not.

    Prints a short verdict: the explanation after a right answer, a hint after a wrong one.
    It returns nothing, so a notebook cell shows the verdict alone.

    Raises
    ------
    ValueError
        If there is no exercise called ``name``.
    """
    exercise = _exercise(name)
    if answer is ...:
        print("✏️  Replace ... with your answer, then run the cell again.")
    elif _matches(answer, exercise.expected(), exercise.tolerance):
        print(f"✅ Right! {exercise.explanation}".rstrip())
    else:
        print(f"❌ Not yet ({answer!r}). Hint: {exercise.hint}")


def is_right(name: str, answer) -> bool:
    """Whether ``answer`` is right for exercise ``name`` (``check`` without the printing)."""
    exercise = _exercise(name)
    return answer is not ... and _matches(answer, exercise.expected(), exercise.tolerance)


def solution(name: str):
    """The expected answer of exercise ``name`` (for teachers and the tests)."""
    return _exercise(name).expected()


# -- Lessons 0-4 ---------------------------------------------------------------------------

_add(
    "welcome-shortest-path",
    # With γ = 1 the start's optimal value is 100 minus one per step before the last.
    lambda: round(
        101 - _engine.value_iteration(_engine.presets.load("Simple"), gamma=1.0).max(axis=1)[0]
    ),
    "Count the moves from the rocket to the trophy on the picture: every move goes one cell "
    "right or one cell down, and the trophy is 4 columns right and 4 rows down.",
    "4 moves right and 4 moves down, in any order: 8 moves, and no route is shorter.",
)
_add(
    "rewards-shortest-episode",
    lambda: float(
        _engine.value_iteration(_engine.presets.load("Simple"), gamma=1.0).max(axis=1)[0]
    ),
    "The shortest route is 8 moves. All but the last one land on an empty cell; the last one "
    "lands on the goal. Add up the reward of each move.",
    "7 moves at -1 each, then +100 for the goal: -7 + 100 = 93.",
)
_add(
    "rewards-bump-episode",
    lambda: (
        _engine.presets.load("Simple").step(0, _engine.Action.UP)[1]
        + float(_engine.value_iteration(_engine.presets.load("Simple"), gamma=1.0).max(axis=1)[0])
    ),
    "A bump does not move the agent, so after it the agent still needs the whole shortest "
    "route. Add the bump's reward to the 93 of the shortest episode.",
    "The bump costs -5 and moves nothing; then the 93 of the shortest route: 88.",
)
_add(
    "q-table-size",
    lambda: _engine.QLearner(_engine.presets.load("CliffWalking").n_states).q.size,
    "One row per cell (rows × columns of the grid) and one column per action (4).",
    "4 × 12 = 48 states, times 4 actions: 192 Q-values.",
)
_add(
    "q-lookahead-value",
    12.7,
    "s' is (2, 1), the cell in the picture. max Q(s', a') is the largest of its four arrows.",
    "The largest of 5.2, -1.3, 2.0 and 12.7 is 12.7, the RIGHT arrow.",
)
_add(
    "q-lookahead-action",
    ("right", "3", "→", "action.right"),
    "Which of the four arrows of (2, 1) holds the largest number?",
    "RIGHT holds 12.7. The agent only reads it; it does not take that action yet.",
)
_add(
    "update-second-step",
    lambda: _second_identical_update(),
    "Start from Q = -0.1, not from 0. The target is still -1 + 0.9 × 0 = -1; the TD error is "
    "the target minus the old Q; then move Q by α times that error.",
    "-0.1 + 0.1 × (-1 - (-0.1)) = -0.1 + 0.1 × (-0.9) = -0.19.",
    tolerance=0.005,
)
_add(
    "update-with-lookahead",
    lambda: _lookahead_update(),
    "Old Q is -0.1; max Q((1,0), a') is now 10, so the target is -1 + 0.9 × 10 = 8. The TD error "
    "is 8 - (-0.1); add α times that to the old Q.",
    "-0.1 + 0.1 × (8 - (-0.1)) = -0.1 + 0.81 = 0.71: a positive surprise raises Q.",
    tolerance=0.005,
)
_add(
    "bellman-two-steps",
    lambda: float(
        _engine.value_iteration(_engine.presets.load("Walls"), gamma=0.9)[
            _engine.presets.load("Walls").state_of(4, 2), _engine.Action.UP
        ]
    ),
    "UP from (4, 2) lands on (4, 1), an empty cell (R = -1). The best arrow of (4, 1) points "
    "up into the goal and is worth 100. Now fill in R + γ · max Q*(s', a').",
    "-1 + 0.9 × 100 = 89.",
    tolerance=0.05,
)


def _first_step_learner():
    """A learner that has made the seed's first update: Q((0,0), RIGHT) = -0.1 on Simple."""
    world = _engine.presets.load("Simple")
    learner = _engine.QLearner(world.n_states, alpha=0.1, gamma=0.9)
    start, right = world.state_of(0, 0), _engine.Action.RIGHT
    next_state, reward, terminated = world.step(start, right)
    transition = (start, right, reward, next_state, terminated)  # update()'s argument order
    learner.update(*transition)
    return learner, transition


def _second_identical_update() -> float:
    learner, transition = _first_step_learner()
    return learner.update(*transition).new_q


def _lookahead_update() -> float:
    learner, transition = _first_step_learner()
    learner.q[transition[3], _engine.Action.DOWN] = 10.0
    return learner.update(*transition).new_q


# -- Lessons 5-9 ---------------------------------------------------------------------------


def _q_star(preset: str, x: int, y: int, action: str, gamma: float = 0.9, **rules) -> float:
    """Q*((x, y), action) of a preset, optionally with changed rules (slip=...)."""
    world = _engine.presets.load(preset)
    world = world.with_rules(**rules) if rules else world
    q_star = _engine.value_iteration(world, gamma=gamma)
    return float(q_star[world.state_of(x, y), _engine.Action[action]])


def _pit_probability(preset: str, x: int, y: int, action: str, slip: float) -> float:
    """The chance that ``action`` from (x, y) ends in a pit when moves slip with ``slip``."""
    world = _engine.presets.load(preset).with_rules(slip=slip)
    outcomes = world.outcomes(world.state_of(x, y), _engine.Action[action])
    return sum(p for p, s2, _, _ in outcomes if world.pits[s2])


def _epsilon_after(episodes: int, epsilon: float, decay: float, floor: float) -> float:
    learner = _engine.QLearner(1, epsilon=epsilon, epsilon_decay=decay, epsilon_min=floor)
    for _ in range(episodes):
        learner.end_episode()
    return learner.epsilon


def _td_error(old_q: float, reward: float, best_next: float, gamma: float) -> float:
    """The TD error of one Q-learning update, computed by a QLearner (states 0 -> 1)."""
    learner = _engine.QLearner(2, alpha=0.1, gamma=gamma)
    learner.q[0, 0], learner.q[1] = old_q, best_next
    return learner.update(0, 0, reward, 1, terminated=False).td_error


_add(
    "ripple-three-back",
    lambda: _q_star("Maze", 1, 4, "RIGHT"),
    "Work backwards from the goal along the bottom row. RIGHT from (3, 4) is worth 100; each "
    "step further back is worth -1 + 0.9 × (the value one cell closer).",
    "(3, 4): 100; (2, 4): -1 + 0.9 × 100 = 89; (1, 4): -1 + 0.9 × 89 = 79.1.",
    tolerance=0.05,
)
_add(
    "greedy-share",
    lambda: 1 - 0.3 + 0.3 / len(_engine.Action),
    "There are two ways to end up taking the best action: exploiting (probability 1 - ε), or "
    "exploring and drawing the best action by chance (ε times 1 in 4).",
    "0.7 + 0.3 × 1/4 = 0.775: exploring does not exclude the best action.",
    tolerance=0.002,
)
_add(
    "epsilon-floor",
    lambda: _epsilon_after(50, epsilon=0.5, decay=0.95, floor=0.05),
    "0.5 × 0.95^50 is a small number; compare it with the floor ε_min. Decay never goes below it.",
    "0.5 × 0.95^50 ≈ 0.038 is below the floor, so ε stops at ε_min = 0.05.",
)
_add(
    "slip-into-pit",
    lambda: _pit_probability("Cliff", 1, 3, "RIGHT", slip=0.2),
    "A move slips with probability 0.2, and a slip goes to one of the two perpendicular "
    "directions, half the time each. Which of those two directions leads into a pit?",
    "Slipping DOWN from (1, 3) lands in the pit at (1, 4): 0.2 / 2 = 0.1.",
    tolerance=0.001,
)
_add(
    "reward-before-or-after",
    ("after",),
    "Look again at the Choice record: which numbers does it hold, and is a reward among them?",
    "The reward arrives after the action is chosen and executed; the choice uses Q alone.",
)
_add(
    "shortsighted-value",
    lambda: _q_star("Simple", 4, 1, "DOWN", gamma=0.1),
    "From (4, 1) the goal is 3 moves away: two moves at -1, then +100. With γ = 0.1 each step "
    "further away multiplies the future by 0.1. Work backwards: 100, then -1 + 0.1 × 100, ...",
    "(4, 3): 100; (4, 2): -1 + 0.1 × 100 = 9; (4, 1): -1 + 0.1 × 9 = -0.1. Three moves from "
    "the goal, a shortsighted agent already sees almost nothing of it.",
    tolerance=0.005,
)
_add(
    "td-error",
    lambda: _td_error(old_q=5.0, reward=-1.0, best_next=4.0, gamma=0.9),
    "δ = R + γ · max Q(s', a') - Q(s, a). Fill in R = -1, γ = 0.9, max Q(s', a') = 4 and "
    "Q(s, a) = 5.",
    "-1 + 0.9 × 4 - 5 = -2.4: negative, so the move was worse than expected and Q(s, a) drops.",
    tolerance=0.005,
)
_add(
    "edge-path-length",
    lambda: round(
        -_engine.value_iteration(_engine.presets.load("CliffWalking"), gamma=1.0).max(axis=1)[
            _engine.presets.load("CliffWalking").start
        ]
    ),
    "Count on the picture: one move up from the start, then along the row above the cliff to "
    "the last column, then one move down onto the goal.",
    "1 up + 11 right + 1 down = 13 moves, each costing -1: the optimal return is -13.",
)
