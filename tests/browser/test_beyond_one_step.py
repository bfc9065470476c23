"""The rules beyond one step on screen in JupyterLab: the Algorithm menu and its sliders, the
traces view after some Sarsa(λ) steps, a Dyna step's panel and the pairs it planned from
outlined on the grid, and BlockingMaze's countdown and moving wall.

Each test drives the widget through its controls and checks the composited canvas pixels and
the panels' text against the kernel. Screenshots go to tests/browser/artifacts/.
"""

from __future__ import annotations

import io

import pytest
from PIL import Image

from qwidget.engine.agents import ALL_METHODS
from qwidget.engine.world import Cell
from qwidget.widget import beyond, scene

from .harness import new_notebook
from .widget_page import close_to, grid, kernel_value, make_room, save, wait_for_rgb, wait_until

WIDGET = """\
import qwidget as qw
w = qw.QLearningWidget(preset="DynaMaze", seed=0, gamma=0.95, epsilon=0.1, speed=0)
w"""

#: What the tests ask the kernel, defined once in the notebook's second cell.
HELPERS = """\
import numpy as np
from qwidget.engine.world import MOVES
from qwidget.widget import beyond, scene


def inside(state, action):
    # A pixel inside the triangle, a little off its axis: the path runs along the axis.
    g, d = w.painter.grid, np.array(MOVES[action])
    return tuple(int(v) for v in g.centres[state] + (0.22 * d + 0.08 * d[::-1]) * g.cell_size)


def traced_pair():
    # The pair with the largest trace outside the agent's cell (the agent covers its own).
    traces = w.simulation.learner.traces
    traces[w.simulation.state] = 0
    return divmod(int(traces.argmax()), 4)"""

RESET = """\
w.pause(); w.view = "q"; w.method = "q-learning"
if w.preset != "DynaMaze": w.preset = "DynaMaze"
w.reset_all(); w.errors.clear()"""


@pytest.fixture(scope="module")
def beyond_page(lab, browser):
    nb = new_notebook(lab, browser, [WIDGET, HELPERS], "beyond")
    try:
        nb.open()
        nb.run_all()
        yield nb
    finally:
        nb.close()


@pytest.fixture
def page(beyond_page, request):
    """The widget on the Dyna maze with Q-learning, everything reset; its canvas."""
    nb = beyond_page
    failed = request.session.testsfailed
    nb.kernel(RESET)
    make_room(nb)
    canvas = grid(nb)
    yield nb, canvas
    if request.session.testsfailed > failed:
        nb.screenshot(f"FAILED-{request.node.name}")
    else:
        assert kernel_value(nb, "''.join(o.get('text', '') for o in w.errors.outputs)") == ""


def image(canvas) -> Image.Image:
    return Image.open(io.BytesIO(canvas.screenshot())).convert("RGB")


def text_of(nb, selector: str) -> str:
    return nb.page.locator(selector).first.inner_text()


def choose(nb, selector: str, label: str, trait: str, value: str) -> None:
    nb.page.locator(f"{selector} select").select_option(label=label)
    wait_until(lambda: kernel_value(nb, trait) == value)


def in_triangle(nb, state: int, action: int) -> tuple[int, int]:
    """A pixel inside the triangle of ``(state, action)`` (see ``inside`` in HELPERS)."""
    x, y = kernel_value(nb, f"inside({state}, {action})").strip("()").split(", ")
    return int(x), int(y)


def kernel_rgb(nb, expression: str) -> tuple[int, int, int]:
    return tuple(int(v) for v in kernel_value(nb, expression).strip("()").split(", "))


def visible(nb, css: str) -> bool:
    return nb.page.locator(css).first.is_visible()


def test_the_traces_view_shows_the_eligibility_of_a_sarsa_lambda_run(page):
    nb, canvas = page
    assert not visible(nb, ".qw-lambda")  # Q-learning: no λ to set
    choose(nb, ".qw-method", ALL_METHODS["sarsa-lambda"], "w.method", "sarsa-lambda")
    wait_until(lambda: visible(nb, ".qw-lambda"))
    assert not visible(nb, ".qw-n-step") and not visible(nb, ".qw-planning-steps")
    for step in range(1, 13):
        nb.page.locator(".qw-step").click()
        wait_until(lambda step=step: kernel_value(nb, "w.simulation.total_steps") == str(step))
    wait_until(lambda: "applied to" in text_of(nb, ".qw-qupdate"))
    update = kernel_value(nb, "w.simulation.last.update.pairs_updated")
    assert f"applied to {update} pairs (largest trace 1.0)" in text_of(nb, ".qw-qupdate")
    # A pair with a trace, away from the agent (drawn over its own cell).
    state, action = kernel_value(nb, "traced_pair()").strip("()").split(", ")
    assert float(kernel_value(nb, f"w.simulation.learner.traces[{state}, {action}]")) > 0.1
    lit = in_triangle(nb, int(state), int(action))
    dark_state = kernel_value(nb, "int(w.world.state_of(8, 5))")  # the far corner
    dark = in_triangle(nb, int(dark_state), 0)
    assert kernel_value(nb, f"w.simulation.learner.traces[{dark_state}, 0]") == "0.0"
    save(nb.page.locator(".qw-root"), "beyond-sarsa-lambda-q-view")
    q_view = image(canvas)

    choose(nb, ".qw-view", "traces (eligibility)", "w.view", "traces")
    wanted = kernel_rgb(
        nb,
        f"tuple(int(v) for v in w._picture().colour(w._picture().values, 1.0)[{state}, {action}])",
    )
    wait_for_rgb(canvas, *lit, wanted)
    traces = image(canvas)
    assert not close_to(traces.getpixel(lit), q_view.getpixel(lit), 30)  # differs from Q there
    assert close_to(traces.getpixel(dark), beyond.TRACE_STOPS[0][1])  # no trace: dark
    assert sum(traces.getpixel(lit)) > sum(traces.getpixel(dark)) + 200
    active = kernel_value(nb, "w.simulation.learner.active_traces")
    wait_until(lambda: f"{active} pairs with a trace" in text_of(nb, ".qw-note-line"))
    assert "eligibility trace" in text_of(nb, ".qw-legend-box")
    save(nb.page.locator(".qw-root"), "beyond-traces-view")

    choose(nb, ".qw-method", ALL_METHODS["q-learning"], "w.method", "q-learning")
    wait_until(lambda: "keeps no eligibility traces" in text_of(nb, ".qw-note-line"))
    assert "No traces" in text_of(nb, ".qw-legend-box")
    assert not visible(nb, ".qw-lambda")
    assert nb.console_errors == []


