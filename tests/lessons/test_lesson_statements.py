"""What the lessons' prose says: the corrections of issue 9 stay made.

nbval checks what the code prints, not the markdown around it, so the statements that were
wrong (and their corrections) are pinned here by phrase.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

NOTEBOOKS = Path(__file__).parents[2] / "notebooks"


def markdown(lesson: str) -> str:
    (path,) = NOTEBOOKS.glob(f"{lesson}_*.ipynb")
    cells = json.loads(path.read_text(encoding="utf-8"))["cells"]
    return "\n".join("".join(c["source"]) for c in cells if c["cell_type"] == "markdown")


# (lesson, a phrase that was wrong or misleading and must not come back)
WRONG = [
    ("02", "the total reward the agent expects to collect if it is in"),  # no discount
    ("04", "the *order* of the four arrows"),
    ("04", "fades by a factor γ per step"),
    ("04", "That is the first condition of the theorem at work"),
    ("06", "the agent never stops exploring completely, which it must not"),
    ("07", "Q-learning earns its keep when outcomes are random"),
    ("07", "**Random outcomes:** the same action leads to different results"),
    ("08", "as if the goal did not exist. Far from the goal"),
    ("08", "follow the best Q at the start of one agent of each kind"),  # one run each
    ("08", "Only the goal's immediate neighbours (≈ 100) and the cells two moves away"),
    ("16", "more positions than there are atoms on Earth"),
    ("09", "(or its actions are unreliable), Sarsa's caution pays"),
    ("16", "the goal was invisible three moves away"),
    ("16", "for any $p$ between 0.5 and 1"),
]

# (lesson, a phrase the correction needs)
RIGHT = [
    ("02", "\\gamma R_{t+2} + \\gamma^2 R_{t+3}"),
    ("04", "which arrow of each cell is largest"),
    ("04", "$V^*(d + 1) = -1 + \\gamma\\, V^*(d)$"),
    ("04", "A constant α settles only where nothing is random"),
    ("06", "**GLIE**"),
    ("06", "$\\varepsilon_k = 1/k$"),
    ("06", "its **behaviour** never becomes the greedy policy"),
    ("07", "**model-free**"),
    ("07", "Random outcomes alone are no reason to learn"),
    ("08", "Is the goal invisible from three moves away? No."),
    ("08", "What fades is the **difference** between moving towards the goal and moving away"),
    ("08", "**maximisation bias**"),
    ("08", "Double Q-learning is built to remove (lesson 9)"),
    ("16", "$10^{44}$ legal positions"),
    ("09", "it pays only because of that exploration"),
    ("09", "slip is part of the world, so it is already in $Q^*$"),
    ("16", "$0.5 < p \\le 1$"),
    ("09", "single run, smoothed by averaging the rewards of 10 successive episodes"),
    ("16", "the maximisation bias of lesson 9"),
]


@pytest.mark.parametrize(("lesson", "phrase"), WRONG)
def test_a_corrected_statement_does_not_come_back(lesson, phrase):
    assert phrase not in markdown(lesson)


@pytest.mark.parametrize(("lesson", "phrase"), RIGHT)
def test_the_correction_is_there(lesson, phrase):
    assert phrase in markdown(lesson)
