"""Prediction: estimating the values V^π of a fixed policy from sampled episodes.

For the lessons that set Monte Carlo beside temporal-difference learning (Sutton & Barto,
section 6.2): both learn V^π of the same policy from the same episodes, and their estimates
after each episode can be set beside the exact values (``evaluate_policy``).

- TD(0) moves ``V(S)`` toward ``R + γ V(S')`` after every move.
- Constant-α Monte Carlo waits for the episode's end and moves ``V(S_t)`` toward the return
  ``G_t = R_{t+1} + γ R_{t+2} + ...`` of every step ``t`` (every visit), in the order visited.

A policy is an array, never a function (see ``qwidget.engine.planning.as_policy``).
"""

from __future__ import annotations

import numpy as np

from . import checks
from .planning import as_policy
from .randomness import UniformStream, standard_normal
from .world import DEFAULT_MAX_STEPS, GridWorld

__all__ = ["predict_values", "PREDICTION_METHODS"]

#: The prediction methods :func:`predict_values` knows.
PREDICTION_METHODS = {"td": "TD(0)", "mc": "constant-α Monte Carlo"}


def predict_values(
    world: GridWorld,
    policy=None,
    method: str = "td",
    alpha: float = 0.1,
    gamma: float = 1.0,
    initial: float = 0.5,
    episodes: int = 100,
    seed: int | None = 0,
    max_steps: int | None = None,
    update=None,
) -> np.ndarray:
    """Estimate V^π of a fixed policy from sampled episodes; the estimate after each one.

    Parameters
    ----------
    world : GridWorld
        Where the episodes run (slips and the rewards' noise included); each starts at the
        start.
    policy : array_like, optional
        ``(n_states, 4)`` action probabilities or ``(n_states,)`` actions (see
        ``qwidget.engine.planning.as_policy``); uniformly random if omitted.
    method : {"td", "mc"}
        TD(0) or constant-α every-visit Monte Carlo.
    alpha : float
        The constant step size, in (0, 1].
    gamma : float
        The discount, in [0, 1].
    initial : float
        The first estimate of every open state (terminal and closed states have V = 0).
    episodes : int
        How many episodes to learn from.
    seed : int or None
        Seeds the stream that draws the actions, slips and noise. With the same seed, ``"td"``
        and ``"mc"`` learn from the very same episodes (the policy does not depend on the
        estimates), so their difference is the method's.
    max_steps : int, optional
        Steps after which an episode is cut off: the world's suggestion (``world.max_steps``)
        if omitted, or 100. TD's last update still bootstraps; Monte Carlo's returns of a cut
        episode hold the rewards seen.
    update : callable, optional
        For TD only: ``update(values, s, r, s_next, terminated, alpha, gamma) -> new V(s)``
        in place of the engine's own TD(0) step (``values`` is the list of estimates; the
        lessons' grader passes a student's rule through it). The episodes stay the same: the
        policy does not read the estimates.

    Returns
    -------
    numpy.ndarray
        ``(episodes, n_states)``: row ``i`` is the estimate after episode ``i + 1``.

    Raises
    ------
    ValueError
        If the world is not a ``GridWorld``, the policy is malformed, the method unknown or
        a number out of its range.

    Examples
    --------
    >>> import qwidget as qw
    >>> walk = qw.presets.load("RandomWalk")
    >>> estimates = qw.predict_values(walk, method="td", alpha=0.1, episodes=100, seed=0)
    >>> estimates.shape
    (100, 7)
    """
    if not isinstance(world, GridWorld):
        raise ValueError(f"world must be a qwidget.GridWorld, got {world!r}")
    method = checks.one_of("prediction method", method, PREDICTION_METHODS)
    alpha = checks.unit_interval("alpha", alpha, open_left=True)
    gamma = checks.unit_interval("gamma", gamma)
    initial = checks.finite("initial", initial)
    episodes = checks.positive_int("episodes", episodes)
    seed = checks.seed(seed)
    if max_steps is None:
        max_steps = world.max_steps or DEFAULT_MAX_STEPS
    max_steps = checks.positive_int("max_steps", max_steps)
    if update is not None and (method != "td" or not callable(update)):
        raise ValueError(f"update must be a function, and only for method 'td'; got {update!r}")
    if policy is None:
        policy = np.full((world.n_states, world.n_actions), 1.0 / world.n_actions)
    policy = as_policy(world, policy)

    choose = _sampler(world, policy)
    stream = UniformStream(seed)
    draw = stream.random
    transitions, slippery, sigma = world.transitions, world.slip > 0.0, world.rewards.noise
    values = np.where(world.open_states, initial, 0.0).tolist()
    estimates = np.empty((episodes, world.n_states))
    td = method == "td"
    for episode in range(episodes):
        state, visited, rewards = world.start, [], []
        for _ in range(max_steps):
            action = choose[state](draw())
            outcome = world._draw(state, action, stream) if slippery else 0
            next_state, reward, terminated = transitions[state][action][outcome]
            if sigma:
                reward = reward + sigma * standard_normal(draw())
            if update is not None:
                values[state] = update(values, state, reward, next_state, terminated, alpha, gamma)
            elif td:
                future = 0.0 if terminated else values[next_state]
                values[state] += alpha * (reward + gamma * future - values[state])
            else:
                visited.append(state)
                rewards.append(reward)
            state = next_state
            if terminated:
                break
        if not td:
            returns, following = [], 0.0
            for reward in reversed(rewards):
                following = reward + gamma * following
                returns.append(following)
            for state, target in zip(visited, reversed(returns), strict=True):
                values[state] += alpha * (target - values[state])
        estimates[episode] = values
    return estimates


def _sampler(world: GridWorld, policy: np.ndarray) -> list:
    """For each open state, a function from a uniform number to an action of ``policy``."""
    samplers = []
    for state in range(world.n_states):
        row = policy[state]
        actions = [int(a) for a in np.flatnonzero(row > 0.0)]
        if not world.open_states[state] or not actions:
            samplers.append(None)  # the agent never acts here
            continue
        # Cumulative probabilities; the last action takes whatever rounding left over.
        edges = np.cumsum(row[actions]).tolist()[:-1]
        samplers.append(_pick(actions, edges))
    return samplers


def _pick(actions: list[int], edges: list[float]):
    def pick(uniform: float) -> int:
        for action, edge in zip(actions, edges, strict=False):
            if uniform < edge:
                return action
        return actions[-1]

    return pick