def planned_pixels(picture: Image.Image, tolerance: int = 40) -> int:
    """How many pixels have the colour of the planning outline."""
    wanted = beyond.PLANNED_RGB
    return sum(
        1
        for pixel in picture.get_flattened_data()
        if all(abs(a - b) <= tolerance for a, b in zip(pixel, wanted, strict=True))
    )


def test_a_dyna_step_says_what_it_planned_and_outlines_those_pairs(page):
    nb, canvas = page
    choose(nb, ".qw-method", ALL_METHODS["dyna-q"], "w.method", "dyna-q")
    wait_until(lambda: visible(nb, ".qw-planning-steps"))
    assert not visible(nb, ".qw-kappa") and not visible(nb, ".qw-lambda")
    nb.kernel("w.planning_steps = 20; w.alpha = 0.5; w.train(3)")  # a model with the goal in it
    before = image(canvas)
    assert planned_pixels(before) == 0
    nb.page.locator(".qw-step").click()
    wait_until(lambda: "20 planning updates" in text_of(nb, ".qw-qupdate"))
    said = kernel_value(nb, "beyond.planning_sentence(w.simulation.last.update, w.world)")
    assert said in " ".join(text_of(nb, ".qw-qupdate").split())
    assert "outlined: the pairs planned from" in text_of(nb, ".qw-formula-line")
    wait_until(lambda: planned_pixels(image(canvas)) > 30)
    flashed = image(canvas)
    # The outlines lie on the planned pairs' cells.
    pairs = kernel_value(nb, "beyond.planned_pairs(w.simulation).tolist()")
    cells = {int(s) for s, _ in (p.split(", ") for p in pairs.strip("[]").split("], ["))}
    size = int(kernel_value(nb, "w.painter.grid.cell_size"))
    cols = int(kernel_value(nb, "w.world.cols"))
    for x in range(0, flashed.width - 1, 2):
        for y in range(0, flashed.height - 1, 2):
            pixel = flashed.getpixel((x, y))
            if close_to(pixel, beyond.PLANNED_RGB, 20):
                near = {(y // size) * cols + x // size for x, y in ((x - 2, y - 2), (x + 2, y + 2))}
                assert near & cells, (x, y)
    save(nb.page.locator(".qw-root"), "beyond-dyna-step")

    nb.kernel("w.method = 'q-learning'")
    nb.page.locator(".qw-step").click()
    wait_until(lambda: kernel_value(nb, "w.simulation.total_steps") == "1")
    wait_until(lambda: planned_pixels(image(canvas)) == 0)
    assert nb.console_errors == []


def test_blocking_maze_counts_down_and_repaints_when_the_wall_moves(page):
    nb, canvas = page
    nb.page.locator(".qw-preset select").select_option(label="BlockingMaze (9×6)")
    wait_until(lambda: kernel_value(nb, "w.preset") == "BlockingMaze")
    wait_until(lambda: "moves at step 1,000, in 1,000 steps" in text_of(nb, ".qw-stats"))
    size = int(kernel_value(nb, "w.painter.grid.cell_size"))
    # The wall's left end (0, 3) is a wall before the change and the gap after it; a corner
    # of the cell, clear of the wall's glyph.
    gap = (int(0.12 * size), int(3.12 * size))
    wall_rgb = scene.CELL_RGB[Cell.WALL]
    wait_for_rgb(canvas, *gap, wall_rgb)
    save(nb.page.locator(".qw-root"), "beyond-blocking-before")
    nb.kernel("while w.simulation.total_steps < 998: w.simulation.step()\nw.step()")
    wait_until(lambda: "in 1 step" in text_of(nb, ".qw-stats"))
    nb.page.locator(".qw-step").click()
    wait_until(lambda: "moved at step 1,000" in text_of(nb, ".qw-stats"))
    wait_until(lambda: not close_to(image(canvas).getpixel(gap), wall_rgb, 10))
    assert "map changed" in text_of(nb, ".qw-log")
    nb.kernel("w.train(5)")
    wait_until(lambda: kernel_value(nb, "len(beyond.change_episodes(w.simulation))") == "1")
    save(nb.page.locator(".qw-root"), "beyond-blocking-after")
    assert nb.console_errors == []
