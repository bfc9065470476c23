"""The picture as data: engine state in, arrays of shapes and colours out.

Nothing here draws. :mod:`qwidget.widget.canvas` sends these arrays to the browser with a few
batched ipycanvas calls, and :mod:`qwidget.widget.svg` writes the very same shapes as a static
SVG for the lessons, so the live widget and the printed handout always agree.

The picture has three layers, painted bottom to top:

``cells``
    One square per cell in the colour of its kind (start, empty, wall, pit, goal) with its
    glyph. Changes only when the map is edited.
``values``
    For every open cell, the heatmap background (green for a positive best Q, red for a
    negative one) and four triangles, one per action, pointing up, down, left and right:
    cyan for a positive Q, magenta for a negative one, brighter for a larger magnitude, dim
    cyan for exactly zero. Changes at every update, and can be built for a few cells only.
``overlay``
    The greedy policy's arrows (on demand), the agent's path this episode and the agent.

What the value layer shows depends on the *view* (``w.view``): :mod:`~qwidget.widget.views`
turns engine state into a :class:`Picture` (the four numbers of every cell, how to colour
them, which cells to outline or mark undefined), and :func:`picture_layer` turns a picture
into shapes. The Q view is the picture described here; the colour tables and functions of
every view are in this module, so a palette switch reaches all of them.

Colour scale
    Q values span from -0.1 (the first update) to about +100 (next to the goal), so a linear
    scale would hide every small value. Brightness follows ``log(1 + |Q| / Q0)`` divided by
    ``log(1 + scale / Q0)`` with ``Q0 = 0.1``, from a floor of 30 % for any non-zero value to
    100 % at ``|Q| = scale``. ``scale`` is the larger of the world's biggest reward (its cells'
    own rewards included) and the biggest ``|Q|``, rounded up to 1, 2 or 5 times a power of
    ten, so it changes rarely.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from ..engine.world import MOVES, Action, Cell, GridWorld
from .colours import DEFAULT, Look

__all__ = [
    "CELL_RGB",
    "CELL_GLYPHS",
    "AGENT_GLYPH",
    "Layout",
    "CellLayer",
    "ValueLayer",
    "Overlay",
    "layout",
    "cell_layer",
    "value_layer",
    "overlay",
    "colour_scale",
    "brightness",
    "triangle_rgb",
    "heat_rgb",
    "policy_arrows",
    "Mark",
    "marks",
    "Picture",
    "Legend",
    "picture_layer",
    "q_picture",
    "best_heat",
    "error_rgb",
    "visits_rgb",
    "sequential_rgb",
    "nice_ceiling",
    "short_number",
    "number_labels",
    "dp_arrows",
    "slip_marks",
    "pixel_to_cell",
    "default_cell_size",
    "cell_rgb",
    "minus_marks",
    "minus_size",
    "signed_colours",
]

# The colours live in qwidget.widget.colours; the names below are the default look's, kept
# for the SVG renderer and for code written against the first release.
_DARK = DEFAULT.colours
#: Base colour of each kind of cell (RGB, 0-255) in the default look.
CELL_RGB = dict(_DARK.cells)
#: The glyph drawn on each kind of cell (empty cells have none).
CELL_GLYPHS = {Cell.START: "🚀", Cell.WALL: "🧱", Cell.PIT: "💀", Cell.GOAL: "🏆"}
AGENT_GLYPH = "🤖"

CYAN = np.array(DEFAULT.signs.triangle_positive, dtype=float)
MAGENTA = np.array(DEFAULT.signs.triangle_negative, dtype=float)
GREEN = np.array(DEFAULT.signs.heat_positive, dtype=float)
RED = np.array(DEFAULT.signs.heat_negative, dtype=float)
TRIANGLE_BASE = np.array(_DARK.triangle_base, dtype=float)
GRID_LINE_RGB = _DARK.grid_line
TRAIL_RGB = _DARK.trail
POLICY_RGB = _DARK.policy
#: The arrows of the dynamic-programming policy (``w.dp_policy``), beside the greedy ones.
DP_POLICY_RGB = _DARK.dp_policy
#: The moves the ice made: a slipped step's segment of the path.
SLIP_RGB = _DARK.slip
#: Cells and arrows whose value does not exist (Q* with γ = 1 somewhere): flat grey, hatched.
UNDEFINED_RGB = _DARK.undefined
UNDEFINED_TRIANGLE_RGB = _DARK.undefined_triangle
UNDEFINED_HATCH_RGB = _DARK.undefined_hatch
#: The outline of a cell whose greedy action is not optimal (the error view).
OUTLINE_RGB = _DARK.outline
#: The numbers printed on the triangles, and the halo that keeps them readable on any colour.
NUMBER_RGB = _DARK.number
NUMBER_HALO_RGB = _DARK.number_halo
#: A cell's own reward (``world.cell_rewards``): its number, in these colours by sign, on a
#: dark tag in the cell's bottom-right corner.
REWARD_TAG_RGB = (14, 16, 22)
REWARD_TEXT_RGB = {1: (120, 235, 140), -1: (255, 128, 140), 0: (230, 230, 235)}
#: Sequential scales, dark (nothing) to bright (much): |Q - Q*| and the visit counts.
ERROR_STOPS = _DARK.error_stops
VISITS_STOPS = _DARK.visits_stops

Q0 = 0.1  # below this magnitude the log scale is nearly linear
FLOOR = 0.30  # brightness of the smallest non-zero value
ZERO_BRIGHTNESS = 0.18  # "all-zero Q shows as dim cyan"
ERROR_Q0 = 1.0  # the error scale's knee: errors below 1 are dim, 10 half way, 100 bright

#: A negative triangle's minus bar: its width and height as fractions of the cell size.
MINUS_WIDTH, MINUS_HEIGHT = 0.15, 1 / 26
#: Triangles darker than this relative luminance get a light minus bar, the others a dark one.
MINUS_LIGHT_BELOW = 0.2

# The kinds that carry a glyph, and (cell_rgb) each look's cell colours as an array indexed
# by cell kind: painting looks cells up in these instead of looping over every cell in Python
# (that loop cost more than sending the frame).
_GLYPH_KINDS = np.array(sorted(int(kind) for kind in CELL_GLYPHS))


@functools.cache
def cell_rgb(look: Look = DEFAULT) -> np.ndarray:
    """``(len(Cell), 3)`` uint8: the colour of each kind of cell in ``look``."""
    rgb = np.array([look.colours.cells[Cell(k)] for k in range(len(Cell))], dtype=np.uint8)
    rgb.flags.writeable = False
    return rgb


_PALETTE = cell_rgb(DEFAULT)


def colour_scale(world: GridWorld, q: np.ndarray) -> float:
    """The magnitude shown at full brightness: 1, 2 or 5 × 10^k, at least the largest reward.

    The rewards are those of ``world.rewards`` and the cells' own (``world.cell_rewards``).
    """
    rewards = world.rewards
    peak = max(
        abs(rewards.step),
        abs(rewards.wall),
        abs(rewards.pit),
        abs(rewards.goal),
        *(abs(own) for own in world.cell_rewards.values()),
    )
    return nice_ceiling(max(peak, float(np.max(np.abs(q))) if q.size else 0.0))


def nice_ceiling(value: float) -> float:
    """The smallest of 1, 2 or 5 × 10^k that is at least ``value`` (a scale that moves in a
    few large steps, so the picture is rarely repainted whole)."""
    peak = max(float(value), 1e-9)
    power = 10.0 ** math.floor(math.log10(peak))
    for mantissa in (1.0, 2.0, 5.0, 10.0):
        if peak <= mantissa * power * (1 + 1e-12):
            return mantissa * power
    return 10.0 * power  # pragma: no cover - the loop always returns


def brightness(values: np.ndarray, scale: float) -> np.ndarray:
    """Brightness in [0, 1] of each value's magnitude on the log scale (0 for exactly zero)."""
    magnitude = np.abs(np.asarray(values, dtype=float))
    level = np.log1p(magnitude / Q0, out=np.empty_like(magnitude))
    level /= math.log1p(scale / Q0)
    # The level is never below 0 (a magnitude is not), so clipping is a minimum with 1
    # (and np.minimum keeps a nan as np.clip does): the same numbers, a few µs less.
    shown = np.minimum(level, 1.0, out=level)
    shown *= 1.0 - FLOOR
    shown += FLOOR
    shown[~(magnitude > 0.0)] = 0.0
    return shown


