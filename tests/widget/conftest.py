"""Fixtures for the widget's Python-side tests: no browser, the real ipywidgets and ipycanvas.

Without a kernel every widget talks to a dummy comm, so messages go nowhere; ``sent`` records
what the canvas manager would have sent to the browser.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field

import pytest
from ipycanvas import canvas as ipycanvas_canvas

import qwidget as qw


@dataclass
class Sent:
    """The canvas messages sent since the fixture started (or since ``clear()``)."""

    messages: list[tuple[dict, list]] = field(default_factory=list)

    def clear(self) -> None:
        self.messages.clear()

    @property
    def bytes(self) -> int:
        """Bytes on the wire: the command buffer plus the array buffers."""
        return sum(sum(memoryview(b).nbytes for b in buffers) for _, buffers in self.messages)

    def commands(self) -> list[str]:
        """The names of the drawing commands sent, in order, flattened across batches."""
        names = []
        for _, buffers in self.messages:
            batch = json.loads(bytes(memoryview(buffers[0])))
            if batch and isinstance(batch[0], int):
                batch = [batch]
            names.extend(ipycanvas_canvas._CMD_LIST[command[0]] for command in batch)
        return names


@pytest.fixture
def sent(monkeypatch) -> Sent:
    """Record what ipycanvas sends (every canvas shares one manager)."""
    record = Sent()
    manager = ipycanvas_canvas._CANVAS_MANAGER

    def send(content, buffers=None):
        record.messages.append((content, list(buffers or [])))

    monkeypatch.setattr(manager, "send", send)
    return record


@pytest.fixture
def widget():
    """A seeded widget on the Simple preset; closed afterwards."""
    w = qw.QLearningWidget(preset="Simple", seed=0)
    yield w
    w.close()
