"""The fast path behind ``Simulation.train``: the same loop as ``Simulation.step``, unrolled.

It works on plain Python lists (indexing a list is several times cheaper than indexing a numpy
array one element at a time), builds no records, and takes its random numbers from the same
streams in the same order as ``step()``. The result, Q table and counters included, is
therefore bit-for-bit what the same number of ``step()`` calls would give; the tests check this.

What makes it fast, in order of effect:

- the ε-greedy choice is written out inline (a function call costs as much as the choice);
- every value the loop reads is a local variable: the tables, the parameters, ``random``;
- the world's outcomes come as ready-made ``(next_state, reward, terminated)`` tuples;
- the four update rules are told apart by flags set once, not by comparing names each step.

To keep it identical to ``step()``, every random number is drawn at the same point of the
step as there: the ε roll, then the random action or the tie-break; the slip (from the
simulation's own stream); Sarsa's choice of a'; Double Q's coin, then its tie-break.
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
    if episodes == 0:
        return np.empty(0)  # as zero calls of run_episode: nothing changes
    world, learner = sim.world, sim.learner
    slippery = world.slip > 0.0
    transitions, slip_edges = world.transitions, world.slip_edges
    # Without slips only the intended outcome of each move can happen.
    moves = [[outcomes[0] for outcomes in row] for row in transitions]
    start, max_steps = world.start, sim.max_steps

    method = learner.method
    q_learning = method == "q-learning"
    sarsa = method == "sarsa"
    double = method == "double-q"
    q = learner.q.tolist()
    q_a = learner.q_a.tolist() if double else None
    q_b = learner.q_b.tolist() if double else None
    visits = learner.visits.tolist()
    gamma, alpha, exponent = learner.gamma, learner.alpha, learner.alpha_exponent
    epsilon = learner.epsilon  # changes only between episodes, where it is read again
    n_actions = learner.n_actions
    random = learner.rng.random  # the learner's stream: choices and Double Q's coin
    slip_random = sim.rng.random  # the simulation's stream: slips

    state = sim.state
    steps, total_reward, trail = sim.step_in_episode, sim.episode_reward, sim.trail
    taken = -steps  # steps of the episode under way taken before this run are not ours
    # Sarsa's a' for the first step, if the episode under way already chose it.
    pending = sim._pending.action if sim._pending is not None else None
    # Only the last episode's trail is left to see afterwards (``last_trail``), so the
    # others are not recorded.
    record_trail = episodes == 1
    returns = np.empty(episodes)
    every = max(1, episodes // 100)
    finished = 0
    while finished < episodes:
        # -- choose: ε-greedy, ties broken at random (as QLearner.choose) --------------
        if pending is not None:
            action, pending = pending, None
        elif random() < epsilon:
            action = min(int(random() * n_actions), n_actions - 1)
        else:
            row = q[state]
            best = max(row)
            if row.count(best) == 1:
                action = row.index(best)
            else:
                greedy = [a for a, value in enumerate(row) if value == best]
                action = greedy[min(int(random() * len(greedy)), len(greedy) - 1)]

        # -- act (as GridWorld.step) ----------------------------------------------------
        if slippery:
            roll = slip_random()
            first, second = slip_edges[state][action]
            outcome = 0 if roll < first else 1 if roll < second else 2
            arrived, gain, terminated = transitions[state][action][outcome]
        else:
            arrived, gain, terminated = moves[state][action]
        steps += 1
        total_reward += gain

        # -- learn (as QLearner.update) -------------------------------------------------
        counts = visits[state]
        step_size = alpha if exponent is None else 1.0 / float(counts[action] + 1) ** exponent
        counts[action] += 1
        learn = q
        if q_learning:
            future = max(q[arrived])
        elif sarsa:
            future = 0.0
            if not terminated:
                # a' is chosen now, from Q before this update, and taken next step unless
                # the episode is cut off here.
                row = q[arrived]
                if random() < epsilon:
                    upcoming = min(int(random() * n_actions), n_actions - 1)
                else:
                    best = max(row)
                    if row.count(best) == 1:
                        upcoming = row.index(best)
                    else:
                        greedy = [a for a, value in enumerate(row) if value == best]
                        upcoming = greedy[min(int(random() * len(greedy)), len(greedy) - 1)]
                future = row[upcoming]
                if steps < max_steps:
                    pending = upcoming
        elif double:
            learn, judge = (q_a, q_b) if random() < 0.5 else (q_b, q_a)
            row = learn[arrived]
            best = max(row)
            greedy = [a for a, value in enumerate(row) if value == best]
            pick = 0 if len(greedy) == 1 else min(int(random() * len(greedy)), len(greedy) - 1)
            future = judge[arrived][greedy[pick]]
        else:  # expected Sarsa
            future = epsilon_greedy_value(q[arrived], epsilon)
        values = learn[state]
        old = values[action]
        # target = R + γ · future · (1 - terminated), with the factor as a branch: x · 1.0 is
        # exactly x, so the bits are those of QLearner.update.
        target = gain + gamma * future * 0.0 if terminated else gain + gamma * future
        values[action] = old + step_size * (target - old)
        if double:
            q[state][action] = 0.5 * (q_a[state][action] + q_b[state][action])

        state = arrived
        if record_trail:
            trail.append(state)
        if terminated or steps >= max_steps:
            sim._rewards.append(total_reward)
            sim._lengths.append(steps)
            returns[finished] = total_reward
            finished += 1
            taken += steps
            sim.episode += 1
            learner.end_episode()
            sim.last_trail = trail
            state, steps, total_reward, trail = start, 0, 0.0, [start]
            record_trail = finished == episodes - 1
            if report is not None and (finished % every == 0 or finished == episodes):
                report(finished, episodes)
            epsilon = learner.epsilon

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
