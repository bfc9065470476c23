"""The painter: batched calls, one message per frame, and only what changed is sent."""

from __future__ import annotations

import json

import numpy as np
import pytest
from ipycanvas import canvas as ipycanvas_canvas

import qwidget as qw
from qwidget.widget.canvas import LAYERS, CurvePainter, GridPainter, GridView, frame


def view(world, q=None, agent=None, **options) -> GridView:
    q = np.zeros((world.n_states, 4)) if q is None else q
    return GridView(world=world, q=q, agent=world.start if agent is None else agent, **options)


def open_field(size: int) -> qw.GridWorld:
    rows = ["S" + "." * (size - 1)] + ["." * size] * (size - 2) + ["." * (size - 1) + "G"]
    return qw.GridWorld.from_text("\n".join(rows))


def test_canvas_has_four_layers_and_a_fixed_css_size():
    painter = GridPainter(qw.presets.load("Simple"), cell_size=60)
    assert len(painter.canvas._canvases) == len(LAYERS) == 4
    assert (painter.canvas.width, painter.canvas.height) == (301, 301)
    assert (painter.canvas.layout.width, painter.canvas.layout.height) == ("301px", "301px")
    assert painter.cell_at(61, 10) == (1, 0) and painter.cell_at(300.5, 10) is None


def test_first_paint_draws_every_layer_in_one_message(sent):
    world = qw.presets.load("Walls")
    painter = GridPainter(world, cell_size=40)
    sent.clear()
    shown = painter.paint(view(world))
    assert shown.cells and shown.full_values
    assert shown.values == int(np.count_nonzero(world.open_states))
    assert len(sent.messages) == 1
    commands = sent.commands()
    assert commands[0] == "switchCanvas"
    assert commands.count("fillStyledRects") == 2  # cell colours, heatmap
    assert commands.count("fillStyledPolygons") == 1  # every triangle at once
    assert "fillText" not in commands  # the glyphs are shapes, no emoji font needed


def test_nothing_changed_repaints_only_the_overlay(sent):
    world = qw.presets.load("Simple")
    painter = GridPainter(world, cell_size=40)
    painter.paint(view(world))
    sent.clear()
    shown = painter.paint(view(world, trail=[0, 1, 2], agent=2))
    assert not shown.cells and shown.values == 0 and not shown.full_values
    assert "fillStyledRects" not in sent.commands()
    assert "strokeLines" in sent.commands()


def test_a_step_repaints_only_the_updated_cell(sent):
    world = qw.presets.load("Simple")
    painter = GridPainter(world, cell_size=40)
    q = np.zeros((world.n_states, 4))
    painter.paint(view(world, q))
    q = q.copy()
    q[7, 3] = -0.1
    sent.clear()
    shown = painter.paint(view(world, q, agent=8, trail=[0, 1, 2, 7, 8]))
    assert shown.values == 1 and not shown.full_values and not shown.cells
    assert len(sent.messages) == 1
    # The value layer is not cleared: the opaque square covers the cell's old picture.
    assert sent.commands().count("clear") == 1  # the overlay's


def test_a_slow_step_costs_the_same_bytes_on_any_grid_size(sent):
    costs = {}
    for size in (5, 14):
        world = open_field(size)
        painter = GridPainter(world, cell_size=30)
        q = np.zeros((world.n_states, 4))
        q[0] = [-1, -1, -1, 50]  # keeps the scale at 100 for both steps
        painter.paint(view(world, q))
        q = q.copy()
        q[1, 1] = -0.1
        sent.clear()
        painter.paint(view(world, q, agent=1, trail=[0, 1]))
        costs[size] = sent.bytes
        sent.clear()
        painter.forget()
        painter.paint(view(world, q, agent=1, trail=[0, 1]))
        costs[f"full {size}"] = sent.bytes
    assert costs[14] == pytest.approx(costs[5], rel=0.05)
    assert costs["full 14"] > 4 * costs[14]


def test_a_new_colour_scale_repaints_the_whole_value_layer(sent):
    world = qw.presets.load("Simple")
    painter = GridPainter(world, cell_size=40)
    q = np.zeros((world.n_states, 4))
    painter.paint(view(world, q))
    q = q.copy()
    q[3, 1] = 250.0  # beyond the rewards: the scale goes from 100 to 500
    sent.clear()
    shown = painter.paint(view(world, q))
    assert shown.full_values and shown.scale == 500
    assert sent.commands().count("clear") == 2  # the value layer and the overlay


