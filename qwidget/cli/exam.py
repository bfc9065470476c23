"""``python -m qwidget answers``: exam-style numbers, each computed by the engine as it runs.

A first version of the list the teacher's guide cites. Nothing here is typed in: every number
comes from the same engine the lessons and the widget use, so the list cannot drift from them.
The lessons' own exercises are not here (their answers stay hidden from students).
"""

from __future__ import annotations

from dataclasses import dataclass

from .. import engine

__all__ = ["ExamNumber", "exam_numbers", "print_answers"]


@dataclass(frozen=True)
class ExamNumber:
    """One question, its number, and how the engine gets it (for the teacher)."""

    question: str
    value: float
    shown: str
    how: str


def _first_update() -> float:
    world = engine.presets.load("Simple")
    learner = engine.QLearner(world.n_states, alpha=0.1, gamma=0.9, seed=1)
    return engine.Simulation(world, learner).step().update.new_q


def _start_value(preset: str, gamma: float) -> float:
    world = engine.presets.load(preset)
    return float(engine.value_iteration(world, gamma=gamma)[world.start].max())


def _book_grid_start() -> tuple[float, str]:
    world = engine.presets.load("BookGrid")
    q_star = engine.value_iteration(world, gamma=1.0)[world.start]
    return float(q_star.max()), engine.Action(int(q_star.argmax())).name


def exam_numbers() -> list[ExamNumber]:
    """The numbers, computed now.

    Returns
    -------
    list of ExamNumber
        Each with its question, value, the value as printed, and how it was computed.
    """
    simple = engine.presets.load("Simple")
    entries = simple.n_states * simple.n_actions
    first = _first_update()
    best_return = _start_value("Simple", 1.0)
    discounted = _start_value("Simple", 0.9)
    book_value, book_action = _book_grid_start()
    book_reward = engine.presets.load("BookGrid").rewards.step
    cliff = _start_value("CliffWalking", 1.0)
    return [
        ExamNumber(
            "How many entries has the Q table of the 5×5 Simple map?",
            entries,
            f"{entries}",
            "n_states × n_actions = 25 × 4",
        ),
        ExamNumber(
            "Simple, α 0.1, γ 0.9, all Q 0: the first update, a step into an empty cell?",
            first,
            f"{first:.1f}",
            "Q ← 0 + 0.1 × [-1 + 0.9 × 0 - 0]; Simulation(...).step() with seed 1",
        ),
        ExamNumber(
            "Simple: the total reward of a shortest path from 🚀 to 🏆 (γ 1)?",
            best_return,
            f"{best_return:.0f}",
            "7 steps at -1, then +100; value_iteration(Simple, gamma=1) at the start",
        ),
        ExamNumber(
            "Simple with γ 0.9: V* of the start?",
            discounted,
            f"{discounted:.3f}",
            "-(1 + 0.9 + ... + 0.9^6) + 0.9^7 × 100; value_iteration(Simple, gamma=0.9)",
        ),
        ExamNumber(
            "BookGrid (Russell & Norvig's 4×3 world, slip 0.2, γ 1): V* of the start, and its "
            "best action?",
            book_value,
            f"{book_value:.3f} ({book_action}); the book's utility "
            f"U = R + V = {book_reward + book_value:.3f}",
            "value_iteration(BookGrid, gamma=1) at the start; help(qw.presets) on the shift",
        ),
        ExamNumber(
            "CliffWalking (4×12, γ 1): the return of the optimal path along the cliff?",
            cliff,
            f"{cliff:.0f}",
            "up, 11 steps right, down: 13 moves at -1 (Gymnasium's rules: the goal pays -1 "
            "too); value_iteration(CliffWalking, gamma=1) at the start",
        ),
    ]


def print_answers() -> int:
    """Print the numbers as a numbered list; exit status 0."""
    from .. import __version__

    print(f"Exam numbers, each computed just now by the qwidget {__version__} engine:")
    for number, item in enumerate(exam_numbers(), start=1):
        print(f"{number:2d}. {item.question}\n    {item.shown}    [{item.how}]")
    return 0
