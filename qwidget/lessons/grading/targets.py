"""Grading the targets of lessons 11-13: TD(0) prediction, the n-step return, policy evaluation.

Each grader calls the student's function on cases drawn for the student's variant, compares
with the engine's own rule, and, when one known mistake reproduces every wrong answer (and no
other does), names it. The cases are seeded, so a report is the same when the cell is re-run.

============================  =================================================================
``td_prediction(fn)``         ``fn(v, s, r, s_next, terminated, alpha, gamma)`` -> new V(s)
``n_step_return(fn)``         ``fn(rewards, bootstrap, gamma, terminated)`` -> G
``policy_evaluation(fn)``     ``fn(world, policy, gamma)`` -> Q^π, shape ``(n_states, 4)``
============================  =================================================================
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ...engine import presets
from ...engine.planning import evaluate_policy, value_iteration
from ...engine.sandbox import Limits, Problem, call
from ...engine.world import Action, GridWorld
from ..variants import Variant
from .planning import as_table
from .report import Failure, Grade, problem_grade

__all__ = [
    "grade_n_step_return",
    "grade_policy_evaluation",
    "grade_td_prediction",
    "read_value",
]

CALL_LIMITS = Limits(seconds=2.0)
EVALUATION_LIMITS = Limits(seconds=20.0, steps=200_000_000)
TOTAL_SECONDS = 60.0
#: How far a policy evaluation may be from the exact Q^π: room for stopping sweeps early.
TOLERANCE = 1e-3


@dataclass(frozen=True)
class Mistake:
    """A known wrong rule: its name, what to do instead, and the value it computes."""

    name: str
    explanation: str
    value: Callable


def _close(x: float, y: float) -> bool:
    return math.isclose(x, y, rel_tol=1e-9, abs_tol=1e-9)


def _number(value) -> float | None:
    if isinstance(value, bool):
        return None
    try:
        number = float(value)
    except (TypeError, ValueError):
        return None
    return number if math.isfinite(number) else None


def _named(mistakes, cases, answers) -> Mistake | None:
    """The one mistake that gives every answer, if exactly one does."""
    found = [
        m
        for m in mistakes
        if all(_close(m.value(c), x) for c, x in zip(cases, answers, strict=True))
    ]
    return found[0] if len(found) == 1 else None


def _verdict(task, cases, answers, rule, mistakes, describe, unit) -> Grade:
    """Compare the answers with ``rule`` and say which known mistake explains them."""
    expected = [rule(case) for case in cases]
    wrong = [i for i, (x, y) in enumerate(zip(answers, expected, strict=True)) if not _close(x, y)]
    covered = f"{len(cases)} cases: " + _coverage(cases)
    if not wrong:
        return Grade(task, True, len(cases), [], f"right on all {len(cases)} cases.", covered)
    mistake = _named(mistakes, cases, answers)
    explanation = (
        mistake.explanation
        if mistake
        else "No known mistake explains every case, so here is one to work through by hand: "
        "compare each step of your arithmetic with the expected value."
    )
    failures = [
        Failure(
            case=describe(cases[i]),
            expected=f"{unit} = {expected[i]:.6g}",
            got=f"{unit} = {answers[i]:.6g}",
            mistake=mistake.name if mistake else None,
            explanation=explanation,
        )
        for i in wrong
    ]
    message = f"{len(wrong)} of {len(cases)} cases give a wrong {unit}."
    return Grade(task, False, len(cases), failures, message, covered)


def _coverage(cases) -> str:
    kinds = sorted({case.kind for case in cases})
    gammas = sorted({case.gamma for case in cases})
    return f"{', '.join(kinds)}; γ in {{{', '.join(f'{g:g}' for g in gammas)}}}"


# -- TD(0) prediction ------------------------------------------------------------------------


@dataclass(frozen=True)
class PredictionCase:
    """One move to learn V from: the table before, s, R, s', terminated, α, γ."""

    v: np.ndarray
    s: int
    r: float
    s_next: int
    terminated: bool
    alpha: float
    gamma: float
    kind: str

    def describe(self) -> str:
        return (
            f"{self.kind}: s = {self.s}, R = {self.r:g}, s' = {self.s_next}, terminated = "
            f"{self.terminated}, α = {self.alpha:g}, γ = {self.gamma:g}; V(s) = "
            f"{self.v[self.s]:.6g}, V(s') = {self.v[self.s_next]:.6g}"
        )