def test_a_reload_repaints_the_same_map_and_a_new_theme_or_map_its_own(sent):
    """The map's commands are kept for a repaint of the same map: after a reload the page
    gets exactly what the first paint sent, with the values and the overlay as they are;
    another look or another map is drawn anew, not from what was kept."""
    world = qw.presets.load("Dangerous")
    painter = GridPainter(world, cell_size=40)
    sent.clear()
    painter.paint(view(world))
    first = [bytes(memoryview(b)) for b in sent.messages[0][1]]
    for _ in range(2):
        painter.forget()
        sent.clear()
        assert painter.paint(view(world)).cells
        assert [bytes(memoryview(b)) for b in sent.messages[0][1]] == first

    def batch(sent):
        return json.loads(bytes(memoryview(sent.messages[0][1][0])))

    light = qw.widget.colours.look("default", "light")
    picture = qw.widget.scene.q_picture(world, np.zeros((world.n_states, 4)), look=light)
    sent.clear()
    assert painter.paint(view(world, picture=picture)).cells
    grid_line = "rgba({}, {}, {}, 1)".format(*light.colours.grid_line)
    assert batch(sent)[2] == [ipycanvas_canvas.COMMANDS["set"], [0, grid_line]]
    closed = int(np.count_nonzero(~world.open_states))
    edited = world.with_cell(2, 1, "#")
    assert world.cell(2, 1) == qw.Cell.EMPTY
    sent.clear()
    assert painter.paint(view(edited)).cells
    cells = next(c for c in batch(sent) if c[0] == ipycanvas_canvas.COMMANDS["fillStyledRects"])
    assert cells[1][0]["shape"] == [closed + 1]  # the new wall's square is drawn


def test_an_edited_map_repaints_the_cells_and_a_new_size_resizes():
    world = qw.presets.load("Simple")
    painter = GridPainter(world, cell_size=40)
    painter.paint(view(world))
    edited = world.with_cell(2, 2, "wall")
    assert painter.paint(view(edited)).cells
    cliff = qw.presets.load("CliffWalking")
    shown = painter.paint(view(cliff))
    assert shown.cells and (painter.canvas.width, painter.canvas.height) == (481, 161)


def test_policy_arrows_are_drawn_with_the_values(sent):
    world = qw.presets.load("Simple")
    painter = GridPainter(world, cell_size=40)
    q = np.zeros((world.n_states, 4))
    q[0] = [0, 1, 0, 0]
    painter.paint(view(world, q))
    sent.clear()
    assert painter.paint(view(world, q, policy=True)).full_values
    assert "fillPolygons" in sent.commands()


def test_frame_recovers_when_drawing_raises(sent):
    painter = GridPainter(qw.presets.load("Simple"), cell_size=40)
    manager = ipycanvas_canvas._CANVAS_MANAGER
    with pytest.raises(RuntimeError), frame(painter.canvas):
        painter.canvas[0].fill_rect(0, 0, 5)
        raise RuntimeError("boom")
    assert manager._caching is False and manager._commands_cache == []
    sent.clear()
    painter.canvas[0].fill_rect(0, 0, 5)  # drawing outside a frame is sent at once again
    assert sent.commands() == ["switchCanvas", "fillRect"]


def test_every_frame_starts_with_a_switch_so_a_reloaded_page_can_draw(sent):
    world = qw.presets.load("Simple")
    painter = GridPainter(world, cell_size=40)
    painter.paint(view(world))
    sent.clear()
    painter.paint(view(world, hover=(1, 1)))
    assert sent.commands()[0] == "switchCanvas"
    assert "strokeRect" in sent.commands()  # the hover highlight


def test_curve_painter_sends_one_message(sent):
    curve = CurvePainter(width=300, height=120)
    for rewards in (np.array([]), np.array([-5.0]), np.linspace(-100, 90, 500)):
        sent.clear()
        curve.paint(rewards)
        assert len(sent.messages) == 1
    assert sent.commands().count("strokeLines") == 2


# -- views, numbers, the DP policy and slips ----------------------------------------------------


def pictures(world, sim=None):
    """Every view's picture of a simulation on ``world`` (seeded, some steps taken)."""
    from qwidget.widget import views

    sim = sim or qw.Simulation(world, qw.QLearner(world.n_states, seed=0))
    cache = views.OptimalCache()
    src = views.Sources(world, sim.learner, lambda: cache(sim.world, sim.learner.gamma))
    return sim, {name: views.picture(name, src) for name in views.VIEWS}


def test_a_view_change_is_one_full_frame_within_the_budget(sent):
    world = open_field(20)
    sim, _ = pictures(world)
    sim.train(30)
    painter = GridPainter(world)
    painter.paint(view(world, sim.learner.q))
    _, shown = pictures(world, sim)
    for name in ["q*", "error", "visits", "q"]:  # from the Q view to each other and back
        picture = shown[name]
        sent.clear()
        frame = painter.paint(view(world, sim.learner.q, picture=picture))
        assert frame.full_values and not frame.cells and frame.view == name
        assert len(sent.messages) == 1
        assert sent.bytes / world.n_states <= 130, (name, sent.bytes / world.n_states)


