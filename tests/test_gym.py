"""The Gymnasium adapter: API conformance, determinism, and dynamics equal to the world's."""

from __future__ import annotations

import importlib
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")
from gymnasium.utils.env_checker import check_env  # noqa: E402

import qwidget as qw  # noqa: E402
from qwidget import Action, Cell  # noqa: E402
from qwidget.gym import CELL_PIXELS, DEFAULT_PRESET, ENV_ID, PRESET_IDS, GridWorldEnv  # noqa: E402

UP, DOWN, LEFT, RIGHT = Action.UP, Action.DOWN, Action.LEFT, Action.RIGHT
# qwidget's action -> Gymnasium's, for each of its toy-text environments.
TO_CLIFF_WALKING = {UP: 0, RIGHT: 1, DOWN: 2, LEFT: 3}
TO_FROZEN_LAKE = {LEFT: 0, DOWN: 1, RIGHT: 2, UP: 3}
FROM_DESC = {b"S": Cell.START, b"F": Cell.EMPTY, b"H": Cell.PIT, b"G": Cell.GOAL}


def merged(outcomes) -> dict[tuple[int, float, bool], float]:
    """Outcomes as {(next_state, reward, terminated): probability}, equal ones added up."""
    table: dict[tuple[int, float, bool], float] = defaultdict(float)
    for probability, next_state, reward, terminated in outcomes:
        table[(int(next_state), float(reward), bool(terminated))] += probability
    return dict(table)


def assert_same_distribution(ours, theirs) -> None:
    ours, theirs = merged(ours), merged(theirs)
    assert ours.keys() == theirs.keys()
    for key, probability in ours.items():
        assert probability == pytest.approx(theirs[key])


@pytest.mark.parametrize("render_mode", [None, "ansi", "rgb_array"])
@pytest.mark.parametrize("preset", ["Simple", "Cliff", "CliffWalking", "FrozenLake4x4"])
def test_check_env_passes(preset, render_mode, recwarn):
    env = GridWorldEnv(qw.presets.load(preset), render_mode=render_mode, max_steps=50)
    check_env(env, skip_render_check=True)
    # Made through the registry, so that the checker can try every render mode too.
    made = gymnasium.make(ENV_ID, world=qw.presets.load(preset), render_mode=render_mode)
    check_env(made.unwrapped)
    assert isinstance(made.unwrapped, GridWorldEnv)
    assert [str(w.message) for w in recwarn] == []


def test_spaces_and_start():
    world = qw.presets.load("CliffWalking")
    env = GridWorldEnv(world)
    assert env.observation_space == gymnasium.spaces.Discrete(48)
    assert env.action_space == gymnasium.spaces.Discrete(4)
    assert env.reset(seed=0) == (world.start, {"prob": 1.0})
    assert world.start == 36


def test_the_docstring_names_the_action_order_and_its_sections():
    doc = GridWorldEnv.__doc__
    for section in (
        "Description",
        "Action Space",
        "Observation Space",
        "Starting State",
        "Reward",
        "Episode End",
        "Arguments",
    ):
        assert f"## {section}" in doc
    assert "0: up" in doc and "1: down" in doc and "2: left" in doc and "3: right" in doc


@pytest.mark.parametrize("preset", qw.presets.names())
def test_p_is_the_worlds_outcomes(preset):
    world = qw.presets.load(preset)
    env = GridWorldEnv(world)
    assert sorted(env.P) == list(range(world.n_states))
    for state in range(world.n_states):
        assert sorted(env.P[state]) == [0, 1, 2, 3]
        for action in Action:
            assert env.P[state][action] == world.outcomes(state, action)


def test_p_and_step_pay_the_cells_own_rewards():
    # BridgeGrid: the left exit pays its own +1, the right one the goal's +10.
    world = qw.presets.load("BridgeGrid")
    env = GridWorldEnv(world)
    check_env(env, skip_render_check=True)
    left_exit, right_exit = world.state_of(0, 1), world.state_of(6, 1)
    above, below = world.state_of(1, 0), world.state_of(1, 2)
    assert merged(env.P[world.start][LEFT]) == pytest.approx(
        {(left_exit, 1.0, True): 0.8, (above, -100.0, True): 0.1, (below, -100.0, True): 0.1}
    )
    assert merged(env.P[world.state_of(5, 1)][RIGHT])[(right_exit, 10.0, True)] == 0.8
    deterministic = GridWorldEnv(world.replace(slip=0.0))
    deterministic.reset(seed=0)
    assert deterministic.step(LEFT) == (left_exit, 1.0, True, False, {"prob": 1.0})


