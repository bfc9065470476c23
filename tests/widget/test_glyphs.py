"""The glyphs are shapes: drawn with no font, in a few batched calls, inside their cells."""

from __future__ import annotations

import numpy as np
import pytest

import qwidget as qw
from qwidget.engine.world import Cell
from qwidget.widget import colours, glyphs
from qwidget.widget.canvas import GridPainter, GridView


def paint(world, look=colours.DEFAULT):
    painter = GridPainter(world, cell_size=40)
    q = np.zeros((world.n_states, 4))
    picture = qw.widget.scene.q_picture(world, q, look=look)
    painter.paint(GridView(world=world, q=q, agent=world.start, picture=picture))
    return painter


def many_walls(size: int) -> qw.GridWorld:
    rows = ["S" + "#." * ((size - 1) // 2) + "." * ((size - 1) % 2)]
    rows += ["." * size] * (size - 2) + ["." * (size - 1) + "G"]
    return qw.GridWorld.from_text("\n".join(rows))


def test_the_glyphs_are_sent_as_shapes_never_as_text(sent):
    world = qw.presets.load("Cliff")
    sent.clear()
    paint(world)
    commands = sent.commands()
    assert "fillText" not in commands
    # Three pits: their skulls in batches; the one start and goal as plain calls.
    assert {"fillCircles", "fillRects", "strokePolygons", "fillPolygon"} <= set(commands)


@pytest.mark.parametrize("size", [5, 11])
def test_the_number_of_calls_does_not_grow_with_the_walls(sent, size):
    world = many_walls(size)
    assert int(np.count_nonzero(world.cells == Cell.WALL)) >= (size - 1) // 2
    batches = glyphs.cell_glyphs(world, np.zeros((world.n_states, 2)), 40)
    assert len(batches) <= 8
    walls = [b for b in batches if b.rgb == colours.DEFAULT.colours.wall_mortar]
    assert len(walls) == 1 and len(walls[0]) == 6 * (size - 1) // 2  # six mortar lines a wall


@pytest.mark.parametrize("name", ["Cliff", "Walls", "Simple"])
def test_every_glyph_stays_inside_its_own_cell(name):
    world = qw.presets.load(name)
    grid = qw.widget.scene.layout(world, 40)
    kinds = world.cells.ravel()
    for kind in glyphs.GLYPH_KINDS:
        cells = np.flatnonzero(kinds == int(kind))
        if not len(cells):
            continue
        for batch in glyphs.kind_glyphs(kind, grid.origins[cells], 40):
            if batch.kind in ("circles", "rects"):
                corners = batch.shapes[:, :2]
            else:
                corners = batch.shapes.reshape(-1, 2)
            per_cell = len(corners) // len(cells)
            owners = np.repeat(cells, per_cell)
            inside = (corners >= grid.origins[owners] - 0.01) & (
                corners <= grid.origins[owners] + 40 + 0.01
            )
            assert inside.all(), (kind, batch.kind)


def test_the_legend_shows_the_same_shapes_without_emoji():
    html = qw.widget.panels.legend_html(100.0)
    assert "<svg" in html and "<circle" in html  # the skull, the robot
    for emoji in ("🚀", "🏆", "💀", "🧱", "🤖"):
        assert emoji not in html


def test_the_glyphs_follow_the_theme(sent):
    light = colours.look("default", "light")
    world = qw.presets.load("Simple")
    dark_start = glyphs.kind_glyphs(Cell.START, np.zeros((1, 2)), 40)[0]
    light_start = glyphs.kind_glyphs(Cell.START, np.zeros((1, 2)), 40, light)[0]
    assert dark_start.rgb != light_start.rgb
    painter = paint(world, light)
    assert painter.grid.cell_size == 40
