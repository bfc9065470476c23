"""What the reliability tests share: user actions sent as the browser sends them, and the
invariants every state of the widget must satisfy, whatever was clicked before."""

from __future__ import annotations

import asyncio
import json

import numpy as np
import pytest
from ipycanvas import canvas as ipycanvas_canvas

import qwidget as qw
from qwidget.engine.world import Cell
from qwidget.widget import beyond, panels
from qwidget.widget.controls import TRAIT_CONTROLS

SLIDERS = ("alpha", "gamma", "epsilon", "speed", "epsilon_decay", "epsilon_min", "slip")
#: trait name -> the control that shows it
CONTROLS = TRAIT_CONTROLS


def mouse(w: qw.QLearningWidget, event: str, px: float = 0.0, py: float = 0.0) -> None:
    """What the browser sends when the mouse does ``event`` at canvas pixel (px, py)."""
    top = w.painter.canvas._canvases[-1]
    top._handle_frontend_event(None, {"event": event, "x": px, "y": py}, [])


def click_cell(w: qw.QLearningWidget, x: int, y: int) -> None:
    """Press the mouse inside cell (x, y), a few pixels in from its top-left corner."""
    size = w.painter.grid.cell_size
    mouse(w, "mouse_down", x * size + 3, y * size + 3)


def client_ready(w: qw.QLearningWidget) -> None:
    """What a reloaded page (or a new view) sends once its canvases exist."""
    mouse(w, "client_ready")
    w.curve.canvas._handle_frontend_event(None, {"event": "client_ready"}, [])


def error_text(w: qw.QLearningWidget) -> str:
    """Everything the widget's error area shows (tracebacks of failed callbacks)."""
    return "".join(output.get("text", "") for output in w.errors.outputs)


def live_tasks(loop: asyncio.AbstractEventLoop, name: str = "_run") -> list[asyncio.Task]:
    """The live tasks on ``loop`` running ``Runner.<name>`` (the run loop, or ``_train`` for
    Train N)."""
    return [
        task
        for task in asyncio.all_tasks(loop)
        if not task.done() and task.get_coro().__qualname__ == f"Runner.{name}"
    ]


class Sent:
    """Records the drawing commands ipycanvas sends (every canvas shares one manager)."""

    def __init__(self) -> None:
        self.messages: list[list] = []
        self._manager = ipycanvas_canvas._CANVAS_MANAGER
        self._send = self._manager.send

    def __enter__(self) -> Sent:
        self._manager.send = lambda content, buffers=None: self.messages.append(list(buffers))
        return self

    def __exit__(self, *exc) -> None:
        self._manager.send = self._send

    def commands(self) -> list[str]:
        """The names of the commands sent since the last ``clear()``, in order."""
        names = []
        for buffers in self.messages:
            batch = json.loads(bytes(memoryview(buffers[0])))
            if batch and isinstance(batch[0], int):
                batch = [batch]
            names.extend(ipycanvas_canvas._CMD_LIST[command[0]] for command in batch)
        return names

    def bytes(self) -> int:
        """Bytes sent since the last ``clear()``: commands plus array buffers."""
        return sum(sum(memoryview(b).nbytes for b in buffers) for buffers in self.messages)

    def clear(self) -> None:
        self.messages.clear()


def training(w: qw.QLearningWidget) -> bool:
    """Whether Train N is under way in the background (its button then reads Stop)."""
    return w._runner.state == "training"


def check_engine(sim: qw.Simulation) -> None:
    """The engine's invariants: one start, Q fits the world, inert cells have Q = 0, the
    statistics agree with the history and the log, trail and history are bounded."""
    world, learner = sim.world, sim.learner
    assert np.count_nonzero(world.cells == Cell.START) == 1
    assert np.count_nonzero(world.cells == Cell.GOAL) >= 1
    assert world.cell(*world.position(world.start)) == Cell.START
    shape = (world.n_states, world.n_actions)
    tables = [learner.q, learner.visits]
    if learner.method == "double-q":
        tables += [learner.q_a, learner.q_b]
        assert np.allclose(learner.q, (learner.q_a + learner.q_b) / 2, rtol=0, atol=1e-9)
    for table in tables:
        assert table.shape == shape
    assert np.all(np.isfinite(learner.q))
    inert = ~world.open_states  # terminal cells, walls, pits
    for table in tables[:1] + tables[2:]:  # Q (and Double Q's two tables), not the visits
        assert not table[inert].any(), "a terminal, wall or pit row of Q is not 0"
    # The agent stands on an open cell, and its trail leads there.
    assert world.is_open(sim.state)
    assert sim.trail and sim.trail[-1] == sim.state
    assert all(world.is_open(s) for s in sim.trail)
    assert len(sim.trail) <= sim.step_in_episode + 1 <= sim.max_steps
    assert len(sim.last_trail) <= sim.max_steps + 1
    # Statistics and history.
    rewards, lengths = sim.episode_rewards, sim.episode_lengths
    assert len(rewards) == len(lengths) == min(sim.episode, sim.history_size)
    assert np.all((lengths >= 1) & (lengths <= sim.max_steps))
    assert sim.total_steps >= int(lengths.sum()) + sim.step_in_episode
    if rewards.size:
        window = rewards[-100:]
        assert sim.average_reward() == float(sum(window.tolist()) / len(window))
    assert len(sim.log) <= sim.log_size
    if sim.last is not None:
        assert sim.log and sim.log[-1] is sim.last
    assert 0.0 <= learner.epsilon <= 1.0


