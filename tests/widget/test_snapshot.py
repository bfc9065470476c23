"""The static picture a displayed widget stores beside its live view (widget/snapshot.py)."""

from __future__ import annotations

import base64
import re
import warnings
from pathlib import Path

import nbformat
import pytest
from nbconvert import HTMLExporter
from nbconvert.preprocessors import ExecutePreprocessor

import qwidget as qw
from qwidget.widget import scene, snapshot
from qwidget.widget.snapshot import SVG_MIME, caption

NOTEBOOKS = Path(__file__).resolve().parents[2] / "notebooks"
WIDGET_VIEW = "application/vnd.jupyter.widget-view+json"


def svg_of(widget) -> str:
    return widget._repr_mimebundle_()[SVG_MIME]


def pictures_in(html: str) -> list[str]:
    """The SVG documents an HTML export shows, inline or as base64 data URLs."""
    found = re.findall(r"<svg\b.*?</svg>", html, flags=re.S)
    for data in re.findall(r'src="data:image/svg\+xml;base64,([^"]+)"', html):
        found.append(base64.b64decode(data).decode("utf-8"))
    return found


def test_the_bundle_keeps_the_live_view_and_the_repr_and_adds_the_grid(widget):
    bundle = widget._repr_mimebundle_()
    assert bundle[WIDGET_VIEW]["model_id"] == widget.model_id
    assert bundle["text/plain"] == repr(widget)
    svg = bundle[SVG_MIME]
    assert svg.startswith("<svg ") and svg.rstrip().endswith("</svg>")
    assert "<title>Simple · Q-learning · episode 0, step 0</title>" in svg
    # One square per cell of the map, as on the canvas.
    size = widget.painter.grid.cell_size
    squares = re.findall(rf'<rect x="\d+" y="\d+" width="{size}" height="{size}"', svg)
    assert len(squares) >= widget.world.n_states


def test_a_seeded_widget_gives_the_same_bytes_every_time():
    first = qw.QLearningWidget(preset="Maze", seed=3)
    second = qw.QLearningWidget(preset="Maze", seed=3)
    first.train(20)
    second.train(20)
    assert svg_of(first) == svg_of(second)
    first.close()
    second.close()


def test_the_picture_is_the_grid_at_display_time(widget):
    fresh = svg_of(widget)
    widget.train(30)
    trained = svg_of(widget)
    assert trained != fresh
    assert "episode 30, step 0" in trained

    # Learned values colour the triangles (drawn before the grid lines, the glyphs after
    # them): the fresh grid has only the zero colour.
    def triangle_colours(svg):
        triangles = svg.split("<line", 1)[0]
        return set(re.findall(r'<polygon points="[^"]+" fill="(#[0-9a-f]{6})"', triangles))

    fresh_colours, trained_colours = triangle_colours(fresh), triangle_colours(trained)
    assert len(fresh_colours) == 1 and len(trained_colours) > 1


def test_policy_arrows_follow_show_policy(widget):
    widget.train(30)
    without = svg_of(widget)
    widget.show_policy = True
    assert len(svg_of(widget)) > len(without)


def test_a_picture_that_fails_still_displays_the_live_widget(widget, monkeypatch):
    def broken(*args, **kwargs):
        raise ValueError("cannot draw this")

    monkeypatch.setattr(snapshot, "render_svg", broken)
    with pytest.warns(UserWarning, match="no static picture"):
        bundle = widget._repr_mimebundle_()
    assert WIDGET_VIEW in bundle and SVG_MIME not in bundle


def test_caption_names_a_custom_map_and_the_rule():
    world = qw.GridWorld.from_text("S..\n..G")
    widget = qw.QLearningWidget(world=world, method="sarsa", seed=0)
    assert caption(widget.simulation, widget.preset) == "Custom · Sarsa · episode 0, step 0"
    widget.close()


@pytest.mark.parametrize("name", ["00_welcome.ipynb", "05_bootstrapping.ipynb"])
def test_a_stored_lesson_exports_to_html_with_the_grid_not_the_repr(name):
    notebook = nbformat.read(NOTEBOOKS / name, as_version=4)
    html, _ = HTMLExporter().from_notebook_node(notebook)
    titles = [re.search(r"<title>(.*?)</title>", svg) for svg in pictures_in(html)]
    assert any(t and "· Q-learning · episode" in t.group(1) for t in titles), name
    assert "QLearningWidget(preset=" not in html
    assert "VBox(" not in html


def test_a_freshly_executed_notebook_exports_the_trained_grid(tmp_path):
    notebook = nbformat.v4.new_notebook()
    notebook.cells = [
        nbformat.v4.new_code_cell(
            "import qwidget as qw\nw = qw.QLearningWidget(preset='Cliff', seed=0)\nw.train(5)\nw"
        )
    ]
    runner = ExecutePreprocessor(timeout=120, kernel_name="python3", store_widget_state=False)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # jupyter_client's, not ours
        runner.preprocess(notebook, {"metadata": {"path": str(tmp_path)}})
    html, _ = HTMLExporter().from_notebook_node(notebook)
    svgs = [svg for svg in pictures_in(html) if "Cliff · Q-learning · episode 5, step 0" in svg]
    assert len(svgs) == 1
    assert "<polygon" in svgs[0]


def test_the_static_picture_draws_its_glyphs_as_shapes_not_emoji():
    """A handout, GitHub page or lab PC without a colour emoji font shows the same cells."""
    from qwidget.widget import glyphs
    from qwidget.widget.svg import render_svg

    world = qw.presets.load("Dangerous")
    svg = render_svg(world, agent=world.start, cell_size=48)
    assert not re.search("[\U0001f300-\U0001faff\u2600-\u27bf]", svg)
    assert "<text" not in svg.split("</g>", 1)[0].split("<g ", 1)[1]  # only the caption is text
    for batch in glyphs.cell_glyphs(world, scene.layout(world, 48).origins, 48):
        assert glyphs.svg_shapes(batch) in svg
