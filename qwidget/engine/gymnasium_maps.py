"""Worlds from Gymnasium's FrozenLake and CliffWalking, and their action order.

``GridWorld.from_gymnasium(env)`` reads the environment's map and rules and builds the same
world in qwidget's terms; the model it builds is checked against the environment's own ``P``
before it is returned, so a world that differs from the environment is never handed out.

Gymnasium numbers the actions differently in each environment (FrozenLake: left, down, right,
up; CliffWalking: up, right, down, left) and neither as qwidget does (up, down, left, right).
The world remembers the environment's order as ``world.gym_actions``: ``gym_actions[i]`` is the
qwidget ``Action`` that Gymnasium calls ``i``. ``to_qwidget_order(q, world.gym_actions)`` turns
a Q table a student filled in Gymnasium's order into qwidget's.

Nothing here imports Gymnasium: the environment is read through its attributes.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Sequence
from fractions import Fraction

import numpy as np

from .world import Action, GridWorld, Rewards

__all__ = [
    "CLIFF_WALKING_ACTIONS",
    "FROZEN_LAKE_ACTIONS",
    "check_gym_actions",
    "to_qwidget_order",
    "world_from_gymnasium",
]

#: FrozenLake's actions 0, 1, 2, 3 as qwidget's.
FROZEN_LAKE_ACTIONS = (Action.LEFT, Action.DOWN, Action.RIGHT, Action.UP)
#: CliffWalking's actions 0, 1, 2, 3 as qwidget's.
CLIFF_WALKING_ACTIONS = (Action.UP, Action.RIGHT, Action.DOWN, Action.LEFT)

# Gymnasium's CliffWalking rules: every move costs 1 (the last, into the goal, too); the cliff
# costs 100 and sends the agent back to the start without ending the episode.
_CLIFF_REWARDS = Rewards(step=-1, wall=-1, pit=-100, goal=-1)
# FrozenLake's default reward_schedule: goal, hole, frozen.
_LAKE_SCHEDULE = (1, 0, 0)


def check_gym_actions(gym_actions: object) -> tuple[Action, ...]:
    """``gym_actions`` as a tuple of the four ``Action`` members, each once.

    Raises
    ------
    ValueError
        If it is not an ordering of UP, DOWN, LEFT and RIGHT.
    """
    try:
        order = tuple(Action(int(a)) for a in gym_actions)  # type: ignore[union-attr]
    except (TypeError, ValueError):
        order = ()
    if sorted(order) != list(Action):
        raise ValueError(
            "gym_actions must list each of Action.UP, DOWN, LEFT, RIGHT once, in the "
            f"environment's order, got {gym_actions!r}"
        )
    return order


def to_qwidget_order(q: np.ndarray, gym_actions: Sequence[Action]) -> np.ndarray:
    """A ``(n_states, 4)`` table in Gymnasium's action order, reordered to qwidget's.

    Parameters
    ----------
    q : array of shape (n_states, 4)
        Column ``i`` holds the values of Gymnasium's action ``i``.
    gym_actions : sequence of Action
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
    order = check_gym_actions(gym_actions)
    table = np.asarray(q)
    if table.ndim != 2 or table.shape[1] != len(Action):
        raise ValueError(f"q must have shape (n_states, 4), got {table.shape}")
    ours = np.empty_like(table)
    ours[:, [int(a) for a in order]] = table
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


def _frozen_lake(env, unwrapped) -> tuple[GridWorld, tuple[Action, ...]]:
    # A map with several starts is Gymnasium's (it picks one at random), not qwidget's: the
    # world's check names it.
    rows = ["".join(c.decode() for c in row) for row in np.asarray(unwrapped.desc)]
    goal, hole, frozen = _lake_rewards(rows, unwrapped.P)
    start = "".join(rows).index("S")
    name, limit = _name_and_limit(env, "FrozenLake")
    world = GridWorld.from_text(
        "\n".join(rows),
        rewards=Rewards(step=frozen, wall=frozen, pit=hole, goal=goal),
        slip=_slip(unwrapped.P, start),
        pit="terminal",
        name=name,
        max_steps=limit,
        gym_actions=FROZEN_LAKE_ACTIONS,
    )
    return world, FROZEN_LAKE_ACTIONS