def check_widget(
    w: qw.QLearningWidget, loop: asyncio.AbstractEventLoop | None = None, controls: bool = True
) -> None:
    """The widget's invariants on top of the engine's: the traits describe the engine, the
    controls show the traits, the scene and the panels show the engine's state, at most one
    run loop is alive, and no callback has failed.

    ``controls=False`` skips comparing the controls with the traits: a control changed by
    another thread shows its new value before its callback has had the lock."""
    sim = w.simulation
    check_engine(sim)
    assert error_text(w) == "", error_text(w)
    assert w.errors.layout.display == "none"

    learner, world = sim.learner, sim.world
    assert (learner.alpha, learner.gamma, learner.method) == (w.alpha, w.gamma, w.method)
    assert learner.initial_epsilon == w.epsilon
    assert (world.slip, world.pit) == (w.slip, w.pit_mode)
    assert w.preset in (*qw.presets.names(), "Custom")
    if w.decay_epsilon:
        assert learner.epsilon_decay == w.epsilon_decay
        assert learner.epsilon <= w.epsilon + 1e-12  # decay only ever lowers it
    else:
        assert learner.epsilon_decay == 1.0 and learner.epsilon == w.epsilon

    # The controls show the traits (a slider clamps what it cannot show).
    for name, control_name in CONTROLS.items() if controls else ():
        control, value = getattr(w._ui, control_name), getattr(w, name)
        if name in SLIDERS:
            value = min(max(value, control.min), control.max)
            assert abs(control.value - value) <= 1e-9, (name, control.value, value)
        else:
            assert control.value == value, (name, control.value, value)
    assert [b.button_style == "primary" for b in w._ui.tools.values()] == [
        name == w.edit_tool for name in w._ui.tools
    ]
    assert w._ui.run.description == ("▮▮ Pause" if w.running else "▶ Run")
    # The rules beyond one step: their parameters reach the learner, their sliders show then.
    for name in beyond.uses(learner.method):
        assert getattr(learner, name) == getattr(w, name), name
    sliders = w._ui.rules
    assert (sliders.row.layout.display == "none") == (not beyond.uses(learner.method))
    for name in ("n_step", "lam", "planning_steps", "kappa") if controls else ():
        slider, value = getattr(sliders, name), getattr(w, name)
        low, high = slider.min, slider.max
        if name == "kappa":  # a log slider: its ends are powers of its base
            low, high = slider.base**low, slider.base**high
        assert slider.value == pytest.approx(min(max(value, low), high)), name

    # At most one run loop, and it is the widget's own.
    if loop is not None:
        loops = live_tasks(loop, "_run")
        assert len(loops) <= 1, f"{len(loops)} run loops alive"
        assert w.running == (w._runner.state == "running")
        assert loops == ([w._runner.task] if w.running else [])
        trainers = live_tasks(loop, "_train")
        assert trainers == ([w._runner.task] if training(w) else [])

    # The scene: the painter last painted exactly this world, this view of it and this option.
    shown, grid, picture = w.painter._shown, w.painter.grid, w._picture()
    assert shown.world is world
    assert shown.view == w.view == picture.view
    assert np.array_equal(shown.values, picture.values, equal_nan=True)
    if w.view == "q":
        assert np.array_equal(shown.values, learner.q)
    assert shown.policy == w.show_policy
    assert (shown.dp_policy is not None) == w.show_dp_policy
    if w.show_dp_policy:
        assert np.array_equal(shown.dp_policy, w.dp_policy)
    assert np.allclose(w.dp_policy.sum(axis=1), world.open_states)
    assert (grid.rows, grid.cols) == (world.rows, world.cols)
    assert w.painter.canvas.width == grid.width + 1 == world.cols * grid.cell_size + 1
    assert w.painter.canvas.height == grid.height + 1
    manager = ipycanvas_canvas._CANVAS_MANAGER
    assert not manager._caching, "hold_canvas left caching on: later drawing would be held back"
    hover = w._mouse.hover
    assert hover is None or (0 <= hover[0] < world.cols and 0 <= hover[1] < world.rows)

    # Train N in the background disables Run and Step and shows its progress, and only then.
    on = training(w)
    assert w._ui.train.description == ("■ Stop" if on else "▶▶ episodes")
    assert w._ui.run.disabled == w._ui.step.disabled == on
    assert w._ui.progress.layout.visibility == ("visible" if on else "hidden")
    assert w.panels.stats.value == panels.stats_html(sim) + beyond.schedule_html(sim)
    assert w.panels.choice.value == panels.choice_html(sim.last, world)
    assert w.panels.update.value == beyond.update_html(sim, world)
    assert w.panels.log.value == panels.log_html(sim.log, world=world)
    assert w.panels.hover.value == panels.hover_html(world, learner.q, hover, picture)
    assert w.panels.note.value == panels.note_html(picture)
    assert w.panels.formula.value == beyond.formula_html(learner.method)
    assert w._curve_key == (w._generation, sim.episode)
