"""Small helpers the lesson notebooks use: exercises, static pictures, plots and rollouts.

The notebooks stay thin: they build worlds and run the engine themselves, and call these helpers
only for what a notebook should not spell out, namely checking a student's answer without
printing it (``check``, ``confirm``; a lesson's closing check asks with each student's own
numbers, ``ask``; teachers add exercises with ``exercise``), recording a
prediction before its result (``predict``, ``reveal``; ``prediction`` adds one), and storing a
picture of the grid that GitHub can show where the widget cannot run.
"""

from __future__ import annotations

from .answers import EXERCISES, Exercise, ask, check, confirm, exercise, is_right
from .pictures import Picture, picture, pictures
from .plots import learning_curves, moving_average, value_map
from .predictions import PREDICTIONS, Prediction, predict, prediction, reveal
from .rollouts import GreedyPath, greedy_path, greedy_rewards, snapshots

__all__ = [
    "EXERCISES",
    "Exercise",
    "ask",
    "PREDICTIONS",
    "Prediction",
    "GreedyPath",
    "Picture",
    "check",
    "confirm",
    "exercise",
    "is_right",
    "greedy_path",
    "greedy_rewards",
    "learning_curves",
    "moving_average",
    "picture",
    "pictures",
    "predict",
    "prediction",
    "reveal",
    "snapshots",
    "value_map",
]

# Graded code exercises (``grade.q_update(fn)``, ...) and per-student numbers.
from . import grade  # noqa: E402
from .variants import Variant, variant  # noqa: E402

__all__ += ["Variant", "grade", "variant"]

# Each lesson's closing check, with the student's own numbers (``ask`` + ``check(variant=)``).
from .quizzes import CLOSING_CHECKS  # noqa: E402

__all__ += ["CLOSING_CHECKS"]
