"""Two to four update rules side by side on one world, with common random numbers.

A :class:`Comparison` holds one :class:`~qwidget.engine.simulation.Simulation` per method, all
on the same world with the same parameters and the same seed, and steps or trains them
together. :meth:`Comparison.repeat` then asks whether what one run showed holds over many:
``k`` seeded runs per method with the batch engine (:func:`~qwidget.engine.batch.train_batch`),
summarised as a mean learning curve with a band, how many runs found the safe route, and the
reward over the last episodes.

What is shared (common random numbers). Every learner is seeded with the comparison's seed, so
each gets the same stream per purpose (``choices``, ``ties``, ``coin``; see
``qwidget.engine.randomness.Streams``), and every simulation derives the same slip stream (and
rewards' noise stream) from it:

- The slips (and the rewards' noise) take one number per step: step t of every method meets the
  same number, always.
- The ε roll, and the random action when it explores, come from ``choices``: action t of every
  method meets the same roll while their draw counts agree, that is while they have explored
  equally often (with equal ε they do: the same roll explores in both) and no Sarsa rule has
  drawn a spare a' at a truncated episode's end. ε decay breaks the agreement at the first
  episode that ends at different steps, since ε then differs.
- Ties are broken from ``ties``, a stream of its own, because tables differ in where they tie:
  a tie in one method moves only that stream, and the ε rolls stay aligned.
- Double Q's coin (``coin``) and Dyna's planning draws belong to one method each (the methods
  of a comparison differ), so they are shared with nobody.

What cannot be shared: once the agents stand in different cells, the same number means a
different outcome (another cell, another slip edge), and episodes end at different steps, so
"step t" of one method is in another episode than step t of another.

The greedy route (:func:`greedy_route`) follows a best action of Q from the start along the
intended moves (no slips) until a terminal cell, a cell already on the route, or one move per
state. Among equal best values it takes the first (UP, DOWN, LEFT, RIGHT) that leads to a cell
not yet on the route, as an agent breaking ties at random would sooner or later do. The route
is *edge* if it reaches a goal and walks along a row or column of pits: it moves at least once
from a cell next to a pit (above, below or beside one) to another such cell; *safe* if it
reaches a goal without that (touching the edge where it turns is allowed); *none* if it does
not reach a goal (it loops, falls into a pit or stops). In CliffWalking Sutton & Barto's
optimal route runs along the cliff for ten moves (edge); the safer route goes through the rows
above (safe). In a world without pits every route to a goal is safe.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import numpy as np

from . import checks, experiment, files
from .agents import ALL_METHODS, METHODS, QLearner, check_method
from .batch import train_batch
from .simulation import Simulation, StepRecord
from .world import DEFAULT_MAX_STEPS, GridWorld

__all__ = [
    "Comparison",
    "Repeat",
    "Route",
    "ROUTES",
    "LAST_EPISODES",
    "greedy_route",
    "FORMAT",
    "VERSION",
]

#: The episodes whose mean reward summarises a run ("the last 100 episodes").
LAST_EPISODES = 100
#: How many methods a comparison holds, at least and at most.
SIZES = (2, 4)
#: The kinds of greedy route, as :func:`greedy_route` classifies them.
ROUTES = ("safe", "edge", "none")
FORMAT = "qwidget-comparison"
VERSION = 1


@dataclass(frozen=True)
class Route:
    """Where the greedy actions of a Q table lead from the start (see :func:`greedy_route`).

    Attributes
    ----------
    states : tuple of int
        The cells visited, the start first.
    kind : str
        ``"safe"``, ``"edge"`` or ``"none"`` (see the module's docstring).
    ties : int
        In how many cells of the route several actions were best (a fresh table ties
        everywhere): the route there is one of several, not yet what Q settled on.
    """

    states: tuple[int, ...]
    kind: str
    ties: int = 0

    @property
    def length(self) -> int | None:
        """Moves to the goal, or None when the route does not reach one."""
        return len(self.states) - 1 if self.kind != "none" else None


def _next_to_pits(world: GridWorld) -> np.ndarray:
    """``(n_states,)`` whether a cell has a pit above, below or beside it."""
    pits = world.pits.reshape(world.rows, world.cols)
    near = np.zeros_like(pits)
    near[1:, :] |= pits[:-1, :]
    near[:-1, :] |= pits[1:, :]
    near[:, 1:] |= pits[:, :-1]
    near[:, :-1] |= pits[:, 1:]
    return near.reshape(-1)


def greedy_route(world: GridWorld, q: np.ndarray) -> Route:
    """The greedy route of ``q`` in ``world`` from the start, classified.

    Parameters
    ----------
    world : GridWorld
        The world to walk in (its intended moves: no slips).
    q : numpy.ndarray
        ``(n_states, 4)`` the table whose greedy actions are followed (ties as in the
        module's docstring, so the walk is determined).

    Returns
    -------
    Route

    Raises
    ------
    ValueError
        If ``q`` does not have one row per state of ``world``.
    """
    q = np.asarray(q, dtype=float)
    if q.shape != (world.n_states, world.n_actions):
        raise ValueError(
            f"q must have shape ({world.n_states}, {world.n_actions}) for this world, got {q.shape}"
        )
    best = q == q.max(axis=1, keepdims=True)  # exact ties, as the learner's choice sees them
    moves = world.transitions
    state, visited = world.start, [world.start]
    seen = {world.start}
    ties = 0
    for _ in range(world.n_states):
        targets = [int(moves[state][a][0][0]) for a in np.flatnonzero(best[state])]
        ties += len(targets) > 1
        fresh = [target for target in targets if target not in seen]
        state = fresh[0] if fresh else targets[0]
        visited.append(state)
        # A pit in "restart" mode leads back to the start: a cell already seen, a loop.
        if world.terminal[state] or state in seen:
            break
        seen.add(state)
    if not (world.terminal[state] and world.goal[state]):
        return Route(tuple(visited), "none", ties)
    near = _next_to_pits(world)
    along = any(near[a] and near[b] for a, b in zip(visited[:-1], visited[1:], strict=True))
    return Route(tuple(visited), "edge" if along else "safe", ties)


def _label(method: str) -> str:
    return ALL_METHODS.get(method, method)


@dataclass(frozen=True)
class Repeat:
    """What :meth:`Comparison.repeat` found: ``runs`` seeded runs of each method.

    Attributes
    ----------
    methods : tuple of str
        The methods, in the comparison's order.
    episode_rewards : numpy.ndarray
        ``(methods, runs, episodes)`` each run's reward per episode.
    routes : tuple of tuple of str
        ``routes[m][r]``: the kind of greedy route (``ROUTES``) run ``r`` of method ``m``
        ended with.
    seed : int
        The seed the runs were drawn from.
    """

    methods: tuple[str, ...]
    episode_rewards: np.ndarray
    routes: tuple[tuple[str, ...], ...]
    seed: int

    @property
    def runs(self) -> int:
        """Runs per method."""
        return self.episode_rewards.shape[1]

    @property
    def episodes(self) -> int:
        """Episodes per run."""
        return self.episode_rewards.shape[2]

    @property
    def mean_curve(self) -> np.ndarray:
        """``(methods, episodes)`` the reward per episode averaged over the runs."""
        return self.episode_rewards.mean(axis=1)

    @property
    def band(self) -> np.ndarray:
        """``(methods, episodes)`` one standard error of :attr:`mean_curve` (the runs' standard
        deviation over √runs; 0 with a single run): the curve ± band covers about 68 % of
        where the mean of many more runs would fall."""
        if self.runs < 2:
            return np.zeros(self.mean_curve.shape)
        return self.episode_rewards.std(axis=1, ddof=1) / math.sqrt(self.runs)

    @property
    def window(self) -> int:
        """The episodes :attr:`last_rewards` averages: the last 100, or all if fewer."""
        return min(LAST_EPISODES, self.episodes)

    @property
    def last_rewards(self) -> np.ndarray:
        """``(methods, runs)`` each run's mean reward over its last :attr:`window` episodes
        (online: the reward the ε-greedy agent collected while learning)."""
        return self.episode_rewards[:, :, -self.window :].mean(axis=2)

    @property
    def last_mean(self) -> np.ndarray:
        """``(methods,)`` :attr:`last_rewards` averaged over the runs."""
        return self.last_rewards.mean(axis=1)

    @property
    def last_sd(self) -> np.ndarray:
        """``(methods,)`` the standard deviation of :attr:`last_rewards` over the runs (0 with a
        single run): how much one run's result varies."""
        if self.runs < 2:
            return np.zeros(len(self.methods))
        return self.last_rewards.std(axis=1, ddof=1)

    def count(self, kind: str = "safe") -> tuple[int, ...]:
        """How many runs of each method ended with a greedy route of ``kind``."""
        kind = checks.one_of("route kind", kind, ROUTES)
        return tuple(sum(route == kind for route in runs) for runs in self.routes)

    def describe(self) -> str:
        """The result in words: the safe routes, then the reward over the last episodes.

        Examples
        --------
        ``"safe route in 27 of 30 Sarsa runs, 0 of 30 Q-learning runs; mean reward over the
        last 100 episodes −25.9 ± 7.1 vs −49.7 ± 6.8 (± sd over runs)"``
        """
        counts = [
            f"{count} of {self.runs} {_label(method)} runs"
            for method, count in zip(self.methods, self.count("safe"), strict=True)
        ]
        each = [
            f"{_minus(mean)} ± {sd:.1f}"
            for mean, sd in zip(self.last_mean, self.last_sd, strict=True)
        ]
        if len(each) == 2:  # in the order of the counts, as the textbook compares two
            rewards = " vs ".join(each)
        else:  # with more, each number names its method
            named = zip(self.methods, each, strict=True)
            rewards = ", ".join(f"{_label(method)} {text}" for method, text in named)
        last = f"the last {self.window} episodes" if self.window > 1 else "the last episode"
        return (
            f"safe route in {', '.join(counts)}; mean reward over {last} {rewards} (± sd over runs)"
        )


def _minus(value: float) -> str:
    """``value`` with one decimal and a typographic minus sign."""
    text = f"{value:.1f}"
    if text in ("-0.0", "0.0"):
        return "0.0"
    return text.replace("-", "−")


class Comparison:
    """Two to four update rules on one world, with the same seed: side by side, step by step.

    Parameters
    ----------
    world : GridWorld
        The world every method learns in.
    methods : sequence of str
        Two to four different rules (``qwidget.ALL_METHODS``), e.g. ``("q-learning", "sarsa")``.
    alpha, gamma, epsilon, epsilon_decay, epsilon_min
        As for :class:`~qwidget.engine.agents.QLearner`, the same for every method; ``gamma``
        is the world's suggestion (``world.gamma``) if omitted, or 1.
    seed : int or None
        Seeds every learner and simulation alike (the common random numbers of the module's
        docstring); None draws one at random, which :attr:`seed` then holds.
    max_steps : int, optional
        Steps after which an episode is truncated; the world's suggestion if omitted, or 100.

    Attributes
    ----------
    simulations : tuple of Simulation
        One per method, in the order of ``methods``.
    methods : tuple of str
        The rules compared.
    seed : int
        The seed every learner and simulation got.

    Raises
    ------
    ValueError
        If there are fewer than two or more than four methods, a method is unknown or given
        twice, or a parameter is outside its range.

    Examples
    --------
    >>> import qwidget as qw
    >>> from qwidget.engine.comparison import Comparison
    >>> cliff = qw.presets.load("CliffWalking")
    >>> both = Comparison(cliff, ("q-learning", "sarsa"), alpha=0.5, gamma=1.0, epsilon=0.1)
    >>> first = both.step()           # one step of each, the same ε roll for both
    >>> first[0].choice.roll == first[1].choice.roll
    True
    >>> result = both.repeat(runs=5, episodes=50, seed=1)
    >>> result.mean_curve.shape
    (2, 50)
    """

    def __init__(
        self,
        world: GridWorld,
        methods=("q-learning", "sarsa"),
        *,
        alpha: float = 0.5,
        gamma: float | None = None,
        epsilon: float = 0.1,
        epsilon_decay: float = 1.0,
        epsilon_min: float = 0.0,
        seed: int | None = 0,
        max_steps: int | None = None,
    ) -> None:
        if not isinstance(world, GridWorld):
            raise ValueError(f"world must be a qwidget.GridWorld, got {world!r}")
        self.methods = check_methods(methods)
        seed = checks.seed(seed)
        if seed is None:  # one fresh seed for all, or they would share nothing
            seed = int(np.random.SeedSequence().generate_state(1)[0])
        self.seed = seed
        if gamma is None:
            gamma = 1.0 if world.gamma is None else world.gamma
        if max_steps is None:
            max_steps = world.max_steps or DEFAULT_MAX_STEPS
        params = dict(
            alpha=alpha,
            gamma=gamma,
            epsilon=epsilon,
            epsilon_decay=epsilon_decay,
            epsilon_min=epsilon_min,
        )
        self.simulations = tuple(
            Simulation(
                world,
                QLearner(world.n_states, method=method, seed=seed, **params),
                max_steps=max_steps,
            )
            for method in self.methods
        )

    @classmethod
    def of(cls, simulations) -> Comparison:
        """A comparison of existing simulations (e.g. loaded ones), checked to fit together.

        Raises
        ------
        ValueError
            If they are not 2 to 4 simulations of different methods on one world.
        """
        simulations = tuple(simulations)
        for sim in simulations:
            if not isinstance(sim, Simulation):
                raise ValueError(f"a comparison holds qwidget.Simulation objects, got {sim!r}")
        methods = check_methods([sim.learner.method for sim in simulations])
        world = simulations[0].world
        for sim in simulations[1:]:
            if sim.world != world:
                raise ValueError(
                    f"every simulation of a comparison must be on one world: {sim.world!r} "
                    f"differs from {world!r}"
                )
        made = cls.__new__(cls)
        made.methods = methods
        made.seed = simulations[0].learner.seed
        made.simulations = simulations
        return made

    # -- what they share --------------------------------------------------------------------

    @property
    def world(self) -> GridWorld:
        """The world every method learns in."""
        return self.simulations[0].world

    @property
    def learners(self) -> tuple[QLearner, ...]:
        """Each simulation's learner."""
        return tuple(sim.learner for sim in self.simulations)

    def set_params(self, **params) -> None:
        """Give every learner the same new parameters (``QLearner.set_params``).

        Raises
        ------
        ValueError
            For a bad value; no learner changes then.
        """
        # Checked on a spare learner first, so a bad value leaves every learner as it was.
        spare = QLearner(**self.learners[0].config())
        spare.set_params(**params)
        for learner in self.learners:
            learner.set_params(**params)

    # -- acting -----------------------------------------------------------------------------

    def step(self) -> tuple[StepRecord, ...]:
        """One step of every simulation, in the order of :attr:`methods`."""
        return tuple(sim.step() for sim in self.simulations)

    def train(self, episodes: int) -> np.ndarray:
        """Train every simulation ``episodes`` whole episodes (``Simulation.train``).

        Returns
        -------
        numpy.ndarray
            ``(methods, episodes)`` each episode's total reward.

        Raises
        ------
        ValueError
            If ``episodes`` is not a non-negative integer.
        """
        episodes = checks.non_negative_int("episodes", episodes)
        return np.stack([sim.train(episodes) for sim in self.simulations])

    def reset_all(self) -> None:
        """Forget everything in every simulation: the same seeds replay the same runs."""
        for sim in self.simulations:
            sim.reset_all()

    def routes(self) -> tuple[Route, ...]:
        """Each method's greedy route now (see :func:`greedy_route`)."""
        return tuple(greedy_route(sim.world, sim.learner.q) for sim in self.simulations)

    def last_rewards(self) -> tuple[float | None, ...]:
        """Each method's mean reward over its last 100 finished episodes (None before one)."""
        return tuple(
            sim.average_reward(LAST_EPISODES) if sim.episode_rewards.size else None
            for sim in self.simulations
        )

    # -- many runs --------------------------------------------------------------------------

    def repeat(self, runs: int = 30, episodes: int = 500, seed: int | None = 0) -> Repeat:
        """``runs`` fresh seeded runs of each method with the batch engine, summarised.

        Every run starts afresh on :attr:`world` with the learners' current α, γ, ε and ε
        decay and the simulations' ``max_steps``; the live simulations are left as they are.
        The runs of all methods are drawn from ``seed``; within the batch engine they share
        no random numbers draw by draw (its one generator hands them out by method), so
        the methods' runs are independent samples.

        Parameters
        ----------
        runs : int
            Runs per method.
        episodes : int
            Episodes per run.
        seed : int or None
            Seeds the runs (None: fresh entropy, which ``Repeat.seed`` then holds).

        Returns
        -------
        Repeat

        Raises
        ------
        ValueError
            If a method is not one of the batch engine's one-step rules (the message names
            them), or ``runs`` or ``episodes`` is not a positive integer.
        """
        runs, episodes, seed = self.check_repeat(runs, episodes, seed)
        rewards, routes = [], []
        for sim in self.simulations:
            learner = sim.learner
            batch = train_batch(
                sim.world,
                runs=runs,
                episodes=episodes,
                method=learner.method,
                alpha=learner.alpha,
                gamma=learner.gamma,
                epsilon=learner.initial_epsilon,
                epsilon_decay=learner.epsilon_decay,
                epsilon_min=learner.epsilon_min,
                seed=seed,
                max_steps=sim.max_steps,
            )
            rewards.append(batch.episode_rewards)
            routes.append(tuple(greedy_route(sim.world, q).kind for q in batch.q))
        return Repeat(self.methods, np.stack(rewards), tuple(routes), seed)

    def check_repeat(self, runs: int, episodes: int, seed: int | None) -> tuple[int, int, int]:
        """The arguments of :meth:`repeat`, checked, with a None seed drawn; before a long
        Repeat starts, so that bad ones change nothing.

        Raises
        ------
        ValueError
            As :meth:`repeat`.
        """
        others = [method for method in self.methods if method not in METHODS]
        if others:
            raise ValueError(
                f"Repeat runs the one-step rules ({', '.join(METHODS)}) with the batch engine, "
                f"not {', '.join(others)}"
            )
        runs = checks.positive_int("runs", runs)
        episodes = checks.positive_int("episodes", episodes)
        seed = checks.seed(seed)
        if seed is None:
            seed = int(np.random.SeedSequence().generate_state(1)[0])
        return runs, episodes, seed

    # -- saving -----------------------------------------------------------------------------

    def to_dict(self) -> dict:
        """Every simulation as JSON-ready values (``Simulation.to_dict``), in order."""
        return {
            "format": FORMAT,
            "version": VERSION,
            "simulations": [sim.to_dict() for sim in self.simulations],
        }

    @classmethod
    def from_dict(cls, data: dict) -> Comparison:
        """Rebuild a comparison from :meth:`to_dict`'s output, checking every part.

        Raises
        ------
        ValueError
            If it is not a comparison, is from a newer version, or a simulation is malformed
            or does not fit with the others.
        """
        if not isinstance(data, dict) or data.get("format") != FORMAT:
            raise ValueError(f"not a qwidget comparison (no 'format': {FORMAT!r})")
        version = data.get("version")
        if not checks.is_int(version) or version < 1:
            raise ValueError(
                f"the comparison's version must be a positive integer, got {version!r}"
            )
        if version > VERSION:
            raise ValueError(
                f"saved by a newer qwidget (comparison version {version}; this one reads up to "
                f"{VERSION}): upgrade qwidget to load it"
            )
        saved = data.get("simulations")
        if not isinstance(saved, list):
            raise ValueError("a comparison holds a list of 'simulations'")
        return cls.of(Simulation.from_dict(entry) for entry in saved)

    def save(self, path) -> None:
        """Write every simulation to ``path`` as one JSON file, atomically (a failed save
        leaves an older file intact)."""
        files.write_text(path, json.dumps(self.to_dict(), allow_nan=False, indent=1))

    @classmethod
    def load(cls, path) -> Comparison:
        """Read a comparison written by :meth:`save`.

        Raises
        ------
        ValueError
            If the file is no qwidget comparison, is corrupt or from a newer version; the
            message starts with the file's name.
        """
        data = experiment.read(path)
        try:
            return cls.from_dict(data)
        except ValueError as error:
            raise ValueError(f"{path}: {error}") from None

    def __repr__(self) -> str:
        names = ", ".join(self.methods)
        episodes = [sim.episode for sim in self.simulations]
        return f"<Comparison {self.world!r} {names} episodes={episodes}>"


def check_methods(methods) -> tuple[str, ...]:
    """``methods`` as a tuple of 2 to 4 different known rules; else a ``ValueError``."""
    low, high = SIZES
    if isinstance(methods, str) or not hasattr(methods, "__iter__"):
        raise ValueError(
            f"methods must be a list of {low} to {high} update rules, e.g. "
            f"('q-learning', 'sarsa'), got {methods!r}"
        )
    checked = tuple(check_method(method) for method in methods)
    if not low <= len(checked) <= high:
        raise ValueError(
            f"a comparison needs {low} to {high} methods, got {len(checked)}: {list(checked)}"
        )
    twice = sorted({method for method in checked if checked.count(method) > 1})
    if twice:
        raise ValueError(f"each method may appear once, got {', '.join(twice)} more than once")
    return checked
