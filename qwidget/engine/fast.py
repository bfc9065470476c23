"""The fast path behind ``Simulation.train``: the same loop as ``Simulation.step``, unrolled.

It works on plain Python lists (indexing a list is several times cheaper than indexing a numpy
array one element at a time), builds no records, and takes its random numbers from the same
streams in the same order as ``step()``. The result, Q table and counters included, is
therefore bit-for-bit what the same number of ``step()`` calls would give; the tests check this.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from .agents import epsilon_greedy_value

if TYPE_CHECKING:
    from .simulation import Simulation


def run_episodes(
    sim: Simulation, episodes: int, report: Callable[[int, int], None] | None
) -> np.ndarray:
    """Finish ``episodes`` episodes of ``sim`` and return their total rewards."""
    world, learner = sim.world, sim.learner
    next_state = world.next_state.tolist()
    reward = world.reward.tolist()
    done = world.done.tolist()
    cumulative = world.cumulative.tolist()
    slippery = world.slip > 0.0
    start, max_steps = world.start, sim.max_steps

    method = learner.method
    double = method == "double-q"
    q = learner.q.tolist()
    q_a = learner.q_a.tolist() if double else None
    q_b = learner.q_b.tolist() if double else None
    visits = learner.visits.tolist()
    gamma, alpha, exponent = learner.gamma, learner.alpha, learner.alpha_exponent
    n_actions = learner.n_actions
    actions = range(n_actions)
    draw = learner.rng.random
    slip_draw = sim.rng.random

    def below(n: int) -> int:
        return min(int(draw() * n), n - 1)

    def choose(state: int) -> int:
        roll = draw()
        if roll < learner.epsilon:
            return below(n_actions)
        row = q[state]
        best = max(row)
        if row.count(best) == 1:
            return row.index(best)
        greedy = [a for a in actions if row[a] == best]
        return greedy[below(len(greedy))]

    state = sim.state
    steps, total_reward, trail = sim.step_in_episode, sim.episode_reward, sim.trail
    pending = sim._pending.action if sim._pending is not None else None
    returns = np.empty(episodes)
    every = max(1, episodes // 100)
    finished = taken = 0
    while finished < episodes:
        if pending is None:
            action = choose(state)
        else:
            action, pending = pending, None
        k = 0
        if slippery:
            u, edges = slip_draw(), cumulative[state][action]
            k = 0 if u < edges[0] else (1 if u < edges[1] else 2)
        arrived = next_state[state][action][k]
        gain = reward[state][action][k]
        terminated = done[state][action][k]
        steps += 1
        taken += 1
        total_reward += gain
        truncated = not terminated and steps >= max_steps

        count = visits[state][action]
        step_size = alpha if exponent is None else 1.0 / float(count + 1) ** exponent
        visits[state][action] = count + 1
        if double:
            learn, judge = (q_a, q_b) if draw() < 0.5 else (q_b, q_a)
            row = learn[arrived]
            best = max(row)
            greedy = [a for a in actions if row[a] == best]
            pick = 0 if len(greedy) == 1 else below(len(greedy))
            future = judge[arrived][greedy[pick]]
        else:
            learn = q
            if method == "q-learning":
                future = max(q[arrived])
            elif method == "sarsa":
                future = 0.0
                if not terminated:
                    upcoming = choose(arrived)
                    future = q[arrived][upcoming]
                    if not truncated:
                        pending = upcoming
            else:
                future = epsilon_greedy_value(q[arrived], learner.epsilon)
        old = learn[state][action]
        target = gain + gamma * future * (1.0 - terminated)
        learn[state][action] = old + step_size * (target - old)
        if double:
            q[state][action] = 0.5 * (q_a[state][action] + q_b[state][action])

        state = arrived
        trail.append(state)
        if terminated or truncated:
            sim._rewards.append(total_reward)
            sim._lengths.append(steps)
            returns[finished] = total_reward
            finished += 1
            sim.episode += 1
            learner.end_episode()
            sim.last_trail = trail
            state, steps, total_reward, trail = start, 0, 0.0, [start]
            if report is not None and (finished % every == 0 or finished == episodes):
                report(finished, episodes)

    learner.q[:] = q
    if double:
        learner.q_a[:] = q_a
        learner.q_b[:] = q_b
    learner.visits[:] = visits
    sim.total_steps += taken
    sim.state, sim.step_in_episode, sim.episode_reward, sim.trail = state, 0, 0.0, trail
    sim._pending = None
    # The step records of before the run would now describe a stale past.
    sim.log.clear()
    sim.last = None
    return returns
