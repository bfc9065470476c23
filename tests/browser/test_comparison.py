"""ComparisonWidget in JupyterLab: two grids painted, Run moves both agents, the curve lines.

One notebook for the module (opening one takes ~10 s); every test checks the screen against
the kernel. Screenshots go to tests/browser/artifacts/comparison-*.png.
"""

from __future__ import annotations

import io
import math
import re

import pytest
from PIL import Image, ImageChops

from qwidget.engine.world import Cell
from qwidget.widget import scene
from qwidget.widget.comparison_curve import METHOD_COLOURS

from .harness import new_notebook, write_notebook
from .test_voila import serve_voila
from .widget_page import close_to, kernel_value, make_room, save, screen_rgb, wait_until

WIDGET = """\
import qwidget as qw
w = qw.ComparisonWidget(methods=("q-learning", "sarsa"), preset="CliffWalking", seed=0,
                        alpha=0.5, gamma=1.0, epsilon=0.1, speed=20)
w"""

RESET = "w.pause(); w.speed = 20; w.reset_all(); w.errors.clear()"

#: For Voilà: the widget as the notebook's last expression, nothing else.
ALONE = """\
import qwidget as qw
qw.ComparisonWidget(methods=("q-learning", "sarsa"), preset="CliffWalking", seed=0)"""


@pytest.fixture(scope="module")
def shared_page(lab, browser):
    nb = new_notebook(lab, browser, [WIDGET], "comparison")
    try:
        nb.open()
        nb.run_all()
        yield nb
    finally:
        nb.close()


@pytest.fixture
def page(shared_page, request):
    """The widget reset to a fresh seeded start; its two grids and their cell size."""
    nb = shared_page
    failed = request.session.testsfailed
    nb.kernel(RESET)
    make_room(nb)
    grids = nb.page.locator(".qw-compare .qw-canvas")
    wait_until(lambda: grids.count() == 2)
    size = int(kernel_value(nb, "w.painters[0].grid.cell_size"))
    yield nb, [grids.nth(0), grids.nth(1)], size
    if request.session.testsfailed > failed:
        nb.screenshot(f"FAILED-{request.node.name}")
    else:  # no callback may have failed quietly in the kernel
        assert kernel_value(nb, "w.errors.text") == ""


def corner(size: int, x: int, y: int) -> tuple[float, float]:
    """A pixel of cell (x, y) near its bottom-right corner: no triangle, glyph or agent."""
    return x * size + 0.88 * size, y * size + 0.88 * size


def shows_agent(element, size: int, x: int, y: int) -> bool:
    """Whether the agent's pale disc shows in cell (x, y): some point on a ring just inside
    the disc, outside the robot glyph, is near-white on screen."""
    image = Image.open(io.BytesIO(element.screenshot())).convert("RGB")
    cx, cy = (x + 0.5) * size, (y + 0.5) * size
    ring = 0.235 * size
    for step in range(16):
        angle = 2 * math.pi * step / 16
        rgb = image.getpixel((int(cx + ring * math.cos(angle)), int(cy + ring * math.sin(angle))))
        if min(rgb) > 200:
            return True
    return False


def picture(element) -> Image.Image:
    return Image.open(io.BytesIO(element.screenshot())).convert("RGB")


def position(nb, index: int) -> tuple[int, int]:
    x, y = kernel_value(nb, f"' '.join(map(str, w.simulations[{index}].position))").split()
    return int(x), int(y)


