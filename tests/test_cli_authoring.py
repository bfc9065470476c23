"""``python -m qwidget new-lesson`` and ``answers``: a skeleton that runs, the engine's numbers."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from qwidget.cli import main
from qwidget.cli.new_lesson import lesson_skeleton, widget_takes_locked


def code_of(notebook: dict) -> list[str]:
    return [cell["source"] for cell in notebook["cells"] if cell["cell_type"] == "code"]


def test_the_skeleton_has_the_parts_of_a_lesson():
    notebook = lesson_skeleton("week-3")
    text = "\n".join(cell["source"] for cell in notebook["cells"])
    assert notebook["cells"][0]["source"].startswith("# TODO")
    for part in (
        "**Goal.**",
        "## Predict first",
        "qw.QLearningWidget(",
        "lessons.exercise(",
        'lessons.check("week-3-first-update", answer)',
        "## Summary",
    ):
        assert part in text
    assert len({cell["id"] for cell in notebook["cells"]}) == len(notebook["cells"])


@pytest.mark.parametrize("locked", [False, True])
def test_the_widget_cell_locks_controls_only_where_the_widget_can(locked):
    widget_cell = next(c for c in code_of(lesson_skeleton("l", locked=locked)) if "Widget(" in c)
    assert ("locked=['preset', 'method']" in widget_cell) is locked


def test_by_default_the_skeleton_follows_the_installed_widget():
    widget_cell = next(c for c in code_of(lesson_skeleton("l")) if "Widget(" in c)
    assert ("locked=" in widget_cell) is widget_takes_locked()


@pytest.fixture
def forget_my_lesson():
    """The skeleton's exercise is a teacher's: leave the registry as the other tests expect."""
    from qwidget.lessons import answers

    yield
    answers._forget("my-lesson-first-update")
    answers._REGISTRY.pop("my-lesson-first-update", None)


def test_the_exercise_accepts_the_engines_answer_and_hides_it(capsys, forget_my_lesson):
    namespace: dict = {}
    cells = code_of(lesson_skeleton("my-lesson", locked=False))
    for source in cells:
        if "QLearningWidget(" in source:
            continue  # the widget itself is run by the nbval test below
        exec(source.replace("answer = ...", "answer = -0.1"), namespace)
    out = capsys.readouterr().out
    assert "✅ Right!" in out
    assert out.strip().endswith("-0.1")  # the confirmed cell shows the engine's working
    exec(cells[-2], namespace)  # with the placeholder it only asks for an answer
    assert "-0.1" not in capsys.readouterr().out


def test_new_lesson_writes_a_notebook_that_runs_under_nbval_lax(tmp_path, capsys):
    path = tmp_path / "Week 3 - Discounting.ipynb"
    assert main(["new-lesson", str(path)]) == 0
    out = capsys.readouterr().out
    assert f"pytest --nbval-lax {path}" in out and f"pytest --nbval {path}" in out
    assert "nbconvert --to notebook --execute --inplace" in out
    notebook = json.loads(path.read_text())
    assert 'lessons.check("week-3-discounting-first-update"' in "".join(code_of(notebook))
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "pytest",
            "--nbval-lax",
            "--nbval-current-env",
            "-q",
            "-p",
            "no:cacheprovider",
            str(path),
        ],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert run.returncode == 0, run.stdout + run.stderr
    assert f"{len(code_of(notebook))} passed" in run.stdout


def test_new_lesson_never_overwrites_a_lesson(tmp_path, capsys):
    path = tmp_path / "mine.ipynb"
    path.write_text("my lesson")
    assert main(["new-lesson", str(path)]) == 2
    assert "exists" in capsys.readouterr().err
    assert path.read_text() == "my lesson"
    assert main(["new-lesson", str(tmp_path / "notes.txt")]) == 2
    assert "must end in .ipynb, got" in capsys.readouterr().err
    assert not (tmp_path / "notes.txt").exists()


def test_answers_prints_a_numbered_list(capsys):
    assert main(["answers"]) == 0
    out = capsys.readouterr().out
    # The questions of notebooks/TEACHING.md, numbered as there, each with the engine's answer.
    assert out.startswith("1. (lesson 1) Simple with γ = 1")
    assert "answer: 93 " in out and "answer: -0.1 " in out and "answer: 0.7453 " in out
