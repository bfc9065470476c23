"""Thirty students clicking everything: random sequences of every user action on one widget.

A Hypothesis state machine drives a ``QLearningWidget`` the way the browser does (button
clicks, slider values, canvas mouse events, a reloaded page) and the way a notebook does
(``step()``, ``train()``, ``set_cell()``, save and load, nonsense values), on an asyncio
loop of its own, as the kernel's. After every action it checks ``helpers.check_widget``: one
start, Q fits the world, inert rows of Q are 0, the statistics agree with the history, the
controls and the scene show the state, at most one run loop is alive, and no callback failed.
"""

from __future__ import annotations

import asyncio
import json
import math
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st
from hypothesis.stateful import (
    RuleBasedStateMachine,
    initialize,
    invariant,
    precondition,
    rule,
)
from traitlets import TraitError

import qwidget as qw
from qwidget.engine.agents import ALL_METHODS
from qwidget.engine.world import PIT_MODES, Cell
from qwidget.widget import running
from qwidget.widget.controls import TOOLS
from qwidget.widget.views import VIEWS

from .helpers import (
    SLIDERS,
    Sent,
    check_widget,
    click_cell,
    client_ready,
    error_text,
    live_tasks,
    mouse,
    training,
)

TOOL_NAMES = [name for name, _ in TOOLS]
#: Speeds from Python may be any whole number of milliseconds; the slider moves in tens.
SPEEDS = [0, 1, 3, 10, 1000]
#: Values no trait accepts, whatever its range.
NONSENSE = [None, "fast", "", math.nan, math.inf, -math.inf, -1, 10**6, [], {}]
KINDS = ["wall", "pit", "goal", "empty", "start", Cell.WALL, "lava", 9]


def press(button) -> None:
    """Click ``button`` as the browser would: a disabled button sends nothing."""
    if not button.disabled:
        button.click()


TRAITS = [
    *SLIDERS,
    *("preset", "edit_tool", "method", "pit_mode", "running", "show_policy", "view"),
    *("show_numbers", "show_dp_policy"),
]


def snapshot(w: qw.QLearningWidget) -> tuple:
    """What a failed call must leave as it was."""
    sim = w.simulation
    traits = {name: getattr(w, name) for name in [*TRAITS, "decay_epsilon"]}
    return sim, sim.world, sim.learner.q.copy(), sim.total_steps, traits


