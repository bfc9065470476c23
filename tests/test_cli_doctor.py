"""``python -m qwidget doctor``: environments broken on purpose, and the doctor naming the fault."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from importlib import metadata
from pathlib import Path

import pytest

from qwidget.cli import doctor

IPYWIDGETS = metadata.version("ipywidgets")
IPYCANVAS = metadata.version("ipycanvas")
SUBSHELLS_OFF = {doctor.SUBSHELL_PLUGIN: {doctor.SUBSHELL_SETTING: "disabled"}}


def data_dir(
    root: Path,
    *,
    manager: str | None = "5.0.16",
    canvas: str | None = IPYCANVAS,
    overrides: dict | None = SUBSHELLS_OFF,
) -> Path:
    """A Jupyter data folder (share/jupyter) with the front-end extensions given."""
    for name, version in ((doctor.WIDGETS_EXTENSION, manager), ("ipycanvas", canvas)):
        if version is not None:
            folder = root / "labextensions" / name
            folder.mkdir(parents=True)
            (folder / "package.json").write_text(json.dumps({"name": name, "version": version}))
    if overrides is not None:
        (root / "lab" / "settings").mkdir(parents=True)
        (root / "lab" / "settings" / "overrides.json").write_text(json.dumps(overrides))
    return root


def run_doctor(*args: str, env: dict | None = None, home: Path) -> subprocess.CompletedProcess:
    environment = {**os.environ, "JUPYTERLAB_SETTINGS_DIR": str(home / "user-settings")}
    environment.update(env or {})
    return subprocess.run(
        [sys.executable, "-m", "qwidget", "doctor", *args],
        capture_output=True,
        text=True,
        env=environment,
    )


@pytest.fixture(autouse=True)
def no_user_settings(tmp_path, monkeypatch):
    monkeypatch.setenv("JUPYTERLAB_SETTINGS_DIR", str(tmp_path / "user-settings"))


def errors(findings):
    return [f for f in findings if f.level == doctor.ERROR]


def test_a_healthy_server_passes(tmp_path):
    findings = doctor.diagnose([data_dir(tmp_path / "share")])
    assert errors(findings) == []
    assert any(f.topic == "ipycanvas" and IPYCANVAS in f.message for f in findings)


def test_a_server_without_ipycanvas_is_named_and_fails(tmp_path):
    share = data_dir(tmp_path / "share", canvas=None)
    result = run_doctor("--jupyter-data", str(share), home=tmp_path)
    assert result.returncode == 1
    assert "ERROR   ipycanvas: the Jupyter server has no ipycanvas front end" in result.stdout
    assert f"pip install 'ipycanvas=={IPYCANVAS}'" in result.stdout
    assert str(share / "labextensions") in result.stdout


def test_a_stale_ipycanvas_early_on_jupyter_path_is_named(tmp_path):
    # JUPYTER_PATH comes first in Jupyter's data path, so its old copy hides the good one.
    stale = data_dir(tmp_path / "stale", manager=None, canvas="0.9.0", overrides=None)
    result = run_doctor(home=tmp_path, env={"JUPYTER_PATH": str(stale)})
    assert result.returncode == 1
    assert f"the kernel's ipycanvas {IPYCANVAS} does not match the server's front end 0.9.0" in (
        result.stdout
    )
    assert str(stale / "labextensions" / "ipycanvas") in result.stdout


def test_widgets_front_end_of_the_wrong_major_version(tmp_path):
    findings = doctor.diagnose([data_dir(tmp_path / "share", manager="3.0.0")])
    [error] = errors(findings)
    assert error.topic == "ipywidgets"
    assert f"ipywidgets {IPYWIDGETS} needs {doctor.WIDGETS_EXTENSION} 5.x" in error.message


def test_no_widget_front_end_at_all(tmp_path):
    findings = doctor.diagnose([data_dir(tmp_path / "share", manager=None)])
    [error] = errors(findings)
    assert "has no widget front end" in error.message
    assert f"ipywidgets=={IPYWIDGETS}" in error.fix


@pytest.mark.skipif(
    int(metadata.version("ipykernel").split(".")[0]) < 7, reason="ipykernel without subshells"
)
def test_comms_over_subshells_left_on_is_a_warning_with_the_fix(tmp_path):
    share = data_dir(tmp_path / "share", overrides={})
    [finding] = [f for f in doctor.diagnose([share]) if f.topic == "subshells"]
    assert finding.level == doctor.WARNING
    assert '"commsOverSubshells": "disabled"' in finding.fix
    result = run_doctor("--jupyter-data", str(share), home=tmp_path)
    assert result.returncode == 0  # a warning only...
    assert "WARNING subshells" in result.stdout
    strict = run_doctor("--strict", "--jupyter-data", str(share), home=tmp_path)
    assert strict.returncode == 1  # ...unless strict


def test_a_users_own_setting_wins_over_the_overrides(tmp_path, monkeypatch):
    settings = tmp_path / "user-settings" / "@jupyterlab" / "apputils-extension"
    settings.mkdir(parents=True)
    (settings / "kernels-settings.jupyterlab-settings").write_text(
        '{\n  // chosen in the Settings Editor\n  "commsOverSubshells": "enabled"\n}\n'
    )
    found = doctor._subshell_settings([data_dir(tmp_path / "share")])
    assert found[-1] == (settings / "kernels-settings.jupyterlab-settings", "enabled")


def test_no_emoji_font_is_a_warning_naming_the_package(monkeypatch):
    monkeypatch.setattr(doctor.shutil, "which", lambda name: "/usr/bin/fc-list")

    class Listed:
        stdout = ""

    finding = doctor._check_font(run=lambda *a, **k: Listed())
    assert finding.level == doctor.WARNING
    assert "fonts-noto-color-emoji" in finding.fix


@pytest.mark.skipif(shutil.which("fc-list") is None, reason="no fontconfig here")
def test_the_emoji_font_of_this_machine_is_found():
    finding = doctor._check_font()
    assert finding.level == doctor.OK
    assert "Emoji" in finding.message
