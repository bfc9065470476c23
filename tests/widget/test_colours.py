"""Palettes and themes: read by everyone, whatever their colour vision, on any card.

The colours checked here are those the widget actually sends to the browser: the canvas
messages are decoded (the same bytes ipycanvas hands to its comm), and the legend's swatches
are read from the legend's HTML. Colour-vision deficiency is simulated with the matrices of
Machado, Oliveira & Fernandes (2009), "A Physiologically-based Model for Simulation of Color
Vision Deficiency", IEEE TVCG 15(6), 1291-1298, Table 1 (severity 1.0), applied to linear RGB;
distances are CIE 1976 ΔE*ab in CIELAB (D65). Contrast is WCAG 2.1's (relative luminance).
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field

import numpy as np
import pytest
from ipycanvas import canvas as ipycanvas_canvas

import qwidget as qw
from qwidget.widget import colours, panels

# -- colour science, written from the definitions (not taken from the package) -------------

#: Machado et al. (2009), Table 1, severity 1.0: linear RGB -> simulated linear RGB.
MACHADO = {
    "protanopia": np.array(
        [
            [0.152286, 1.052583, -0.204868],
            [0.114503, 0.786281, 0.099216],
            [-0.003882, -0.048116, 1.051998],
        ]
    ),
    "deuteranopia": np.array(
        [
            [0.367322, 0.860646, -0.227968],
            [0.280085, 0.672501, 0.047413],
            [-0.011820, 0.042940, 0.968881],
        ]
    ),
    "tritanopia": np.array(
        [
            [1.255528, -0.076749, -0.178779],
            [-0.078411, 0.930809, 0.147602],
            [0.004733, 0.691367, 0.303900],
        ]
    ),
}
#: The least CIELAB distance between a positive and a negative colour that reads as "other".
MIN_DELTA_E = 20.0


def to_linear(rgb) -> np.ndarray:
    c = np.asarray(rgb, dtype=float) / 255
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def to_srgb(linear) -> np.ndarray:
    c = np.clip(linear, 0.0, 1.0)
    return 255 * np.where(c <= 0.0031308, 12.92 * c, 1.055 * c ** (1 / 2.4) - 0.055)


def simulate(rgb, deficiency: str) -> np.ndarray:
    return to_srgb(MACHADO[deficiency] @ to_linear(rgb))


def cielab(rgb) -> np.ndarray:
    xyz = np.array(
        [[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722], [0.0193, 0.1192, 0.9505]]
    ) @ to_linear(rgb)
    t = xyz / np.array([0.95047, 1.0, 1.08883])
    f = np.where(t > (6 / 29) ** 3, np.cbrt(t), t / (3 * (6 / 29) ** 2) + 4 / 29)
    return np.array([116 * f[1] - 16, 500 * (f[0] - f[1]), 200 * (f[1] - f[2])])


def delta_e(first, second, deficiency: str) -> float:
    return float(
        np.linalg.norm(cielab(simulate(first, deficiency)) - cielab(simulate(second, deficiency)))
    )


def luminance(rgb) -> float:
    return float(to_linear(rgb) @ np.array([0.2126, 0.7152, 0.0722]))


def contrast(first, second) -> float:
    high, low = sorted((luminance(first), luminance(second)), reverse=True)
    return (high + 0.05) / (low + 0.05)


# -- what the canvas was sent ---------------------------------------------------------------


@dataclass
class Drawn:
    canvas: str  # the layer's model id
    name: str
    args: list
    style: dict = field(default_factory=dict)  # fill_style, shadow_color, ... at that moment


def replay(sent) -> list[Drawn]:
    """Decode every drawing command of the recorded messages, with the canvas it went to and
    the attributes (``fill_style``, ...) set on that canvas at that moment."""
    names = ipycanvas_canvas._CMD_LIST
    attributes = {index: name for name, index in ipycanvas_canvas.Canvas.ATTRS.items()}
    drawn, current, styles = [], None, {}
    for _, buffers in sent.messages:
        batch = json.loads(bytes(memoryview(buffers[0])))
        if batch and isinstance(batch[0], int):
            batch = [batch]
        rest = list(buffers[1:])
        for command in batch:
            name = names[command[0]]
            if name == "switchCanvas":
                current = command[1][0].replace("IPY_MODEL_", "")
                continue
            if name == "set":
                attribute, value = command[1]
                styles.setdefault(current, {})[attributes[attribute]] = value
                continue
            count = command[2] if len(command) > 2 else 0
            own, rest = rest[:count], rest[count:]
            args = [
                np.frombuffer(bytes(memoryview(own[a["idx"]])), dtype=a["dtype"]).reshape(
                    a["shape"]
                )
                if isinstance(a, dict) and "idx" in a
                else a
                for a in command[1]
            ]
            drawn.append(Drawn(current, name, args, dict(styles.get(current, {}))))
    return drawn


def css_rgb(text: str) -> tuple[int, int, int]:
    found = re.match(r"rgba?\((\d+), (\d+), (\d+)", text)
    assert found, text
    return tuple(int(v) for v in found.groups())


WORLD = "S..\n...\n..G"
#: The cells given values: (x, y) -> the value of all four of its actions.
POSITIVE, NEGATIVE = (1, 0), (1, 1)


def painted(sent, palette: str, theme: str, magnitude: float):
    """A widget whose cell POSITIVE has Q = +magnitude and NEGATIVE -magnitude, painted
    afresh; returns the widget and the value layer's commands."""
    world = qw.GridWorld.from_text(WORLD)
    w = qw.QLearningWidget(world=world, seed=0, palette=palette, theme=theme)
    q = w.simulation.learner.q
    q[world.state_of(*POSITIVE)] = magnitude
    q[world.state_of(*NEGATIVE)] = -magnitude
    sent.clear()
    w.render(full=True)
    values = w.painter.canvas[1].model_id
    return w, [d for d in replay(sent) if d.canvas == values]


