"""Painting: a slot for the widget's drawing costs (the widget engineers' part).

TODO (widget): measure, side by side with a naive one-call-per-shape painter as baseline,

- the Python time to build and send one full frame (every cell, four Q triangles each, the
  heatmap, the overlay) at 10 × 10 and 20 × 20 cells; target well under the 16 ms of a
  60 Hz frame, against the 100+ ms of one canvas call per shape;
- the bytes one full frame sends to the browser, per cell (float32 geometry halves them);
- the bytes per step while stepping slowly (only the changed cell and the overlay repaint).

Until then it only reports whether the scene and canvas modules can be imported.
Run with ``python -m benchmarks.bench_paint``.
"""

from __future__ import annotations

import importlib

from .harness import header

MODULES = ("qwidget.widget.scene", "qwidget.widget.canvas")


def run() -> None:
    """Print what there is to measure (without the header)."""
    print("## paint")
    for name in MODULES:
        try:
            importlib.import_module(name)
        except ImportError as error:
            print(f"{name}: not available ({error})")
        else:
            print(f"{name}: available; frame timings not written yet (TODO in bench_paint.py)")


def main() -> None:
    print(header("qwidget paint benchmark"))
    print()
    run()


if __name__ == "__main__":
    main()
