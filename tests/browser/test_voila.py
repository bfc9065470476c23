"""The widget alone, served by Voilà (``make app``), as a teacher projects it.

Voilà runs ``notebooks/app.ipynb`` on the server and sends only its outputs. A canvas drawn
while the notebook ran arrives blank; the widget must repaint when the page's canvas is
ready. The test opens the page in Chromium, checks the grid is painted, clicks Step and
checks the panels follow.
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from collections.abc import Iterator
from pathlib import Path

import pytest

from qwidget.engine.world import Cell
from qwidget.widget import scene

from .widget_page import close_to, screen_rgb, wait_for_rgb, wait_until

APP = Path(__file__).parents[2] / "notebooks" / "app.ipynb"


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


@pytest.fixture(scope="module")
def voila(tmp_path_factory) -> Iterator[str]:
    """``voila app.ipynb`` from a temporary copy, on 127.0.0.1; yields its URL."""
    yield from serve_voila(APP, tmp_path_factory)


def serve_voila(notebook: Path, tmp_path_factory) -> Iterator[str]:
    """Serve a temporary copy of ``notebook`` with Voilà on 127.0.0.1; yield its URL, then stop
    the server (for a module-scoped fixture: ``yield from serve_voila(path, factory)``)."""
    root, state = tmp_path_factory.mktemp("voila-root"), tmp_path_factory.mktemp("voila-state")
    shutil.copy(notebook, root / "app.ipynb")
    port = free_port()
    env = {
        **os.environ,
        "JUPYTER_CONFIG_DIR": str(state / "config"),
        "JUPYTER_RUNTIME_DIR": str(state / "runtime"),
    }
    command = [
        sys.executable, "-m", "voila", "app.ipynb", "--no-browser", f"--port={port}",
        "--Voila.ip=127.0.0.1",
    ]  # fmt: skip
    log_path = state / "voila.log"
    with log_path.open("wb") as log:
        process = subprocess.Popen(
            command, cwd=root, env=env, stdout=log, stderr=subprocess.STDOUT,
            start_new_session=True,
        )  # fmt: skip
    url = f"http://127.0.0.1:{port}/"
    try:
        deadline = time.monotonic() + 60
        while True:
            if process.poll() is not None:
                raise RuntimeError(
                    f"voila exited with {process.returncode}:\n{log_path.read_text()}"
                )
            try:
                # A HEAD-like probe of a static file: the page itself would start a kernel.
                urllib.request.urlopen(url + "voila/static/voila.js", timeout=5).close()
                break
            except urllib.error.HTTPError:
                break  # it answers
            except (urllib.error.URLError, ConnectionError):
                if time.monotonic() > deadline:
                    raise RuntimeError(f"voila did not answer:\n{log_path.read_text()}") from None
                time.sleep(0.25)
        yield url
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGTERM)
            try:
                process.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(process.pid, signal.SIGKILL)
                process.wait()


@pytest.fixture
def page(browser, voila):
    page = browser.new_page(viewport={"width": 1280, "height": 1600}, device_scale_factor=1)
    page.set_default_timeout(60_000)
    errors: list[str] = []
    page.on("pageerror", lambda error: errors.append(str(error)))
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.goto(voila)
    yield page, errors
    page.close()


def corner(size: int, x: int, y: int) -> tuple[float, float]:
    """A pixel of cell (x, y) near its bottom-right corner: only the cell's own colour."""
    return x * size + 0.88 * size, y * size + 0.88 * size


def test_voila_shows_a_painted_grid_that_answers_step(page):
    page, errors = page
    canvas = page.locator(".qw-canvas").first
    canvas.wait_for(state="visible", timeout=90_000)
    width = canvas.evaluate("c => c.getBoundingClientRect().width")
    size = round((width - 1) / 5)  # the Simple grid is 5 cells wide
    # Painted, not blank: the goal, the start and an empty cell in their colours.
    wait_for_rgb(canvas, *corner(size, 4, 4), scene.CELL_RGB[Cell.GOAL], timeout=30)
    assert close_to(screen_rgb(canvas, *corner(size, 0, 0)), scene.CELL_RGB[Cell.START])
    assert close_to(screen_rgb(canvas, *corner(size, 2, 2)), scene.CELL_RGB[Cell.EMPTY])
    # No code is shown, only the widget (and the notebook's one line of text).
    assert "import qwidget" not in page.locator("body").inner_text()

    update = page.locator(".qw-qupdate").first
    stats = page.locator(".qw-stats").first
    assert "Waiting" in update.inner_text()
    page.locator(".qw-step").first.click()
    wait_until(lambda: re.search(r"\b1\s+Step", stats.inner_text()))
    wait_until(lambda: "Waiting" not in update.inner_text() and "=" in update.inner_text())
    page.locator(".qw-step").first.click()
    wait_until(lambda: re.search(r"\b2\s+Step|\b1\s+Episode", stats.inner_text()))
    assert not [e for e in errors if "setAttr" in e or "Uncaught" in e], errors
