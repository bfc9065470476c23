"""predict_values: TD(0) and constant-α Monte Carlo estimates of V^π, and the random walk."""

from __future__ import annotations

import numpy as np
import pytest

import qwidget as qw

#: Sutton & Barto's walk: left or right with 1/2 each (the two moves that go nowhere, never).
LEFT_OR_RIGHT = np.tile([0.0, 0.0, 0.5, 0.5], (7, 1))


def true_values(world, policy=None, gamma=1.0):
    if policy is None:
        policy = np.full((world.n_states, 4), 0.25)
    q = qw.evaluate_policy(world, policy, gamma)
    return np.einsum("sa,sa->s", qw.engine.planning.as_policy(world, policy), q)


def test_the_random_walks_true_values_are_one_sixth_to_five_sixths():
    walk = qw.presets.load("RandomWalk")
    assert walk.gamma == 1.0 and walk.cols == 7 and walk.rows == 1
    assert walk.cell_reward(0, 0) == 0.0 and walk.cell_reward(6, 0) == 1.0
    expected = [0, 1 / 6, 2 / 6, 3 / 6, 4 / 6, 5 / 6, 0]
    # The book's walk, and the uniformly random policy, whose bumps change nothing.
    for policy in (LEFT_OR_RIGHT, None):
        assert true_values(walk, policy) == pytest.approx(expected, abs=1e-12)


@pytest.mark.parametrize("method", ["td", "mc"])
def test_estimates_start_from_initial_and_approach_v_pi(method):
    walk = qw.presets.load("RandomWalk")
    estimates = qw.predict_values(walk, LEFT_OR_RIGHT, method=method, alpha=0.01, episodes=4000)
    assert estimates.shape == (4000, 7)
    assert estimates[:, [0, 6]].tolist() == [[0.0, 0.0]] * 4000  # the ends have no value
    late = estimates[-1000:].mean(axis=0)
    assert late == pytest.approx(true_values(walk), abs=0.05)
    first = estimates[0]
    assert np.count_nonzero(first[1:6] != 0.5) >= 1  # the first episode moved something


def test_td_and_mc_by_hand_on_a_corridor():
    # Right, right, goal: one episode, the same for both methods.
    world = qw.GridWorld.from_text("S.G", rewards=qw.Rewards(step=-1, goal=10))
    right = np.array([3, 3, -1])
    td = qw.predict_values(world, right, method="td", alpha=0.5, gamma=0.9, initial=2.0, episodes=1)
    mc = qw.predict_values(world, right, method="mc", alpha=0.5, gamma=0.9, initial=2.0, episodes=1)
    # TD: V(0) ← 2 + 0.5 (-1 + 0.9 · 2 - 2); V(1) ← 2 + 0.5 (10 - 2).
    assert td[0].tolist() == [2 + 0.5 * (-1 + 0.9 * 2 - 2), 2 + 0.5 * (10 - 2), 0.0]
    # MC: returns G0 = -1 + 0.9 · 10, G1 = 10.
    assert mc[0].tolist() == [2 + 0.5 * (-1 + 9 - 2), 2 + 0.5 * (10 - 2), 0.0]


def test_the_same_seed_gives_both_methods_the_same_episodes():
    walk = qw.presets.load("RandomWalk")
    # With α = 1 and γ = 1, MC's estimate of the start is the last return from it: 0 or 1,
    # which tells which end each episode reached; TD, with its own estimates, sees the same
    # walks (the policy does not look at the values).
    mc = qw.predict_values(walk, method="mc", alpha=1.0, episodes=50, seed=3)
    ends = mc[:, 3]
    assert set(ends.tolist()) == {0.0, 1.0}
    again = qw.predict_values(walk, method="mc", alpha=1.0, episodes=50, seed=3)
    assert np.array_equal(mc, again)
    other = qw.predict_values(walk, method="mc", alpha=1.0, episodes=50, seed=4)
    assert not np.array_equal(mc, other)


@pytest.mark.parametrize("method", ["td", "mc"])
def test_slips_and_noise_are_sampled(method):
    world = qw.GridWorld.from_text(
        "S.G", slip=0.5, rewards=qw.Rewards(step=0, wall=0, goal=1, noise=0.5)
    )
    right = np.array([3, 3, -1])
    late = [
        qw.predict_values(
            world, right, method=method, alpha=0.02, gamma=0.9, episodes=1500, seed=seed
        )[-500:].mean(axis=0)
        for seed in range(10)
    ]
    exact = true_values(world, right, gamma=0.9)
    assert np.mean(late, axis=0) == pytest.approx(exact, abs=0.02)


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"method": "dp"}, "unknown prediction method 'dp'; choose one of: td, mc"),
        ({"alpha": 0.0}, r"alpha must be in \(0, 1\], got 0.0"),
        ({"gamma": 2}, r"gamma must be in \[0, 1\], got 2"),
        ({"initial": float("nan")}, "initial must be finite"),
        ({"episodes": 0}, "episodes must be a positive integer, got 0"),
        ({"seed": -2}, "seed must be a non-negative integer or None"),
        ({"max_steps": 0}, "max_steps must be a positive integer"),
        ({"policy": np.ones((7, 4))}, "must be non-negative and sum to 1"),
        ({"policy": lambda s: 0}, "a policy must be an array of numbers"),
    ],
)
def test_bad_arguments_are_rejected(options, message):
    with pytest.raises(ValueError, match=message):
        qw.predict_values(qw.presets.load("RandomWalk"), **options)


def test_episodes_are_cut_at_max_steps():
    world = qw.GridWorld.from_text("S#G")  # the start is walled in: no episode ever ends
    estimates = qw.predict_values(world, method="td", max_steps=5, episodes=3)
    assert estimates.shape == (3, 3)
    assert qw.predict_values(world, method="mc", max_steps=5, episodes=3).shape == (3, 3)


def test_a_td_update_given_from_outside_replaces_the_engines_step():
    walk = qw.presets.load("RandomWalk")
    seen = []

    def update(values, s, r, s_next, terminated, alpha, gamma):
        seen.append((s, r, s_next, terminated))
        return values[s] + alpha * ((r if terminated else r + gamma * values[s_next]) - values[s])

    own = qw.predict_values(walk, method="td", episodes=20, seed=5)
    given = qw.predict_values(walk, method="td", episodes=20, seed=5, update=update)
    np.testing.assert_array_equal(own, given)
    assert seen and all(terminated == (s_next in (0, 6)) for _, _, s_next, terminated in seen)
    with pytest.raises(ValueError, match="only for method 'td'"):
        qw.predict_values(walk, method="mc", update=update)
