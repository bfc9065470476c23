"""A lesson in Jupyter Notebook 7 (the ``notebook`` package): the grid paints and Step answers.

Notebook 7 is built from JupyterLab's components, so the harness starts it through the same
launcher (``start_lab(app="notebook")``) and drives it with the same page helpers. Notebook 7
logs one page error of its own ("reading 'schema'", even for a bare ipycanvas canvas, see
TESTING.md); every other console error fails the test.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from pathlib import Path

import pytest

from qwidget.engine.world import Cell
from qwidget.widget import scene

from .harness import LabServer, new_notebook, start_lab
from .widget_page import close_to, grid, kernel_value, save, screen_rgb, wait_for_rgb, wait_until

LESSON = Path(__file__).parents[2] / "notebooks" / "03_the_update_rule.ipynb"
NOT_OURS = "Cannot read properties of undefined (reading 'schema')"


@pytest.fixture(scope="module")
def notebook7(tmp_path_factory) -> Iterator[LabServer]:
    """Jupyter Notebook 7 on 127.0.0.1, serving a fresh temporary folder."""
    server = start_lab(
        tmp_path_factory.mktemp("nb7-root"), tmp_path_factory.mktemp("nb7-state"), app="notebook"
    )
    yield server
    server.stop()


def text_of(nb, selector: str) -> str:
    return nb.page.locator(selector).first.inner_text()


def test_a_lesson_runs_in_notebook7_and_its_widget_paints_and_steps(notebook7, browser):
    nb = new_notebook(notebook7, browser, LESSON, "lesson-in-notebook7")
    try:
        nb.open()
        assert "/notebooks/" in nb.page.url  # Notebook 7's page, not JupyterLab's
        nb.run_all()
        nb.page.set_viewport_size({"width": 1280, "height": 1900})
        # The widget refits itself to the new room (reach.js tells the kernel, which may
        # change the controls' rows): wait for that before clicking, or the click can land
        # while the buttons move.
        wait_until(lambda: kernel_value(nb, "w._reach.height") == "1900")
        canvas = grid(nb)
        canvas.scroll_into_view_if_needed()
        size = int(kernel_value(nb, "w.painter.grid.cell_size"))
        rows, cols = (int(v) for v in kernel_value(nb, "w.world.rows, w.world.cols").split())
        # Painted: the goal in the bottom-right corner, the start's heat top left.
        goal = ((cols - 1) * size + 0.88 * size, (rows - 1) * size + 0.88 * size)
        wait_for_rgb(canvas, *goal, scene.CELL_RGB[Cell.GOAL])
        assert not close_to(screen_rgb(canvas, 0.5 * size, 0.5 * size), (0, 0, 0))
        assert kernel_value(nb, "w.simulation.total_steps") == "5"

        nb.page.locator(".qw-step").first.click()
        wait_until(lambda: kernel_value(nb, "w.simulation.total_steps") == "6")
        new_q = kernel_value(nb, "qw.widget.panels.number(w.simulation.last.update.new_q)")
        wait_until(lambda: f"= {new_q}" in text_of(nb, ".qw-qupdate"))
        wait_until(lambda: re.search(r"\b6\s+Step", text_of(nb, ".qw-stats")))
        save(nb.page.locator(".qw-root").first, "notebook7-lesson-03-after-step")
        errors = [e for e in nb.console_errors if NOT_OURS not in e]
        assert errors == []
    except BaseException:
        nb.screenshot("FAILED-notebook7")
        raise
    finally:
        nb.close()
