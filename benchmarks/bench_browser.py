"""The widget running for real: JupyterLab in headless Chromium, a 10 × 10 world, speed 0.

One notebook shows ``QLearningWidget`` on an open 10 × 10 world (``S`` top left, ``G``
bottom right) and runs it at the fastest speed. Each of ``REPEATS`` rounds then measures:

- learning steps per second: ``w.simulation.total_steps`` sampled in the kernel, with the
  kernel's clock, at the start and the end of ``WINDOW`` seconds of wall time;
- repaints per second: the grid frames the page receives in that window, counted by a
  wrapper around the page's ``WebSocket`` that looks for the overlay layer's model id (every
  grid frame redraws the overlay, so every frame names it once); the kernel's own count of
  ``painter.paint`` calls is printed beside it;
- how long Pause takes: the Run/Pause button is clicked in the page (``Date.now()`` just
  before), and the kernel records ``time.time()`` when ``running`` turns False; no step can
  follow that moment (the run loop is cancelled at its next ``await``), and the kernel checks
  that ``total_steps`` did not change afterwards. Browser and kernel share this machine's
  clock.

Figures are medians over the rounds. The machine is shared: wall-clock figures are what a
user on it would see. Needs ``/usr/bin/chromium``, jupyterlab and playwright; prints "not
available" without them. Run with ``python -m benchmarks browser`` (~30 s).
"""

from __future__ import annotations

import importlib.util
import json
import statistics
import sys
import tempfile
import time
import traceback
from pathlib import Path

from .harness import Row, table

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = Path("/usr/bin/chromium")
REPEATS = 3
SIZE = 10
WARM_UP = 1.0  # seconds of running before each window
WINDOW = 5.0  # seconds of wall time per round
AFTER_PAUSE = 0.4  # seconds to wait before checking that the steps stopped
TARGETS = {"steps": 2000.0, "repaints": 20.0, "pause_ms": 200.0}

SETUP = f"""\
import json, time
import qwidget as qw

rows = [["."] * {SIZE} for _ in range({SIZE})]
rows[0][0], rows[-1][-1] = "S", "G"
world = qw.GridWorld.from_text("\\n".join("".join(row) for row in rows))
w = qw.QLearningWidget(world=world, seed=0)

# Count the grid's frames in the kernel (a wrapper: the widget is unchanged).
paints = [0]
_paint = w.painter.paint
def _counted(view):
    paints[0] += 1
    return _paint(view)
w.painter.paint = _counted

# When Pause is handled: the wall time and the step count at that moment.
paused = []
def _on_running(change):
    if not change["new"]:
        paused.append((time.time(), w.simulation.total_steps))
w.observe(_on_running, "running")
w"""

START = "w.speed = 0; w.run()"
SAMPLE = "print(json.dumps([time.time(), w.simulation.total_steps, paints[0], w.running]))"
AFTER = (
    "print(json.dumps([paused[-1] if paused else None, w.simulation.total_steps, w.running, "
    "len(w.errors.outputs)]))"
)
OVERLAY_ID = "print(w.painter.canvas[3].model_id)"

# Count the WebSocket messages that carry a grid frame: they name the overlay layer.
COUNT_FRAMES = """(() => {
    const Native = window.WebSocket;
    const decoder = new TextDecoder('utf-8');
    window.__qwNeedle = null;
    window.__qwFrames = [];
    class Counting extends Native {
        constructor(...args) {
            super(...args);
            this.addEventListener('message', (event) => {
                const needle = window.__qwNeedle;
                if (!needle) return;
                const data = event.data;
                let text = null;
                if (typeof data === 'string') text = data;
                else if (data instanceof ArrayBuffer) text = decoder.decode(data);
                if (text !== null && text.includes(needle)) {
                    window.__qwFrames.push(performance.now());
                }
            });
        }
    }
    window.WebSocket = Counting;
})();"""

CLICK_PAUSE = """() => {
    const button = document.querySelector('button.qw-run');
    const clicked = Date.now();
    button.click();
    return [clicked, button.textContent];
}"""


def missing() -> str | None:
    """Why the benchmark cannot run here, or None."""
    if not CHROMIUM.exists():
        return f"{CHROMIUM} is missing (apt-get install chromium)"
    for module in ("jupyterlab", "playwright", "nbformat", "PIL", "ipycanvas"):
        if importlib.util.find_spec(module) is None:
            return f"{module} is not installed"
    return None


def page_frames(nb) -> tuple[float, int]:
    """The page's clock (ms) and the number of grid frames it has received."""
    now, count = nb.page.evaluate("() => [performance.now(), window.__qwFrames.length]")
    return now, count


