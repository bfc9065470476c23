"""Dynamic programming beside TD learning: the widget's DP policy π, and Q* for the views.

:class:`Planner` holds what the Sweep, Evaluate and Improve buttons work with. The backups are
the engine's (``Simulation.sweep``, ``qwidget.engine.planning``); this module only keeps π in
step with the map and knows no widget library. A policy here, as everywhere in qwidget, is an
array of action probabilities per state, never a function.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from ..engine.planning import as_policy, greedy_probabilities
from ..engine.simulation import SWEEPS, Simulation, Sweep
from ..engine.world import GridWorld
from . import views
from .colours import DEFAULT, Look
from .running import entry
from .scene import Picture
from .traits import refusing
from .views import OptimalCache

__all__ = ["Planner", "DynamicProgramming", "uniform_policy"]


def uniform_policy(world: GridWorld) -> np.ndarray:
    """Each action with probability 1/4 in every open cell (rows of closed cells are 0)."""
    shape = (world.n_states, world.n_actions)
    return np.where(world.open_states[:, None], np.full(shape, 1.0 / world.n_actions), 0.0)


class Planner:
    """The DP policy π (uniformly random at first) and the Q* cache of the views.

    π follows the map: after an edit, cells that are still open keep their row, cells that
    opened get the uniform one, and closed cells none; a world of another size starts afresh.
    """

    def __init__(self, world: GridWorld) -> None:
        #: Q* of the current world and γ, for the q* and error views.
        self.optimal = OptimalCache()
        self.reset(world)

    def picture(self, view: str, sim: Simulation, look: Look = DEFAULT) -> Picture:
        """What the view ``view`` shows of ``sim`` in ``look`` (Q* from the cache, if it
        needs it)."""
        world, learner = sim.world, sim.learner
        optimal = lambda: self.optimal(world, learner.gamma)  # noqa: E731
        shown = views.picture(view, views.Sources(world, learner, optimal, look))
        # The cells and the legend follow the look even in a view that does not know it.
        return shown if shown.look is look else dataclasses.replace(shown, look=look)

    def reset(self, world: GridWorld) -> None:
        """π back to uniformly random on ``world``."""
        self._world, self._policy = world, uniform_policy(world)

    def policy(self, world: GridWorld) -> np.ndarray:
        """π on ``world``, as ``(n_states, 4)`` probabilities (read-only)."""
        if world is not self._world:
            if self._policy.shape[0] != world.n_states:
                self.reset(world)
            else:
                kept = world.open_states & self._world.open_states
                policy = uniform_policy(world)
                policy[kept] = self._policy[kept]
                self._world, self._policy = world, policy
        view = self._policy.view()
        view.flags.writeable = False
        return view

    def set_policy(self, world: GridWorld, policy) -> None:
        """Make ``policy`` (probabilities or actions, see ``as_policy``) π on ``world``.

        Raises
        ------
        ValueError
            If it is no policy of ``world``; π is unchanged then.
        """
        self._policy, self._world = as_policy(world, policy), world

    def sweep(self, sim: Simulation, kind: str) -> Sweep:
        """One synchronous backup of ``sim``'s Q: ``"optimality"`` or ``"evaluation"`` of π."""
        if kind not in SWEEPS:
            return sim.sweep(kind)  # the engine's message lists the kinds
        policy = self.policy(sim.world) if kind == "evaluation" else None
        return sim.sweep(kind, policy=policy)

    def improve(self, sim: Simulation) -> int:
        """Make π greedy in ``sim``'s Q (ties keep π's action); how many cells changed."""
        world = sim.world
        current = self.policy(world)
        improved = greedy_probabilities(world, sim.learner.q, current)
        changed = int(np.count_nonzero((improved != current).any(axis=1)))
        self._policy = improved
        return changed


class DynamicProgramming:
    """The widget's dynamic-programming methods and buttons (``QLearningWidget`` has them).

    They use the widget's ``_planner`` (a :class:`Planner`), ``_simulation``, ``panels``,
    ``pause()``, ``render()`` and its ``show_dp_policy`` trait.
    """

    @entry
    def sweep(self, kind: str = "optimality") -> Sweep:
        """One synchronous Bellman backup of every Q (dynamic programming), then a repaint.

        ``"optimality"`` backs up ``R + γ max Q(s', ·)`` (repeated, Q reaches Q*: value
        iteration); ``"evaluation"`` the Bellman expectation of ``dp_policy`` (repeated, Q
        reaches Q^π). Sweeps and steps mix; the Q-update panel shows the sweep's largest
        change and the log lists it. Returns the engine's ``Sweep`` record.
        """
        with refusing():
            record = self._planner.sweep(self._simulation, kind)
        self.render()
        return record

    @entry
    def improve(self) -> int:
        """Make ``dp_policy`` greedy in the current Q (policy improvement), then repaint.

        Alternating ``sweep("evaluation")`` and ``improve()`` is policy iteration: Q reaches
        Q*. Returns how many cells changed their action.
        """
        changed = self._planner.improve(self._simulation)
        done = "π was already greedy in Q" if not changed else f"π changed in {changed} cells"
        self.panels.say(f"Policy improvement: {done}.")
        self.render()
        return changed

    @property
    def dp_policy(self) -> np.ndarray:
        """The DP policy π: ``(n_states, 4)`` action probabilities (an array, never a
        function), uniformly random at first and after Reset All; read-only. Assign
        probabilities or one action per state to set it; ``show_dp_policy`` draws it."""
        return self._planner.policy(self._simulation.world)

    @dp_policy.setter
    @entry
    def dp_policy(self, policy) -> None:
        with refusing():
            self._planner.set_policy(self._simulation.world, policy)
        self.render()

    def _planned(self, action: Callable, *args, uses_pi: bool = False) -> None:
        """A DP button: pause, show π if the button uses it, then sweep or improve."""
        self.pause()
        self.panels.say("")
        if uses_pi:
            self.show_dp_policy = True
        action(*args)