def cell_of(w, x: float, y: float) -> tuple[int, int]:
    return w.painter.cell_at(float(x), float(y))


def heat_colours(w, drawn) -> dict:
    """The heatmap colour of each cell, from the value layer's fillStyledRects."""
    (rects,) = [d for d in drawn if d.name == "fillStyledRects"]
    xs, ys, _, _, rgb = rects.args[:5]
    return {cell_of(w, x, y): tuple(c) for x, y, c in zip(xs, ys, rgb, strict=True)}


def triangle_colours(w, drawn) -> dict:
    """The colour of each triangle, by (cell, direction) from its geometry."""
    (polygons,) = [d for d in drawn if d.name == "fillStyledPolygons"]
    _, points, _, rgb = polygons.args[:4]  # count, points, points per polygon, colours
    found = {}
    for corners, colour in zip(points.reshape(-1, 3, 2), rgb.reshape(-1, 3), strict=True):
        middle = corners.mean(axis=0)
        x, y = cell_of(w, *middle)
        centre = (np.array([x, y]) + 0.5) * w.painter.grid.cell_size
        dx, dy = np.sign(np.round(middle - centre))
        found[(x, y), (int(dx), int(dy))] = tuple(int(c) for c in colour)
    return found


def legend_swatches(w) -> tuple[dict, dict]:
    """The legend's triangle swatches by label, and its two heatmap swatches by sign."""
    html = w.panels.legend.value
    triangles = {
        label: tuple(int(v) for v in rgb)
        for *rgb, label in re.findall(
            r'fill="rgb\((\d+),(\d+),(\d+)\)"/>(?:<rect[^>]*/>)?</svg><br>([^<]+)</div>', html
        )
    }
    heat = {
        sign: tuple(int(v) for v in rgb)
        for *rgb, sign in re.findall(
            r"background:rgb\((\d+), (\d+), (\d+)\)[^\"]*\"></span>max Q &(gt|lt); 0", html
        )
    }
    return triangles, heat


def sign_pairs(sent, palette: str, theme: str, magnitude: float) -> dict:
    """(positive, negative) colours as painted: heatmap, triangles, and the legend's."""
    w, drawn = painted(sent, palette, theme, magnitude)
    heat, triangles = heat_colours(w, drawn), triangle_colours(w, drawn)
    swatches, legend_heat = legend_swatches(w)
    pairs = {
        "heatmap": (heat[POSITIVE], heat[NEGATIVE]),
        "triangles": (triangles[POSITIVE, (1, 0)], triangles[NEGATIVE, (1, 0)]),
        "legend heatmap": (legend_heat["gt"], legend_heat["lt"]),
    }
    scale = w._picture().scale
    if magnitude == scale:
        pairs["legend triangles"] = (swatches[f"+{scale:g}"], swatches[f"-{scale:g}"])
    w.close()
    return pairs


DEFICIENCIES = tuple(MACHADO)


