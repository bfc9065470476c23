"""The class drives: ◀ Back and the timeline (exact time travel), and manual play.

:class:`Driving` gives ``QLearningWidget`` its ``back(steps)``, ``move(action)`` and ``manual``
trait, and :class:`DrivingControls` the row under the grid that drives them: ◀ Back, the
timeline slider through the episode's steps with a line saying where it stands, the Manual
toggle and four arrow buttons (shown while manual is on).

The engine does the work (``Simulation.back``, ``Simulation.move``); the timeline
(:mod:`~qwidget.widget.timeline`) keeps the steps gone back over, so the slider can go
forward again. Everything the widget shows is read from the engine, so after going back the
grid, the trail, the panels, the log and the learning curve are those of the earlier step,
to the last digit.
"""

from __future__ import annotations

from dataclasses import dataclass

import ipywidgets as widgets
from traitlets import HasTraits, TraitError, observe, validate

from ..engine.simulation import StepRecord
from ..engine.world import Action, parse_action
from .panels import ARROWS
from .running import RUNNING, TRAINING, entry, serialized
from .timeline import Timeline
from .traits import Flag, InvalidValue, refusing

__all__ = ["Driving", "DrivingControls", "build_driving"]

#: The line beside the timeline while the agent runs (the same every frame: nothing is sent).
RUNNING_NOTE = '<span class="qw-muted">running · pause to go back</span>'
#: The arrow buttons in the order they are shown.
ARROW_ORDER = (Action.LEFT, Action.UP, Action.DOWN, Action.RIGHT)


@dataclass
class DrivingControls:
    """The row under the grid: Back, the timeline and where it stands, Manual and the arrows."""

    back: widgets.Button
    timeline: widgets.IntSlider
    where: widgets.HTML
    manual: widgets.ToggleButton
    arrows: dict[str, widgets.Button]
    pad: widgets.HBox
    box: widgets.VBox


def build_driving() -> DrivingControls:
    """The driving controls, empty: :meth:`Driving._show_driving` fills them."""
    back = widgets.Button(
        description="◀ Back",
        tooltip="Undo the last step exactly (Q, ε, counters, trail, log, curve, random numbers)",
        layout=widgets.Layout(width="76px", min_width="76px"),
    )
    back.add_class("qw-back")
    timeline = widgets.IntSlider(
        value=0,
        min=0,
        max=0,
        step=1,
        readout=False,
        continuous_update=True,
        description="Steps",
        tooltip="Scrub through this episode's steps: the grid and the panels show that step",
        style={"description_width": "40px"},
        layout=widgets.Layout(width="200px"),
    )
    timeline.add_class("qw-timeline")
    where = widgets.HTML(layout=widgets.Layout(flex="1 1 auto"))
    where.add_class("qw-where")
    manual = widgets.ToggleButton(
        value=False,
        description="Manual",
        tooltip="You choose every move (the arrow buttons); the agent learns from them",
        layout=widgets.Layout(width="96px", min_width="96px"),
    )
    manual.add_class("qw-manual")
    arrows = {}
    for action in ARROW_ORDER:
        button = widgets.Button(
            description=ARROWS[action],
            tooltip=f"Move {action.name.lower()} (w.move('{action.name}'))",
            layout=widgets.Layout(width="40px", min_width="40px"),
        )
        button.add_class("qw-arrow")
        button.add_class(f"qw-arrow-{action.name.lower()}")
        arrows[action.name] = button
    pad = widgets.HBox(list(arrows.values()), layout=widgets.Layout(display="none", grid_gap="4px"))
    row = {"align_items": "center", "grid_gap": "6px", "flex_flow": "row wrap"}
    box = widgets.VBox(
        [
            widgets.HBox([back, timeline, where], layout=widgets.Layout(**row)),
            widgets.HBox([manual, pad], layout=widgets.Layout(**row)),
        ],
        layout=widgets.Layout(margin="4px 0 2px 0"),
    )
    box.add_class("qw-driving")
    return DrivingControls(back, timeline, where, manual, arrows, pad, box)


