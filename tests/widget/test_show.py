"""qw.show(q, world): any Q table painted read-only in the widget's grid (widget/show.py)."""

from __future__ import annotations

import re
from collections import defaultdict

import numpy as np
import pytest

import qwidget as qw
from qwidget.engine.world import Action
from qwidget.widget import scene, show
from qwidget.widget.snapshot import SVG_MIME

FROZEN = "SFFF\nFHFH\nFFFH\nHFFG"


#: FrozenLake's action order, as GridWorld.from_gymnasium remembers it.
FROZEN_LAKE_ORDER = (Action.LEFT, Action.DOWN, Action.RIGHT, Action.UP)


@pytest.fixture(autouse=True)
def fresh_views():
    show._VIEWS.clear()
    yield
    for view in show._VIEWS.values():
        view.close()
    show._VIEWS.clear()


def painted(view) -> np.ndarray:
    """The values the grid's value layer holds after the last paint (what the canvas shows)."""
    return view.painter._shown.values


def triangle_fills(view) -> list[str]:
    """The static picture's triangle colours: four per open cell, in qwidget's action order."""
    return re.findall(r'<polygon points="[^"]+" fill="(#[0-9a-f]{6})"', view._snapshot())


def test_show_displays_one_read_only_view_and_paints_the_table(capsys):
    world = qw.presets.load("Cliff")
    q = np.random.default_rng(0).normal(size=(world.n_states, 4))
    assert qw.show(q, world) is None
    view = show.shown_view(world)
    assert view is not None and "QTableView" in capsys.readouterr().out  # it was displayed
    np.testing.assert_array_equal(painted(view), q)
    # Read-only: a canvas and a caption, no buttons, sliders or mouse handlers that edit.
    assert [type(child).__name__ for child in view.children] == [
        "HTML",  # the style sheet
        "HTML",  # the caption
        "MultiCanvas",
        "HTML",  # the colour key
    ]
    assert "Triangles: one per action" in view.legend.value and "Agent" not in view.legend.value
    assert "read-only" in view.caption.value
    top = view.painter.canvas._canvases[-1]
    assert not top._mouse_down_callbacks.callbacks and not top._mouse_move_callbacks.callbacks


def test_calling_again_repaints_the_same_view(capsys):
    world = qw.presets.load("Cliff")
    qw.show(np.zeros((world.n_states, 4)), world)
    view = show.shown_view(world)
    capsys.readouterr()
    q = np.full((world.n_states, 4), -3.0)
    qw.show(q, world, title="after 50 episodes")
    assert show.shown_view(world) is view and view.paints == 2
    assert capsys.readouterr().out == ""  # not displayed a second time
    np.testing.assert_array_equal(painted(view), q)
    assert "after 50 episodes" in view.caption.value


def test_another_size_or_new_true_or_a_closed_view_gets_its_own_view():
    cliff, simple = qw.presets.load("Cliff"), qw.presets.load("CliffWalking")
    qw.show(np.zeros((cliff.n_states, 4)), cliff)
    first = show.shown_view(cliff)
    qw.show(np.zeros((simple.n_states, 4)), simple)
    assert show.shown_view(simple) is not first and show.shown_view(cliff) is first
    qw.show(np.ones((cliff.n_states, 4)), cliff, new=True)
    second = show.shown_view(cliff)
    assert second is not first
    second.close()
    qw.show(np.ones((cliff.n_states, 4)), cliff)
    assert show.shown_view(cliff) not in (first, second)


def test_the_same_size_with_another_map_repaints_the_map_too():
    world = qw.GridWorld.from_text("S..\n...\n..G")
    other = qw.GridWorld.from_text("S#.\n.#.\n..G")
    qw.show(np.zeros((9, 4)), world)
    qw.show(np.zeros((9, 4)), other)
    assert show.shown_view(world).world is other


def test_a_gymnasium_ordered_table_lands_on_the_right_arrows():
    world = qw.GridWorld.from_text(FROZEN, gym_actions=FROZEN_LAKE_ORDER)
    q = np.zeros((world.n_states, 4))
    q[0, 0] = 1.0  # Gymnasium's action 0 in FrozenLake: LEFT
    q[1, 3] = -1.0  # Gymnasium's action 3: UP
    qw.show(q, world)
    view = show.shown_view(world)
    shown = painted(view)
    assert shown[0, Action.LEFT] == 1.0 and shown[0].sum() == 1.0
    assert shown[1, Action.UP] == -1.0 and shown[1].sum() == -1.0
    assert "Gymnasium's action order" in view.caption.value
    fills = triangle_fills(view)
    zero = fills[4 * 2]  # cell 2 is all zeros
    assert [fill != zero for fill in fills[0:4]] == [False, False, True, False]
    assert [fill != zero for fill in fills[4:8]] == [True, False, False, False]


