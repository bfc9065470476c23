"""Every lesson that teaches a rule has the student write it, graded, and then put to work.

The stub is stored unsolved (its body raises ``NotImplementedError``), the grader's stored
verdict only asks for it to be written, and where the widget can run the rule (Q-learning's
and Sarsa's updates, ε-greedy) the next cell plugs the student's function into it.
"""

import json
import re
from pathlib import Path

import pytest

NOTEBOOKS = Path(__file__).resolve().parents[2] / "notebooks"
STUB_BODY = "# YOUR CODE HERE\n    raise NotImplementedError"

#: lesson: (the function the student writes, its grader, how it is put to work or None)
RULES = {
    "03": ("q_update", "grade.q_update", "update=q_update"),
    "06": ("epsilon_greedy", "grade.epsilon_greedy", "choose=epsilon_greedy"),
    "09": ("sarsa_update", "grade.sarsa_update", "update=sarsa_update"),
    "10": ("q_update", "grade.q_update", "update=q_update"),
    "11": ("td_update", "grade.td_prediction", "grade.predict_with(td_update"),
    "12": ("n_step_return", "grade.n_step_return", None),
    "13": ("policy_evaluation", "grade.policy_evaluation", None),
}


def code_cells(lesson: str) -> list[dict]:
    (path,) = NOTEBOOKS.glob(f"{lesson}_*.ipynb")
    cells = json.loads(path.read_text(encoding="utf-8"))["cells"]
    return [cell for cell in cells if cell["cell_type"] == "code"]


def source(cell: dict) -> str:
    return "".join(cell["source"])


def text(cell: dict) -> str:
    return "".join("".join(out.get("text", "")) for out in cell["outputs"])


@pytest.mark.parametrize("lesson", sorted(RULES))
def test_the_student_writes_the_rule_and_it_is_graded_then_used(lesson):
    name, grader, used = RULES[lesson]
    cells = code_cells(lesson)
    (stub,) = [i for i, c in enumerate(cells) if re.search(rf"^def {name}\(", source(c), re.M)]
    assert source(cells[stub]).split('"""')[-1].strip() == STUB_BODY
    graded = [c for c in cells[stub + 1 :] if f"{grader}({name}" in source(c)]
    assert graded, f"lesson {lesson} never grades {name}"
    assert "not written yet" in text(graded[0])
    if used is not None:
        assert any(used in source(c) for c in cells[stub + 1 :])


@pytest.mark.parametrize(
    "path", sorted(NOTEBOOKS.glob("[0-9][0-9]_*.ipynb")), ids=lambda p: p.name[:2]
)
def test_no_lesson_stores_a_solution(path):
    cells = json.loads(path.read_text(encoding="utf-8"))["cells"]
    for cell in cells:
        if cell["cell_type"] == "code" and "# YOUR CODE HERE" in source(cell):
            assert source(cell).split('"""')[-1].strip() == STUB_BODY
