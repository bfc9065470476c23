"""Small helpers the lesson notebooks use: answer checks and static pictures.

The notebooks stay thin: they build worlds and run the engine themselves, and call these helpers
only for what a notebook should not spell out, namely checking a student's answer without
printing it, and storing a picture of the grid that GitHub can show where the widget cannot run.
"""

from __future__ import annotations

from .answers import EXERCISES, Exercise, check, solution
from .pictures import Picture, picture, pictures
from .plots import learning_curves, moving_average, value_map

__all__ = [
    "EXERCISES",
    "Exercise",
    "Picture",
    "check",
    "learning_curves",
    "moving_average",
    "picture",
    "pictures",
    "solution",
    "value_map",
]
