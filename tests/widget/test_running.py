"""Run, Pause, Step and Train on an asyncio loop, as in a kernel: nothing blocks, one loop only."""

from __future__ import annotations

import asyncio

import pytest

import qwidget as qw
from qwidget.engine.world import Cell

from .test_app import click


def scenario(coroutine_function):
    """Run an async test body on a fresh event loop (the kernel's loop, in Jupyter)."""
    return asyncio.run(coroutine_function())


async def until(condition, timeout: float = 5.0) -> None:
    """Yield to the loop until ``condition()`` holds."""
    loop = asyncio.get_running_loop()
    deadline = loop.time() + timeout
    while not condition():
        if loop.time() > deadline:
            raise AssertionError("timed out")
        await asyncio.sleep(0.005)


def test_run_steps_on_its_own_and_pause_stops_it():
    async def body():
        w = qw.QLearningWidget(seed=0, speed=10)
        w.run()
        assert w.running and w._ui.run.description == "▮▮ Pause"
        await until(lambda: w.simulation.total_steps >= 5)
        w.pause()
        steps = w.simulation.total_steps
        await asyncio.sleep(0.1)
        assert w.simulation.total_steps == steps and not w.running
        assert w._ui.run.description == "▶ Run"
        assert f"{w.simulation.step_in_episode} Step" in w.panels.stats.value.replace(
            "</b><span>", " "
        ).replace('<b class="qw-num qw-stat-1">', "")
        w.close()

    scenario(body)


def test_the_run_button_toggles_and_running_twice_starts_one_loop():
    async def body():
        w = qw.QLearningWidget(seed=0, speed=20)
        w._ui.run.click()
        task = w._runner.task
        w.run()
        w.running = True
        assert w._runner.task is task
        tasks = [t for t in asyncio.all_tasks() if t is not asyncio.current_task()]
        assert len(tasks) == 1
        w._ui.run.click()
        assert not w.running and w._runner.task is None
        await asyncio.sleep(0)
        assert task.cancelled() or task.done()
        w.close()

    scenario(body)


def test_sliders_and_clicks_work_while_running():
    async def body():
        w = qw.QLearningWidget(seed=0, speed=0)
        w.run()
        await until(lambda: w.simulation.total_steps > 100)
        w._ui.alpha.value = 0.5
        click(w, 3, 1)
        w.set_cell(1, 3, "pit")
        before = w.simulation.total_steps
        await until(lambda: w.simulation.total_steps > before + 100)
        assert w.simulation.learner.alpha == 0.5
        assert w.world.cell(3, 1) == Cell.WALL and w.world.cell(1, 3) == Cell.PIT
        assert w.running and w.errors.outputs == ()
        w.close()

    scenario(body)


def test_the_fastest_speed_runs_many_steps_per_painted_frame(monkeypatch):
    async def body():
        w = qw.QLearningWidget(seed=0, speed=0)
        frames = []
        original = w.render
        monkeypatch.setattr(w, "render", lambda full=False: frames.append(1) or original(full))
        w.run()
        await until(lambda: len(frames) >= 3)
        w.pause()
        assert w.simulation.total_steps / len(frames) > 20
        w.close()

    scenario(body)


def test_a_slow_speed_paints_every_step_and_a_faster_one_wakes_the_loop():
    async def body():
        w = qw.QLearningWidget(seed=0, speed=1000)
        w.run()
        await until(lambda: w.simulation.total_steps == 1)
        w.speed = 10  # no need to sit out the rest of the second
        await until(lambda: w.simulation.total_steps >= 4, timeout=0.8)
        w.close()

    scenario(body)


def test_step_button_pauses_then_steps():
    async def body():
        w = qw.QLearningWidget(seed=0, speed=50)
        w.run()
        await until(lambda: w.simulation.total_steps >= 1)
        w._ui.step.click()
        steps = w.simulation.total_steps
        await asyncio.sleep(0.12)
        assert not w.running and w.simulation.total_steps == steps
        w.close()

    scenario(body)


def test_closing_the_widget_stops_its_loop():
    async def body():
        w = qw.QLearningWidget(seed=0, speed=10)
        w.run()
        task = w._runner.task
        await until(lambda: w.simulation.total_steps >= 2)
        w.close()
        await asyncio.sleep(0.05)
        steps = w.simulation.total_steps
        await asyncio.sleep(0.05)
        assert task.done() and w.simulation.total_steps == steps

    scenario(body)


