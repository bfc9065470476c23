"""Memory over a long run: 1,000,000 steps through ``Simulation.step()``, full records.

A lesson may leave the widget running for hours, so nothing the simulation keeps may grow
with the number of steps: the step log keeps the last ``log_size`` records, the reward and
length history the last ``history_size`` episodes, and the trail only the current episode
(at most ``max_steps + 1`` states). ``tracemalloc`` counts the Python memory held after a
warm-up long enough to fill the history, and again at the end; the two should match.

Run with ``python -m benchmarks.bench_memory``.
"""

from __future__ import annotations

import gc
import time
import tracemalloc

import qwidget as qw

from .harness import Row, header, table

TOTAL_STEPS = 1_000_000
WARM_UP_STEPS = 200_000  # about 12,000 episodes here: the 10,000-episode history is full
GROWTH_BOUND = 64 * 1024  # bytes: what "flat" allows for allocator noise


def held_bytes() -> int:
    gc.collect()
    return tracemalloc.get_traced_memory()[0]


def run() -> None:
    """Print the memory table (without the header)."""
    world = qw.presets.load("Simple")
    sim = qw.Simulation(world, qw.QLearner(world.n_states, seed=0), max_steps=100)
    print(
        f"## memory: {TOTAL_STEPS:,} steps of Simulation.step() on Simple (α 0.1, γ 0.9, ε 0.3),"
        f" log_size {sim.log_size}, history_size {sim.history_size:,}, max_steps {sim.max_steps}"
    )
    tracemalloc.start()
    start = time.perf_counter()
    try:
        baseline = held_bytes()
        checkpoints = []
        step = sim.step
        done = 0
        for target in (WARM_UP_STEPS, 500_000, TOTAL_STEPS):
            for _ in range(target - done):
                step()
            done = target
            checkpoints.append((done, held_bytes() - baseline, sim.episode, len(sim.trail)))
    finally:
        tracemalloc.stop()
    seconds = time.perf_counter() - start

    rows = []
    for steps, held, episodes, trail in checkpoints:
        label = (
            "after warm-up"
            if steps == WARM_UP_STEPS
            else "at the end"
            if steps == TOTAL_STEPS
            else ""
        )
        rows.append(
            Row(
                f"{steps:>9,} steps {label}".rstrip(),
                f"{held / 1024:,.0f} KiB held",
                f"{episodes:,} episodes, log {len(sim.log)}, trail {trail}, history "
                f"{len(sim.episode_rewards):,}",
            )
        )
    growth = checkpoints[-1][1] - checkpoints[0][1]
    rows.append(
        Row(
            "growth after warm-up",
            f"{growth / 1024:+,.1f} KiB",
            "",
            "",
            f"≤ {GROWTH_BOUND // 1024} KiB",
            growth <= GROWTH_BOUND,
        )
    )
    print(table(rows))
    print(f"({seconds:.0f} s with tracemalloc on)")


def main() -> None:
    print(header("qwidget memory benchmark"))
    print()
    run()


if __name__ == "__main__":
    main()
