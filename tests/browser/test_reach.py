"""Keyboard and screen readers in a real browser: the grid takes keys and keeps them from the
notebook's command mode (JupyterLab and Notebook 7), the live region says each step, and
axe-core finds no serious or critical violation inside the widget.

No screen reader runs here, so the tests check the DOM a screen reader reads: roles, names,
the ``aria-live`` region's text.
"""

from __future__ import annotations

import pytest

from . import axe
from .harness import new_notebook, start_lab
from .widget_page import kernel_value, make_room, save, screen_rgb, wait_until

WIDGET = """\
import qwidget as qw
w = qw.QLearningWidget(preset="Simple", seed=0)
w"""
RESET = """\
w.pause(); w.speed = 200; w.edit_tool = "wall"; w.restore_map(); w.reset_all()
w.__dict__.pop("manual", None) if not w.has_trait("manual") else setattr(w, "manual", False)
w.errors.clear()"""

# The notebook's cells as the front end holds them (type and source), and its mode.
_CELLS = """() => {
    const notebook = window.jupyterapp.shell.currentWidget.content;
    const found = [];
    for (let i = 0; i < notebook.model.cells.length; i++) {
        const cell = notebook.model.cells.get(i);
        found.push([cell.type, cell.sharedModel.getSource()]);
    }
    return {cells: found, mode: notebook.mode};
}"""


def open_widget(nb):
    nb.open()
    nb.run_all()


@pytest.fixture(scope="module")
def shared_page(lab, browser):
    nb = new_notebook(lab, browser, [WIDGET, "x = 1"], "reach")
    try:
        open_widget(nb)
        yield nb
    finally:
        nb.close()


@pytest.fixture(scope="module")
def notebook7(browser, tmp_path_factory):
    """The same notebook in Jupyter Notebook 7."""
    server = start_lab(
        tmp_path_factory.mktemp("nb7-root"), tmp_path_factory.mktemp("nb7-state"),
        app="notebook",
    )  # fmt: skip
    nb = new_notebook(server, browser, [WIDGET, "x = 1"], "reach7")
    try:
        open_widget(nb)
        yield nb
    finally:
        nb.close()
        server.stop()


def fresh(nb, request):
    nb.kernel(RESET)
    if nb.lab.app == "jupyterlab":
        make_room(nb)
    else:
        nb.page.set_viewport_size({"width": 1280, "height": 1900})
    nb.page.locator(".qw-canvas").first.wait_for(state="visible")
    return nb


@pytest.fixture
def reach_page(shared_page, request):
    failed = request.session.testsfailed
    yield fresh(shared_page, request)
    if request.session.testsfailed > failed:
        shared_page.screenshot(f"FAILED-{request.node.name}")
    else:
        assert kernel_value(shared_page, "w.errors.text") == ""


def focus_grid(nb):
    grid = nb.page.locator(".qw-canvas").first
    wait_until(lambda: grid.get_attribute("tabindex") == "0")
    grid.focus()
    assert nb.page.evaluate("() => document.activeElement.classList.contains('qw-canvas')")
    return grid


def live_text(nb) -> str:
    return nb.page.locator(".qw-root .qw-live").first.inner_text()


def press_and_check(nb, request):
    """Space, R, R, arrows and Enter on the focused grid: the kernel follows, the notebook
    does not change (no raw cell, no new cell, no cell moved)."""
    focus_grid(nb)
    before = nb.page.evaluate(_CELLS)
    assert before["mode"] == "command"  # where R would turn the cell into a raw cell

    nb.page.keyboard.press("Space")
    wait_until(lambda: kernel_value(nb, "w.simulation.total_steps") == "1")
    wait_until(lambda: live_text(nb).startswith("step 1: from (0,0) "))
    assert kernel_value(nb, "announce(w.simulation.last, w.world)") == live_text(nb)

    nb.page.keyboard.press("r")
    wait_until(lambda: kernel_value(nb, "w.running") == "True")
    nb.page.keyboard.press("R")
    wait_until(lambda: kernel_value(nb, "w.running") == "False")

    nb.kernel("w.reset_agent()")
    for key in ("ArrowDown", "ArrowRight", "ArrowRight", "ArrowDown"):  # first: on the agent
        nb.page.keyboard.press(key)
    wait_until(lambda: kernel_value(nb, "w._mouse.hover") == "(2, 1)")
    wait_until(lambda: live_text(nb).startswith("(2,1) empty: Q UP 0"))
    nb.page.keyboard.press("Enter")
    wait_until(lambda: kernel_value(nb, "w.world.cell(2, 1).name") == "WALL")
    wait_until(lambda: live_text(nb) == "(2,1) is now wall; what was learned is kept.")
    nb.page.keyboard.press("Enter")  # toggles back
    wait_until(lambda: kernel_value(nb, "w.world.cell(2, 1).name") == "EMPTY")

    after = nb.page.evaluate(_CELLS)
    assert after["cells"] == before["cells"]
    assert [kind for kind, _ in after["cells"]] == ["code", "code"]