@pytest.mark.parametrize("theme", colours.THEMES)
@pytest.mark.parametrize("magnitude", [100.0, 10.0])
def test_the_colorblind_palette_keeps_signs_apart_under_every_deficiency(sent, theme, magnitude):
    pairs = sign_pairs(sent, "colorblind", theme, magnitude)
    assert len(pairs) == (4 if magnitude == 100 else 3)
    for what, (positive, negative) in pairs.items():
        for deficiency in DEFICIENCIES:
            distance = delta_e(positive, negative, deficiency)
            assert distance >= MIN_DELTA_E, (what, deficiency, positive, negative, distance)


@pytest.mark.parametrize("theme", colours.THEMES)
def test_the_default_heatmap_is_what_deuteranopes_cannot_tell_apart(sent, theme):
    """The reason the colour-blind palette exists: green and red, simulated, nearly meet."""
    positive, negative = sign_pairs(sent, "default", theme, 100.0)["heatmap"]
    assert delta_e(positive, negative, "deuteranopia") < MIN_DELTA_E
    assert delta_e(positive, negative, "protanopia") < 2 * MIN_DELTA_E
    unsimulated = np.linalg.norm(cielab(positive) - cielab(negative))
    assert unsimulated > 3 * MIN_DELTA_E  # with full colour vision they are far apart


def minus_bars(w, drawn) -> dict:
    """(cell, direction) of each triangle with a minus bar, and the bar's colour."""
    size = w.painter.grid.cell_size
    found = {}
    for d in drawn:
        if d.name != "fillRects":
            continue
        xs, ys, width, height = d.args[:4]
        for x, y in zip(np.atleast_1d(xs), np.atleast_1d(ys), strict=True):
            middle = np.array([x + width / 2, y + height / 2], dtype=float)
            cx, cy = cell_of(w, *middle)
            centre = (np.array([cx, cy]) + 0.5) * size
            dx, dy = np.sign(np.round(middle - centre))
            found[(cx, cy), (int(dx), int(dy))] = css_rgb(d.style["fill_style"])
    return found


@pytest.mark.parametrize("theme", colours.THEMES)
@pytest.mark.parametrize("palette", colours.PALETTES)
@pytest.mark.parametrize("magnitude", [100.0, 0.1])
def test_negative_triangles_carry_a_minus_bar_that_shows_without_hue(
    sent, palette, theme, magnitude
):
    w, drawn = painted(sent, palette, theme, magnitude)
    triangles, bars = triangle_colours(w, drawn), minus_bars(w, drawn)
    directions = [(1, 0), (-1, 0), (0, 1), (0, -1)]
    assert set(bars) == {(NEGATIVE, d) for d in directions}  # the four negative ones, no other
    for place, bar in bars.items():
        # In grey (luminance only) the bar still stands out from its triangle...
        assert contrast(bar, triangles[place]) >= 3.0, (place, bar, triangles[place])
    # ...while a positive triangle of the same magnitude has none: the sign is not hue alone.
    assert not any(place[0] == POSITIVE for place in bars)
    w.close()


def test_printed_numbers_replace_the_bars(sent):
    w, _ = painted(sent, "colorblind", "dark", 10.0)
    sent.clear()
    w.show_numbers = True
    values = w.painter.canvas[1].model_id
    drawn = [d for d in replay(sent) if d.canvas == values]
    assert not minus_bars(w, drawn)
    texts = [d.args[0] for d in drawn if d.name == "fillText"]
    assert texts.count("-10") == 4 and texts.count("10") == 4
    w.close()


# -- themes: every text readable ------------------------------------------------------------


def css_rules(css: str) -> list[tuple[str, dict]]:
    """``(selector, declarations)`` of every rule, comments removed, in file order."""
    css = re.sub(r"/\*.*?\*/", "", css, flags=re.S)
    rules = []
    for selectors, body in re.findall(r"([^{}]+)\{([^{}]*)\}", css):
        declarations = {}
        for part in body.split(";"):
            if ":" in part:
                key, value = part.split(":", 1)
                declarations[key.strip()] = value.strip()
        for selector in selectors.split(","):
            rules.append((" ".join(selector.split()), declarations))
    return rules


ROOT_CLASSES = {"dark": ("qw-root",), "light": ("qw-root", "qw-light")}


