"""A student's functions at work: a simulation trained with them, a plan made with them.

``predict_with(td_update)`` does the same for a state-value rule on the random walk.
``train_with(q_update)`` runs whole episodes in which every update (and, with ``choose=``,
every choice) is the student's. It stops at the first step where the student's code gives no
usable answer, leaving the simulation as it was before that step, and says why. The result
shows as a picture of the learned values and greedy arrows with a line of numbers, so a
notebook cell needs nothing else.
"""

from __future__ import annotations

import numpy as np

from ...engine import presets
from ...engine.sandbox import Limits, Problem, call
from ...engine.simulation import Simulation
from ...engine.student import StudentCodeError, StudentLearner
from ...engine.world import GridWorld
from ..pictures import picture
from .planning import as_table

__all__ = ["Estimates", "Plan", "Training", "plan_with", "predict_with", "train_with"]


class Training:
    """What happened when a simulation learned with the student's functions.

    Attributes
    ----------
    simulation : Simulation
        The simulation, as it stood after the last complete step.
    episodes : int
        Episodes finished.
    problem : Problem or None
        Why training stopped early, if it did.
    role : str or None
        Which of the student's functions failed (``"update"`` or ``"ε-greedy"``).
    """

    def __init__(self, simulation: Simulation, episodes: int, problem, role) -> None:
        self.simulation = simulation
        self.episodes = episodes
        self.problem = problem
        self.role = role

    @property
    def learner(self) -> StudentLearner:
        """The simulation's learner, with its counts of updates and differences."""
        return self.simulation.learner

    def summary(self) -> str:
        """The run in a sentence or two."""
        sim, learner = self.simulation, self.learner
        if self.problem is not None:
            where = f"episode {sim.episode}, step {sim.step_in_episode + 1}"
            return f"Stopped at {where}: your {self.role} — {self.problem.describe()}"
        text = (
            f"{self.episodes} episodes, {sim.total_steps} steps on {sim.world.name or 'the map'}; "
            f"average reward of the last {min(50, self.episodes)} episodes: "
            f"{sim.average_reward(50):.1f}."
        )
        if learner.student_choose is not None:
            text += " Your ε-greedy chose every action."
        if learner.student_update is not None:
            if learner.differences == 0:
                text += f" Your update agreed with the engine's on all {learner.updates} updates."
            else:
                text += (
                    f" Your update differed from the engine's on {learner.differences} of "
                    f"{learner.updates} updates (by up to {learner.largest_difference:.3g})."
                )
        return text

    def __repr__(self) -> str:
        return self.summary()

    def picture(self):
        """The learned values and greedy arrows, or None if nothing was learned."""
        if self.simulation.total_steps == 0:
            return None
        return picture(self.simulation, policy=True, agent=False, trail=False)

    def _ipython_display_(self) -> None:
        # Text and picture as two outputs: GitHub shows both in a saved notebook (it drops
        # an SVG embedded in HTML), and nbval compares the text.
        from IPython.display import display

        print(self.summary())
        shown = self.picture()
        if shown is not None:
            display(shown)


def train_with(
    update=None,
    *,
    choose=None,
    method: str = "q-learning",
    preset: str = "Cliff",
    world: GridWorld | None = None,
    episodes: int = 200,
    alpha: float = 0.5,
    gamma: float = 0.9,
    epsilon: float = 0.1,
    max_steps: int = 100,
    seed: int = 0,
) -> Training:
    """Train a simulation whose updates (and choices, with ``choose``) are the student's.

    Parameters
    ----------
    update : callable, optional
        The student's update rule for ``method``; None uses the engine's.
    choose : callable, optional
        The student's ε-greedy ``fn(q_row, epsilon, rng)``; None uses the engine's.
    method : {"q-learning", "sarsa", "expected-sarsa"}
        Which rule ``update`` implements.
    preset, world
        Where to learn: a preset's name, or any world.
    episodes, alpha, gamma, epsilon, max_steps, seed
        As for :class:`~qwidget.engine.agents.QLearner` and
        :class:`~qwidget.engine.simulation.Simulation`.

    Returns
    -------
    Training
        Shows as the learned values and greedy arrows with a summary; if a function failed,
        says which, where and why.
    """
    world = presets.load(preset) if world is None else world
    learner = StudentLearner(
        world.n_states,
        update=update,
        choose=choose,
        limits=Limits(seconds=2.0),
        method=method,
        alpha=alpha,
        gamma=gamma,
        epsilon=epsilon,
        seed=seed,
    )
    simulation = Simulation(world, learner, max_steps=max_steps)
    while simulation.episode < episodes:
        before = simulation.snapshot()
        try:
            simulation.step()
        except StudentCodeError as error:
            simulation.restore(before)
            return Training(simulation, simulation.episode, error.problem, error.role)
    return Training(simulation, simulation.episode, None, None)


