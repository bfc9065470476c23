"""``QLearningWidget``: the whole simulation, live in a notebook, on top of the engine.

This module holds the widget's traits, the wiring of its controls to them, the public methods
and :meth:`QLearningWidget.render`; each other concern has a module of its own (running,
traits, parameters, controls, layout, errors, interaction, canvas, panels: see README.md).
Controls and clicks change the :class:`~qwidget.engine.simulation.Simulation`, never
re-implement it, then call ``render()``, which repaints what changed. Every entry point holds
the lock of :mod:`~qwidget.widget.running`: widget messages may arrive on a kernel subshell
thread while cells run in the main one.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import ipywidgets as widgets
import numpy as np
from traitlets import observe

from ..engine import checks
from ..engine.agents import ALL_METHODS
from ..engine.simulation import Simulation, StepRecord
from ..engine.world import PIT_MODES, Cell, GridWorld
from . import beyond, layout, panels, parameters, views
from .authoring import Exercise, screen_action
from .beyond_widget import RuleParameters, rule_sliders
from .canvas import CurvePainter, GridPainter, GridView
from .controls import SPEED_MAX, TOOL_NAMES, TRAIT_CONTROLS, bind, build_controls
from .dp import DynamicProgramming, Planner
from .driving import Driving
from .errors import ErrorArea
from .interaction import GridInput, edit_cell
from .looks import Looks
from .parameters import CUSTOM, METHOD_LABELS, Learning
from .reach import Reachable
from .running import IDLE_AFTER, RUNNING, TRAINING, Runner, entry, serialized
from .scene import Picture
from .snapshot import Snapshot
from .traits import Choice, Flag, Milliseconds, Seconds, UnitInterval, instance_of, refusing

__all__ = ["QLearningWidget"]


class QLearningWidget(
    Snapshot, widgets.VBox, DynamicProgramming, Driving, Looks, Exercise, RuleParameters, Reachable
):
    """Tabular Q-learning in a gridworld, live: grid, Q triangles, heatmap and the arithmetic.

    Parameters
    ----------
    preset : str
        The environment, one of ``qwidget.presets.names()`` (case is ignored).
    alpha, gamma, epsilon : float
        Learning rate in (0, 1], discount in [0, 1], exploration rate in [0, 1].
    speed : int
        Milliseconds per step while running, 0 to 1000; 0 runs as fast as possible, painting
        about 25 frames a second.
    seed : int, optional
        Seeds the learner; the same seed replays the same run, also after Reset All.
    world : GridWorld, optional
        A world of your own instead of a preset (``preset`` then reads ``"Custom"``).
    simulation : Simulation, optional
        An existing simulation to show and drive (e.g. from ``Simulation.load``).
    method : str
        ``"q-learning"``, ``"sarsa"``, ``"expected-sarsa"``, ``"double-q"``, or one of the rules
        beyond one step: ``"n-step-sarsa"``, ``"sarsa-lambda"``, ``"dyna-q"``, ``"dyna-q+"``.
    n_step, lam, planning_steps, kappa
        Keywords (and traits) of those rules (``qw.QLearner``); shown only when they apply.
    decay_epsilon : bool
        Multiply ε by ``epsilon_decay`` after every episode, down to ``epsilon_min``.
    epsilon_decay, epsilon_min : float
        The decay factor and the floor, both in [0, 1].
    show_policy : bool
        Draw the greedy policy's arrows.
    view : str
        What the triangles show: ``"q"`` (Q), ``"q*"`` (the optimal Q), ``"error"``
        (Q − Q*, with the cells whose greedy action is wrong outlined) or ``"visits"``
        (updates per state and action) or ``"traces"`` (Sarsa(λ)'s eligibility); see
        ``qwidget.widget.views``.
    show_numbers : bool
        Print every triangle's value on it.
    edit_tool : str
        What a click on a cell does: ``"wall"``, ``"pit"``, ``"goal"``, ``"empty"``, ``"reward"``.
    max_steps : int, optional
        Steps before an episode is cut off; the preset's own limit (100 for the lesson
        grids) if omitted.
    cell_size : int, optional
        Pixels per cell; by default the grid is about 440 pixels wide.
    idle_after : float or None
        Seconds after which a run pauses by itself if nobody uses the widget or no view of it
        is open (10 minutes; None never pauses), so a forgotten tab does not hold a core.
    palette, theme, presentation : str, str, bool
        Colours, card and large type (``qwidget.widget.looks``), given as keywords.
    controls, locked, update, choose : optional
        Controls shown and locked (``widget.authoring``); the student's rules (``student_rules``).

    Attributes
    ----------
    simulation : Simulation
        The engine the widget drives; ``world`` is its world.
    dp_policy : numpy.ndarray
        The DP policy π that ``sweep(kind="evaluation")`` backs up and ``improve()`` makes
        greedy (``sweep``, ``improve`` and π live in ``qwidget.widget.dp``).

    Raises
    ------
    InvalidValue
        For a bad argument or trait value (a ``ValueError`` and a ``traitlets.TraitError``).

    Examples
    --------
    >>> w = QLearningWidget(preset="Cliff", seed=0)   # doctest: +SKIP
    >>> w.alpha = 0.5            # moves the slider too
    >>> w.train(200); w.step()   # Q-update panel shows the arithmetic of that step
    """

    alpha = UnitInterval(0.1, open_left=True, help="Learning rate α, in (0, 1].")
    gamma = UnitInterval(0.9, help="Discount factor γ, in [0, 1].")
    epsilon = UnitInterval(0.3, help="Exploration rate ε, in [0, 1]: the chance of a random move.")
    speed = Milliseconds(200, maximum=SPEED_MAX, help="Milliseconds per step, 0 (fastest) to 1000.")
    preset = Choice(
        "Simple", parameters.preset_names, help="The environment (see presets.names())."
    )
    edit_tool = Choice("wall", lambda _: TOOL_NAMES, help="What a click on a cell toggles.")
    running = Flag(False, help="Whether the agent is stepping on its own.")
    method = Choice("q-learning", lambda _: ALL_METHODS, aliases=METHOD_LABELS, help="Update rule.")
    decay_epsilon = Flag(False, help="Multiply ε by epsilon_decay after each episode.")
    epsilon_decay = UnitInterval(0.99, help="Factor applied to ε after each episode, in [0, 1].")
    epsilon_min = UnitInterval(0.01, help="Floor that decay never takes ε below, in [0, 1].")
    slip = UnitInterval(0.0, help="Chance in [0, 1] that a move slides to a perpendicular cell.")
    pit_mode = Choice("terminal", lambda _: PIT_MODES, help="What a pit does: terminal or restart.")
    show_policy = Flag(False, help="Draw the greedy action of every cell.")
    view = Choice("q", lambda _: views.VIEWS, help="What the triangles show: q, q*, error, visits.")
    show_numbers = Flag(False, help="Print every triangle's value on it.")
    show_dp_policy = Flag(False, help="Draw the DP policy π's arrows (dp_policy).")
    idle_after = Seconds(
        IDLE_AFTER, help="Seconds unused or unseen before a run pauses; None: never."
    )

    def __init__(
        self,
        preset: str = "Simple",
        alpha: float = 0.1,
        gamma: float = 0.9,
        epsilon: float = 0.3,
        speed: int = 200,
        seed: int | None = None,
        *,
        world: GridWorld | None = None,
        simulation: Simulation | None = None,
        method: str = "q-learning",
        decay_epsilon: bool = False,
        epsilon_decay: float = 0.99,
        epsilon_min: float = 0.01,
        show_policy: bool = False,
        view: str = "q",
        show_numbers: bool = False,
        edit_tool: str = "wall",
        max_steps: int | None = None,
        cell_size: int | None = None,
        idle_after: float | None = IDLE_AFTER,
        controls: list[str] | None = None,
        locked: list[str] | None = None,
        update: Callable | None = None,
        choose: Callable | None = None,
        **kwargs,
    ) -> None:
        self._ready = self._closed = False
        super().__init__(**kwargs)
        self._generation = 0
        self._curve_key: tuple[int, int] | None = None
        self._custom_world: GridWorld | None = None
        self._runner = Runner(
            step=lambda: self._learn_step(),  # the student's rule, if any (student_rules)
            train=lambda episodes: self._learn_train(episodes),
            repaint=lambda: self.render(),
            report=lambda error: self._reported(error),
            on_state=self._on_runner_state,
            on_progress=lambda done, total: self._ui.show_progress(done, total),
            on_trained=self._trained,
            on_idle=lambda reason: self.panels.say(panels.idle_message(reason), warn=True),
            watched=lambda: bool(self._view_count),
        )
        with refusing():  # a bad argument is an InvalidValue, like a bad trait value
            self.seed = checks.seed(seed)
            if simulation is not None:
                instance_of("simulation", simulation, Simulation)
                world = parameters.first_world(simulation)
            if world is not None:
                instance_of("world", world, GridWorld)
                preset = parameters.preset_of(world)
                self._custom_world = world if preset == CUSTOM else None
            self.preset = preset
            self.alpha, self.gamma, self.epsilon, self.speed = alpha, gamma, epsilon, speed
            self.method, self.decay_epsilon = method, decay_epsilon
            self._take_rule_arguments()
            self.epsilon_decay, self.epsilon_min = epsilon_decay, epsilon_min
            self.show_policy, self.edit_tool, self.idle_after = show_policy, edit_tool, idle_after
            self.view, self.show_numbers = view, show_numbers
            if simulation is None:
                learning, seed = self._learning(), self.seed
                simulation = parameters.for_preset(self.preset, learning, seed, max_steps, world)
            self._simulation = simulation
            self._planner = Planner(simulation.world)
            self._adopt_traits(simulation)
            self._build(cell_size)
            self._author(controls, locked, update, choose)
        self._runner.speed = self.speed
        self._view_count = 0  # ipywidgets then counts the views the browsers show
        self._ready = True
        self.render(full=True)

    def _build(self, cell_size: int | None) -> None:
        self.painter = GridPainter(self._simulation.world, cell_size, target=layout.GRID_TARGET)
        self.curve = CurvePainter(width=layout.RIGHT_WIDTH - 24, height=140)
        #: The control widgets (``_ui.run``, ``_ui.alpha``, ...); see ``controls.Controls``.
        options = parameters.preset_options(self._custom_world)
        self._ui = build_controls(options, self.preset, rule_sliders())
        self.errors = ErrorArea()
        self.panels, self.children = layout.arrange(
            self.painter, self.curve, self._ui.box, self.errors, self._build_driving()
        )
        self.add_class("qw-root")
        self._show_look()
        self._wire()
        self._attach_reach()  # keyboard, screen readers, w.table(): reach.py

    def _wire(self) -> None:
        """Controls -> traits and methods; canvas events -> edits, hover and repaints."""
        c, guard = self._ui, self._guard
        for name, control in TRAIT_CONTROLS.items():
            bind(getattr(c, control), self, name, guard)
        c.run.on_click(guard(lambda _: self._toggle_run()))
        c.step.on_click(guard(lambda _: self._step_clicked()))
        c.reset_agent.on_click(guard(lambda _: self.reset_agent()))
        c.reset_all.on_click(guard(lambda _: self.reset_all()))
        c.train.on_click(guard(lambda _: self._train_clicked()))
        c.restore.on_click(guard(lambda _: self.restore_map()))
        c.sweep.on_click(guard(lambda _: self._planned(self.sweep)))
        c.evaluate.on_click(guard(lambda _: self._planned(self.sweep, "evaluation", uses_pi=True)))
        c.improve.on_click(guard(lambda _: self._planned(self.improve, uses_pi=True)))
        for name, button in c.tools.items():
            button.on_click(guard(lambda _, name=name: setattr(self, "edit_tool", name)))
        self._wire_rules(guard)
        c.show_tool(self.edit_tool)
        c.show_speed(self.speed)
        self._mouse = GridInput(
            self.painter,
            guard=guard,
            on_press=self._press,  # a locked map, the Reward tool, or else _pressed
            on_hover=self.render,
            on_ready=lambda: self.render(full=True),  # a reload or a new view starts blank
        )
        self.curve.canvas.on_client_ready(guard(self._on_curve_ready))
        self._wire_driving()

    def _guard(self, callback: Callable) -> Callable:
        """A control or canvas callback: serialised, an interaction, errors shown."""
        return self.errors.guard(screen_action(callback), before=self._runner.touch)

    # -- the traits and the engine ----------------------------------------------------------

    def _learning(self) -> Learning:
        return Learning.of_traits(self)

    @contextlib.contextmanager
    def _quietly(self) -> Iterator[None]:
        """Set traits without their side effects (they describe what already is)."""
        ready, self._ready = self._ready, False
        try:
            yield
        finally:
            self._ready = ready

    def _adopt_traits(self, sim: Simulation) -> None:
        """Make the traits describe ``sim`` (a loaded or given simulation)."""
        with self._quietly():
            learning = Learning.of(sim.learner, kept=self._learning())
            for name, value in learning.traits().items():
                setattr(self, name, value)
            self.slip, self.pit_mode = sim.world.slip, sim.world.pit
            self._adopt_authoring(sim)

    @observe(*parameters.APPLIED, "show_policy", "view", "show_numbers", "show_dp_policy")
    @entry
    def _on_parameter(self, change) -> None:
        if self._ready:
            if change["name"] in parameters.APPLIED:
                parameters.apply(self._simulation, self._learning(), change["name"], change["new"])
            self.render()

    @observe("speed")
    @entry
    def _on_speed(self, change) -> None:
        if self._ready:
            self._ui.show_speed(change["new"])
            self._runner.speed = change["new"]

    @observe("idle_after")
    def _on_idle_after(self, change) -> None:
        self._runner.idle_after = change["new"]

    @observe("preset")
    @entry
    def _on_preset(self, change) -> None:
        if self._ready:
            self._load_map(change["new"])
            self.panels.say(f"Environment {change['new']}: learning starts afresh.")

    @observe("method")
    @entry
    def _on_method(self, change) -> None:
        if not self._ready or self._simulation.learner.method == change["new"]:
            return
        self._replace(parameters.renewed(self._simulation, self._learning(), self.seed))
        self.panels.say(f"{ALL_METHODS[change['new']]}: learning starts afresh on the same map.")

    @observe("edit_tool")
    @entry
    def _on_tool(self, change) -> None:
        if self._ready:
            self._ui.show_tool(change["new"])

    @observe("running")
    @entry
    def _on_running(self, change) -> None:
        if change["new"] and (self._closed or self._ready):
            try:
                if self._closed:
                    raise RuntimeError("this widget is closed: make a new one to run the agent")
                self._runner.start()
            except RuntimeError:
                self.running = False
                raise
        elif not change["new"] and self._runner.state == RUNNING:
            self._runner.stop()
        if self._ready:
            self._ui.show_running(change["new"])

    @observe("_view_count")
    def _on_views(self, change) -> None:
        if (change["new"] or 0) > (change["old"] or 0):
            self._runner.touch()  # a new view: someone is there

    # -- what the runner reports ------------------------------------------------------------

    def _on_runner_state(self, state: str) -> None:
        self._ui.show_training(state == TRAINING)
        self.running = state == RUNNING
        self._show_driving()  # Back, the timeline and Run follow the state

    def _trained(self, episodes: int, seconds: float, stopped: bool = False) -> None:
        episode = self._simulation.episode
        self.panels.say(panels.trained_message(episodes, seconds, stopped, episode))
        self.render()

    # -- callbacks of the controls and the canvas -------------------------------------------

    def _toggle_run(self) -> None:
        self.panels.say("")
        self.running = not self.running

    def _step_clicked(self) -> None:
        self.pause()
        self.panels.say("")
        self.step()

    def _train_clicked(self) -> None:
        if self._runner.state == TRAINING:
            self._runner.stop()
        else:
            self._runner.train(int(self._ui.episodes.value))

    def _pressed(self, x: int, y: int) -> None:
        new, message = self._edit(x, y, self.edit_tool)
        self.panels.say(message, warn=new is None)

    def _edit(self, x: int, y: int, kind: str | Cell) -> tuple[Cell | None, str]:
        world = self._simulation.world
        new, message = edit_cell(self._simulation, x, y, kind)
        if self._simulation.world is not world:
            self.render()
        return new, message

    def _on_curve_ready(self) -> None:
        self._curve_key = None
        self.render()

    # -- changing the world -----------------------------------------------------------------

    def _load_map(self, preset: str) -> None:
        custom = preset == CUSTOM
        limit, world = (self._simulation.max_steps, self._custom_world) if custom else (None, None)
        self._replace(parameters.for_preset(preset, self._learning(), self.seed, limit, world))

    def _replace(self, simulation: Simulation) -> None:
        """Drive ``simulation`` from now on (a run or a training stops) and repaint everything."""
        self._runner.stop()
        self._simulation = simulation
        self._planner.reset(simulation.world)  # π starts afresh with the learning
        self._generation += 1
        self._mouse.forget()
        self._adopt_traits(simulation)
        self.render(full=True)

    # -- public API -------------------------------------------------------------------------

    @property
    def simulation(self) -> Simulation:
        """The engine the widget shows and drives."""
        return self._simulation

    @property
    def world(self) -> GridWorld:
        """The current (possibly edited) world."""
        return self._simulation.world

    @entry
    def step(self) -> StepRecord:
        """Take one step, repaint, and return its record (what the panels show)."""
        record = self._learn_step()
        self.render()
        return record

    @entry
    def run(self) -> None:
        """Start stepping on the kernel's event loop; nothing happens if already running.

        Raises
        ------
        RuntimeError
            Outside a running event loop (a plain script): use ``step()`` or ``train()``.
        """
        self.running = True

    @entry
    def pause(self) -> None:
        """Stop stepping (the current step finishes first); a Train N goes on."""
        self.running = False

    @entry
    def reset_agent(self) -> None:
        """Put the agent back on the start; Q, ε and the counters are kept."""
        self._simulation.reset_agent()
        self.render()

    @entry
    def reset_all(self) -> None:
        """Pause and forget everything learned: Q, ε, counters, history, the curve."""
        self._runner.stop()
        self._simulation.reset_all()
        self._planner.reset(self._simulation.world)
        self._generation += 1
        self.panels.say("Everything was reset: Q back to 0, episode 0.")
        self.render()

    @entry
    def set_cell(self, x: int, y: int, kind: str | Cell) -> Cell:
        """Toggle cell ``(x, y)`` to ``kind`` (or back to empty if it already is ``kind``).

        What was learned is kept; Q of cells that become walls or terminal is zeroed, and the
        agent goes back to the start if its cell closes. Safe while running.

        Returns
        -------
        Cell
            The cell's new kind.

        Raises
        ------
        ValueError
            For the start (it cannot be changed), for the last goal, or an unknown ``kind``.
        """
        new, message = self._edit(x, y, kind)
        if new is None:
            raise ValueError(message)
        return new

    @entry
    def restore_map(self) -> None:
        """Pause and go back to the environment's own map and rules; learning starts afresh."""
        self._load_map(self.preset)
        self.panels.say(f"The map of {self.preset} is restored; learning starts afresh.")

    @entry
    def train(self, episodes: int) -> np.ndarray:
        """Pause, train ``episodes`` episodes at full speed, then repaint once.

        Returns
        -------
        numpy.ndarray
            Each episode's total reward.

        Raises
        ------
        InvalidValue
            If ``episodes`` is not a non-negative integer.
        """
        with refusing():
            episodes = checks.non_negative_int("episodes", episodes)
        self._runner.stop()
        start = time.perf_counter()
        with self._ui.progress_shown(episodes) as progress:
            rewards = self._learn_train(episodes, progress)
        self._trained(len(rewards), time.perf_counter() - start)
        return rewards

    @entry
    def save(self, path: str | Path) -> None:
        """Write the whole experiment (map, rules, parameters, Q, history) to ``path`` as JSON."""
        self._simulation.save(path)

    @classmethod
    def load(cls, path: str | Path, **kwargs) -> QLearningWidget:
        """A widget showing the experiment saved at ``path`` (``kwargs`` go to the constructor)."""
        return cls(simulation=Simulation.load(path), **kwargs)

    @entry
    def set_simulation(self, simulation: Simulation) -> None:
        """Show and drive ``simulation`` instead (the parameter traits follow it)."""
        instance_of("simulation", simulation, Simulation)
        self._runner.stop()
        world = parameters.first_world(simulation)
        preset = parameters.preset_of(world)
        self._custom_world = world if preset == CUSTOM else None
        self._replace(simulation)
        with self._quietly():
            self._ui.preset.options = parameters.preset_options(self._custom_world)
            self.preset = preset

    @serialized
    def render(self, full: bool = False) -> None:
        """Repaint from the engine's state: the grid (only what changed), panels, curve.

        ``full=True`` assumes the browser shows nothing and repaints everything. A closed
        widget has nothing left to paint on: the engine still works, the screen stays as is.
        """
        if self._closed:
            return
        sim, hover = self._simulation, self._mouse.hover
        if full:
            self.painter.forget()
            self._curve_key = None
        picture, look = self._picture(), self.look
        dp_policy = self._planner.policy(sim.world) if self.show_dp_policy else None
        shown = dict(picture=picture, numbers=self.show_numbers, dp_policy=dp_policy)
        self.painter.paint(GridView.of(sim, hover, self.show_policy, **shown))
        self.panels.fit(self.painter.canvas.width)
        self.panels.show(sim, hover, picture, legend=full)
        key = (self._generation, sim.episode)  # a new look repaints it all (full=True)
        if key != self._curve_key:  # a scheduled map change is marked with its episode
            self._curve_key = key
            self.curve.paint(sim.episode_rewards, look, beyond.change_episodes(sim))
        self._show_driving()
        self._announce()

    def _picture(self) -> Picture:
        """What the grid shows now, in the chosen view."""
        return self._planner.picture(self.view, self._simulation, self.look)

    @serialized
    def close(self) -> None:
        """Stop the run loop and any training, then close the widget and its parts."""
        self._ready, self._closed = False, True
        if hasattr(self, "_runner"):  # not yet if a keyword (theme="x") was refused
            self._runner.close()
        self.running = False
        for child in layout.descendants(self):
            child.close()
        super().close()

    def __repr__(self) -> str:
        sim = self._simulation
        return (
            f"QLearningWidget(preset={self.preset!r}, episode={sim.episode}, "
            f"step={sim.step_in_episode})"
        )
