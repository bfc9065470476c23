"""``python -m qwidget doctor``: what a hub admin needs to know before students open the lessons.

Widgets need two halves that are installed separately: the Python packages in the kernel's
environment (where this command runs) and their front-end extensions in the Jupyter server's
(``share/jupyter/labextensions/<name>/package.json`` under one of its data folders). A missing or
mismatched half shows as a blank output or "Error displaying widget", with no hint why; the
doctor names it and says what to install. It also checks the comms-over-subshells setting that
README.md asks hub admins to turn off, and the emoji font the lessons' printed marks (✅ ❌ 🔒)
are drawn with (the widget itself draws no emoji: its glyphs are shapes, its words plain text).
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

__all__ = ["Finding", "diagnose", "jupyter_data_dirs", "run_doctor"]

OK, WARNING, ERROR = "ok", "warning", "error"

# The front-end extension of each ipywidgets major version: jupyterlab_widgets installs it as
# @jupyter-widgets/jupyterlab-manager, whose major version follows its own numbering.
WIDGETS_EXTENSION = "@jupyter-widgets/jupyterlab-manager"
MANAGER_MAJOR_FOR_IPYWIDGETS = {7: 3, 8: 5}
CANVAS_EXTENSION = "ipycanvas"
SUBSHELL_PLUGIN = "@jupyterlab/apputils-extension:kernels-settings"
SUBSHELL_SETTING = "commsOverSubshells"
MARK = 0x2705  # ✅, the lessons' "right" mark: only a colour emoji font has it


@dataclass(frozen=True)
class Finding:
    """One check's outcome: ``level`` is "ok", "warning" or "error"; ``fix`` says what to do."""

    level: str
    topic: str
    message: str
    fix: str = ""


def jupyter_data_dirs() -> list[Path]:
    """The Jupyter data folders, in Jupyter's order of priority (``jupyter_core.paths``)."""
    try:
        from jupyter_core.paths import jupyter_path
    except ImportError:  # a kernel without jupyter_core: the usual places
        dirs = [p for p in os.environ.get("JUPYTER_PATH", "").split(os.pathsep) if p]
        dirs += [
            str(Path.home() / ".local/share/jupyter"),
            os.path.join(sys.prefix, "share", "jupyter"),
            "/usr/local/share/jupyter",
            "/usr/share/jupyter",
        ]
        return [Path(d) for d in dirs]
    return [Path(d) for d in jupyter_path()]


def _installed(name: str) -> str | None:
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return None


def _major_minor(version: str) -> tuple[int, ...]:
    return tuple(int(part) for part in re.findall(r"\d+", version)[:2])


def _extension(name: str, data_dirs: list[Path]) -> tuple[str, Path] | None:
    """The version and package.json of the first front-end extension ``name`` in the data dirs.

    The first wins, as in JupyterLab: a stale copy early on the path hides a good one.
    """
    for folder in data_dirs:
        package = folder / "labextensions" / name / "package.json"
        if package.is_file():
            try:
                return str(json.loads(package.read_text(encoding="utf-8"))["version"]), package
            except (OSError, ValueError, KeyError, TypeError):
                return "unreadable", package
    return None


def _check_widgets(data_dirs: list[Path], looked: str) -> list[Finding]:
    findings = []
    kernel = _installed("ipywidgets")
    if kernel is None:
        findings.append(
            Finding(
                ERROR,
                "ipywidgets",
                f"not installed in the kernel's environment ({sys.prefix})",
                f"{sys.executable} -m pip install 'ipywidgets>=8'",
            )
        )
    else:
        findings.append(Finding(OK, "ipywidgets", f"{kernel} in the kernel ({sys.prefix})"))
    found = _extension(WIDGETS_EXTENSION, data_dirs)
    if found is None:
        findings.append(
            Finding(
                ERROR,
                "ipywidgets",
                f"the Jupyter server has no widget front end ({WIDGETS_EXTENSION}); {looked}",
                "in the Jupyter server's environment: pip install "
                f"'ipywidgets=={kernel or '8.*'}' (it brings jupyterlab_widgets)",
            )
        )
        return findings
    version, package = found
    findings.append(
        Finding(OK, "ipywidgets", f"front end {WIDGETS_EXTENSION} {version} ({package})")
    )
    if kernel is not None and version != "unreadable":
        wanted = MANAGER_MAJOR_FOR_IPYWIDGETS.get(_major_minor(kernel)[0])
        if wanted is None:
            findings.append(
                Finding(
                    WARNING,
                    "ipywidgets",
                    f"ipywidgets {kernel} is newer than this doctor "
                    "knows; cannot tell whether its front end matches",
                )
            )
        elif _major_minor(version)[0] != wanted:
            findings.append(
                Finding(
                    ERROR,
                    "ipywidgets",
                    f"the kernel's ipywidgets {kernel} needs {WIDGETS_EXTENSION} {wanted}.x in "
                    f"the server, which has {version}: widgets will not display",
                    f"install the same ipywidgets ({kernel}) in the kernel's and the server's "
                    "environment",
                )
            )
    return findings


