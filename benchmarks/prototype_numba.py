"""A measured prototype, not part of qwidget: the training loop compiled with numba.

It answers one question: what would the smallest extra dependency buy where numpy alone falls
short of a target? The loop below is ``qwidget.engine.fast.run_episodes`` for Q-learning and
Sarsa, written over arrays so numba can compile it. It consumes the learner's two random
streams (the ε rolls and random actions from ``choices``, the tie-breaks from ``ties``) in the
same order (each is drawn from a copy of its generator, block by block, exactly as
``UniformStream`` draws them), so a fresh simulation trained here ends with bit-for-bit the
same Q table, visit counts and rewards as ``Simulation.train``; ``check()`` verifies that.

A real optional extra would also write the streams' positions back, handle slips from the
simulation's stream, the other two methods and the step-size exponent; none of that changes
the speed. ``train_batch_numba`` runs independent runs one after another with the same kernel
(seeded generators per run), the statistical equivalent of ``qwidget.train_batch``.

Needs ``pip install numba``; everything here is skipped without it.
"""

from __future__ import annotations

import numpy as np

try:
    import numba
except ImportError:  # the benchmark reports "not installed"
    numba = None

CHUNK = 64 * 1024  # uniforms per refill: a multiple of UniformStream.BLOCK keeps the sequence


def available() -> bool:
    return numba is not None


def _kernel(
    next_state, reward, done, q, visits, alpha, gamma, epsilon, decay, floor, sarsa,
    max_steps, start, episodes, rolls, ties, returns, lengths, counters,
):  # fmt: skip
    """Run episodes until ``episodes`` are done or the uniforms run low.

    ``rolls`` and ``ties`` are the uniforms of the two streams; ``counters`` holds
    [episodes finished, position in rolls, position in ties, steps]. Returns (all done, ε).
    When either stream runs low it stops between episodes, so the caller can refill and call
    again.
    Q is read entry by entry (no row views): a view costs reference counting.
    """
    finished, at_roll, at_tie = counters[0], counters[1], counters[2]
    eps = epsilon
    taken = 0
    while finished < episodes:
        # A step uses at most 4 rolls and 2 tie-breaks (two choices): stop early if an
        # episode could run out of either.
        low = rolls.shape[0] - at_roll < 4 * max_steps + 8
        if low or ties.shape[0] - at_tie < 2 * max_steps + 8:
            counters[0], counters[1], counters[2], counters[3] = finished, at_roll, at_tie, taken
            return False, eps
        state, steps, total = start, 0, 0.0
        pending = -1
        while True:
            if pending >= 0:
                action = pending
                pending = -1
            else:
                action, at_roll, at_tie = _choose(q, state, rolls, at_roll, ties, at_tie, eps)
            arrived = next_state[state, action]
            gain = reward[state, action]
            terminated = done[state, action]
            steps += 1
            total += gain
            truncated = (not terminated) and steps >= max_steps
            visits[state, action] += 1
            if sarsa:
                future = 0.0
                if not terminated:
                    upcoming, at_roll, at_tie = _choose(
                        q, arrived, rolls, at_roll, ties, at_tie, eps
                    )
                    future = q[arrived, upcoming]
                    if not truncated:
                        pending = upcoming
            else:
                future = max(max(q[arrived, 0], q[arrived, 1]), max(q[arrived, 2], q[arrived, 3]))
            old = q[state, action]
            target = gain + gamma * future * (1.0 - terminated)
            q[state, action] = old + alpha * (target - old)
            state = arrived
            if terminated or truncated:
                break
        returns[finished] = total
        lengths[finished] = steps
        taken += steps
        finished += 1
        eps = max(floor, eps * decay)
    counters[0], counters[1], counters[2], counters[3] = finished, at_roll, at_tie, taken
    return True, eps


def _choose(q, state, rolls, at_roll, ties, at_tie, eps):
    """ε-greedy with random ties, as QLearner.choose: (action, positions after its draws)."""
    if rolls[at_roll] < eps:
        return min(int(rolls[at_roll + 1] * 4), 3), at_roll + 2, at_tie
    best = max(max(q[state, 0], q[state, 1]), max(q[state, 2], q[state, 3]))
    count = 0
    first = -1
    for a in range(4):
        if q[state, a] == best:
            count += 1
            if first < 0:
                first = a
    if count == 1:
        return first, at_roll + 1, at_tie
    pick = min(int(ties[at_tie] * count), count - 1)
    for a in range(4):
        if q[state, a] == best:
            if pick == 0:
                return a, at_roll + 1, at_tie + 1
            pick -= 1
    return -1, at_roll + 1, at_tie + 1