def _td(case: PredictionCase, *, bootstrap_end=False, alpha=None, gamma=None, from_s=False):
    alpha = case.alpha if alpha is None else alpha
    gamma = case.gamma if gamma is None else gamma
    look = case.v[case.s if from_s else case.s_next]
    ahead = 0.0 if case.terminated and not bootstrap_end else gamma * look
    return case.v[case.s] + alpha * (case.r + ahead - case.v[case.s])


TD_MISTAKES = (
    Mistake(
        "it looks ahead past the end of the episode",
        "When terminated is True there is no next state to learn from: the target is R alone.",
        lambda c: _td(c, bootstrap_end=True),
    ),
    Mistake(
        "it returns the TD target instead of the new V(s)",
        "The target is where V(s) moves towards; the new V(s) moves only a fraction α of the way.",
        lambda c: _td(c, alpha=1.0),
    ),
    Mistake(
        "γ is missing",
        "The next state's value is discounted: R + γ V(s').",
        lambda c: _td(c, gamma=1.0),
    ),
    Mistake(
        "it looks ahead from s instead of s'",
        "The target bootstraps from the state the move led to, V(s'), not from V(s).",
        lambda c: _td(c, from_s=True),
    ),
)


def td_cases(variant: Variant) -> list[PredictionCase]:
    """Moves on the random walk (both ends, the middle) and on tables of both signs."""
    rng = np.random.default_rng([variant.seed, 11])
    cases = []
    walk = np.array([0.0, 1 / 6, 2 / 6, 3 / 6, 4 / 6, 5 / 6, 0.0])
    for s, s_next, r, end in [(3, 4, 0.0, False), (5, 6, 1.0, True), (1, 0, 0.0, True)]:
        kind = "the random walk, leaving at an end" if end else "the random walk"
        cases.append(PredictionCase(walk, s, r, s_next, end, variant.alpha, 1.0, kind))
    for gamma in (variant.gamma, 0.0, 1.0):
        for end in (False, True):
            v = np.round(rng.normal(0, 5, 8), 2)
            s, s_next = (int(x) for x in rng.choice(8, 2, replace=False))
            r = float(rng.choice([variant.rewards.step, variant.rewards.goal, 0.0, -2.5]))
            alpha = float(rng.choice([variant.alpha, 0.5, 0.25]))
            kind = "a move that ends the episode" if end else "an ordinary move"
            cases.append(PredictionCase(v, s, r, s_next, end, alpha, gamma, kind))
    return cases


def grade_td_prediction(fn, task: str, variant: Variant) -> Grade:
    """Grade ``fn(v, s, r, s_next, terminated, alpha, gamma)`` as TD(0)'s update of V(s)."""
    deadline = time.monotonic() + TOTAL_SECONDS
    cases, answers = td_cases(variant), []
    for index, case in enumerate(cases):
        v = case.v.copy()
        args = (v, case.s, case.r, case.s_next, case.terminated, case.alpha, case.gamma)
        outcome = call(fn, args, CALL_LIMITS, deadline)
        answer = read_value(outcome, v, case.v, case.s)
        if isinstance(answer, Problem):
            return problem_grade(
                task, answer, case.describe(), f"V(s) = {_td(case):.6g}", index + 1
            )
        answers.append(answer)
    return _verdict(task, cases, answers, _td, TD_MISTAKES, PredictionCase.describe, "new V(s)")


def read_value(outcome, v: np.ndarray, before: np.ndarray, s: int) -> float | Problem:
    """The new V(s) a student's function returned or wrote into ``v`` (a copy of ``before``);
    the other entries must stay as they were."""
    if isinstance(outcome, Problem):
        return outcome
    value = outcome.value
    if isinstance(value, np.ndarray) and value.shape == v.shape:
        v = np.asarray(value, dtype=float)  # a whole new table, the functional way
        value = None
    if np.any(np.delete(v, s) != np.delete(before, s)):
        return Problem("wrong-type", "it changed V of other states: an update changes V(s) alone")
    if value is None:
        return float(v[s])
    number = _number(value)
    if number is None:
        return Problem("wrong-type", f"it returned {value!r}; return the new V(s), a number")
    return number


# -- the n-step return -----------------------------------------------------------------------


@dataclass(frozen=True)
class ReturnCase:
    """Rewards R_{t+1} ... R_{t+k}, the estimate at S_{t+k}, γ, and whether the episode ended."""

    rewards: tuple[float, ...]
    bootstrap: float
    gamma: float
    terminated: bool
    kind: str

    def describe(self) -> str:
        rewards = ", ".join(f"{r:g}" for r in self.rewards)
        return (
            f"{self.kind}: rewards = [{rewards}], bootstrap = {self.bootstrap:g}, "
            f"γ = {self.gamma:g}, terminated = {self.terminated}"
        )


