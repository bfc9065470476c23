"""Static pictures: the same scene as the widget, as SVG that a saved notebook keeps."""

import re

import numpy as np
import pytest

import qwidget as qw
from qwidget import lessons
from qwidget.widget import scene


def _fills(svg: str) -> list[str]:
    return re.findall(r'<polygon points="[^"]+" fill="(#[0-9a-f]{6})"', svg)


def test_a_fresh_world_shows_dim_cyan_triangles_on_every_open_cell():
    world = qw.presets.load("Simple")
    picture = lessons.picture(world)
    fills = _fills(picture.svg)
    dim = "#{:02x}{:02x}{:02x}".format(*scene.triangle_rgb(np.zeros(1), 100.0)[0])
    open_cells = world.n_states - 1  # every cell but the goal
    assert fills.count(dim) == 4 * open_cells


def test_negative_and_positive_values_get_magenta_and_cyan():
    world = qw.presets.load("Simple")
    q = np.zeros((world.n_states, 4))
    q[0] = [-0.1, 90.0, 0.0, 0.0]
    fills = _fills(lessons.picture(world, q=q).svg)[:4]
    colours = [tuple(int(f[i : i + 2], 16) for i in (1, 3, 5)) for f in fills]
    magenta, cyan = colours[0], colours[1]
    assert magenta[0] > magenta[1] and magenta[2] > magenta[1]  # red and blue over green
    assert cyan[1] > cyan[0] and cyan[2] > cyan[0]  # green and blue over red
    assert sum(cyan) > sum(magenta)  # +90 is brighter than -0.1, yet -0.1 is not dim cyan


def test_the_caption_is_the_text_form_so_notebook_tests_compare_a_stable_line():
    sim = qw.Simulation(qw.presets.load("Cliff"), qw.QLearner(25, seed=0))
    sim.train(5)
    assert repr(lessons.picture(sim, title="after 5 episodes")) == "<picture: after 5 episodes>"
    assert repr(lessons.picture(sim)) == "<picture: Cliff>"


def test_the_same_state_gives_the_same_picture():
    def draw():
        sim = qw.Simulation(qw.presets.load("Maze"), qw.QLearner(25, seed=3))
        sim.train(20)
        return lessons.picture(sim, policy=True).svg

    assert draw() == draw()


def test_the_policy_adds_one_white_arrow_per_best_action():
    world = qw.presets.load("Simple")
    q = np.zeros((world.n_states, 4))
    q[0, qw.Action.RIGHT] = 1.0
    q[1, [qw.Action.DOWN, qw.Action.RIGHT]] = 2.0  # a tie: two arrows
    with_policy = _fills(lessons.picture(world, q=q, policy=True).svg)
    assert with_policy.count("#ffffff") == 3


def test_pictures_side_by_side_are_one_svg():
    world = qw.presets.load("Walls")
    strip = lessons.pictures([lessons.picture(world, title=str(i)) for i in range(5)], columns=3)
    assert strip.svg.count("<svg ") == 6  # the frame and five pictures
    assert repr(strip) == "<picture: 0 | 1 | 2 | 3 | 4>"


def test_only_simulations_and_worlds_can_be_drawn():
    with pytest.raises(ValueError, match="Simulation or a GridWorld"):
        lessons.picture("Simple")
