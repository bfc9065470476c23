"""Google Colab: switch on its custom widget manager the first time a widget is displayed.

Colab's own front end renders only the widgets it ships (the core ipywidgets); a widget with
JavaScript of its own, like ipycanvas's canvas, needs Colab's "custom widget manager", which
loads that JavaScript from a CDN. A notebook would have to call
``google.colab.output.enable_custom_widget_manager()`` itself; :func:`enable_once` does it for
the student, once per kernel, when the first qwidget widget is displayed (as anywidget and
ipympl do), and :func:`output_metadata` names the manager in the output's metadata so Colab
uses it for that output even when the page was opened before it was switched on.

Colab's kernel always imports ``google.colab`` when it starts, so the test is whether that
module is loaded: nothing is imported, and everywhere else this costs one dictionary lookup.
Tested with a stub module (tests/widget/test_colab.py); not in a live Colab session.
"""

from __future__ import annotations

import sys
import warnings

__all__ = ["in_colab", "enable_once", "output_metadata"]

WIDGET_VIEW_MIME = "application/vnd.jupyter.widget-view+json"

_enabled = False


def in_colab() -> bool:
    """Whether this kernel runs in Google Colab (``google.colab`` is loaded)."""
    return "google.colab" in sys.modules


def _output_module():
    colab = sys.modules["google.colab"]
    output = getattr(colab, "output", None)
    if output is None:  # a bare package object: its submodule is loaded on demand
        from google.colab import output  # type: ignore[import-not-found]
    return output


def enable_once() -> bool:
    """Switch on Colab's custom widget manager if in Colab and not done yet in this kernel.

    Returns
    -------
    bool
        Whether the manager is on (always False outside Colab). A Colab without the call
        gets a warning that says what to run, and the widget is displayed regardless.
    """
    global _enabled
    if _enabled or not in_colab():
        return _enabled
    try:
        _output_module().enable_custom_widget_manager()
    except Exception as error:  # noqa: BLE001 - displaying the widget must go on
        warnings.warn(
            f"could not switch on Colab's custom widget manager ({error}); run "
            "`from google.colab import output; output.enable_custom_widget_manager()` "
            "and display the widget again",
            stacklevel=3,
        )
        return False
    _enabled = True
    return True


def output_metadata() -> dict:
    """The widget output's metadata in Colab: which widget manager renders it ({} elsewhere)."""
    if not enable_once():
        return {}
    widgets = getattr(_output_module(), "_widgets", None)
    url = getattr(widgets, "_installed_url", None)
    if not url:
        return {}
    return {WIDGET_VIEW_MIME: {"colab": {"custom_widget_manager": {"url": url}}}}