def _check_canvas(data_dirs: list[Path], looked: str) -> list[Finding]:
    findings = []
    kernel = _installed("ipycanvas")
    if kernel is None:
        findings.append(
            Finding(
                ERROR,
                "ipycanvas",
                f"not installed in the kernel's environment ({sys.prefix})",
                f"{sys.executable} -m pip install 'ipycanvas>=0.14'",
            )
        )
    else:
        findings.append(Finding(OK, "ipycanvas", f"{kernel} in the kernel ({sys.prefix})"))
    found = _extension(CANVAS_EXTENSION, data_dirs)
    if found is None:
        findings.append(
            Finding(
                ERROR,
                "ipycanvas",
                f"the Jupyter server has no ipycanvas front end; {looked}. The grid stays blank",
                "in the Jupyter server's environment: pip install "
                f"'ipycanvas=={kernel or '0.14.*'}'",
            )
        )
        return findings
    version, package = found
    findings.append(Finding(OK, "ipycanvas", f"front end ipycanvas {version} ({package})"))
    # ipycanvas's models ask for "^major.minor" of the front end.
    if kernel is not None and _major_minor(version) != _major_minor(kernel):
        findings.append(
            Finding(
                ERROR,
                "ipycanvas",
                f"the kernel's ipycanvas {kernel} does not match the server's front end "
                f"{version} ({package}): the grid will not display",
                f"install the same ipycanvas ({kernel}) in the kernel's and the server's "
                "environment, or remove the stale copy at "
                f"{package.parent}",
            )
        )
    return findings


def _read_settings(path: Path) -> dict | None:
    """A JSON settings file; JupyterLab's user settings may carry // comments."""
    text = path.read_text(encoding="utf-8")
    try:
        return json.loads(text)
    except ValueError:
        try:
            return json.loads(re.sub(r"^\s*//.*$", "", text, flags=re.MULTILINE))
        except ValueError:
            return None


def _subshell_settings(data_dirs: list[Path]) -> list[tuple[Path, object]]:
    """Every place that sets comms over subshells, lowest priority first, with its value."""
    places = []
    for folder in reversed(data_dirs):
        settings = folder / "lab" / "settings"
        places += sorted(settings.glob("overrides.d/*.json")) + [settings / "overrides.json"]
    user_dir = os.environ.get("JUPYTERLAB_SETTINGS_DIR")
    if user_dir is None:
        try:
            from jupyter_core.paths import jupyter_config_dir

            user_dir = os.path.join(jupyter_config_dir(), "lab", "user-settings")
        except ImportError:
            user_dir = str(Path.home() / ".jupyter" / "lab" / "user-settings")
    package, plugin = SUBSHELL_PLUGIN.split(":")
    user_file = Path(user_dir) / package / f"{plugin}.jupyterlab-settings"
    found = []
    for path in places:
        data = _read_settings(path) if path.is_file() else None
        if data and SUBSHELL_SETTING in data.get(SUBSHELL_PLUGIN, {}):
            found.append((path, data[SUBSHELL_PLUGIN][SUBSHELL_SETTING]))
    if user_file.is_file():
        data = _read_settings(user_file)
        if data and SUBSHELL_SETTING in data:
            found.append((user_file, data[SUBSHELL_SETTING]))
    return found


