"""Run every benchmark: ``python -m benchmarks`` (``make bench``), or name some of them:
``python -m benchmarks engine memory``. Takes a few minutes."""

from __future__ import annotations

import sys

from . import bench_browser, bench_engine, bench_memory, bench_paint
from .harness import header

SUITES = {
    "engine": bench_engine,
    "memory": bench_memory,
    "paint": bench_paint,
    "browser": bench_browser,
}


def main(argv: list[str]) -> int:
    unknown = [name for name in argv if name not in SUITES]
    if unknown:
        print(f"unknown benchmark {', '.join(unknown)}; choose from: {', '.join(SUITES)}")
        return 2
    print(header("qwidget benchmarks"))
    for name in argv or SUITES:
        print()
        SUITES[name].run()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