def test_a_plain_world_takes_the_columns_in_qwidget_order():
    world = qw.GridWorld.from_text(FROZEN)
    q = np.zeros((world.n_states, 4))
    q[0, Action.RIGHT] = 2.0
    qw.show(q, world)
    assert painted(show.shown_view(world))[0, Action.RIGHT] == 2.0
    assert "qwidget's action order" in show.shown_view(world).caption.value


def test_the_colours_follow_the_values():
    world = qw.GridWorld.from_text("S..G")
    q = np.zeros((4, 4))
    q[0] = [5.0, -5.0, 0.0, 1.0]
    qw.show(q, world)
    view = show.shown_view(world)
    layer = scene.picture_layer(world, scene.q_picture(world, painted(view)), view.painter.grid)
    expected = scene.q_picture(world, q)
    np.testing.assert_array_equal(
        layer.triangle_rgb[:4], expected.colour(q[[0]], expected.scale).reshape(-1, 3)
    )
    up, down, _, right = layer.triangle_rgb[:4]
    assert up[2] > down[2] and down[0] > up[0]  # positive cyan, negative magenta
    assert not np.array_equal(up, right)  # 5 is brighter than 1


def test_the_static_picture_is_the_table_shown():
    world = qw.presets.load("Simple")
    q = np.zeros((world.n_states, 4))
    q[0, Action.DOWN] = 3.0
    qw.show(q, world, title="my table")
    bundle = show.shown_view(world)._repr_mimebundle_()
    assert "<title>my table</title>" in bundle[SVG_MIME]
    assert "application/vnd.jupyter.widget-view+json" in bundle


@pytest.mark.parametrize(
    ("q", "message"),
    [
        (np.zeros((16, 3)), r"q must have shape \(16, 4\).*got \(16, 3\)"),
        (np.zeros(64), r"q must have shape \(16, 4\).*got \(64,\)"),
        (np.zeros((15, 4)), r"got \(15, 4\)"),
        ([["a", "b", "c", "d"]] * 16, "q must be an array of numbers"),
        (np.where(np.eye(16, 4) > 0, np.nan, 0.0), r"finite.*q\[0, 0\] \(cell \(0,0\)\) is nan"),
        (np.full((16, 4), np.inf), r"64 value\(s\) in all are not finite"),
    ],
)
def test_a_bad_table_is_refused_and_the_picture_stays(q, message):
    world = qw.GridWorld.from_text(FROZEN)
    good = np.ones((16, 4))
    qw.show(good, world)
    view = show.shown_view(world)
    with pytest.raises(ValueError, match=message):
        qw.show(q, world)
    assert view.paints == 1
    np.testing.assert_array_equal(painted(view), good)


def test_a_bad_table_on_first_call_shows_nothing():
    world = qw.GridWorld.from_text(FROZEN)
    with pytest.raises(ValueError, match="shape"):
        qw.show(np.zeros((4, 4)), world)
    assert show.shown_view(world) is None


def test_a_world_that_is_not_a_grid_world_is_refused():
    with pytest.raises(ValueError, match="world must be a GridWorld or a preset name"):
        qw.show(np.zeros((16, 4)), {"map": FROZEN})


def test_a_preset_name_is_a_world():
    world = qw.presets.load("Simple")
    qw.show(np.zeros((world.n_states, 4)), "Simple")
    assert show.shown_view(world).world.name == "Simple"


def test_a_broken_action_order_is_named():
    # The world refuses it when it is made, so no table is ever painted with it.
    with pytest.raises(ValueError, match=r"gym_actions must list each of .* got \(0, 0, 1, 2\)"):
        qw.GridWorld.from_text(FROZEN, gym_actions=(0, 0, 1, 2))


def test_a_dict_of_rows_is_a_table_too():
    world = qw.GridWorld.from_text(FROZEN)
    q = defaultdict(lambda: np.zeros(4))
    q[5] = np.array([0.0, 0.5, 0.0, 0.0])
    qw.show(q, world)
    shown = painted(show.shown_view(world))
    assert shown[5, Action.DOWN] == 0.5 and np.count_nonzero(shown) == 1


@pytest.mark.parametrize(
    ("q", "message"),
    [
        ({16: [0, 0, 0, 0]}, "keys must be states 0 to 15.*got 16"),
        ({0: [1, 2]}, r"q\[0\] must hold 4"),
    ],
)
def test_a_bad_dict_is_named(q, message):
    with pytest.raises(ValueError, match=message):
        qw.show(q, qw.GridWorld.from_text(FROZEN))