def test_an_error_in_the_loop_is_shown_and_stops_the_run(monkeypatch):
    async def body():
        w = qw.QLearningWidget(seed=0, speed=10)

        def broken():
            raise RuntimeError("the engine broke")

        monkeypatch.setattr(w.simulation, "step", broken)
        w.run()
        await until(lambda: not w.running)
        shown = "".join(output.get("text", "") for output in w.errors.outputs)
        assert "RuntimeError: the engine broke" in shown
        assert w._ui.run.description == "▶ Run"
        w.close()

    scenario(body)


def test_reset_all_and_a_new_environment_pause_the_run():
    async def body():
        w = qw.QLearningWidget(seed=0, speed=10)
        w.run()
        await until(lambda: w.simulation.total_steps >= 2)
        w._ui.reset_all.click()
        assert not w.running and w.simulation.total_steps == 0
        w.run()
        w.preset = "Maze"
        assert not w.running and w.world.name == "Maze"
        w.close()

    scenario(body)


def test_train_button_trains_in_the_background_with_progress():
    async def body():
        w = qw.QLearningWidget(seed=0)
        w._ui.episodes.value = 300
        w._ui.train.click()
        assert w._ui.train.description == "■ Stop" and w._ui.run.disabled
        assert w._ui.progress.layout.visibility == "visible"
        await until(lambda: w._runner.state == "idle")
        assert w.simulation.episode == 300 and w._ui.progress.value == 300
        assert w._ui.train.description == "▶▶ episodes" and not w._ui.run.disabled
        assert w._ui.progress.layout.visibility == "hidden"
        assert "Trained 300 episodes" in w.panels.status.value
        reference = qw.QLearningWidget(seed=0)
        reference.train(300)  # chunks give the same result as one call
        assert (reference.simulation.learner.q == w.simulation.learner.q).all()
        w.close()

    scenario(body)


def test_train_button_again_stops_training():
    async def body():
        w = qw.QLearningWidget(preset="FrozenLake8x8", seed=0)
        w._ui.episodes.value = 100_000
        w._ui.train.click()
        await until(lambda: w._ui.progress.value > 0)
        task = w._runner.task
        w._ui.train.click()
        await until(task.done)
        assert 0 < w.simulation.episode < 100_000
        assert "Stopped after" in w.panels.status.value
        w.close()

    scenario(body)


def test_run_outside_an_event_loop_explains_itself(widget):
    with pytest.raises(RuntimeError, match="running asyncio event loop"):
        widget.run()
    assert not widget.running and widget._runner.task is None


def test_a_run_nobody_uses_pauses_by_itself_and_the_status_says_why():
    async def body():
        w = qw.QLearningWidget(seed=0, speed=1)
        now = [0.0]
        w._runner.clock = lambda: now[0]  # the idle rule's clock, injected
        w._view_count = 1  # what the browser sends once it shows the widget
        w.run()
        await until(lambda: w.simulation.total_steps >= 2)
        now[0] += 599
        w._ui.alpha.value = 0.5  # a slider moved: someone is there
        now[0] += 599
        steps = w.simulation.total_steps
        await until(lambda: w.simulation.total_steps > steps + 2)
        assert w.running
        now[0] += 2
        await until(lambda: not w.running)
        status = w.panels.status.value
        assert "Paused: nobody has used the widget for 10 minutes" in status
        assert "qw-warn" in status and w._ui.run.description == "▶ Run"
        assert w.errors.outputs == () and w._runner.task is None
        w.run()  # Run again goes on
        await until(lambda: w.simulation.total_steps > steps + 5)
        w.close()

    scenario(body)


def test_a_run_with_no_view_pauses_after_the_idle_time_the_widget_was_given():
    async def body():
        w = qw.QLearningWidget(seed=0, speed=1, idle_after=120)
        now = [0.0]
        w._runner.clock = lambda: now[0]
        assert w._view_count == 0  # ipywidgets counts views only when this starts at 0
        w.run()
        now[0] += 100
        w.alpha = 0.2  # a cell of code: an interaction, but not a view
        await until(lambda: w.simulation.total_steps >= 3)
        now[0] += 21
        await until(lambda: not w.running)
        assert "no view of the widget has been open for 2 minutes" in w.panels.status.value
        w.idle_after = None
        w.run()
        now[0] += 10**6
        steps = w.simulation.total_steps
        await until(lambda: w.simulation.total_steps > steps + 3)
        assert w.running
        w.close()

    scenario(body)
