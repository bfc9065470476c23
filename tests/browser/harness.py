"""Drive JupyterLab in headless Chromium for the browser tests (recipe: shared TESTING.md).

The fixtures in ``conftest.py`` build on three pieces:

- :func:`start_lab` starts a JupyterLab server and returns a :class:`LabServer`;
- :func:`launch_chromium` launches Debian's Chromium through Playwright;
- :func:`new_notebook` writes a notebook into the server root and returns a
  :class:`NotebookPage`, which opens it in its own page, runs it, and has helpers to read
  pixels, take screenshots and ask the kernel.
"""

from __future__ import annotations

import io
import json
import os
import re
import secrets
import signal
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import nbformat
from PIL import Image
from playwright.sync_api import Browser, ConsoleMessage, Error, Locator, Page, Playwright

ARTIFACTS = Path(__file__).parent / "artifacts"
CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-dev-shm-usage",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
CANVAS = ".jp-OutputArea-output canvas"
KERNELSPEC = {"name": "python3", "display_name": "Python 3 (ipykernel)", "language": "python"}
_ANSI = re.compile(r"\x1b\[[0-9;]*[A-Za-z]")

#: JupyterLab settings every test server gets: no news or update toasts over the pages.
NO_TOASTS = {
    "@jupyterlab/apputils-extension:notification": {"fetchNews": "false", "checkForUpdates": False}
}
#: What ``make lessons`` adds (see the Makefile): widget messages on the kernel's main shell,
#: not on a subshell thread.
MAIN_SHELL_COMMS = {
    **NO_TOASTS,
    "@jupyterlab/apputils-extension:kernels-settings": {"commsOverSubshells": "disabled"},
}

# The open notebook is loaded, can be run, and its kernel (not just the toolbar) is idle.
_KERNEL_IDLE = """(path) => {
    const app = window.jupyterapp;
    const widget = app?.shell?.currentWidget;
    return widget?.context?.path === path && widget.context.isReady
        && app.commands.isEnabled('notebook:run-all-cells')
        && widget.sessionContext?.session?.kernel?.connectionStatus === 'connected'
        && widget.sessionContext.session.kernel.status === 'idle';
}"""

# Run every cell, then report error outputs and code cells left unrun (run-all resolves once
# the cells have run).
_RUN_ALL = """async (timeoutMs) => {
    const app = window.jupyterapp;
    const timeout = new Promise((_, reject) => setTimeout(
        () => reject(new Error(`cells still running after ${timeoutMs} ms`)), timeoutMs));
    await Promise.race([app.commands.execute('notebook:run-all-cells'), timeout]);
    const cells = app.shell.currentWidget.content.model.cells;
    const errors = [];
    let code = 0, unrun = 0;
    for (let i = 0; i < cells.length; i++) {
        const cell = cells.get(i).toJSON();
        if (cell.cell_type !== 'code') continue;
        code += 1;
        if (cell.execution_count === null) unrun += 1;
        for (const output of cell.outputs) {
            if (output.output_type === 'error') errors.push({cell: i, ...output});
        }
    }
    return {errors, code, unrun};
}"""

# Execute code in the notebook's kernel; collect stdout until the kernel is idle again.
_EXECUTE = """async ([code, timeoutMs]) => {
    const kernel = window.jupyterapp.shell.currentWidget.sessionContext.session.kernel;
    const future = kernel.requestExecute({code, store_history: false});
    let stdout = '';
    future.onIOPub = (msg) => {
        if (msg.header.msg_type === 'stream' && msg.content.name === 'stdout') {
            stdout += msg.content.text;
        }
    };
    const timeout = new Promise((_, reject) => setTimeout(
        () => reject(new Error(`kernel did not answer within ${timeoutMs} ms`)), timeoutMs));
    const reply = await Promise.race([future.done, timeout]);
    return {stdout, ...reply.content};
}"""