@pytest.mark.parametrize("preset", ["FrozenLake8x8", "CliffWalking"])
def test_steps_are_the_worlds_steps_with_the_envs_generator(preset):
    world = qw.presets.load(preset).with_rules(slip=0.3)
    env = GridWorldEnv(world)
    env.reset(seed=7)
    rng = np.random.default_rng(7)  # what Gymnasium's np_random(7) is
    actions = np.random.default_rng(0).integers(0, 4, size=300)
    state = world.start
    for action in actions:
        expected = world.step(state, int(action), rng)
        observation, reward, terminated, truncated, info = env.step(action)
        assert (observation, reward, terminated) == expected
        assert not truncated
        assert info["prob"] == merged(env.P[state][int(action)])[expected]
        state = observation
        if terminated:
            env.reset()
            state = world.start


def rollout(env, seed, actions):
    trajectory = [env.reset(seed=seed)]
    for action in actions:
        step = env.step(action)
        trajectory.append(step)
        if step[2] or step[3]:
            trajectory.append(env.reset())
    return trajectory


def test_a_seeded_rollout_is_deterministic():
    env = GridWorldEnv(qw.presets.load("FrozenLake8x8"), max_steps=40)
    actions = np.random.default_rng(1).integers(0, 4, size=400).tolist()
    first = rollout(env, 123, actions)
    assert rollout(env, 123, actions) == first
    assert (
        rollout(GridWorldEnv(qw.presets.load("FrozenLake8x8"), max_steps=40), 123, actions) == first
    )
    assert rollout(env, 124, actions) != first


def test_slip_frequencies_follow_p():
    world = qw.presets.load("FrozenLake4x4")
    env = GridWorldEnv(world)
    env.reset(seed=3)
    counts: dict[int, int] = defaultdict(int)
    draws = 6000
    for _ in range(draws):
        env.s = world.state_of(2, 2)
        counts[env.step(DOWN)[0]] += 1
    expected = {s2: p for p, s2, _, _ in env.P[world.state_of(2, 2)][DOWN]}
    assert counts.keys() == expected.keys()
    for state, probability in expected.items():
        assert abs(counts[state] / draws - probability) < 5 * np.sqrt(probability / draws)


def test_same_returns_as_gymnasiums_cliff_walking():
    ours = GridWorldEnv(qw.presets.load("CliffWalking"))
    theirs = gymnasium.make("CliffWalking-v1").unwrapped
    rng = np.random.default_rng(5)
    for episode in range(20):
        assert ours.reset(seed=episode)[0] == theirs.reset(seed=episode)[0]
        our_return = their_return = 0.0
        for _ in range(300):
            action = int(rng.integers(0, 4))
            a = ours.step(action)
            b = theirs.step(TO_CLIFF_WALKING[action])
            assert a[:3] == b[:3]
            our_return += a[1]
            their_return += b[1]
            if a[2]:
                break
        assert our_return == their_return


def test_cliff_walking_model_matches_gymnasium():
    world = qw.presets.load("CliffWalking")
    env, theirs = GridWorldEnv(world), gymnasium.make("CliffWalking-v1").unwrapped
    # The agent never stands on the cliff or the goal; compare every state it can be in.
    for state in filter(world.is_open, range(world.n_states)):
        for action in Action:
            assert_same_distribution(
                env.P[state][action], theirs.P[state][TO_CLIFF_WALKING[action]]
            )


@pytest.mark.parametrize(
    ("preset", "map_name"), [("FrozenLake4x4", "4x4"), ("FrozenLake8x8", "8x8")]
)
def test_frozen_lake_layout_and_model_match_gymnasium(preset, map_name):
    world = qw.presets.load(preset)
    theirs = gymnasium.make("FrozenLake-v1", map_name=map_name).unwrapped
    layout = [[FROM_DESC[c] for c in row] for row in theirs.desc]
    assert world.cells.tolist() == layout
    for state in range(world.n_states):
        for action in Action:
            assert_same_distribution(
                env_p(world)[state][action], theirs.P[state][TO_FROZEN_LAKE[action]]
            )


