"""CS188's discount-grid questions: choose γ, the slip and the step reward for each behaviour.

Berkeley's CS188 (Project 3, "Policies") asks for numbers that make the best policy of its
discount grid (a close exit worth +1, a distant one worth +10, a cliff of -10 along the bottom)
do five different things. Here the student answers with the same three numbers as the cliff's
design questions, ``{"step": ..., "gamma": ..., "slip": ...}``, and the grader finds the
optimal policy of ``presets.load("DiscountGrid")`` with those rules by value iteration and
checks where its arrows lead from the start. Many answers are right.

"Avoid both exits and the cliff" must hold for every walk that follows an optimal policy,
slips and ties included, not only for the intended route. The route "risks the cliff" when it
passes a cell beside the cliff (the start aside: it is beside the cliff itself); it "avoids the
cliff" otherwise. qwidget pays an exit's number on entering it, CS188 one step later; the
behaviours, not the numbers, are what is asked, and they are the same (see
``qwidget.engine.presets``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...engine import presets
from ...engine.planning import optimal_actions, value_iteration
from ...engine.world import Rewards
from .design import _pit_neighbours, _read_answer, route
from .report import Failure, Grade

__all__ = ["DISCOUNT_QUESTIONS", "DiscountQuestion", "grade_discount"]

CLOSE_EXIT, DISTANT_EXIT = (2, 2), (4, 2)


@dataclass(frozen=True)
class DiscountQuestion:
    """Where the best route from the discount grid's start must end, and how it gets there."""

    name: str
    exit: tuple[int, int] | None  # None: never leave the grid
    risks_cliff: bool | None  # None: no cliff on a route that never ends
    prompt: str


DISCOUNT_QUESTIONS = {
    question.name: question
    for question in (
        DiscountQuestion(
            "discount-close-risky",
            CLOSE_EXIT,
            True,
            "Prefer the close exit (+1), risking the cliff (-10).",
        ),
        DiscountQuestion(
            "discount-close-safe",
            CLOSE_EXIT,
            False,
            "Prefer the close exit (+1), but avoiding the cliff (-10).",
        ),
        DiscountQuestion(
            "discount-distant-risky",
            DISTANT_EXIT,
            True,
            "Prefer the distant exit (+10), risking the cliff (-10).",
        ),
        DiscountQuestion(
            "discount-distant-safe",
            DISTANT_EXIT,
            False,
            "Prefer the distant exit (+10), avoiding the cliff (-10).",
        ),
        DiscountQuestion(
            "discount-no-exit",
            None,
            None,
            "Avoid both exits and the cliff: an episode that never ends.",
        ),
    )
}


def _reachable_exit(world, q) -> tuple[int, int] | None:
    """An exit that a walk taking any of ``q``'s best actions can reach from the start, slips
    included (None if no such walk ever ends): "never terminate" must hold for every walk."""
    best = optimal_actions(q, tol=1e-9)
    seen, frontier = {world.start}, [world.start]
    while frontier:
        state = frontier.pop()
        for action in np.flatnonzero(best[state]):
            for _, following, _, terminated in world.outcomes(state, int(action)):
                if terminated:
                    return world.position(following)
                if following not in seen:
                    seen.add(following)
                    frontier.append(following)
    return None


def grade_discount(name: str, answer) -> Grade:
    """Check that ``answer``'s rules make the discount grid's best route do what ``name`` asks.

    Raises
    ------
    ValueError
        If there is no question called ``name``.
    """
    if name not in DISCOUNT_QUESTIONS:
        raise ValueError(
            f"unknown discount-grid question {name!r}; choose one of: "
            f"{', '.join(DISCOUNT_QUESTIONS)}"
        )
    question = DISCOUNT_QUESTIONS[name]
    task = f"design {name}"
    rules = _read_answer(answer)
    if isinstance(rules, str):
        verdict = "not answered yet." if rules.startswith("not answered") else f"{rules}."
        return Grade(task, False, 0, [], verdict)
    grid = presets.load("DiscountGrid")
    # CS188's living reward is paid on every move, a bump into a wall included.
    living = {"step": rules["step"], "wall": rules["step"]}
    world = grid.replace(slip=rules["slip"], rewards=Rewards(**(grid.rewards.as_dict() | living)))
    case = (
        f"DiscountGrid with step {rules['step']:g}, γ = {rules['gamma']:g}, slip {rules['slip']:g}"
    )
    try:
        q = value_iteration(world, gamma=rules["gamma"], max_iterations=20_000)
    except ValueError:
        failure = Failure(case=case, expected=question.prompt, got="values that grow without bound")
        return Grade(
            task,
            False,
            1,
            [failure],
            "with these numbers the values never settle (γ = 1 with a positive step reward "
            "lets the agent collect rewards forever): choose γ < 1 or a step reward ≤ 0.",
        )
    visited, unique = route(world, q)
    path = " → ".join(str(world.position(s)) for s in visited)
    end = world.position(visited[-1])
    ended = bool(world.terminal[visited[-1]])
    _, beside = _pit_neighbours(world)
    risky = bool((beside - {world.start}) & set(visited[1:-1]))
    if question.exit is None:
        exit_ = _reachable_exit(world, q)
        ok = exit_ is None
        why = (
            "it never leaves the grid, whatever the slips"
            if ok
            else f"a walk that follows it can still end at {exit_}"
            + ("" if ended else " (by slipping or another best action)")
        )
    elif not unique:
        ok, why = False, "several routes are equally good with these numbers; make one the best"
    elif not ended or end != question.exit:
        ok = False
        why = (
            "it never leaves the grid" if not ended else f"it ends at {end}, not at {question.exit}"
        )
    elif risky != question.risks_cliff:
        ok = False
        why = "it passes beside the cliff" if risky else "it keeps away from the cliff"
    else:
        ok = True
        side = "risking the cliff" if risky else "away from the cliff"
        why = f"it takes the exit at {end}, {side}"
    failure = Failure(case=case, expected=question.prompt, got=f"{path}: {why}")
    verdict = f"right: {path}, {why}." if ok else f"not yet: {why}."
    return Grade(task, ok, 1, [] if ok else [failure], verdict, case if ok else "")