def test_keys_on_the_grid_drive_the_widget_and_not_jupyterlab(reach_page, request):
    nb = reach_page
    nb.kernel("from qwidget.widget.announce import announce")
    press_and_check(nb, request)
    # The cursor is painted: a light frame inside the cell under it.
    grid = nb.page.locator(".qw-canvas").first
    size = int(kernel_value(nb, "w.painter.grid.cell_size"))
    nb.page.keyboard.press("ArrowUp")
    wait_until(lambda: kernel_value(nb, "w._mouse.hover") == "(2, 0)")
    wait_until(lambda: min(screen_rgb(grid, 2 * size + 2.5, 0.5 * size)) > 200)
    assert nb.page.locator(".qw-hover").first.inner_text().startswith("Cell (2,0)")
    save(nb.page.locator(".qw-root"), "reach-cursor")
    # Leaving the grid hides the cursor.
    nb.page.locator(".qw-step").focus()
    wait_until(lambda: kernel_value(nb, "w._mouse.hover") == "None")
    assert nb.console_errors == []


def test_a_click_on_the_grid_gives_it_the_keyboard(reach_page):
    nb = reach_page
    grid = nb.page.locator(".qw-canvas").first
    size = int(kernel_value(nb, "w.painter.grid.cell_size"))
    grid.click(position={"x": 3.5 * size, "y": 0.5 * size})  # the wall tool: a wall at (3,0)
    wait_until(lambda: kernel_value(nb, "w.world.cell(3, 0).name") == "WALL")
    assert nb.page.evaluate("() => document.activeElement.classList.contains('qw-canvas')")
    nb.page.keyboard.press("Space")
    wait_until(lambda: kernel_value(nb, "w.simulation.total_steps") == "1")


def test_with_manual_play_the_arrows_drive_the_agent(reach_page):
    nb = reach_page
    nb.kernel("w.manual = True")
    focus_grid(nb)
    nb.page.keyboard.press("ArrowRight")
    wait_until(lambda: kernel_value(nb, "w.simulation.position") == "(1, 0)")
    nb.page.keyboard.press("ArrowDown")
    wait_until(lambda: kernel_value(nb, "w.simulation.position") == "(1, 1)")
    assert kernel_value(nb, "w.simulation.total_steps") == "2"
    wait_until(lambda: live_text(nb).startswith("step 2: you moved DOWN from (1,0) to (1,1)"))
    assert kernel_value(nb, "w._mouse.hover") == "None"  # no cursor moved


def test_the_grid_and_the_controls_have_names(reach_page):
    nb = reach_page
    grid = focus_grid(nb)
    assert grid.get_attribute("role") == "application"
    assert grid.get_attribute("aria-label").startswith("Gridworld Simple, 5 by 5 cells. Keys:")
    live = nb.page.locator(".qw-root .qw-live").first
    assert live.get_attribute("aria-live") == "polite"
    sliders = nb.page.locator(".qw-root [role='slider']")
    names = [sliders.nth(i).get_attribute("aria-label") for i in range(sliders.count())]
    assert names[:4] == ["Learning rate α", "Discount factor γ", "Exploration rate ε",
                         "Speed, milliseconds per step"]  # fmt: skip
    assert None not in names
    assert (
        nb.page.locator(".qw-root .qw-preset select").get_attribute("aria-label") == "Environment"
    )
    # Every button, slider and input shows a tooltip (ipywidgets writes "null" when none).
    for css in ("qw-run", "qw-step", "qw-alpha", "qw-speed", "qw-view", "qw-episodes"):
        title = nb.page.locator(f".qw-root .{css}").first.evaluate(
            "(e) => e.getAttribute('title') || e.querySelector('[title]')?.getAttribute('title')"
        )
        assert title and title != "null", css


def test_axe_finds_no_serious_or_critical_violation_in_the_widget(reach_page):
    nb = reach_page
    nb.kernel("w.step(); w.show_policy = True")
    found = axe.violations(nb.page, ".qw-root")
    bad = [v for v in found if v["impact"] in ("serious", "critical")]
    assert not bad, axe.report(bad)


def test_notebook7_keys_stay_with_the_grid_and_axe_is_clean(notebook7, request):
    nb = fresh(notebook7, request)
    nb.kernel("from qwidget.widget.announce import announce")
    press_and_check(nb, request)
    bad = [v for v in axe.violations(nb.page, ".qw-root") if v["impact"] in ("serious", "critical")]
    assert not bad, axe.report(bad)
    save(nb.page.locator(".qw-root"), "reach-notebook7")
    errors = [e for e in nb.console_errors if "reading 'schema'" not in e]
    assert errors == []
