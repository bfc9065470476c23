"""``GridWorld.from_gymnasium``: Gymnasium's FrozenLake and CliffWalking, model for model."""

from __future__ import annotations

import pickle
from collections import defaultdict

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")
from gymnasium.envs.toy_text.frozen_lake import generate_random_map  # noqa: E402

import qwidget as qw  # noqa: E402
from qwidget import Action  # noqa: E402
from qwidget.engine.gymnasium_maps import to_qwidget_order  # noqa: E402

# Gymnasium's action i, by the direction its documentation gives it.
FROZEN_LAKE = ["LEFT", "DOWN", "RIGHT", "UP"]
CLIFF_WALKING = ["UP", "RIGHT", "DOWN", "LEFT"]

ENVS = {
    "lake 4x4": ("FrozenLake-v1", {}, FROZEN_LAKE),
    "lake 8x8": ("FrozenLake-v1", {"map_name": "8x8"}, FROZEN_LAKE),
    "firm lake": ("FrozenLake-v1", {"is_slippery": False}, FROZEN_LAKE),
    "lake with its own rates": (
        "FrozenLake-v1",
        {"success_rate": 0.8, "reward_schedule": (10, -5, -1)},
        FROZEN_LAKE,
    ),
    "random lake": ("FrozenLake-v1", {"desc": generate_random_map(size=6, seed=4)}, FROZEN_LAKE),
    "cliff": ("CliffWalking-v1", {}, CLIFF_WALKING),
    "slippery cliff": ("CliffWalking-v1", {"is_slippery": True}, CLIFF_WALKING),
}


def merged(outcomes) -> dict[tuple[int, float, bool], float]:
    table: dict[tuple[int, float, bool], float] = defaultdict(float)
    for probability, next_state, reward, terminated in outcomes:
        table[(int(next_state), float(reward), bool(terminated))] += probability
    return dict(table)


@pytest.mark.parametrize("case", ENVS)
def test_the_transition_table_is_gymnasiums_on_every_state_the_agent_can_stand_on(case):
    env_id, options, gym_names = ENVS[case]
    env = gymnasium.make(env_id, **options)
    world = qw.GridWorld.from_gymnasium(env)
    P = env.unwrapped.P
    assert [a.name for a in world.gym_actions] == gym_names
    states = np.flatnonzero(world.open_states)
    assert len(states) > 0
    for state in states:
        for gym_action, name in enumerate(gym_names):
            ours = merged(world.outcomes(int(state), int(Action[name])))
            theirs = merged(P[int(state)][gym_action])
            assert ours.keys() == theirs.keys(), (state, name)
            for key, probability in ours.items():
                assert probability == pytest.approx(theirs[key], abs=1e-12)


def test_the_default_lake_and_cliff_are_the_presets():
    lake = qw.GridWorld.from_gymnasium(gymnasium.make("FrozenLake-v1"))
    assert lake == qw.presets.load("FrozenLake4x4")
    assert lake.slip == 2 / 3 and lake.max_steps == 100
    big = qw.GridWorld.from_gymnasium(gymnasium.make("FrozenLake8x8-v1"))
    assert big == qw.presets.load("FrozenLake8x8") and big.max_steps == 200
    cliff = qw.GridWorld.from_gymnasium(gymnasium.make("CliffWalking-v1"))
    assert cliff == qw.presets.load("CliffWalking")
    assert cliff.pit == "restart"
    assert "CliffWalking-v1" in cliff.name


def test_a_gymnasium_ordered_q_table_drives_the_environment_after_mapping():
    env = gymnasium.make("CliffWalking-v1")
    world = qw.GridWorld.from_gymnasium(env)
    q_star = qw.value_iteration(world, gamma=1.0)  # qwidget's order
    q_gym = q_star[:, [int(a) for a in world.gym_actions]]  # as a student's loop would hold it
    np.testing.assert_array_equal(to_qwidget_order(q_gym, world.gym_actions), q_star)
    state, _ = env.reset(seed=0)
    total, done = 0.0, False
    while not done:
        state, reward, terminated, truncated, _ = env.step(int(q_gym[state].argmax()))
        total, done = total + reward, terminated or truncated
    assert total == -13  # the optimal path along the cliff, in Gymnasium itself


def test_the_action_order_survives_copies_and_is_only_a_label():
    world = qw.GridWorld.from_gymnasium(gymnasium.make("FrozenLake-v1"))
    assert world.replace(slip=0.1).gym_actions == world.gym_actions
    assert pickle.loads(pickle.dumps(world)).gym_actions == world.gym_actions
    assert qw.presets.load("FrozenLake4x4").gym_actions is None
    with pytest.raises(AttributeError, match="cannot be changed"):
        world.gym_actions = None


@pytest.mark.parametrize("order", [(0, 1, 2), (0, 0, 1, 2), ("up", 1, 2, 3), 5])
def test_bad_action_orders_are_refused(order):
    with pytest.raises(ValueError, match="gym_actions must list each of Action.UP"):
        qw.GridWorld.from_text("SG", gym_actions=order)


@pytest.mark.filterwarnings("ignore:.*Taxi")
def test_other_environments_are_refused_by_name():
    with pytest.raises(ValueError, match="FrozenLake and CliffWalking.*got TaxiEnv"):
        qw.GridWorld.from_gymnasium(gymnasium.make("Taxi"))


def test_qwidgets_own_environment_gives_its_world():
    from qwidget.gym import GridWorldEnv

    world = qw.presets.load("Maze")
    assert qw.GridWorld.from_gymnasium(gymnasium.make("qwidget/GridWorld-v0", world=world)) is world
    assert qw.GridWorld.from_gymnasium(GridWorldEnv(world)) is world


def test_a_lake_with_two_starts_is_refused():
    with pytest.raises(ValueError, match="start"):
        qw.GridWorld.from_gymnasium(gymnasium.make("FrozenLake-v1", desc=["SF", "SG"]))


def test_to_qwidget_order_checks_the_shape():
    with pytest.raises(ValueError, match=r"q must have shape \(n_states, 4\), got \(3, 3\)"):
        to_qwidget_order(np.zeros((3, 3)), tuple(Action))
