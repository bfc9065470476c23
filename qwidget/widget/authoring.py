"""Exercises of a teacher's own: which controls a widget shows, and which it shows but locks.

``QLearningWidget(preset="Cliff", controls=["gamma", "run", "step"], locked=["gamma"])`` shows
only those three controls, with the γ slider disabled: a lesson where the students watch one
setting without changing it. The names are those a teacher already knows from Python:

- the trait names of the parameter controls (``alpha``, ``gamma``, ``epsilon``, ``speed``,
  ``preset``, ``method``, ``view``, ``slip``, ``edit_tool``, ``rewards``, ... :
  :data:`PARAMETER_CONTROLS`; ``tool`` is short for ``edit_tool``);
- the method names of the buttons (``run``, ``step``, ``reset_agent``, ``reset_all``,
  ``train``, ``restore_map``, ``sweep``, ``improve``; ``evaluate`` is the "Evaluate π"
  button, ``sweep(kind="evaluation")``: :data:`BUTTON_CONTROLS`).

A locked control is disabled in the browser, and the widget refuses what a click on it would
do: with ``edit_tool`` locked (or hidden) a click on the grid edits nothing and says why. A
locked or hidden control only binds the person at the screen: Python calls (``w.gamma = 0.5``,
``w.set_cell(...)``, ``w.step()``) still work, so the teacher's own cells can change
anything.

:class:`ControlSet` is the checked pair of lists; :func:`arrange` applies one to the control
widgets (``QLearningWidget._ui``) without knowing the widget itself.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterable
from dataclasses import dataclass

import ipywidgets as widgets

from ..engine.simulation import Simulation
from ..engine.student import StudentCodeError
from .controls import TRAIT_CONTROLS, Controls
from .reward_editing import RewardEditing
from .running import LOCK
from .student_rules import StudentHooks
from .traits import refusing

__all__ = [
    "ALIASES",
    "BUTTON_CONTROLS",
    "CONTROL_NAMES",
    "ControlSet",
    "Exercise",
    "ExerciseControls",
    "PARAMETER_CONTROLS",
    "arrange",
    "screen_action",
]

#: Parameter controls: the trait's name -> the fields of ``Controls`` that show it.
PARAMETER_CONTROLS: dict[str, tuple[str, ...]] = {
    **{trait: (field,) for trait, field in TRAIT_CONTROLS.items()},
    "speed": ("speed", "speed_label"),
    "edit_tool": ("tools", "cell_reward"),
    "rewards": ("rewards",),
}
#: Buttons: the widget method's name (``evaluate`` for "Evaluate π") -> the fields.
BUTTON_CONTROLS: dict[str, tuple[str, ...]] = {
    "run": ("run",),
    "step": ("step",),
    "reset_agent": ("reset_agent",),
    "reset_all": ("reset_all",),
    "train": ("episodes", "train", "progress"),
    "restore_map": ("restore",),
    "sweep": ("sweep",),
    "evaluate": ("evaluate",),
    "improve": ("improve",),
}
#: Every name ``controls=`` and ``locked=`` accept, in the order an error message lists them.
CONTROL_NAMES: dict[str, tuple[str, ...]] = {**PARAMETER_CONTROLS, **BUTTON_CONTROLS}
#: Other spellings: the short name of the edit tools.
ALIASES = {"tool": "edit_tool"}


def _names(argument: str, names: object) -> tuple[str, ...]:
    """``names`` checked: a list (or one string) of :data:`CONTROL_NAMES`, in order, once each."""
    if isinstance(names, str):
        names = [names]
    if not isinstance(names, Iterable):
        raise ValueError(
            f"{argument} must be a list of control names, e.g. {argument}=['gamma', 'step'], "
            f"got {names!r}"
        )
    checked: list[str] = []
    for name in names:
        key = ALIASES.get(name, name) if isinstance(name, str) else name
        if key not in CONTROL_NAMES:
            allowed = ", ".join([*CONTROL_NAMES, *ALIASES])
            raise ValueError(f"unknown control {name!r} in {argument}; allowed: {allowed}")
        if key not in checked:
            checked.append(key)
    return tuple(checked)


@dataclass(frozen=True)
class ControlSet:
    """Which controls show (``shown``, None for all) and which of them are disabled.

    Raises
    ------
    ValueError
        For a name that is no control; the message lists the valid ones.
    """

    shown: tuple[str, ...] | None = None
    locked: tuple[str, ...] = ()

    @classmethod
    def of(cls, controls: object = None, locked: object = ()) -> ControlSet:
        """The set of ``controls=`` (None: every control) and ``locked=`` (None: none)."""
        shown = None if controls is None else _names("controls", controls)
        return cls(shown, () if locked is None else _names("locked", locked))

    def visible(self, name: str) -> bool:
        """Whether the control ``name`` shows."""
        return self.shown is None or name in self.shown

    def allows(self, name: str) -> bool:
        """Whether a person may use ``name`` from the screen: it shows and is not locked."""
        return self.visible(name) and name not in self.locked


def _leaves(box: widgets.Widget) -> list[widgets.Widget]:
    """The widgets inside ``box`` that are no boxes, in the order they are laid out."""
    children = getattr(box, "children", None)
    if children is None:
        return [box]
    return [leaf for child in children for leaf in _leaves(child)]


def _fields_of(ui: Controls, names: Iterable[str]) -> list[widgets.Widget]:
    found = []
    for name in names:
        for field in CONTROL_NAMES[name]:
            value = getattr(ui, field, None)
            found += list(value.values()) if isinstance(value, dict) else [value]
    return [widget for widget in found if widget is not None]


def _emptied(box: widgets.Widget, hidden: set[int], labels: set[int]) -> set[int]:
    """The rows left without a control and the labels ("Edit", "pits") whose controls are
    all hidden, when the leaves ``hidden`` are: those to hide as well."""
    out: set[int] = set()

    def shows(widget) -> bool:
        children = getattr(widget, "children", None)
        if children is None:
            return id(widget) not in hidden and widget.layout.display != "none"
        showing = [shows(child) for child in children]
        # A label names the controls after it, up to the next label.
        for i, child in enumerate(children):
            if id(child) in labels:
                after = []
                for later, visible in zip(children[i + 1 :], showing[i + 1 :], strict=True):
                    if id(later) in labels:
                        break
                    after.append(visible)
                showing[i] = any(after)
                if not showing[i]:
                    out.add(id(child))
        if not any(showing):
            out.add(id(widget))
        return any(showing)

    shows(box)
    return out


def arrange(ui: Controls, controls: ControlSet) -> None:
    """Show, hide, lock and unlock ``ui``'s widgets as ``controls`` says.

    Only what an exercise changes is touched: a widget hidden or disabled for another reason
    (a training under way, nothing to undo) stays as it is.
    """
    every = _leaves(ui.box)
    named = set(map(id, _fields_of(ui, CONTROL_NAMES)))
    # Labels are the HTML leaves that stand for no control; every other leaf is a control.
    labels = {id(w) for w in every if isinstance(w, widgets.HTML) and id(w) not in named}
    shown = set(map(id, every if controls.shown is None else _fields_of(ui, controls.shown)))
    hidden = {id(w) for w in every if id(w) not in labels and id(w) not in shown}
    hidden |= _emptied(ui.box, hidden, labels)
    for widget in (ui.box, *_boxes(ui.box), *every):
        if id(widget) in hidden:
            widget.layout.display = "none"
        elif id(widget) in ui.hidden:
            widget.layout.display = None
    ui.hidden = hidden
    before, ui.locked = ui.locked, {id(widget) for widget in _fields_of(ui, controls.locked)}
    for widget in every:
        if hasattr(widget, "disabled") and id(widget) in ui.locked:
            widget.disabled = True
        elif hasattr(widget, "disabled") and id(widget) in before:
            widget.disabled = ui.training and widget in ui.waiting_for_training
        if id(widget) in ui.locked:
            widget.add_class("qw-locked")
        elif id(widget) in before:
            widget.remove_class("qw-locked")


def _boxes(box: widgets.Widget) -> list[widgets.Widget]:
    """The boxes inside ``box``."""
    inner = [child for child in getattr(box, "children", ()) if hasattr(child, "children")]
    return [found for child in inner for found in (child, *_boxes(child))]


def screen_action(callback: Callable) -> Callable:
    """``callback`` as a click or a typed value runs it: a click on a disabled button
    (locked, or waiting for a training) does nothing, and a failure of the student's code is
    left to the Q-update panel, which shows it (``student_rules``), not to the error area.

    The browser sends no click from a disabled button; this also refuses one that arrives
    anyway (a message sent before the button was locked, a front end of another kind).
    """

    @functools.wraps(callback)
    def checked(*args, **kwargs):
        if args and isinstance(args[0], widgets.Button) and args[0].disabled:
            return None
        try:
            return callback(*args, **kwargs)
        except StudentCodeError:
            return None

    return checked


class ExerciseControls:
    """``controls`` and ``locked`` of ``QLearningWidget`` (it has them), and the checks its
    callbacks make; they use the widget's ``_ui`` (the control widgets) and ``panels``."""

    _exercise = ControlSet()

    @property
    def controls(self) -> tuple[str, ...]:
        """The names of the controls shown (all of :data:`CONTROL_NAMES` unless an exercise
        chose some). Assign a list of names to show only those; None shows them all."""
        shown = self._exercise.shown
        return tuple(CONTROL_NAMES) if shown is None else shown

    @controls.setter
    def controls(self, names) -> None:
        self._set_exercise(names, self._exercise.locked)

    @property
    def locked(self) -> tuple[str, ...]:
        """The names of the controls shown but disabled; assign a list to lock others (an
        empty list unlocks them all). Python calls still change what they stand for."""
        return self._exercise.locked

    @locked.setter
    def locked(self, names) -> None:
        self._set_exercise(self._exercise.shown, names)

    def _set_exercise(self, controls, locked) -> None:
        with refusing():
            chosen = ControlSet.of(controls, locked)
        with LOCK:
            self._exercise = chosen
            arrange(self._ui, chosen)
            locked_map = not chosen.allows("edit_tool")
            self.panels.hint = "In this exercise the map cannot be edited." if locked_map else None
            self.panels.say("")

    def _allows(self, name: str) -> bool:
        """Whether the person at the screen may use the control ``name``."""
        return self._exercise.allows(name)

    def _press_taken(self, x: int, y: int) -> bool:
        """Whether a click on cell (x, y) was dealt with here: refused, if the edit tools are
        hidden or locked (the status line says why), or given to the Reward tool."""
        if not self._allows("edit_tool"):
            self.panels.say("The map is locked in this exercise: clicks do not edit it.", warn=True)
            return True
        if self.edit_tool == "reward":
            self._reward_clicked(x, y)
            return True
        return False


class Exercise(ExerciseControls, RewardEditing, StudentHooks):
    """What a teacher sets up in a ``QLearningWidget`` (it has all of this): the controls
    shown and locked, the rewards and the Reward tool (``reward_editing``), and the
    student's own update and ε-greedy (``student_rules``)."""

    def _author(self, controls, locked, update, choose) -> None:
        """Once the controls exist: wire the reward fields, arrange the controls for the
        exercise and put the student's functions in."""
        self._wire_rewards(self._guard)
        self._set_exercise(controls, locked)
        self._set_rules(update, choose)

    def _adopt_authoring(self, sim: Simulation) -> None:
        """A new simulation: ``rewards`` describes its world, and it learns with the
        student's functions if there are any."""
        self.rewards = sim.world.rewards
        self._use_rules(sim)

    def _press(self, x: int, y: int) -> None:
        """A click on cell (x, y): refused, given to the Reward tool, or a map edit."""
        if not self._press_taken(x, y):
            self._pressed(x, y)