# Poll a canvas pixel until it has the expected RGBA, or reject after timeoutMs.
_WAIT_FOR_PIXEL = """(canvas, [x, y, rgba, timeoutMs]) => new Promise((resolve, reject) => {
    const deadline = Date.now() + timeoutMs;
    const poll = () => {
        const data = canvas.getContext('2d').getImageData(x, y, 1, 1).data;
        if (rgba.every((value, i) => data[i] === value)) resolve();
        else if (Date.now() > deadline) reject(new Error('pixel never matched'));
        else requestAnimationFrame(poll);
    };
    poll();
})"""


class KernelError(RuntimeError):
    """Python code run in the notebook's kernel raised; the message holds the traceback."""


@dataclass
class LabServer:
    """A running JupyterLab server: its root folder, base URL (no trailing slash) and token."""

    root_dir: Path
    url: str
    token: str
    process: subprocess.Popen
    log_path: Path
    #: Which front end serves it: ``"jupyterlab"`` or ``"notebook"`` (Notebook 7).
    app: str = "jupyterlab"

    def notebook_url(self, name: str) -> str:
        """The address that opens notebook ``name`` in this front end (tabs not restored)."""
        path = FRONT_ENDS[self.app][1]
        return f"{self.url}/{path}/{name}?token={self.token}&reset"

    def api(self, method: str, path: str) -> object:
        """Call the server's REST API (``path`` like ``/api/sessions``); return decoded JSON."""
        request = urllib.request.Request(
            self.url + path, method=method, headers={"Authorization": f"token {self.token}"}
        )
        with urllib.request.urlopen(request, timeout=10) as response:
            body = response.read()
        return json.loads(body) if body else None

    def log(self) -> str:
        """The server's output so far (stdout and stderr together)."""
        return self.log_path.read_text(errors="replace")

    def stop(self) -> None:
        """SIGTERM the server's process group (it shuts its kernels down), then wait."""
        if self.process.poll() is not None:
            return
        os.killpg(self.process.pid, signal.SIGTERM)
        try:
            self.process.wait(timeout=20)
        except subprocess.TimeoutExpired:
            os.killpg(self.process.pid, signal.SIGKILL)
            self.process.wait()


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


#: The front ends :func:`start_lab` can start: module -> (its app's config class, the path
#: under which it opens a notebook).
FRONT_ENDS = {"jupyterlab": ("LabApp", "lab/tree"), "notebook": ("JupyterNotebookApp", "notebooks")}


def start_lab(
    root_dir: Path,
    state_dir: Path,
    overrides: dict = MAIN_SHELL_COMMS,
    timeout: float = 60,
    app: str = "jupyterlab",
) -> LabServer:
    """Start JupyterLab on 127.0.0.1 serving ``root_dir``; wait until ``/api/status`` answers.

    ``app="notebook"`` starts Jupyter Notebook 7 instead, with the same settings (it is built
    on JupyterLab's components, so the same page helpers drive it).

    ``state_dir`` receives the workspaces, user settings, config and runtime folders, so
    nothing from ``~/.jupyter`` (themes, old tabs) changes what the tests see, and the log.
    ``overrides`` are the server's default settings (its ``overrides.json``), written into a
    settings folder of its own: the virtualenv's, which ``make`` writes, is not read, so two
    servers can run with different defaults (``NO_TOASTS`` leaves JupyterLab's own).
    ``front_end="notebook"`` starts Jupyter Notebook 7 instead of JupyterLab.
    """
    if app not in FRONT_ENDS:
        raise ValueError(f"app must be one of {', '.join(FRONT_ENDS)}, got {app!r}")
    config = FRONT_ENDS[app][0]
    port, token = _free_port(), secrets.token_hex(16)
    app_settings = state_dir / "app-settings"
    app_settings.mkdir(parents=True, exist_ok=True)
    (app_settings / "overrides.json").write_text(json.dumps(overrides), encoding="utf-8")
    env = {
        **os.environ,
        "JUPYTER_CONFIG_DIR": str(state_dir / "config"),
        "JUPYTER_RUNTIME_DIR": str(state_dir / "runtime"),
        "JUPYTERLAB_SETTINGS_DIR": str(state_dir / "user-settings"),
    }
    command = [
        sys.executable, "-m", app, "--no-browser", "--allow-root",
        f"--IdentityProvider.token={token}",
        "--ServerApp.ip=127.0.0.1", f"--ServerApp.port={port}", "--ServerApp.port_retries=0",
        f"--ServerApp.root_dir={root_dir}",
        f"--{config}.workspaces_dir={state_dir / 'workspaces'}",
        f"--{config}.app_settings_dir={app_settings}",
        f"--{config}.expose_app_in_browser=True",
    ]  # fmt: skip
    if app == "jupyterlab":
        command += [
            "--LabApp.news_url=None",
            "--LabApp.check_for_updates_class=jupyterlab.NeverCheckForUpdate",
        ]
    log_path = state_dir / "server.log"
    with log_path.open("wb") as log:
        process = subprocess.Popen(
            command, env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True
        )
    lab = LabServer(root_dir, f"http://127.0.0.1:{port}", token, process, log_path, app)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if process.poll() is not None:
            raise RuntimeError(f"JupyterLab exited with code {process.returncode}:\n{lab.log()}")
        try:
            lab.api("GET", "/api/status")
            return lab
        except (urllib.error.URLError, ConnectionError):
            time.sleep(0.25)
    lab.stop()
    raise RuntimeError(f"JupyterLab did not answer within {timeout} s:\n{lab.log()}")


