"""A classroom's worth of rough handling, in JupyterLab in headless Chromium.

Reload the page while the agent runs, open a second view of the widget, restart the kernel
under a running widget, and click Run, Pause and Step faster than the kernel answers. Each
test checks what a student would see (painted cells, moving counters, button labels) and
asks the kernel whether its state agrees.
"""

from __future__ import annotations

import json
import os
import re
import urllib.request

import pytest

from qwidget.engine.world import Cell
from qwidget.widget import scene

from .widget_page import close_to, grid, kernel_value, make_room, screen_rgb, wait_for_rgb
from .widget_page import wait_until as _wait_until

WIDGET = """\
import asyncio, gc
import qwidget as qw
w = qw.QLearningWidget(preset="Simple", seed=0, speed=30)
w"""

#: Live run loops in the kernel, on any thread's event loop: JupyterLab sends widget
#: messages on a kernel subshell (a thread with a loop of its own), cells run in the main one.
LOOPS = (
    "sum(isinstance(t, asyncio.Task) and not t.done() "
    "and t.get_coro().__qualname__ == 'QLearningWidget._loop' for t in gc.get_objects())"
)
ERRORS = "''.join(o.get('text', '') for o in w.errors.outputs)"


def wait_until(condition, timeout: float = 20):
    return _wait_until(condition, timeout)


def corner(size: int, x: int, y: int) -> tuple[float, float]:
    """A pixel of cell (x, y) near its bottom-right corner: only the cell's own colour."""
    return x * size + 0.88 * size, y * size + 0.88 * size


def text_of(nb, selector: str, index: int = 0) -> str:
    return nb.page.locator(selector).nth(index).inner_text()


def steps_shown(nb, index: int = 0) -> int:
    """'steps in all N' as the page's statistics panel shows it."""
    found = re.search(r"steps in all\s+(\d+)", text_of(nb, ".qw-stats", index))
    return int(found.group(1)) if found else -1


def assert_painted(canvas, size: int, fresh: bool = True) -> None:
    """The grid shows its cells, not a blank canvas: the goal (which never shows values), and
    on a fresh grid the start and an empty cell (once learning starts they are tinted)."""
    wait_for_rgb(canvas, *corner(size, 4, 4), scene.CELL_RGB[Cell.GOAL])
    if fresh:
        assert close_to(screen_rgb(canvas, *corner(size, 0, 0)), scene.CELL_RGB[Cell.START])
        assert close_to(screen_rgb(canvas, *corner(size, 2, 2)), scene.CELL_RGB[Cell.EMPTY])


def assert_consistent(nb) -> None:
    """The kernel's widget: no failed callback, and one run loop exactly when running."""
    errors = nb.kernel(f"print({ERRORS})").strip()
    assert errors == "", errors
    running = kernel_value(nb, "w.running") == "True"
    assert int(kernel_value(nb, LOOPS)) == (1 if running else 0)
    assert kernel_value(nb, "w._task is None") == str(not running)
    label = "Pause" if running else "Run"
    wait_until(lambda: label in text_of(nb, ".qw-run"))


def test_a_reload_while_running_repaints_and_keeps_updating(notebook):
    nb = notebook([WIDGET])
    make_room(nb)
    size = int(kernel_value(nb, "w.painter.grid.cell_size"))
    assert_painted(grid(nb), size)
    nb.page.locator(".qw-run").click()
    wait_until(lambda: steps_shown(nb) >= 5)

    nb.reload()  # the agent keeps running in the kernel meanwhile
    make_room(nb)
    assert_painted(grid(nb), size, fresh=False)
    first = wait_until(lambda: steps_shown(nb) > 0 and steps_shown(nb))
    wait_until(lambda: steps_shown(nb) > first + 5)  # the reloaded page keeps updating
    assert kernel_value(nb, "w.running") == "True"
    assert_consistent(nb)

    nb.page.locator(".qw-run").click()  # Pause, on the reloaded page
    wait_until(lambda: kernel_value(nb, "w.running") == "False")
    stopped = steps_shown(nb)
    nb.page.wait_for_timeout(600)
    assert steps_shown(nb) == stopped == int(kernel_value(nb, "w.simulation.total_steps"))
    assert_consistent(nb)
    assert not [e for e in nb.console_errors if "setAttr" in e], nb.console_errors


def test_a_second_view_of_the_widget_paints_and_follows(notebook):
    nb = notebook([WIDGET])
    make_room(nb)
    size = int(kernel_value(nb, "w.painter.grid.cell_size"))
    nb.page.evaluate(
        """async () => {
            const app = window.jupyterapp, panel = app.shell.currentWidget;
            panel.content.activeCellIndex = 0;
            await app.commands.execute('notebook:create-output-view');
            app.shell.activateById(panel.id);  // the kernel helpers talk to the current tab
        }"""
    )
    wait_until(lambda: nb.page.locator(".qw-canvas").count() == 2)
    nb.wait_for_idle()
    canvases = [nb.page.locator(".qw-canvas").nth(i) for i in range(2)]
    for canvas in canvases:
        canvas.wait_for(state="visible")
        assert_painted(canvas, size)
    # A change in the kernel reaches both views, the counters too.
    nb.kernel("w.set_cell(2, 1, 'wall'); w.step(); w.step()")
    for index, canvas in enumerate(canvases):
        wait_for_rgb(canvas, *corner(size, 2, 1), scene.CELL_RGB[Cell.WALL])
        wait_until(lambda index=index: steps_shown(nb, index) == 2)
    assert_consistent(nb)
    assert not [e for e in nb.console_errors if "setAttr" in e], nb.console_errors


