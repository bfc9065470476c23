"""Back, the timeline and manual play, on screen in JupyterLab.

◀ Back must put the painted grid and the panels' text back to what they showed a step
earlier; the Manual toggle shows four arrow buttons that move the agent in the kernel, and
the Q-update panel then shows that move's update. Screenshots go to tests/browser/artifacts/.
"""

from __future__ import annotations

import io

import numpy as np
import pytest
from PIL import Image

from .harness import new_notebook
from .widget_page import grid, kernel_value, make_room, save, wait_until

WIDGET = """\
import qwidget as qw
w = qw.QLearningWidget(preset="Simple", seed=0, method="q-learning")
w.train(25)
w"""

RESET = "w.pause(); w.manual = False; w.method = 'q-learning'; w.reset_all(); w.train(25)"

#: The text panels that must come back with the grid.
PANELS = (".qw-stats", ".qw-choice", ".qw-qupdate", ".qw-log")


@pytest.fixture(scope="module")
def driving_page(lab, browser):
    nb = new_notebook(lab, browser, [WIDGET], "driving")
    try:
        nb.open()
        nb.run_all()
        yield nb
    finally:
        nb.close()


@pytest.fixture
def page(driving_page, request):
    nb = driving_page
    failed = request.session.testsfailed
    nb.kernel(RESET)
    make_room(nb)
    canvas = grid(nb)
    wait_until(lambda: "Step 0" in " ".join(panel_texts(nb)[".qw-stats"].split()))
    yield nb, canvas
    if request.session.testsfailed > failed:
        nb.screenshot(f"FAILED-{request.node.name}")
    else:
        assert kernel_value(nb, "w.errors.text") == ""


def image(canvas) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(canvas.screenshot())).convert("RGB"), dtype=int)


def panel_texts(nb) -> dict[str, str]:
    return {selector: nb.page.locator(selector).first.inner_text() for selector in PANELS}


def button(nb, css: str):
    return nb.page.locator(f"{css} button, button{css}").first


def click_step(nb) -> None:
    """Click Step and wait until the kernel has taken it."""
    steps = int(kernel_value(nb, "w.simulation.total_steps"))
    button(nb, ".qw-step").click()
    wait_until(lambda: int(kernel_value(nb, "w.simulation.total_steps")) == steps + 1)


def settled(nb, canvas) -> tuple[np.ndarray, dict[str, str]]:
    """The grid's pixels and the panels' text once two looks in a row agree."""
    looks = [(image(canvas), panel_texts(nb))]

    def same() -> bool:
        looks.append((image(canvas), panel_texts(nb)))
        (a, ta), (b, tb) = looks[-2:]
        return ta == tb and np.array_equal(a, b)

    wait_until(same, every=0.3)
    return looks[-1]


def test_back_restores_the_painted_grid_and_the_panels(page):
    nb, canvas = page
    for _ in range(3):
        click_step(nb)
    steps = int(kernel_value(nb, "w.simulation.total_steps"))
    where = kernel_value(nb, "w.simulation.position")
    before_pixels, before_text = settled(nb, canvas)
    save(nb.page.locator(".qw-root"), "driving-before-step")
    taken = 0
    while kernel_value(nb, "w.simulation.position") == where:  # until the agent has moved
        click_step(nb)
        taken += 1
        assert taken < 20
    after_pixels, after_text = settled(nb, canvas)
    assert after_text != before_text  # the steps showed something new
    assert (np.abs(after_pixels - before_pixels).max(axis=2) > 24).any()  # the agent moved

    back = button(nb, ".qw-back")
    for _ in range(taken):
        assert back.is_enabled()
        back.click()
        wait_until(lambda: "Back 1 step" in nb.page.locator(".qw-status").first.inner_text())
        nb.kernel("w.panels.say('')")
    wait_until(lambda: int(kernel_value(nb, "w.simulation.total_steps")) == steps)
    nb.kernel("w.panels.say('')")
    pixels, text = settled(nb, canvas)
    save(nb.page.locator(".qw-root"), "driving-after-back")
    assert text == before_text
    # The same cells repainted: equal up to a level or two of anti-aliasing at the edges.
    assert np.abs(pixels - before_pixels).max() <= 2
    assert nb.console_errors == []


def test_the_timeline_slider_shows_an_earlier_step(page):
    nb, canvas = page
    seen = []
    for _ in range(4):
        seen.append(settled(nb, canvas))
        click_step(nb)
    # seed 0 after 25 episodes: the episode under way is longer than four steps
    assert kernel_value(nb, "w.simulation.step_in_episode") == "4"
    handle = nb.page.locator(".qw-timeline .noUi-handle").first
    handle.focus()
    handle.press("ArrowLeft")
    handle.press("ArrowLeft")
    wait_until(lambda: kernel_value(nb, "w.simulation.step_in_episode") == "2")
    pixels, text = settled(nb, canvas)
    save(nb.page.locator(".qw-root"), "driving-timeline")
    assert text == seen[2][1]
    assert np.abs(pixels - seen[2][0]).max() <= 2
    assert "2 later steps kept" in nb.page.locator(".qw-where").first.inner_text()


def test_manual_arrows_move_the_agent_and_show_the_update(page):
    nb, canvas = page
    assert not nb.page.locator(".qw-arrow-right").first.is_visible()
    button(nb, ".qw-manual").click()
    wait_until(lambda: kernel_value(nb, "w.manual") == "True")
    assert not button(nb, ".qw-run").is_enabled()
    right = button(nb, ".qw-arrow-right")
    right.wait_for(state="visible")
    assert kernel_value(nb, "w.simulation.position") == "(0, 0)"
    right.click()
    wait_until(lambda: kernel_value(nb, "w.simulation.position") == "(1, 0)")
    new_q = kernel_value(nb, "f'{w.simulation.last.update.new_q:.3f}'")

    def shows_the_update() -> bool:
        update = nb.page.locator(".qw-qupdate").first.inner_text()
        return "RIGHT" in update and new_q in update

    wait_until(shows_the_update)
    assert "you chose RIGHT" in nb.page.locator(".qw-choice").first.inner_text()
    assert " you " in nb.page.locator(".qw-log").first.inner_text()
    button(nb, ".qw-arrow-down").click()
    wait_until(lambda: kernel_value(nb, "w.simulation.position") == "(1, 1)")
    settled(nb, canvas)
    save(nb.page.locator(".qw-root"), "driving-manual")


def test_manual_sarsa_says_the_update_waits(page):
    nb, canvas = page
    nb.kernel("w.method = 'sarsa'; w.manual = True")
    button(nb, ".qw-arrow-right").wait_for(state="visible")
    button(nb, ".qw-arrow-right").click()
    wait_until(
        lambda: "waits for your next move" in nb.page.locator(".qw-qupdate").first.inner_text()
    )
    button(nb, ".qw-arrow-down").click()
    wait_until(lambda: "previous move" in nb.page.locator(".qw-qupdate").first.inner_text())
    settled(nb, canvas)
    save(nb.page.locator(".qw-root"), "driving-manual-sarsa")
