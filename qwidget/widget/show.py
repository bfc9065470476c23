"""``qw.show(q, world)``: paint any Q table live in the widget's grid, read-only.

A bridge to code students write elsewhere: their own Q-learning loop (with Gymnasium, say)
keeps its table in a numpy array, and ``qw.show(q, world)`` paints it with the widget's
triangles and heatmap. Nothing in the picture can change the table: there are no controls and
clicks do nothing.

The rule for repainting: the first call for a grid of some size (rows × columns) in a kernel
displays a new :class:`QTableView`; every later call for a grid of that size repaints that
same view (with the new world's map, if it changed), so a loop that calls ``show`` every 50
episodes animates one picture instead of filling the notebook. ``new=True``, or closing the
view, starts a fresh one.

A world built by ``GridWorld.from_gymnasium`` remembers Gymnasium's action order in its
``gym_actions`` attribute (Gymnasium action ``i`` is qwidget's action ``gym_actions[i]``;
FrozenLake's is LEFT, DOWN, RIGHT, UP), and the table's columns are taken in that order, so
each value lands on its own arrow. Any other world uses qwidget's order: UP, DOWN, LEFT, RIGHT.
"""

from __future__ import annotations

from collections.abc import Mapping
from html import escape

import ipywidgets as widgets
import numpy as np

from ..engine import presets
from ..engine.world import Action, GridWorld
from . import layout, panels, scene
from .canvas import GridPainter, GridView
from .running import serialized
from .snapshot import Snapshot, titled
from .svg import render_svg

__all__ = ["QTableView", "show", "table_in_qwidget_order", "shown_view"]

#: The views ``show`` repaints, by grid size (rows, cols): one per size in a kernel.
_VIEWS: dict[tuple[int, int], QTableView] = {}


def _action_order(world: GridWorld) -> tuple[int, ...] | None:
    """qwidget's action for each column of a Gymnasium table, or None for qwidget's order."""
    order = getattr(world, "gym_actions", None)
    if order is None:
        return None
    try:
        actions = tuple(int(Action[a.upper()] if isinstance(a, str) else Action(a)) for a in order)
    except (KeyError, ValueError, TypeError, AttributeError) as error:
        raise ValueError(
            f"world.gym_actions must name each of UP, DOWN, LEFT, RIGHT once, got {order!r}"
        ) from error
    if sorted(actions) != [int(a) for a in Action]:
        raise ValueError(
            f"world.gym_actions must name each of UP, DOWN, LEFT, RIGHT once, got {order!r}"
        )
    return actions


def _table_of_mapping(q: Mapping, shape: tuple[int, int]) -> np.ndarray:
    """A ``{state: four values}`` dict (a ``defaultdict`` Q, say) as a table; zeros elsewhere."""
    table = np.zeros(shape)
    for state, row in q.items():
        if not (isinstance(state, (int, np.integer)) and 0 <= state < shape[0]):
            raise ValueError(
                f"q's keys must be states 0 to {shape[0] - 1} (y * cols + x), got {state!r}"
            )
        values = np.asarray(row, dtype=float)
        if values.shape != (shape[1],):
            raise ValueError(
                f"q[{state}] must hold {shape[1]} numbers, one per action, got {values.shape}"
            )
        table[int(state)] = values
    return table