def test_a_kernel_restart_leaves_no_loop_running(notebook, lab):
    nb = notebook([WIDGET])
    make_room(nb)
    nb.page.locator(".qw-run").click()
    wait_until(lambda: steps_shown(nb) >= 5)
    old_pid = int(kernel_value(nb, "__import__('os').getpid()"))
    session = next(s for s in lab.api("GET", "/api/sessions") if s["path"] == nb.name)
    lab.api("POST", f"/api/kernels/{session['kernel']['id']}/restart")
    nb.wait_for_idle()

    def gone(pid: int) -> bool:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return True
        return False

    wait_until(lambda: gone(old_pid))  # the process that ran the loop no longer exists

    def new_pid() -> int | None:
        # The page reconnects to the restarted kernel in its own time; a request sent while
        # it does may get no answer, so ask again until the new process answers.
        try:
            return int(nb.kernel("print(__import__('os').getpid())", timeout=5).strip())
        except Exception:
            return None

    assert wait_until(new_pid, timeout=60) != old_pid
    assert kernel_value(nb, "'w' in globals()") == "False"
    # What the page still shows of the old widget has stopped moving.
    if nb.page.locator(".qw-stats").count():
        shown = text_of(nb, ".qw-stats")
        nb.page.wait_for_timeout(1000)
        assert text_of(nb, ".qw-stats") == shown

    # Running the notebook again gives a fresh widget that paints and runs one loop.
    nb.run_all()
    make_room(nb)
    size = int(kernel_value(nb, "w.painter.grid.cell_size"))
    assert_painted(grid(nb), size)
    wait_until(lambda: nb.page.locator(".qw-run").count() == 1)  # the old view is gone
    nb.page.locator(".qw-run").click()
    wait_until(lambda: steps_shown(nb) >= 3)
    assert_consistent(nb)
    nb.page.locator(".qw-run").click()
    wait_until(lambda: kernel_value(nb, "w.running") == "False")


def expected_running(clicks: list[str]) -> bool:
    running = False
    for name in clicks:
        if name == "run":
            running = not running
        elif name == "step":
            running = False  # Step pauses, then steps
    return running


def set_lab_setting(lab, plugin: str, raw: str) -> None:
    """Save a user setting of JupyterLab (it applies to pages opened afterwards)."""
    request = urllib.request.Request(
        f"{lab.url}/lab/api/settings/{plugin}",
        data=json.dumps({"raw": raw}).encode(),
        method="PUT",
        headers={"Authorization": f"token {lab.token}", "Content-Type": "application/json"},
    )
    urllib.request.urlopen(request, timeout=10).close()


@pytest.fixture(params=["disabled", "perCommTarget"])
def comms(request, lab):
    """How JupyterLab sends widget messages: on the main shell (``make lessons`` sets this),
    or on a kernel subshell, a thread of its own (JupyterLab 4.6's default)."""
    plugin = "@jupyterlab/apputils-extension:kernels-settings"
    set_lab_setting(lab, plugin, json.dumps({"commsOverSubshells": request.param}))
    yield request.param
    set_lab_setting(lab, plugin, "{}")


COUNT_CLICKS = """\
handled = []
for name in ("run", "step", "reset_agent"):
    getattr(w.controls, name).on_click(lambda _, name=name: handled.append(name))"""


def test_rapid_clicks_on_run_pause_and_step_leave_a_consistent_state(notebook, comms):
    nb = notebook([WIDGET, COUNT_CLICKS])
    make_room(nb)
    nb.kernel("w.speed = 0")  # the fastest speed: the loop is busy when the clicks arrive
    pattern = ["run", "step", "run", "run", "step", "step", "run", "reset-agent", "run"]

    def settle(count: int) -> None:
        """Wait until the kernel has handled ``count`` clicks in all."""
        wait_until(lambda: int(kernel_value(nb, "len(handled)")) == count)

    # As fast as Playwright clicks, each click waiting for the button to be there.
    clicks = pattern * 2
    for name in clicks:
        nb.page.locator(f".qw-{name}").click()
    settle(len(clicks))
    assert_consistent(nb)

    # Faster than any hand: one burst of clicks from the page, queued before the kernel
    # has answered the first.
    burst = pattern * 4 + ["run"]
    nb.page.evaluate(
        "(names) => { for (const name of names) document.querySelector('.qw-' + name).click(); }",
        burst,
    )
    settle(len(clicks) + len(burst))
    assert_consistent(nb)
    if comms == "disabled":  # one shell: the clicks are handled in the order they were made
        assert kernel_value(nb, "w.running") == str(expected_running(clicks + burst))

    if kernel_value(nb, "w.running") == "True":
        nb.page.locator(".qw-run").click()
        wait_until(lambda: kernel_value(nb, "w.running") == "False")
    # Paused: nothing moves, and the page shows the kernel's numbers.
    total = kernel_value(nb, "w.simulation.total_steps")
    nb.page.wait_for_timeout(600)
    assert kernel_value(nb, "w.simulation.total_steps") == total
    wait_until(lambda: str(steps_shown(nb)) == total)
    assert_consistent(nb)
    # And it still works: one more Step is one more step, on the screen too.
    nb.page.locator(".qw-step").click()
    wait_until(lambda: steps_shown(nb) == int(total) + 1)
    size = int(kernel_value(nb, "w.painter.grid.cell_size"))
    assert_painted(grid(nb), size, fresh=False)