def _mix(base: np.ndarray, colour: np.ndarray, amount: np.ndarray) -> np.ndarray:
    """``rint(base · (1 - amount) + colour · amount)`` as uint8."""
    amount = np.asarray(amount, dtype=float)[..., None]
    return np.rint(base * (1.0 - amount) + colour * amount).astype(np.uint8)


def _mix_signed(
    base: np.ndarray, hues: np.ndarray, negative: np.ndarray, amount: np.ndarray
) -> np.ndarray:
    """:func:`_mix` of ``base`` (``(3,)``, or one RGB per amount) towards ``hues[0]`` where
    ``negative`` is false and ``hues[1]`` where it is true, by ``amount``: the same numbers,
    computed channel by channel. Broadcasting over a last axis of three is numpy's slowest
    case (a loop of three per element); three passes over flat arrays are several times
    faster, and no ``(..., 3)`` array of hues is built."""
    inverse = 1.0 - amount
    mixed = np.empty(amount.shape + (3,))
    for channel in range(3):
        hue = np.where(negative, hues[1, channel], hues[0, channel])
        hue *= amount
        part = mixed[..., channel]
        np.multiply(base[..., channel], inverse, out=part)
        part += hue
    return np.rint(mixed, out=mixed).astype(np.uint8)


@functools.cache
def _sign_hues(look: Look, kind: str) -> np.ndarray:
    """``(2, 3)`` float: ``look``'s positive then negative hue of the triangles or the heat."""
    signs = look.signs
    pair = (
        (signs.triangle_positive, signs.triangle_negative)
        if kind == "triangle"
        else (signs.heat_positive, signs.heat_negative)
    )
    hues = np.array(pair, dtype=float)
    hues.flags.writeable = False
    return hues


