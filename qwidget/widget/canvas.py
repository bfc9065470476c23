"""Paint the scene with ipycanvas: a few batched calls per frame, one ``hold_canvas`` each.

:class:`GridPainter` owns a four-layer ``MultiCanvas``:

0. ``cells``: the grid lines and each cell's colour; repainted only when the map changes;
1. ``values``: the view's picture (heatmap squares, triangles, outlines, hatching of cells
   without a value, the numbers on demand) and, on demand, the greedy and the DP policy's
   arrows; repainted cell by cell, only where what it shows changed, unless the view, its
   colour scale, an option or the map changed;
2. ``marks``: the cells' glyphs, above the triangles so the start's glyph shows; drawn as
   shapes (:mod:`~qwidget.widget.glyphs`), a few batched calls, so no emoji font is needed;
   repainted only when the map or the look changes;
3. ``overlay``: the path (the ice's moves marked), the outlines of the pairs Dyna planned
   from in the last step, the agent and the hovered cell; repainted every frame.

It remembers what the browser shows (the world, the view and its scale, a copy of the numbers
shown) and works out what to send from that, so the widget just calls
:meth:`GridPainter.paint` with the current state. The numbers are the one exception to
batching: ipycanvas has no batched text, so each is one ``fill_text`` of about 32 bytes.
Arrays are computed before the ``hold_canvas`` block opens: the block has no ``try/finally``,
and :func:`frame` cleans up after an error instead.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np
from ipycanvas import Canvas, MultiCanvas, hold_canvas
from ipycanvas.canvas import COMMANDS

from ..engine.simulation import Simulation, StepRecord
from ..engine.world import GridWorld
from . import beyond, glyphs, scene
from .colours import DEFAULT, Look
from .panels import CURVE_WINDOW, curve_geometry

__all__ = ["GridPainter", "CurvePainter", "GridView", "Frame", "frame", "LAYERS", "EMOJI_FONT"]

LAYERS = ("cells", "values", "marks", "overlay")
EMOJI_FONT = "'Noto Color Emoji', 'Apple Color Emoji', 'Segoe UI Emoji', sans-serif"
TEXT_FONT = "system-ui, -apple-system, 'Segoe UI', sans-serif"
_NO_POLYGONS = np.zeros((0, 3, 2), dtype=np.float32)
#: The learning curve's mark of a scheduled map change.
MARK_RGB = (255, 140, 90)
#: The cell sizes (pixels) a painter accepts: below 8 nothing is legible, and above 256 a
#: grid of any size quickly outgrows what a browser canvas can hold (and shows blank).
CELL_SIZES = (8, 256)


#: The drawing attributes that are ``Float`` traits (ipycanvas sends them as floats).
_FLOAT_STYLES = frozenset({"line_width", "shadow_blur", "global_alpha", "miter_limit"})


def _style(layer: Canvas, name: str, value: object) -> None:
    """``setattr(layer, name, value)`` for a drawing attribute, at a tenth of its cost.

    ipycanvas sends one ``set`` command per attribute set, after traitlets has validated the
    value and notified observers of the change (about 15 µs, more than drawing a batch of
    shapes; a frame sets a dozen). The painter's values are its own CSS strings and numbers,
    already valid, so this records the value on the layer and queues the very command
    ipycanvas would send (the bytes on the wire are the same).
    """
    # Like ipycanvas: the trait holds the validated value (a float for a Float trait), the
    # command the value as given.
    layer._trait_values[name] = float(value) if name in _FLOAT_STYLES else value
    layer._canvas_manager.send_command(layer, [COMMANDS["set"], [Canvas.ATTRS[name], value]])


def _css(rgb: Sequence[int], alpha: float = 1.0) -> str:
    r, g, b = (int(v) for v in rgb)
    return f"rgba({r}, {g}, {b}, {alpha:g})"


@contextmanager
def frame(canvas: Canvas | MultiCanvas) -> Iterator[None]:
    """One ``hold_canvas`` block that survives an error and a reloaded page.

    ipycanvas's manager remembers which canvas it last addressed and skips the switch command
    when the next command goes to the same one. A reloaded page (or a new view) starts with
    no current canvas, so the first command of a frame would fail in the browser ("reading
    'setAttr'"); forgetting the current canvas at every frame costs one tiny command and
    makes every frame self-contained. If the block raises, ``hold_canvas`` skips its flush and
    leaves caching on, which would silently hold back all later drawing: undo that here.
    """
    manager = getattr(canvas, "_canvas_manager", None)
    if manager is not None and hasattr(manager, "_current_canvas"):
        manager._current_canvas = None
    was_caching = bool(getattr(manager, "_caching", False))
    try:
        with hold_canvas():
            yield
    finally:
        if manager is not None and not was_caching and getattr(manager, "_caching", False):
            manager._commands_cache = []
            manager._buffers_cache = []
            manager._caching = False
            manager._current_canvas = None


@dataclass(frozen=True)
class GridView:
    """What the grid should show: the engine state the widget reads, nothing more.

    ``picture`` is what a view (:mod:`~qwidget.widget.views`) makes of the state; without
    one the grid shows ``q`` in the Q view. ``numbers`` prints every triangle's value,
    ``policy`` draws the greedy arrows of ``picture.greedy``, ``dp_policy`` (``(n_states, 4)``
    probabilities) the DP policy's arrows, and ``slips`` (``(state, direction moved, next
    state)`` of the episode's slipped steps) marks the moves the ice made on the path;
    ``planned`` (``(k, 2)`` state and action) outlines the pairs Dyna planned from.
    """

    world: GridWorld
    q: np.ndarray
    agent: int | None
    trail: Sequence[int] = ()
    last_trail: Sequence[int] = ()
    hover: tuple[int, int] | None = None
    policy: bool = False
    picture: scene.Picture | None = None
    numbers: bool = False
    dp_policy: np.ndarray | None = None
    slips: Sequence[tuple[int, int, int]] = ()
    planned: np.ndarray | None = None

    @classmethod
    def of(
        cls,
        sim: Simulation,
        hover: tuple[int, int] | None = None,
        policy: bool = False,
        **shown,
    ) -> GridView:
        """What ``sim`` shows now: its world, Q, agent, trails, slips and the last step's
        planning (``shown``: the remaining fields)."""
        return cls(
            sim.world,
            sim.learner.q,
            sim.state,
            sim.trail,
            sim.last_trail,
            hover,
            policy,
            slips=episode_slips(sim),
            planned=beyond.planned_pairs(sim),
            **shown,
        )


def episode_slips(sim: Simulation) -> tuple[tuple[int, int, int], ...]:
    """``(state, direction moved, next state)`` of the current episode's slipped steps that
    the log still holds (its last ``sim.step_in_episode`` step records)."""
    slips, steps = [], sim.step_in_episode
    for record in reversed(sim.log):
        if steps <= 0:
            break
        if isinstance(record, StepRecord):
            steps -= 1
            if record.slipped:
                slips.append((record.state, record.moved, record.next_state))
    return tuple(slips)


@dataclass(frozen=True)
class Frame:
    """What one :meth:`GridPainter.paint` call sent (for tests and curiosity).

    ``cells`` is whether the bottom layers were redrawn; ``values`` how many cells of the
    value layer were redrawn; ``full_values`` whether that was the whole layer; ``view`` the
    view painted.
    """

    cells: bool
    values: int
    full_values: bool
    scale: float
    view: str = "q"


@dataclass
class _Shown:
    world: GridWorld | None = None
    look: Look | None = None
    options: tuple | None = None  # view, scale, policy, numbers, dp policy shown
    values: np.ndarray | None = None
    greedy: np.ndarray | None = None
    outlined: np.ndarray | None = None
    dp_policy: np.ndarray | None = None
    size: tuple[int, int] = field(default=(0, 0))

    @property
    def view(self) -> str | None:
        return None if self.options is None else self.options[0]

    @property
    def scale(self) -> float | None:
        return None if self.options is None else self.options[1]

    @property
    def policy(self) -> bool:
        return self.options is not None and self.options[2]


@dataclass(frozen=True)
class _MapLayer:
    """The bottom layer as sent: the grid lines' colour and the closed cells' squares."""

    grid_line: str
    x: np.ndarray
    y: np.ndarray
    size: int
    rgb: np.ndarray


def _rows_differ(new: np.ndarray, old: np.ndarray) -> np.ndarray:
    """Which rows of two tables differ (``nan`` equals ``nan``)."""
    differ = new != old
    if differ.any() and new.dtype.kind == "f":
        differ &= ~(np.isnan(new) & np.isnan(old))
    return differ.reshape(len(new), -1).any(axis=1)


class GridPainter:
    """Paints a :class:`GridView` on a four-layer ``MultiCanvas`` of fixed pixel size.

    Parameters
    ----------
    world : GridWorld
        Sets the first size of the canvas.
    cell_size : int, optional
        Pixels per cell; by default ``scene.default_cell_size(world, target)``, also after a
        change to a world of another size.
    target : int
        The grid's width in pixels when ``cell_size`` is not given.
    """

    def __init__(self, world: GridWorld, cell_size: int | None = None, target: int = 480) -> None:
        low, high = CELL_SIZES
        if cell_size is not None and not (
            isinstance(cell_size, (int, np.integer))
            and not isinstance(cell_size, bool)
            and low <= cell_size <= high
        ):
            raise ValueError(
                f"cell_size must be a whole number of pixels from {low} to {high} (or None for "
                f"the default), got {cell_size!r}"
            )
        self.cell_size, self.target, self.scale = cell_size, target, 1.0
        self.grid = self._layout(world)
        width, height = self.grid.width + 1, self.grid.height + 1
        self.canvas = MultiCanvas(len(LAYERS), width=width, height=height)
        self._fix_size()
        self.canvas.add_class("qw-canvas")
        self._shown = _Shown(size=(world.rows, world.cols))
        self._map: tuple | None = None  # see _map_of
        self._map_commands: tuple | None = None  # see _send_map
        self._heat_squares: tuple = (None, None)  # the value layer's last origins, as sent

    def _layout(self, world: GridWorld) -> scene.Layout:
        size = self.cell_size or scene.default_cell_size(world, self.target)
        return scene.layout(world, min(CELL_SIZES[1], round(size * self.scale)))

    def zoom(self, scale: float) -> None:
        """Draw the cells ``scale`` times their size (presentation mode); a change resizes
        the canvas, and the next paint redraws everything."""
        if scale != self.scale:
            self.scale = scale
            self._shown = _Shown(size=(0, 0))  # as after a world of another size: re-layout

    def _fix_size(self) -> None:
        # A fixed CSS size stops the browser from scaling the canvas, so a mouse pixel is a
        # canvas pixel and pixel_to_cell needs no correction. The extra pixel holds the last
        # grid line on the right and at the bottom.
        width, height = self.grid.width + 1, self.grid.height + 1
        self.canvas.width, self.canvas.height = width, height
        self.canvas.layout.width = f"{width}px"
        self.canvas.layout.height = f"{height}px"
        self.canvas.layout.min_width = f"{width}px"

    def set_target(self, target: int) -> bool:
        """Size the cells for a grid about ``target`` pixels wide from the next paint on
        (which then repaints everything); a ``cell_size`` given by the user is kept. True if
        the size changes."""
        if self.cell_size is not None or target == self.target:
            return False
        self.target = target
        self._shown = _Shown(size=(-1, -1))  # the next paint lays the grid out anew
        return True

    @property
    def layers(self) -> dict[str, Canvas]:
        """The layers by name, bottom first."""
        return {name: self.canvas[i] for i, name in enumerate(LAYERS)}

    def cell_at(self, px: float, py: float) -> tuple[int, int] | None:
        """The ``(x, y)`` of the cell under canvas pixel ``(px, py)``, or None."""
        return scene.pixel_to_cell(self.grid, px, py)

    def forget(self) -> None:
        """Assume the browser shows nothing (a reload): the next paint redraws every layer."""
        self._shown = _Shown(size=self._shown.size)

    def paint(self, view: GridView) -> Frame:
        """Bring the canvas up to ``view``, sending only what changed since the last paint."""
        world, shown = view.world, self._shown
        if (world.rows, world.cols) != shown.size:
            self.grid = self._layout(world)
            self._fix_size()  # resizing clears every layer in the browser
            shown = self._shown = _Shown(size=(world.rows, world.cols))
        grid = self.grid
        picture = view.picture or scene.q_picture(world, np.asarray(view.q, dtype=float))
        dp_policy = None if view.dp_policy is None else np.asarray(view.dp_policy, dtype=float)
        greedy = picture.greedy if view.policy else None
        if greedy is picture.values:
            greedy = None  # compared with the values already
        look = picture.look
        new_map = shown.world is not world or shown.look is not look
        options = (
            picture.view,
            picture.scale,
            view.policy,
            view.numbers,
            dp_policy is not None,
            look,
        )
        full = new_map or options != shown.options or shown.values is None
        changed = None
        if not full:
            differ = _rows_differ(picture.values, shown.values)
            for new, old in (
                (greedy, shown.greedy),
                (picture.outlined, shown.outlined),
                (dp_policy, shown.dp_policy),
            ):
                if new is not None and old is not None:
                    differ |= _rows_differ(new, old)
                elif (new is None) != (old is None):
                    differ[:] = True
            changed = np.flatnonzero(differ)
            full = 2 * len(changed) > world.n_states  # then one clear and one batch is cheaper

        cells, marks, tags = self._map_of(world, grid, look) if new_map else (None, (), ())
        values = scene.picture_layer(world, picture, grid, None if full else changed)
        top = scene.overlay(world, grid, view.agent, list(view.trail))
        ghost = np.zeros((0, 2), dtype=np.float32)
        if len(view.trail) <= 1 and len(view.last_trail) > 1:
            ghost = grid.centres[np.asarray(view.last_trail, dtype=np.intp)]
        arrows = dp = _NO_POLYGONS
        labels = None
        if len(values.states):
            if view.policy:
                arrows = scene.policy_arrows(world, grid, picture.greedy, values.states)
            if dp_policy is not None:
                dp = scene.dp_arrows(world, grid, dp_policy, values.states)
            if view.numbers:
                labels = scene.number_labels(picture, grid, values.states)
        slips = scene.slip_marks(grid, view.slips)
        planned = _NO_POLYGONS
        if view.planned is not None and len(view.planned):
            planned = beyond.planned_triangles(grid, view.planned)

        with frame(self.canvas):
            if cells is not None:
                self._send_map(cells, marks, tags)
            if full:
                self.canvas[1].clear()
            if len(values.states):
                self._draw_values(values, arrows, dp, labels, look)
            self._draw_overlay(top, ghost, view.hover, slips, planned, look)

        self._shown = _Shown(
            world,
            look,
            options,
            picture.values.copy(),
            None if greedy is None else greedy.copy(),
            None if picture.outlined is None else picture.outlined.copy(),
            None if dp_policy is None else dp_policy.copy(),
            shown.size,
        )
        return Frame(
            cells=cells is not None,
            values=len(values.states),
            full_values=full,
            scale=picture.scale,
            view=picture.view,
        )

    def _map_of(
        self, world: GridWorld, grid: scene.Layout, look: Look
    ) -> tuple[_MapLayer, tuple[glyphs.Batch, ...], tuple[scene.RewardTag, ...]]:
        """The map's shapes (the closed cells' squares, the glyphs, the reward tags), made
        once per world, layout and look: a reload, a new view or a zoom back repaints the
        same map (worlds are immutable, so the same object is the same map)."""
        cached = self._map
        if (
            cached is None
            or cached[0] is not world
            or cached[1] is not grid
            or cached[2] is not look
        ):
            cells = scene.cell_layer(world, grid, look)
            closed = ~world.open_states
            x, y, size = self._squares(cells.origins[closed])
            squares = _MapLayer(_css(look.colours.grid_line), x, y, size, cells.rgb[closed])
            marks = glyphs.cell_glyphs(world, grid.origins, grid.cell_size, look)
            cached = self._map = (world, grid, look, squares, marks, scene.reward_tags(world, grid))
        return cached[3:]

    def _send_map(
        self,
        cells: _MapLayer,
        marks: Sequence[glyphs.Batch],
        tags: Sequence[scene.RewardTag],
    ) -> None:
        """Draw the map (bottom layer, glyphs, reward tags); the first time, record the
        commands ipycanvas queued for it, and for the same map again (a reload, a new view,
        the theme back) queue that recording instead of building the same commands anew.

        Inside a ``hold_canvas`` block ipycanvas appends each command to its manager's
        cache and each array to its buffer list; a command refers to its arrays by count,
        in order, so a recorded slice of both can be queued again as it is. It starts with
        its own switch to the bottom layer (the current canvas is forgotten first); after
        it, the manager is told which layer the slice left current, as it would be.
        """
        manager = self.canvas[0]._canvas_manager
        holding = getattr(manager, "_caching", False) and hasattr(manager, "_commands_cache")
        recorded = self._map_commands
        if holding and recorded is not None and recorded[0] is self._map:
            _, commands, buffers, current = recorded
            manager._commands_cache.extend(commands)
            manager._buffers_cache.extend(buffers)
            manager._current_canvas = current
            return
        if holding:
            manager._current_canvas = None
            first_command, first_buffer = len(manager._commands_cache), len(manager._buffers_cache)
        self._draw_cells(cells, marks)
        self._draw_reward_tags(tags)
        if holding:
            self._map_commands = (
                self._map,
                manager._commands_cache[first_command:],
                manager._buffers_cache[first_buffer:],
                manager._current_canvas,
            )

    # -- layers ---------------------------------------------------------------------------

    def _squares(self, origins: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
        # Each square leaves its top and left pixel row to the grid line beneath. Corners
        # are whole pixels: sent as int16 they cost half the bytes of float32.
        corners = origins + 1
        if self.grid.width < 32_000 and self.grid.height < 32_000:
            corners = corners.astype(np.int16)
        return corners[:, 0], corners[:, 1], self.grid.cell_size - 1

    def _draw_cells(self, cells: _MapLayer, marks: Sequence[glyphs.Batch]) -> None:
        bottom, labels = self.canvas[0], self.canvas[2]
        grid = self.grid
        bottom.clear()
        _style(bottom, "fill_style", cells.grid_line)
        bottom.fill_rect(0, 0, grid.width + 1, grid.height + 1)
        # Only walls, pits and goals: the value layer's opaque squares cover every open cell.
        bottom.fill_styled_rects(cells.x, cells.y, cells.size, cells.size, cells.rgb)
        # The glyphs are shapes, one call per kind of shape and colour (at most eight
        # however many walls and pits), never text: the browser may have no emoji font.
        labels.clear()
        _draw_batches(labels, marks)

    def _draw_reward_tags(self, tags: Sequence[scene.RewardTag]) -> None:
        """The cells' own rewards on the marks layer: one batched call for the tags, then
        one ``fill_text`` each (only when the map changes, like the glyphs)."""
        if not tags:
            return
        layer = self.canvas[2]
        _style(layer, "fill_style", _css(scene.REWARD_TAG_RGB, 0.88))
        xs, ys, ws, hs = (
            np.array([getattr(t, k) for t in tags]) for k in ("x", "y", "width", "height")
        )
        layer.fill_rects(xs, ys, ws, hs)
        _style(layer, "font", f"bold {max(8, round(tags[0].height * 0.78))}px {TEXT_FONT}")
        _style(layer, "text_align", "center")
        _style(layer, "text_baseline", "middle")
        for tag in tags:
            _style(layer, "fill_style", _css(tag.rgb))
            layer.fill_text(tag.text, tag.x + tag.width / 2, tag.y + tag.height / 2 + 0.5)

    def _draw_values(
        self,
        values: scene.ValueLayer,
        arrows: np.ndarray,
        dp: np.ndarray,
        labels: tuple[list[str], np.ndarray] | None,
        look: Look = DEFAULT,
    ) -> None:
        layer, size = self.canvas[1], self.grid.cell_size
        colours = look.colours
        if self._heat_squares[0] is not values.origins:  # every full frame has the same
            self._heat_squares = (values.origins, self._squares(values.origins))
        x, y, side = self._heat_squares[1]
        # Opaque squares cover whatever this layer showed in those cells: no clear needed.
        layer.fill_styled_rects(x, y, side, side, values.heat_rgb)
        if len(values.undefined):  # no value here: hatched, under grey triangles
            _style(layer, "stroke_style", _css(colours.undefined_hatch))
            _style(layer, "line_width", max(1.0, size / 30))
            layer.stroke_line_segments(_hatching(values.undefined, size))
        layer.fill_styled_polygons(values.triangles, values.triangle_rgb)
        if len(values.minus) and labels is None:  # printed numbers carry their own sign
            self._draw_minus(layer, values, look)
        if len(arrows):
            _style(layer, "fill_style", _css(colours.policy, 0.92))
            layer.fill_polygons(arrows)
        if len(dp):
            _style(layer, "fill_style", _css(colours.dp_policy, 0.95))
            layer.fill_polygons(dp)
        if len(values.outlined):
            # Inside the cell, so the cell's own square covers it at the next repaint.
            width = max(2.0, round(size / 22))
            _style(layer, "stroke_style", _css(colours.outline))
            _style(layer, "line_width", width)
            inset = 1 + width / 2
            corners = values.outlined + inset
            layer.stroke_rects(corners[:, 0], corners[:, 1], size - 2 * inset + 1)
        if labels is not None:
            self._draw_numbers(layer, *labels, look=look)

    def _draw_minus(self, layer: Canvas, values: scene.ValueLayer, look: Look) -> None:
        """The minus bars of the negative triangles: one ``fill_rects`` for the light bars
        and one for the dark ones, whole pixels sent as int16 (4 bytes a bar)."""
        width, height = values.minus_size
        corners = values.minus.astype(np.int16)
        xs, ys, light = corners[:, 0], corners[:, 1], values.minus_light
        for chosen, rgb in ((light, look.colours.light_mark), (~light, look.colours.dark_mark)):
            if chosen.any():
                _style(layer, "fill_style", _css(rgb))
                layer.fill_rects(xs[chosen], ys[chosen], width, height)

    def _draw_numbers(
        self, layer: Canvas, texts: list[str], places: np.ndarray, look: Look = DEFAULT
    ) -> None:
        """One ``fill_text`` per number (ipycanvas has no batched text), each a few bytes:
        whole-pixel places, one font, one colour, a dark halo (the shadow) set once for all
        of them, so white digits read on cyan, magenta, yellow and dark cells alike."""
        grid = self.grid
        _style(layer, "font", f"bold {grid.number_px}px {TEXT_FONT}")
        _style(layer, "text_align", "center")
        _style(layer, "text_baseline", "middle")
        _style(layer, "fill_style", _css(look.colours.number))
        _style(layer, "shadow_color", _css(look.colours.number_halo, 0.95))
        _style(layer, "shadow_blur", max(2.0, grid.number_px / 5))
        widths = [round(grid.number_width(action)) for action in range(4)]
        places = np.rint(places).astype(int).tolist()
        for i, (text, (px, py)) in enumerate(zip(texts, places, strict=True)):
            layer.fill_text(text, px, py, widths[i % 4])
        _style(layer, "shadow_color", "rgba(0, 0, 0, 0)")
        _style(layer, "shadow_blur", 0)

    def _draw_overlay(
        self,
        top: scene.Overlay,
        ghost: np.ndarray,
        hover: tuple[int, int] | None,
        slips: np.ndarray = _NO_POLYGONS[:, :2],
        planned: np.ndarray = _NO_POLYGONS,
        look: Look = DEFAULT,
    ) -> None:
        layer, size = self.canvas[3], self.grid.cell_size
        colours = look.colours
        layer.clear()
        if len(planned):  # Dyna's planning of the last step: an outline on each pair planned
            _style(layer, "stroke_style", _css(beyond.PLANNED_RGB, 0.95))
            _style(layer, "line_width", max(2.0, size / 26))
            _style(layer, "line_join", "round")
            layer.stroke_polygons(planned)
        _style(layer, "line_cap", "round")
        _style(layer, "line_join", "round")
        if len(ghost) > 1:  # the episode that just ended, faint, until the next step
            _style(layer, "stroke_style", _css(colours.trail, 0.35))
            _style(layer, "line_width", max(2.0, size / 18))
            layer.stroke_lines(ghost)
        if len(top.trail) > 1:
            _style(layer, "stroke_style", _css(colours.trail, 0.85))
            _style(layer, "line_width", max(2.0, size / 14))
            layer.stroke_lines(top.trail)
        if len(slips):  # where the ice moved the agent (or bumped it into a wall)
            _style(layer, "stroke_style", _css(colours.slip, 0.95))
            _style(layer, "line_width", max(3.0, size / 9))
            layer.stroke_line_segments(slips)
        if hover is not None:
            hx, hy = self.grid.origins[hover[1] * self.grid.cols + hover[0]]
            _style(layer, "stroke_style", _css(colours.hover, 0.9))
            _style(layer, "line_width", 2)
            layer.stroke_rect(float(hx) + 2, float(hy) + 2, size - 3, size - 3)
        if top.agent is not None:
            _draw_batches(layer, glyphs.agent_glyph(top.agent, size, look))


def _draw_batches(layer: Canvas, batches: Sequence[glyphs.Batch]) -> None:
    """One ipycanvas call per :class:`~qwidget.widget.glyphs.Batch`; a batch of one or two
    shapes (the agent's, a single goal's) as plain calls, which send a few bytes of JSON
    instead of array buffers and their descriptions. A style is set only when it differs
    from the one set just before in this frame (setting one costs more than drawing)."""
    style: dict[str, object] = {}

    def use(name: str, value: object) -> None:
        if style.get(name) != value:
            _style(layer, name, value)
            style[name] = value

    for batch in batches:
        shapes, rgb = batch.shapes, _css(batch.rgb)
        if batch.kind in ("outlines", "segments"):
            use("stroke_style", rgb)
            use("line_width", batch.width)
            if batch.kind == "outlines":
                layer.stroke_polygons(shapes)
            elif len(shapes) <= 2:
                for (x1, y1), (x2, y2) in shapes.tolist():
                    layer.stroke_line(x1, y1, x2, y2)
            else:
                layer.stroke_line_segments(shapes)
            continue
        use("fill_style", rgb)
        if len(shapes) <= 2:
            for shape in shapes.tolist():
                if batch.kind == "polygons":
                    layer.fill_polygon(shape)
                elif batch.kind == "circles":
                    layer.fill_circle(*shape)
                else:
                    layer.fill_rect(*shape)
        elif batch.kind == "polygons":
            layer.fill_polygons(shapes)
        elif batch.kind == "circles":
            layer.fill_circles(shapes[:, 0], shapes[:, 1], shapes[:, 2])
        else:
            layer.fill_rects(shapes[:, 0], shapes[:, 1], shapes[:, 2], shapes[:, 3])


def _hatching(origins: np.ndarray, size: int) -> np.ndarray:
    """``(3m, 2, 2)`` diagonal strokes across each cell at ``origins``."""
    lines = (((0.0, 0.5), (0.5, 0.0)), ((0.0, 1.0), (1.0, 0.0)), ((0.5, 1.0), (1.0, 0.5)))
    unit = np.array(lines, dtype=np.float32) * (size - 2)  # (3, 2, 2) within the cell
    corners = origins[:, None, None, :] + 1 + unit[None]
    return corners.reshape(-1, 2, 2).astype(np.float32)


class CurvePainter:
    """The learning curve: each episode's reward (dim) and its moving average (bright)."""

    def __init__(self, width: int = 440, height: int = 150, window: int = CURVE_WINDOW) -> None:
        self.window = window
        self.canvas = Canvas(width=width, height=height)
        self.canvas.layout.width = f"{width}px"
        self.canvas.layout.height = f"{height}px"
        self.canvas.add_class("qw-curve")
        self.box = (44.0, 12.0, width - 54.0, height - 34.0)

    def paint(self, rewards: np.ndarray, look: Look = DEFAULT, marks: Sequence[float] = ()) -> None:
        """Redraw the whole curve for ``rewards``, one per finished episode, in ``look``, with a
        dashed vertical line at each of ``marks`` (positions among the episodes: a map change)."""
        curve = curve_geometry(rewards, self.box, self.window, marks)
        c, (left, top, width, height) = self.canvas, self.box
        colours, positive = look.colours, look.signs.triangle_positive
        with frame(c):
            c.clear()
            c.fill_style = _css(colours.curve_background)
            c.fill_rect(0, 0, c.width, c.height)
            c.stroke_style = _css(colours.curve_frame)
            c.line_width = 1
            c.stroke_rect(left - 0.5, top - 0.5, width + 1, height + 1)
            c.font = f"11px {TEXT_FONT}"
            c.fill_style = _css(colours.curve_text)
            if curve.episodes == 0:
                c.text_align = "center"
                c.text_baseline = "middle"
                c.fill_text(
                    "The curve starts after the first episode.", left + width / 2, top + height / 2
                )
                return
            if curve.zero is not None:
                c.stroke_style = _css(colours.curve_zero)
                c.stroke_line(left, curve.zero, left + width, curve.zero)
            if len(curve.marks):
                self._draw_marks(curve.marks)
            c.line_join = "round"
            c.stroke_style = _css(positive, 0.35)
            c.line_width = 1
            if len(curve.raw) > 1:
                c.stroke_lines(curve.raw)
            c.stroke_style = _css(colours.curve_mean)
            c.line_width = 2
            if len(curve.mean) > 1:
                c.stroke_lines(curve.mean)
            else:
                c.fill_style = _css(colours.curve_mean)
                c.fill_circle(float(curve.mean[0, 0]), float(curve.mean[0, 1]), 2.5)
                c.fill_style = _css(colours.curve_text)
            c.text_align = "right"
            c.text_baseline = "middle"
            c.fill_text(f"{curve.high:.4g}", left - 5, top)
            c.fill_text(f"{curve.low:.4g}", left - 5, top + height)
            if curve.zero is not None and top + 10 < curve.zero < top + height - 10:
                c.fill_text("0", left - 5, curve.zero)
            c.text_baseline = "top"
            c.text_align = "left"
            c.fill_text("episode 1", left, top + height + 6)
            c.text_align = "right"
            c.fill_text(f"episode {curve.episodes}", left + width, top + height + 6)

    def _draw_marks(self, xs: np.ndarray) -> None:
        """Dashed vertical lines where the map changed, labelled at the top."""
        c, (left, top, width, height) = self.canvas, self.box
        c.stroke_style = _css(MARK_RGB)
        c.line_width = 1.5
        c.set_line_dash([4, 3])
        for x in xs.tolist():
            c.stroke_line(x, top, x, top + height)
        c.set_line_dash([])
        c.fill_style = _css(MARK_RGB)
        last = float(xs[-1])
        right = last > left + 0.7 * width  # keep the label inside the plot
        c.text_align = "right" if right else "left"
        c.text_baseline = "top"
        c.fill_text("map changed", last - 3 if right else last + 3, top + 2)
        c.fill_style = "#9aa3b8"