def test_a_step_in_any_view_sends_only_the_cell_it_changed(sent):
    world = qw.presets.load("Simple")
    sim, _ = pictures(world)
    sim.train(5)
    for name in ("q", "q*", "error", "visits"):
        painter = GridPainter(world, cell_size=40)
        painter.paint(GridView.of(sim, picture=pictures(world, sim)[1][name]))
        sim.step()
        sent.clear()
        frame = painter.paint(GridView.of(sim, picture=pictures(world, sim)[1][name]))
        assert not frame.full_values
        assert frame.values == (0 if name == "q*" else 1), name
        assert len(sent.messages) == 1


def test_numbers_are_one_text_each_in_one_font_with_a_halo(sent):
    world = qw.presets.load("Simple")
    painter = GridPainter(world)
    q = np.zeros((world.n_states, 4))
    painter.paint(view(world, q))
    sent.clear()
    frame = painter.paint(view(world, q, numbers=True))
    open_cells = int(np.count_nonzero(world.open_states))
    assert frame.full_values and frame.values == open_cells
    commands = sent.commands()
    assert commands.count("fillText") == 4 * open_cells  # the agent is shapes, not text
    # A step repaints one cell: its four numbers with it.
    q = q.copy()
    q[0, 3] = -0.1
    sent.clear()
    painter.paint(view(world, q, numbers=True))
    assert sent.commands().count("fillText") == 4


def test_a_full_frame_with_numbers_costs_about_32_bytes_more_per_number(sent):
    world = open_field(20)
    rng = np.random.default_rng(0)
    q = rng.normal(0, 20, (world.n_states, 4))
    q[~world.open_states] = 0
    painter = GridPainter(world)
    costs = {}
    for numbers in (False, True):
        painter.paint(view(world, q))
        painter.forget()
        painter.paint(view(world, q, numbers=numbers))
        sent.clear()
        painter.paint(view(world, q * 1.01, numbers=numbers))
        costs[numbers] = sent.bytes / world.n_states
    assert costs[False] <= 130
    # ipycanvas sends each text as its own command, '[28, ["-2.7", 14, 22, 16], 0], ': four a
    # cell, whole-pixel places, the font and the halo set once for the frame.
    assert costs[True] - costs[False] <= 4 * 33


def test_the_error_view_outlines_and_the_q_star_view_hatches(sent):
    world = qw.GridWorld.from_text("S.#.\n..#G")
    sim = qw.Simulation(world, qw.QLearner(world.n_states, gamma=1.0, seed=0))
    _, shown = pictures(world, sim)
    painter = GridPainter(world, cell_size=40)
    sent.clear()
    painter.paint(GridView.of(sim, picture=shown["error"]))
    assert "strokeRects" in sent.commands()  # cells whose greedy action is wrong
    assert "strokeLineSegments" in sent.commands()  # the walled-in cells have no Q*
    sent.clear()
    painter.paint(GridView.of(sim, picture=shown["q*"]))
    assert "strokeRects" not in sent.commands() and "strokeLineSegments" in sent.commands()


def test_the_dp_policy_is_drawn_and_repainted_where_it_changed(sent):
    from qwidget.widget.dp import Planner

    world = qw.presets.load("Simple")
    sim = qw.Simulation(world, qw.QLearner(world.n_states, seed=0))
    planner = Planner(world)
    painter = GridPainter(world, cell_size=40)
    painter.paint(GridView.of(sim))
    sent.clear()
    assert painter.paint(GridView.of(sim, dp_policy=planner.policy(world))).full_values
    assert "fillPolygons" in sent.commands()
    sim.learner.q[0] = [0, 0, 0, 1]
    sim.learner.q[1] = [0, 0, 0, 1]
    painter.paint(GridView.of(sim, dp_policy=planner.policy(world)))
    planner.improve(sim)
    frame = painter.paint(GridView.of(sim, dp_policy=planner.policy(world)))
    assert frame.full_values  # every cell's π changed from uniform to one action
    sim.learner.q[2] = [0, 0, 0, 1]
    painter.paint(GridView.of(sim, dp_policy=planner.policy(world)))
    assert planner.improve(sim) == 1  # only (2,0) turns to RIGHT
    sent.clear()
    frame = painter.paint(GridView.of(sim, dp_policy=planner.policy(world)))
    assert frame.values == 1 and not frame.full_values
    assert planner.improve(sim) == 0
    assert painter.paint(GridView.of(sim, dp_policy=planner.policy(world))).values == 0


def test_a_slipped_step_is_marked_on_the_path(sent):
    world = qw.GridWorld.from_text("S...\n....\n...G", slip=0.9)
    sim = qw.Simulation(world, qw.QLearner(world.n_states, seed=1))
    painter = GridPainter(world, cell_size=40)
    painter.paint(GridView.of(sim))
    while not sim.step().slipped:
        pass
    record = sim.last
    shown = GridView.of(sim)
    assert (record.state, record.moved, record.next_state) in shown.slips
    sent.clear()
    painter.paint(shown)
    assert "strokeLineSegments" in sent.commands()
