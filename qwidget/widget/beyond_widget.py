"""The widget's half of the rules beyond one step: the traits ``n_step``, ``lam``,
``planning_steps`` and ``kappa``, and their sliders, shown only for the rules that use them.

:class:`RuleParameters` is a part of :class:`~qwidget.widget.app.QLearningWidget` (as
:class:`~qwidget.widget.dp.DynamicProgramming` is): the traits are checked by the trait types
of :mod:`~qwidget.widget.traits`, handed to the learner by :mod:`~qwidget.widget.parameters`
(in place: what was learned is kept), and saved and loaded with the learner's configuration.
The words and pictures these rules add are in :mod:`~qwidget.widget.beyond`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import ipywidgets as widgets
from traitlets import HasTraits, observe

from ..engine.agents import RULE_PARAMETERS
from . import beyond
from .controls import bind
from .running import entry
from .traits import AtLeast, Count, UnitInterval

__all__ = ["RuleParameters", "RuleSliders", "rule_sliders"]


@dataclass
class RuleSliders:
    """The four sliders and ``row``, the line that holds them (hidden for a one-step rule)."""

    n_step: widgets.IntSlider
    lam: widgets.FloatSlider
    planning_steps: widgets.IntSlider
    kappa: widgets.FloatLogSlider
    row: widgets.HBox

    def show(self, method: str) -> None:
        """Show the sliders of the parameters ``method`` uses, and the row only if any."""
        used = beyond.uses(method)
        for name in RULE_PARAMETERS:
            control = getattr(self, name)
            display = None if name in used else "none"
            if control.layout.display != display:
                control.layout.display = display
        display = None if used else "none"
        if self.row.layout.display != display:
            self.row.layout.display = display


def _styled(control: widgets.Widget, name: str, css: str) -> widgets.Widget:
    control.add_class(css)
    symbol, meaning = beyond.PARAMETERS[name]
    control.description = symbol
    control.tooltip = meaning
    return control


def rule_sliders() -> RuleSliders:
    """The sliders at the engine's defaults, hidden until a rule that uses them is chosen.

    The ranges are what a person may drag (n up to 20, up to 100 planning steps, κ from 10⁻⁶
    to 1 on a log scale); Python may set any value the traits accept.
    """
    style = {"description_width": "34px"}
    n_step = widgets.IntSlider(
        value=4, min=1, max=20, step=1, style=style, layout=widgets.Layout(width="196px")
    )
    lam = widgets.FloatSlider(
        value=0.9,
        min=0.0,
        max=1.0,
        step=0.01,
        readout_format=".2f",
        style=style,
        layout=widgets.Layout(width="196px"),
    )
    planning = widgets.IntSlider(
        value=10, min=0, max=100, step=1, style=style, layout=widgets.Layout(width="210px")
    )
    kappa = widgets.FloatLogSlider(
        value=1e-4,
        base=10,
        min=-6,
        max=0,
        step=0.1,
        readout_format=".0e",
        style=style,
        layout=widgets.Layout(width="210px"),
    )
    label = widgets.HTML('<span class="qw-muted">Rule</span>')
    controls = (
        _styled(n_step, "n_step", "qw-n-step"),
        _styled(lam, "lam", "qw-lambda"),
        _styled(planning, "planning_steps", "qw-planning-steps"),
        _styled(kappa, "kappa", "qw-kappa"),
    )
    row = widgets.HBox(
        [label, *controls],
        layout=widgets.Layout(align_items="center", grid_gap="4px", flex_flow="row wrap"),
    )
    row.add_class("qw-rule-params")
    sliders = RuleSliders(*controls, row=row)
    sliders.show("q-learning")
    return sliders


class RuleParameters(HasTraits):
    """The traits of the rules beyond one step, for ``QLearningWidget``.

    It uses the widget's ``_ui.rules`` (a :class:`RuleSliders`), ``_simulation``, ``panels``
    and ``_ready``.
    """

    n_step = Count(
        4, minimum=1, help="n-step Sarsa's n, 1 or more: rewards summed before bootstrapping."
    )
    lam = UnitInterval(0.9, help="Sarsa(λ)'s λ in [0, 1]: how slowly eligibility traces fade.")
    planning_steps = Count(
        10, minimum=0, help="Dyna's simulated updates after each real step, 0 or more."
    )
    kappa = AtLeast(1e-4, minimum=0.0, help="Dyna-Q+'s exploration bonus weight κ ≥ 0.")

    def __init__(self, **kwargs) -> None:
        # Set by ``_take_rule_arguments`` once the widget can report a bad value, not by
        # traitlets on the way up (an error there would leave a half-made widget).
        self._rule_arguments = {
            name: kwargs.pop(name) for name in RULE_PARAMETERS if name in kwargs
        }
        super().__init__(**kwargs)

    def _take_rule_arguments(self) -> None:
        """Set the constructor's ``n_step``, ``lam``, ``planning_steps`` and ``kappa``."""
        for name, value in self._rule_arguments.items():
            setattr(self, name, value)

    def _wire_rules(self, guard: Callable[[Callable], Callable]) -> None:
        """Bind the four sliders to their traits and show those of the chosen rule."""
        for name in RULE_PARAMETERS:
            bind(getattr(self._ui.rules, name), self, name, guard)
        self._ui.rules.show(self.method)

    @observe("method")
    def _show_rule_sliders(self, change) -> None:
        ui = getattr(self, "_ui", None)
        if ui is not None:
            ui.rules.show(change["new"])

    @observe(*RULE_PARAMETERS)
    @entry
    def _say_rule_parameter(self, change) -> None:
        if getattr(self, "_ready", False):
            message = beyond.parameter_message(change["name"], change["new"], self._simulation)
            self.panels.say(message)
