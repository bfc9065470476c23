"""A measured prototype, not part of qwidget: the training loop compiled with numba.

It answers one question: what would the smallest extra dependency buy where numpy alone falls
short of a target? The loop below is ``qwidget.engine.fast.run_episodes`` for Q-learning and
Sarsa, written over arrays so numba can compile it. It consumes the learner's uniform numbers
in the same order (they are drawn from a copy of its generator, block by block, exactly as
``UniformStream`` draws them), so a fresh simulation trained here ends with bit-for-bit the
same Q table, visit counts and rewards as ``Simulation.train``; ``check()`` verifies that.

A real optional extra would also write the stream's position back, handle slips from the
simulation's stream, the other two methods and the step-size exponent; none of that changes
the speed. ``train_batch_numba`` runs independent runs one after another with the same kernel
(one seeded generator per run), the statistical equivalent of ``qwidget.train_batch``.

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
    max_steps, start, episodes, uniforms, position, returns, lengths, counters,
):  # fmt: skip
    """Run episodes until ``episodes`` are done or the uniforms run low.

    Returns (all done, ε); ``counters`` gets [episodes finished, position in uniforms, steps].
    When it runs low it stops between episodes, so the caller can refill and call again.
    Q is read entry by entry (no row views): a view costs reference counting.
    """
    finished = counters[0]
    eps = epsilon
    taken = 0
    n = uniforms.shape[0]
    while finished < episodes:
        # A step uses at most 4 uniforms (two choices); stop early if an episode could run out.
        if n - position < 4 * max_steps + 8:
            counters[0], counters[1], counters[2] = finished, position, taken
            return False, eps
        state, steps, total = start, 0, 0.0
        pending = -1
        while True:
            if pending >= 0:
                action = pending
                pending = -1
            else:
                action, position = _choose(q, state, uniforms, position, eps)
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
                    upcoming, position = _choose(q, arrived, uniforms, position, eps)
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
    counters[0], counters[1], counters[2] = finished, position, taken
    return True, eps


def _choose(q, state, uniforms, position, eps):
    """ε-greedy with random ties, as QLearner.choose: (action, position after its draws)."""
    if uniforms[position] < eps:
        return min(int(uniforms[position + 1] * 4), 3), position + 2
    best = max(max(q[state, 0], q[state, 1]), max(q[state, 2], q[state, 3]))
    count = 0
    first = -1
    for a in range(4):
        if q[state, a] == best:
            count += 1
            if first < 0:
                first = a
    if count == 1:
        return first, position + 1
    pick = min(int(uniforms[position + 1] * count), count - 1)
    for a in range(4):
        if q[state, a] == best:
            if pick == 0:
                return a, position + 2
            pick -= 1
    return -1, position + 2


if numba is not None:
    _choose = numba.njit(_choose)
    _kernel = numba.njit(_kernel)


def _tables(world):
    """The world's intended-move tables as contiguous arrays (no slips in the prototype)."""
    return tuple(
        np.ascontiguousarray(table[:, :, 0])
        for table in (world.next_state, world.reward, world.done)
    )


def _train(tables, start, q, visits, generator, episodes, max_steps, params, chunk=CHUNK):
    """Run the kernel until ``episodes`` are done, refilling uniforms from ``generator``.

    ``params`` = (alpha, gamma, epsilon, decay, floor, sarsa). Returns (returns, lengths,
    steps, ε at the end).
    """
    alpha, gamma, eps, decay, floor, sarsa = params
    uniforms = generator.random(chunk)
    returns = np.zeros(episodes)
    lengths = np.zeros(episodes, dtype=np.int64)
    counters = np.zeros(3, dtype=np.int64)
    position, steps = 0, 0
    while True:
        finished, eps = _kernel(
            *tables, q, visits, alpha, gamma, eps, decay, floor, sarsa, max_steps, start,
            episodes, uniforms, position, returns, lengths, counters,
        )  # fmt: skip
        steps += int(counters[2])
        if finished:
            return returns, lengths, steps, eps
        # Keep the unused tail and append the next numbers of the same sequence.
        uniforms = np.concatenate([uniforms[counters[1] :], generator.random(chunk)])
        position = 0


def train_numba(sim, episodes: int) -> np.ndarray:
    """``sim.train(episodes)`` for a fresh, non-slippery Q-learning or Sarsa simulation."""
    world, learner = sim.world, sim.learner
    if world.slip > 0 or learner.method not in ("q-learning", "sarsa") or learner.alpha_exponent:
        raise ValueError("the prototype covers Q-learning and Sarsa on non-slippery worlds")
    if sim.total_steps or learner.rng.position:
        raise ValueError("the prototype starts from a fresh simulation")
    # A copy of the learner's generator as it was before its first block: the same numbers.
    generator = np.random.default_rng()
    generator.bit_generator.state = learner.rng.get_state()["generator"]
    params = (
        learner.alpha,
        learner.gamma,
        learner.epsilon,
        learner.epsilon_decay,
        learner.epsilon_min,
        learner.method == "sarsa",
    )
    returns, _, steps, learner.epsilon = _train(
        _tables(world), world.start, learner.q, learner.visits, generator, episodes,
        sim.max_steps, params,
    )  # fmt: skip
    sim.total_steps = steps
    return returns


def train_batch_numba(world, runs, episodes, method, alpha, gamma, epsilon, seed=0) -> int:
    """Independent runs one after another, one seeded generator each; returns agent-steps."""
    tables = _tables(world)
    params = (alpha, gamma, epsilon, 1.0, 0.0, method == "sarsa")
    steps = 0
    for generator in (np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(runs)):
        q = np.zeros((world.n_states, 4))
        visits = np.zeros((world.n_states, 4), dtype=np.int64)
        steps += _train(tables, world.start, q, visits, generator, episodes, 1000, params, 8192)[2]
    return steps


def check() -> bool:
    """Whether the compiled loop matches ``Simulation.train`` bit for bit (both methods)."""
    import qwidget as qw

    world = qw.presets.load("CliffWalking")
    for method in ("q-learning", "sarsa"):
        sims = [
            qw.Simulation(
                world,
                qw.QLearner(world.n_states, alpha=0.5, gamma=1.0, epsilon=0.1, method=method),
                max_steps=1000,
            )
            for _ in range(2)
        ]
        for sim in sims:
            sim.learner.rng.set_state(sims[0].learner.rng.get_state())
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