def theme_rules(css: str, theme: str, palette: str) -> list[tuple[str, dict]]:
    """The rules that apply to a widget in ``theme`` and ``palette``, the root's compound
    selector reduced to ``:root`` (so descendants read ``:root .qw-x``)."""
    classes = {"qw-root"} | set(colours.css_classes(colours.look(palette, theme)))
    applying = []
    for selector, declarations in css_rules(css):
        root, _, rest = selector.partition(" ")
        needed = set(root.strip(".").split("."))
        if needed <= classes and root.startswith(".qw-root"):
            applying.append((f":root {rest}".strip(), declarations))
    return applying


def colour_value(value: str, variables: dict) -> tuple[int, int, int] | None:
    """A CSS colour (#rgb, #rrggbb, #rrggbbaa ignored, rgb(), var()) as RGB, or None."""
    value = value.strip()
    while value.startswith("var("):
        name = re.match(r"var\((--[\w-]+)", value).group(1)
        value = variables.get(name, "")
    value = value.split()[0] if value else value
    if re.fullmatch(r"#[0-9a-fA-F]{6}", value):
        return tuple(int(value[i : i + 2], 16) for i in (1, 3, 5))
    if re.fullmatch(r"#[0-9a-fA-F]{3}", value):
        return tuple(int(c * 2, 16) for c in value[1:])
    if value.startswith("rgb"):
        return css_rgb(value)
    return None


TEXT_VARIABLES = (
    "--qw-text",
    "--qw-muted",
    "--qw-cyan",
    "--qw-magenta",
    "--jp-ui-font-color0",
    "--jp-ui-font-color1",
    "--jp-ui-font-color2",
    "--jp-content-font-color1",
    "--jp-widgets-color",
    "--jp-widgets-label-color",
    "--jp-widgets-readout-color",
    "--jp-widgets-input-color",
)
BACKGROUND_VARIABLES = (
    "--qw-bg",
    "--qw-card",
    "--jp-layout-color0",
    "--jp-layout-color1",
    "--jp-layout-color2",
    "--jp-widgets-input-background-color",
)


def text_pairs(theme: str, palette: str) -> list[tuple[str, tuple, tuple]]:
    """Every (what, text colour, background) of the widget's CSS in ``theme``.

    A rule that sets both a colour and a background is checked against its own background;
    a text colour alone against every background of the theme (the card, the page, the
    panels' tiles and formula boxes, inputs), since it may sit on any of them.
    """
    rules = theme_rules(panels.CSS, theme, palette)
    variables = root_variables(theme, palette)
    backgrounds = {name: colour_value(f"var({name})", variables) for name in BACKGROUND_VARIABLES}
    for selector, declarations in rules:
        if selector.endswith(".progress-bar"):
            continue  # a bar: it holds no text
        if selector != ":root" and "color" not in declarations:
            for key in ("background", "background-color"):
                if key in declarations and colour_value(declarations[key], variables):
                    backgrounds[selector] = colour_value(declarations[key], variables)
    texts = {name: colour_value(f"var({name})", variables) for name in TEXT_VARIABLES}
    pairs = []
    for selector, declarations in rules:
        if "color" not in declarations or selector == ":root":
            continue
        text = colour_value(declarations["color"], variables)
        own = declarations.get("background") or declarations.get("background-color")
        if own:
            pairs.append((selector, text, colour_value(own, variables)))
        else:
            texts[selector] = text
    for name, text in texts.items():
        assert text is not None, name
        for where, background in backgrounds.items():
            pairs.append((f"{name} on {where}", text, background))
    return pairs


@pytest.mark.parametrize("palette", colours.PALETTES)
@pytest.mark.parametrize("theme", colours.THEMES)
def test_every_css_text_colour_has_contrast_against_its_backgrounds(theme, palette):
    pairs = text_pairs(theme, palette)
    assert len(pairs) > 60  # the parse found the rules
    low = [(w, t, b, round(contrast(t, b), 2)) for w, t, b in pairs if contrast(t, b) < 4.5]
    assert not low, low


def root_variables(theme: str, palette: str) -> dict:
    variables = {}
    for selector, declarations in theme_rules(panels.CSS, theme, palette):
        if selector == ":root":
            variables.update({k: v for k, v in declarations.items() if k.startswith("--")})
    return variables