def triangle_rgb(values: np.ndarray, scale: float, look: Look = DEFAULT) -> np.ndarray:
    """The triangle colour of each Q value: cyan above zero, magenta below, dim cyan at zero
    (in the default look; ``look.signs`` has the hues of the others).

    Returns a ``uint8`` array with one more axis (RGB) than ``values``; the legend uses it
    too, so its swatches are the colours on the grid.
    """
    values = np.asarray(values, dtype=float)
    finite = np.isfinite(values)
    colours = look.colours
    if not finite.all():  # an infinite or missing value (Q* with γ = 1) is drawn undefined
        rgb = triangle_rgb(np.where(finite, values, 0.0), scale, look)
        return np.where(finite[..., None], rgb, np.array(colours.undefined_triangle, np.uint8))
    shine = brightness(values, scale)
    shine[values == 0.0] = ZERO_BRIGHTNESS
    base = np.array(colours.triangle_base, dtype=float)
    return _mix_signed(base, _sign_hues(look, "triangle"), values < 0, shine)


def heat_rgb(
    base_rgb: np.ndarray, best: np.ndarray, scale: float, look: Look = DEFAULT
) -> np.ndarray:
    """The heatmap colour: ``base_rgb`` tinted green for a positive best Q, red for a negative
    (in the default look; ``look.signs`` has the tints of the others)."""
    best = np.asarray(best, dtype=float)
    finite = np.isfinite(best)
    if not finite.all():
        rgb = heat_rgb(base_rgb, np.where(finite, best, 0.0), scale, look)
        return np.where(finite[..., None], rgb, np.array(look.colours.undefined, np.uint8))
    amount = brightness(best, scale)
    amount *= 0.65
    base = np.asarray(base_rgb, dtype=float)
    return _mix_signed(base, _sign_hues(look, "heat"), best < 0, amount)


def best_heat(
    base_rgb: np.ndarray, rows: np.ndarray, scale: float, look: Look = DEFAULT
) -> np.ndarray:
    """The heatmap of value rows ``(k, 4)``: :func:`heat_rgb` of each row's best value."""
    rows = np.asarray(rows, dtype=float)
    return heat_rgb(base_rgb, rows.max(axis=1) if len(rows) else np.zeros(0), scale, look)


def sequential_rgb(level: np.ndarray, stops) -> np.ndarray:
    """Colours of ``level`` in [0, 1] on a sequential scale of ``(position, rgb)`` stops."""
    level = np.clip(np.asarray(level, dtype=float), 0.0, 1.0)
    positions = np.array([position for position, _ in stops])
    colours = np.array([rgb for _, rgb in stops], dtype=float)
    channels = [np.interp(level, positions, colours[:, i]) for i in range(3)]
    return np.rint(np.stack(channels, axis=-1)).astype(np.uint8)


def error_rgb(errors: np.ndarray, scale: float, look: Look = DEFAULT) -> np.ndarray:
    """The colour of each error ``Q - Q*`` by its size: dark for none, yellow at ``scale``.

    The scale is logarithmic (``log(1 + |e|)``), with no floor: an error that has all but
    vanished is all but dark, while 10 and 90 still look different. Undefined errors are
    grey.
    """
    errors = np.asarray(errors, dtype=float)
    finite = np.isfinite(errors)
    magnitude = np.abs(np.where(finite, errors, 0.0))
    level = np.log1p(magnitude / ERROR_Q0) / math.log1p(scale / ERROR_Q0)
    rgb = sequential_rgb(level, look.colours.error_stops)
    if finite.all():
        return rgb
    undefined = np.array(look.colours.undefined_triangle, np.uint8)
    return np.where(finite[..., None], rgb, undefined)


def visits_rgb(counts: np.ndarray, scale: float, look: Look = DEFAULT) -> np.ndarray:
    """The colour of each visit count on a log scale: dark for 0, brightest at ``scale``
    (on the light card: light for 0, darkest at ``scale``)."""
    counts = np.asarray(counts, dtype=float)
    level = np.log1p(counts) / math.log1p(max(scale, 1.0))
    return sequential_rgb(level, look.colours.visits_stops)


