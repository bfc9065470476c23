"""What every benchmark shares: the header, the clock, paired repetitions and the table.

The clock is the CPU time of this process (``time.process_time``). The machines these run on
are shared: while other jobs run, wall-clock time counts the turns this process waits for a
core, and CPU time does not. For this single-threaded code CPU time is what the wall clock
shows on an idle machine. Ratios come from contenders timed in turn within each round, so a
slow moment of the machine falls on both sides of a ratio.
"""

from __future__ import annotations

import datetime
import gc
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial

#: Rounds per measurement; every figure printed is the median over them.
REPEATS = 5


def version_of(module_name: str) -> str:
    """The installed version of a package, or "not installed"."""
    try:
        module = __import__(module_name)
    except ImportError:
        return "not installed"
    return getattr(module, "__version__", "unknown")


def cpu_model() -> str:
    """The processor's model name (Linux), else what ``platform`` knows."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as info:
            for line in info:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def header(title: str) -> str:
    """Date, machine and versions, for the top of a report."""
    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    load = ""
    if hasattr(os, "getloadavg"):
        load = f", load average {os.getloadavg()[0]:.1f}"
    lines = [
        f"# {title}",
        f"date      {now}",
        f"machine   {os.cpu_count()} CPUs, {cpu_model()}{load}",
        f"platform  {platform.platform()}",
        f"python    {platform.python_version()} ({sys.executable})",
        "versions  "
        + ", ".join(
            f"{name} {version_of(name)}" for name in ("qwidget", "numpy", "gymnasium", "numba")
        ),
        f"clock     CPU time of this process; medians of {REPEATS} rounds",
    ]
    return "\n".join(lines)


def cpu_seconds(work: Callable[[], object]) -> tuple[float, object]:
    """Run ``work()`` once; return the CPU seconds it took and what it returned.

    The garbage collector is run before and paused during the timing, so one contender does
    not pay for the garbage another left behind.
    """
    gc.collect()
    gc.disable()
    try:
        start = time.process_time()
        result = work()
        return time.process_time() - start, result
    finally:
        gc.enable()


def rounds(contenders: dict, repeats: int = REPEATS) -> dict[str, list[float]]:
    """Time each contender once per round, in turn, for ``repeats`` rounds.

    A contender is ``work`` or a pair ``(prepare, work)``: ``work(prepare())`` is timed and
    ``prepare()`` is not (building a world, an environment). ``work`` returns how many units
    it did (steps, agent-steps). Returns ``{name: [units per CPU second, one per round]}``.
    """
    rates: dict[str, list[float]] = {name: [] for name in contenders}
    for _ in range(repeats):
        for name, contender in contenders.items():
            if isinstance(contender, tuple):
                prepare, work = contender
                seconds, units = cpu_seconds(partial(work, prepare()))
            else:
                seconds, units = cpu_seconds(contender)
            rates[name].append(units / seconds)
    return rates


def median(values) -> float:
    return statistics.median(values)


def paired_ratio(ours: list[float], theirs: list[float]) -> float:
    """The median over rounds of ours / theirs, each round's pair timed side by side."""
    return statistics.median(a / b for a, b in zip(ours, theirs, strict=True))


def rate(value: float, unit: str) -> str:
    """``1234567`` -> ``"1.23 M unit/s"``."""
    for scale, prefix in ((1e6, "M"), (1e3, "k")):
        if value >= scale:
            return f"{value / scale:.3g} {prefix} {unit}/s"
    return f"{value:.3g} {unit}/s"


@dataclass
class Row:
    """One line of a table: our figure, the baseline's, the ratio and the target."""

    measure: str
    ours: str
    baseline: str = ""
    ratio: str = ""
    target: str = ""
    met: bool | None = None

    @property
    def verdict(self) -> str:
        return {True: "met", False: "NOT MET", None: ""}[self.met]


def table(rows: list[Row]) -> str:
    """The rows as an aligned text table (it also reads as Markdown)."""
    heads = ("measure", "ours", "baseline (same run)", "ratio", "target", "")
    cells = [heads] + [
        (row.measure, row.ours, row.baseline, row.ratio, row.target, row.verdict) for row in rows
    ]
    widths = [max(len(line[i]) for line in cells) for i in range(len(heads))]
    text = []
    for number, line in enumerate(cells):
        text.append("| " + " | ".join(c.ljust(w) for c, w in zip(line, widths, strict=True)) + " |")
        if number == 0:
            text.append("|" + "|".join("-" * (w + 2) for w in widths) + "|")
    return "\n".join(text)
