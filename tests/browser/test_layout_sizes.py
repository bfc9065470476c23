"""The widget fits the screen it is on: at 1366x768 in JupyterLab with the file browser open,
Run, Step, the whole grid, Back with the timeline and the Q-update panel are on screen
together; at 1024x768 the panels go below the grid, Run, Step and the whole grid are on screen
together and nothing is cut off; at 1920x1080 and at 150 % zoom nothing is
cut off either. Screenshots: tests/browser/artifacts/layout-*.png.
"""

from __future__ import annotations

import pytest

from .harness import ARTIFACTS, NotebookPage, write_notebook
from .widget_page import kernel_value, wait_until

WIDGET = """\
import qwidget as qw
w = qw.QLearningWidget(preset="Simple", seed=0)
for _ in range(3): w.step()
w"""

# Bounding boxes [left, top, right, bottom] of what must be seen, of every card and control,
# and of the notebook's visible area; plus whether anything overflows the widget sideways.
_MEASURE = """() => {
    const box = (e) => { const r = e.getBoundingClientRect();
        return [r.left, r.top, r.right, r.bottom]; };
    const one = (s) => box(document.querySelector(s));
    const root = document.querySelector('.qw-root');
    const scroller = document.querySelector('.jp-WindowedPanel-outer')
        || document.querySelector('.jp-NotebookPanel-notebook');
    const parts = Array.from(root.querySelectorAll(
        '.qw-card, .qw-canvas, .qw-controls, .jupyter-button, .widget-slider, .widget-dropdown'))
        .filter((e) => e.offsetParent !== null).map(box);
    return {
        visible: box(scroller), viewport: [0, 0, window.innerWidth, window.innerHeight],
        root: box(root), run: one('.qw-run'), step: one('.qw-step'), grid: one('.qw-canvas'),
        update: one('.qw-qupdate'), back: one('.qw-back'), timeline: one('.qw-timeline'),
        controls: one('.qw-controls'), parts,
        overflow: root.scrollWidth - root.clientWidth,
        areaOverflow: root.parentElement.scrollWidth - root.parentElement.clientWidth,
    };
}"""


def shoot(nb, name, full_page=False) -> None:
    """What the screen shows (the viewport), as tests/browser/artifacts/NAME.png."""
    ARTIFACTS.mkdir(exist_ok=True)
    nb.page.screenshot(path=ARTIFACTS / f"{name}.png", full_page=full_page)


def inside(inner, outer, slack=1.0) -> bool:
    return (
        inner[0] >= outer[0] - slack
        and inner[1] >= outer[1] - slack
        and inner[2] <= outer[2] + slack
        and inner[3] <= outer[3] + slack
    )


def across(inner, outer, slack=1.0) -> bool:
    """Inside ``outer`` from left to right (what scrolling down cannot bring back)."""
    return inner[0] >= outer[0] - slack and inner[2] <= outer[2] + slack


def open_at(lab, browser, name, width, height, scale=1.0) -> NotebookPage:
    write_notebook(lab.root_dir / f"{name}.ipynb", [WIDGET])
    page = browser.new_page(viewport={"width": width, "height": height}, device_scale_factor=scale)
    page.set_default_timeout(30_000)
    nb = NotebookPage(lab, page, f"{name}.ipynb")
    nb.open()
    nb.run_all()
    nb.page.locator(".qw-canvas").first.wait_for(state="visible")
    return nb


def settle(nb) -> dict:
    """Wait until the widget was fitted to the room it has now, scroll its controls to the
    top of the notebook, and measure."""

    def width() -> int:  # of the output area the widget sits in
        script = "(e) => e.parentElement.getBoundingClientRect().width"
        return round(nb.page.locator(".qw-root").first.evaluate(script))

    wait_until(lambda: kernel_value(nb, "w._reach.width") == str(width()))
    wait_until(
        lambda: (
            kernel_value(nb, "w.painter.canvas.width")
            == str(round(nb.page.locator(".qw-canvas").first.bounding_box()["width"]))
        )
    )
    nb.page.locator(".qw-controls").first.evaluate("(e) => e.scrollIntoView({block: 'start'})")
    nb.page.wait_for_timeout(300)  # let the scroll land before measuring
    return nb.page.evaluate(_MEASURE)


def assert_nothing_cut_off(found):
    assert found["overflow"] <= 1 and found["areaOverflow"] <= 1, found
    room = [max(found["visible"][0], found["root"][0]), 0, found["root"][2], 0]
    for part in found["parts"]:
        assert across(part, room) and across(part, found["viewport"]), (part, room)


def on_screen(found) -> list[float]:
    """What the notebook shows without scrolling: its visible area within the viewport."""
    view = [max(a, b) for a, b in zip(found["visible"][:2], found["viewport"][:2], strict=True)]
    view += [min(a, b) for a, b in zip(found["visible"][2:], found["viewport"][2:], strict=True)]
    return view


def assert_on_screen(found, *names):
    view = on_screen(found)
    for name in names:
        assert inside(found[name], view), (name, found[name], view)


def assert_run_grid_and_update_together(found):
    assert_on_screen(found, "run", "step", "grid", "update")


@pytest.fixture(scope="module")
def sized_page(lab, browser):
    nb = open_at(lab, browser, "sizes", 1920, 1080)
    try:
        yield nb
    finally:
        nb.close()


def test_1920x1080_keeps_the_full_size_grid_beside_the_panels(sized_page):
    nb = sized_page
    found = settle(nb)
    assert kernel_value(nb, "w.painter.grid.cell_size") == "88"
    assert_nothing_cut_off(found)
    assert_run_grid_and_update_together(found)
    assert found["update"][0] > found["grid"][2]  # beside the grid
    shoot(nb, "layout-1920x1080")


def test_1366x768_with_the_file_browser_open_shows_run_grid_and_update_together(sized_page):
    nb = sized_page
    assert nb.page.evaluate("() => !window.jupyterapp.shell.leftCollapsed")
    nb.page.set_viewport_size({"width": 1366, "height": 768})
    found = settle(nb)
    assert_nothing_cut_off(found)
    assert_run_grid_and_update_together(found)
    # The compact controls leave room for Back and the timeline under the grid, on screen too.
    assert_on_screen(found, "back", "timeline")
    assert found["back"][1] >= found["grid"][3] - 1
    assert found["update"][0] > found["grid"][2]
    shoot(nb, "layout-1366x768")
    assert kernel_value(nb, "w.errors.text") == ""


def test_1024x768_stacks_the_panels_and_cuts_nothing_off(sized_page):
    nb = sized_page
    nb.page.set_viewport_size({"width": 1024, "height": 768})
    found = settle(nb)
    assert_nothing_cut_off(found)
    assert found["update"][1] > found["grid"][3]  # below the grid
    # The compact controls take few enough rows that Run, Step and the whole grid are on
    # screen together (the Q-update panel comes next, first under the grid).
    assert_on_screen(found, "run", "step", "grid")
    shoot(nb, "layout-1024x768")
    shoot(nb, "layout-1024x768-whole", full_page=True)


def test_150_percent_zoom_on_1920x1080_cuts_nothing_off(lab, browser):
    nb = open_at(lab, browser, "zoom", 1280, 720, scale=1.5)  # 1920x1080 device pixels
    try:
        found = settle(nb)
        assert_nothing_cut_off(found)
        assert inside(found["run"], found["viewport"]) and inside(found["step"], found["viewport"])
        shoot(nb, "layout-1920x1080-zoom150")
        assert kernel_value(nb, "w.errors.text") == ""
    finally:
        nb.close()