def table_in_qwidget_order(q, world: GridWorld) -> np.ndarray:
    """``q`` checked and with its columns in qwidget's action order (a new array).

    Parameters
    ----------
    q : array_like or dict
        ``(world.n_states, 4)`` finite numbers; columns in Gymnasium's order when ``world``
        came from Gymnasium (``world.gym_actions``), in qwidget's otherwise. A dict maps
        states to their four values (states it lacks are 0).
    world : GridWorld
        The grid the table belongs to.

    Raises
    ------
    ValueError
        If ``q`` is not numeric, has another shape, or holds NaN or infinity.
    """
    expected = (world.n_states, len(Action))
    if isinstance(q, Mapping):
        q = _table_of_mapping(q, expected)
    try:
        table = np.array(q, dtype=float)
    except (TypeError, ValueError) as error:
        raise ValueError(f"q must be an array of numbers, got {type(q).__name__}") from error
    if table.shape != expected:
        raise ValueError(
            f"q must have shape {expected} (one row per state of this {world.cols}x"
            f"{world.rows} world, one column per action), got {table.shape}"
        )
    bad = ~np.isfinite(table)
    if bad.any():
        state, column = (int(i) for i in np.argwhere(bad)[0])
        x, y = world.position(state)
        raise ValueError(
            f"q must hold finite numbers; q[{state}, {column}] (cell ({x},{y})) is "
            f"{float(table[state, column])}, and {int(bad.sum())} value(s) in all are not finite"
        )
    order = _action_order(world)
    if order is None:
        return table
    ours = np.empty_like(table)
    ours[:, list(order)] = table
    return ours


def _world_of(world) -> GridWorld:
    if isinstance(world, GridWorld):
        return world
    if isinstance(world, str):
        return presets.load(world)
    raise ValueError(
        f"world must be a GridWorld or a preset name (one of {', '.join(presets.names())}), "
        f"got {type(world).__name__}; GridWorld.from_gymnasium(env) makes one from FrozenLake "
        "or CliffWalking"
    )


class QTableView(Snapshot, widgets.VBox):
    """A read-only grid that paints a Q table: the widget's triangles and heatmap, no controls.

    Made and repainted by :func:`show`. Its stored static picture (see
    :mod:`~qwidget.widget.snapshot`) is the table as it was when the view was displayed.

    Attributes
    ----------
    world : GridWorld
        The grid painted last.
    q : numpy.ndarray
        The table painted last, in qwidget's action order (UP, DOWN, LEFT, RIGHT).
    paints : int
        How many tables were painted.
    """

    def __init__(self, world: GridWorld, cell_size: int | None = None) -> None:
        super().__init__()
        self.world = world
        self.q = np.zeros((world.n_states, len(Action)))
        self.title = ""
        self.policy = self.numbers = False
        self.paints = 0
        self.painter = GridPainter(world, cell_size, target=layout.GRID_TARGET)
        self.caption = widgets.HTML()
        self.caption.add_class("qw-show-caption")
        self.legend = widgets.HTML(layout=widgets.Layout(width=f"{self.painter.canvas.width}px"))
        self.legend.add_class("qw-legend-box")
        # The widget's own style sheet and frame, so both look alike side by side.
        style = widgets.HTML(f"<style>{panels.CSS}</style>", layout=widgets.Layout(height="0px"))
        self.children = [style, self.caption, self.painter.canvas, self.legend]
        self.add_class("qw-root")
        self.add_class("qw-show")
        # The browser keeps nothing of a canvas: a reload or a second view starts blank.
        self.painter.canvas.on_client_ready(self._repaint_all)

    @serialized
    def paint(
        self,
        q,
        world: GridWorld,
        *,
        title: str | None = None,
        policy: bool = False,
        numbers: bool = False,
    ) -> None:
        """Check ``q`` against ``world`` and paint it; a bad table changes nothing.

        Parameters are those of :func:`show`.
        """
        table = table_in_qwidget_order(q, world)
        self.world, self.q, self.policy, self.numbers = world, table, bool(policy), bool(numbers)
        self.title = title if title is not None else f"Q on {world.name or 'your world'}"
        self.paints += 1
        self._paint()

    def _paint(self) -> None:
        if self.comm is None:  # closed: nothing left to paint on
            return
        picture = scene.q_picture(self.world, self.q)
        view = GridView(
            self.world, self.q, None, policy=self.policy, picture=picture, numbers=self.numbers
        )
        self.painter.paint(view)
        self.legend.layout.width = f"{self.painter.canvas.width}px"
        self.legend.value = _colour_key(panels.legend_html(picture.scale, picture))
        best = np.abs(self.q[self.world.open_states]).max(initial=0.0)
        order = "Gymnasium's" if _action_order(self.world) is not None else "qwidget's"
        self.caption.value = (
            f"<b>{escape(self.title)}</b> · read-only · largest |Q| {best:.3g} · "
            f"columns in {order} action order"
        )

    @serialized
    def _repaint_all(self) -> None:
        self.painter.forget()
        self._paint()

    def _snapshot(self) -> str:
        svg = render_svg(
            self.world,
            self.q,
            policy=self.policy,
            values=self.numbers,
            cell_size=self.painter.grid.cell_size,
            title=self.title,
        )
        return titled(svg, self.title)

    def __repr__(self) -> str:
        return f"QTableView(world={self.world.name or 'custom'!r}, paints={self.paints})"


