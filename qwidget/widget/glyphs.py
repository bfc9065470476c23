"""The cells' glyphs and the agent as shapes: no font, no emoji, the same on every computer.

The kernel cannot know which fonts the browser has, and a lab PC without a colour emoji font
shows empty boxes where the first release printed 🚀 🏆 💀 🧱 🤖. The painter therefore draws
them from the arrays made here, in a few batched calls whatever the number of cells:

start
    a "play" triangle in the top-left corner (the one place no Q triangle reaches);
goal
    a five-pointed star with a dark outline;
pit
    a skull: a round cranium, a jaw with two teeth, two eye holes;
wall
    the mortar lines of a brick wall;
agent
    a robot head with two eyes and an antenna, on the agent's disc.

Nothing here draws: :func:`cell_glyphs` and :func:`agent_glyph` return :class:`Batch` es (one
kind of shape in one colour, as arrays), which :mod:`~qwidget.widget.canvas` sends with one
ipycanvas call each, and :func:`svg_icon` writes as a small SVG for the legend. Geometry is in
cell units (0 to 1 across a cell) scaled to pixels here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..engine.world import Cell, GridWorld
from .colours import DEFAULT, Look

__all__ = [
    "Batch",
    "cell_glyphs",
    "kind_glyphs",
    "agent_glyph",
    "svg_icon",
    "svg_shapes",
    "KINDS",
    "GLYPH_KINDS",
]

#: The shapes a batch may hold, and the ipycanvas call that draws each.
KINDS = ("polygons", "circles", "rects", "segments", "outlines")


@dataclass(frozen=True)
class Batch:
    """Shapes of one kind in one colour: one ipycanvas call.

    ``kind`` is ``"polygons"`` (``shapes``: ``(n, k, 2)`` corners, filled), ``"outlines"``
    (the same, stroked), ``"circles"`` (``(n, 3)``: x, y, radius), ``"rects"`` (``(n, 4)``:
    x, y, width, height) or ``"segments"`` (``(n, 2, 2)``, stroked); ``width`` is the line
    width of strokes, in pixels.
    """

    kind: str
    rgb: tuple[int, int, int]
    shapes: np.ndarray
    width: float = 1.0

    def __len__(self) -> int:
        return len(self.shapes)


def _star(points: int = 5, outer: float = 0.30, inner: float = 0.13) -> np.ndarray:
    angles = -math.pi / 2 + np.arange(2 * points) * math.pi / points
    radii = np.where(np.arange(2 * points) % 2 == 0, outer, inner)
    return np.stack([0.5 + radii * np.cos(angles), 0.53 + radii * np.sin(angles)], axis=1)


# Each glyph in cell units: where the cell's top-left corner is (0, 0) and its size 1.
_STAR = _star()
_PLAY = np.array([[0.07, 0.05], [0.07, 0.27], [0.26, 0.16]])
_CRANIUM = np.array([0.5, 0.42, 0.23])  # x, y, radius
_JAW = np.array([0.36, 0.52, 0.28, 0.2])  # x, y, width, height
_EYES = np.array([[0.415, 0.45, 0.065], [0.585, 0.45, 0.065]])
_TEETH = np.array([[[0.455, 0.64], [0.455, 0.72]], [[0.545, 0.64], [0.545, 0.72]]])
_MORTAR = np.array(
    [
        [[0.0, 1 / 3], [1.0, 1 / 3]],
        [[0.0, 2 / 3], [1.0, 2 / 3]],
        [[0.5, 0.0], [0.5, 1 / 3]],
        [[0.25, 1 / 3], [0.25, 2 / 3]],
        [[0.75, 1 / 3], [0.75, 2 / 3]],
        [[0.5, 2 / 3], [0.5, 1.0]],
    ]
)


def _place(unit: np.ndarray, origins: np.ndarray, size: float) -> np.ndarray:
    """``unit`` points (``(..., 2)`` in cell units) in every cell at ``origins`` (``(n, 2)``)."""
    extra = (1,) * (unit.ndim - 1)
    return (origins.reshape(-1, *extra, 2) + unit[None] * size).astype(np.float32)


def _circles(unit: np.ndarray, origins: np.ndarray, size: float) -> np.ndarray:
    """``(n · m, 3)`` circles (x, y, radius) from ``(m, 3)`` in cell units."""
    centres = _place(unit[:, :2], origins, size).reshape(-1, 2)
    radii = np.tile(unit[:, 2] * size, len(origins))
    return np.column_stack([centres, radii]).astype(np.float32)


def kind_glyphs(kind: Cell, origins: np.ndarray, size: int, look: Look = DEFAULT) -> list[Batch]:
    """The batches of the glyph of ``kind`` in every cell at ``origins`` (``(n, 2)``)."""
    colours, line = look.colours, max(1.0, size / 24)
    if kind == Cell.WALL:
        return [
            Batch(
                "segments",
                colours.wall_mortar,
                _place(_MORTAR, origins, size).reshape(-1, 2, 2),
                line,
            )
        ]
    if kind == Cell.START:
        return [Batch("polygons", colours.start_mark, _place(_PLAY, origins, size))]
    if kind == Cell.GOAL:
        star = _place(_STAR, origins, size)
        return [
            Batch("polygons", colours.goal_mark, star),
            Batch("outlines", colours.goal_line, star, line),
        ]
    if kind == Cell.PIT:
        hole = colours.cells[Cell.PIT]
        return [
            Batch("circles", colours.pit_mark, _circles(_CRANIUM[None], origins, size)),
            Batch("rects", colours.pit_mark, _rects(_JAW[None], origins, size)),
            Batch("circles", hole, _circles(_EYES, origins, size)),
            Batch("segments", hole, _place(_TEETH, origins, size).reshape(-1, 2, 2), line),
        ]
    return []


#: The kinds of cell with a glyph, in the order they are drawn.
GLYPH_KINDS = (Cell.WALL, Cell.START, Cell.GOAL, Cell.PIT)


def cell_glyphs(
    world: GridWorld, origins: np.ndarray, size: int, look: Look = DEFAULT
) -> tuple[Batch, ...]:
    """The glyphs of every start, goal, pit and wall of ``world``, as :class:`Batch` es.

    ``origins`` is ``(n_states, 2)``, the top-left corner of each cell in pixels (the
    layout's), ``size`` the cell size. The number of batches does not grow with the grid:
    at most eight, whatever the number of walls and pits.
    """
    kinds = world.cells.ravel()
    batches = []
    for kind in GLYPH_KINDS:
        batches += kind_glyphs(kind, origins[kinds == int(kind)], size, look)
    return tuple(batch for batch in batches if len(batch))


def _rects(unit: np.ndarray, origins: np.ndarray, size: float) -> np.ndarray:
    """``(n · m, 4)`` rectangles (x, y, width, height) from ``(m, 4)`` in cell units."""
    corners = _place(unit[:, :2], origins, size).reshape(-1, 2)
    sides = np.tile(unit[:, 2:] * size, (len(origins), 1))
    return np.column_stack([corners, sides]).astype(np.float32)


def agent_glyph(centre: tuple[float, float], size: int, look: Look = DEFAULT):
    """The agent at ``centre`` in a cell of ``size`` pixels: its disc and a robot head.

    Three colours, so three style changes: the agent is painted every frame, and in
    ipycanvas setting a style costs more than drawing a shape.
    """
    colours = look.colours
    x, y = centre
    s = float(size)
    face = np.array(
        [
            [x - 0.17 * s, y - 0.1 * s, 0.34 * s, 0.25 * s],  # the head
            [x - 0.015 * s, y - 0.19 * s, 0.03 * s, 0.09 * s],  # the antenna
        ],
        dtype=np.float32,
    )
    eyes = np.array(
        [[x - 0.08 * s, y + 0.02 * s, 0.045 * s], [x + 0.08 * s, y + 0.02 * s, 0.045 * s]],
        dtype=np.float32,
    )
    return (
        Batch("circles", colours.agent, np.array([[x, y, 0.255 * s]], dtype=np.float32)),
        Batch("rects", colours.agent_face, face),
        Batch("circles", colours.agent_face, np.array([[x, y - 0.19 * s, 0.04 * s]], np.float32)),
        Batch("circles", colours.agent_eyes, eyes),
    )


def svg_shapes(batch: Batch) -> str:
    """A batch as SVG elements: the static pictures draw the same shapes as the canvas."""
    fill = "#{:02x}{:02x}{:02x}".format(*batch.rgb)
    out = []
    for shape in batch.shapes:
        if batch.kind in ("polygons", "outlines"):
            points = " ".join(f"{px:.1f},{py:.1f}" for px, py in shape)
            paint = (
                f'fill="{fill}"'
                if batch.kind == "polygons"
                else f'fill="none" stroke="{fill}" stroke-width="{batch.width:.1f}"'
            )
            out.append(f'<polygon points="{points}" {paint}/>')
        elif batch.kind == "circles":
            x, y, r = shape
            out.append(f'<circle cx="{x:.1f}" cy="{y:.1f}" r="{r:.1f}" fill="{fill}"/>')
        elif batch.kind == "rects":
            out.append(
                f'<rect x="{shape[0]:.1f}" y="{shape[1]:.1f}" width="{shape[2]:.1f}" '
                f'height="{shape[3]:.1f}" fill="{fill}"/>'
            )
        else:
            (x1, y1), (x2, y2) = shape
            out.append(
                f'<line x1="{x1:.1f}" y1="{y1:.1f}" x2="{x2:.1f}" y2="{y2:.1f}" '
                f'stroke="{fill}" stroke-width="{batch.width:.1f}"/>'
            )
    return "".join(out)


def svg_icon(kind: Cell | str, look: Look = DEFAULT, size: int = 18) -> str:
    """A small inline SVG of the glyph of ``kind`` (a :class:`Cell`, or ``"agent"``) on its
    cell's colour, for the legend: the same shapes as the grid, no font needed."""
    if kind == "agent":
        background = look.colours.cells[Cell.EMPTY]
        batches = agent_glyph((size / 2, size / 2), size, look)
    else:
        background = look.colours.cells[Cell(kind)]
        batches = kind_glyphs(Cell(kind), np.zeros((1, 2), dtype=np.float32), size, look)
    body = "".join(svg_shapes(batch) for batch in batches)
    fill = "#{:02x}{:02x}{:02x}".format(*background)
    return (
        f'<svg width="{size}" height="{size}" viewBox="0 0 {size} {size}" '
        'style="vertical-align:-4px;border-radius:3px" aria-hidden="true">'
        f'<rect width="{size}" height="{size}" fill="{fill}"/>{body}</svg>'
    )