class WidgetMachine(RuleBasedStateMachine):
    def __init__(self) -> None:
        super().__init__()
        self.loop = asyncio.new_event_loop()
        self.folder = tempfile.TemporaryDirectory()
        self.saved: tuple[Path, dict] | None = None
        self.w: qw.QLearningWidget | None = None
        # Speed 0 steps for FAST_FRAME seconds per painted frame; shorter frames let the
        # machine take many more actions in the same time, with the same code path.
        self._frames = running.FAST_FRAME, running.FAST_PAUSE
        running.FAST_FRAME, running.FAST_PAUSE = 0.002, 0.0
        self.sent = Sent().__enter__()

    def teardown(self) -> None:
        try:
            if self.w is not None:
                self.act(self.w.close)
                assert live_tasks(self.loop, "_run") == []
                assert live_tasks(self.loop, "_train") == []
            leftovers = asyncio.all_tasks(self.loop)
            for task in leftovers:
                task.cancel()
            if leftovers:
                self.loop.run_until_complete(asyncio.gather(*leftovers, return_exceptions=True))
        finally:
            self.loop.close()
            self.sent.__exit__()
            running.FAST_FRAME, running.FAST_PAUSE = self._frames
            self.folder.cleanup()

    def act(self, action, settle: int = 3):
        """Do ``action`` as the kernel handles one message, then give the loop a few turns
        (enough for a cancelled task to finish and a running one to take a step or two)."""

        async def handle():
            result = action()
            for _ in range(settle):
                await asyncio.sleep(0)
            return result

        return self.loop.run_until_complete(handle())

    # -- the widget -------------------------------------------------------------------------

    @initialize(
        preset=st.sampled_from(qw.presets.names()),
        seed=st.one_of(st.none(), st.integers(0, 2**32)),
        method=st.sampled_from(list(ALL_METHODS)),
        speed=st.sampled_from(SPEEDS),
    )
    def make(self, preset, seed, method, speed) -> None:
        self.w = self.act(
            lambda: qw.QLearningWidget(preset=preset, seed=seed, method=method, speed=speed)
        )

    @invariant()
    def consistent(self) -> None:
        if self.w is not None:
            check_widget(self.w, self.loop)
        self.sent.clear()

    # -- the canvas -------------------------------------------------------------------------

    @rule(tool=st.sampled_from(TOOL_NAMES), x=st.integers(0, 11), y=st.integers(0, 7))
    def click_a_cell_with_a_tool(self, tool, x, y) -> None:
        w = self.w
        self.act(lambda: press(w._ui.tools[tool]))
        assert w.edit_tool == tool
        world = w.world
        before = world.cell(x, y) if x < world.cols and y < world.rows else None
        self.act(lambda: click_cell(w, x, y))
        if before is None:
            assert w.world is world  # a click beside the grid changes nothing
        elif tool == "reward":  # the cell's own reward changed, not its kind (not for a wall)
            assert (w.world.cells == world.cells).all()
            assert (w.world is world) == (before == Cell.WALL)
        elif w.world is not world:  # the click toggled the cell
            wanted = Cell.EMPTY if before == Cell.parse(tool) else Cell.parse(tool)
            assert w.world.cell(x, y) == wanted
        else:  # refused: the start, the last goal, or emptying an empty cell
            assert before in (Cell.START, Cell.GOAL, Cell.EMPTY)

    @rule(px=st.floats(-40, 1200), py=st.floats(-40, 800))
    def press_the_mouse_anywhere(self, px, py) -> None:
        self.act(lambda: mouse(self.w, "mouse_down", px, py))

    @rule(px=st.floats(-40, 1200), py=st.floats(-40, 800), leave=st.booleans())
    def move_the_mouse(self, px, py, leave) -> None:
        self.act(lambda: mouse(self.w, "mouse_move", px, py))
        if leave:
            self.act(lambda: mouse(self.w, "mouse_out", px, py))
            assert self.w._mouse.hover is None

    @rule()
    def reload_the_page(self) -> None:
        self.sent.clear()
        self.act(lambda: client_ready(self.w))
        commands = self.sent.commands()
        # Every layer is repainted from the state: cells, values, glyphs, and the curve.
        assert commands.count("fillStyledRects") >= 2 and "fillText" in commands

    # -- the controls -----------------------------------------------------------------------

    @rule(data=st.data())
    def switch_preset(self, data) -> None:
        options = [value for _, value in self.w._ui.preset.options]
        preset = data.draw(st.sampled_from(options))
        changed = preset != self.w.preset  # choosing the shown option again sends nothing
        self.act(lambda: setattr(self.w._ui.preset, "value", preset))
        assert self.w.preset == preset
        if changed:
            assert self.w.simulation.episode == 0 and not self.w.running
            if preset != "Custom":
                assert self.w.world == qw.presets.load(preset)

    @rule(name=st.sampled_from(SLIDERS), fraction=st.floats(0, 1))
    def move_a_slider(self, name, fraction) -> None:
        control = getattr(self.w._ui, name)
        ticks = round((control.max - control.min) / control.step)
        value = control.min + round(fraction * ticks) * control.step
        value = min(max(value, control.min), control.max)
        value = int(value) if name == "speed" else value
        self.act(lambda: setattr(control, "value", value))
        assert getattr(self.w, name) == control.value

    @rule(option=st.sampled_from(["decay", "policy", "numbers", "dp_policy"]))
    def toggle_an_option(self, option) -> None:
        control = getattr(self.w._ui, option)
        self.act(lambda: setattr(control, "value", not control.value))

    @rule(view=st.sampled_from(list(VIEWS)))
    def choose_a_view(self, view) -> None:
        self.act(lambda: setattr(self.w._ui.view, "value", view))
        assert self.w.view == view

    @rule(button=st.sampled_from(["sweep", "evaluate", "improve"]))
    def press_a_dynamic_programming_button(self, button) -> None:
        w = self.w

        def action() -> None:
            sweeps = sum(isinstance(r, qw.Sweep) for r in w.simulation.log)
            press(getattr(w._ui, button))
            if button != "improve" and not training(w):
                assert isinstance(w.simulation.last, qw.Sweep)
                assert sum(isinstance(r, qw.Sweep) for r in w.simulation.log) >= min(
                    sweeps + 1, w.simulation.log_size
                )

        self.act(action)

    @rule(mode=st.sampled_from(PIT_MODES))
    def choose_what_a_pit_does(self, mode) -> None:
        self.act(lambda: setattr(self.w._ui.pit_mode, "value", mode))
        assert self.w.world.pit == mode

    @rule(method=st.sampled_from(list(ALL_METHODS)))
    def choose_an_algorithm(self, method) -> None:
        self.act(lambda: setattr(self.w._ui.method, "value", method))
        assert self.w.simulation.learner.method == method

    @rule(data=st.data())
    def drag_a_rule_parameter(self, data) -> None:
        """A slider of n-step Sarsa, Sarsa(λ) or Dyna, shown or not, to a value it offers."""
        name = data.draw(st.sampled_from(["n_step", "lam", "planning_steps", "kappa"]))
        slider = getattr(self.w._ui.rules, name)
        if name in ("n_step", "planning_steps"):
            value = data.draw(st.integers(slider.min, slider.max))
        elif name == "kappa":
            value = 10.0 ** data.draw(st.integers(-6, 0))
        else:
            value = data.draw(st.sampled_from([0.0, 0.5, 0.9, 1.0]))
        self.act(lambda: setattr(slider, "value", value))
        assert getattr(self.w, name) == pytest.approx(value)

    # The "before" values are read inside the action: a running loop may take a step in
    # the same turn of the event loop, before the click is handled.

    @rule()
    def press_step(self) -> None:
        w, before = self.w, {}

        def action() -> None:
            before.update(steps=w.simulation.total_steps, disabled=w._ui.step.disabled)
            press(w._ui.step)

        self.act(action)
        if not before["disabled"]:
            assert not w.running and w.simulation.total_steps == before["steps"] + 1

    @rule()
    def press_run(self) -> None:
        w, before = self.w, {}

        def action() -> None:
            before.update(running=w.running, disabled=w._ui.run.disabled)
            press(w._ui.run)

        self.act(action)
        if not before["disabled"]:
            assert w.running != before["running"]

    @rule()
    def press_reset_agent(self) -> None:
        w = self.w

        def action() -> None:  # checked in the same turn, before a loop can step again
            sim = w.simulation
            episode, q = sim.episode, sim.learner.q.copy()
            press(w._ui.reset_agent)
            assert sim.state == w.world.start and sim.step_in_episode == 0
            assert sim.episode == episode and np.array_equal(sim.learner.q, q)

        self.act(action)

    @rule()
    def press_reset_all(self) -> None:
        w = self.w
        self.act(lambda: press(w._ui.reset_all))
        sim = w.simulation
        assert not w.running and not training(w)
        assert sim.episode == sim.total_steps == 0 and not sim.learner.q.any()

    @rule()
    def press_restore_map(self) -> None:
        w = self.w
        self.act(lambda: press(w._ui.restore))
        assert not w.running and w.simulation.episode == 0

    @rule(episodes=st.integers(1, 40))
    def press_train(self, episodes) -> None:
        w = self.w
        self.act(lambda: setattr(w._ui.episodes, "value", episodes))
        self.act(lambda: press(w._ui.train))

    @rule(milliseconds=st.integers(0, 12))
    def let_time_pass(self, milliseconds) -> None:
        self.loop.run_until_complete(asyncio.sleep(milliseconds / 1000))

    @rule()
    def pause_and_watch(self) -> None:
        w = self.w
        self.act(w.pause)
        steps, trains = w.simulation.total_steps, training(w)  # Pause lets it train
        self.loop.run_until_complete(asyncio.sleep(0.004))
        if not trains:
            assert w.simulation.total_steps == steps, "the agent kept stepping after Pause"

    @rule(
        clicks=st.lists(
            st.sampled_from(["run", "step", "pause", "speed", "reset_all", "train", "agent"]),
            min_size=2,
            max_size=6,
        ),
        speed=st.sampled_from(SPEEDS),
    )
    def click_rapidly(self, clicks, speed) -> None:
        """Several clicks handled before the loop gets a turn, as when messages queue up."""
        w, c = self.w, self.w._ui
        actions = {
            "run": lambda: press(c.run),
            "step": lambda: press(c.step),
            "pause": w.pause,
            "speed": lambda: setattr(c.speed, "value", speed),
            "reset_all": lambda: press(c.reset_all),
            "train": lambda: press(c.train),
            "agent": lambda: press(c.reset_agent),
        }

        def burst() -> None:
            for name in clicks:
                actions[name]()

        self.act(burst)

    # -- the notebook -----------------------------------------------------------------------

    @rule()
    def step_from_python(self) -> None:
        w = self.w

        def action() -> None:  # checked in the same turn, before a loop can step again
            steps = w.simulation.total_steps
            record = w.step()
            assert w.simulation.total_steps == steps + 1 and w.simulation.last is record
            assert w.panels.choice.value == qw.widget.panels.choice_html(record, w.world)

        self.act(action)

    @rule(episodes=st.integers(0, 25))
    def train_from_python(self, episodes) -> None:
        w, before = self.w, {}

        def action():
            before["episode"] = w.simulation.episode
            return w.train(episodes)

        rewards = self.act(action, settle=0)
        assert len(rewards) == episodes and not w.running
        assert w.simulation.episode == before["episode"] + episodes

    @rule(x=st.integers(-1, 12), y=st.integers(-1, 8), kind=st.sampled_from(KINDS))
    def set_cell_from_python(self, x, y, kind) -> None:
        w, before = self.w, []

        def action():
            before[:] = snapshot(w)
            try:
                return w.set_cell(x, y, kind)
            except ValueError as error:  # it says why, and nothing changed
                assert str(error) and w.world is before[1]
                assert np.array_equal(w.simulation.learner.q, before[2])
                return None

        new = self.act(action, settle=0)
        if new is not None:
            assert w.world.cell(x, y) == new

    @rule(name=st.sampled_from(TRAITS), value=st.sampled_from(NONSENSE))
    def type_nonsense(self, name, value) -> None:
        w = self.w

        def action() -> None:  # all in one turn: nothing else may change the state meanwhile
            before = snapshot(w)
            try:
                setattr(w, name, value)
            except TraitError as error:
                assert name in str(error) and repr(value)[:12] in str(error), str(error)
            else:
                raise AssertionError(f"{name} = {value!r} was accepted")
            after = snapshot(w)
            assert after[:2] == before[:2] and np.array_equal(after[2], before[2])
            assert after[3:] == before[3:]

        self.act(action, settle=0)

    @rule()
    def save(self) -> None:
        path, state = Path(self.folder.name) / "experiment.json", {}

        def action() -> None:
            self.w.save(path)
            state.update(json.loads(json.dumps(self.w.simulation.to_dict())))

        self.act(action, settle=0)
        written = json.loads(path.read_text(encoding="utf-8"))
        assert written == state
        self.saved = path, written

    @precondition(lambda self: self.saved is not None)
    @rule()
    def load(self) -> None:
        path, written = self.saved
        loaded = qw.Simulation.load(path)
        assert json.loads(json.dumps(loaded.to_dict())) == written
        self.act(lambda: self.w.set_simulation(loaded))
        assert self.w.simulation is loaded and not self.w.running


