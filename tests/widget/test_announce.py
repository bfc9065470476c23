"""The sentences the screen-reader region says after each step."""

from __future__ import annotations

import numpy as np

import qwidget as qw
from qwidget.widget.announce import announce, cell_sentence, number

MINUS = "\u2212"


def simulation(text, **world_args):
    world = qw.GridWorld.from_text(text, **world_args)
    learner = qw.QLearner(world.n_states, alpha=0.5, gamma=0.9, epsilon=0.0, seed=0)
    return qw.Simulation(world, learner, max_steps=100)


def test_a_move_says_from_where_to_where_the_reward_and_the_q_change():
    sim = simulation("S..\n..G")
    sim.learner.q[0] = [0, 0, 0, 8.4]
    record = sim.move("RIGHT")
    assert (
        announce(record, sim.world)
        == f"step 1: you moved RIGHT from (0,0) to (1,0), reward {MINUS}1, Q 8.4 → 3.7"
    )


def test_a_chosen_step_names_the_action_and_a_random_one_says_so():
    sim = simulation("S..\n..G")
    sim.learner.q[0] = [0, 0, 0, 1.0]  # greedy: RIGHT
    text = announce(sim.step(), sim.world)
    assert text.startswith("step 1: from (0,0) RIGHT to (1,0), reward −1, Q 1 → 0")
    assert "random" not in text
    sim.learner.epsilon = 1.0
    texts = [announce(sim.step(), sim.world) for _ in range(3)]
    assert all(t.endswith("a random move (ε)") for t in texts)


def test_bumps_say_wall_or_edge():
    sim = simulation("S#.\n..G")
    assert ", bumped into the edge, stayed at (0,0)" in announce(sim.move("UP"), sim.world)
    assert ", bumped into a wall, stayed at (0,0)" in announce(sim.move("RIGHT"), sim.world)


def test_the_goal_and_a_pit_end_the_episode_in_words():
    sim = simulation("SG\nX.")
    text = announce(sim.move("RIGHT"), sim.world)
    assert "to the goal (1,0)" in text
    assert text.endswith("goal reached: episode 0 ends, total reward 100")
    text = announce(sim.move("DOWN"), sim.world)
    assert "into the pit at (0,1)" in text and "fell into the pit: episode 1 ends" in text


def test_a_restart_pit_sends_back_to_the_start():
    sim = simulation("S.\nXG", pit="restart")
    sim.move("RIGHT")
    sim.move("DOWN")  # (1,1) is the goal: a new episode starts on (0,0)
    text = announce(sim.move("DOWN"), sim.world)
    assert "fell into the pit at (0,1), back to the start (0,0)" in text
    assert "ends" not in text


def test_a_slip_says_which_way_the_ice_went():
    sim = simulation("S..\n...\n..G", slip=1.0)
    record = sim.move("RIGHT")  # slip 1: always perpendicular
    assert record.slipped
    text = announce(record, sim.world)
    assert f"you moved RIGHT from (0,0), slipped {qw.Action(record.moved).name}" in text


def test_the_time_limit_is_said():
    world = qw.GridWorld.from_text("S..\n..G")
    learner = qw.QLearner(world.n_states, epsilon=0.0, seed=0)
    sim = qw.Simulation(world, learner, max_steps=2)
    sim.move("UP")
    text = announce(sim.move("UP"), world)
    assert "time limit: episode 0 ends after 2 steps, total reward −10" in text


def test_a_sweep_and_no_step_yet():
    sim = simulation("S..\n..G")
    assert announce(None) == "No step yet."
    text = announce(sim.sweep(), sim.world)
    assert text.startswith("Bellman optimality sweep: largest change 100 at (2,0) DOWN")


def test_numbers_round_and_use_a_real_minus():
    assert [number(v) for v in (4.2, -0.19, 0.0, -0.001, 95.125, float("nan"))] == [
        "4.2",
        f"{MINUS}0.19",
        "0",
        "0",
        "95.12",
        "undefined",
    ]


def test_the_cursor_cell_in_words():
    sim = simulation("S#\n.G")
    q = np.zeros((4, 4))
    q[0] = [0.5, -1, 0, 4.6]
    assert cell_sentence(sim.world, q, 0, 0, agent=0) == (
        f"(0,0) start, the agent is here: Q UP 0.5, DOWN {MINUS}1, LEFT 0, RIGHT 4.6"
    )
    assert cell_sentence(sim.world, q, 1, 0) == "(1,0) wall, no Q values"
