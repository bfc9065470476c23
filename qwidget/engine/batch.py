"""Many independent learners at once: the tool behind the lessons' averaged experiments.

``train_batch`` steps ``runs`` separate agents in lock-step, each with its own Q table and its own
episodes, using numpy arrays instead of a Python loop per agent. The rules are those of
:class:`~qwidget.engine.simulation.Simulation` (the same ε-greedy with random ties, the same
update rules, truncation at ``max_steps`` still bootstrapping, ε decayed per episode); only the
random numbers come from one shared generator, so single runs differ while the statistics agree.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .agents import QLearner, check_method
from .world import GridWorld

__all__ = ["BatchResult", "train_batch"]


@dataclass(frozen=True)
class BatchResult:
    """What ``train_batch`` returns.

    Attributes
    ----------
    episode_rewards : numpy.ndarray
        ``(runs, episodes)`` total reward of every episode of every run.
    episode_lengths : numpy.ndarray
        ``(runs, episodes)`` steps of every episode.
    q : numpy.ndarray
        ``(runs, n_states, 4)`` each run's final Q table (the mean of the two for Double Q).
    method : str
        The update rule used.
    """

    episode_rewards: np.ndarray
    episode_lengths: np.ndarray
    q: np.ndarray
    method: str

    @property
    def runs(self) -> int:
        """How many independent runs."""
        return self.episode_rewards.shape[0]

    @property
    def episodes(self) -> int:
        """Episodes per run."""
        return self.episode_rewards.shape[1]

    def mean_rewards(self) -> np.ndarray:
        """``(episodes,)`` reward per episode averaged over the runs: the learning curve."""
        return self.episode_rewards.mean(axis=0)

    def mean_q(self) -> np.ndarray:
        """``(n_states, 4)`` the Q tables averaged over the runs."""
        return self.q.mean(axis=0)


def train_batch(
    world: GridWorld,
    runs: int = 100,
    episodes: int = 500,
    method: str = "q-learning",
    alpha: float = 0.5,
    gamma: float = 1.0,
    epsilon: float = 0.1,
    seed: int | None = 0,
    max_steps: int = 100,
    epsilon_decay: float = 1.0,
    epsilon_min: float = 0.0,
    alpha_exponent: float | None = None,
) -> BatchResult:
    """Train ``runs`` independent learners for ``episodes`` episodes each, all at once.

    Parameters
    ----------
    world : GridWorld
        The world every run learns in.
    runs, episodes : int
        How many learners, and how many episodes each one finishes.
    method, alpha, gamma, epsilon, epsilon_decay, epsilon_min, alpha_exponent
        As for :class:`~qwidget.engine.agents.QLearner`, shared by all runs.
    seed : int or None
        Seeds the one generator all runs draw from.
    max_steps : int
        Steps after which an episode is truncated (it still bootstraps).

    Returns
    -------
    BatchResult

    Raises
    ------
    ValueError
        If a parameter is outside its range or the method is unknown.

    Examples
    --------
    >>> import qwidget as qw
    >>> cliff = qw.presets.load("CliffWalking")
    >>> sarsa = qw.train_batch(cliff, runs=50, episodes=200, method="sarsa", max_steps=1000)
    >>> sarsa.episode_rewards.shape
    (50, 200)
    """
    if not isinstance(world, GridWorld):
        raise ValueError(f"world must be a qwidget.GridWorld, got {world!r}")
    for name, value in (("runs", runs), ("episodes", episodes), ("max_steps", max_steps)):
        if not (isinstance(value, (int, np.integer)) and not isinstance(value, bool) and value > 0):
            raise ValueError(f"{name} must be a positive integer, got {value!r}")
    check_method(method)
    # QLearner validates the numbers with the same messages the single-agent path gives.
    params = QLearner(
        world.n_states,
        alpha=alpha,
        gamma=gamma,
        epsilon=epsilon,
        epsilon_decay=epsilon_decay,
        epsilon_min=epsilon_min,
        method=method,
        alpha_exponent=alpha_exponent,
    )
    return _Batch(world, int(runs), int(episodes), params, seed, int(max_steps)).run()


class _Batch:
    """The lock-step loop; arrays are indexed by run first."""

    def __init__(self, world, runs, episodes, params, seed, max_steps):
        self.world, self.runs, self.episodes, self.max_steps = world, runs, episodes, max_steps
        self.method = params.method
        self.alpha, self.gamma, self.exponent = params.alpha, params.gamma, params.alpha_exponent
        self.epsilon_decay, self.epsilon_min = params.epsilon_decay, params.epsilon_min
        self.rng = np.random.default_rng(seed)
        shape = (runs, world.n_states, world.n_actions)
        self.q = np.zeros(shape)
        # Double Q: tables A and B side by side on axis 1; ``q`` holds their mean.
        self.pair = np.zeros((runs, 2, *shape[1:])) if self.method == "double-q" else None
        self.visits = np.zeros(shape, dtype=np.int64) if self.exponent is not None else None
        self.epsilon = np.full(runs, params.epsilon)
        self.rewards = np.zeros((runs, episodes))
        self.lengths = np.zeros((runs, episodes), dtype=np.int64)

    def choose(self, runs: np.ndarray, states: np.ndarray) -> np.ndarray:
        """ε-greedy actions for ``runs`` in ``states``, ties broken at random."""
        rows = self.q[runs, states]
        n_actions = rows.shape[1]
        # One draw per run: a random key per action (ties), the ε roll, the random action.
        u = self.rng.random((len(runs), n_actions + 2))
        tied = rows == rows.max(axis=1, keepdims=True)
        greedy = np.argmax(np.where(tied, u[:, :n_actions] + 1.0, 0.0), axis=1)
        random_action = np.minimum((u[:, -1] * n_actions).astype(np.intp), n_actions - 1)
        return np.where(u[:, -2] < self.epsilon[runs], random_action, greedy)

    def run(self) -> BatchResult:
        world = self.world
        start, max_steps = world.start, self.max_steps
        runs = self.runs
        state = np.full(runs, start, dtype=np.intp)
        steps = np.zeros(runs, dtype=np.int64)
        total = np.zeros(runs)
        episode = np.zeros(runs, dtype=np.intp)
        live = np.arange(runs)
        sarsa = self.method == "sarsa"
        action = self.choose(live, state) if sarsa else None

        while live.size:
            s = state[live]
            a = action[live] if sarsa else self.choose(live, s)
            if world.slip > 0.0:
                u = self.rng.random(live.size)
                edges = world.cumulative[s, a]
                k = np.minimum((u >= edges[:, 0]).astype(np.intp) + (u >= edges[:, 1]), 2)
            else:
                k = 0
            arrived = world.next_state[s, a, k]
            gain = world.reward[s, a, k]
            terminated = world.done[s, a, k]
            steps[live] += 1
            total[live] += gain
            truncated = ~terminated & (steps[live] >= max_steps)

            upcoming = None
            if sarsa:
                upcoming = self.choose(live, arrived)
            future = self.future_value(live, arrived, upcoming)
            target = gain + self.gamma * future * ~terminated
            self.learn(live, s, a, target)

            state[live] = arrived
            if sarsa:
                action[live] = upcoming
            ended = terminated | truncated
            if ended.any():
                done = live[ended]
                self.rewards[done, episode[done]] = total[done]
                self.lengths[done, episode[done]] = steps[done]
                episode[done] += 1
                self.epsilon[done] = np.maximum(
                    self.epsilon_min, self.epsilon[done] * self.epsilon_decay
                )
                state[done], steps[done], total[done] = start, 0, 0.0
                live = live[episode[live] < self.episodes]
                if sarsa and live.size:
                    restarted = np.intersect1d(done, live, assume_unique=True)
                    action[restarted] = self.choose(restarted, state[restarted])
        return BatchResult(self.rewards, self.lengths, self.q, self.method)

    def future_value(self, live, arrived, upcoming) -> np.ndarray:
        """The bootstrap term of each run's target, before multiplying by γ."""
        if self.method == "q-learning":
            return self.q[live, arrived].max(axis=1)
        if self.method == "sarsa":
            return self.q[live, arrived, upcoming]
        if self.method == "expected-sarsa":
            rows = self.q[live, arrived]
            best = rows == rows.max(axis=1, keepdims=True)
            n_actions = rows.shape[1]
            eps = self.epsilon[live][:, None]
            policy = eps / n_actions + best * ((1.0 - eps) / best.sum(axis=1, keepdims=True))
            return (policy * rows).sum(axis=1)
        # Double Q: a coin picks the table to learn; the other one judges its best action.
        self._table = (self.rng.random(live.size) < 0.5).astype(np.intp)
        rows = self.pair[live, self._table, arrived]
        keys = np.where(rows == rows.max(axis=1, keepdims=True), self.rng.random(rows.shape) + 1, 0)
        best = np.argmax(keys, axis=1)
        return self.pair[live, 1 - self._table, arrived, best]

    def learn(self, live, s, a, target) -> None:
        """Move Q(s, a) of each live run toward its target."""
        if self.visits is None:
            step_size = self.alpha
        else:
            self.visits[live, s, a] += 1
            step_size = 1.0 / self.visits[live, s, a].astype(float) ** self.exponent
        if self.pair is None:
            old = self.q[live, s, a]
            self.q[live, s, a] = old + step_size * (target - old)
            return
        table = self._table
        old = self.pair[live, table, s, a]
        self.pair[live, table, s, a] = old + step_size * (target - old)
        self.q[live, s, a] = 0.5 * (self.pair[live, 0, s, a] + self.pair[live, 1, s, a])