def test_two_grids_are_painted_with_the_agents_on_the_start(page):
    nb, grids, size = page
    for element in grids:
        wait_until(
            lambda e=element: close_to(
                screen_rgb(e, *corner(size, 0, 3)), scene.CELL_RGB[Cell.START]
            )
        )
        assert close_to(screen_rgb(element, *corner(size, 5, 3)), scene.CELL_RGB[Cell.PIT])
        assert close_to(screen_rgb(element, *corner(size, 11, 3)), scene.CELL_RGB[Cell.GOAL])
        assert shows_agent(element, size, 0, 3)
        assert not shows_agent(element, size, 6, 1)
    text = nb.page.locator(".qw-compare").inner_text()
    assert "Q-learning" in text and "Sarsa" in text and "side by side" in text
    assert text.count("Statistics".upper()) + text.count("Statistics") >= 2
    save(nb.page.locator(".qw-compare"), "comparison-initial")
    assert nb.console_errors == []


def test_clicking_run_moves_both_agents(page):
    nb, grids, size = page
    # Slow enough that the kernel answers between frames on a busy machine.
    nb.kernel("w.speed = 100")
    before = [picture(element) for element in grids]
    nb.page.locator(".qw-compare .qw-run").click()
    wait_until(lambda: "Pause" in nb.page.locator(".qw-compare .qw-run").inner_text())
    wait_until(lambda: int(kernel_value(nb, "min(s.total_steps for s in w.simulations)")) >= 5)
    nb.page.locator(".qw-compare .qw-run").click()
    wait_until(lambda: kernel_value(nb, "w.running") == "False")
    steps = kernel_value(nb, "[s.total_steps for s in w.simulations]")
    first, second = (int(n) for n in re.findall(r"\d+", steps))
    assert first == second >= 5  # one click drives both, step for step
    # Each grid shows its own agent where the kernel says it is, and the picture changed.
    for index, element in enumerate(grids):
        x, y = position(nb, index)
        wait_until(lambda e=element, x=x, y=y: shows_agent(e, size, x, y))
        assert ImageChops.difference(before[index], picture(element)).getbbox() is not None
    # The statistics of each grid show its own step count.
    stats = nb.page.locator(".qw-compare .qw-stats")
    for index in range(2):
        step = kernel_value(nb, f"w.simulations[{index}].step_in_episode")
        wait_until(lambda i=index, s=step: re.search(rf"\b{s}\s+Step", stats.nth(i).inner_text()))
    save(nb.page.locator(".qw-compare"), "comparison-after-run")


def test_train_and_repeat_draw_a_line_per_method_and_say_the_counts(page):
    nb, grids, size = page
    nb.kernel("w.train(200); w.repeat(runs=8, episodes=200)")
    line = nb.page.locator(".qw-compare-repeat-line")
    wait_until(lambda: "of 8 Sarsa runs" in line.inner_text())
    assert "of 8 Q-learning runs" in line.inner_text()
    summary = nb.page.locator(".qw-compare-summary-line").inner_text()
    assert summary.count("mean reward over the last 100 episodes") == 2
    assert "greedy path" in summary
    curve = nb.page.locator(".qw-compare-curve")
    image = picture(curve)
    colours = {tuple(int(c[i : i + 2], 16) for i in (1, 3, 5)) for c in METHOD_COLOURS[:2]}
    found = {colour: False for colour in colours}
    for px in range(image.width):
        for py in range(image.height):
            rgb = image.getpixel((px, py))
            for colour in colours:
                if close_to(rgb, colour, 12):
                    found[colour] = True
    assert all(found.values()), found  # a line in each method's colour
    save(nb.page.locator(".qw-compare"), "comparison-repeat")


def test_hovering_one_grid_reads_the_cell_in_both(page):
    nb, grids, size = page
    nb.kernel("w.train(50)")
    grids[0].hover(position={"x": 3.5 * size, "y": 2.5 * size})
    hovers = nb.page.locator(".qw-compare .qw-hover")
    for index in range(2):
        wait_until(lambda i=index: hovers.nth(i).inner_text().startswith("Cell (3,2)"))
    shown = [hovers.nth(i).inner_text() for i in range(2)]
    for index in range(2):
        values = kernel_value(
            nb,
            f"' '.join(f'{{v:.2f}}' for v in w.simulations[{index}].learner.q"
            "[w.world.state_of(3, 2)])",
        ).split()
        assert re.findall(r"-?\d+\.\d\d", shown[index]) == values
    # The hovered cell is outlined in the other grid too (white, on the overlay).
    edge = screen_rgb(grids[1], 3 * size + 2.5, 2 * size + 0.5 * size)
    assert min(edge) > 200, edge
    save(nb.page.locator(".qw-compare"), "comparison-hover")