@dataclass(frozen=True)
class Layout:
    """Where everything goes: pixel geometry of a ``rows × cols`` grid, computed once.

    Attributes
    ----------
    rows, cols, cell_size, width, height : int
    origins : numpy.ndarray
        ``(n_states, 2)`` top-left corner of each cell, float32.
    centres : numpy.ndarray
        ``(n_states, 2)`` centre of each cell, float32.
    triangles : numpy.ndarray
        ``(n_states, 4, 3, 2)`` the three corners of each action's triangle, float32.
    labels : numpy.ndarray
        ``(n_states, 4, 2)`` where each action's number is printed (its centre).
    number_px : int
        The numbers' font size in pixels.
    """

    rows: int
    cols: int
    cell_size: int
    width: int
    height: int
    origins: np.ndarray
    centres: np.ndarray
    triangles: np.ndarray
    labels: np.ndarray
    number_px: int

    @functools.cached_property
    def minus_corners(self) -> np.ndarray:
        """``(n_states · 4, 2)`` float32: the top-left corner of every state and action's
        minus bar (:func:`minus_marks`), whole pixels, computed once per layout."""
        towards = _MOVES_F32[np.tile(np.arange(4), len(self.centres))]
        middles = np.repeat(self.centres, 4, axis=0) + towards * (_MIDDLE * self.cell_size)
        width, height = minus_size(self)
        corners = np.rint(middles - np.array([width / 2, height / 2], np.float32))
        corners = corners.astype(np.float32)
        corners.flags.writeable = False
        return corners

    def number_width(self, action: int) -> float:
        """The widest a number may be drawn in ``action``'s place (the browser squeezes it)."""
        return (0.42 if MOVES[action][0] else 0.58) * self.cell_size