if numba is not None:
    _choose = numba.njit(_choose)
    _kernel = numba.njit(_kernel)


def _tables(world):
    """The world's intended-move tables as contiguous arrays (no slips in the prototype)."""
    return tuple(
        np.ascontiguousarray(table[:, :, 0])
        for table in (world.next_state, world.reward, world.done)
    )


def _train(tables, start, q, visits, generators, episodes, max_steps, params, chunk=CHUNK):
    """Run the kernel until ``episodes`` are done, refilling both streams' uniforms.

    ``generators`` = (rolls, ties); ``params`` = (alpha, gamma, epsilon, decay, floor, sarsa).
    Returns (returns, lengths, steps, ε at the end).
    """
    alpha, gamma, eps, decay, floor, sarsa = params
    streams = [generator.random(chunk) for generator in generators]
    returns = np.zeros(episodes)
    lengths = np.zeros(episodes, dtype=np.int64)
    counters = np.zeros(4, dtype=np.int64)
    steps = 0
    while True:
        finished, eps = _kernel(
            *tables, q, visits, alpha, gamma, eps, decay, floor, sarsa, max_steps, start,
            episodes, *streams, returns, lengths, counters,
        )  # fmt: skip
        steps += int(counters[3])
        if finished:
            return returns, lengths, steps, eps
        # Keep each stream's unused tail and append the next numbers of the same sequence.
        for index, generator in enumerate(generators):
            streams[index] = np.concatenate(
                [streams[index][counters[1 + index] :], generator.random(chunk)]
            )
            counters[1 + index] = 0


def _copy(stream) -> np.random.Generator:
    """A generator standing where ``stream`` drew its current block: the same numbers."""
    generator = np.random.default_rng()
    generator.bit_generator.state = stream.get_state()["generator"]
    return generator


def train_numba(sim, episodes: int) -> np.ndarray:
    """``sim.train(episodes)`` for a fresh, non-slippery Q-learning or Sarsa simulation."""
    world, learner = sim.world, sim.learner
    if world.slip > 0 or learner.method not in ("q-learning", "sarsa") or learner.alpha_exponent:
        raise ValueError("the prototype covers Q-learning and Sarsa on non-slippery worlds")
    streams = learner.streams
    if sim.total_steps or streams.choices.position or streams.ties.position:
        raise ValueError("the prototype starts from a fresh simulation")
    params = (
        learner.alpha,
        learner.gamma,
        learner.epsilon,
        learner.epsilon_decay,
        learner.epsilon_min,
        learner.method == "sarsa",
    )
    generators = (_copy(streams.choices), _copy(streams.ties))
    returns, _, steps, learner.epsilon = _train(
        _tables(world), world.start, learner.q, learner.visits, generators, episodes,
        sim.max_steps, params,
    )  # fmt: skip
    sim.total_steps = steps
    return returns


def train_batch_numba(world, runs, episodes, method, alpha, gamma, epsilon, seed=0) -> int:
    """Independent runs one after another, two seeded generators each; returns agent-steps."""
    tables = _tables(world)
    params = (alpha, gamma, epsilon, 1.0, 0.0, method == "sarsa")
    steps = 0
    for child in np.random.SeedSequence(seed).spawn(runs):
        generators = tuple(np.random.default_rng(grandchild) for grandchild in child.spawn(2))
        q = np.zeros((world.n_states, 4))
        visits = np.zeros((world.n_states, 4), dtype=np.int64)
        steps += _train(tables, world.start, q, visits, generators, episodes, 1000, params, 8192)[2]
    return steps


def check() -> bool:
    """Whether the compiled loop matches ``Simulation.train`` bit for bit (both methods)."""
    import qwidget as qw

    world = qw.presets.load("CliffWalking")
    for method in ("q-learning", "sarsa"):
        sims = [
            qw.Simulation(
                world,
                qw.QLearner(
                    world.n_states, alpha=0.5, gamma=1.0, epsilon=0.1, method=method, seed=7
                ),
                max_steps=1000,
            )
            for _ in range(2)
        ]
        expected = sims[0].train(300)
        got = train_numba(sims[1], 300)
        same = (
            np.array_equal(expected, got)
            and np.array_equal(sims[0].learner.q, sims[1].learner.q)
            and np.array_equal(sims[0].learner.visits, sims[1].learner.visits)
            and sims[0].total_steps == sims[1].total_steps
        )
        if not same:
            return False
    return True
