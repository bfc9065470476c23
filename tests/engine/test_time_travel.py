"""Simulation.back and Simulation.move: exact undo, manual play, and common random numbers."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import qwidget as qw
from qwidget import Action, QLearner, Simulation
from qwidget.engine.world import MOVES

WORLDS = {
    "dry": lambda: qw.presets.load("Dangerous"),
    "icy": lambda: qw.presets.load("Dangerous").replace(slip=0.3),
    "restart": lambda: qw.GridWorld.from_text("....\nSXXG", pit="restart", slip=0.1),
    "noisy": lambda: qw.presets.load("Dangerous").replace(slip=0.2, rewards=qw.Rewards(noise=3.0)),
}
#: Settings that make the rules beyond one step do a lot in a 12-step episode: a buffer that
#: fills and flushes, long traces, planning with a bonus large enough to matter.
RULE_OPTIONS = {
    "n-step-sarsa": {"n_step": 3},
    "sarsa-lambda": {"lam": 0.8},
    "dyna-q": {"planning_steps": 4},
    "dyna-q+": {"planning_steps": 4, "kappa": 0.5},
}


def make(world_name="icy", method="q-learning", undo_size=400) -> Simulation:
    world = WORLDS[world_name]()
    params = {"alpha": 0.3, "gamma": 0.9, "epsilon": 0.3, "seed": 5, "epsilon_decay": 0.9}
    learner = QLearner(world.n_states, method=method, **params, **RULE_OPTIONS.get(method, {}))
    return Simulation(world, learner, max_steps=12, log_size=6, history_size=4, undo_size=undo_size)


def everything(sim: Simulation) -> dict:
    """Every field a user could notice, as plain data (the save file holds most of them)."""
    return {
        "saved": json.loads(json.dumps(sim.to_dict())),
        "log": list(sim.log),
        "last": sim.last,
        "waiting": sim.snapshot().waiting,
    }


def act(sim: Simulation, move: str | None):
    return sim.step() if move is None else sim.move(move)


ACTS = st.lists(st.sampled_from([None, None, None, "UP", "DOWN", "LEFT", "RIGHT"]), max_size=60)


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    method=st.sampled_from(list(qw.ALL_METHODS)),
    world_name=st.sampled_from(list(WORLDS)),
    warm_up=ACTS,
    undone=ACTS,
    back_in=st.lists(st.integers(1, 5), max_size=5),
)
def test_back_restores_every_field_and_the_future_repeats(
    method, world_name, warm_up, undone, back_in
):
    sim = make(world_name, method)
    for move in warm_up:
        act(sim, move)
    before = everything(sim)
    records = [act(sim, move) for move in undone]
    after = everything(sim)
    # Go back in pieces of any size, then all the way.
    left = len(undone)
    for piece in back_in:
        if piece <= left:
            sim.back(piece)
            left -= piece
    if left:
        sim.back(left)
    assert everything(sim) == before
    assert [act(sim, move) for move in undone] == records
    assert everything(sim) == after


def test_back_explains_how_far_it_can_go_and_changes_nothing():
    sim = make()
    for _ in range(5):
        sim.step()
    before = everything(sim)
    with pytest.raises(ValueError, match="cannot go back 6 steps: the history holds the last 5"):
        sim.back(6)
    with pytest.raises(ValueError, match="steps must be a positive integer, got 0"):
        sim.back(0)
    assert everything(sim) == before
    sim.train(2)  # a barrier
    with pytest.raises(ValueError, match="there is no step to undo"):
        sim.back()


@pytest.mark.parametrize(
    "barrier",
    [
        lambda sim: sim.train(1),
        lambda sim: sim.reset_all(),
        lambda sim: sim.reset_agent(),
        lambda sim: sim.toggle_cell(1, 0, "wall"),
        lambda sim: sim.set_world(sim.world.replace(slip=0.1)),
        lambda sim: sim.restore(sim.snapshot()),
        lambda sim: sim.sweep(),
    ],
)
def test_barriers_start_the_history_afresh(barrier):
    sim = make("dry")
    for _ in range(5):
        sim.step()
    assert sim.undoable == 5
    barrier(sim)
    assert sim.undoable == 0


def test_the_history_is_bounded_by_undo_size():
    sim = make(undo_size=30)
    for _ in range(100):
        sim.step()
    assert sim.undoable == 30
    sim.back(30)
    assert sim.total_steps == 70
    assert make(undo_size=0).step() and make(undo_size=0).undoable == 0


# -- manual play --------------------------------------------------------------------------------


def test_a_move_is_the_persons_and_q_learning_still_bootstraps_from_the_max():
    world = qw.GridWorld.from_text("S..\n...\n..G")
    sim = Simulation(world, QLearner(world.n_states, alpha=0.5, gamma=0.9, seed=0))
    sim.learner.q[world.state_of(1, 0)] = [1.0, 8.0, -2.0, 3.0]
    record = sim.move("right")
    assert record.choice.manual and record.action == Action.RIGHT and not record.choice.explored
    assert record.update.next_value == 8.0  # max over Q(s', ·), not the person's next move
    assert "your move: RIGHT" in record.choice.describe()
    assert "(your move)" in record.describe() and "exploit" not in record.describe()


def test_moves_draw_no_random_numbers_and_do_not_decay_epsilon():
    world = qw.GridWorld.from_text("S.G")
    sim = Simulation(world, QLearner(world.n_states, seed=1, epsilon=0.5, epsilon_decay=0.5))
    before = sim.learner.streams.drawn()
    sim.move(Action.RIGHT)
    sim.move(3)  # reaches the goal: an episode a person ended
    assert sim.episode == 1 and sim.learner.epsilon == 0.5
    assert sim.learner.streams.drawn() == before


def test_sarsas_update_waits_for_the_next_move():
    world = qw.GridWorld.from_text("S...G")
    sim = Simulation(world, QLearner(world.n_states, method="sarsa", alpha=0.5, seed=0))
    sim.learner.q[1] = [0.0, 0.0, 4.0, 2.0]
    first = sim.move("RIGHT")
    assert first.update is None and sim.learner.q[0, Action.RIGHT] == 0.0
    second = sim.move("LEFT")  # a' = LEFT: the first move learns from Q(s', LEFT) = 4
    assert second.previous_update.next_action == Action.LEFT
    assert second.previous_update.next_value == 4.0
    assert sim.learner.q[0, Action.RIGHT] == pytest.approx(0.5 * (-1 + 0.9 * 4.0))
    # An automatic step after a move completes the waiting update with its own a'.
    third = sim.step()
    assert third.previous_update is not None and third.update is not None


@pytest.mark.parametrize("action", ["NORTH", 7, -1, None, 2.5, True])
def test_a_bad_move_lists_the_actions_and_changes_nothing(action):
    sim = make()
    before = everything(sim)
    with pytest.raises(ValueError, match=r"unknown action .*the actions are UP \(0\), DOWN \(1\)"):
        sim.move(action)
    assert everything(sim) == before


# -- what happened to the move ------------------------------------------------------------------


def test_moved_and_slipped_follow_the_outcome_drawn():
    world = qw.presets.load("Simple").replace(slip=0.5)
    sim = Simulation(world, QLearner(world.n_states, seed=2, epsilon=1.0), max_steps=10_000)
    slips = 0
    for _ in range(4000):
        record = sim.step()
        dx, dy = MOVES[record.moved]
        x, y = record.position
        target = (x + dx, y + dy)
        inside = 0 <= target[0] < world.cols and 0 <= target[1] < world.rows
        assert record.next_position == (target if inside else (x, y))
        assert record.slipped == (record.moved != record.action)
        slips += record.slipped
    assert 0.45 < slips / 4000 < 0.55
    assert "slipped" in next(r for r in sim.log if r.slipped).describe()


def test_dry_ground_never_slips():
    sim = make("dry")
    assert not any(sim.step().slipped for _ in range(200))


# -- common random numbers ----------------------------------------------------------------------


def test_methods_with_one_seed_share_their_rolls_step_by_step():
    world = qw.presets.load("Simple")
    sims = {
        method: Simulation(world, QLearner(world.n_states, method=method, seed=7), max_steps=500)
        for method in ("q-learning", "sarsa", "expected-sarsa")
    }
    rolls = {method: [sim.step().choice.roll for _ in range(300)] for method, sim in sims.items()}
    # Until an episode is cut off (Sarsa then chose an a' that is never taken), the ε rolls
    # of step t are the same number for every rule: differences come from the rules.
    assert rolls["q-learning"] == rolls["expected-sarsa"]
    assert rolls["q-learning"][:50] == rolls["sarsa"][:50]


def test_a_first_release_file_loads_with_fresh_streams(tmp_path):
    sim = make()
    for _ in range(20):
        sim.step()
    data = sim.to_dict()
    data["version"] = 1
    data["learner"]["random"] = {"generator": "whatever the first release saved", "position": 3}
    path = tmp_path / "old.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    loaded = Simulation.load(path)
    assert np.array_equal(loaded.learner.q, sim.learner.q) and loaded.total_steps == 20
    fresh = QLearner(**sim.learner.config()).streams.get_state()
    assert loaded.learner.streams.get_state() == fresh


@pytest.mark.parametrize("method", list(qw.BEYOND_ONE_STEP))
def test_back_restores_what_the_rules_beyond_one_step_keep(method):
    sim = make("noisy", method)
    for _ in range(40):
        sim.step()
    learner = sim.learner
    memory, q = learner.get_state().memory, learner.q.copy()
    drawn = learner.streams.drawn()
    records = [sim.step() for _ in range(30)]
    sim.back(30)
    assert learner.get_state().memory == memory and learner.q.tobytes() == q.tobytes()
    assert learner.streams.drawn() == drawn  # Dyna's planning draws included
    assert [sim.step() for _ in range(30)] == records


def test_a_scheduled_switch_is_a_barrier():
    schedule = qw.presets.schedule("BlockingMaze")
    sim = Simulation(schedule[0][1], QLearner(54, seed=1), schedule=schedule)
    for _ in range(995):
        sim.step()
    assert sim.undoable == 995
    for _ in range(5):
        sim.step()
    assert sim.undoable == 0 and sim.last.world_changed
    sim.step()
    sim.back()
    assert sim.undoable == 0 and sim.total_steps == 1000
