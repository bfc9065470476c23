"""Palettes, themes, presentation mode and the font-free glyphs, on screen in JupyterLab.

Each look is set from the kernel and checked on the composited canvas against the colours the
kernel's scene computes; screenshots of every palette × theme and of presentation mode go to
tests/browser/artifacts/looks-*.png. The glyph test runs in a Chromium of its own, started on
a fontconfig that rejects the colour emoji font, as on a lab PC that has none.
"""

from __future__ import annotations

import json
import os
import re

import pytest

from qwidget.engine.world import Cell
from qwidget.widget import colours

from .harness import CHROMIUM, CHROMIUM_ARGS, new_notebook
from .widget_page import (
    close_to,
    grid,
    kernel_value,
    make_room,
    save,
    wait_for_rgb,
    wait_until,
)

WIDGET = """\
import qwidget as qw
w = qw.QLearningWidget(preset="Cliff", seed=0, cell_size=48)
w.train(30)
w"""

#: A cell away from the agent, the start and the cliff, and its RIGHT triangle's outer part
#: (clear of the minus bar at the triangle's middle).
CELL = (2, 1)


def probe(size: int) -> tuple[int, int]:
    x, y = CELL
    return int((x + 0.5 + 0.36) * size), int((y + 0.5) * size)


def expected_triangle(nb) -> tuple[int, int, int]:
    """The RIGHT triangle of CELL as the kernel's scene colours it in the widget's look."""
    code = (
        f"p = w._picture(); s = w.world.state_of{CELL}; "
        "print(p.colour(p.values[s:s+1], p.scale)[0, 3].tolist())"
    )
    return tuple(json.loads(nb.kernel(code)))


@pytest.fixture(scope="module")
def looks_page(lab, browser):
    nb = new_notebook(lab, browser, [WIDGET], "looks")
    try:
        nb.open()
        nb.run_all()
        yield nb
    finally:
        nb.close()


@pytest.mark.parametrize("theme", colours.THEMES)
@pytest.mark.parametrize("palette", colours.PALETTES)
def test_each_palette_and_theme_on_screen(looks_page, palette, theme):
    nb = looks_page
    nb.kernel(f"w.presentation = False; w.palette = {palette!r}; w.theme = {theme!r}")
    make_room(nb)
    canvas = grid(nb)
    size = int(kernel_value(nb, "w.painter.grid.cell_size"))
    look = colours.look(palette, theme)
    wait_for_rgb(canvas, 0, 0, look.colours.grid_line)  # the bottom layer was repainted
    wait_for_rgb(canvas, *probe(size), expected_triangle(nb))
    # The card itself: the widget's background is the theme's, read from the page.
    root = nb.page.locator(".qw-root").first
    background = root.evaluate("e => getComputedStyle(e).backgroundColor")
    assert close_to(
        tuple(int(v) for v in re.findall(r"\d+", background)[:3]), look.colours.background, 1
    )
    # The legend names the palette's colours.
    legend = nb.page.locator(".qw-legend-box").first.inner_text()
    assert look.signs.names[0] in legend and look.signs.names[1] in legend
    save(root, f"looks-{palette}-{theme}")


#: A control's rendered height and font size, in CSS pixels.
_SIZE = "e => [e.getBoundingClientRect().height, parseFloat(getComputedStyle(e).fontSize)]"
#: The controls presentation mode must grow: a button, a toggle button, a slider's label and
#: readout, and the button's text must still fit (not cut with an ellipsis).
_CONTROLS = (
    ".qw-run",
    ".qw-pit-mode .widget-toggle-button",
    ".qw-alpha .widget-label",
    ".qw-alpha .widget-readout",
)


def control_sizes(nb) -> dict[str, list[float]]:
    return {css: nb.page.locator(f".qw-root {css}").first.evaluate(_SIZE) for css in _CONTROLS}