def _g(case: ReturnCase, *, first=0, extra=0, end_too=False, gamma=None) -> float:
    gamma = case.gamma if gamma is None else gamma
    total = sum(gamma ** (k + first) * r for k, r in enumerate(case.rewards))
    if not case.terminated or end_too:
        total += gamma ** (len(case.rewards) + extra) * case.bootstrap
    return total


RETURN_MISTAKES = (
    Mistake(
        "it adds the bootstrap after the episode has ended",
        "When terminated is True the episode ended within these rewards: nothing follows, so "
        "the return is the discounted rewards alone.",
        lambda c: _g(c, end_too=True),
    ),
    Mistake(
        "the first reward is discounted too",
        "R_{t+1} counts in full: G = R_{t+1} + γ R_{t+2} + γ² R_{t+3} + …",
        lambda c: _g(c, first=1, extra=1),
    ),
    Mistake(
        "the bootstrap is discounted one power too little",
        "After n rewards the estimate is n steps away: it is weighted by γ^n, not γ^(n-1).",
        lambda c: _g(c, extra=-1),
    ),
    Mistake(
        "nothing is discounted",
        "Each later reward is worth γ times less than the one before it.",
        lambda c: _g(c, gamma=1.0),
    ),
)


def return_cases(variant: Variant) -> list[ReturnCase]:
    """Returns of 1 to 4 rewards, cut off (with a bootstrap) and ended, at several γ."""
    rng = np.random.default_rng([variant.seed, 12])
    step, goal = variant.rewards.step, variant.rewards.goal
    cases = [
        ReturnCase((0.0, 0.0, 1.0), 0.0, 0.95, True, "three moves to the goal"),
        ReturnCase((step, step), 8.0, variant.gamma, False, "two moves, then an estimate"),
    ]
    for gamma in (variant.gamma, 0.5, 1.0, 0.0):
        for ended in (False, True):
            n = int(rng.integers(1, 5))
            rewards = tuple(float(r) for r in rng.choice([step, 0.0, -3.0, 2.0], n))
            if ended:
                rewards = rewards[:-1] + (goal,)
            bootstrap = float(np.round(rng.normal(10, 8), 2)) or 1.0
            kind = "an episode that ends" if ended else "a return cut off after n steps"
            cases.append(ReturnCase(rewards, bootstrap, gamma, ended, kind))
    return cases


def grade_n_step_return(fn, task: str, variant: Variant) -> Grade:
    """Grade ``fn(rewards, bootstrap, gamma, terminated)`` as the n-step return."""
    deadline = time.monotonic() + TOTAL_SECONDS
    cases, answers = return_cases(variant), []
    for index, case in enumerate(cases):
        args = (list(case.rewards), case.bootstrap, case.gamma, case.terminated)
        outcome = call(fn, args, CALL_LIMITS, deadline)
        if isinstance(outcome, Problem):
            return problem_grade(task, outcome, case.describe(), f"G = {_g(case):.6g}", index + 1)
        number = _number(outcome.value)
        if number is None:
            problem = Problem("wrong-type", f"it returned {outcome.value!r}; return G, a number")
            return problem_grade(task, problem, case.describe(), f"G = {_g(case):.6g}", index + 1)
        answers.append(number)
    return _verdict(task, cases, answers, _g, RETURN_MISTAKES, ReturnCase.describe, "G")


# -- policy evaluation -----------------------------------------------------------------------


@dataclass(frozen=True)
class EvaluationCase:
    """A world, a deterministic policy (one action per state) and a discount."""

    world: GridWorld
    policy: np.ndarray
    gamma: float
    label: str

    def describe(self) -> str:
        return f"{self.label}, γ = {self.gamma:g}"


def _sweeps(case: EvaluationCase, look_ahead, sweeps: int | None = None, gamma=None):
    """Synchronous expectation backups from zeros, with ``look_ahead(Q)`` the next value."""
    world, gamma = case.world, case.gamma if gamma is None else gamma
    live = ~world.done
    q = np.zeros((world.n_states, world.n_actions))
    for _ in range(sweeps or 20_000):
        new = np.einsum(
            "sak,sak->sa",
            world.probability,
            world.reward + gamma * look_ahead(q)[world.next_state] * live,
        )
        if not np.all(np.isfinite(new)) or np.max(np.abs(new)) > 1e12:
            return None
        change, q = np.max(np.abs(new - q)), new
        if sweeps is None and change <= 1e-11:
            return q
    return q if sweeps is not None else None


