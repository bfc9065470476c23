"""A lesson's closing check graded the nbgrader way: an assert cell after the student's answer.

The teacher adds one cell after the check, marked *Autograder tests* with its points::

    assert lessons.is_right("check-corridor-value", answer, variant=me), "..."

It passes with the student's right answer and raises ``AssertionError`` (no marks) with a wrong
one, with a neighbour's answer and with the untouched ``...``. The first tests run the lesson's
own cells with such a cell in a plain namespace, as nbgrader's kernel would; the last one runs
nbgrader itself (see ``test_nbgrader.py`` for its environment).
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest
from test_nbgrader import _course, _meta, _run, nbgrader_bin  # noqa: F401 - the fixture is used by name

from qwidget import lessons
from qwidget.lessons import answers, quizzes

NOTEBOOKS = Path(__file__).resolve().parents[2] / "notebooks"
MESSAGE = "not right for your numbers: lessons.check above gives a hint"
ME, NEIGHBOUR = "s1234", "s9999"


def assert_cell(name: str) -> str:
    return f'assert lessons.is_right("{name}", answer, variant=me), "{MESSAGE}"'


def check_cells(name: str) -> list[dict]:
    """The lesson's last two code cells: the one that asks, the one with the answer."""
    lesson = next(number for number, check in quizzes.CLOSING_CHECKS.items() if check == name)
    (path,) = NOTEBOOKS.glob(f"{lesson}_*.ipynb")
    cells = json.loads(path.read_text(encoding="utf-8"))["cells"]
    code = [cell for cell in cells if cell["cell_type"] == "code"]
    ask, answer = code[-2], code[-1]
    assert f'lessons.ask("{name}", me)' in "".join(ask["source"])
    assert "answer = ..." in "".join(answer["source"])
    return [ask, answer]


def as_student(source: str, student: str, answer) -> str:
    """A cell as a student fills it in: their id, and their answer in place of ``...``."""
    source = source.replace("lessons.variant()", f'lessons.variant("{student}")', 1)
    if answer is not ...:
        source = source.replace("answer = ...", f"answer = {answer!r}", 1)
    return source


def run_as_nbgrader_would(name: str, student: str, answer) -> None:
    """Run the check's cells and the assert cell in one namespace, as one kernel would."""
    namespace: dict = {}
    exec("from qwidget import lessons", namespace)
    for cell in check_cells(name):
        exec(as_student("".join(cell["source"]), student, answer), namespace)
    exec(assert_cell(name), namespace)


@pytest.fixture(autouse=True)
def fresh_session():
    answers._forget()
    yield
    answers._forget()


@pytest.mark.parametrize("name", sorted(quizzes.CLOSING_CHECKS.values()))
def test_the_assert_cell_passes_a_right_answer_and_fails_wrong_ones(name, capsys):
    mine = answers._solution(name, lessons.variant(ME))
    neighbours = answers._solution(name, lessons.variant(NEIGHBOUR))
    assert mine != pytest.approx(neighbours)

    run_as_nbgrader_would(name, ME, mine)
    assert "✅ Right!" in capsys.readouterr().out  # the lesson's check cell agrees

    for wrong in (neighbours, mine + 1.0, ...):  # a copied answer, a slip, no answer at all
        with pytest.raises(AssertionError, match=MESSAGE):
            run_as_nbgrader_would(name, ME, wrong)
    # The neighbour's own answer is right for the neighbour.
    run_as_nbgrader_would(name, NEIGHBOUR, neighbours)


@pytest.mark.nbgrader
def test_nbgrader_grades_a_closing_check(nbgrader_bin, tmp_path):  # noqa: F811
    name = "check-corridor-value"
    course, source = _course(tmp_path)
    setup = {
        "cell_type": "code",
        "execution_count": None,
        "metadata": {},
        "outputs": [],
        "source": "from qwidget import lessons",
    }
    cells = [setup]
    for cell in check_cells(name):  # unmarked: the student types their id and answer here
        cells.append(cell | {"outputs": [], "execution_count": None, "metadata": {}})
    cells.append(
        setup
        | {"source": assert_cell(name), "metadata": _meta("corridor-test", grade=True, points=1)}
    )
    notebook = json.loads((NOTEBOOKS / "13_policy_iteration.ipynb").read_text(encoding="utf-8"))
    notebook["cells"] = cells
    (source / "check.ipynb").write_text(json.dumps(notebook))

    _run(nbgrader_bin, course, "generate_assignment", "ps1", "--force")
    release = json.loads((course / "release" / "ps1" / "check.ipynb").read_text(encoding="utf-8"))

    mine = answers._solution(name, lessons.variant(ME))
    submissions = {  # student: (id typed, answer, expected score)
        "right": (ME, mine, 1.0),
        "copied": (NEIGHBOUR, mine, 0.0),  # s1234's answer under the neighbour's own id
        "untouched": (ME, ..., 0.0),
    }
    for student, (typed, answer, _) in submissions.items():
        submitted = json.loads(json.dumps(release))
        for cell in submitted["cells"]:
            cell["source"] = as_student("".join(cell["source"]), typed, answer)
        folder = course / "submitted" / student / "ps1"
        folder.mkdir(parents=True)
        (folder / "check.ipynb").write_text(json.dumps(submitted))
    _run(nbgrader_bin, course, "autograde", "ps1", "--force")
    _run(nbgrader_bin, course, "export", "--to", str(tmp_path / "grades.csv"))

    with open(tmp_path / "grades.csv", newline="", encoding="utf-8") as file:
        scores = {row["student_id"]: float(row["score"]) for row in csv.DictReader(file)}
    assert scores == {student: score for student, (_, _, score) in submissions.items()}
    graded = course / "autograded" / "copied" / "ps1" / "check.ipynb"
    assert MESSAGE in json.dumps(json.loads(graded.read_text(encoding="utf-8"))["cells"])