def _check_subshells(data_dirs: list[Path]) -> Finding:
    ipykernel = _installed("ipykernel")
    if ipykernel is None or _major_minor(ipykernel)[0] < 7:
        return Finding(OK, "subshells", f"ipykernel {ipykernel or 'absent'} has no subshells")
    settings = _subshell_settings(data_dirs)
    if settings and settings[-1][1] == "disabled":
        return Finding(OK, "subshells", f"widget comms over subshells disabled ({settings[-1][0]})")
    where = f"set to {settings[-1][1]!r} in {settings[-1][0]}" if settings else "not set"
    overrides = Path(sys.prefix) / "share" / "jupyter" / "lab" / "settings" / "overrides.json"
    return Finding(
        WARNING,
        "subshells",
        f"widget comms over subshells are on ({where}): after a kernel restart the page did not "
        "start, JupyterLab 4.6 drops widget messages until the page is reloaded",
        f"write {json.dumps({SUBSHELL_PLUGIN: {SUBSHELL_SETTING: 'disabled'}})} into {overrides} "
        "of the Jupyter server's environment (see README.md, 'On a shared server')",
    )


def _check_font(run=subprocess.run) -> Finding:
    if shutil.which("fc-list") is None:
        return Finding(
            OK,
            "emoji font",
            "cannot check here (no fc-list); macOS, Windows and ChromeOS ship a colour emoji font",
        )
    try:
        listed = run(
            ["fc-list", f":charset={MARK:x}", "family"], capture_output=True, text=True, timeout=20
        ).stdout
    except (OSError, subprocess.SubprocessError):
        listed = ""
    families = sorted({line.split(",")[0].strip() for line in listed.splitlines() if line.strip()})
    if families:
        return Finding(
            OK,
            "emoji font",
            "the lessons' printed marks (✅ ❌ 🔒) have a font: " + ", ".join(families[:3]),
        )
    return Finding(
        WARNING,
        "emoji font",
        "no font on this machine has the lessons' marks (✅ U+2705), so a browser here shows "
        "empty boxes where a lesson prints ✅ or ❌ (the widget needs no emoji font); marks are "
        "drawn with the fonts of the machine that shows the page",
        "on Debian/Ubuntu: apt-get install fonts-noto-color-emoji (on the machines that run "
        "the browsers)",
    )


def diagnose(data_dirs: list[Path] | None = None) -> list[Finding]:
    """Every check's finding, for the Jupyter data folders given (default: Jupyter's own).

    Parameters
    ----------
    data_dirs : list of path, optional
        The Jupyter server's data folders (``share/jupyter`` of its environment), when it runs
        in another environment than this kernel.
    """
    from .. import __version__

    data_dirs = jupyter_data_dirs() if data_dirs is None else [Path(d) for d in data_dirs]
    looked = "looked in " + ", ".join(str(d / "labextensions") for d in data_dirs)
    findings = [
        Finding(
            OK, "qwidget", f"{__version__} on Python {sys.version.split()[0]} ({sys.executable})"
        )
    ]
    findings += _check_widgets(data_dirs, looked)
    findings += _check_canvas(data_dirs, looked)
    findings.append(_check_subshells(data_dirs))
    findings.append(_check_font())
    return findings


def run_doctor(strict: bool = False, data_dirs: list[Path] | None = None) -> int:
    """Print every finding and what to fix; 1 when something is wrong (or, strictly, doubtful)."""
    findings = diagnose(data_dirs)
    marks = {OK: "ok     ", WARNING: "WARNING", ERROR: "ERROR  "}
    for finding in findings:
        print(f"{marks[finding.level]} {finding.topic}: {finding.message}")
        if finding.fix:
            print(f"        fix: {finding.fix}")
    errors = [f for f in findings if f.level == ERROR]
    warnings = [f for f in findings if f.level == WARNING]
    if errors or warnings:
        print(
            f"\n{len(errors)} error(s), {len(warnings)} warning(s). If the Jupyter server runs in "
            "another environment than this kernel, run the doctor with --jupyter-data "
            "<that environment>/share/jupyter, or in that environment too."
        )
    else:
        print("\nAll good: the lessons' widgets can display here.")
    return 1 if errors or (strict and warnings) else 0
