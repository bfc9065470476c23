"""Worlds from Gymnasium's FrozenLake and CliffWalking, and their action order.

``GridWorld.from_gymnasium(env)`` reads the environment's map and rules here
(:func:`read_gymnasium`, a plain :class:`GymnasiumMap`), builds the world, and checks the world's
model against the environment's own ``P`` (:func:`model_differences`) before returning it, so a
world that differs from the environment is never handed out. This module stands below
``world.py`` (it imports no engine module), so the world can use it.

Gymnasium numbers the actions differently in each environment (FrozenLake: left, down, right,
up; CliffWalking: up, right, down, left) and neither as qwidget does (up, down, left, right).
The world remembers the environment's order as ``world.gym_actions``: ``gym_actions[i]`` is the
qwidget ``Action`` that Gymnasium calls ``i``. ``to_qwidget_order(q, world.gym_actions)`` turns
a Q table a student filled in Gymnasium's order into qwidget's.

Nothing here imports Gymnasium: the environment is read through its attributes. Actions are
qwidget's numbers (up 0, down 1, left 2, right 3).
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import numpy as np

__all__ = [
    "CLIFF_WALKING_ACTIONS",
    "FROZEN_LAKE_ACTIONS",
    "GymnasiumMap",
    "model_differences",
    "read_gymnasium",
    "to_qwidget_order",
]

_UP, _DOWN, _LEFT, _RIGHT = range(4)  # qwidget's Action numbers
#: FrozenLake's actions 0, 1, 2, 3 (left, down, right, up) as qwidget's action numbers.
FROZEN_LAKE_ACTIONS = (_LEFT, _DOWN, _RIGHT, _UP)
#: CliffWalking's actions 0, 1, 2, 3 (up, right, down, left) as qwidget's action numbers.
CLIFF_WALKING_ACTIONS = (_UP, _RIGHT, _DOWN, _LEFT)

# Gymnasium's CliffWalking rules: every move costs 1 (the last, into the goal, too); the cliff
# costs 100 and sends the agent back to the start without ending the episode.
_CLIFF_REWARDS = {"step": -1.0, "wall": -1.0, "pit": -100.0, "goal": -1.0}


@dataclass(frozen=True)
class GymnasiumMap:
    """What ``GridWorld.from_gymnasium`` builds a world from: the map, rules and model read."""

    text: str
    rewards: dict[str, float]
    slip: float
    pit: str
    name: str
    max_steps: int | None
    gym_actions: tuple[int, ...]
    P: Any


# FrozenLake's default reward_schedule: goal, hole, frozen.
_LAKE_SCHEDULE = (1, 0, 0)


def to_qwidget_order(q: np.ndarray, gym_actions: Sequence[int]) -> np.ndarray:
    """A ``(n_states, 4)`` table in Gymnasium's action order, reordered to qwidget's.

    Parameters
    ----------
    q : array of shape (n_states, 4)
        Column ``i`` holds the values of Gymnasium's action ``i``.
    gym_actions : sequence of Action or int
        ``world.gym_actions`` of a world made by ``GridWorld.from_gymnasium``.

    Returns
    -------
    numpy.ndarray
        A new table whose column ``Action.UP`` holds the values of going up, and so on.

    Raises
    ------
    ValueError
        If ``q`` does not have four columns, or ``gym_actions`` is not an ordering of them.
    """
    order = [int(a) for a in gym_actions]
    if sorted(order) != list(range(4)):
        raise ValueError(f"gym_actions must order the four actions, got {gym_actions!r}")
    table = np.asarray(q)
    if table.ndim != 2 or table.shape[1] != 4:
        raise ValueError(f"q must have shape (n_states, 4), got {table.shape}")
    ours = np.empty_like(table)
    ours[:, order] = table
    return ours


def _slip(P, state: int) -> float:
    """The slip of the environment's model, read at one state where the agent can move.

    Both environments list a slippery move as the outcomes of actions ``a - 1``, ``a``,
    ``a + 1`` (the intended one in the middle) and a firm one as a single outcome.
    """
    outcomes = P[state][0]
    if len(outcomes) == 1:
        return 0.0
    if len(outcomes) == 3:
        slip = 1.0 - float(outcomes[1][0])
        # 1 - 1/3 is not the float 2/3: take the simple fraction it rounds from, so the
        # default lake equals the FrozenLake4x4 preset.
        simple = float(Fraction(slip).limit_denominator(1000))
        return simple if abs(simple - slip) < 1e-12 else slip
    raise ValueError(f"an unexpected model: P[{state}][0] has {len(outcomes)} outcomes")


def _name_and_limit(env, fallback: str) -> tuple[str, int | None]:
    spec = getattr(env, "spec", None)
    name = getattr(spec, "id", None) or fallback
    limit = getattr(spec, "max_episode_steps", None)
    return f"{name} (Gymnasium)", limit


def _lake_rewards(rows: list[str], P) -> tuple[float, float, float]:
    """FrozenLake's (goal, hole, frozen) rewards, read from ``P`` by the letter entered.

    Its ``reward_schedule`` is not kept on the environment, so ``P`` is the only record. A
    letter never entered keeps the default schedule's reward.
    """
    letters = "".join(rows)
    paid = dict(zip("GHF", _LAKE_SCHEDULE, strict=True))
    for state, letter in enumerate(letters):
        if letter in "GH":
            continue
        for outcomes in P[state].values():
            for probability, next_state, reward, _ in outcomes:
                if probability > 0:
                    entered = letters[int(next_state)]
                    paid["F" if entered in "SF" else entered] = float(reward)
    return paid["G"], paid["H"], paid["F"]


def _frozen_lake(env, unwrapped) -> GymnasiumMap:
    # A map with several starts is Gymnasium's (it picks one at random), not qwidget's: the
    # world's check names it.
    rows = ["".join(c.decode() for c in row) for row in np.asarray(unwrapped.desc)]
    goal, hole, frozen = _lake_rewards(rows, unwrapped.P)
    start = "".join(rows).index("S")
    name, limit = _name_and_limit(env, "FrozenLake")
    return GymnasiumMap(
        text="\n".join(rows),
        rewards={"step": frozen, "wall": frozen, "pit": hole, "goal": goal},
        slip=_slip(unwrapped.P, start),
        pit="terminal",
        name=name,
        max_steps=limit,
        gym_actions=FROZEN_LAKE_ACTIONS,
        P=unwrapped.P,
    )


def _cliff_walking(env, unwrapped) -> GymnasiumMap:
    cliff = np.asarray(unwrapped._cliff, dtype=bool)
    grid = np.where(cliff, "X", ".").astype("<U1")
    grid.ravel()[int(unwrapped.start_state_index)] = "S"
    grid[-1, -1] = "G"  # Gymnasium's goal: the bottom-right corner
    name, limit = _name_and_limit(env, "CliffWalking")
    return GymnasiumMap(
        text="\n".join("".join(row) for row in grid),
        rewards=dict(_CLIFF_REWARDS),
        slip=_slip(unwrapped.P, int(unwrapped.start_state_index)),
        pit="restart",
        name=name,
        max_steps=limit,
        gym_actions=CLIFF_WALKING_ACTIONS,
        P=unwrapped.P,
    )


def _merged(outcomes) -> dict[tuple[int, float, bool], float]:
    table: dict[tuple[int, float, bool], float] = defaultdict(float)
    for probability, next_state, reward, terminated in outcomes:
        if probability > 0:
            table[(int(next_state), float(reward), bool(terminated))] += float(probability)
    return table


def model_differences(world, P, gym_actions: Sequence[int]) -> list[str]:
    """Where a world's model and an environment's ``P`` disagree, on the states with values.

    Parameters
    ----------
    world : GridWorld
        Read through ``open_states`` and ``outcomes`` only.
    P : dict
        Gymnasium's ``P[state][action]``: lists of ``(probability, next_state, reward,
        terminated)``, with the environment's action numbers.
    gym_actions : sequence of int
        ``gym_actions[i]`` is qwidget's action for the environment's action ``i``.

    Returns
    -------
    list of str
        One line per state and action that differ (empty when the models agree up to 1e-9).
    """
    order = [int(a) for a in gym_actions]
    found = []
    for state in np.flatnonzero(world.open_states):
        for gym_action, action in enumerate(order):
            ours = _merged(world.outcomes(int(state), action))
            theirs = _merged(P[int(state)][gym_action])
            same = ours.keys() == theirs.keys() and all(
                abs(ours[key] - theirs[key]) <= 1e-9 for key in ours
            )
            if not same:
                found.append(
                    f"state {state}, action {gym_action}: ours {dict(ours)}, P {dict(theirs)}"
                )
    return found


def read_gymnasium(env):
    """The map, rules and model of a Gymnasium FrozenLake or CliffWalking environment.

    Parameters
    ----------
    env : gymnasium.Env
        ``gymnasium.make("FrozenLake-v1", ...)`` (any map, slippery or not, any
        ``success_rate`` and ``reward_schedule``) or ``gymnasium.make("CliffWalking-v1", ...)``
        (slippery or not), wrapped or not. qwidget's own ``qwidget.gym.GridWorldEnv`` gives
        back its world.

    Returns
    -------
    GymnasiumMap or GridWorld
        What to build the world from (``max_steps`` is the environment's time limit, if it
        has one); for qwidget's own environment, its world.

    Raises
    ------
    ValueError
        If ``env`` is neither environment.
    """
    unwrapped = getattr(env, "unwrapped", env)
    kind = type(unwrapped).__name__
    if kind == "GridWorldEnv" and hasattr(getattr(unwrapped, "world", None), "outcomes"):
        return unwrapped.world  # qwidget's own environment: already a world, in qwidget's order
    if kind == "FrozenLakeEnv" and hasattr(unwrapped, "desc"):
        return _frozen_lake(env, unwrapped)
    if kind == "CliffWalkingEnv" and hasattr(unwrapped, "_cliff"):
        return _cliff_walking(env, unwrapped)
    raise ValueError(
        "GridWorld.from_gymnasium reads Gymnasium's FrozenLake and CliffWalking "
        f"(gymnasium.make('FrozenLake-v1'), gymnasium.make('CliffWalking-v1')), got {kind}"
    )