class Driving(HasTraits):
    """Back, the timeline and manual play (``QLearningWidget`` has them).

    They use the widget's ``_simulation``, ``_runner``, ``_ui`` (the Run button), ``panels``,
    ``pause()``, ``render()`` and ``_guard``; the widget calls :meth:`_build_driving` when it
    builds its parts, :meth:`_wire_driving` when it wires them, and :meth:`_show_driving`
    whenever it repaints or starts or stops running or training.
    """

    manual = Flag(False, help="The student chooses every move (move(action)); Run is off.")

    def _build_driving(self) -> widgets.Widget:
        """Make the driving controls; return their box (it goes under the grid)."""
        self._drive = build_driving()
        self._timeline = Timeline()
        self._timeline_pushing = False  # the widget, not a person, is moving the slider
        return self._drive.box

    def _wire_driving(self) -> None:
        drive, guard = self._drive, self._guard
        drive.back.on_click(guard(lambda _: self._back_clicked()))
        drive.manual.observe(guard(self._manual_toggled), "value")
        for name, button in drive.arrows.items():
            button.on_click(guard(lambda _, name=name: self.move(name)))
        drive.timeline.observe(guard(self._timeline_moved), "value")

    # -- public API -------------------------------------------------------------------------

    @entry
    def back(self, steps: int = 1) -> None:
        """Undo the last ``steps`` steps exactly, and repaint.

        Q (both tables for Double Q), ε, the visit counts, the agent, the counters, the
        trail, the log, the learning curve and the random numbers return to what they were,
        so ``back(k)`` followed by ``k`` steps shows every number again, unless a parameter
        was changed in between. A run pauses first. The timeline keeps the steps undone: its
        slider goes forward through them again until something else happens.

        The history is the engine's (``Simulation.back``): at most ``undo_size`` steps (1,000
        by default), starting afresh at Train N, Reset All, Reset Agent, map and rule edits
        and sweeps.

        Raises
        ------
        InvalidValue
            A ``ValueError``: ``steps`` is not a positive integer, or goes further back than
            the history (the message says how far back is possible). Nothing changes then.
        RuntimeError
            While Train N runs (it keeps no history).
        """
        if self._runner.state == TRAINING:
            raise RuntimeError("cannot go back while Train N runs (it keeps no history)")
        with refusing():
            steps = self._timeline.check_back(self._simulation, steps)
        self.pause()
        self._timeline.back(self._simulation, steps)
        sim = self._simulation
        self.panels.say(
            f"Back {steps} step{'s' if steps != 1 else ''}, to episode {sim.episode} step "
            f"{sim.step_in_episode}: Step goes on with the same random numbers."
        )
        self.render()

    @entry
    def move(self, action: Action | int | str) -> StepRecord:
        """Take one step in the direction ``action`` chosen by a person, repaint, and return
        its record.

        The world answers as usual (a slip too) and the learner learns from the move by its
        own rule: Q-learning's target still uses max Q(s', ·), whatever the move was. No
        random number decides the action and ε does not decay when a move ends an episode.
        Sarsa's update of a move needs the next action a', so it waits for the next move (or
        step); the Q-update panel says so. A run pauses first. The arrow buttons shown while
        ``manual`` is on call this.

        Parameters
        ----------
        action : Action, int or str
            ``qw.Action.RIGHT``, ``3`` or ``"RIGHT"`` (case ignored).

        Raises
        ------
        InvalidValue
            A ``ValueError`` if ``action`` names no action; the message lists the valid
            ones. Nothing changes then.
        """
        with refusing():
            action = parse_action(action)
        self.pause()
        record = self._simulation.move(action)
        self.render()
        return record

    # -- the traits -------------------------------------------------------------------------

    @validate("running")
    def _running_allowed(self, proposal) -> bool:
        if proposal["value"] and self.manual:
            raise InvalidValue(
                "cannot run while manual is on: set manual = False first, or move the agent "
                "with move('RIGHT') or the arrow buttons"
            )
        return proposal["value"]

    @observe("manual")
    @entry
    def _on_manual(self, change) -> None:
        if not self._ready:
            return
        if change["new"]:
            self.pause()
            self.panels.say(
                "Manual: you choose each move (the arrows, or move('RIGHT')); ε does not apply."
            )
        else:
            self.panels.say("Manual is off: Run and Step let the agent choose again.")
        self._show_driving()

    @observe("running")
    def _on_running_driving(self, change) -> None:
        if self._ready:
            self._show_driving()

    # -- callbacks --------------------------------------------------------------------------

    def _back_clicked(self) -> None:
        self.back()

    def _manual_toggled(self, change) -> None:
        try:
            self.manual = change["new"]
        except TraitError:
            self._drive.manual.value = self.manual
            raise

    def _timeline_moved(self, change) -> None:
        if self._timeline_pushing:
            return
        if self._runner.state != "idle":
            self._show_driving()  # put the slider back: the engine is busy
            return
        sim = self._simulation
        span = self._timeline.span(sim)
        self._timeline.go_to(sim, span.first + change["new"])
        self.panels.say("")
        self.render()

    # -- showing ----------------------------------------------------------------------------

    @serialized
    def _show_driving(self) -> None:
        """Enable, disable and fill the driving controls from the engine and the runner."""
        drive, sim = self._drive, self._simulation
        state = self._runner.state
        busy = state in (RUNNING, TRAINING)
        manual = self.manual
        drive.back.disabled = busy or sim.undoable == 0
        if drive.manual.value != manual:
            drive.manual.value = manual
        drive.manual.button_style = "warning" if manual else ""  # on: unmistakably
        drive.pad.layout.display = "flex" if manual else "none"
        for button in drive.arrows.values():
            button.disabled = state == TRAINING
        self._ui.run.disabled = manual or state == TRAINING
        if state == RUNNING:
            drive.timeline.disabled = True
            drive.where.value = RUNNING_NOTE
            return  # the slider follows when the run pauses: no messages every frame
        span = self._timeline.span(sim)
        self._set_timeline(span.now - span.first, span.last - span.first)
        drive.timeline.disabled = busy or span.first == span.last
        drive.where.value = _where_html(sim, span.ahead)

    def _set_timeline(self, value: int, maximum: int) -> None:
        slider = self._drive.timeline
        self._timeline_pushing = True
        try:
            # The slider clamps its value to its range: widen the range first.
            if maximum >= slider.max:
                slider.max = maximum
                slider.value = value
            else:
                slider.value = value
                slider.max = maximum
        finally:
            self._timeline_pushing = False


def _where_html(sim, ahead: int) -> str:
    """Where the timeline stands: the episode and step shown, and the later steps kept."""
    here = f"episode {sim.episode} · step {sim.step_in_episode}"
    if not ahead:
        return f'<span class="qw-muted">{here} · now</span>'
    later = f"{ahead} later step{'s' if ahead != 1 else ''}"
    return (
        f'<span class="qw-warn">◀◀ {here}</span> <span class="qw-muted">· {later} kept: '
        "slide right to see them again; Step or Run from here drops them</span>"
    )
