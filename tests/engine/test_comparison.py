"""Comparison: methods side by side with common random numbers, and many seeded runs."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

import qwidget as qw
from qwidget.engine.comparison import Comparison, Repeat, greedy_route

CLIFF_ARGS = dict(alpha=0.5, gamma=1.0, epsilon=0.1, seed=0)


@pytest.fixture(scope="module")
def cliff() -> qw.GridWorld:
    return qw.presets.load("CliffWalking")


@pytest.fixture(scope="module")
def cliff_repeat(cliff) -> Repeat:
    """Sutton & Barto's Example 6.6 with the issue's arguments: 30 runs of 500 episodes."""
    both = Comparison(cliff, ("q-learning", "sarsa"), **CLIFF_ARGS)
    return both.repeat(runs=30, episodes=500, seed=0)


def test_the_cliff_shape_of_sutton_and_barto(cliff_repeat):
    q_learning, sarsa = 0, 1
    safe, edge = cliff_repeat.count("safe"), cliff_repeat.count("edge")
    # Sarsa learns the safe route in most runs, Q-learning the route along the cliff.
    assert safe[sarsa] >= 20
    assert edge[q_learning] >= 25 and safe[q_learning] <= 2
    # Online, Sarsa collects clearly more (about -25 against -50 in the book's figure).
    mean = cliff_repeat.last_mean
    assert mean[sarsa] > -35 and mean[q_learning] < -45
    assert mean[sarsa] - mean[q_learning] > 15
    text = cliff_repeat.describe()
    assert f"{safe[q_learning]} of 30 Q-learning runs, {safe[sarsa]} of 30 Sarsa runs" in text
    assert "last 100 episodes" in text and "−" in text


def test_repeat_summaries_are_the_runs_statistics(cliff_repeat):
    rewards = cliff_repeat.episode_rewards
    assert rewards.shape == (2, 30, 500)
    assert cliff_repeat.mean_curve.shape == (2, 500)
    np.testing.assert_allclose(cliff_repeat.mean_curve, rewards.mean(axis=1))
    np.testing.assert_allclose(cliff_repeat.band, rewards.std(axis=1, ddof=1) / np.sqrt(30))
    per_run = rewards[:, :, -100:].mean(axis=2)
    np.testing.assert_allclose(cliff_repeat.last_mean, per_run.mean(axis=1))
    np.testing.assert_allclose(cliff_repeat.last_sd, per_run.std(axis=1, ddof=1))
    assert sum(cliff_repeat.count(kind)[0] for kind in ("safe", "edge", "none")) == 30


def test_repeat_is_reproducible_and_leaves_the_live_runs_alone(cliff):
    both = Comparison(cliff, ("q-learning", "expected-sarsa"), **CLIFF_ARGS)
    both.step()
    before = [sim.snapshot().learner.q.copy() for sim in both.simulations]
    first = both.repeat(runs=3, episodes=20, seed=5)
    again = both.repeat(runs=3, episodes=20, seed=5)
    np.testing.assert_array_equal(first.episode_rewards, again.episode_rewards)
    assert first.routes == again.routes
    for sim, q in zip(both.simulations, before, strict=True):
        np.testing.assert_array_equal(sim.learner.q, q)
        assert sim.total_steps == 1


def test_repeat_uses_the_current_parameters(cliff):
    both = Comparison(cliff, ("q-learning", "sarsa"), **CLIFF_ARGS)
    both.set_params(epsilon=0.0)
    greedy = both.repeat(runs=2, episodes=30, seed=0)
    both.set_params(epsilon=0.5)
    wild = both.repeat(runs=2, episodes=30, seed=0)
    assert wild.last_mean[0] < greedy.last_mean[0]


def test_repeat_refuses_rules_beyond_one_step(cliff):
    both = Comparison(cliff, ("q-learning", "dyna-q"), **CLIFF_ARGS)
    with pytest.raises(ValueError, match="q-learning, sarsa, expected-sarsa, double-q.*dyna-q"):
        both.repeat(runs=2, episodes=5)
    both.step()  # stepping them live works
    with pytest.raises(ValueError, match="runs must be a positive integer"):
        Comparison(cliff, **CLIFF_ARGS).repeat(runs=0)


def test_the_same_epsilon_rolls_and_slips_meet_every_method(simple):
    slippery = simple.replace(slip=0.3)
    four = Comparison(slippery, ("q-learning", "sarsa", "expected-sarsa", "double-q"), seed=3)
    explored = 0
    for _ in range(200):
        records = four.step()
        first = records[0].choice
        for record in records[1:]:
            assert record.choice.roll == first.roll
            assert record.choice.explored == first.explored
            if first.explored:  # the same random action too
                assert record.choice.action == first.action
        explored += first.explored
    assert explored > 0
    # The slip stream is shared step by step: each simulation drew the same numbers.
    states = [sim.rng.get_state() for sim in four.simulations]
    assert all(state == states[0] for state in states)


def test_different_rules_learn_different_tables(cliff):
    both = Comparison(cliff, ("q-learning", "sarsa"), **CLIFF_ARGS)
    rewards = both.train(50)
    assert rewards.shape == (2, 50)
    assert not np.array_equal(both.simulations[0].learner.q, both.simulations[1].learner.q)
    assert [sim.episode for sim in both.simulations] == [50, 50]
    both.reset_all()
    assert all(sim.episode == 0 and not sim.learner.q.any() for sim in both.simulations)
    np.testing.assert_array_equal(both.train(50), rewards)  # the same seed replays the same runs


def test_a_none_seed_is_drawn_once_for_all(simple):
    both = Comparison(simple, seed=None)
    assert isinstance(both.seed, int)
    assert {sim.learner.seed for sim in both.simulations} == {both.seed}


@pytest.mark.parametrize(
    ("methods", "message"),
    [
        (("q-learning",), "2 to 4 methods, got 1"),
        (("q-learning", "sarsa", "expected-sarsa", "double-q", "dyna-q"), "got 5"),
        (("sarsa", "sarsa"), "each method may appear once, got sarsa"),
        (("q-learning", "monte-carlo"), "unknown method|method must be one of"),
        ("q-learning", "must be a list of 2 to 4"),
    ],
)
def test_bad_methods_are_refused(simple, methods, message):
    with pytest.raises(ValueError, match=message):
        Comparison(simple, methods)


def test_bad_parameters_change_no_learner(simple):
    both = Comparison(simple, alpha=0.2)
    with pytest.raises(ValueError, match=r"alpha must be in \(0, 1\], got 1.5"):
        both.set_params(alpha=1.5)
    assert [learner.alpha for learner in both.learners] == [0.2, 0.2]
    with pytest.raises(ValueError, match="epsilon must be in"):
        Comparison(simple, epsilon=-0.1)


def test_greedy_routes_of_the_cliff(cliff):
    # A table that points right along the row above the cliff, then down into the goal.
    edge = np.zeros((cliff.n_states, 4))
    for x in range(12):
        edge[cliff.state_of(x, 2), qw.Action.RIGHT] = 1
    edge[cliff.state_of(0, 3), qw.Action.UP] = 1
    edge[cliff.state_of(11, 2), qw.Action.DOWN] = 1
    route = greedy_route(cliff, edge)
    assert route.kind == "edge" and route.length == 13
    # The same through the top row is safe.
    safe = np.zeros((cliff.n_states, 4))
    for y in (3, 2, 1):
        safe[cliff.state_of(0, y), qw.Action.UP] = 1
    for x in range(11):
        safe[cliff.state_of(x, 0), qw.Action.RIGHT] = 1
    for y in (0, 1, 2):
        safe[cliff.state_of(11, y), qw.Action.DOWN] = 1
    route = greedy_route(cliff, safe)
    assert route.kind == "safe" and route.length == 17
    # Straight into the cliff goes back to the start: no route.
    into = np.zeros((cliff.n_states, 4))
    into[cliff.start, qw.Action.RIGHT] = 1
    assert greedy_route(cliff, into).kind == "none"
    assert greedy_route(cliff, into).length is None
    with pytest.raises(ValueError, match="q must have shape"):
        greedy_route(cliff, np.zeros((3, 4)))


def test_a_tie_takes_the_way_not_yet_walked(corridor):
    # All zero: UP bumps (back to the start, a loop), RIGHT leads on; ties go to the new cell.
    assert greedy_route(corridor, np.zeros((3, 4))).kind == "safe"


def test_save_and_load_continue_exactly(tmp_path, simple):
    both = Comparison(simple.replace(slip=0.2), ("sarsa", "double-q"), seed=4)
    both.train(5)
    for _ in range(7):
        both.step()
    path = tmp_path / "both.json"
    both.save(path)
    again = Comparison.load(path)
    assert again.methods == ("sarsa", "double-q") and again.seed == 4
    assert [r.choice for r in again.step()] == [r.choice for r in both.step()]
    assert json.loads(path.read_text())["format"] == "qwidget-comparison"


def test_load_refuses_what_is_no_comparison(tmp_path, simple):
    path = tmp_path / "one.json"
    qw.Simulation(simple).save(path)
    with pytest.raises(ValueError, match=r"one\.json: not a qwidget comparison"):
        Comparison.load(path)
    data = Comparison(simple).to_dict()
    data["version"] = 99
    with pytest.raises(ValueError, match="newer qwidget"):
        Comparison.from_dict(data)
    data = Comparison(simple).to_dict()
    data["simulations"][1] = Comparison(qw.presets.load("Cliff")).to_dict()["simulations"][1]
    with pytest.raises(ValueError, match="one world"):
        Comparison.from_dict(data)


def test_a_route_counts_the_cells_where_it_broke_a_tie(cliff):
    fresh = greedy_route(cliff, np.zeros((cliff.n_states, 4)))
    assert fresh.ties == len(fresh.states) - 1  # every cell walked ties
    learned = Comparison(cliff, **CLIFF_ARGS)
    learned.train(300)
    assert learned.routes()[0].ties < fresh.ties


def test_with_more_than_two_methods_each_reward_names_its_method(simple):
    three = Comparison(simple, ("q-learning", "sarsa", "expected-sarsa"))
    text = three.repeat(runs=2, episodes=5).describe()
    assert re.search(r"last 5 episodes Q-learning −?\d+\.\d ± \d", text)
    assert re.search(r", Expected Sarsa −?\d+\.\d ± \d", text) and " vs " not in text
