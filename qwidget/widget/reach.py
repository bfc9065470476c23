"""Within reach of the keyboard and of screen readers: the grid's keys, the live region, the
controls' names and tooltips, and ``w.table()``.

The stock ipywidgets controls give their inputs no accessible name and cannot host an
``aria-live`` region, and a canvas takes no keyboard focus. :class:`Reach`, a small widget of
our own (anywidget: plain ES module, no build step, ``reach.js`` beside this file), sits in
the widget's DOM and fixes that in the browser: it makes the grid focusable, sends the keys
handled there to Python (and keeps them from JupyterLab's command mode, where R would turn
the cell into a raw cell), names the controls' inputs and shows the latest announcement.

:class:`Reachable` is the part of :class:`~qwidget.widget.app.QLearningWidget` that answers:
Space steps, R runs or pauses, the arrows move a cell cursor (painted as the hovered cell)
or, with ``w.manual`` on, drive the agent, and Enter applies the edit tool at the cursor.
"""

from __future__ import annotations

import time
from pathlib import Path

import anywidget
import ipywidgets as widgets
from traitlets import Dict, Int, Unicode

from ..engine.simulation import StepRecord
from ..engine.world import MOVES, Action
from . import announce, fitting
from .running import TRAINING
from .table import QTable, q_table

__all__ = ["Reach", "Reachable", "TOOLTIPS", "NAMES", "describe_controls"]

#: Tooltips of the controls that stock ipywidgets leave without one (CSS class -> text).
TOOLTIPS = {
    "qw-preset": "The environment: a named gridworld (learning starts afresh)",
    "qw-method": "The update rule the agent learns with",
    "qw-alpha": "Learning rate α: how far each update moves Q towards its target",
    "qw-gamma": "Discount factor γ: how much the future counts",
    "qw-epsilon": "Exploration rate ε: the chance of a random move",
    "qw-speed": "Milliseconds per step while running (left: fastest)",
    "qw-episodes": "How many episodes the Train button runs",
    "qw-progress": "Training progress",
    "qw-decay": "Multiply ε by the factor after every episode",
    "qw-epsilon-min": "The floor ε never decays below",
    "qw-slip": "Chance that a move slides to a perpendicular cell",
    "qw-pit-mode": "What a pit does: end the episode, or send the agent back to the start",
    "qw-policy": "Draw the greedy action of every cell",
    "qw-view": "What the triangles show: Q, the optimal Q*, the error, or the visits",
    "qw-dp-policy": "Draw the DP policy π's arrows",
}
#: Accessible names of the controls whose inputs have no visible label a screen reader finds
#: (a symbol like α, or a label not tied to its input): CSS class -> name.
NAMES = {
    "qw-preset": "Environment",
    "qw-method": "Algorithm",
    "qw-alpha": "Learning rate α",
    "qw-gamma": "Discount factor γ",
    "qw-epsilon": "Exploration rate ε",
    "qw-speed": "Speed, milliseconds per step",
    "qw-episodes": "Episodes to train",
    "qw-progress": "Training progress",
    "qw-decay-rate": "ε decay factor",
    "qw-epsilon-min": "ε floor",
    "qw-slip": "Slip chance",
    "qw-view": "View",
    "qw-n-step": "n-step Sarsa's n",
    "qw-lambda": "Trace decay λ",
    "qw-planning-steps": "Planning steps per real step",
    "qw-kappa": "Dyna-Q+ exploration bonus κ",
    "qw-timeline": "Timeline: the steps of this episode",
    "qw-cell-reward": "Reward of the cell the Reward tool sets",
    **{
        f"qw-reward-{name}": f"Reward for {label}"
        for name, label in (
            ("step", "a step"),
            ("wall", "a bump into a wall"),
            ("pit", "a pit"),
            ("goal", "the goal"),
            ("noise", "noise σ"),
        )
    },
}
#: The keys reach.js sends: the four actions move the cursor (or the agent).
ACTIONS = tuple(action.name for action in Action)
#: While the agent runs, the live region speaks at most this often (seconds), and only the
#: ends of episodes: a step every 200 ms would drown a screen reader.
RUNNING_QUIET = 3.0


def describe_controls(controls: widgets.Widget) -> None:
    """Give every control under ``controls`` that has no tooltip the one in :data:`TOOLTIPS`."""
    stack = [controls]
    while stack:
        widget = stack.pop()
        stack.extend(getattr(widget, "children", ()))
        for css in getattr(widget, "_dom_classes", ()):
            if css in TOOLTIPS and not getattr(widget, "tooltip", None):
                widget.tooltip = TOOLTIPS[css]


class Reach(anywidget.AnyWidget):
    """The browser side of the keyboard and screen-reader support (see ``reach.js``).

    Attributes
    ----------
    announcement : str
        What the ``aria-live`` region says (the latest step in words).
    grid_label : str
        The grid's accessible name, with the keys it takes.
    names : dict
        CSS class of a control -> the accessible name its inputs get.
    tips : dict
        CSS class of a control -> its tooltip, set on the control's own element (stock
        dropdowns and text boxes with a description show none).
    width, height : int
        The width in pixels of the output area the widget sits in, and the window's height
        (set by the browser; 0 while unknown): :mod:`~qwidget.widget.fitting` fits the
        widget into them.
    """

    _esm = Path(__file__).with_name("reach.js")
    _css = """
    .qw-reach .qw-live { position: absolute; width: 1px; height: 1px; overflow: hidden;
      clip-path: inset(50%); white-space: nowrap; }
    .qw-root .qw-canvas:focus-visible { outline: 3px solid #ffd666; outline-offset: -3px; }
    """
    announcement = Unicode("").tag(sync=True)
    grid_label = Unicode("Gridworld").tag(sync=True)
    names = Dict().tag(sync=True)
    tips = Dict().tag(sync=True)
    width = Int(0).tag(sync=True)
    height = Int(0).tag(sync=True)

    def __init__(self, **kwargs) -> None:
        super().__init__(names=dict(NAMES), tips=dict(TOOLTIPS), **kwargs)
        self.layout = widgets.Layout(height="0px", overflow="visible")


