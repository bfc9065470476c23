"""nbgrader itself grades an assignment made from lesson 10: the release hides the solutions,
and four submissions get the scores a teacher would expect.

nbgrader brings its own JupyterLab extensions, which would change the pages the browser tests
look at, so it lives in a virtual environment of its own: ``.venv/nbgrader-<key>``, built on
first use (about a minute: nbgrader from PyPI plus qwidget's dependencies, with qwidget
itself found through a path file pointing at this checkout) and reused while
``pyproject.toml`` and the pinned nbgrader stay the same. Older ones are removed. With the
environment built, the test takes about 20-30 seconds; ``pytest -m "not nbgrader"`` skips it.
"""

from __future__ import annotations

import copy
import csv
import hashlib
import inspect
import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import grading_solutions as sol
import numpy as np
import pytest
import tomllib

pytestmark = pytest.mark.nbgrader

ROOT = Path(__file__).resolve().parents[2]
LESSON = ROOT / "notebooks" / "10_write_the_algorithm.ipynb"
NBGRADER = "nbgrader==0.9.6"
STUB = "# YOUR CODE HERE\n    raise NotImplementedError"
POINTS = 2


# -- the environment ------------------------------------------------------------------------------


def _environment_key() -> str:
    recipe = (ROOT / "pyproject.toml").read_bytes() + NBGRADER.encode() + sys.version.encode()
    return hashlib.sha256(recipe).hexdigest()[:12]


