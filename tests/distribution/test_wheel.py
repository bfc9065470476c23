"""The wheel as a user gets it: built, installed (not editable) in fresh environments, used there.

One session builds the sdist and, from it, the wheel (so the sdist is checked too), then makes
two virtual environments under pytest's temporary folder with pip from PyPI (pip's cache makes
repeats fast): one with the wheel and the extras the lessons need, where
``python -m qwidget lessons`` copies the lessons and strict nbval runs them from that folder, and
one with the wheel and numpy alone, where the engine must still import. Nothing here sees the
repository: PYTHONPATH is dropped and every command runs outside the tree.

Slow (a few minutes the first time, mostly the lessons under nbval); ``-m "not packaging"``
leaves it out.
"""

from __future__ import annotations

import email
import os
import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path

import pytest

import qwidget
from qwidget.cli.lessons_source import lesson_files

pytestmark = pytest.mark.packaging

REPO = Path(__file__).resolve().parents[2]
VERSION = qwidget.__version__


def clean_env() -> dict[str, str]:
    """The environment without anything that would reach the repository's qwidget."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["PIP_DISABLE_PIP_VERSION_CHECK"] = "1"
    return env


def run(command: list, cwd: Path, check: bool = True) -> subprocess.CompletedProcess:
    result = subprocess.run(
        [str(part) for part in command], cwd=cwd, env=clean_env(), capture_output=True, text=True
    )
    if check and result.returncode != 0:
        pytest.fail(f"{' '.join(map(str, command))} failed:\n{result.stdout}\n{result.stderr}")
    return result


@pytest.fixture(scope="session")
def dist(tmp_path_factory) -> Path:
    """The sdist and the wheel built from it, as ``python -m build`` makes them."""
    out = tmp_path_factory.mktemp("dist")
    run([sys.executable, "-m", "build", "--outdir", out, REPO], cwd=out)
    return out


@pytest.fixture(scope="session")
def wheel(dist) -> Path:
    [path] = dist.glob("qwidget-*.whl")
    return path


def make_venv(folder: Path, *requirements: str) -> Path:
    """A fresh venv at ``folder`` with ``requirements`` installed by pip; its python."""
    run([sys.executable, "-m", "venv", "--without-pip", folder], cwd=folder.parent)
    python = folder / "bin" / "python"
    # This environment's pip installs into the new one (pip --python), from PyPI as usual.
    run([sys.executable, "-m", "pip", "--python", python, "install", *requirements], cwd=folder)
    return python


@pytest.fixture(scope="session")
def lessons_python(wheel, tmp_path_factory) -> Path:
    """A venv with the wheel and the lessons' and Gymnasium's extras."""
    return make_venv(tmp_path_factory.mktemp("venvs") / "lessons", f"{wheel}[lessons,gym]")


def test_the_wheel_holds_the_lessons_as_they_are_in_the_repository(wheel):
    with zipfile.ZipFile(wheel) as archive:
        names = set(archive.namelist())
        for name in lesson_files(REPO / "notebooks"):
            shipped = archive.read(f"qwidget/lessons_data/{name}")
            assert shipped == (REPO / "notebooks" / name).read_bytes(), name
        assert f"qwidget-{VERSION}.dist-info/licenses/LICENSE" in names
        assert "qwidget/lessons_data/LICENSE" in names
        assert not [n for n in names if ".ipynb_checkpoints" in n or "__pycache__" in n]
        meta = email.message_from_bytes(archive.read(f"qwidget-{VERSION}.dist-info/METADATA"))
    assert meta["Version"] == VERSION
    assert meta["License-Expression"] == "MIT"
    assert "Framework :: Jupyter" in meta.get_all("Classifier")
    assert "q-learning" in meta["Keywords"]
    requires = meta.get_all("Requires-Dist")
    assert any(r.startswith("ipycanvas") for r in requires)
    assert any(r.startswith("nbval") and "extra == 'lessons'" in r for r in requires)


def test_twine_check_passes(dist):
    result = run([sys.executable, "-m", "twine", "check", "--strict", *dist.iterdir()], cwd=dist)
    assert result.stdout.count("PASSED") == 2


def test_the_sdist_rebuilds_the_lessons_from_notebooks(dist):
    import tarfile

    [sdist] = dist.glob("qwidget-*.tar.gz")
    with tarfile.open(sdist) as archive:
        names = set(archive.getnames())
    root = f"qwidget-{VERSION}"
    for name in ("notebooks/00_welcome.ipynb", "notebooks/LICENSE", "LICENSE", "CHANGELOG.md"):
        assert f"{root}/{name}" in names
    assert not any("lessons_data" in name for name in names)  # no second copy in the source


def test_installed_lessons_run_under_strict_nbval(lessons_python, tmp_path):
    copied = run([lessons_python, "-m", "qwidget", "lessons"], cwd=tmp_path)
    folder = tmp_path / "qwidget-lessons"
    assert f"into {folder} (qwidget {VERSION})" in copied.stdout
    notebooks = sorted(folder.glob("*.ipynb"))
    assert [n.name for n in notebooks] == [
        n for n in lesson_files(REPO / "notebooks") if n.endswith(".ipynb")
    ]
    checked = run(
        [
            lessons_python,
            "-m",
            "pytest",
            "--nbval",
            "--nbval-current-env",
            "-q",
            "-p",
            "no:cacheprovider",
            *[n.name for n in notebooks],
        ],
        cwd=folder,
        check=False,
    )
    assert checked.returncode == 0, checked.stdout[-5000:] + checked.stderr[-2000:]
    # The kernel ran the installed qwidget, not the repository's.
    where = run(
        [lessons_python, "-c", "import qwidget, sys; print(qwidget.__file__)"], cwd=tmp_path
    ).stdout
    assert str(REPO) not in where and "site-packages" in where


def test_gymnasium_ids_from_the_installed_wheel(lessons_python, tmp_path):
    script = textwrap.dedent(
        """
        import gymnasium
        env = gymnasium.make("qwidget.gym:qwidget/Cliff-v0")
        env = gymnasium.wrappers.RecordEpisodeStatistics(env)
        observation, info = env.reset(seed=0)
        done = False
        while not done:
            observation, reward, terminated, truncated, info = env.step(3)
            done = terminated or truncated
        print(env.spec.id, env.spec.max_episode_steps, info["episode"]["l"])
        """
    )
    out = run([lessons_python, "-c", script], cwd=tmp_path).stdout.split()
    assert out[0] == "qwidget/Cliff-v0"
    assert int(out[2]) <= int(out[1])


def test_the_engine_imports_without_ipywidgets(wheel, tmp_path):
    python = make_venv(tmp_path / "bare", "--no-deps", wheel, "numpy")
    script = textwrap.dedent(
        """
        import qwidget as qw
        world = qw.presets.load("Simple")
        sim = qw.Simulation(world, qw.QLearner(world.n_states, alpha=0.1, gamma=0.9, seed=1))
        print(sim.step().update.new_q)
        try:
            qw.QLearningWidget
        except ImportError as error:
            print("widget:", error)
        """
    )
    out = run([python, "-c", script], cwd=tmp_path).stdout
    assert out.splitlines()[0] == "-0.1"
    assert "widget: No module named 'ipywidgets'" in out
    # The command line works there too, and the doctor names what is missing.
    assert run([python, "-m", "qwidget", "--version"], cwd=tmp_path).stdout.strip() == (
        f"qwidget {VERSION}"
    )
    run([python, "-m", "qwidget", "lessons", "l"], cwd=tmp_path)
    assert (tmp_path / "l" / "00_welcome.ipynb").is_file()
    doctor = run([python, "-m", "qwidget", "doctor"], cwd=tmp_path, check=False)
    assert doctor.returncode == 1
    assert "ERROR   ipywidgets: not installed in the kernel's environment" in doctor.stdout
