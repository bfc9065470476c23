"""``python -m qwidget``: the lessons, a doctor for installations, lesson skeletons, answers."""

from .cli import main

raise SystemExit(main())
