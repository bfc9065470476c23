"""``python -m qwidget new-lesson PATH``: a lesson skeleton a teacher fills in.

The skeleton has the shape of the package's own lessons: a goal, a prediction the student writes
down before running anything, the widget, an exercise registered with ``lessons.exercise`` (its
answer computed by the engine, so the notebook never holds the number) and checked with
``lessons.check``, and a summary. Every cell runs as written, so ``pytest --nbval-lax`` passes
before the teacher has changed anything.
"""

from __future__ import annotations

import inspect
import json
import re
from pathlib import Path

__all__ = ["lesson_skeleton", "widget_takes_locked", "write_lesson"]

# The controls the skeleton's widget shows but disables: the map and the algorithm stay as the
# lesson set them, the student moves the parameters.
LOCKED = ["preset", "method"]


def widget_takes_locked() -> bool:
    """Whether the installed ``QLearningWidget`` accepts ``locked=`` (added in qwidget 1.0)."""
    try:
        from ..widget import QLearningWidget
    except ImportError:  # no widget libraries: the skeleton still says what to install
        return False
    return "locked" in inspect.signature(QLearningWidget.__init__).parameters


def _markdown(text: str) -> dict:
    return {"cell_type": "markdown", "metadata": {}, "source": text.strip("\n")}


def _code(text: str) -> dict:
    return {
        "cell_type": "code",
        "execution_count": None,
        "metadata": {},
        "outputs": [],
        "source": text.strip("\n"),
    }


def lesson_skeleton(name: str, *, locked: bool | None = None) -> dict:
    """The skeleton notebook (nbformat 4.5) for a lesson whose exercise is called ``name``.

    Parameters
    ----------
    name : str
        Used to name the exercise (``"<name>-first-update"``), so two teachers' lessons do
        not replace each other's exercises in one kernel.
    locked : bool, optional
        Whether the widget cell passes ``locked=``; by default, whether the installed widget
        takes it.
    """
    locked = widget_takes_locked() if locked is None else locked
    exercise = f"{name}-first-update"
    locks = f", locked={LOCKED!r}" if locked else ""
    cells = [
        _markdown("""
# TODO: the lesson's title

**Goal.** TODO: one sentence on what the student can do after this lesson, e.g. *compute the
first Q update by hand and see the widget make it*.

*For the teacher:* replace every TODO, keep one idea per lesson, and seed every random number so
the stored outputs are what a student's run prints. This skeleton was written by
`python -m qwidget new-lesson`; every cell runs as it is.
"""),
        _code("""
import qwidget as qw
from qwidget import lessons
"""),
        _markdown("""
## Predict first

Before running anything below, write down what you expect. TODO: the question, e.g. *the agent
starts on 🚀 with every Q value 0. After its first move, to the right into an empty cell, what
is the Q value of that arrow?*
"""),
        _code("""
my_prediction = "..."  # type your prediction here, in words or as a number
"""),
        _markdown(f"""
## Watch it happen

Press **Step** once and read the Q-update panel under the grid. TODO: what to look at.
{"The map and the algorithm are locked for this exercise; the sliders move." if locked else ""}
"""),
        _code(f"""
w = qw.QLearningWidget(preset="Simple", alpha=0.1, gamma=0.9, seed=0{locks})
w
"""),
        _markdown("""
## Exercise

TODO: the question. The answer is computed by the engine when an answer is checked, so the
notebook (and its stored outputs) never show it. Replace `...` with your answer and run the cell.
"""),
        _code(f'''
def first_update():
    """The engine's answer: Q((0, 0), RIGHT) on Simple after the first move, α 0.1, γ 0.9."""
    world = qw.presets.load("Simple")
    learner = qw.QLearner(world.n_states, alpha=0.1, gamma=0.9)
    start, right = world.state_of(0, 0), qw.Action.RIGHT
    next_state, reward, terminated = world.step(start, right)
    return learner.update(start, right, reward, next_state, terminated).new_q


lessons.exercise(
    "{exercise}",
    first_update,
    hint="TODO: where to look, not what to find (e.g. the old Q is 0, and so is every Q of s').",
    worked="TODO: the reasoning up to its last step (Q ← 0 + 0.1 × [-1 + 0.9 × 0 - 0] = ?).",
    tolerance=1e-3,
)
'''),
        _code(f"""
answer = ...  # your number
lessons.check("{exercise}", answer)
"""),
        _code(f"""
# Shows the engine's own working, once the answer above is right (never before).
if lessons.confirm("{exercise}"):
    print(first_update())
"""),
        _markdown("""
## Summary

TODO: two or three sentences: what the student found, and the idea the next lesson builds on.
"""),
    ]
    for number, cell in enumerate(cells):
        cell["id"] = f"{name[:40]}-{number:02d}"
    return {
        "cells": cells,
        "metadata": {
            "kernelspec": {"display_name": "Python 3", "language": "python", "name": "python3"},
            "language_info": {"name": "python"},
        },
        "nbformat": 4,
        "nbformat_minor": 5,
    }


def write_lesson(path: str | Path, *, force: bool = False) -> int:
    """Write the skeleton to ``path`` and say how to check it and store its outputs.

    Raises
    ------
    ValueError
        If ``path`` does not end in ``.ipynb``.
    FileExistsError
        If ``path`` exists and ``force`` is not set (a teacher's lesson is never overwritten).
    """
    path = Path(path).expanduser()
    if path.suffix != ".ipynb":
        raise ValueError(f"a lesson is a notebook: PATH must end in .ipynb, got {str(path)!r}")
    if path.exists() and not force:
        raise FileExistsError(f"{path} exists; choose another name, or pass --force to replace it")
    name = re.sub(r"[^a-z0-9]+", "-", path.stem.lower()).strip("-") or "lesson"
    path.parent.mkdir(parents=True, exist_ok=True)
    notebook = lesson_skeleton(name)
    path.write_text(json.dumps(notebook, indent=1, ensure_ascii=False) + "\n", encoding="utf-8")
    print(f"Wrote {path}: a lesson skeleton whose every cell runs as it is.")
    print("Fill in its TODOs, then:")
    print(f"  every cell still runs:            pytest --nbval-lax {path}")
    print(
        "  execute it, storing its outputs:  "
        f"jupyter nbconvert --to notebook --execute --inplace {path}"
    )
    print(f"  check the stored outputs:         pytest --nbval {path}")
    print(
        '(pytest and nbval come with: pip install "qwidget[lessons]"; nbconvert with: '
        "pip install nbconvert. In the qwidget repository, tools/store_outputs.py stores "
        "outputs the way its own lessons are stored.)"
    )
    return 0
