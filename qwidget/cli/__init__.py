"""The command line: ``python -m qwidget lessons | doctor | new-lesson | answers``.

Each command lives in its own module; this one only parses the arguments and dispatches.
``main`` returns the exit status (0 when all went well), so tests call it directly.
"""

from __future__ import annotations

import argparse
import sys

__all__ = ["main", "parser"]

DEFAULT_FOLDER = "qwidget-lessons"


def parser() -> argparse.ArgumentParser:
    """The argument parser of ``python -m qwidget``."""
    from .. import __version__

    top = argparse.ArgumentParser(
        prog="python -m qwidget",
        description="qwidget: teach tabular Q-learning in Jupyter. "
        "Start with: python -m qwidget lessons --open",
    )
    top.add_argument("--version", action="version", version=f"qwidget {__version__}")
    commands = top.add_subparsers(dest="command", metavar="COMMAND")

    lessons = commands.add_parser(
        "lessons",
        help="copy the lesson notebooks into a folder (never over ones you changed)",
        description="Copy the lesson notebooks into DIR. Run again, it adds what is missing and "
        "keeps every file you changed (judged by its content, recorded in DIR/.qwidget-lessons"
        ".json).",
    )
    lessons.add_argument(
        "folder",
        nargs="?",
        default=DEFAULT_FOLDER,
        metavar="DIR",
        help=f"(default: ./{DEFAULT_FOLDER})",
    )
    lessons.add_argument(
        "--upgrade",
        action="store_true",
        help="bring the copies you did not change up to the installed version",
    )
    lessons.add_argument(
        "--force", action="store_true", help="replace every file, including ones you changed"
    )
    lessons.add_argument("--open", action="store_true", help="then start JupyterLab in DIR")

    doctor = commands.add_parser(
        "doctor",
        help="check this installation the way a hub admin needs (exit 1 when something is wrong)",
        description="Check the widget libraries in the kernel's and in the Jupyter server's "
        "environment, that they match, the comms-over-subshells setting and the emoji font.",
    )
    doctor.add_argument(
        "--jupyter-data",
        action="append",
        metavar="DIR",
        help="a data folder of the Jupyter server (its environment's share/jupyter), when the "
        "server runs in another environment; repeat for several (default: Jupyter's data path)",
    )
    doctor.add_argument(
        "--strict", action="store_true", help="also exit 1 on warnings, not only on errors"
    )

    new_lesson = commands.add_parser(
        "new-lesson",
        help="write a lesson skeleton for a teacher to fill in",
        description="Write a lesson notebook skeleton: goal, a prediction, the widget, a checked "
        "exercise and a summary. Every cell runs as it is.",
    )
    new_lesson.add_argument("path", metavar="PATH", help="the notebook to write (.ipynb)")
    new_lesson.add_argument("--force", action="store_true", help="overwrite PATH if it exists")

    answers = commands.add_parser(
        "answers",
        help="print exam-style numbers computed by the engine (for the teacher's guide)",
        description="Print numbers a teacher can ask for in an exam, each computed by the "
        "engine as this command runs; with --student, that student's answers to the lessons' "
        "closing checks instead.",
    )
    answers.add_argument(
        "--student",
        metavar="ID",
        help="the id a student passed to lessons.variant(...): print their closing-check answers",
    )
    return top


def main(argv: list[str] | None = None) -> int:
    """Run ``python -m qwidget`` with ``argv`` (default: the command line); the exit status."""
    top = parser()
    args = top.parse_args(argv)
    if args.command is None:
        top.print_help()
        return 0
    try:
        if args.command == "lessons":
            return _lessons(args)
        if args.command == "doctor":
            from .doctor import run_doctor

            return run_doctor(strict=args.strict, data_dirs=args.jupyter_data)
        if args.command == "new-lesson":
            from .new_lesson import write_lesson

            return write_lesson(args.path, force=args.force)
        if args.student is not None:
            from ..lessons.quizzes import answer_key

            print(answer_key(args.student))  # the closing checks with this student's numbers
            return 0
        from ..lessons.exam import answer_sheet

        print(answer_sheet())  # the teacher's guide's exam questions, answered by the engine
        return 0
    except (ValueError, FileNotFoundError, FileExistsError) as error:
        print(f"python -m qwidget {args.command}: {error}", file=sys.stderr)
        return 2


def _lessons(args) -> int:
    from .copy_lessons import copy_lessons
    from .open_lab import open_in_jupyterlab

    report = copy_lessons(args.folder, upgrade=args.upgrade, force=args.force)
    print("\n".join(report.lines()))
    if args.open:
        return open_in_jupyterlab(report.folder)
    return 0