@pytest.fixture(scope="module")
def nbgrader_bin() -> Path:
    """The ``bin`` folder of the nbgrader environment, built if it is missing."""
    home = ROOT / ".venv"
    target = home / f"nbgrader-{_environment_key()}"
    if not (target / ".ready").exists():
        # Built in place (scripts in a venv name its folder, so it cannot be moved); the
        # ".ready" stamp comes last, so a build cut short is redone from scratch.
        for old in home.glob("nbgrader-*"):
            shutil.rmtree(old, ignore_errors=True)
        subprocess.run([sys.executable, "-m", "venv", str(target)], check=True)
        python = str(target / "bin" / "python")
        dependencies = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"][
            "dependencies"
        ]
        env = os.environ | {"PIP_DISABLE_PIP_VERSION_CHECK": "1"}
        subprocess.run(
            [python, "-m", "pip", "install", "--quiet", NBGRADER, *dependencies],
            check=True,
            env=env,
        )
        # qwidget by path: the tests always grade with this checkout's code.
        site = subprocess.run(
            [python, "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
            check=True,
            capture_output=True,
            text=True,
        ).stdout.strip()
        Path(site, "qwidget-checkout.pth").write_text(f"{ROOT}\n")
        (target / ".ready").touch()
    return target / "bin"


def _run(bin_dir: Path, course: Path, *arguments: str) -> subprocess.CompletedProcess:
    # A private home and Jupyter folders: no user configuration or kernel leaks in.
    private = course.parent / "home"
    env = {
        "PATH": f"{bin_dir}{os.pathsep}{os.environ.get('PATH', '')}",
        "HOME": str(private),
        "JUPYTER_CONFIG_DIR": str(private / "config"),
        "JUPYTER_DATA_DIR": str(private / "data"),
        "JUPYTER_RUNTIME_DIR": str(private / "runtime"),
        "PYTHONNOUSERSITE": "1",
        "LANG": "C.UTF-8",
    }
    result = subprocess.run(
        [str(bin_dir / "python"), "-m", "nbgrader", *arguments],
        cwd=course,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    return result


# -- the assignment, made from the lesson -------------------------------------------------------


def _body(function) -> str:
    """The lines of a reference solution after its ``def`` line, indented for a stub."""
    lines = textwrap.dedent(inspect.getsource(function)).splitlines()[1:]
    return "\n".join(lines)


SOLUTIONS = {"q_update": sol.q_loops_in_place, "epsilon_greedy": sol.greedy_two_draws}


def _course(root: Path) -> tuple[Path, Path]:
    """An nbgrader course folder under ``root`` with its config; and its ``source/ps1``."""
    course = root / "course"
    source = course / "source" / "ps1"
    source.mkdir(parents=True)
    (course / "nbgrader_config.py").write_text(
        "c = get_config()\n"
        f"c.CourseDirectory.root = {str(course)!r}\n"
        "c.CourseDirectory.course_id = 'qwidget'\n"
        "c.ExecutePreprocessor.timeout = 300\n"
    )
    return course, source


def _meta(grade_id: str, *, solution=False, grade=False, points=None) -> dict:
    meta = {
        "grade": grade,
        "grade_id": grade_id,
        "locked": not solution,
        "schema_version": 3,
        "solution": solution,
        "task": False,
    }
    if points is not None:
        meta["points"] = points
    return {"nbgrader": meta}


def _source_notebook() -> dict:
    """Lesson 10's first update and its ε-greedy, with the solutions in nbgrader's markers."""
    lesson = json.loads(LESSON.read_text(encoding="utf-8"))
    cells = lesson["cells"]
    text = ["".join(cell["source"]) for cell in cells]
    keep = [0, 2]  # the title and the setup cell (where a student types their id)
    for name in SOLUTIONS:
        stub = next(i for i, t in enumerate(text) if t.startswith(f"def {name}("))
        keep += [stub - 1, stub, stub + 1]  # what to write, the stub, the grade cell
    chosen = []
    for index in keep:
        cell = copy.deepcopy(cells[index])
        cell["outputs"] = [] if cell["cell_type"] == "code" else cell.get("outputs")
        if cell["cell_type"] == "code":
            cell["execution_count"] = None
        else:
            cell.pop("outputs", None)
        source = text[index]
        for name, function in SOLUTIONS.items():
            if source.startswith(f"def {name}("):
                assert STUB in source
                solution = f"### BEGIN SOLUTION\n{_body(function)}\n    ### END SOLUTION"
                source = source.replace(STUB, solution)
                cell["metadata"] = _meta(f"{name}-code", solution=True)
            elif source.startswith("grade.") and f"({name}," in source:
                source = source.replace(", variant=me)", f", points={POINTS}, variant=me)")
                cell["metadata"] = _meta(f"{name}-test", grade=True, points=POINTS)
        cell["source"] = source
        chosen.append(cell)
    lesson["cells"] = chosen
    return lesson


def _submission(release: dict, student: str, bodies: dict) -> dict:
    """The released notebook with a student's id and function bodies filled in."""
    notebook = copy.deepcopy(release)
    for cell in notebook["cells"]:
        source = "".join(cell["source"])
        if "lessons.variant()" in source:
            source = source.replace("lessons.variant()", f'lessons.variant("{student}")', 1)
        for name, function in bodies.items():
            if source.startswith(f"def {name}("):
                stub = "    # YOUR CODE HERE\n    raise NotImplementedError()"
                assert stub in source, source
                source = source.replace(stub, _body(function))
        cell["source"] = source
    return notebook


def q_sign_error(q, s, a, r, s_next, terminated, alpha, gamma):
    target = r if terminated else r + gamma * np.max(q[s_next])
    return q[s, a] - alpha * (target - q[s, a])


def q_engine_wrapper(q, s, a, r, s_next, terminated, alpha, gamma):
    import qwidget as qw

    learner = qw.QLearner(q.shape[0], alpha=alpha, gamma=gamma)
    learner.q[:] = q
    return learner.update(s, a, r, s_next, terminated).new_q


def epsilon_engine_wrapper(q_row, epsilon, rng):
    import qwidget as qw

    learner = qw.QLearner(1, epsilon=epsilon, seed=int(rng.integers(2**31)))
    learner.q[0] = q_row
    return learner.choose(0).action


SUBMISSIONS = {
    "correct": ({"q_update": sol.q_numpy_returning, "epsilon_greedy": sol.greedy_shuffled}, 4),
    "sign-error": ({"q_update": q_sign_error, "epsilon_greedy": sol.greedy_probabilities}, 2),
    "untouched": ({}, 0),
    "engine-wrapper": ({"q_update": q_engine_wrapper, "epsilon_greedy": epsilon_engine_wrapper}, 0),
}


def test_nbgrader_grades_the_lesson(nbgrader_bin, tmp_path):
    course, source = _course(tmp_path)
    (source / "write_the_algorithm.ipynb").write_text(json.dumps(_source_notebook()))

    _run(nbgrader_bin, course, "generate_assignment", "ps1", "--force")
    released = course / "release" / "ps1" / "write_the_algorithm.ipynb"
    release = json.loads(released.read_text(encoding="utf-8"))
    code = "\n".join("".join(c["source"]) for c in release["cells"] if c["cell_type"] == "code")
    for function in SOLUTIONS.values():
        for line in _body(function).splitlines():
            if line.strip() and not line.strip().startswith("#"):
                assert line.strip() not in code, f"the release shows solution code: {line!r}"
    assert code.count("raise NotImplementedError()") == len(SOLUTIONS)
    assert "BEGIN SOLUTION" not in code

    for student, (bodies, _) in SUBMISSIONS.items():
        folder = course / "submitted" / student / "ps1"
        folder.mkdir(parents=True)
        notebook = _submission(release, student, bodies)
        (folder / "write_the_algorithm.ipynb").write_text(json.dumps(notebook))
    _run(nbgrader_bin, course, "autograde", "ps1", "--force")
    _run(nbgrader_bin, course, "export", "--to", str(tmp_path / "grades.csv"))

    with open(tmp_path / "grades.csv", newline="", encoding="utf-8") as file:
        scores = {row["student_id"]: float(row["score"]) for row in csv.DictReader(file)}
    assert scores == {student: float(points) for student, (_, points) in SUBMISSIONS.items()}

    # The graded wrapper's notebook says why it got nothing.
    graded = course / "autograded" / "engine-wrapper" / "ps1" / "write_the_algorithm.ipynb"
    outputs = json.dumps(json.loads(graded.read_text(encoding="utf-8"))["cells"])
    assert "calls the engine instead of doing the work" in outputs