def measure_round(nb) -> dict:
    """One round: run WINDOW seconds at speed 0, then click Pause. The widget must be running."""
    nb.page.wait_for_timeout(WARM_UP * 1000)
    page_start, frames_start = page_frames(nb)
    start_time, start_steps, start_paints, running = json.loads(nb.kernel(SAMPLE))
    if not running:
        raise RuntimeError("the widget stopped running on its own (see w.errors)")
    nb.page.wait_for_timeout(WINDOW * 1000)
    end_time, end_steps, end_paints, _ = json.loads(nb.kernel(SAMPLE))
    page_end, frames_end = page_frames(nb)

    clicked_ms, label = nb.page.evaluate(CLICK_PAUSE)
    if "Pause" not in label:
        raise RuntimeError(f"expected the Pause button, found {label!r}")
    nb.page.wait_for_timeout(AFTER_PAUSE * 1000)
    stamp, steps_now, still_running, errors = json.loads(nb.kernel(AFTER))
    if stamp is None or still_running:
        raise RuntimeError("the Pause click did not stop the widget")
    paused_time, paused_steps = stamp
    seconds = end_time - start_time
    return {
        "steps": (end_steps - start_steps) / seconds,
        "paints": (end_paints - start_paints) / seconds,
        "repaints": (frames_end - frames_start) / ((page_end - page_start) / 1000),
        "pause_ms": paused_time * 1000 - clicked_ms,
        "after_pause": steps_now - paused_steps,
        "errors": errors,
    }


def measure() -> list[dict]:
    """Start JupyterLab and Chromium, open the notebook, measure REPEATS rounds, clean up."""
    if str(ROOT) not in sys.path:
        sys.path.insert(0, str(ROOT))
    from playwright.sync_api import sync_playwright

    from tests.browser.harness import launch_chromium, new_notebook, start_lab

    results = []
    with tempfile.TemporaryDirectory(prefix="qwidget-bench-") as temp:
        root, state = Path(temp) / "root", Path(temp) / "state"
        root.mkdir()
        state.mkdir()
        lab = start_lab(root, state)
        try:
            with sync_playwright() as playwright:
                browser = launch_chromium(playwright)
                try:
                    nb = new_notebook(lab, browser, [SETUP, START], "bench_browser")
                    nb.page.add_init_script(COUNT_FRAMES)
                    try:
                        nb.open()
                        nb.run_all()
                        nb.wait_for_canvas()
                        overlay = nb.kernel(OVERLAY_ID).strip()
                        nb.page.evaluate(
                            "(id) => { window.__qwNeedle = 'IPY_MODEL_' + id; }", overlay
                        )
                        for number in range(REPEATS):
                            if number:
                                nb.kernel("w.run()")
                            results.append(measure_round(nb))
                    finally:
                        nb.close()
                finally:
                    browser.close()
        finally:
            lab.stop()
    return results


def run() -> None:
    """Print the browser table (without the header)."""
    print(
        f"## browser: JupyterLab + headless Chromium, open {SIZE}×{SIZE} world, speed 0 "
        f"(fastest), {WINDOW:g} s windows, medians of {REPEATS} rounds, wall clock"
    )
    why = missing()
    if why:
        print(f"not available: {why}")
        return
    began = time.perf_counter()
    try:
        results = measure()
    except Exception as error:  # a broken setup should not hide the other suites' tables
        print(f"failed: {type(error).__name__}: {error}")
        traceback.print_exc(limit=3)
        return

    def med(key: str) -> float:
        return statistics.median(r[key] for r in results)

    def each(key: str, form: str) -> str:
        return ", ".join(format(r[key], form) for r in results)

    steps, repaints, pause = med("steps"), med("repaints"), med("pause_ms")
    rows = [
        Row(
            "learning steps/s (kernel clock)",
            f"{steps:,.0f} steps/s",
            f"rounds: {each('steps', ',.0f')}",
            "",
            f"≥ {TARGETS['steps']:,.0f} steps/s",
            steps >= TARGETS["steps"],
        ),
        Row(
            "repaints/s received by the page",
            f"{repaints:.1f} /s (kernel painted {med('paints'):.1f} /s)",
            f"rounds: {each('repaints', '.1f')}",
            "",
            f"≥ {TARGETS['repaints']:g} /s",
            repaints >= TARGETS["repaints"],
        ),
        Row(
            "  steps per repaint",
            f"{steps / repaints:,.0f}" if repaints else "no repaints",
        ),
        Row(
            "Pause click → steps stop",
            f"{pause:.0f} ms (worst {max(r['pause_ms'] for r in results):.0f} ms)",
            f"rounds: {each('pause_ms', '.0f')} ms",
            "",
            f"≤ {TARGETS['pause_ms']:g} ms",
            pause <= TARGETS["pause_ms"],
        ),
        Row(
            f"  steps taken {AFTER_PAUSE:g} s after Pause was handled",
            f"{sum(r['after_pause'] for r in results)}",
            "",
            "",
            "0",
            all(r["after_pause"] == 0 for r in results),
        ),
    ]
    print(table(rows))
    errors = max(r["errors"] for r in results)
    print(
        f"widget error area: {errors} outputs; the whole benchmark took "
        f"{time.perf_counter() - began:.0f} s (server, browser and kernel start included)"
    )


def main() -> None:
    from .harness import header

    print(header("qwidget browser benchmark"))
    print()
    run()


if __name__ == "__main__":
    main()