@pytest.fixture(scope="module")
def comparison_voila(tmp_path_factory):
    """Voilà serving a notebook whose only output is a ComparisonWidget; yields its URL."""
    notebook = tmp_path_factory.mktemp("comparison-app") / "comparison.ipynb"
    write_notebook(notebook, [ALONE])
    yield from serve_voila(notebook, tmp_path_factory)


def test_voila_paints_both_grids_and_step_moves_both(browser, comparison_voila):
    page = browser.new_page(viewport={"width": 1280, "height": 1400}, device_scale_factor=1)
    page.set_default_timeout(60_000)
    errors: list[str] = []
    page.on("pageerror", lambda error: errors.append(str(error)))
    try:
        page.goto(comparison_voila)
        grids = page.locator(".qw-compare .qw-canvas")
        grids.first.wait_for(state="visible", timeout=90_000)
        wait_until(lambda: grids.count() == 2)
        width = grids.first.evaluate("c => c.getBoundingClientRect().width")
        size = round((width - 1) / 12)  # CliffWalking is 12 cells wide
        # Drawn while the notebook ran on the server, repainted once the page's canvas is
        # ready: not blank.
        for index in range(2):
            element = grids.nth(index)
            wait_until(
                lambda e=element: close_to(
                    screen_rgb(e, *corner(size, 11, 3)), scene.CELL_RGB[Cell.GOAL]
                ),
                timeout=30,
            )
            assert close_to(screen_rgb(element, *corner(size, 0, 3)), scene.CELL_RGB[Cell.START])
            assert shows_agent(element, size, 0, 3)
        assert "import qwidget" not in page.locator("body").inner_text()
        page.locator(".qw-compare .qw-step").click()
        stats = page.locator(".qw-compare .qw-stats")
        for index in range(2):
            wait_until(lambda i=index: re.search(r"\b1\s+Step", stats.nth(i).inner_text()))
        save(page.locator(".qw-compare"), "comparison-voila")
        assert not [e for e in errors if "setAttr" in e or "Uncaught" in e], errors
    finally:
        page.close()


def test_four_methods_show_four_grids_in_two_rows(notebook):
    nb = notebook(
        [
            "import qwidget as qw\n"
            "w = qw.ComparisonWidget(methods=('q-learning', 'sarsa', 'expected-sarsa', "
            "'double-q'), preset='CliffWalking', seed=0)\n"
            "w.train(100); w.repeat(runs=5, episodes=100)\n"
            "w"
        ]
    )
    make_room(nb)
    grids = nb.page.locator(".qw-compare .qw-canvas")
    wait_until(lambda: grids.count() == 4)
    size = int(kernel_value(nb, "w.painters[0].grid.cell_size"))
    boxes = [grids.nth(i).bounding_box() for i in range(4)]
    assert boxes[0]["y"] == boxes[1]["y"] < boxes[2]["y"] == boxes[3]["y"]  # two rows of two
    for index in range(4):
        element = grids.nth(index)
        wait_until(
            lambda e=element: close_to(
                screen_rgb(e, *corner(size, 11, 3)), scene.CELL_RGB[Cell.GOAL]
            )
        )
    line = nb.page.locator(".qw-compare-repeat-line")
    wait_until(lambda: "of 5 Double Q-learning runs" in line.inner_text())
    save(nb.page.locator(".qw-compare"), "comparison-four")
    assert kernel_value(nb, "w.errors.text") == ""