class Reachable:
    """The keyboard and screen-reader side of ``QLearningWidget`` (a mixin, like ``dp``).

    It needs the widget's ``_simulation``, ``_mouse``, ``_guard``, ``panels``, ``render``,
    ``_step_clicked``, ``_toggle_run`` and ``_edit``; ``w.manual`` and ``w.move`` are used
    when the widget has them.
    """

    def _attach_reach(self) -> Reach:
        """Make the front-end helper, put it in the widget's DOM and listen to its keys."""
        describe_controls(self._ui.box)
        self._reach = Reach()
        self._cursor: tuple[int, int] | None = None
        self._announced: StepRecord | None = None
        self._spoke_at = 0.0
        self._reach.on_msg(self._guard(self._on_reach_message))
        self._reach.observe(self._guard(self._fit_room), names=["width", "height"])
        self.children = (*self.children, self._reach)
        return self._reach

    def table(self, digits: int = 2) -> QTable:
        """The Q table as a readable table: one row per open state ``(x, y)``, the four
        actions' Q and the best action(s); shown as HTML in a notebook, as text by ``print``.

        Raises
        ------
        ValueError
            If ``digits`` is not an integer from 0 to 10.
        """
        sim = self._simulation
        caption = (
            f"Q table of {self.preset}: {int(sim.world.open_states.sum())} open states × "
            f"4 actions (episode {sim.episode}, step {sim.step_in_episode})"
        )
        return q_table(sim.world, sim.learner.q, caption, digits)

    def _fit_room(self, _change=None) -> None:
        """Arrange grid and panels for the room the browser reported (see ``fitting``)."""
        plan = fitting.arrangement(self._reach.width, self._reach.height)
        if fitting.apply(plan, self.painter, self.panels, self._ui.tools.values(), self):
            self.render(full=True)

    # -- what the browser sends -------------------------------------------------------------

    def _on_reach_message(self, _widget, content, _buffers) -> None:
        key = content.get("key") if isinstance(content, dict) else None
        if key in ("step", "run") and self._runner.state == TRAINING:
            self._say("Training is running: wait for it, or press Stop.")  # as the buttons
        elif key == "step":
            self._step_clicked()
        elif key == "run":
            self._toggle_run()
        elif key in ACTIONS:
            if getattr(self, "manual", False):
                self._drive_agent(key)
            else:
                self._move_cursor(key)
        elif key == "apply":
            self._apply_at_cursor()
        elif key == "blur" and self._cursor is not None:
            self._cursor = None
            self._mouse.hover = None
            self.render()

    def _drive_agent(self, name: str) -> None:
        """Manual play: the arrow moves the agent (``w.move``, where the widget has it)."""
        move = getattr(self, "move", None)
        if move is not None:
            move(name)
        else:  # a widget without manual play of its own: the engine's move, then repaint
            self._simulation.move(name)
            self.render()

    def _move_cursor(self, name: str) -> None:
        world = self._simulation.world
        if self._cursor is None:  # the first arrow puts the cursor on the agent
            x, y = world.position(self._simulation.state)
        else:
            dx, dy = MOVES[Action[name]]
            x = min(max(self._cursor[0] + dx, 0), world.cols - 1)
            y = min(max(self._cursor[1] + dy, 0), world.rows - 1)
        self._show_cursor((x, y))

    def _show_cursor(self, cell: tuple[int, int]) -> None:
        self._cursor = cell
        self._mouse.hover = cell  # the cursor is painted and described as the hovered cell
        self.render()
        sim = self._simulation
        self._say(announce.cell_sentence(sim.world, sim.learner.q, *cell, agent=sim.state))

    def _apply_at_cursor(self) -> None:
        if self._cursor is None or not self._inside(self._cursor):
            self._move_cursor("UP")  # puts the cursor on the agent first
            return
        new, message = self._edit(*self._cursor, self.edit_tool)
        self.panels.say(message, warn=new is None)
        self._say(message)

    def _inside(self, cell: tuple[int, int]) -> bool:
        world = self._simulation.world
        return 0 <= cell[0] < world.cols and 0 <= cell[1] < world.rows

    # -- what the live region says ----------------------------------------------------------

    def _say(self, sentence: str) -> None:
        self._spoke_at = time.monotonic()
        self._reach.announcement = sentence

    def _announce(self) -> None:
        """Say the latest step, if it is new (called by ``render``); quieter while running."""
        reach = getattr(self, "_reach", None)
        if reach is None:
            return
        reach.grid_label = self._grid_label()
        sim = self._simulation
        record = sim.last
        if record is None or record is self._announced:
            return
        if self.running:
            if not (isinstance(record, StepRecord) and record.done):
                return
            if time.monotonic() - self._spoke_at < RUNNING_QUIET:
                return
        self._announced = record
        self._say(announce.announce(record, sim.world))

    def _grid_label(self) -> str:
        world = self._simulation.world
        arrows = (
            "arrow keys move the agent"
            if getattr(self, "manual", False)
            else f"arrow keys move a cursor, Enter toggles {self.edit_tool} there"
        )
        return (
            f"Gridworld {self.preset}, {world.cols} by {world.rows} cells. "
            f"Keys: Space steps, R runs or pauses, {arrows}."
        )
