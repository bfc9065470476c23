"""qw.show in JupyterLab: a student's own Q table painted live, repainted in place, read-only."""

from __future__ import annotations

import json

from .widget_page import kernel_value, make_room, save, wait_for_rgb

SETUP = """\
import numpy as np
import qwidget as qw
from qwidget.widget import scene, show
world = qw.presets.load("Cliff")
q = np.zeros((world.n_states, 4))
q[world.start, 0] = 50.0"""

SHOW = "qw.show(q, world)"

# The colour the kernel's painter gives the start cell's UP triangle now.
UP_RGB = (
    "view = show.shown_view(world)\n"
    "layer = scene.picture_layer(world, scene.q_picture(world, view.q), view.painter.grid, "
    "[world.start])\n"
    "print(json.dumps([int(v) for v in layer.triangle_rgb[0]]))"
)


def up_colour(nb) -> list[int]:
    return json.loads(nb.kernel("import json\n" + UP_RGB).strip())


def test_show_paints_a_table_and_repaints_the_same_view(notebook):
    nb = notebook([SETUP, SHOW])
    make_room(nb)
    view = nb.page.locator(".qw-show")
    view.wait_for(state="visible")
    canvas = view.locator(".qw-canvas")
    size = int(kernel_value(nb, "show.shown_view(world).painter.grid.cell_size"))
    x, y = (int(v) for v in kernel_value(nb, "*world.position(world.start),").split())
    up = (x * size + 0.5 * size, y * size + 0.2 * size)
    positive = up_colour(nb)
    wait_for_rgb(canvas, *up, positive)
    assert view.locator("button, input, select").count() == 0  # read-only
    assert "read-only" in view.locator(".qw-show-caption").inner_text()

    # The student's loop goes on and calls show again: the same picture changes in place.
    nb.kernel("q[world.start, 0] = -50.0\nqw.show(q, world, title='after more episodes')")
    negative = up_colour(nb)
    assert negative != positive
    wait_for_rgb(canvas, *up, negative)
    assert nb.page.locator(".qw-show").count() == 1
    assert "after more episodes" in view.locator(".qw-show-caption").inner_text()
    save(view, "show-repainted-in-jupyterlab")

    # A click on the grid changes nothing: the table is the student's.
    canvas.click(position={"x": up[0], "y": up[1]})
    assert kernel_value(nb, "show.shown_view(world).paints") == "2"
    assert kernel_value(nb, "float(q[world.start, 0])") == "-50.0"