def test_presentation_mode_is_larger_on_screen(looks_page):
    nb = looks_page
    nb.kernel("w.palette = 'default'; w.theme = 'light'; w.presentation = False")
    make_room(nb)
    canvas = grid(nb)
    small = canvas.bounding_box()
    font = nb.page.locator(".qw-root").first.evaluate("e => getComputedStyle(e).fontSize")
    before = control_sizes(nb)
    nb.kernel("w.presentation = True")
    size = int(kernel_value(nb, "w.painter.grid.cell_size"))
    assert size == 72
    wait_for_rgb(canvas, *probe(size), expected_triangle(nb))
    large = canvas.bounding_box()
    assert large["width"] >= 1.45 * small["width"]
    bigger = nb.page.locator(".qw-root").first.evaluate("e => getComputedStyle(e).fontSize")
    assert float(bigger.rstrip("px")) > float(font.rstrip("px"))
    # The controls grow with the text: taller buttons and slider rows, larger words.
    after = control_sizes(nb)
    for css in _CONTROLS:
        (height, text), (new_height, new_text) = before[css], after[css]
        assert new_text >= 1.25 * text, (css, before[css], after[css])
        assert new_height >= 1.25 * height, (css, before[css], after[css])
    run = nb.page.locator(".qw-root .qw-run").first
    assert run.evaluate("e => e.scrollWidth <= e.clientWidth")  # "▶ Run" is not cut
    # A click lands on the cell under the mouse at the new size: make (5, 1) a wall.
    canvas.click(position={"x": (CELL[0] + 0.5) * size, "y": (CELL[1] + 0.5) * size})
    wait_until(lambda: kernel_value(nb, f"w.world.cell{CELL}.name") == "WALL")
    save(nb.page.locator(".qw-root").first, "looks-presentation-light")
    nb.kernel("w.restore_map(); w.train(30); w.presentation = False")


# -- the glyphs without an emoji font -------------------------------------------------------

FONTS_CONF = """<?xml version="1.0"?>
<!DOCTYPE fontconfig SYSTEM "fonts.dtd">
<fontconfig>
  <include ignore_missing="yes">/etc/fonts/fonts.conf</include>
  <selectfont><rejectfont><pattern>
    <patelt name="family"><string>Noto Color Emoji</string></patelt>
  </pattern></rejectfont></selectfont>
</fontconfig>
"""

GLYPHS = """\
import qwidget as qw
world = qw.GridWorld.from_text("S.#.G\\n..X..\\n.....")
w = qw.QLearningWidget(world=world, seed=0, cell_size=60)
w"""

#: Every character of the widget's text, tooltips and accessible names that is in an emoji
#: block (pictographs, the symbols and dingbats, the arrows and shapes of U+2B00, the media
#: symbols ⏩ ⏪ ⏸ ⏱ ⏳ and the emoji variation selector), save ✓ and ✗: DejaVu Sans and
#: Liberation have those two (`fc-list ':charset=2713'`), as they have ▶ ◀ ■ ▮ ⇄ outside these
#: blocks. The lessons' markdown may keep its emoji (GitHub renders them); the widget may not.
_EMOJI_IN_WIDGET = r"""() => {
    const emoji = new RegExp('[\\u{1F000}-\\u{1FAFF}\\u{2600}-\\u{27BF}\\u{2B00}-\\u{2BFF}'
                             + '\\u{23E9}-\\u{23FA}\\u{FE0F}]', 'u');
    const found = [];
    for (const root of document.querySelectorAll('.qw-root')) {
        const texts = [root.innerText];
        for (const e of root.querySelectorAll('[title], [aria-label], [placeholder]')) {
            texts.push(e.getAttribute('title') || '', e.getAttribute('aria-label') || '',
                       e.getAttribute('placeholder') || '');
        }
        for (const o of root.querySelectorAll('option')) texts.push(o.textContent);
        for (const text of texts) {
            for (const ch of text) {
                if (emoji.test(ch) && ch !== '\u2713' && ch !== '\u2717') found.push(ch);
            }
        }
    }
    return [...new Set(found)];
}"""

