"""Google Colab: the first display switches on its custom widget manager (widget/colab.py).

Colab itself cannot run here: a stub ``google.colab`` module records the calls.
"""

from __future__ import annotations

import sys
import types

import IPython.display
import numpy as np
import pytest
from IPython.core.formatters import DisplayFormatter

import qwidget as qw
from qwidget.widget import colab, show

WIDGET_VIEW = "application/vnd.jupyter.widget-view+json"
URL = (
    "https://ssl.gstatic.com/colaboratory-static/widgets/colab-cdn-widget-manager/x/manager.min.js"
)


class StubOutput(types.ModuleType):
    """``google.colab.output`` as far as the widget uses it."""

    def __init__(self, fail: bool = False) -> None:
        super().__init__("google.colab.output")
        self.calls, self.fail = 0, fail
        self._widgets = types.SimpleNamespace(_installed_url=None)

    def enable_custom_widget_manager(self) -> None:
        if self.fail:
            raise RuntimeError("no widget manager in this Colab")
        self.calls += 1
        self._widgets._installed_url = URL


def install(monkeypatch, output: StubOutput) -> None:
    google, package = types.ModuleType("google"), types.ModuleType("google.colab")
    google.colab, package.output = package, output
    monkeypatch.setitem(sys.modules, "google", google)
    monkeypatch.setitem(sys.modules, "google.colab", package)
    monkeypatch.setitem(sys.modules, "google.colab.output", output)


@pytest.fixture(autouse=True)
def fresh_kernel(monkeypatch):
    """Each test is a kernel in which no widget was displayed yet."""
    monkeypatch.setattr(colab, "_enabled", False)


def displayed(widget) -> tuple[dict, dict]:
    """What IPython sends when the widget is the cell's result: (data, metadata)."""
    return DisplayFormatter().format(widget)


def test_outside_colab_nothing_is_called_and_the_output_has_no_colab_metadata(monkeypatch):
    monkeypatch.delitem(sys.modules, "google.colab", raising=False)
    widget = qw.QLearningWidget(seed=0)
    data, metadata = displayed(widget)
    assert WIDGET_VIEW in data and "image/svg+xml" in data
    assert WIDGET_VIEW not in metadata
    assert colab.in_colab() is False and colab.enable_once() is False
    widget.close()


def test_in_colab_the_first_display_switches_the_manager_on_once(monkeypatch):
    output = StubOutput()
    install(monkeypatch, output)
    widget = qw.QLearningWidget(seed=0)
    # Made, not yet displayed: anywidget (the keyboard module) may already have switched it on.
    assert output.calls <= 1
    data, metadata = displayed(widget)
    switched = output.calls  # ours, and anywidget's own (harmless: Colab's call is idempotent)
    assert 1 <= switched <= 2
    assert metadata[WIDGET_VIEW] == {"colab": {"custom_widget_manager": {"url": URL}}}
    assert WIDGET_VIEW in data and "image/svg+xml" in data
    other = qw.QLearningWidget(preset="Cliff", seed=1)
    displayed(other)
    displayed(widget)
    assert output.calls == switched  # not again on later displays
    widget.close()
    other.close()


def test_qw_show_switches_it_on_too(monkeypatch):
    output = StubOutput()
    install(monkeypatch, output)
    sent = []  # what a kernel's display() would send
    monkeypatch.setattr(IPython.display, "display", lambda obj: sent.append(displayed(obj)))
    show._VIEWS.clear()
    world = qw.presets.load("Simple")
    qw.show(np.zeros((world.n_states, 4)), world)
    assert output.calls == 1
    assert sent[0][1][WIDGET_VIEW]["colab"]["custom_widget_manager"]["url"] == URL
    show.shown_view(world).close()
    show._VIEWS.clear()


def test_a_colab_that_refuses_gets_a_warning_and_the_widget_still_displays(monkeypatch):
    install(monkeypatch, StubOutput(fail=True))
    widget = qw.QLearningWidget(seed=0)
    with pytest.warns(UserWarning, match="enable_custom_widget_manager"):
        data, metadata = displayed(widget)
    assert WIDGET_VIEW in data and WIDGET_VIEW not in metadata
    widget.close()