def launch_chromium(playwright: Playwright) -> Browser:
    """Launch Debian's headless Chromium (Playwright cannot download its own browser here)."""
    return playwright.chromium.launch(
        executable_path=str(CHROMIUM), headless=True, args=CHROMIUM_ARGS
    )


class NotebookPage:
    """One notebook open in its own browser page, with helpers to drive and inspect it.

    ``page`` is the Playwright page: use it for locators and clicks. ``console_errors``
    collects the page's console errors and uncaught exceptions, so a test can assert none.
    Timeouts are in seconds.
    """

    def __init__(self, lab: LabServer, page: Page, name: str):
        self.lab, self.page, self.name = lab, page, name
        self.console_errors: list[str] = []
        page.on("console", self._on_console)
        page.on("pageerror", lambda error: self.console_errors.append(str(error)))

    def _on_console(self, message: ConsoleMessage) -> None:
        if message.type == "error":
            self.console_errors.append(message.text)

    def open(self, timeout: float = 60) -> None:
        """Load the notebook (``/lab/tree/NAME?reset`` in JupyterLab) and wait until its kernel
        is idle."""
        self.page.goto(self.lab.notebook_url(self.name))
        self.wait_for_idle(timeout)

    def wait_for_idle(self, timeout: float = 60) -> None:
        """Wait until this notebook is the current tab and its kernel (not just the UI) is idle."""
        self.page.wait_for_function(_KERNEL_IDLE, arg=self.name, timeout=timeout * 1000)

    def run_all(self, timeout: float = 120) -> None:
        """Run every cell (``notebook:run-all-cells``); raise :class:`KernelError` on an error."""
        result = self.page.evaluate(_RUN_ALL, int(timeout * 1000))
        if result["errors"]:
            first = result["errors"][0]
            traceback = _ANSI.sub("", "\n".join(first["traceback"]))
            raise KernelError(f"cell {first['cell']} of {self.name} raised:\n{traceback}")
        if result["unrun"]:
            raise RuntimeError(f"run-all left {result['unrun']} code cells of {self.name} unrun")

    def wait_for_canvas(self, index: int = 0, timeout: float = 30) -> Locator:
        """The ``index``-th ``<canvas>`` in the cell outputs, once it is visible.

        In ipycanvas 0.14.3 a ``MultiCanvas`` is one ``<canvas>`` with its layers composited,
        so :meth:`pixel` and :meth:`screenshot_pixel` both see the composited colour.
        """
        canvas = self.page.locator(CANVAS).nth(index)
        canvas.wait_for(state="visible", timeout=timeout * 1000)
        return canvas

    def kernel(self, code: str, timeout: float = 30) -> str:
        """Execute ``code`` in this notebook's kernel and return what it printed to stdout."""
        reply = self.page.evaluate(_EXECUTE, [code, int(timeout * 1000)])
        if reply["status"] != "ok":
            traceback = _ANSI.sub("", "\n".join(reply.get("traceback", [])))
            raise KernelError(f"{reply.get('ename')}: {reply.get('evalue')}\n{traceback}")
        return reply["stdout"]

    def pixel(self, canvas: Locator, x: int, y: int) -> tuple[int, int, int, int]:
        """RGBA of one ``<canvas>`` element at canvas coordinates (x, y), via getImageData."""
        data = canvas.evaluate(
            "(c, [x, y]) => Array.from(c.getContext('2d').getImageData(x, y, 1, 1).data)", [x, y]
        )
        return tuple(data)

    def wait_for_pixel(
        self, canvas: Locator, x: int, y: int, rgba: Sequence[int], timeout: float = 10
    ) -> None:
        """Wait until :meth:`pixel` of ``canvas`` at (x, y) equals ``rgba`` (drawing is async)."""
        try:
            canvas.evaluate(_WAIT_FOR_PIXEL, [x, y, list(rgba), int(timeout * 1000)])
        except Error as error:
            found = self.pixel(canvas, x, y)
            raise AssertionError(f"pixel ({x}, {y}) is {found}, expected {tuple(rgba)}") from error

    def screenshot_pixel(self, element: Locator, x: int, y: int) -> tuple[int, int, int, int]:
        """RGBA at (x, y) of a screenshot of ``element``: what is on screen, layers composited.

        The element may sit on a fractional pixel: allow 1 px of slack near edges.
        """
        image = Image.open(io.BytesIO(element.screenshot())).convert("RGBA")
        return image.getpixel((x, y))

    def screenshot(self, name: str) -> Path:
        """Save a full-page PNG to ``tests/browser/artifacts/NAME.png`` and return its path."""
        ARTIFACTS.mkdir(exist_ok=True)
        path = ARTIFACTS / f"{name}.png"
        self.page.screenshot(path=path, full_page=True)
        return path

    def save(self) -> None:
        """Save the notebook (``docmanager:save``), outputs and widget views included."""
        self.page.evaluate("() => window.jupyterapp.commands.execute('docmanager:save')")
        self.page.wait_for_function(
            "() => !window.jupyterapp.shell.currentWidget.context.model.dirty"
        )

    def reload(self, save: bool = True, timeout: float = 60) -> None:
        """Reload the page and wait for the same kernel to be idle; cells are not run again.

        The notebook is saved first, as a user would, so the widget outputs are still there
        after the reload (an unsaved notebook comes back from disk without them).
        """
        if save:
            self.save()
        self.page.reload()
        self.wait_for_idle(timeout)

    def close(self) -> None:
        """Close the page and shut the notebook's kernel down through the REST API."""
        self.page.close()
        for session in self.lab.api("GET", "/api/sessions"):
            if session["path"] == self.name:
                self.lab.api("DELETE", f"/api/sessions/{session['id']}")


def write_notebook(path: Path, cells: Sequence[str] | Path) -> None:
    """Write a notebook of code cells (or a copy of an existing .ipynb) with a Python kernel."""
    if isinstance(cells, Path):
        notebook = nbformat.read(cells, as_version=4)
    else:
        notebook = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(s) for s in cells])
    notebook.metadata["kernelspec"] = KERNELSPEC
    nbformat.write(notebook, path)


def new_notebook(
    lab: LabServer, browser: Browser, cells: Sequence[str] | Path, name: str
) -> NotebookPage:
    """Write ``NAME.ipynb`` into the server root and give it a new 1280x1000 page.

    ``cells`` is a list of code-cell sources, or the path of a notebook to copy (a lesson).
    The page is blank until :meth:`NotebookPage.open`.
    """
    filename = f"{name}.ipynb"
    write_notebook(lab.root_dir / filename, cells)
    page = browser.new_page(viewport={"width": 1280, "height": 1000}, device_scale_factor=1)
    page.set_default_timeout(30_000)
    return NotebookPage(lab, page, filename)
