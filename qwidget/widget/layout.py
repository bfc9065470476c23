"""Where everything sits: the text panels, and the boxes that arrange grid, controls, panels,
learning curve and error area into the widget.

Only ipywidgets boxes and HTML widgets are made here, empty; :meth:`Panels.show` fills the
panels from the engine's state with the pure functions of :mod:`~qwidget.widget.panels`.
"""

from __future__ import annotations

import functools
from collections.abc import Iterator
from dataclasses import dataclass

import ipywidgets as widgets

from ..engine.simulation import Simulation
from . import beyond, glyphs, panels, scene, student_rules
from .canvas import CurvePainter, GridPainter
from .scene import Picture

__all__ = ["GRID_TARGET", "RIGHT_WIDTH", "Panels", "arrange", "descendants"]

#: The grid's width in pixels when no cell size is given.
GRID_TARGET = 440
#: The width of the right column (statistics, choice, update, curve, log).
RIGHT_WIDTH = 468


@dataclass
class Panels:
    """The text panels, ``left``, the grid's column (as wide as the grid), ``right``, the
    panels' column, and ``main``, the box holding both (:mod:`~qwidget.widget.fitting`
    arranges them for the room the page gives)."""

    status: widgets.HTML
    note: widgets.HTML
    hover: widgets.HTML
    formula: widgets.HTML
    legend: widgets.HTML
    stats: widgets.HTML
    choice: widgets.HTML
    update: widgets.HTML
    log: widgets.HTML
    left: widgets.VBox
    right: widgets.VBox | None = None
    main: widgets.HBox | None = None
    least: int = GRID_TARGET + 1  # the grid column's smallest width
    _legend: tuple | None = None  # what the legend shows: view, scale, undefined cells
    #: What the status line says when there is nothing to say (None: how to edit the map).
    hint: str | None = None

    def say(self, message: str, warn: bool = False) -> None:
        """Show ``message`` on the status line (highlighted with ``warn``)."""
        self.status.value = panels.status_html(message, warn, self.hint)

    def show(
        self,
        sim: Simulation,
        hover: tuple[int, int] | None,
        picture: Picture | None = None,
        legend: bool = False,
    ) -> None:
        """Fill the panels from ``sim`` (``hover`` is the cell under the mouse, ``picture``
        what the grid shows). The legend is rewritten when the view or its scale changed, or
        with ``legend``."""
        world = sim.world
        picture = picture or scene.q_picture(world, sim.learner.q)
        key = (
            picture.view,
            picture.scale,
            picture.undefined is not None and picture.undefined.any(),
        )
        if legend or key != self._legend:
            self._legend = key
            self.legend.value = panels.legend_html(picture.scale, picture)
        self.formula.value = beyond.formula_html(sim.learner.method)
        self.stats.value = panels.stats_html(sim) + beyond.schedule_html(sim)
        self.choice.value = student_rules.choice_html(sim, world)
        # With a student's rule, these also show the student's choice and new Q; the rules
        # beyond one step (which a student's function cannot drive) say what their step did.
        if student_rules.involved(sim):
            self.update.value = student_rules.update_html(sim, world)
        else:
            self.update.value = beyond.update_html(sim, world)
        self.log.value = student_rules.log_html(sim, world)
        self.hover.value = panels.hover_html(world, sim.learner.q, hover, picture)
        self.note.value = panels.note_html(picture)

    def fit(self, grid_width: int) -> None:
        """Make the grid's column as wide as the grid (at least ``least``): the legend wraps
        there."""
        width = f"{max(self.least, grid_width)}px"
        if self.left.layout.width != width:
            self.left.layout.width = width


def arrange(
    painter: GridPainter,
    curve: CurvePainter,
    controls: widgets.Box,
    errors: widgets.Widget,
    under_grid: widgets.Widget | None = None,
) -> tuple[Panels, list[widgets.Widget]]:
    """The panels, and the widget's children: title and status, controls, the grid's column
    beside the right column, and the error area below; ``under_grid`` (the driving controls)
    goes right under the grid."""
    html = functools.partial(widgets.HTML, layout=widgets.Layout(width="100%"))

    def tagged(*classes: str) -> widgets.HTML:
        panel = html()
        for name in classes:
            panel.add_class(name)
        return panel

    hover, formula, legend = tagged("qw-hover"), tagged("qw-formula-line"), tagged("qw-legend-box")
    note = tagged("qw-note-line")
    driving = [] if under_grid is None else [under_grid]
    left = widgets.VBox([painter.canvas, *driving, note, hover, formula, legend])
    shown = Panels(
        status=tagged("qw-status"),
        note=note,
        hover=hover,
        formula=formula,
        legend=legend,
        stats=tagged("qw-card", "qw-stats"),
        choice=tagged("qw-card", "qw-choice"),
        update=tagged("qw-card", "qw-qupdate"),
        log=tagged("qw-card", "qw-log"),
        left=left,
    )
    shown.say("")
    curve_title = widgets.HTML(
        '<div class="qw-h">Learning curve <span class="qw-muted" style="text-transform:'
        f'none">· reward per episode <span class="qw-pos">━</span> and its '
        f'{curve.window}-episode average <span class="qw-mean">━</span></span></div>'
    )
    curve_card = widgets.VBox([curve_title, curve.canvas])
    curve_card.add_class("qw-card")
    right = widgets.VBox(
        [shown.stats, shown.choice, shown.update, curve_card, shown.log],
        layout=widgets.Layout(width=f"{RIGHT_WIDTH}px", min_width=f"{RIGHT_WIDTH}px"),
    )
    title = widgets.HTML(
        f'<span class="qw-title">{glyphs.svg_icon("agent", size=22)} Q-learning in a gridworld'
        "</span>"
    )
    top = widgets.HBox(
        [title, shown.status], layout=widgets.Layout(align_items="center", grid_gap="16px")
    )
    main = widgets.HBox([left, right], layout=widgets.Layout(grid_gap="14px", flex_flow="row wrap"))
    shown.right, shown.main = right, main
    style = widgets.HTML(f"<style>{panels.CSS}</style>", layout=widgets.Layout(height="0px"))
    return shown, [style, top, controls, main, errors]


def descendants(widget: widgets.Widget) -> Iterator[widgets.Widget]:
    """Every widget inside ``widget``, innermost first (to close them all)."""
    # MultiCanvas keeps its layers in _canvases, not in children.
    for child in (*getattr(widget, "children", ()), *getattr(widget, "_canvases", ())):
        yield from descendants(child)
        yield child