def _follow(case: EvaluationCase):
    return lambda q: q[np.arange(len(case.policy)), case.policy]


EVALUATION_MISTAKES = (
    Mistake(
        "it takes the best next action: that is value iteration, not policy evaluation",
        "Q^π looks ahead with the policy's own next action: Σ p · (R + γ Q^π(s', π(s'))).",
        lambda c: value_iteration(c.world, gamma=c.gamma),
    ),
    Mistake(
        "it stops after one sweep",
        "One sweep from zeros only sees the first reward: repeat until no value changes by "
        "more than a tiny amount (say 1e-9).",
        lambda c: _sweeps(c, _follow(c), sweeps=1),
    ),
    Mistake(
        "it ignores the slip probabilities",
        "world.outcomes(s, a) lists every outcome with its probability: weigh each by it.",
        lambda c: evaluate_policy(c.world.replace(slip=0.0), c.policy, c.gamma),
    ),
)


def evaluation_cases(variant: Variant) -> list[EvaluationCase]:
    """The student's map under the greedy policy and under one that always goes right,
    slippery ground, restart pits and γ = 0."""
    world = variant.world()
    best = value_iteration(world, gamma=variant.gamma).argmax(axis=1)
    right = np.full(world.n_states, int(Action.RIGHT))
    lake = presets.load("FrozenLake4x4")
    cliff = presets.load("CliffWalking")
    return [
        EvaluationCase(world, best, variant.gamma, f"{variant.preset}, the greedy policy of Q*"),
        EvaluationCase(world, right, variant.gamma, f"{variant.preset}, always RIGHT"),
        EvaluationCase(
            lake, value_iteration(lake, gamma=0.9).argmax(axis=1), 0.9, "FrozenLake4x4 (slip 2/3)"
        ),
        EvaluationCase(
            cliff, np.full(cliff.n_states, int(Action.UP)), 0.9, "CliffWalking, always UP"
        ),
        EvaluationCase(presets.load("Walls"), right, 0.0, "Walls, always RIGHT"),
    ]


def grade_policy_evaluation(fn, task: str, variant: Variant) -> Grade:
    """Grade ``fn(world, policy, gamma)`` against the engine's exact Q^π."""
    deadline = time.monotonic() + TOTAL_SECONDS
    cases, tables = evaluation_cases(variant), []
    for index, case in enumerate(cases):
        outcome = call(
            fn, (case.world, case.policy.copy(), case.gamma), EVALUATION_LIMITS, deadline
        )
        table = outcome if isinstance(outcome, Problem) else as_table(outcome.value, case.world)
        if isinstance(table, Problem):
            return problem_grade(task, table, case.describe(), "", index + 1)
        tables.append(table)
    expected = [evaluate_policy(c.world, c.policy, c.gamma) for c in cases]

    def close(a, b, world) -> bool:
        rows = world.open_states
        return b is not None and bool(np.allclose(a[rows], b[rows], atol=TOLERANCE, rtol=0.0))

    wrong = [i for i, c in enumerate(cases) if not close(tables[i], expected[i], c.world)]
    covered = f"{len(cases)} worlds and policies: slippery ground, restart pits, γ = 0"
    if not wrong:
        return Grade(task, True, len(cases), [], f"right on all {len(cases)} worlds.", covered)
    found = [
        m
        for m in EVALUATION_MISTAKES
        if all(close(t, m.value(c), c.world) for t, c in zip(tables, cases, strict=True))
    ]
    mistake = found[0] if len(found) == 1 else None
    failures = []
    for i in wrong:
        world = cases[i].world
        error = np.where(world.open_states[:, None], np.abs(tables[i] - expected[i]), 0.0)
        s, a = np.unravel_index(int(np.argmax(error)), error.shape)
        failures.append(
            Failure(
                case=f"{cases[i].describe()}; the largest difference is at s = "
                f"{world.position(int(s))}, a = {Action(int(a)).name}",
                expected=f"Q^π(s, a) = {expected[i][s, a]:.6g}",
                got=f"Q(s, a) = {tables[i][s, a]:.6g}",
                mistake=mistake.name if mistake else None,
                explanation=mistake.explanation
                if mistake
                else "No known mistake explains every world. Work one backup through by hand "
                "with world.outcomes(s, a) and the policy's next action.",
            )
        )
    message = f"{len(wrong)} of {len(cases)} worlds get a wrong Q^π."
    return Grade(task, False, len(cases), failures, message, covered)