def layout(world: GridWorld, cell_size: int) -> Layout:
    """The geometry of ``world`` drawn with square cells of ``cell_size`` pixels."""
    size = int(cell_size)
    states = np.arange(world.n_states)
    origins = np.stack([states % world.cols, states // world.cols], axis=1) * size
    origins = origins.astype(np.float32)
    centres = origins + size / 2
    # Each triangle points away from the centre: its tip near the cell's edge, its base a
    # little off the centre, so the heatmap background shows between the four.
    tip, base, half_width = 0.44 * size, 0.12 * size, 0.20 * size
    triangles = np.empty((world.n_states, 4, 3, 2), dtype=np.float32)
    labels = np.empty((world.n_states, 4, 2), dtype=np.float32)
    for action in Action:
        dx, dy = MOVES[action]
        direction = np.array([dx, dy], dtype=np.float32)
        across = np.array([-dy, dx], dtype=np.float32)
        triangles[:, action, 0] = centres + direction * tip
        triangles[:, action, 1] = centres + direction * base + across * half_width
        triangles[:, action, 2] = centres + direction * base - across * half_width
        # The numbers sit over the triangles' middles; left and right ones a little inward,
        # so that a number of four characters keeps clear of the next cell's.
        labels[:, action] = centres + direction * (0.29 if dy else 0.235) * size
    return Layout(
        rows=world.rows,
        cols=world.cols,
        cell_size=size,
        width=world.cols * size,
        height=world.rows * size,
        origins=origins,
        centres=centres.astype(np.float32),
        triangles=triangles,
        labels=labels,
        # Four characters across 0.4 of a cell: 16 px at the Simple grid's default 88 px.
        number_px=max(8, round(0.18 * size)),
    )


def pixel_to_cell(grid: Layout, px: float, py: float) -> tuple[int, int] | None:
    """The ``(x, y)`` of the cell under pixel ``(px, py)``, or None outside the grid."""
    if not (0 <= px < grid.width and 0 <= py < grid.height):
        return None
    return int(px // grid.cell_size), int(py // grid.cell_size)


@dataclass(frozen=True)
class CellLayer:
    """The bottom layer: squares in the colour of each cell's kind, and their glyphs."""

    origins: np.ndarray  # (n, 2) float32
    size: int
    rgb: np.ndarray  # (n, 3) uint8
    glyphs: tuple[tuple[float, float, str], ...]  # (centre x, centre y, glyph)


def cell_layer(world: GridWorld, grid: Layout, look: Look = DEFAULT) -> CellLayer:
    """Every cell's square (in ``look``'s colours) and glyph."""
    kinds = world.cells.ravel()
    glyphs = tuple(
        (float(grid.centres[s, 0]), float(grid.centres[s, 1]), CELL_GLYPHS[Cell(int(kinds[s]))])
        for s in np.flatnonzero(np.isin(kinds, _GLYPH_KINDS))
    )
    rgb = cell_rgb(look)[kinds]
    return CellLayer(origins=grid.origins, size=grid.cell_size, rgb=rgb, glyphs=glyphs)


@dataclass(frozen=True)
class Legend:
    """What a view's colours mean: sample values, their colours and a sentence.

    ``text`` is HTML made by the view itself (from numbers and fixed words, never from
    user input); :func:`qwidget.widget.panels.legend_html` puts it under the swatches.
    """

    samples: tuple[float, ...]
    colours: np.ndarray  # (k, 3) uint8
    text: str


@dataclass(frozen=True)
class Picture:
    """What the value layer shows in one view: four numbers per cell and how to draw them.

    The views of :mod:`~qwidget.widget.views` make pictures from engine state; the painter
    draws them with :func:`picture_layer` and compares ``values`` (and ``greedy``, ``outlined``)
    with what it drew last to send only the cells that changed. A change of ``view`` or
    ``scale`` repaints the whole layer.

    Attributes
    ----------
    view : str
        The view's name (``"q"``, ``"q*"``, ``"error"``, ``"visits"``, ...).
    values : numpy.ndarray
        ``(n_states, 4)`` the numbers the triangles show (printed with ``show_numbers``, read
        on hover); ``±inf`` or ``nan`` where a value does not exist.
    scale : float
        The magnitude at full brightness.
    colour : callable
        ``colour(values, scale)``: ``(..., 4)`` values to ``(..., 4, 3)`` uint8 triangle colours.
    heat : callable or None
        ``heat(base_rgb, rows, scale)``: the background of cells with these value rows; None
        leaves each cell in the colour of its kind.
    greedy : numpy.ndarray
        ``(n_states, 4)`` the table whose best actions the policy arrows show.
    quantity : str
        What the numbers are, as the hover line and the legend name them (``"Q"``, ``"Q*"``).
    outlined, undefined : numpy.ndarray or None
        ``(n_states,)`` booleans: cells to outline, and cells to draw as having no value.
    optimal : numpy.ndarray or None
        ``(n_states, 4)`` booleans: Q*'s optimal actions, where the view knows them.
    counts : bool
        The values are counts (printed without decimals).
    note : str
        The line under the grid (plain text); empty for none.
    legend : Legend or None
        The colour legend; None for the Q view's own.
    signed : bool
        ``colour`` shows the sign of the values: negative triangles get a minus bar too.
    look : Look
        The palette and theme the colours are in; the cells and the legend follow it.
    """

    view: str
    values: np.ndarray
    scale: float
    colour: Callable[[np.ndarray, float], np.ndarray]
    heat: Callable[[np.ndarray, np.ndarray, float], np.ndarray] | None
    greedy: np.ndarray
    quantity: str
    outlined: np.ndarray | None = None
    undefined: np.ndarray | None = None
    optimal: np.ndarray | None = None
    counts: bool = False
    note: str = ""
    legend: Legend | None = None
    signed: bool = False
    look: Look = DEFAULT


def q_picture(
    world: GridWorld, q: np.ndarray, scale: float | None = None, look: Look = DEFAULT
) -> Picture:
    """The Q view's picture of ``q``: cyan and magenta triangles on a green and red heatmap
    (or ``look``'s colours)."""
    q = np.asarray(q, dtype=float)
    scale = colour_scale(world, q) if scale is None else scale
    colour, heat = signed_colours(look)
    return Picture("q", q, scale, colour, heat, greedy=q, quantity="Q", signed=True, look=look)


@functools.cache
def signed_colours(look: Look = DEFAULT) -> tuple[Callable, Callable]:
    """:func:`triangle_rgb` and :func:`best_heat` in ``look``: a signed picture's ``colour``
    and ``heat`` (the same two objects for the same look)."""
    if look is DEFAULT:
        return triangle_rgb, best_heat
    return functools.partial(triangle_rgb, look=look), functools.partial(best_heat, look=look)


@dataclass(frozen=True)
class ValueLayer:
    """The middle layer for some cells: heatmap squares and four triangles each.

    Attributes
    ----------
    states : numpy.ndarray
        The cells included (only cells with Q values of their own, ``world.open_states``).
    origins : numpy.ndarray
        ``(n, 2)`` top-left of each included cell.
    heat_rgb : numpy.ndarray
        ``(n, 3)`` background colour: the cell's colour tinted green or red by its best Q.
    triangles : numpy.ndarray
        ``(4n, 3, 2)`` triangle corners, cell by cell, in action order.
    triangle_rgb : numpy.ndarray
        ``(4n, 3)`` triangle colours.
    scale : float
        The magnitude drawn at full brightness.
    outlined, undefined : numpy.ndarray
        ``(m, 2)`` top-left corners of the included cells to outline, and of those to hatch
        as having no value.
    minus : numpy.ndarray
        ``(k, 2)`` top-left corners of the minus bars of negative triangles (signed pictures
        only), whole pixels, each ``minus_size`` large.
    minus_light : numpy.ndarray
        ``(k,)`` booleans: the bar is drawn light (its triangle is dark), else dark.
    """

    states: np.ndarray
    origins: np.ndarray
    size: int
    heat_rgb: np.ndarray
    triangles: np.ndarray
    triangle_rgb: np.ndarray
    scale: float
    outlined: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), np.float32))
    undefined: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), np.float32))
    minus: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), np.float32))
    minus_light: np.ndarray = field(default_factory=lambda: np.zeros(0, bool))
    minus_size: tuple[int, int] = (0, 0)


