"""``python -m qwidget lessons``: copy the lessons into a folder, never over a student's work.

The folder gets a manifest, ``.qwidget-lessons.json``, naming the qwidget version that wrote it
and, for every file, the content hash and version of the copy it wrote. A later run compares
each file's current hash with the manifest's: a file whose hash differs was changed by the
student and is kept (only ``force`` replaces it). Times are never used: copying a folder or
checking it out again changes them, not the content.
"""

from __future__ import annotations

import json
import shutil
from dataclasses import dataclass, field
from pathlib import Path

from .lessons_source import content_hash, lesson_files, lessons_folder

__all__ = ["MANIFEST", "CopyReport", "FileResult", "copy_lessons"]

#: The manifest's file name inside the lessons folder.
MANIFEST = ".qwidget-lessons.json"

# What happened to one file, in the order the report lists them.
NEW, UPGRADED, REPLACED, KEPT, OUTDATED, CURRENT = (
    "new",
    "upgraded",
    "replaced",
    "kept",
    "outdated",
    "up to date",
)


@dataclass(frozen=True)
class FileResult:
    """What ``copy_lessons`` did with one file: ``action`` is one of the module's six words."""

    name: str
    action: str
    detail: str = ""


@dataclass(frozen=True)
class CopyReport:
    """Every file's outcome, and where and from which version they were copied."""

    folder: Path
    version: str
    results: list[FileResult] = field(default_factory=list)

    def named(self, action: str) -> list[FileResult]:
        """The results with this action."""
        return [result for result in self.results if result.action == action]

    def lines(self) -> list[str]:
        """The report a person reads: what was written, what was kept and why, how to open."""
        out = []
        written = self.named(NEW) + self.named(UPGRADED) + self.named(REPLACED)
        if written:
            out.append(f"Wrote {_count(written)} into {self.folder} (qwidget {self.version}):")
            out += [_line(result) for result in written]
        else:
            out.append(f"Nothing to write: {self.folder} is up to date for qwidget {self.version}.")
        kept = self.named(KEPT)
        if kept:
            out.append(f"Kept {_count(kept)} you changed (--force replaces them):")
            out += [_line(result) for result in kept]
        outdated = self.named(OUTDATED)
        if outdated:
            out.append(
                f"qwidget {self.version} has a newer version of {_count(outdated)} you did not "
                "change; run again with --upgrade to bring them up to date:"
            )
            out += [_line(result) for result in outdated]
        out += [
            "Open the lessons with:",
            f"  cd {_shell_quoted(self.folder)} && jupyter lab",
            "or: python -m qwidget lessons "
            f"{_shell_quoted(self.folder)} --open   (start with 00_welcome.ipynb)",
        ]
        return out


def _count(results: list[FileResult]) -> str:
    return f"{len(results)} file" + ("" if len(results) == 1 else "s")


def _line(result: FileResult) -> str:
    detail = f"  ({result.detail})" if result.detail else ""
    return f"  {result.action:<9} {result.name}{detail}"


def _shell_quoted(path: Path) -> str:
    text = str(path)
    return f"'{text}'" if any(c in text for c in " \"'$&;()") else text


def _read_manifest(folder: Path) -> dict[str, dict[str, str]]:
    """The manifest's file entries; an unreadable manifest counts as none (every file is kept)."""
    try:
        data = json.loads((folder / MANIFEST).read_text(encoding="utf-8"))
        files = data["files"]
        if isinstance(files, dict) and all(
            isinstance(entry, dict) and isinstance(entry.get("sha256"), str)
            for entry in files.values()
        ):
            return files
    except (OSError, ValueError, KeyError, TypeError):
        pass
    return {}


def copy_lessons(
    folder: str | Path,
    *,
    upgrade: bool = False,
    force: bool = False,
    source: Path | None = None,
    version: str | None = None,
) -> CopyReport:
    """Copy the installed lessons into ``folder``, keeping every file the student changed.

    Parameters
    ----------
    folder : str or path
        Where the lessons go; made if missing.
    upgrade : bool
        Also replace the copies nobody changed that are older than the installed lessons.
    force : bool
        Replace every file, changed or not, with the installed version.
    source : path, optional
        Where the lessons come from (default: the installed ones, ``lessons_folder()``).
    version : str, optional
        The version stamped into the manifest (default: ``qwidget.__version__``).

    Returns
    -------
    CopyReport
        Each file's outcome; ``report.lines()`` says it in words.

    Raises
    ------
    ValueError
        If ``folder`` exists and is not a folder.
    """
    folder = Path(folder).expanduser().absolute()
    if folder.exists() and not folder.is_dir():
        raise ValueError(f"the lessons folder must be a folder, but {folder} is a file")
    source = lessons_folder() if source is None else Path(source)
    if version is None:
        from .. import __version__ as version
    manifest = _read_manifest(folder) if folder.is_dir() else {}
    folder.mkdir(parents=True, exist_ok=True)
    report = CopyReport(folder, version)
    entries = {}
    for name in lesson_files(source):
        result, entry = _copy_one(
            source / name, folder / name, name, manifest.get(name), version, upgrade, force
        )
        report.results.append(result)
        if entry is not None:
            entries[name] = entry
    # Entries of files the package no longer ships stay, so a student's copy stays recognised.
    for name, entry in manifest.items():
        entries.setdefault(name, entry)
    stamp = {
        "qwidget_version": version,
        "about": "Written by `python -m qwidget lessons`: the content hash of every copy it "
        "wrote, so that a later run keeps the files you changed.",
        "files": dict(sorted(entries.items())),
    }
    (folder / MANIFEST).write_text(json.dumps(stamp, indent=1) + "\n", encoding="utf-8")
    return report


def _copy_one(source_file, target_file, name, entry, version, upgrade, force):
    """One file's outcome and its manifest entry afterwards (None: no entry)."""
    wanted = content_hash(source_file)
    written = {"sha256": wanted, "version": version}
    if not target_file.exists():
        _write(source_file, target_file)
        return FileResult(name, NEW), written
    current = content_hash(target_file)
    if current == wanted:
        return FileResult(name, CURRENT), written
    if force:
        _write(source_file, target_file)
        return FileResult(name, REPLACED, "your changes were overwritten"), written
    if entry is None or current != entry["sha256"]:
        why = "changed since it was copied" if entry else "not written by this command"
        return FileResult(name, KEPT, why), entry
    # An untouched copy of another version's lesson.
    old = entry.get("version", "an earlier version")
    if upgrade:
        _write(source_file, target_file)
        return FileResult(name, UPGRADED, f"{old} -> {version}"), written
    return FileResult(name, OUTDATED, f"copy of {old}"), entry


def _write(source_file: Path, target_file: Path) -> None:
    target_file.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(source_file, target_file)
