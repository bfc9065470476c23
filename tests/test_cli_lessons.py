"""``python -m qwidget lessons``: the copy, the manifest, and a student's work kept by content."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

import qwidget
from qwidget.cli import main, open_lab
from qwidget.cli.copy_lessons import MANIFEST, copy_lessons
from qwidget.cli.lessons_source import content_hash, lesson_files, lessons_folder

REPO = Path(__file__).resolve().parent.parent


@pytest.fixture
def source(tmp_path):
    """A small stand-in for the installed lessons, so tests can make a "newer version"."""
    folder = tmp_path / "installed"
    folder.mkdir()
    (folder / "README.md").write_text("# The lessons\n")
    (folder / "00_welcome.ipynb").write_text('{"cells": ["welcome v1"]}\n')
    (folder / "01_grid.ipynb").write_text('{"cells": ["grid v1"]}\n')
    (folder / ".ipynb_checkpoints").mkdir()
    (folder / ".ipynb_checkpoints" / "00_welcome-checkpoint.ipynb").write_text("scratch")
    return folder


def test_the_installed_lessons_are_the_repositorys_notebooks():
    # In this editable install the CLI reads notebooks/ itself: no copy in the tree to drift.
    assert lessons_folder() == REPO / "notebooks"
    names = lesson_files()
    assert "00_welcome.ipynb" in names and "10_write_the_algorithm.ipynb" in names
    assert {"README.md", "LICENSE", "app.ipynb"} <= set(names)
    assert not any(name.startswith(".") or "/." in name for name in names)


def test_first_copy_writes_every_lesson_and_says_how_to_open(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["lessons"]) == 0
    out = capsys.readouterr().out
    folder = tmp_path / "qwidget-lessons"
    for name in lesson_files():
        assert (folder / name).read_bytes() == (lessons_folder() / name).read_bytes()
        assert name in out
    assert f"Wrote {len(lesson_files())} files into {folder} (qwidget {qwidget.__version__})" in out
    assert "jupyter lab" in out and "--open" in out
    manifest = json.loads((folder / MANIFEST).read_text())
    assert manifest["qwidget_version"] == qwidget.__version__
    assert manifest["files"]["03_the_update_rule.ipynb"] == {
        "sha256": content_hash(lessons_folder() / "03_the_update_rule.ipynb"),
        "version": qwidget.__version__,
    }


def test_checkpoints_never_reach_students(tmp_path, source):
    report = copy_lessons(tmp_path / "out", source=source, version="1.0.0")
    assert sorted(r.name for r in report.results) == [
        "00_welcome.ipynb",
        "01_grid.ipynb",
        "README.md",
    ]
    assert not (tmp_path / "out" / ".ipynb_checkpoints").exists()


def test_a_changed_notebook_is_kept_even_with_an_older_time(tmp_path, source):
    out = tmp_path / "out"
    copy_lessons(out, source=source, version="1.0.0")
    mine = out / "00_welcome.ipynb"
    mine.write_text('{"cells": ["welcome v1", "my notes"]}\n')
    # Judged by content, not by time: an old modification time changes nothing.
    import os

    os.utime(mine, (0, 0))
    (out / "01_grid.ipynb").unlink()  # a deleted lesson comes back
    report = copy_lessons(out, source=source, version="1.0.0")
    assert [(r.name, r.action) for r in report.results] == [
        ("00_welcome.ipynb", "kept"),
        ("01_grid.ipynb", "new"),
        ("README.md", "up to date"),
    ]
    assert "my notes" in mine.read_text()
    text = "\n".join(report.lines())
    assert "Kept 1 file you changed" in text and "00_welcome.ipynb" in text
    # Run a third time: still recognised as changed (the manifest keeps the original hash).
    assert copy_lessons(out, source=source, version="1.0.0").named("kept")[0].name == (
        "00_welcome.ipynb"
    )


def test_upgrade_brings_unchanged_copies_up_and_keeps_changed_ones(tmp_path, source):
    out = tmp_path / "out"
    copy_lessons(out, source=source, version="1.0.0")
    (out / "00_welcome.ipynb").write_text("my own welcome\n")
    (source / "00_welcome.ipynb").write_text('{"cells": ["welcome v2"]}\n')
    (source / "01_grid.ipynb").write_text('{"cells": ["grid v2"]}\n')

    plain = copy_lessons(out, source=source, version="1.1.0")
    assert (out / "01_grid.ipynb").read_text() == '{"cells": ["grid v1"]}\n'
    assert [r.name for r in plain.named("outdated")] == ["01_grid.ipynb"]
    assert "--upgrade" in "\n".join(plain.lines())

    upgraded = copy_lessons(out, source=source, version="1.1.0", upgrade=True)
    assert [(r.name, r.detail) for r in upgraded.named("upgraded")] == [
        ("01_grid.ipynb", "1.0.0 -> 1.1.0")
    ]
    assert (out / "01_grid.ipynb").read_text() == '{"cells": ["grid v2"]}\n'
    assert (out / "00_welcome.ipynb").read_text() == "my own welcome\n"
    assert [r.name for r in upgraded.named("kept")] == ["00_welcome.ipynb"]
    manifest = json.loads((out / MANIFEST).read_text())
    assert manifest["qwidget_version"] == "1.1.0"
    assert manifest["files"]["01_grid.ipynb"]["version"] == "1.1.0"


def test_force_replaces_everything(tmp_path, source):
    out = tmp_path / "out"
    copy_lessons(out, source=source, version="1.0.0")
    (out / "00_welcome.ipynb").write_text("my own welcome\n")
    report = copy_lessons(out, source=source, version="1.0.0", force=True)
    assert [r.name for r in report.named("replaced")] == ["00_welcome.ipynb"]
    assert (out / "00_welcome.ipynb").read_text() == '{"cells": ["welcome v1"]}\n'


def test_a_file_that_was_there_before_is_kept(tmp_path, source):
    out = tmp_path / "out"
    out.mkdir()
    (out / "00_welcome.ipynb").write_text("a student's file of the same name\n")
    report = copy_lessons(out, source=source, version="1.0.0", upgrade=True)
    assert report.named("kept")[0].detail == "not written by this command"
    assert (out / "00_welcome.ipynb").read_text() == "a student's file of the same name\n"


def test_a_broken_manifest_keeps_every_differing_file(tmp_path, source):
    out = tmp_path / "out"
    copy_lessons(out, source=source, version="1.0.0")
    (out / MANIFEST).write_text("{not json")
    (out / "01_grid.ipynb").write_text("changed\n")
    report = copy_lessons(out, source=source, version="1.0.0", upgrade=True)
    assert [r.name for r in report.named("kept")] == ["01_grid.ipynb"]


def test_a_file_in_place_of_the_folder_is_refused(tmp_path, capsys):
    target = tmp_path / "lessons.txt"
    target.write_text("not a folder")
    assert main(["lessons", str(target)]) == 2
    assert f"{target} is a file" in capsys.readouterr().err
    assert target.read_text() == "not a folder"


def test_open_says_how_to_install_jupyterlab_when_missing(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(open_lab.importlib.util, "find_spec", lambda name: None)
    assert main(["lessons", str(tmp_path / "l"), "--open"]) == 1
    err = capsys.readouterr().err
    assert "JupyterLab is not installed" in err and "pip install jupyterlab" in err
    assert (tmp_path / "l" / "00_welcome.ipynb").is_file()  # the copy still happened


def test_open_starts_jupyterlab_in_the_folder(tmp_path):
    started = []
    folder = tmp_path / "l"
    folder.mkdir()
    status = open_lab.open_in_jupyterlab(
        folder, run=lambda cmd, cwd: started.append((cmd, cwd)) or 0
    )
    assert status == 0
    [(command, cwd)] = started
    assert cwd == folder
    assert command[:3] == [sys.executable, "-m", "jupyterlab"]
    assert f"--ServerApp.root_dir={folder}" in command


def test_version_and_help_from_the_command_line():
    run = [sys.executable, "-m", "qwidget"]
    version = subprocess.run([*run, "--version"], capture_output=True, text=True, check=True)
    assert version.stdout.strip() == f"qwidget {qwidget.__version__}"
    help_text = subprocess.run([*run, "--help"], capture_output=True, text=True, check=True).stdout
    for command in ("lessons", "doctor", "new-lesson", "answers"):
        assert command in help_text
