"""The browser harness works: a canvas is drawn in Chromium and a click reaches the kernel."""

import pytest

from .harness import KernelError

RED = (255, 0, 0, 255)

RED_CANVAS = """\
from ipycanvas import Canvas
canvas = Canvas(width=100, height=100)
canvas.fill_style = "red"
canvas.fill_rect(0, 0, 100, 100)
canvas"""

BUTTON = """\
import ipywidgets as widgets
clicks = 0
def on_click(_):
    global clicks
    clicks += 1
button = widgets.Button(description="Press")
button.add_class("harness-button")
button.on_click(on_click)
button"""


def test_canvas_is_drawn_in_the_browser(notebook):
    nb = notebook([RED_CANVAS])
    canvas = nb.wait_for_canvas()
    nb.wait_for_pixel(canvas, 50, 50, RED)
    assert nb.pixel(canvas, 50, 50) == RED
    assert nb.screenshot_pixel(canvas, 50, 50) == RED
    assert nb.kernel("print(1+1)") == "2\n"
    assert nb.screenshot("harness-canvas").exists()
    assert nb.console_errors == []


def test_button_click_reaches_the_kernel(notebook):
    nb = notebook([BUTTON])
    nb.page.locator(".harness-button").click()
    # The click's comm message and kernel()'s execute request share one ordered channel.
    assert nb.kernel("print(clicks)") == "1\n"


def test_kernel_errors_raise_and_reload_keeps_the_kernel(notebook):
    nb = notebook(["answer = 41", RED_CANVAS])
    with pytest.raises(KernelError, match="ZeroDivisionError"):
        nb.kernel("1 / 0")
    nb.reload()
    nb.wait_for_canvas()  # saved before the reload, so the widget output is still there
    assert nb.kernel("print(answer + 1)") == "42\n"


def test_a_failing_cell_fails_the_test(notebook):
    with pytest.raises(KernelError, match=r"(?s)cell 1 .* raised:.*NameError"):
        notebook(["a = 1", "undefined_name"])