# How many pixels of a fresh canvas show colour (not grey) after printing an emoji on it.
_EMOJI_COLOUR = """() => {
    const c = document.createElement('canvas'); c.width = 60; c.height = 60;
    const g = c.getContext('2d'); g.fillStyle = '#fff'; g.fillRect(0, 0, 60, 60);
    g.fillStyle = '#000'; g.font = "48px 'Noto Color Emoji', sans-serif";
    g.textBaseline = 'middle'; g.fillText('🏆', 4, 30);
    const d = g.getImageData(0, 0, 60, 60).data; let coloured = 0;
    for (let i = 0; i < d.length; i += 4) {
        if (Math.max(d[i], d[i+1], d[i+2]) - Math.min(d[i], d[i+1], d[i+2]) > 40) coloured++;
    }
    return coloured;
}"""


@pytest.fixture(scope="module")
def no_emoji_browser(browser, tmp_path_factory):
    """A Chromium of its own whose fontconfig rejects Noto Color Emoji, launched by the
    shared browser's Playwright (a second sync Playwright cannot start in the same thread)."""
    conf = tmp_path_factory.mktemp("fontconfig") / "fonts.conf"
    conf.write_text(FONTS_CONF, encoding="utf-8")
    chromium = browser.browser_type.launch(
        executable_path=str(CHROMIUM),
        headless=True,
        args=CHROMIUM_ARGS,
        env={**os.environ, "FONTCONFIG_FILE": str(conf)},
    )
    yield chromium
    chromium.close()


def test_the_glyphs_are_drawn_without_an_emoji_font(lab, no_emoji_browser):
    nb = new_notebook(lab, no_emoji_browser, [GLYPHS], "glyphs-no-emoji")
    try:
        nb.open()
        nb.run_all()
        assert nb.page.evaluate(_EMOJI_COLOUR) == 0  # this browser really has no emoji font
        make_room(nb)
        canvas = grid(nb)
        size = 60
        c = colours.DEFAULT.colours
        start, wall, goal, pit = (0, 0), (2, 0), (4, 0), (2, 1)

        def at(cell, fx, fy):
            return int((cell[0] + fx) * size), int((cell[1] + fy) * size)

        wait_for_rgb(canvas, *at(goal, 0.5, 0.53), c.goal_mark)  # the star's middle
        wait_for_rgb(canvas, *at(goal, 0.15, 0.85), c.cells[Cell.GOAL])  # around it
        wait_for_rgb(canvas, *at(pit, 0.5, 0.3), c.pit_mark)  # the cranium
        wait_for_rgb(canvas, *at(pit, 0.415, 0.45), c.cells[Cell.PIT])  # an eye hole
        wait_for_rgb(canvas, *at(pit, 0.5, 0.66), c.pit_mark)  # the jaw
        wait_for_rgb(canvas, *at(start, 0.12, 0.16), c.start_mark)  # the play triangle
        wait_for_rgb(canvas, *at(wall, 0.1, 1 / 3), c.wall_mortar)  # a mortar line
        wait_for_rgb(canvas, *at(wall, 0.25, 0.17), c.cells[Cell.WALL])  # a brick
        wait_for_rgb(canvas, *at(start, 0.42, 0.52), c.agent_eyes)  # the robot's left eye
        wait_for_rgb(canvas, *at(start, 0.5, 0.62), c.agent_face)  # its face
        save(canvas, "looks-glyphs-no-emoji-font")
        # No emoji in the widget's own words either: the buttons, headings, panels, log,
        # tooltips and accessible names read the same without the font.
        nb.kernel("for _ in range(3): w.step()")  # the panels and the log fill in
        wait_until(lambda: "No steps yet" not in nb.page.locator(".qw-log").first.inner_text())
        assert nb.page.evaluate(_EMOJI_IN_WIDGET) == []
        # The edit tools say their word, with a picture of the cell drawn by CSS (no font).
        for name, word in (("wall", "Wall"), ("pit", "Pit"), ("goal", "Goal"), ("empty", "Empty")):
            tool = nb.page.locator(f".qw-tool-{name}").first
            assert tool.inner_text().strip() == word
            swatch = tool.evaluate(
                "e => { const s = getComputedStyle(e, '::before');"
                " return [s.backgroundImage, s.width]; }"
            )
            assert swatch[0].startswith('url("data:image/svg+xml') and float(swatch[1][:-2]) > 8
        save(nb.page.locator(".qw-root").first, "looks-no-emoji-font-widget")
        assert not [e for e in nb.console_errors if "schema" not in e]
    finally:
        nb.close()
