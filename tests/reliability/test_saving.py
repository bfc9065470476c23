"""Saving never destroys work: the file is written beside the old one and renamed over it.

Each test makes a save fail in a different way (the write, the flush to disk, the rename, an
interrupt, a killed process, a state that cannot be written) and checks that the file saved
before is still there, byte for byte, and still loads.
"""

from __future__ import annotations

import asyncio
import json
import os
import signal
import stat
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import qwidget as qw
from qwidget.engine import experiment

from .helpers import check_engine


def trained(seed: int, episodes: int = 30) -> qw.Simulation:
    world = qw.presets.load("Walls")
    sim = qw.Simulation(world, qw.QLearner(world.n_states, seed=seed))
    sim.train(episodes)
    return sim


@pytest.fixture
def saved(tmp_path):
    """An experiment saved at ``run.json``; returns (path, its bytes)."""
    path = tmp_path / "run.json"
    trained(seed=1).save(path)
    return path, path.read_bytes()


def assert_intact(path, before: bytes) -> None:
    assert path.read_bytes() == before
    assert sorted(p.name for p in path.parent.iterdir()) == [path.name]  # no temporary left
    check_engine(qw.Simulation.load(path))


def test_a_failing_flush_to_disk_leaves_the_old_file(saved, monkeypatch):
    path, before = saved

    def no_space(fd):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(experiment.os, "fsync", no_space)
    with pytest.raises(OSError, match="No space left"):
        trained(seed=2).save(path)
    monkeypatch.undo()
    assert_intact(path, before)


def test_an_interrupt_during_the_write_leaves_the_old_file(saved, monkeypatch):
    path, before = saved
    real = os.fdopen

    class Interrupted:
        def __init__(self, file):
            self.file = file

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.file.close()

        def write(self, text):
            self.file.write(text[:100])
            raise KeyboardInterrupt  # the teacher pressed Interrupt mid-save

    monkeypatch.setattr(experiment.os, "fdopen", lambda *a, **k: Interrupted(real(*a, **k)))
    with pytest.raises(KeyboardInterrupt):
        trained(seed=2).save(path)
    monkeypatch.undo()
    assert_intact(path, before)


def test_a_state_that_cannot_be_written_never_touches_the_file(saved):
    path, before = saved
    broken = trained(seed=2)
    broken.learner.q[0, 0] = np.nan  # JSON has no NaN: refuse before writing anything
    with pytest.raises(ValueError, match="Out of range float"):
        broken.save(path)
    assert_intact(path, before)


def test_a_killed_process_mid_save_leaves_the_old_file(saved, tmp_path):
    """The kernel dies (or is restarted) half-way through writing: the old file survives."""
    path, before = saved
    script = textwrap.dedent(
        f"""
        import os, sys, time
        import qwidget as qw
        from qwidget.engine import experiment
        real = os.fdopen
        class Slow:
            def __init__(self, file): self.file = file
            def __enter__(self): return self
            def __exit__(self, *exc): self.file.close()
            def write(self, text):
                self.file.write(text[: len(text) // 2]); self.file.flush()
                print("half", flush=True); time.sleep(60)
            def flush(self): pass
            def fileno(self): return self.file.fileno()
        experiment.os.fdopen = lambda *a, **k: Slow(real(*a, **k))
        world = qw.presets.load("Simple")
        sim = qw.Simulation(world, qw.QLearner(world.n_states, seed=5))
        sim.train(50)
        sim.save({str(path)!r})
        """
    )
    child = subprocess.Popen(
        [sys.executable, "-c", script], stdout=subprocess.PIPE, text=True, start_new_session=True
    )
    try:
        assert child.stdout.readline().strip() == "half"
        os.killpg(child.pid, signal.SIGKILL)
    finally:
        child.wait(timeout=30)
    assert path.read_bytes() == before
    check_engine(qw.Simulation.load(path))
    # What the killed save left is a hidden temporary beside it, never the file itself.
    leftovers = [p.name for p in tmp_path.iterdir() if p.name != path.name]
    assert all(name.startswith(".run.json.") for name in leftovers)


def test_a_save_into_a_missing_folder_fails_cleanly(tmp_path):
    with pytest.raises(FileNotFoundError):
        trained(seed=1).save(tmp_path / "no such folder" / "run.json")
    assert list(tmp_path.iterdir()) == []


def test_a_save_onto_a_folder_fails_and_keeps_the_folder(tmp_path):
    folder = tmp_path / "lesson"
    folder.mkdir()
    (folder / "notes.txt").write_text("keep me")
    with pytest.raises(IsADirectoryError):
        trained(seed=1).save(folder)
    assert (folder / "notes.txt").read_text() == "keep me"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["lesson"]


def test_saving_again_keeps_the_files_permissions(tmp_path):
    path = tmp_path / "shared.json"
    trained(seed=1).save(path)
    # A new file gets the usual permissions (not the private 0600 of a temporary file).
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~umask
    path.chmod(0o644)
    trained(seed=2).save(path)
    assert stat.S_IMODE(path.stat().st_mode) == 0o644


def test_saving_through_a_link_keeps_the_link(tmp_path):
    real = tmp_path / "real.json"
    link = tmp_path / "link.json"
    trained(seed=1).save(real)
    link.symlink_to(real)
    sim = trained(seed=2, episodes=7)
    sim.save(link)
    assert link.is_symlink() and qw.Simulation.load(real).episode == 7


def test_a_save_while_the_widget_runs_is_a_consistent_snapshot(tmp_path):
    path = tmp_path / "live.json"

    async def body():
        w = qw.QLearningWidget(preset="Cliff", seed=0, speed=0)
        w.run()
        for _ in range(5):
            await asyncio.sleep(0.01)
            w.save(path)
            loaded = qw.Simulation.load(path)
            check_engine(loaded)
            assert loaded.total_steps <= w.simulation.total_steps
        assert w.running and w.errors.outputs == ()
        w.close()

    asyncio.run(body())


def test_loading_never_changes_the_file(saved):
    path, before = saved
    mtime = path.stat().st_mtime_ns
    for _ in range(3):
        sim = qw.Simulation.load(path)
        sim.train(5)
    assert path.read_bytes() == before and path.stat().st_mtime_ns == mtime


def test_the_widget_saves_the_same_way(tmp_path, monkeypatch):
    path = tmp_path / "widget.json"
    w = qw.QLearningWidget(seed=0)
    w.train(10)
    w.save(path)
    before = path.read_bytes()
    w.train(10)

    def refuse(*args):
        raise OSError("rename refused")

    monkeypatch.setattr(experiment.os, "replace", refuse)
    with pytest.raises(OSError):
        w.save(path)
    monkeypatch.undo()
    assert path.read_bytes() == before
    assert json.loads(before)["simulation"]["episode"] == 10
    w.close()
