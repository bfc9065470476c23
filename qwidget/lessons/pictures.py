"""Static pictures of the grid that a saved notebook keeps, for readers without widgets."""

from __future__ import annotations

import re

import numpy as np

from ..engine.simulation import Simulation
from ..engine.world import GridWorld
from ..widget.svg import render_svg

__all__ = ["Picture", "picture", "pictures"]


class Picture:
    """An SVG picture that Jupyter displays inline (and GitHub renders from the saved output).

    Its text form is a short caption, so notebook tests compare a stable line, not markup.
    """

    def __init__(self, svg: str, caption: str) -> None:
        self.svg = svg
        self.caption = caption

    def _repr_svg_(self) -> str:
        return self.svg

    def __repr__(self) -> str:
        return f"<picture: {self.caption}>"

    def save(self, path) -> None:
        """Write the SVG to ``path``."""
        with open(path, "w", encoding="utf-8") as file:
            file.write(self.svg)


def picture(
    source: Simulation | GridWorld,
    q: np.ndarray | None = None,
    *,
    policy: bool = False,
    values: bool = False,
    agent: bool = True,
    trail: bool = True,
    title: str | None = None,
    cell_size: int | None = None,
) -> Picture:
    """A picture of a simulation (its Q, agent and path) or of a bare world.

    Parameters
    ----------
    source : Simulation or GridWorld
        What to draw.
    q : numpy.ndarray, optional
        A Q table to draw instead of the simulation's (Q* from value iteration, say).
    policy : bool
        Draw the greedy arrows.
    values : bool
        Print each cell's best Q.
    agent, trail : bool
        Draw the agent and its path this episode (simulations only).
    title : str, optional
        A caption above the grid.
    cell_size : int, optional
        Pixels per cell.
    """
    if isinstance(source, Simulation):
        world = source.world
        q = source.learner.q if q is None else q
        state = source.state if agent else None
        path = (source.trail if len(source.trail) > 1 else source.last_trail) if trail else ()
    elif isinstance(source, GridWorld):
        world, state, path = source, (source.start if agent else None), ()
    else:
        raise ValueError(f"picture() draws a Simulation or a GridWorld, got {source!r}")
    svg = render_svg(
        world,
        q,
        agent=state,
        trail=path,
        policy=policy,
        cell_size=cell_size,
        title=title,
        values=values,
    )
    name = world.name or f"{world.cols}x{world.rows} world"
    return Picture(svg, title or name)


def pictures(items: list[Picture], columns: int = 4, gap: int = 8) -> Picture:
    """Several pictures side by side in one SVG, wrapping after ``columns`` (snapshots in time)."""
    if not items:
        raise ValueError("pictures() needs at least one picture")
    sizes = [_size(item.svg) for item in items]
    cell_w = max(w for w, _ in sizes) + gap
    cell_h = max(h for _, h in sizes) + gap
    rows = -(-len(items) // columns)
    width, height = min(len(items), columns) * cell_w, rows * cell_h
    parts = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
        f'viewBox="0 0 {width} {height}">'
    ]
    for index, item in enumerate(items):
        x, y = (index % columns) * cell_w, (index // columns) * cell_h
        inner = item.svg.replace("<svg ", f'<svg x="{x}" y="{y}" ', 1)
        parts.append(inner)
    parts.append("</svg>")
    return Picture("\n".join(parts), " | ".join(item.caption for item in items))


def _size(svg: str) -> tuple[int, int]:
    match = re.search(r'width="(\d+)" height="(\d+)"', svg)
    if match is None:
        raise ValueError("not an SVG made by qwidget")
    return int(match.group(1)), int(match.group(2))
