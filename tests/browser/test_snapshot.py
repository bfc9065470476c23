"""The static snapshot in JupyterLab: the live widget shows, the stored picture does not.

A displayed widget's output carries both the widget view and an SVG of its grid
(qwidget/widget/snapshot.py). JupyterLab must render the live canvas, never the picture, and
a notebook the student saves must keep the picture for GitHub and nbviewer.
"""

from __future__ import annotations

import json
from pathlib import Path

from qwidget.engine.world import Cell
from qwidget.widget import scene

from .widget_page import grid, kernel_value, make_room, save, wait_for_rgb

LESSON = Path(__file__).parents[2] / "notebooks" / "00_welcome.ipynb"
WIDGET_CELL = ".jp-Cell:has(.qw-root)"
SVG_MIME = "image/svg+xml"


def test_jupyterlab_shows_the_live_widget_not_the_stored_picture(notebook):
    nb = notebook(LESSON)
    make_room(nb)
    canvas = grid(nb)
    size = int(kernel_value(nb, "w.painter.grid.cell_size"))
    # The canvas is live: the start cell shows the heat of what the lesson's later cells
    # trained (the kernel says which colour), not the fresh grid the stored picture holds.
    heat = kernel_value(
        nb,
        "list(int(v) for v in __import__('qwidget.widget.scene', fromlist=['x']).picture_layer("
        "w.world, w._picture(), w.painter.grid, [w.world.start]).heat_rgb[0])",
    )
    expected = json.loads(heat)
    assert expected != list(scene.CELL_RGB[Cell.START])  # training changed it
    wait_for_rgb(canvas, 0.88 * size, 0.88 * size, expected)
    cell = nb.page.locator(WIDGET_CELL)
    assert cell.count() == 1
    # The cell has one output, the widget; no rendered SVG or image beside or instead of it.
    assert cell.locator(".jp-OutputArea-output").count() == 1
    assert cell.locator(".jp-RenderedSVG, .jp-RenderedImage, img").count() == 0
    assert cell.locator("canvas").count() >= 1
    # Elsewhere the lesson's own pictures (lessons.pictures) still render as SVG.
    assert nb.page.locator(".jp-RenderedSVG").count() >= 1
    # The kernel's picture is there, in the output model: only the view differs.
    mime = nb.page.evaluate(
        """() => {
            const cells = window.jupyterapp.shell.currentWidget.content.widgets;
            for (const cell of cells) {
                if (!cell.node.querySelector('.qw-root')) continue;
                const output = cell.model.outputs.get(0);
                return Object.keys(output.data);
            }
            return [];
        }"""
    )
    assert SVG_MIME in mime and "application/vnd.jupyter.widget-view+json" in mime
    save(cell, "snapshot-live-widget-in-jupyterlab")

    # A saved notebook keeps the picture for readers without a kernel (GitHub, nbviewer).
    nb.kernel("w.step()")
    nb.save()
    stored = json.loads((nb.lab.root_dir / nb.name).read_text(encoding="utf-8"))
    outputs = [
        output
        for c in stored["cells"]
        if c["cell_type"] == "code"
        for output in c.get("outputs", [])
        if "application/vnd.jupyter.widget-view+json" in output.get("data", {})
    ]
    assert len(outputs) == 1
    svg = "".join(outputs[0]["data"][SVG_MIME])
    # The picture is the grid as it was displayed: the step taken afterwards is not in it.
    assert "<title>Simple · Q-learning · episode 0, step 0</title>" in svg
