"""A static picture of the scene as SVG: what the live widget shows, for pages without widgets.

GitHub, nbviewer and printed handouts cannot run a widget, so the lessons store this picture in
their outputs. It draws the same layers from the same :mod:`~qwidget.widget.scene` arrays as the
canvas does.
"""

from __future__ import annotations

from html import escape

import numpy as np

from ..engine.world import GridWorld
from . import glyphs, scene

__all__ = ["render_svg"]


def _hex(rgb) -> str:
    r, g, b = (int(v) for v in rgb)
    return f"#{r:02x}{g:02x}{b:02x}"


def _points(corners: np.ndarray) -> str:
    return " ".join(f"{x:.1f},{y:.1f}" for x, y in corners)


def render_svg(
    world: GridWorld,
    q: np.ndarray | None = None,
    agent: int | None = None,
    trail=(),
    policy: bool = False,
    cell_size: int | None = None,
    title: str | None = None,
    values: bool = False,
) -> str:
    """The grid with its Q triangles, heatmap, path and agent, as an SVG document.

    Parameters
    ----------
    world : GridWorld
        The map.
    q : numpy.ndarray, optional
        ``(n_states, 4)`` Q table; zeros if omitted.
    agent : int, optional
        The agent's state; no agent is drawn if omitted.
    trail : sequence of int
        States visited, drawn as a path.
    policy : bool
        Draw the greedy arrows.
    cell_size : int, optional
        Pixels per cell (``scene.default_cell_size`` if omitted).
    title : str, optional
        A caption above the grid.
    values : bool
        Print each cell's best Q value in it.
    """
    q = np.zeros((world.n_states, world.n_actions)) if q is None else np.asarray(q, dtype=float)
    size = scene.default_cell_size(world) if cell_size is None else int(cell_size)
    grid = scene.layout(world, size)
    cells = scene.cell_layer(world, grid)
    layer = scene.value_layer(world, q, grid)
    top = scene.overlay(world, grid, agent, trail, q if policy else None)
    caption = 24 if title else 0
    # Two legend lines, their font shrunk on narrow grids so they always fit.
    font = min(11.0, grid.width / 26)
    legend = int(2.6 * font) + 6
    width, height = grid.width, grid.height + caption + legend
    out = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
        f'viewBox="0 0 {width} {height}" font-family="sans-serif">',
        f'<rect width="{width}" height="{height}" fill="#151821"/>',
    ]
    if title:
        out.append(
            f'<text x="{width / 2:.1f}" y="17" fill="#e8eaf0" font-size="14" '
            f'text-anchor="middle">{escape(title)}</text>'
        )
    out.append(f'<g transform="translate(0,{caption})">')
    for (x, y), rgb in zip(cells.origins, cells.rgb, strict=True):
        out.append(
            f'<rect x="{x:.0f}" y="{y:.0f}" width="{size}" height="{size}" fill="{_hex(rgb)}"/>'
        )
    for (x, y), rgb in zip(layer.origins, layer.heat_rgb, strict=True):
        out.append(
            f'<rect x="{x:.0f}" y="{y:.0f}" width="{size}" height="{size}" fill="{_hex(rgb)}"/>'
        )
    for corners, rgb in zip(layer.triangles, layer.triangle_rgb, strict=True):
        out.append(f'<polygon points="{_points(corners)}" fill="{_hex(rgb)}"/>')
    line = _hex(scene.GRID_LINE_RGB)
    for col in range(world.cols + 1):
        out.append(
            f'<line x1="{col * size}" y1="0" x2="{col * size}" y2="{grid.height}" stroke="{line}"/>'
        )
    for row in range(world.rows + 1):
        out.append(
            f'<line x1="0" y1="{row * size}" x2="{grid.width}" y2="{row * size}" stroke="{line}"/>'
        )
    # The glyphs as the canvas draws them, shapes rather than emoji: a handout or a lab PC
    # without a colour emoji font shows them all the same.
    out.extend(glyphs.svg_shapes(batch) for batch in glyphs.cell_glyphs(world, grid.origins, size))
    if values:
        for state, (x, y) in zip(layer.states, layer.origins, strict=True):
            best = q[state].max()
            out.append(
                f'<text x="{x + size / 2:.1f}" y="{y + size - 4:.1f}" font-size="{0.17 * size:.0f}"'
                f' fill="#ffffff" text-anchor="middle">{best:.1f}</text>'
            )
    for corners in top.arrows:
        out.append(f'<polygon points="{_points(corners)}" fill="{_hex(scene.POLICY_RGB)}"/>')
    if len(top.trail) > 1:
        out.append(
            f'<polyline points="{_points(top.trail)}" fill="none" stroke="{_hex(scene.TRAIL_RGB)}"'
            f' stroke-width="{max(2, size // 16)}" stroke-opacity="0.8" stroke-linejoin="round"/>'
        )
    if top.agent is not None:
        out.extend(glyphs.svg_shapes(batch) for batch in glyphs.agent_glyph(top.agent, size))
    out.append("</g>")
    out.append(
        f'<text x="4" y="{height - 1.5 * font - 4:.1f}" fill="#aab0c0" font-size="{font:.1f}">'
        f"▲ cyan: Q &gt; 0 · magenta: Q &lt; 0 · background: best Q</text>"
    )
    out.append(
        f'<text x="4" y="{height - 4:.1f}" fill="#aab0c0" font-size="{font:.1f}">'
        f"brightness ∝ log(1 + |Q|/0.1), full at |Q| = {layer.scale:g}</text>"
    )
    out.append("</svg>")
    return "\n".join(out)