def _cliff_walking(env, unwrapped) -> tuple[GridWorld, tuple[Action, ...]]:
    cliff = np.asarray(unwrapped._cliff, dtype=bool)
    grid = np.where(cliff, "X", ".").astype("<U1")
    grid.ravel()[int(unwrapped.start_state_index)] = "S"
    grid[-1, -1] = "G"  # Gymnasium's goal: the bottom-right corner
    name, limit = _name_and_limit(env, "CliffWalking")
    world = GridWorld.from_text(
        "\n".join("".join(row) for row in grid),
        rewards=_CLIFF_REWARDS,
        slip=_slip(unwrapped.P, int(unwrapped.start_state_index)),
        pit="restart",
        name=name,
        max_steps=limit,
        gym_actions=CLIFF_WALKING_ACTIONS,
    )
    return world, CLIFF_WALKING_ACTIONS


def _merged(outcomes) -> dict[tuple[int, float, bool], float]:
    table: dict[tuple[int, float, bool], float] = defaultdict(float)
    for probability, next_state, reward, terminated in outcomes:
        if probability > 0:
            table[(int(next_state), float(reward), bool(terminated))] += float(probability)
    return table


def _differences(world: GridWorld, P, order: tuple[Action, ...]) -> list[str]:
    """Where the world's model and the environment's ``P`` disagree, on the open states."""
    found = []
    for state in np.flatnonzero(world.open_states):
        for gym_action, action in enumerate(order):
            ours = _merged(world.outcomes(int(state), int(action)))
            theirs = _merged(P[int(state)][gym_action])
            same = ours.keys() == theirs.keys() and all(
                abs(ours[key] - theirs[key]) <= 1e-9 for key in ours
            )
            if not same:
                found.append(
                    f"state {state}, action {gym_action}: ours {dict(ours)}, P {dict(theirs)}"
                )
    return found


def world_from_gymnasium(env) -> GridWorld:
    """The qwidget world of a Gymnasium FrozenLake or CliffWalking environment.

    Parameters
    ----------
    env : gymnasium.Env
        ``gymnasium.make("FrozenLake-v1", ...)`` (any map, slippery or not, any
        ``success_rate`` and ``reward_schedule``) or ``gymnasium.make("CliffWalking-v1", ...)``
        (slippery or not), wrapped or not. qwidget's own ``qwidget.gym.GridWorldEnv`` gives
        back its world.

    Returns
    -------
    GridWorld
        The same map and rules; its ``P`` equals the environment's after mapping the actions
        (``world.gym_actions``), up to float rounding, on every state the agent can stand on.
        ``max_steps`` is the environment's time limit, if it has one.

    Raises
    ------
    ValueError
        If ``env`` is neither environment, or its model is one qwidget's rules cannot
        reproduce (the message names the first states that differ).
    """
    unwrapped = getattr(env, "unwrapped", env)
    kind = type(unwrapped).__name__
    if kind == "GridWorldEnv" and isinstance(getattr(unwrapped, "world", None), GridWorld):
        return unwrapped.world  # qwidget's own environment: already a world, in qwidget's order
    if kind == "FrozenLakeEnv" and hasattr(unwrapped, "desc"):
        world, order = _frozen_lake(env, unwrapped)
    elif kind == "CliffWalkingEnv" and hasattr(unwrapped, "_cliff"):
        world, order = _cliff_walking(env, unwrapped)
    else:
        raise ValueError(
            "GridWorld.from_gymnasium reads Gymnasium's FrozenLake and CliffWalking "
            f"(gymnasium.make('FrozenLake-v1'), gymnasium.make('CliffWalking-v1')), got {kind}"
        )
    differences = _differences(world, unwrapped.P, order)
    if differences:
        raise ValueError(
            f"this {kind} has rules qwidget cannot reproduce; first differences: "
            + "; ".join(differences[:3])
        )
    return world