def test_the_light_theme_is_a_light_card_with_dark_text():
    dark, light = root_variables("dark", "default"), root_variables("light", "default")
    assert luminance(colour_value("var(--qw-card)", dark)) < 0.05
    assert luminance(colour_value("var(--qw-card)", light)) > 0.8
    assert luminance(colour_value("var(--qw-text)", light)) < 0.05
    # The palettes' text colours follow the palette in each theme.
    for theme in colours.THEMES:
        default, colorblind = root_variables(theme, "default"), root_variables(theme, "colorblind")
        assert default["--qw-cyan"] != colorblind["--qw-cyan"]
        signs = colours.look("colorblind", theme).signs
        assert colour_value(colorblind["--qw-magenta"], {}) == signs.text_negative


@pytest.mark.parametrize("palette", colours.PALETTES)
@pytest.mark.parametrize("theme", colours.THEMES)
def test_painted_text_has_contrast(sent, theme, palette):
    """The numbers on the triangles (against their halo) and the curve's labels (against
    the curve's background), as sent to the browser."""
    w, _ = painted(sent, palette, theme, 10.0)
    sent.clear()
    w.show_numbers = True
    w.train(3)
    numbers = [d for d in replay(sent) if d.name == "fillText"]
    values, curve = w.painter.canvas[1].model_id, w.curve.canvas.model_id
    on_grid = [d for d in numbers if d.canvas == values]
    on_curve = [d for d in numbers if d.canvas == curve]
    assert on_grid and on_curve
    for d in on_grid:
        text, halo = css_rgb(d.style["fill_style"]), css_rgb(d.style["shadow_color"])
        assert contrast(text, halo) >= 4.5, (d.args[0], text, halo)
    background = [d for d in replay(sent) if d.canvas == curve and d.name == "fillRect"]
    paper = css_rgb(background[0].style["fill_style"])
    for d in on_curve:
        assert contrast(css_rgb(d.style["fill_style"]), paper) >= 4.5, d.args[0]
    w.close()


# -- the traits -----------------------------------------------------------------------------


def test_palette_and_theme_refuse_unknown_names_and_keep_the_old_one(widget):
    widget.palette, widget.theme = "colorblind", "light"
    with pytest.raises(qw.widget.InvalidValue, match="'rainbow'.*default, colorblind"):
        widget.palette = "rainbow"
    with pytest.raises(qw.widget.InvalidValue, match="'sepia'.*dark, light"):
        widget.theme = "sepia"
    with pytest.raises(qw.widget.InvalidValue, match="presentation must be True or False"):
        widget.presentation = "big"
    assert (widget.palette, widget.theme, widget.presentation) == ("colorblind", "light", False)
    assert widget.look is colours.look("colorblind", "light")
    with pytest.raises(ValueError, match="'neon'"):
        qw.QLearningWidget(palette="neon")


def test_the_look_reaches_the_css_classes_and_the_legend(widget):
    assert "cyan" in widget.panels.legend.value
    widget.palette = "Colour Blind"  # spelled as a person types it
    assert widget.palette == "colorblind" and "qw-colorblind" in widget._dom_classes
    assert "blue" in widget.panels.legend.value and "cyan" not in widget.panels.legend.value
    widget.theme = "light"
    assert "qw-light" in widget._dom_classes
    widget.palette, widget.theme = "default", "dark"
    assert not {"qw-light", "qw-colorblind"} & set(widget._dom_classes)


def test_a_palette_switch_repaints_every_layer_in_the_new_colours(widget, sent):
    widget.train(5)
    sent.clear()
    widget.theme = "light"
    drawn = replay(sent)
    bottom = widget.painter.canvas[0].model_id
    grid_lines = [d for d in drawn if d.canvas == bottom and d.name == "fillRect"]
    assert (
        css_rgb(grid_lines[0].style["fill_style"])
        == colours.look("default", "light").colours.grid_line
    )
    assert any(d.name == "fillStyledPolygons" for d in drawn)


def test_presentation_draws_larger_cells_and_tags_the_widget(widget):
    width, size = widget.painter.canvas.width, widget.painter.grid.cell_size
    widget.step()
    widget.presentation = True
    assert "qw-presentation" in widget._dom_classes
    assert widget.painter.grid.cell_size == round(1.5 * size)
    assert widget.painter.canvas.width > 1.4 * width
    assert (
        widget.painter.grid.number_px > 1.4 * qw.widget.scene.layout(widget.world, size).number_px
    )
    # A click still lands on the right cell at the new size.
    assert widget.painter.cell_at(1.5 * size * 2.5, 1.5 * size * 0.5) == (2, 0)
    widget.presentation = False
    assert widget.painter.canvas.width == width and "qw-presentation" not in widget._dom_classes