def env_p(world):
    return GridWorldEnv(world).P


# -- truncation and pits ----------------------------------------------------------------------


def test_max_steps_truncates():
    env = GridWorldEnv(qw.presets.load("Simple"), max_steps=3)
    env.reset(seed=0)
    results = [env.step(UP) for _ in range(3)]
    assert [r[3] for r in results] == [False, False, True]
    assert not any(r[2] for r in results)
    assert results[0][1] == -5.0
    env.reset()
    assert env.step(UP)[3] is False


def test_without_max_steps_nothing_truncates():
    env = GridWorldEnv(qw.presets.load("Simple"))
    env.reset(seed=0)
    assert not any(env.step(UP)[3] for _ in range(500))


def test_a_restart_pit_sends_the_agent_back_without_ending():
    env = GridWorldEnv(qw.presets.load("CliffWalking"))
    env.reset(seed=0)
    assert env.step(RIGHT) == (36, -100.0, False, False, {"prob": 1.0})


def test_the_goal_terminates():
    env = GridWorldEnv(qw.GridWorld.from_text("S.G"))
    env.reset(seed=0)
    assert env.step(RIGHT)[:3] == (1, -1.0, False)
    assert env.step(RIGHT)[:3] == (2, 100.0, True)


# -- rendering --------------------------------------------------------------------------------


def test_ansi_shows_the_agent_as_a():
    env = GridWorldEnv(qw.GridWorld.from_text("S.#\n.XG"), render_mode="ansi")
    env.reset(seed=0)
    assert env.render() == "A.#\n.XG\n"
    env.step(RIGHT)
    assert env.render() == "SA#\n.XG\n"


def test_rgb_array_paints_cells_and_agent():
    from qwidget.widget.scene import CELL_RGB

    world = qw.GridWorld.from_text("S.#\n.XG")
    env = GridWorldEnv(world, render_mode="rgb_array")
    env.reset(seed=0)
    image = env.render()
    assert image.shape == (2 * CELL_PIXELS, 3 * CELL_PIXELS, 3) and image.dtype == np.uint8

    def pixel(x, y, dx=4, dy=4):
        return tuple(image[y * CELL_PIXELS + dy, x * CELL_PIXELS + dx])

    for (x, y), cell in {(1, 0): Cell.EMPTY, (2, 0): Cell.WALL, (1, 1): Cell.PIT}.items():
        assert pixel(x, y) == CELL_RGB[cell]
    assert pixel(2, 1) == CELL_RGB[Cell.GOAL]
    centre = CELL_PIXELS // 2
    assert pixel(0, 0, centre, centre) != CELL_RGB[Cell.START]  # the agent stands there
    assert pixel(0, 0) == CELL_RGB[Cell.START]
    env.step(DOWN)
    moved = env.render()
    assert tuple(moved[centre, centre]) == CELL_RGB[Cell.START]
    assert tuple(moved[CELL_PIXELS + centre, centre]) == pixel(0, 0, centre, centre)


def test_render_without_a_mode_warns_and_returns_none():
    env = GridWorldEnv(qw.presets.load("Simple"))
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert env.render() is None
    env.close()


# -- validation and the optional import --------------------------------------------------------


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"world": "Simple"}, "world must be a qwidget.GridWorld"),
        ({"render_mode": "human"}, "render_mode must be None or one of 'ansi', 'rgb_array'"),
        ({"max_steps": 0}, "max_steps must be a positive integer or None, got 0"),
        ({"max_steps": 2.5}, "max_steps must be a positive integer or None"),
    ],
)
def test_bad_arguments(options, message):
    with pytest.raises(ValueError, match=message):
        GridWorldEnv(**({"world": qw.presets.load("Simple")} | options))


@pytest.mark.parametrize("action", [4, -1, 1.5, "up"])
def test_bad_actions(action):
    env = GridWorldEnv(qw.presets.load("Simple"))
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action must be 0 \(up\), 1 \(down\), 2 \(left\)"):
        env.step(action)
    assert env.s == env.world.start


def test_missing_gymnasium_names_the_extra(monkeypatch):
    monkeypatch.delitem(sys.modules, "qwidget.gym")
    monkeypatch.setitem(sys.modules, "gymnasium", None)
    with pytest.raises(ImportError, match=r"pip install qwidget\[gym\]"):
        importlib.import_module("qwidget.gym")


