"""A teacher's exercise in JupyterLab: locked controls, the Reward tool, the student's rule.

Each test opens a notebook with its own seeded widget and checks the screen (the DOM, the
canvas's pixels) against the kernel. Screenshots go to tests/browser/artifacts/.
"""

from __future__ import annotations

import io

import numpy as np
from PIL import Image

from qwidget.engine.world import Cell
from qwidget.widget import scene

from .test_widget import corner, text_of
from .widget_page import close_to, grid, kernel_value, make_room, save, screen_rgb, wait_until

LOCKED = """\
import qwidget as qw
w = qw.QLearningWidget(preset="Simple", seed=0, controls=["gamma", "step", "tool"],
                       locked=["gamma", "tool"])
w"""

REWARD = """\
import qwidget as qw
w = qw.QLearningWidget(preset="Simple", seed=0)
w"""

STUDENT = """\
import numpy as np
import qwidget as qw

def my_q_update(q, s, a, r, s_next, terminated, alpha, gamma):
    target = r if terminated else r + gamma * np.min(q[s_next])  # min: a mistake
    return q[s, a] + alpha * (target - q[s, a])

w = qw.QLearningWidget(preset="Cliff", seed=0, update=my_q_update)
w.train(3)
w"""


def test_locked_controls_are_disabled_and_their_clicks_refused(notebook):
    nb = notebook([LOCKED])
    make_room(nb)
    canvas, page = grid(nb), nb.page
    size = int(kernel_value(nb, "w.painter.grid.cell_size"))
    # Shown: γ (disabled), Step, the tools (disabled); hidden: α, Run, Train, the rewards.
    gamma = page.locator(".qw-gamma")
    assert gamma.is_visible()
    assert "disabled" in (gamma.locator(".slider").first.get_attribute("class") or "") or (
        gamma.locator(".slider").first.get_attribute("disabled") is not None
    )
    assert page.locator(".qw-step").is_enabled()
    for hidden in (".qw-alpha", ".qw-run", ".qw-train", ".qw-reward-goal", ".qw-sweep"):
        assert not page.locator(hidden).first.is_visible()
    wall, pit = page.locator(".qw-tool-wall"), page.locator(".qw-tool-pit")
    assert wall.is_visible() and wall.is_disabled() and pit.is_disabled()
    # A click on a disabled tool does nothing; nor does a click on the grid.
    pit.click(force=True)
    canvas.click(position={"x": 2.5 * size, "y": 1.3 * size})
    wait_until(lambda: "locked" in text_of(nb, ".qw-status"))
    assert kernel_value(nb, "w.edit_tool, w.world.cell(2, 1).name") == "wall EMPTY"
    wait_until(
        lambda: close_to(screen_rgb(canvas, *corner(size, 2, 1)), scene.CELL_RGB[Cell.EMPTY])
    )
    # The γ slider does not move with the keyboard either; Python still sets it.
    gamma.locator(".noUi-handle, .slider-handle").first.click(force=True)
    page.keyboard.press("ArrowRight")
    page.wait_for_timeout(300)
    assert kernel_value(nb, "w.gamma") == "0.9"
    nb.kernel("w.gamma = 0.5; w.set_cell(2, 1, 'wall')")
    wait_until(lambda: "0.50" in gamma.inner_text())
    page.locator(".qw-step").click()
    wait_until(lambda: kernel_value(nb, "w.simulation.total_steps") == "1")
    save(page.locator(".qw-root"), "authoring-locked")
    assert kernel_value(nb, "len(w.errors.outputs)") == "0"


def _tag_pixels(canvas, size: int, x: int, y: int) -> list[tuple[int, int, int]]:
    """The screen's pixels in the bottom-right fifth of cell (x, y), where its tag goes."""
    image = Image.open(io.BytesIO(canvas.screenshot())).convert("RGB")
    box = (int((x + 0.55) * size), int((y + 0.72) * size), int((x + 1) * size) - 2,
           int((y + 1) * size) - 2)  # fmt: skip
    return [tuple(int(v) for v in p) for p in np.asarray(image.crop(box)).reshape(-1, 3)]


