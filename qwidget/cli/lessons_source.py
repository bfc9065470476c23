"""Where the installed lessons are: the wheel's package data, or notebooks/ in a source checkout.

A wheel carries the lesson notebooks as ``qwidget/lessons_data`` (pyproject.toml maps the
repository's ``notebooks/`` folder there at build time, so the repository keeps one copy). An
editable install or a plain checkout has no ``lessons_data``; its lessons are the ``notebooks/``
folder beside the package.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

__all__ = ["lesson_files", "lessons_folder", "content_hash"]

_PACKAGE = Path(__file__).resolve().parent.parent


def lessons_folder() -> Path:
    """The folder the installed lessons are read from.

    Returns
    -------
    pathlib.Path
        ``qwidget/lessons_data`` in an installed wheel, else ``notebooks/`` of the checkout.

    Raises
    ------
    FileNotFoundError
        If neither exists (a broken installation), naming both places looked at.
    """
    candidates = (_PACKAGE / "lessons_data", _PACKAGE.parent / "notebooks")
    for folder in candidates:
        if (folder / "README.md").is_file() and any(folder.glob("*.ipynb")):
            return folder
    looked = " and ".join(str(folder) for folder in candidates)
    raise FileNotFoundError(f"the qwidget lessons are missing: looked in {looked}")


def lesson_files(folder: Path | None = None) -> list[str]:
    """The lessons' files as sorted POSIX paths relative to ``folder``.

    Every file is one, except hidden ones and whatever lies under a hidden folder (Jupyter's
    ``.ipynb_checkpoints``) or ``__pycache__``: a developer's scratch never reaches students.
    """
    folder = lessons_folder() if folder is None else folder
    names = []
    for path in folder.rglob("*"):
        relative = path.relative_to(folder)
        if not path.is_file() or any(
            part.startswith(".") or part == "__pycache__" for part in relative.parts
        ):
            continue
        names.append(relative.as_posix())
    return sorted(names)


def content_hash(path: Path) -> str:
    """``"sha256:<hex>"`` of a file's bytes: what decides whether a copy was changed."""
    return "sha256:" + hashlib.sha256(path.read_bytes()).hexdigest()
