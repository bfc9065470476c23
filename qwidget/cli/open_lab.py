"""``--open``: start JupyterLab in the lessons folder, or say how to install it."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

__all__ = ["jupyterlab_command", "open_in_jupyterlab"]

INSTALL_HINT = (
    "JupyterLab is not installed in this Python ({python}). Install it with\n"
    '  {python} -m pip install jupyterlab      (or: pip install "qwidget[lab]")\n'
    "then open the lessons with\n"
    "  {python} -m qwidget lessons {folder} --open"
)


def jupyterlab_command(folder: Path) -> list[str] | None:
    """The command that starts JupyterLab on ``folder``, or None when it is not installed.

    Root gets ``--allow-root``, as ``make lessons`` does: JupyterLab refuses to start as root
    otherwise, and containers often run as root.
    """
    if importlib.util.find_spec("jupyterlab") is None:
        return None
    command = [sys.executable, "-m", "jupyterlab", f"--ServerApp.root_dir={folder}"]
    if hasattr(os, "geteuid") and os.geteuid() == 0:
        command.append("--allow-root")
    return command


def open_in_jupyterlab(folder: Path, run=subprocess.call) -> int:
    """Start JupyterLab on ``folder`` and wait for it; its exit status, 1 when not installed.

    ``run`` starts the command (a test passes a recorder instead of starting JupyterLab).
    """
    command = jupyterlab_command(folder)
    if command is None:
        print(INSTALL_HINT.format(python=sys.executable, folder=folder), file=sys.stderr)
        return 1
    print("Starting JupyterLab (stop it with Ctrl+C):", " ".join(command), flush=True)
    try:
        return run(command, cwd=folder)
    except KeyboardInterrupt:
        return 0
