"""The loops a user would write without qwidget, to measure qwidget against.

Each one is written the way a tutorial would write it, and none imports qwidget:

- ``gymnasium_loop``: Gymnasium's ``CliffWalking-v1``, a numpy Q table, ε-greedy with
  ``np.argmax`` and ``env.step`` each step (the common tutorial shape).
- ``plain_python_loop``: the fastest plain-Python version a tutorial gets to: Q as lists of
  lists, a transition table computed up front, ``random.random``, first-index argmax.
- ``numpy_lockstep``: many agents stepped together with a ``(runs, states, 4)`` Q array and
  3-D fancy indexing, random ties by random keys.

All learn on Sutton & Barto's cliff (4 × 12, -1 a move, -100 and back to the start for the
cliff) with α = 0.5, γ = 1, ε = 0.1, and return how many (agent-)steps they took.
"""

from __future__ import annotations

import random

import numpy as np

ALPHA, GAMMA, EPSILON = 0.5, 1.0, 0.1
MAX_STEPS = 1000  # the episode time limit, as qwidget's CliffWalking preset

ROWS, COLS = 4, 12
START, GOAL = (ROWS - 1) * COLS, ROWS * COLS - 1
MOVES = ((-1, 0), (1, 0), (0, -1), (0, 1))  # (dy, dx): up, down, left, right


def cliff_table() -> tuple[list[list[int]], list[list[float]], list[list[bool]]]:
    """``next_state[s][a]``, ``reward[s][a]``, ``terminated[s][a]`` of the cliff, as lists."""
    next_state, reward, terminated = [], [], []
    for state in range(ROWS * COLS):
        y, x = divmod(state, COLS)
        row_next, row_reward, row_done = [], [], []
        for dy, dx in MOVES:
            ny, nx = min(max(y + dy, 0), ROWS - 1), min(max(x + dx, 0), COLS - 1)
            target = ny * COLS + nx
            if ny == ROWS - 1 and 0 < nx < COLS - 1:  # the cliff: back to the start
                row_next.append(START)
                row_reward.append(-100.0)
                row_done.append(False)
            else:
                row_next.append(target)
                row_reward.append(-1.0)
                row_done.append(target == GOAL)
        next_state.append(row_next)
        reward.append(row_reward)
        terminated.append(row_done)
    return next_state, reward, terminated


def gymnasium_available() -> bool:
    try:
        import gymnasium  # noqa: F401
    except ImportError:
        return False
    return True


def make_cliff_env():
    """Gymnasium's cliff, with qwidget's time limit."""
    import gymnasium

    return gymnasium.make("CliffWalking-v1", max_episode_steps=MAX_STEPS)


def gymnasium_loop(min_steps: int, method: str = "q-learning", seed: int = 0, env=None) -> int:
    """Whole episodes of the typical Gymnasium loop until ``min_steps`` steps; returns steps.

    ``env`` is a fresh ``make_cliff_env()`` (made here if not given).
    """
    env = make_cliff_env() if env is None else env
    q = np.zeros((env.observation_space.n, env.action_space.n))
    rng = np.random.default_rng(seed)
    env.action_space.seed(seed)
    env.reset(seed=seed)

    def policy(state):
        if rng.random() < EPSILON:
            return env.action_space.sample()
        return int(np.argmax(q[state]))

    steps = 0
    while steps < min_steps:
        state, _ = env.reset()
        action = policy(state)
        terminated = truncated = False
        while not (terminated or truncated):
            next_state, reward, terminated, truncated, _ = env.step(action)
            if method == "sarsa":
                next_action = policy(next_state)
                future = q[next_state, next_action]
            else:
                future = np.max(q[next_state])
            target = reward + GAMMA * future * (not terminated)
            q[state, action] += ALPHA * (target - q[state, action])
            state = next_state
            action = next_action if method == "sarsa" else policy(state)
            steps += 1
    env.close()
    return steps


def plain_python_loop(min_steps: int, seed: int = 0) -> int:
    """Whole episodes of a tight plain-Python Q-learning loop until ``min_steps`` steps."""
    next_state, reward, terminated = cliff_table()
    q = [[0.0] * 4 for _ in range(ROWS * COLS)]
    draw = random.Random(seed).random
    steps = 0
    while steps < min_steps:
        state = START
        for _ in range(MAX_STEPS):
            row = q[state]
            action = int(draw() * 4) if draw() < EPSILON else row.index(max(row))
            arrived = next_state[state][action]
            done = terminated[state][action]
            future = 0.0 if done else max(q[arrived])
            row[action] += ALPHA * (reward[state][action] + GAMMA * future - row[action])
            state = arrived
            steps += 1
            if done:
                break
    return steps


def numpy_lockstep(runs: int, passes: int, seed: int = 0) -> int:
    """``passes`` lock-steps of ``runs`` Q-learning agents in plain numpy; returns agent-steps."""
    next_state, reward, terminated = (np.array(table) for table in cliff_table())
    n_states = ROWS * COLS
    q = np.zeros((runs, n_states, 4))
    rng = np.random.default_rng(seed)
    every = np.arange(runs)
    state = np.full(runs, START)
    steps = np.zeros(runs, dtype=int)
    for _ in range(passes):
        rows = q[every, state]
        tied = rows == rows.max(axis=1, keepdims=True)
        greedy = np.argmax(tied * (rng.random((runs, 4)) + 1.0), axis=1)
        explore = rng.random(runs) < EPSILON
        action = np.where(explore, rng.integers(0, 4, runs), greedy)
        arrived = next_state[state, action]
        done = terminated[state, action]
        future = q[every, arrived].max(axis=1)
        target = reward[state, action] + GAMMA * future * ~done
        q[every, state, action] += ALPHA * (target - q[every, state, action])
        steps += 1
        restart = done | (steps >= MAX_STEPS)
        state = np.where(restart, START, arrived)
        steps[restart] = 0
    return runs * passes
