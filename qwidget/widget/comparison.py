"""``ComparisonWidget``: two to four update rules side by side, one set of controls.

One widget (a ``VBox``), not single widgets in a box: one row of controls drives a
:class:`~qwidget.engine.comparison.Comparison` (one simulation per method, the same world, the
same seed, so they share the random numbers per purpose), and each method gets a grid painted
by the single widget's :class:`~qwidget.widget.canvas.GridPainter` with its own statistics.
One learning curve draws a line per method; Repeat adds the mean of many seeded runs with a
band. Run and Train N go through the same :class:`~qwidget.widget.running.Runner`, and every
entry point holds its lock, as in :mod:`~qwidget.widget.app`.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import ipywidgets as widgets
import numpy as np
from traitlets import observe

from ..engine import checks, presets
from ..engine.agents import ALL_METHODS
from ..engine.comparison import Comparison, Repeat
from ..engine.simulation import StepRecord
from ..engine.world import GridWorld
from . import layout, panels, parameters
from .canvas import GridPainter, GridView
from .comparison_curve import ComparisonCurve
from .comparison_panels import (
    build_comparison_controls,
    column_title_html,
    curve_title_html,
    repeat_html,
    status_html,
    summary_html,
)
from .controls import SPEED_MAX, bind
from .errors import ErrorArea
from .interaction import GridInput
from .parameters import CUSTOM, Learning
from .running import IDLE_AFTER, RUNNING, TRAINING, Runner, entry, serialized
from .traits import Choice, Flag, Milliseconds, Seconds, UnitInterval, instance_of, refusing

__all__ = ["ComparisonWidget"]

#: The traits a control shows: trait name -> field of ``ComparisonControls``.
CONTROLLED = {
    "alpha": "alpha",
    "gamma": "gamma",
    "epsilon": "epsilon",
    "speed": "speed",
    "preset": "preset",
    "show_policy": "policy",
}
#: The learning traits every simulation is given (``parameters.apply``).
LEARNING = ("alpha", "gamma", "epsilon", "decay_epsilon", "epsilon_decay", "epsilon_min")
#: Each grid's width in pixels, by how many grids there are (four wrap into two rows).
GRID_TARGETS = {2: 440, 3: 340, 4: 340}
#: The learning curve's width in pixels, at least: two columns of statistics cards.
CURVE_WIDTH = 880


class ComparisonWidget(widgets.VBox):
    """Two to four update rules on one map, side by side: Sutton & Barto's cliff, live.

    Every method learns on its own copy of the same world with the same α, γ, ε and seed.
    They share the random numbers per purpose (see ``qwidget.engine.comparison``): the slip
    (and the rewards' noise) at every step, and the ε roll and the random action of each action
    while the methods have explored equally often, so a difference on screen comes from the
    rule, not from luck; ties are broken from a stream of their own, and Double Q's coin belongs
    to Double Q alone. Once the agents stand in different cells, the same number can mean a
    different outcome, and ε decay breaks the agreement once their episodes end apart.

    Parameters
    ----------
    methods : sequence of str
        Two to four different rules, e.g. ``("q-learning", "sarsa")`` (``qwidget.ALL_METHODS``;
        Repeat needs the one-step rules ``qwidget.METHODS``).
    preset : str
        The environment, one of ``qwidget.presets.names()`` (case is ignored).
    seed : int, optional
        Seeds every learner and simulation alike; the same seed replays the same runs, also
        after Reset All (None draws one, kept in :attr:`seed`).
    alpha, gamma, epsilon : float
        Learning rate in (0, 1], discount in [0, 1], exploration rate in [0, 1], for all.
    speed : int
        Milliseconds per step while running, 0 (fastest) to 1000; each step moves every agent.
    world : GridWorld, optional
        A world of your own instead of a preset (``preset`` then reads ``"Custom"``).
    comparison : Comparison, optional
        An existing comparison to show and drive (e.g. from ``Comparison.load``); its
        methods, world and parameters are used.
    decay_epsilon : bool
        Multiply ε by ``epsilon_decay`` after every episode, down to ``epsilon_min``.
    epsilon_decay, epsilon_min : float
        The decay factor and the floor, both in [0, 1].
    show_policy : bool
        Draw each grid's greedy arrows.
    repeat_runs : int
        The runs per method the Repeat control starts with (30).
    max_steps : int, optional
        Steps before an episode is cut off; the preset's own limit if omitted.
    cell_size : int, optional
        Pixels per cell; by default each grid is about 440 pixels wide (340 with 3 or 4).
    idle_after : float or None
        Seconds unused or unseen after which a run pauses by itself (None: never).

    Attributes
    ----------
    comparison : Comparison
        The engine the widget drives.
    simulations : tuple of Simulation
        One per method, in order.
    last_repeat : Repeat or None
        What the last Repeat found (None before one, and after Reset All or a new map).

    Raises
    ------
    InvalidValue
        For a bad argument or trait value (a ``ValueError`` and a ``traitlets.TraitError``).

    Examples
    --------
    >>> import qwidget as qw
    >>> w = qw.ComparisonWidget(methods=("q-learning", "sarsa"), preset="CliffWalking",
    ...                         seed=0, alpha=0.5, gamma=1.0, epsilon=0.1)   # doctest: +SKIP
    >>> w.train(500)          # both agents, 500 episodes each       # doctest: +SKIP
    >>> w.repeat(runs=30)     # 30 seeded runs per method, mean and band  # doctest: +SKIP
    >>> print(w.last_repeat.describe())                          # doctest: +SKIP
    safe route in 0 of 30 Q-learning runs, 25 of 30 Sarsa runs; mean reward over the last
    100 episodes −51.5 ± 6.8 vs −27.8 ± 7.3 (± sd over runs)
    """

    alpha = UnitInterval(0.5, open_left=True, help="Learning rate α, in (0, 1].")
    gamma = UnitInterval(1.0, help="Discount factor γ, in [0, 1].")
    epsilon = UnitInterval(0.1, help="Exploration rate ε, in [0, 1]: the chance of a random move.")
    speed = Milliseconds(200, maximum=SPEED_MAX, help="Milliseconds per step, 0 (fastest) to 1000.")
    preset = Choice(
        "CliffWalking", parameters.preset_names, help="The environment (see presets.names())."
    )
    running = Flag(False, help="Whether the agents are stepping on their own.")
    decay_epsilon = Flag(False, help="Multiply ε by epsilon_decay after each episode.")
    epsilon_decay = UnitInterval(0.99, help="Factor applied to ε after each episode, in [0, 1].")
    epsilon_min = UnitInterval(0.01, help="Floor that decay never takes ε below, in [0, 1].")
    show_policy = Flag(False, help="Draw the greedy action of every cell.")
    idle_after = Seconds(
        IDLE_AFTER, help="Seconds unused or unseen before a run pauses; None: never."
    )

    def __init__(
        self,
        methods=("q-learning", "sarsa"),
        preset: str = "CliffWalking",
        seed: int | None = 0,
        alpha: float = 0.5,
        gamma: float = 1.0,
        epsilon: float = 0.1,
        speed: int = 200,
        *,
        world: GridWorld | None = None,
        comparison: Comparison | None = None,
        decay_epsilon: bool = False,
        epsilon_decay: float = 0.99,
        epsilon_min: float = 0.01,
        show_policy: bool = False,
        repeat_runs: int = 30,
        max_steps: int | None = None,
        cell_size: int | None = None,
        idle_after: float | None = IDLE_AFTER,
        **kwargs,
    ) -> None:
        self._ready = self._closed = False
        super().__init__(**kwargs)
        self._custom_world: GridWorld | None = None
        self._curve_key: tuple | None = None
        self._generation = 0
        self._hover: tuple[int, int] | None = None
        self.last_repeat: Repeat | None = None
        self._repeat_parameters = ""
        self._runner = Runner(
            step=lambda: self._comparison.step(),
            train=lambda episodes: self._comparison.train(episodes),
            repaint=lambda: self.render(),
            report=lambda error: self.errors.report(error),
            on_state=self._on_runner_state,
            on_progress=lambda done, total: self._ui.show_progress(done, total),
            on_trained=self._trained,
            on_idle=lambda reason: self._say(panels.idle_message(reason), warn=True),
            watched=lambda: bool(self._view_count),
        )
        with refusing():
            repeat_runs = checks.positive_int("repeat_runs", repeat_runs)
            if comparison is not None:
                instance_of("comparison", comparison, Comparison)
                world = comparison.world
            if world is not None:
                instance_of("world", world, GridWorld)
                preset = parameters.preset_of(world)
                self._custom_world = world if preset == CUSTOM else None
            self.preset = preset
            self.alpha, self.gamma, self.epsilon, self.speed = alpha, gamma, epsilon, speed
            self.decay_epsilon, self.epsilon_decay = decay_epsilon, epsilon_decay
            self.epsilon_min, self.show_policy = epsilon_min, show_policy
            self.idle_after = idle_after
            if comparison is None:
                world = world if world is not None else presets.load(self.preset)
                limit = parameters.max_steps_of(self.preset) if max_steps is None else max_steps
                comparison = self._new_comparison(methods, world, checks.seed(seed), limit)
            self._comparison = comparison
            self._adopt_traits()
            self._build(cell_size, repeat_runs)
        self._runner.speed = self.speed
        self._view_count = 0  # ipywidgets then counts the views the browsers show
        self._ready = True
        self.render(full=True)

    def _new_comparison(self, methods, world: GridWorld, seed, max_steps: int) -> Comparison:
        learning = self._learning("q-learning")  # the method plays no part in ε's decay
        return Comparison(
            world,
            methods,
            alpha=self.alpha,
            gamma=self.gamma,
            epsilon=self.epsilon,
            seed=seed,
            max_steps=max_steps,
            **learning.decay_params(),
        )

    # -- building ---------------------------------------------------------------------------

    def _build(self, cell_size: int | None, repeat_runs: int) -> None:
        comparison = self._comparison
        target = GRID_TARGETS[len(comparison.methods)]
        self.painters = tuple(
            GridPainter(comparison.world, cell_size, target=target) for _ in comparison.methods
        )
        self._stats = tuple(widgets.HTML() for _ in comparison.methods)
        self._hovers = tuple(widgets.HTML() for _ in comparison.methods)
        columns = []
        for index, (method, painter, stats) in enumerate(
            zip(comparison.methods, self.painters, self._stats, strict=True)
        ):
            stats.add_class("qw-card")
            stats.add_class("qw-stats")
            title = widgets.HTML(column_title_html(method, index))
            self._hovers[index].add_class("qw-hover")
            column = widgets.VBox([title, painter.canvas, self._hovers[index], stats])
            column.add_class("qw-compare-grid")
            columns.append(column)
        # Four grids in two rows of two, so the curve below is as wide as a row.
        rows = [columns] if len(columns) < 4 else [columns[:2], columns[2:]]
        grids = widgets.VBox(
            [
                widgets.HBox(row, layout=widgets.Layout(grid_gap="14px", flex_flow="row wrap"))
                for row in rows
            ]
        )
        # As wide as a row of two columns (each at least as wide as its statistics card).
        width = sum(p.canvas.width for p in self.painters[:2]) + 14
        self.curve = ComparisonCurve(width=max(CURVE_WIDTH, width), height=180)
        self._ui = build_comparison_controls(
            parameters.preset_options(self._custom_world), self.preset, repeat_runs
        )
        self.errors = ErrorArea()
        self._status = widgets.HTML()
        self._status.add_class("qw-status")
        self._say("")
        self._summary = widgets.HTML(layout=widgets.Layout(width="100%"))
        self._summary.add_class("qw-compare-summary-line")
        self._repeat_line = widgets.HTML(layout=widgets.Layout(width="100%"))
        self._repeat_line.add_class("qw-compare-repeat-line")
        curve_card = widgets.VBox(
            [widgets.HTML(curve_title_html(self.curve.window)), self.curve.canvas]
        )
        curve_card.add_class("qw-card")
        names = " vs ".join(ALL_METHODS[method] for method in comparison.methods)
        title = widgets.HTML(f'<span class="qw-title">{names}, side by side</span>')
        top = widgets.HBox(
            [title, self._status], layout=widgets.Layout(align_items="center", grid_gap="16px")
        )
        style = widgets.HTML(f"<style>{panels.CSS}</style>", layout=widgets.Layout(height="0px"))
        self.children = [
            style,
            top,
            self._ui.box,
            grids,
            self._summary,
            curve_card,
            self._repeat_line,
            self.errors,
        ]
        self.add_class("qw-root")
        self.add_class("qw-compare")
        self._wire()

    def _wire(self) -> None:
        ui, guard = self._ui, self._guard
        for name, control in CONTROLLED.items():
            bind(getattr(ui, control), self, name, guard)
        ui.run.on_click(guard(lambda _: self._toggle_run()))
        ui.step.on_click(guard(lambda _: self._step_clicked()))
        ui.reset_all.on_click(guard(lambda _: self.reset_all()))
        ui.train.on_click(guard(lambda _: self._train_clicked()))
        ui.repeat.on_click(guard(lambda _: self._repeat_clicked()))
        ui.show_speed(self.speed)
        # The mouse over any grid picks the same cell in all of them, so the class reads each
        # method's four Q values of that cell side by side; a press edits nothing here. A
        # reload or a new view (Voilà) starts blank: on_ready repaints.
        self._mice = tuple(
            GridInput(
                painter,
                guard=guard,
                on_press=lambda x, y: None,
                on_hover=lambda mouse_index=index: self._hovered(mouse_index),
                on_ready=lambda: self.render(full=True),
            )
            for index, painter in enumerate(self.painters)
        )
        self.curve.canvas.on_client_ready(guard(self._on_curve_ready))

    def _guard(self, callback: Callable) -> Callable:
        return self.errors.guard(callback, before=self._runner.touch)

    def _say(self, message: str, warn: bool = False) -> None:
        self._status.value = status_html(message, warn)

    # -- the traits and the engine ----------------------------------------------------------

    @contextlib.contextmanager
    def _quietly(self) -> Iterator[None]:
        ready, self._ready = self._ready, False
        try:
            yield
        finally:
            self._ready = ready

    def _adopt_traits(self) -> None:
        """Make the learning traits describe the comparison (a loaded or given one)."""
        first = self._comparison.simulations[0].learner
        with self._quietly():
            learning = Learning.of(first, kept=self._learning(first.method))
            for name in LEARNING:
                setattr(self, name, getattr(learning, name))

    def _learning(self, method: str) -> Learning:
        values = {name: getattr(self, name) for name in LEARNING}
        return Learning(method=method, **values)

    @observe(*LEARNING)
    @entry
    def _on_parameter(self, change) -> None:
        if not self._ready:
            return
        name, value = change["name"], change["new"]
        for sim in self._comparison.simulations:
            parameters.apply(sim, self._learning(sim.learner.method), name, value)
        self.render()

    @observe("show_policy")
    @entry
    def _on_policy(self, change) -> None:
        if self._ready:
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
        if not self._ready:
            return
        preset = change["new"]
        if preset == CUSTOM:
            world, limit = self._custom_world, self._comparison.simulations[0].max_steps
        else:
            world, limit = presets.load(preset), parameters.max_steps_of(preset)
        self._runner.stop()
        old = self._comparison
        self._comparison = self._new_comparison(old.methods, world, old.seed, limit)
        self._forget_repeat()
        self._hover = None
        for mouse in self._mice:
            mouse.forget()
        self._generation += 1
        self.render(full=True)
        self._say(f"Environment {preset}: every method starts afresh.")

    @observe("running")
    @entry
    def _on_running(self, change) -> None:
        if change["new"] and (self._closed or self._ready):
            try:
                if self._closed:
                    raise RuntimeError("this widget is closed: make a new one to run the agents")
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
            self._runner.touch()

    # -- what the runner reports and what the controls do -----------------------------------

    def _on_runner_state(self, state: str) -> None:
        self._ui.show_training(state == TRAINING)
        self.running = state == RUNNING

    def _trained(self, episodes: int, seconds: float, stopped: bool = False) -> None:
        episode = self._comparison.simulations[0].episode
        self._say(panels.trained_message(episodes, seconds, stopped, episode))
        self.render()

    def _toggle_run(self) -> None:
        self._say("")
        self.running = not self.running

    def _step_clicked(self) -> None:
        self.pause()
        self._say("")
        self.step()

    def _train_clicked(self) -> None:
        if self._runner.state == TRAINING:
            self._runner.stop()
        else:
            self._runner.train(int(self._ui.episodes.value))

    def _repeat_clicked(self) -> None:
        self.repeat(int(self._ui.runs.value), int(self._ui.repeat_episodes.value))

    def _on_curve_ready(self) -> None:
        self._curve_key = None
        self.render()

    def _hovered(self, index: int) -> None:
        self._hover = self._mice[index].hover
        self.render()

    def _forget_repeat(self) -> None:
        self.last_repeat, self._repeat_parameters = None, ""

    # -- public API -------------------------------------------------------------------------

    @property
    def comparison(self) -> Comparison:
        """The engine the widget shows and drives."""
        return self._comparison

    @property
    def simulations(self) -> tuple:
        """One simulation per method, in the order of :attr:`methods`."""
        return self._comparison.simulations

    @property
    def methods(self) -> tuple[str, ...]:
        """The rules compared."""
        return self._comparison.methods

    @property
    def seed(self) -> int:
        """The seed every learner and simulation got."""
        return self._comparison.seed

    @property
    def world(self) -> GridWorld:
        """The world every method learns in."""
        return self._comparison.world

    @entry
    def step(self) -> tuple[StepRecord, ...]:
        """One step of every agent, repaint; their records, in the order of the methods."""
        records = self._comparison.step()
        self.render()
        return records

    @entry
    def run(self) -> None:
        """Start stepping every agent on the kernel's event loop.

        Raises
        ------
        RuntimeError
            Outside a running event loop (a plain script): use ``step()`` or ``train()``.
        """
        self.running = True

    @entry
    def pause(self) -> None:
        """Stop stepping (the current step finishes first)."""
        self.running = False

    @entry
    def reset_all(self) -> None:
        """Pause and forget everything every method learned, and the Repeat's result."""
        self._runner.stop()
        self._comparison.reset_all()
        self._forget_repeat()
        self._generation += 1
        self._say("Everything was reset: every Q back to 0, episode 0.")
        self.render()

    @entry
    def train(self, episodes: int) -> np.ndarray:
        """Pause, train every method ``episodes`` episodes at full speed, repaint once.

        Returns
        -------
        numpy.ndarray
            ``(methods, episodes)`` each episode's total reward.

        Raises
        ------
        InvalidValue
            If ``episodes`` is not a non-negative integer.
        """
        with refusing():
            episodes = checks.non_negative_int("episodes", episodes)
        self._runner.stop()
        start = time.perf_counter()
        done = 0

        def progress(finished: int, total: int) -> None:
            self._ui.show_progress(done * episodes + finished, episodes * len(self.methods))

        with self._ui.progress_shown(episodes * len(self.methods)):
            rows = []
            for sim in self._comparison.simulations:
                rows.append(sim.train(episodes, progress=progress))
                done += 1
        self._trained(episodes, time.perf_counter() - start)
        return np.stack(rows)

    @entry
    def repeat(self, runs: int = 30, episodes: int = 500, seed: int | None = None) -> Repeat:
        """Train ``runs`` fresh seeded runs of each method with the batch engine and show their
        mean learning curve with a band, and how many found the safe route.

        The live agents are left as they are. The runs use the current α, γ, ε (and its
        decay) on the current map; ``seed`` defaults to the widget's :attr:`seed`.

        Returns
        -------
        Repeat
            Also kept as :attr:`last_repeat`.

        Raises
        ------
        InvalidValue
            If a method is not a one-step rule (the message names them), or ``runs`` or
            ``episodes`` is not a positive integer.
        """
        with refusing():
            runs, episodes, seed = self._comparison.check_repeat(
                runs, episodes, self.seed if seed is None else seed
            )
        self._runner.stop()
        # Sent at once, while the runs train (a few seconds for 30 runs of the cliff).
        self._say(f"Repeating: {runs} runs of each method, {episodes} episodes each…")
        self._ui.repeat.disabled = True
        try:
            result = self._comparison.repeat(runs, episodes, seed)
        finally:
            self._ui.repeat.disabled = False
        self.last_repeat = result
        self._repeat_parameters = f"α {self.alpha:g}, γ {self.gamma:g}, ε {self.epsilon:g}"
        self._say(f"Repeat: {result.runs} runs of each method, {result.episodes} episodes each.")
        self.render()
        return result

    @entry
    def save(self, path: str | Path) -> None:
        """Write every method's whole experiment to ``path`` as one JSON file, atomically."""
        self._comparison.save(path)

    @classmethod
    def load(cls, path: str | Path, **kwargs) -> ComparisonWidget:
        """A widget showing the comparison saved at ``path`` (``kwargs`` go to the constructor).

        Raises
        ------
        ValueError
            If the file is no qwidget comparison or is corrupt; the message names the file.
        """
        return cls(comparison=Comparison.load(path), **kwargs)

    @serialized
    def render(self, full: bool = False) -> None:
        """Repaint from the engine: every grid (only what changed), the statistics, the summary
        line and, when an episode ended or a Repeat finished, the curve."""
        if self._closed:
            return
        comparison = self._comparison
        if full:
            for painter in self.painters:
                painter.forget()
            self._curve_key = None
        hover = self._hover
        for sim, painter, stats, hovered in zip(
            comparison.simulations, self.painters, self._stats, self._hovers, strict=True
        ):
            painter.paint(GridView.of(sim, hover, self.show_policy))
            stats.value = panels.stats_html(sim)
            hovered.value = panels.hover_html(sim.world, sim.learner.q, hover)
        # Every frame: the greedy paths change with every update (a walk of a few states).
        self._summary.value = summary_html(comparison)
        episodes = tuple(sim.episode for sim in comparison.simulations)
        key = (self._generation, episodes, id(self.last_repeat))
        if key != self._curve_key:
            self._curve_key = key
            self._repeat_line.value = repeat_html(self.last_repeat, self._repeat_parameters)
            repeat = self.last_repeat
            self.curve.paint(
                [sim.episode_rewards for sim in comparison.simulations],
                None if repeat is None else repeat.mean_curve,
                None if repeat is None else repeat.band,
            )

    @serialized
    def close(self) -> None:
        """Stop the run loop and any training, then close the widget and its parts."""
        self._ready, self._closed = False, True
        self._runner.close()
        self.running = False
        for child in layout.descendants(self):
            child.close()
        super().close()

    def __repr__(self) -> str:
        episodes = [sim.episode for sim in self._comparison.simulations]
        return (
            f"ComparisonWidget(methods={self.methods!r}, preset={self.preset!r}, "
            f"episodes={episodes})"
        )