def test_the_reward_tool_changes_a_cells_reward_and_its_colour(notebook):
    nb = notebook([REWARD])
    make_room(nb)
    canvas, page = grid(nb), nb.page
    size = int(kernel_value(nb, "w.painter.grid.cell_size"))
    green = scene.REWARD_TEXT_RGB[1]
    assert not any(close_to(p, green, 40) for p in _tag_pixels(canvas, size, 2, 0))
    page.locator(".qw-tool-reward").click()
    field = page.locator(".qw-cell-reward input")
    field.fill("25")
    field.press("Enter")
    wait_until(lambda: kernel_value(nb, "w._ui.cell_reward.value") == "25.0")
    canvas.click(position={"x": 2.5 * size, "y": 0.5 * size})
    wait_until(lambda: kernel_value(nb, "w.world.cell_reward(2, 0)") == "25.0")
    assert kernel_value(nb, "w.world.cell(2, 0).name") == "EMPTY"
    wait_until(lambda: "(2,0) now pays +25" in text_of(nb, ".qw-status"))
    # The tag: dark, with "+25" in green, in the cell's bottom-right corner.
    wait_until(lambda: sum(close_to(p, green, 40) for p in _tag_pixels(canvas, size, 2, 0)) >= 5)
    dark = [p for p in _tag_pixels(canvas, size, 2, 0) if max(p) < 40]
    assert len(dark) >= 20
    canvas.hover(position={"x": 2.5 * size, "y": 0.5 * size})
    wait_until(lambda: "entering it pays +25" in text_of(nb, ".qw-hover"))
    save(canvas, "authoring-reward-tag")
    # The rewards' own fields: a new goal reward reaches the world; text is refused.
    goal = page.locator(".qw-reward-goal input")
    goal.fill("10")
    goal.press("Enter")
    wait_until(lambda: kernel_value(nb, "w.world.rewards.goal") == "10.0")
    save(page.locator(".qw-root"), "authoring-rewards")
    assert kernel_value(nb, "len(w.errors.outputs)") == "0"


def test_the_students_update_shows_beside_the_rules(notebook):
    nb = notebook([STUDENT])
    make_room(nb)
    page = nb.page
    grid(nb)
    for _ in range(3):
        page.locator(".qw-step").click()
    wait_until(lambda: kernel_value(nb, "w.simulation.total_steps") != "0")
    wait_until(lambda: "Your update" in text_of(nb, ".qw-qupdate"))
    steps = kernel_value(nb, "w.simulation.total_steps")
    wait_until(lambda: kernel_value(nb, "w.simulation.total_steps") == steps)
    mine, rule = kernel_value(
        nb,
        "qw.widget.panels.number(w.simulation.last.update.new_q), "
        "qw.widget.panels.number(w.simulation.last.update.rule_q)",
    ).split()
    wait_until(lambda: f"new Q(s,a) = {mine}" in text_of(nb, ".qw-qupdate"))
    shown = text_of(nb, ".qw-qupdate")
    assert f"the rule's: {rule}" in shown
    differs = kernel_value(nb, "w.simulation.last.update.differs") == "True"
    assert ("✗ differs" in shown) == differs and ("✓ the same" in shown) == (not differs)
    differences = kernel_value(nb, "w.simulation.learner.differences, w.simulation.learner.updates")
    count, total = differences.split()
    assert f"differed from the rule in {count} of {total} steps" in text_of(nb, ".qw-log")
    save(page.locator(".qw-root"), "authoring-student-update")
    # A function that raises: the step is undone and its line shows, escaped.
    nb.kernel(
        "def broken(q, s, a, r, s_next, terminated, alpha, gamma):\n"
        "    raise ValueError('<b>not bold</b>')\n"
        "w.update = broken"
    )
    page.locator(".qw-step").click()
    wait_until(lambda: "The step was undone" in text_of(nb, ".qw-qupdate"))
    shown = text_of(nb, ".qw-qupdate")
    assert "ValueError: <b>not bold</b>" in shown  # the text itself, not bold type
    assert "raise ValueError('<b>not bold</b>')" in shown
    assert page.locator(".qw-qupdate b", has_text="not bold").count() == 0
    assert kernel_value(nb, "w.simulation.total_steps") == steps
    save(page.locator(".qw-root"), "authoring-student-error")
    assert kernel_value(nb, "len(w.errors.outputs)") == "0"
