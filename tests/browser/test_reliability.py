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
    "and t.get_coro().__qualname__ == 'Runner._run' for t in gc.get_objects())"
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
    assert kernel_value(nb, "w._runner.task is None") == str(not running)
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


def test_the_widget_knows_whether_a_view_of_it_is_open(notebook):
    """ipywidgets counts the views a page shows; with none, a run pauses after idle_after."""
    nb = notebook([WIDGET])
    wait_until(lambda: kernel_value(nb, "w._view_count") == "1")
    nb.page.evaluate(
        """async () => {
            const app = window.jupyterapp, panel = app.shell.currentWidget;
            panel.content.activeCellIndex = 0;
            await app.commands.execute('notebook:create-output-view');
            app.shell.activateById(panel.id);
        }"""
    )
    wait_until(lambda: kernel_value(nb, "w._view_count") == "2")
    assert kernel_value(nb, "w._runner._watched()") == "True"
    nb.page.evaluate("() => window.jupyterapp.commands.execute('notebook:clear-all-cell-outputs')")
    wait_until(lambda: kernel_value(nb, "w._view_count") == "0")
    assert kernel_value(nb, "w._runner._watched()") == "False"


#: JupyterLab 4.6 keeps, per kernel id, the subshell it made for widget messages. A restart it
#: did not start itself (from another tab, the REST API, a hub) keeps the id, so after the
#: restart it sends widget messages to a subshell the new kernel does not have, which drops
#: them ("Unknown subshell_id" in the server log): the first click gets through, later ones
#: are lost. Not ours to fix; README.md says what hub admins should set.
# With JupyterLab's default settings, JupyterLab sent widget messages to the old kernel's
# subshell after a restart it did not start, and the new kernel dropped them (ipykernel#1557):
# this case failed until the widget gained its anywidget child (qwidget 1.0), and has passed
# since in every run here. Not strict, because the cause lies outside qwidget; the README's
# hub-admin setting (comms over the main shell) stays the advice, and the three other cases
# hold the loop to account.
STALE_SUBSHELL = pytest.mark.xfail(
    strict=False,
    raises=AssertionError,
    reason="JupyterLab may send widget messages to the old kernel's subshell after a restart it "
    "did not start; the new kernel drops them (https://github.com/ipython/ipykernel/issues/1557)",
)


@pytest.mark.parametrize(
    ("settings_notebook", "restarted_by"),
    [
        ("main-shell", "the page"),
        ("main-shell", "the server"),
        ("jupyterlab-defaults", "the page"),
        pytest.param("jupyterlab-defaults", "the server", marks=STALE_SUBSHELL),
    ],
    indirect=["settings_notebook"],
)
def test_a_kernel_restart_leaves_no_loop_running(settings_notebook, restarted_by):
    lab, notebook = settings_notebook
    nb = notebook([WIDGET])
    make_room(nb)
    nb.page.locator(".qw-run").click()
    wait_until(lambda: steps_shown(nb) >= 5)
    old_pid = int(kernel_value(nb, "__import__('os').getpid()"))
    if restarted_by == "the page":  # Kernel > Restart, without the dialog
        nb.page.evaluate(
            "() => window.jupyterapp.shell.currentWidget.sessionContext.session.kernel.restart()"
        )
    else:  # another tab, a script, a hub: the same kernel id, restarted behind the page's back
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


#: Record each click the kernel handles, and on which thread, in the same hold of the widget's
#: lock as the widget's own handler: ``handled`` is the order the widget saw them in.
COUNT_CLICKS = """\
import threading
from qwidget.widget.running import LOCK
handled = []
for name in ("run", "step", "reset_agent"):
    button = getattr(w._ui, name)
    def record(button, dispatch=button._click_handlers, name=name.replace("_", "-")):
        with LOCK:
            dispatch(button)
            handled.append((name, threading.current_thread().name))
    button._click_handlers = record"""


def in_order(done: list[str], made: list[str]) -> bool:
    """Whether ``done`` is ``made`` with some clicks left out, the rest in their order."""
    remaining = iter(made)
    return all(name in remaining for name in done)


def test_rapid_clicks_on_run_pause_and_step_leave_a_consistent_state(settings_notebook, request):
    _, notebook = settings_notebook
    settings = request.node.callspec.params["settings_notebook"]
    nb = notebook([WIDGET, COUNT_CLICKS, "import json"])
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
    handled = json.loads(kernel_value(nb, "json.dumps(handled)"))
    seen = [name for name, _ in handled]
    # Whatever order the clicks reached the kernel in, the widget did what they asked, one after
    # the other: its state is the one those clicks give in that order.
    assert kernel_value(nb, "w.running") == str(expected_running(seen))
    threads = {thread for _, thread in handled}
    for thread in threads:  # each thread handles its messages in the order they were sent
        assert in_order([name for name, by in handled if by == thread], clicks + burst), thread
    if settings == "main-shell":  # one channel: the order the clicks were made in
        assert seen == clicks + burst and threads == {"MainThread"}
    # With JupyterLab's defaults a page's widget messages reach the kernel on two threads (the
    # main shell, and the widget comm target's subshell once the comm uses it), so clicks on
    # different buttons may arrive out of order; README.md tells hub admins what to set.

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