def value_layer(
    world: GridWorld,
    q: np.ndarray,
    grid: Layout,
    scale: float | None = None,
    states: np.ndarray | None = None,
    look: Look = DEFAULT,
) -> ValueLayer:
    """Heatmap and triangles of the Q view for ``states`` (all open cells by default)."""
    return picture_layer(world, q_picture(world, q, scale, look), grid, states)


def minus_size(grid: Layout) -> tuple[int, int]:
    """Width and height in whole pixels of a negative triangle's minus bar."""
    size = grid.cell_size
    return max(3, round(MINUS_WIDTH * size)), max(2, round(MINUS_HEIGHT * size))


# sRGB channel (0-255) -> linear light, for the luminance of many colours at once.
_CHANNEL = np.arange(256) / 255
_LINEAR = np.where(_CHANNEL <= 0.04045, _CHANNEL / 12.92, ((_CHANNEL + 0.055) / 1.055) ** 2.4)
_LUMINANCE = np.array([0.2126, 0.7152, 0.0722])
#: How far from a cell's centre a triangle's middle is (the mean of its three corners).
_MIDDLE = (0.44 + 0.12 + 0.12) / 3
_MOVES_F32 = np.array(MOVES, dtype=np.float32)


def _luminance(rgb: np.ndarray) -> np.ndarray:
    """WCAG relative luminance of ``(..., 3)`` uint8 colours."""
    return _LINEAR[np.asarray(rgb, dtype=np.uint8)] @ _LUMINANCE


