"""Exam-style questions a student can work by hand, with their numbers computed by the engine.

The teacher's guide (``notebooks/TEACHING.md``) lists the questions; ``python -m qwidget
answers`` prints them with their answers, so a teacher never types a number the engine has not
computed. Students can run it too: the defence against copying is per-student variants
(``lessons.variant``), not secrecy.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .. import engine

__all__ = ["QUESTIONS", "Question", "answer_sheet"]


@dataclass(frozen=True)
class Question:
    """One exam question and the engine's computation of its answer.

    Attributes
    ----------
    lesson : int
        The lesson that teaches what it asks.
    text : str
        The question as the guide prints it.
    compute : callable
        Returns the answer, a number.
    working : str
        The worked answer in one line, numbers left to ``compute``.
    """

    lesson: int
    text: str
    compute: Callable[[], float]
    working: str


def _start_value(preset: str, gamma: float) -> float:
    world = engine.presets.load(preset)
    return float(engine.value_iteration(world, gamma=gamma).max(axis=1)[world.start])


def _td_target_variance() -> float:
    walk = engine.presets.load("RandomWalk")
    policy = np.zeros((walk.n_states, 4))
    policy[:, [engine.Action.LEFT, engine.Action.RIGHT]] = 0.5
    values = (policy * engine.evaluate_policy(walk, policy, 1.0)).sum(axis=1)
    x, y = walk.position(walk.start)
    targets = np.array([values[walk.state_of(x - 1, y)], values[walk.state_of(x + 1, y)]])
    return float(targets.var())


def _first_update() -> float:
    world = engine.presets.load("Simple")
    learner = engine.QLearner(world.n_states, alpha=0.1, gamma=0.9)
    state, action = world.start, engine.Action.RIGHT
    next_state, reward, terminated = world.step(state, action)
    return float(learner.update(state, action, reward, next_state, terminated).new_q)


def _second_update() -> float:
    world = engine.presets.load("Simple")
    learner = engine.QLearner(world.n_states, alpha=0.1, gamma=0.9)
    state, action = world.start, engine.Action.RIGHT
    for _ in range(2):
        next_state, reward, terminated = world.step(state, action)
        update = learner.update(state, action, reward, next_state, terminated)
    return float(update.new_q)


_QUESTIONS = (
    Question(
        3,
        "Simple, α = 0.1, γ = 0.9, every Q = 0. The agent moves RIGHT from the start onto an "
        "empty cell (reward -1). What is the new Q(start, RIGHT)?",
        _first_update,
        "0 + 0.1 × [-1 + 0.9 × 0 - 0] (the seed's first update)",
    ),
    Question(
        3,
        "The same move is made again from the start before anything else changes. What is "
        "Q(start, RIGHT) now?",
        _second_update,
        "-0.1 + 0.1 × [-1 + 0.9 × 0 - (-0.1)]",
    ),
    Question(
        3,
        "Q(s, a) = 5, the move pays -1, max Q(s', a') = 4, γ = 0.9. What is the TD error δ?",
        lambda: -1 + 0.9 * 4 - 5,
        "-1 + 0.9 × 4 - 5",
    ),
    Question(
        1,
        "Simple with γ = 1: what does the best episode from the start earn?",
        lambda: _start_value("Simple", 1.0),
        "7 moves onto empty cells at -1, then +100 for the goal",
    ),
    Question(
        4,
        "Simple with γ = 0.9: what is V*(start)?",
        lambda: _start_value("Simple", 0.9),
        "-1 - 0.9 - ... - 0.9⁶ + 0.9⁷ × 100 along a shortest route",
    ),
    Question(
        6,
        "ε = 0.1, four actions, one of them strictly best. How likely is the best action?",
        lambda: 0.9 + 0.1 / 4,
        "exploit (0.9), or explore and pick it by chance (0.1 × 1/4)",
    ),
    Question(
        9,
        "CliffWalking with γ = 1: what is the optimal return from the start?",
        lambda: _start_value("CliffWalking", 1.0),
        "1 up, 11 right along the cliff, 1 down: 13 moves at -1",
    ),
    Question(
        4,
        "BookGrid, γ = 1: Russell & Norvig give the start a utility of 0.705, with a reward "
        "of -0.04 in every state; qwidget pays a reward on entering a cell. What is V*(start) "
        "in qwidget?",
        lambda: _start_value("BookGrid", 1.0),
        "value iteration; the books pay -0.04 in the state, qwidget on entering it",
    ),
    Question(
        11,
        "Random walk, true values 1/6 ... 5/6: what is the variance of TD(0)'s target from "
        "the middle state C?",
        _td_target_variance,
        "targets 2/6 or 4/6 with 1/2 each, mean 1/2: (1/6)²",
    ),
    Question(
        12,
        "Three moves pay 0, 0 and +1 (the goal), γ = 0.95. What is the 3-step return?",
        lambda: 0.95**2,
        "0 + 0.95 × 0 + 0.95² × 1, nothing to bootstrap after the goal",
    ),
)
#: The questions in the order of their lessons (the guide numbers them so).
QUESTIONS: tuple[Question, ...] = tuple(sorted(_QUESTIONS, key=lambda question: question.lesson))


def answer_sheet() -> str:
    """Every question with the engine's answer, numbered as in the teacher's guide."""
    lines = []
    for number, question in enumerate(QUESTIONS, start=1):
        value = question.compute()
        lines.append(f"{number}. (lesson {question.lesson}) {question.text}")
        lines.append(f"   answer: {value:.4g}    ({question.working})")
    return "\n".join(lines)