def _colour_key(legend: str) -> str:
    """The widget's legend without its first line (agent, path, DP arrows: nothing a table
    shows), keeping the colour scale and what the colours mean; all of it if it has no scale."""
    start = legend.find('<div class="qw-scale">')
    return legend if start < 0 else legend[start:]


def shown_view(world: GridWorld) -> QTableView | None:
    """The open view :func:`show` would repaint for a grid the size of ``world``, if any."""
    view = _VIEWS.get((world.rows, world.cols))
    return view if view is not None and view.comm is not None else None


def show(
    q,
    world: GridWorld | str,
    *,
    title: str | None = None,
    policy: bool = False,
    numbers: bool = False,
    new: bool = False,
    cell_size: int | None = None,
) -> None:
    """Paint the Q table ``q`` of ``world`` live in the widget's grid, read-only.

    The first call for a grid of some size displays a new view below the cell; a later call
    for a grid of the same size repaints that view (so a training loop can call it every few
    episodes). A table with another shape, or holding NaN or infinity, raises and leaves the
    picture as it was.

    Parameters
    ----------
    q : array_like or dict
        ``(world.n_states, 4)``: one row per state (``y * cols + x``), one column per action,
        in Gymnasium's order if ``world`` came from ``GridWorld.from_gymnasium`` and in
        qwidget's (UP, DOWN, LEFT, RIGHT) otherwise; or a dict ``{state: four values}``
        (a ``defaultdict`` Q table), 0 for the states it lacks.
    world : GridWorld or str
        The grid, or a preset's name.
    title : str, optional
        A line above the grid (``"Q on <world>"`` if omitted).
    policy : bool
        Draw each cell's greedy arrow.
    numbers : bool
        Print every triangle's value on it.
    new : bool
        Display a new view even if one of this size is open.
    cell_size : int, optional
        Pixels per cell of a new view (the grid is about 440 pixels wide by default).

    ``show`` displays the view itself and returns None, so a call on a cell's last line does
    not show the picture twice; :func:`shown_view` hands back the view.

    Raises
    ------
    ValueError
        For a table of the wrong shape, non-finite values, or a world that is not a GridWorld.

    Examples
    --------
    >>> import qwidget as qw, numpy as np     # doctest: +SKIP
    >>> world = qw.presets.load("Cliff")
    >>> q = np.zeros((world.n_states, 4))
    >>> for episode in range(500):
    ...     ...                                # the student's own loop updates q
    ...     if episode % 50 == 0:
    ...         qw.show(q, world)              # one picture, repainted
    """
    world = _world_of(world)
    table_in_qwidget_order(q, world)  # refuse a bad table before anything is made or shown
    key = (world.rows, world.cols)
    view = None if new else shown_view(world)
    fresh = view is None
    if fresh:
        view = QTableView(world, cell_size)
    view.paint(q, world, title=title, policy=policy, numbers=numbers)
    if fresh:
        _VIEWS[key] = view
        from IPython.display import display

        display(view)