def minus_marks(
    grid: Layout, states: np.ndarray, values: np.ndarray, rgb: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The minus bars of the negative values among ``values`` (``(n, 4)`` of ``states``,
    drawn in colours ``rgb``, ``(4n, 3)``): their top-left corners, a whole ``(k, 2)``
    float32 pixel each, at the middle of their triangles, and whether each is light.

    The sign then shows without hue: a bar is a minus sign in every palette and in grey.
    """
    flat = np.asarray(values, dtype=float).ravel()
    negative = np.flatnonzero((flat < 0) & (flat > -np.inf))
    if not len(negative):
        return np.zeros((0, 2), np.float32), np.zeros(0, bool)
    cells = np.asarray(states, dtype=np.intp)[negative >> 2]
    corners = grid.minus_corners[cells * 4 + (negative & 3)]
    return corners, _luminance(rgb[negative]) < MINUS_LIGHT_BELOW


_OPEN_GEOMETRY: list = [None]  # the last world and layout, and their open cells' geometry


def _open_geometry(
    world: GridWorld, grid: Layout
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The open cells of ``world`` on ``grid``: states, kinds, origins and triangles (read
    only), kept for the last world and layout, since every full frame needs the same."""
    last = _OPEN_GEOMETRY[0]
    if last is None or last[0] is not world or last[1] is not grid:
        states = np.flatnonzero(world.open_states)
        parts = (
            states,
            world.cells.ravel()[states],
            grid.origins[states],
            grid.triangles[states].reshape(-1, 3, 2),
        )
        for part in parts:
            part.flags.writeable = False
        last = _OPEN_GEOMETRY[0] = (world, grid, *parts)
    return last[2:]


def picture_layer(
    world: GridWorld, picture: Picture, grid: Layout, states: np.ndarray | None = None
) -> ValueLayer:
    """The shapes and colours of ``picture`` for ``states`` (all open cells by default)."""
    if states is None:
        states, kinds, origins, triangles = _open_geometry(world, grid)
    else:
        states = np.asarray(states, dtype=np.intp)
        states = states[world.open_states[states]]
        kinds, origins = world.cells.ravel()[states], grid.origins[states]
        triangles = grid.triangles[states].reshape(-1, 3, 2)
    values, scale = picture.values[states], picture.scale
    base = cell_rgb(picture.look)[kinds]
    heat = base if picture.heat is None else picture.heat(base.astype(float), values, scale)
    outlined = undefined = np.zeros((0, 2), dtype=np.float32)
    if picture.outlined is not None:
        outlined = origins[picture.outlined[states]]
    if picture.undefined is not None:
        undefined = origins[picture.undefined[states]]
    triangle_colours = picture.colour(values, scale).reshape(-1, 3)
    minus, minus_light = np.zeros((0, 2), np.float32), np.zeros(0, bool)
    if picture.signed:
        minus, minus_light = minus_marks(grid, states, values, triangle_colours)
    return ValueLayer(
        states=states,
        origins=origins,
        size=grid.cell_size,
        heat_rgb=heat,
        triangles=triangles,
        triangle_rgb=triangle_colours,
        scale=scale,
        outlined=outlined,
        undefined=undefined,
        minus=minus,
        minus_light=minus_light,
        minus_size=minus_size(grid),
    )


def short_number(value: float, width: int = 4, counts: bool = False) -> str:
    """``value`` in at most ``width`` characters, as precise as fits: ``-0.1``, ``12.3`` → ``12``,
    ``1234`` → ``1.2k`` (with ``width`` 4); ``∞``, ``-∞`` and ``?`` for values that do not exist.

    Trailing zeros are dropped (``93.0`` → ``93``), and a value that rounds to zero is ``0``.
    """
    value = float(value)
    if math.isnan(value):
        return "?"
    if math.isinf(value):
        return "∞" if value > 0 else "-∞"
    for decimals in (0,) if counts else (2, 1, 0):
        text = f"{value:.{decimals}f}"
        if "." in text:
            text = text.rstrip("0").rstrip(".")
        if text == "-0":
            text = "0"
        if len(text) <= width:
            return text
    for suffix, unit in (("k", 1e3), ("M", 1e6), ("G", 1e9)):
        for decimals in (1, 0):
            text = f"{value / unit:.{decimals}f}"
            if "." in text:
                text = text.rstrip("0").rstrip(".")
            if len(text) + 1 <= width:
                return text + suffix
    return f"{value:.0e}"


def number_labels(
    picture: Picture, grid: Layout, states: np.ndarray
) -> tuple[list[str], np.ndarray]:
    """The text and the place of every number of ``states``, cell by cell in action order.

    Returns the texts and a ``(4n, 2)`` array of their centres.
    """
    states = np.asarray(states, dtype=np.intp)
    texts = [short_number(v, counts=picture.counts) for v in picture.values[states].ravel()]
    return texts, grid.labels[states].reshape(-1, 2)


def dp_arrows(
    world: GridWorld, grid: Layout, policy: np.ndarray, states: np.ndarray | None = None
) -> np.ndarray:
    """``(m, 3, 2)`` float32 arrows of a policy's actions (probabilities ``(n_states, 4)``),
    longer for likelier ones: a uniformly random policy shows four short arrows a cell, a
    deterministic one a single long one. Closed cells get none."""
    chosen = world.open_states.copy()
    if states is not None:
        keep = np.zeros(world.n_states, dtype=bool)
        keep[np.asarray(states, dtype=np.intp)] = True
        chosen &= keep
    policy = np.asarray(policy, dtype=float)
    states, actions = np.nonzero((policy > 0) & chosen[:, None])
    reach = (0.12 + 0.26 * policy[states, actions])[:, None] * grid.cell_size
    centres = grid.centres[states]
    moves = np.array(MOVES, dtype=np.float32)[actions].reshape(-1, 2)
    across = moves[:, ::-1] * np.array([-1, 1], dtype=np.float32)
    width = 0.07 * grid.cell_size
    return np.stack(
        [centres + moves * reach, centres + across * width, centres - across * width], axis=1
    ).astype(np.float32)


def slip_marks(grid: Layout, slips: Sequence[tuple[int, int, int]]) -> np.ndarray:
    """``(k, 2, 2)`` float32 segments of the moves the ice made, from ``(state, direction
    moved, next state)``: from cell to cell, or a stub toward the wall it bumped into."""
    if not len(slips):
        return np.zeros((0, 2, 2), dtype=np.float32)
    states, moved, next_states = (
        np.asarray(part, dtype=np.intp) for part in zip(*slips, strict=True)
    )
    start, end = grid.centres[states], grid.centres[next_states].copy()
    bumped = states == next_states
    moves = np.array(MOVES, dtype=np.float32)[moved[bumped]].reshape(-1, 2)
    end[bumped] = start[bumped] + moves * 0.42 * grid.cell_size
    return np.stack([start, end], axis=1).astype(np.float32)


@dataclass(frozen=True)
class Overlay:
    """The top layer: policy arrows, the path walked this episode, and the agent."""

    arrows: np.ndarray  # (m, 3, 2) float32 small triangles, one per best action
    trail: np.ndarray  # (k, 2) float32 cell centres, in the order visited
    agent: tuple[float, float] | None  # the agent's centre
    radius: float


def overlay(
    world: GridWorld,
    grid: Layout,
    agent: int | None,
    trail: list[int] | np.ndarray = (),
    q: np.ndarray | None = None,
) -> Overlay:
    """The agent at ``agent``, its ``trail``, and, if ``q`` is given, the greedy arrows.

    Where several actions tie for the best Q every one of them gets an arrow; a cell whose
    four values are all equal (untouched) gets none.
    """
    arrows = np.zeros((0, 3, 2), dtype=np.float32) if q is None else policy_arrows(world, grid, q)
    trail = np.asarray(list(trail), dtype=np.intp)
    path = grid.centres[trail] if trail.size else np.zeros((0, 2), dtype=np.float32)
    position = None
    if agent is not None:
        position = (float(grid.centres[agent, 0]), float(grid.centres[agent, 1]))
    return Overlay(arrows=arrows, trail=path, agent=position, radius=0.30 * grid.cell_size)


def policy_arrows(
    world: GridWorld, grid: Layout, q: np.ndarray, states: np.ndarray | None = None
) -> np.ndarray:
    """``(m, 3, 2)`` float32 small triangles, one per best action of each of ``states``.

    ``states`` defaults to every cell; closed cells and cells whose four values are all equal
    (untouched) get none, and tied best actions get one arrow each.
    """
    open_cells = world.open_states
    best = q == q.max(axis=1, keepdims=True)
    decided = open_cells & ~best.all(axis=1)
    if states is not None:
        chosen = np.zeros(world.n_states, dtype=bool)
        chosen[np.asarray(states, dtype=np.intp)] = True
        decided &= chosen
    states, actions = np.nonzero(best & decided[:, None])
    centres = grid.centres[states]
    size = grid.cell_size
    moves = np.array(MOVES, dtype=np.float32)[actions].reshape(-1, 2)
    across = moves[:, ::-1] * np.array([-1, 1], dtype=np.float32)
    return np.stack(
        [
            centres + moves * 0.30 * size,
            centres - moves * 0.02 * size + across * 0.09 * size,
            centres - moves * 0.02 * size - across * 0.09 * size,
        ],
        axis=1,
    ).astype(np.float32)


@dataclass(frozen=True)
class Mark:
    """A glyph to print: its centre, its font size in pixels and the glyph itself."""

    x: float
    y: float
    size: float
    glyph: str


def marks(world: GridWorld, grid: Layout) -> tuple[Mark, ...]:
    """Where each cell's glyph goes on a canvas.

    Walls, pits and goals have no triangles, so their glyph is large and centred; the start
    is an open cell whose triangles must stay visible, so its glyph is small and sits in the
    top-left corner, the one place no triangle reaches.
    """
    size = grid.cell_size
    kinds = world.cells.ravel()
    out = []
    for state in np.flatnonzero(np.isin(kinds, _GLYPH_KINDS)):
        (x, y), kind = grid.origins[state], Cell(int(kinds[state]))
        if kind == Cell.START:
            out.append(
                Mark(float(x) + 0.16 * size, float(y) + 0.16 * size, 0.22 * size, CELL_GLYPHS[kind])
            )
        else:
            out.append(
                Mark(float(x) + size / 2, float(y) + size / 2, 0.5 * size, CELL_GLYPHS[kind])
            )
    return tuple(out)


@dataclass(frozen=True)
class RewardTag:
    """A cell's own reward, as drawn: the tag's corner and size, the text, its colour."""

    x: float
    y: float
    width: float
    height: float
    text: str
    rgb: tuple[int, int, int]


def reward_tags(world: GridWorld, grid: Layout) -> tuple[RewardTag, ...]:
    """One tag per cell with a reward of its own (``+10``), in its bottom-right corner: the
    colour of the cell's kind no longer says what entering it pays, so the number does."""
    size = grid.cell_size
    height = max(9.0, 0.26 * size)
    out = []
    for (x, y), reward in world.cell_rewards.items():
        text = short_number(reward) if reward <= 0 else "+" + short_number(reward, 3)
        width = min(size - 4.0, 0.2 * size + 0.55 * height * len(text))
        ox, oy = grid.origins[world.state_of(x, y)]
        sign = int(np.sign(reward))
        out.append(
            RewardTag(
                float(ox) + size - width - 2,
                float(oy) + size - height - 2,
                width,
                height,
                text,
                REWARD_TEXT_RGB[sign],
            )
        )
    return tuple(out)


def default_cell_size(world: GridWorld, target: int = 480) -> int:
    """A cell size that makes the grid about ``target`` pixels across, between 28 and 96."""
    return int(max(28, min(96, target // max(world.rows, world.cols))))