class Plan:
    """A student's value iteration run on one world: the table, or why there is none."""

    def __init__(self, world: GridWorld, gamma: float, q, problem: Problem | None) -> None:
        self.world, self.gamma, self.q, self.problem = world, gamma, q, problem

    def summary(self) -> str:
        """The plan in a sentence: the value of the start, or why there is no table."""
        if self.problem is not None:
            return f"Your value iteration gave no table: {self.problem.describe()}"
        best = float(np.max(self.q[self.world.start]))
        return (
            f"Your Q* of {self.world.name or 'the map'} with γ = {self.gamma:g}: the start is "
            f"worth {best:.6g}; the arrows show the greedy policy."
        )

    def __repr__(self) -> str:
        return self.summary()

    def _ipython_display_(self) -> None:
        from IPython.display import display

        print(self.summary())
        if self.q is not None:
            display(picture(self.world, self.q, policy=True, values=True, agent=False))


def plan_with(value_iteration, *, preset: str = "Cliff", world=None, gamma: float = 0.9) -> Plan:
    """Run the student's ``value_iteration(world, gamma)`` once and show what it found."""
    world = presets.load(preset) if world is None else world
    outcome = call(value_iteration, (world, gamma), Limits(seconds=20.0, steps=200_000_000))
    table = outcome if isinstance(outcome, Problem) else as_table(outcome.value, world)
    if isinstance(table, Problem):
        return Plan(world, gamma, None, table)
    return Plan(world, gamma, table, None)


class Estimates:
    """A student's TD(0) run on the random walk, beside the engine's from the same episodes.

    Attributes
    ----------
    yours, engine : numpy.ndarray or None
        The estimates after the last episode (the student's None if their function failed).
    true : numpy.ndarray
        The exact values V^π of the random policy.
    episodes : int
        How many episodes both learned from.
    problem : Problem or None
        Why the student's function gave no usable answer, if it did not.
    """

    def __init__(self, world: GridWorld, yours, engine, true, episodes: int, problem) -> None:
        self.world, self.yours, self.engine, self.true = world, yours, engine, true
        self.episodes, self.problem = episodes, problem

    def _rms(self, values: np.ndarray) -> float:
        states = self.world.open_states
        return float(np.sqrt(np.mean((values[states] - self.true[states]) ** 2)))

    def summary(self) -> str:
        """The run in a few lines: both estimates, and their RMS errors."""
        if self.problem is not None:
            return f"Your TD(0) update gave no usable answer: {self.problem.describe()}"
        states = np.flatnonzero(self.world.open_states)

        def row(values) -> str:
            return "  ".join(f"{values[s]:>6.3f}" for s in states)

        cells = "  ".join(f"{str(self.world.position(int(s))):>6}" for s in states)
        return (
            f"After {self.episodes} episodes of {self.world.name or 'the map'}, the same ones "
            "for both:\n"
            f"  state     {cells}\n"
            f"  yours     {row(self.yours)}   RMS error {self._rms(self.yours):.3f}\n"
            f"  engine's  {row(self.engine)}   RMS error {self._rms(self.engine):.3f}\n"
            f"  true V^π  {row(self.true)}"
        )

    def __repr__(self) -> str:
        return self.summary()


class _Stopped(Exception):
    def __init__(self, problem: Problem) -> None:
        super().__init__(problem.message)
        self.problem = problem


def predict_with(
    td_update,
    *,
    preset: str = "RandomWalk",
    episodes: int = 100,
    alpha: float = 0.1,
    seed: int = 0,
) -> Estimates:
    """Learn V^π of the random policy with the student's ``td_update`` in every step.

    Parameters
    ----------
    td_update : callable
        ``fn(v, s, r, s_next, terminated, alpha, gamma)``, as for ``grade.td_prediction``.
    preset : str
        The world (γ = 1, the random policy, every episode from the start).
    episodes, alpha, seed
        As for ``qw.predict_values``; the engine's TD(0) learns from the very same episodes.

    Returns
    -------
    Estimates
        Shows as the two estimates with their RMS errors against the true values.
    """
    from ...engine.planning import evaluate_policy
    from ...engine.prediction import predict_values
    from .targets import read_value

    world = presets.load(preset)
    uniform = np.full((world.n_states, world.n_actions), 1.0 / world.n_actions)
    true = (evaluate_policy(world, uniform, 1.0) * uniform).sum(axis=1)
    limits = Limits(seconds=2.0)

    def update(values, s, r, s_next, terminated, alpha, gamma):
        before = np.array(values, dtype=float)
        v = before.copy()
        outcome = call(td_update, (v, s, r, s_next, terminated, alpha, gamma), limits)
        value = read_value(outcome, v, before, s)
        if isinstance(value, Problem):
            raise _Stopped(value)
        return value

    options = dict(method="td", alpha=alpha, gamma=1.0, episodes=episodes, seed=seed)
    engine = predict_values(world, **options)[-1]
    try:
        yours = predict_values(world, update=update, **options)[-1]
    except _Stopped as stop:
        return Estimates(world, None, engine, true, episodes, stop.problem)
    return Estimates(world, yours, engine, true, episodes, None)
