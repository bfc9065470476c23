"""Helpers for driving a QLearningWidget in the browser (on top of ``harness.NotebookPage``)."""

from __future__ import annotations

import io
import time
from collections.abc import Callable, Sequence

from PIL import Image
from playwright.sync_api import Locator

from .harness import ARTIFACTS, NotebookPage


def make_room(nb: NotebookPage, height: int = 1900) -> None:
    """Collapse the file browser and make the page tall, so the whole widget is on screen."""
    nb.page.evaluate(
        "() => { const shell = window.jupyterapp.shell; if (!shell.leftCollapsed) "
        "shell.collapseLeft(); }"
    )
    nb.page.set_viewport_size({"width": 1280, "height": height})


def grid(nb: NotebookPage) -> Locator:
    """The widget's MultiCanvas (its layers composited on screen)."""
    element = nb.page.locator(".qw-canvas").first
    element.wait_for(state="visible")
    return element


def screen_rgb(element: Locator, x: float, y: float) -> tuple[int, int, int]:
    """RGB on screen at (x, y) of ``element``."""
    image = Image.open(io.BytesIO(element.screenshot())).convert("RGB")
    return image.getpixel((int(x), int(y)))


def close_to(found: Sequence[int], wanted: Sequence[int], tolerance: int = 3) -> bool:
    return all(abs(int(a) - int(b)) <= tolerance for a, b in zip(found, wanted, strict=True))


def wait_until(condition: Callable[[], object], timeout: float = 15, every: float = 0.2):
    """Poll ``condition`` until it returns something truthy; return that, or fail."""
    deadline = time.monotonic() + timeout
    while True:
        value = condition()
        if value:
            return value
        if time.monotonic() > deadline:
            raise AssertionError(f"still false after {timeout} s: {condition}")
        time.sleep(every)


def wait_for_rgb(
    element: Locator, x: float, y: float, rgb: Sequence[int], timeout: float = 15
) -> None:
    """Wait until the screen shows ``rgb`` at (x, y) of ``element``."""
    found: list[tuple[int, int, int]] = []

    def matches() -> bool:
        found.append(screen_rgb(element, x, y))
        return close_to(found[-1], rgb)

    try:
        wait_until(matches, timeout)
    except AssertionError:
        raise AssertionError(f"pixel ({x}, {y}) is {found[-1]}, expected {tuple(rgb)}") from None


def kernel_value(nb: NotebookPage, expression: str) -> str:
    """``print(expression)`` in the kernel, stripped."""
    return nb.kernel(f"print({expression})").strip()


def save(element: Locator, name: str) -> None:
    """Screenshot ``element`` to ``tests/browser/artifacts/NAME.png``."""
    ARTIFACTS.mkdir(exist_ok=True)
    element.screenshot(path=ARTIFACTS / f"{name}.png")