def test_qwidget_itself_does_not_import_gymnasium():
    import subprocess

    code = "import sys, qwidget; print('gymnasium' in sys.modules, 'qwidget.gym' in sys.modules)"
    root = Path(__file__).resolve().parents[1]
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=root
    )
    assert result.stdout.split() == ["False", "False"]


# -- the ids, the way Gymnasium's users call them ----------------------------------------------


def test_a_fresh_interpreter_makes_a_preset_from_the_module_name_alone():
    # Gymnasium imports the module before the colon; nothing else imports qwidget.
    code = (
        "import sys, gymnasium\n"
        "env = gymnasium.make('qwidget.gym:qwidget/Cliff-v0')\n"
        "print(env.spec.id, env.spec.max_episode_steps, env.unwrapped.world.to_text() == "
        "__import__('qwidget').presets.load('Cliff').to_text(), 'qwidget.gym' in sys.modules)\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    )
    assert result.stdout.split() == ["qwidget/Cliff-v0", "100", "True", "True"]


@pytest.mark.parametrize("preset", qw.presets.names())
def test_every_preset_has_its_own_id_with_its_own_time_limit(preset):
    env_id = PRESET_IDS[preset]
    assert env_id == f"qwidget/{preset}-v0"
    env = gymnasium.make(env_id)
    assert env.spec.max_episode_steps == qw.presets.load(preset).max_steps
    assert env.unwrapped.world.to_text() == qw.presets.load(preset).to_text()
    assert env.unwrapped.max_steps is None  # Gymnasium's TimeLimit truncates, not the env


def test_the_time_limit_truncates_at_the_presets_max_steps():
    env = gymnasium.make("qwidget/CliffWalking-v0")  # 1000 steps, pits send back to the start
    env.reset(seed=0)
    steps, truncated = 0, False
    while not truncated:
        _, _, terminated, truncated, _ = env.step(int(UP))  # bump the top edge for ever
        steps += 1
        assert not terminated
    assert steps == 1000


def test_gridworld_id_takes_a_preset_a_world_or_nothing():
    by_name = gymnasium.make(ENV_ID, preset="FrozenLake8x8").unwrapped.world
    assert by_name.to_text() == qw.presets.load("FrozenLake8x8").to_text()
    assert by_name.slip == pytest.approx(2 / 3)
    world = qw.GridWorld.from_text("S.\n.G")
    assert gymnasium.make(ENV_ID, world=world).unwrapped.world is world
    default = gymnasium.make(ENV_ID).unwrapped.world
    assert default.to_text() == qw.presets.load(DEFAULT_PRESET).to_text()


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"preset": "Nowhere"}, "Nowhere"),
        ({"preset": "Simple", "world": qw.presets.load("Maze")}, "world= or preset=, not both"),
    ],
)
def test_bad_preset_arguments(options, message):
    with pytest.raises(ValueError, match=message):
        gymnasium.make(ENV_ID, **options)


def test_record_episode_statistics_counts_our_episodes():
    env = gymnasium.wrappers.RecordEpisodeStatistics(gymnasium.make("qwidget/Cliff-v0"))
    env.action_space.seed(3)
    env.reset(seed=3)
    total, length, done = 0.0, 0, False
    while not done:
        _, reward, terminated, truncated, info = env.step(env.action_space.sample())
        total, length, done = total + reward, length + 1, terminated or truncated
    assert info["episode"]["r"] == pytest.approx(total)
    assert info["episode"]["l"] == length


def test_sync_vector_env_runs_several_seeded_copies():
    def make():
        return gymnasium.make("qwidget/FrozenLake4x4-v0")

    def rollout():
        envs = gymnasium.vector.SyncVectorEnv([make, make, make])
        observations, _ = envs.reset(seed=7)
        seen = [observations]
        for _ in range(30):
            observations, rewards, terminated, truncated, _ = envs.step(np.array([1, 3, 1]))
            seen.append(observations)
        envs.close()
        return np.array(seen)

    first = rollout()
    assert first.shape == (31, 3)
    assert (first[0] == qw.presets.load("FrozenLake4x4").start).all()
    np.testing.assert_array_equal(first, rollout())  # seeded: the same slips again
    # Copies 0 and 2 take the same actions, yet each slips its own way (seeds 7 and 9).
    assert (first[:, 0] != first[:, 2]).any()
