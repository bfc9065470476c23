"""The static picture a displayed widget leaves behind, for pages where widgets do not run.

A widget's output normally holds only a reference to a live model (``application/vnd.jupyter.
widget-view+json``) and its one-line ``repr``: GitHub, nbviewer and ``jupyter nbconvert --to
html`` cannot reach the kernel, so they printed ``QLearningWidget(...)`` or ``VBox(...)``.
:class:`Snapshot` adds an ``image/svg+xml`` picture of the grid to the same output, drawn by
:func:`~qwidget.widget.svg.render_svg` from the engine's state. Front ends choose one entry of
the bundle: JupyterLab, Notebook 7 and Voilà rank the live widget first; a page without a widget
manager falls back to the picture (nbconvert does when the notebook stores no widget state, as
the lessons do).

The picture is made once, when the output is made: it is the grid as it was at that moment,
and it does not follow the live widget afterwards. It is plain text with fixed precision and no
random ids, so a seeded widget gives the same bytes on every run and strict nbval can compare
the stored output.
"""

from __future__ import annotations

import warnings
from html import escape

import numpy as np

from ..engine.agents import METHODS
from ..engine.simulation import Simulation
from . import colab
from .running import LOCK
from .svg import render_svg

__all__ = ["SVG_MIME", "Snapshot", "caption", "snapshot_svg", "titled"]

#: The mime type of the static picture.
SVG_MIME = "image/svg+xml"


def caption(simulation: Simulation, name: str) -> str:
    """One line that says what the picture shows: the map, the rule and where training is.

    Parameters
    ----------
    simulation : Simulation
        The simulation pictured.
    name : str
        The map's name as the widget calls it (its preset, or ``"Custom"``).
    """
    method = METHODS.get(simulation.learner.method, simulation.learner.method)
    return f"{name} · {method} · episode {simulation.episode}, step {simulation.step_in_episode}"


def snapshot_svg(
    simulation: Simulation,
    name: str,
    *,
    q: np.ndarray | None = None,
    policy: bool = False,
    numbers: bool = False,
    cell_size: int | None = None,
    agent: bool = True,
) -> str:
    """An SVG picture of ``simulation`` now: the grid, Q, the agent and its path, a caption.

    Parameters
    ----------
    simulation : Simulation
        What to draw.
    name : str
        The map's name for the caption.
    q : numpy.ndarray, optional
        ``(n_states, 4)`` values to draw instead of the learner's Q.
    policy : bool
        Draw the greedy arrows.
    numbers : bool
        Print each cell's best value.
    cell_size : int, optional
        Pixels per cell, normally the live widget's, so both are the same size.
    agent : bool
        Draw the agent and its path.

    Returns
    -------
    str
        The SVG document; it also carries the caption as its ``<title>`` (a tooltip and the
        text a screen reader reads).
    """
    if agent:
        trail = simulation.trail if len(simulation.trail) > 1 else simulation.last_trail
        state = simulation.state
    else:
        trail, state = (), None
    line = caption(simulation, name)
    svg = render_svg(
        simulation.world,
        simulation.learner.q if q is None else q,
        agent=state,
        trail=trail,
        policy=policy,
        cell_size=cell_size,
        title=line,
        values=numbers,
    )
    return titled(svg, line)


def titled(svg: str, text: str) -> str:
    """``svg`` with ``text`` as its ``<title>`` (a tooltip, and what a screen reader reads)."""
    opening, rest = svg.split(">", 1)
    return f"{opening}>\n<title>{escape(text)}</title>{rest}"


class Snapshot:
    """Mixin for an ipywidgets widget: its mime bundle also carries :func:`snapshot_svg`.

    Mix it in before the ipywidgets base. By default it pictures a
    :class:`~qwidget.widget.app.QLearningWidget` (its ``simulation``, ``preset``,
    ``show_policy``, ``show_numbers`` and cell size); another widget overrides
    ``_snapshot()``. ``text/plain`` stays the widget's ``repr``. The picture is the grid as it
    was when the widget was displayed: a cell that trains and then shows the widget stores the
    trained grid, and later steps change only the live view. It draws the learned Q (the
    ``"q"`` view) whatever ``view`` the widget shows. In Google Colab the first display
    also switches on Colab's custom widget manager (:mod:`~qwidget.widget.colab`).
    """

    def _snapshot(self) -> str:
        return snapshot_svg(
            self.simulation,
            self.preset,
            policy=self.show_policy,
            numbers=self.show_numbers,
            cell_size=self.painter.grid.cell_size,
        )

    def _repr_mimebundle_(self, **kwargs):
        # In Colab the custom widget manager must be on before the output renders.
        metadata = colab.output_metadata()
        data = super()._repr_mimebundle_(**kwargs)
        if data is None:  # ipywidgets gives no bundle for a widget without a view
            return data
        try:
            with LOCK:  # a run loop or a click on another thread may be changing the engine
                data[SVG_MIME] = self._snapshot()
        except Exception as error:  # noqa: BLE001 - the live widget must show regardless
            # Whatever went wrong in drawing the copy, the live widget still shows; only the
            # static copy is missing, and the warning says so.
            warnings.warn(f"no static picture of the widget: {error}", stacklevel=2)
        return (data, metadata) if metadata else data