WidgetMachine.TestCase.settings = settings(
    max_examples=50,
    stateful_step_count=60,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
TestWidgetMachine = WidgetMachine.TestCase


# -- what the machine found, pinned down as plain examples ------------------------------------


def on_a_loop(body) -> None:
    """Run ``body()`` (a coroutine function) on a fresh event loop, as the kernel's."""
    asyncio.run(body())


def test_pause_just_after_a_speed_change_stops_the_agent():
    """Before Python 3.12, ``asyncio.wait_for`` swallowed a cancellation that arrived together
    with the speed change's wake-up: Pause then left a loop stepping on its own."""

    async def body():
        w = qw.QLearningWidget(seed=0, speed=500)
        w.run()
        await asyncio.sleep(0.02)  # the loop is asleep between two steps
        w._ui.speed.value = 400  # wakes it...
        w.pause()  # ...and Pause arrives before it runs again
        steps = w.simulation.total_steps
        await asyncio.sleep(0.6)
        assert w.simulation.total_steps == steps and not w.running
        assert live_tasks(asyncio.get_running_loop()) == []
        w.run()  # and Run again starts exactly one loop
        await asyncio.sleep(0.01)
        assert live_tasks(asyncio.get_running_loop()) == [w._runner.task]
        w.close()

    on_a_loop(body)


def test_a_double_click_on_train_leaves_run_and_step_usable():
    """Train, then Train again (Stop) before training had its first turn: the task never
    ran, so its clean-up never ran, and Run and Step stayed disabled for good."""

    async def body():
        w = qw.QLearningWidget(seed=0)
        w._ui.train.click()
        w._ui.train.click()
        await asyncio.sleep(0.01)
        assert not w._ui.run.disabled and not w._ui.step.disabled
        assert w._ui.train.description == "▶▶ episodes"
        assert w._ui.progress.layout.visibility == "hidden"
        check_widget(w, asyncio.get_running_loop())
        w.close()

    on_a_loop(body)


def test_train_stop_train_shows_the_second_training():
    """The first training's clean-up, arriving late, used to reset the controls while the
    second training ran: Run and Step enabled, no progress bar, the button not "Stop"."""

    async def body():
        w = qw.QLearningWidget(preset="FrozenLake8x8", seed=0)
        w._ui.episodes.value = 100_000
        w._ui.train.click()
        await asyncio.sleep(0.02)
        w._ui.train.click()  # Stop
        w._ui.train.click()  # Train again, before the first has wound down
        await asyncio.sleep(0.05)
        assert training(w) and w._ui.train.description == "■ Stop"
        assert w._ui.run.disabled and w._ui.progress.layout.visibility == "visible"
        check_widget(w, asyncio.get_running_loop())
        w.close()

    on_a_loop(body)


def test_a_new_algorithm_stops_training_the_old_experiment():
    """Switching the algorithm while Train N ran used to go on training the new, fresh
    simulation with the rest of the old request."""

    async def body():
        w = qw.QLearningWidget(seed=0)
        w._ui.episodes.value = 100_000
        w._ui.train.click()
        await asyncio.sleep(0.05)
        w._ui.method.value = "sarsa"
        await asyncio.sleep(0.2)
        assert not training(w) and w.simulation.episode == 0
        assert not w._ui.run.disabled
        check_widget(w, asyncio.get_running_loop())
        w.close()

    on_a_loop(body)


def test_training_in_the_background_keeps_the_screen_up_to_date():
    """The grid, the counters and the curve follow Train N as it goes, not only at the end."""

    async def body():
        w = qw.QLearningWidget(preset="FrozenLake8x8", seed=0)
        w._ui.episodes.value = 100_000
        w._ui.train.click()
        loop = asyncio.get_running_loop()
        seen = set()
        for _ in range(20):
            await asyncio.sleep(0.02)
            check_widget(w, loop)  # what is shown is what the engine holds, at every turn
            seen.add(w.simulation.episode)
        assert len(seen) > 3
        w.close()

    on_a_loop(body)


def test_a_cell_that_becomes_a_restart_pit_forgets_its_q_values():
    """In restart mode the agent never stands on a pit; the cell's old Q values lingered,
    stretching the colour scale and showing up in the saved file."""
    w = qw.QLearningWidget(preset="Simple", seed=0, epsilon=0.5)
    w.pit_mode = "restart"
    w.train(200)
    state = w.world.state_of(2, 2)
    assert w.simulation.learner.q[state].any()  # learned something there
    w.set_cell(2, 2, "pit")
    assert not w.simulation.learner.q[state].any()
    check_widget(w)
    # Q* agrees: a restart pit is inert, like a wall.
    assert not qw.value_iteration(w.world, gamma=0.9)[state].any()
    w.close()


def test_clicks_in_a_subshell_and_cells_in_the_main_thread_take_turns():
    """With ipykernel 7, JupyterLab sends widget messages on a kernel subshell: callbacks,
    and a loop started by Run, live in that thread while cells run in the main thread. Both
    used to step the same engine at once ("generator already executing", then a dead
    random stream; in the browser, a crashed kernel)."""
    w = qw.QLearningWidget(preset="Cliff", seed=0, speed=0)
    started, stop = threading.Event(), threading.Event()

    def subshell() -> None:  # its own thread and event loop, like ipykernel's subshells
        async def clicks() -> None:
            turn = 0
            while not stop.is_set():
                if not w.running:
                    w._ui.run.click()  # Run: the loop lives on this thread's loop
                started.set()
                turn += 1
                w._ui.speed.value = (0, 10)[turn % 2]
                click_cell(w, turn % 5, 1)
                mouse(w, "mouse_move", 10 * (turn % 30), 40)
                await asyncio.sleep(0.002)
            if w.running:
                w._ui.run.click()
            await asyncio.sleep(0.01)

        asyncio.run(clicks())

    thread = threading.Thread(target=subshell)
    thread.start()
    try:
        assert started.wait(10)
        deadline, turn = time.monotonic() + 1.5, 0
        while time.monotonic() < deadline:  # cells, in the main thread, meanwhile
            turn += 1
            w.step()
            w.alpha = (0.1, 0.5)[turn % 2]
            if turn % 7 == 0:
                w.train(2)  # pauses; the subshell presses Run again
            if turn % 11 == 0:
                w.reset_agent()
            with running.LOCK:  # a moment when neither thread is half-way through anything
                check_widget(w, controls=False)
            time.sleep(0.001)
    finally:
        stop.set()
        thread.join(10)
    assert not thread.is_alive()
    assert error_text(w) == ""
    assert not w.running and w._runner.task is None
    check_widget(w)
    w.close()
