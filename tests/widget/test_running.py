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
        assert w.running and w.controls.run.description == "⏸ Pause"
        await until(lambda: w.simulation.total_steps >= 5)
        w.pause()
        steps = w.simulation.total_steps
        await asyncio.sleep(0.1)
        assert w.simulation.total_steps == steps and not w.running
        assert w.controls.run.description == "▶ Run"
        assert f"{w.simulation.step_in_episode} Step" in w.stats_panel.value.replace(
            "</b><span>", " "
        ).replace('<b class="qw-num qw-stat-1">', "")
        w.close()

    scenario(body)


def test_the_run_button_toggles_and_running_twice_starts_one_loop():
    async def body():
        w = qw.QLearningWidget(seed=0, speed=20)
        w.controls.run.click()
        task = w._task
        w.run()
        w.running = True
        assert w._task is task
        tasks = [t for t in asyncio.all_tasks() if t is not asyncio.current_task()]
        assert len(tasks) == 1
        w.controls.run.click()
        assert not w.running and w._task is None
        await asyncio.sleep(0)
        assert task.cancelled() or task.done()
        w.close()

    scenario(body)


def test_sliders_and_clicks_work_while_running():
    async def body():
        w = qw.QLearningWidget(seed=0, speed=0)
        w.run()
        await until(lambda: w.simulation.total_steps > 100)
        w.controls.alpha.value = 0.5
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
        w.controls.step.click()
        steps = w.simulation.total_steps
        await asyncio.sleep(0.12)
        assert not w.running and w.simulation.total_steps == steps
        w.close()

    scenario(body)


def test_closing_the_widget_stops_its_loop():
    async def body():
        w = qw.QLearningWidget(seed=0, speed=10)
        w.run()
        task = w._task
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
        assert w.controls.run.description == "▶ Run"
        w.close()

    scenario(body)


def test_reset_all_and_a_new_environment_pause_the_run():
    async def body():
        w = qw.QLearningWidget(seed=0, speed=10)
        w.run()
        await until(lambda: w.simulation.total_steps >= 2)
        w.controls.reset_all.click()
        assert not w.running and w.simulation.total_steps == 0
        w.run()
        w.preset = "Maze"
        assert not w.running and w.world.name == "Maze"
        w.close()

    scenario(body)


def test_train_button_trains_in_the_background_with_progress():
    async def body():
        w = qw.QLearningWidget(seed=0)
        w.controls.episodes.value = 300
        w.controls.train.click()
        assert w.controls.train.description == "■ Stop" and w.controls.run.disabled
        assert w.controls.progress.layout.visibility == "visible"
        await until(lambda: w._train_task is None)
        assert w.simulation.episode == 300 and w.controls.progress.value == 300
        assert w.controls.train.description == "⚡ episodes" and not w.controls.run.disabled
        assert w.controls.progress.layout.visibility == "hidden"
        assert "Trained 300 episodes" in w.status.value
        reference = qw.QLearningWidget(seed=0)
        reference.train(300)  # chunks give the same result as one call
        assert (reference.simulation.learner.q == w.simulation.learner.q).all()
        w.close()

    scenario(body)


def test_train_button_again_stops_training():
    async def body():
        w = qw.QLearningWidget(preset="FrozenLake8x8", seed=0)
        w.controls.episodes.value = 100_000
        w.controls.train.click()
        await until(lambda: w.controls.progress.value > 0)
        task = w._train_task
        w.controls.train.click()
        await until(task.done)
        assert 0 < w.simulation.episode < 100_000
        assert "Stopped after" in w.status.value
        w.close()

    scenario(body)


def test_run_outside_an_event_loop_explains_itself(widget):
    with pytest.raises(RuntimeError, match="running asyncio event loop"):
        widget.run()
    assert not widget.running and widget._task is None
