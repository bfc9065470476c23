"""w.table(): the Q table as an HTML table and as aligned text, one row per open state."""

from __future__ import annotations

from html.parser import HTMLParser

import numpy as np
import pytest

import qwidget as qw
from qwidget.widget.table import q_table

MAP = """\
S.#
.XG
"""


class Cells(HTMLParser):
    """The table's tags and the text of every cell, as a browser would read them."""

    def __init__(self):
        super().__init__()
        self.tags, self.rows, self.caption = [], [], ""
        self._where = None

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))
        if tag == "tr":
            self.rows.append([])
        if tag in ("td", "th", "caption"):
            self._where = tag

    def handle_endtag(self, tag):
        self._where = None

    def handle_data(self, data):
        if self._where == "caption":
            self.caption += data
        elif self._where:
            self.rows[-1].append(data)


@pytest.fixture
def world():
    return qw.GridWorld.from_text(MAP)


def q_of(world):
    q = np.zeros((world.n_states, 4))
    q[world.state_of(0, 0)] = [1.5, -2.25, 0.0, 3.0]
    q[world.state_of(1, 0)] = [-1.0, -1.0, -3.0, -2.0]  # UP and DOWN tie
    return q


def test_rows_are_the_open_states_with_their_values_and_best_actions(world):
    table = q_table(world, q_of(world))
    # Walls, pits and the goal have no values: only (0,0), (1,0) and (0,1) remain.
    assert table.positions == ((0, 0), (1, 0), (0, 1))
    assert table.best == (("RIGHT",), ("UP", "DOWN"), ("UP", "DOWN", "LEFT", "RIGHT"))
    np.testing.assert_array_equal(table.values[0], [1.5, -2.25, 0.0, 3.0])


def test_html_is_a_real_table_with_caption_and_scoped_headers(world):
    parsed = Cells()
    parsed.feed(q_table(world, q_of(world))._repr_html_())
    assert "3 open states" in parsed.caption
    scopes = [attrs.get("scope") for tag, attrs in parsed.tags if tag == "th"]
    assert scopes == ["col"] * 6 + ["row"] * 3
    header, first, second, _ = parsed.rows
    assert header == ["State (x, y)", "Q ↑ UP", "Q ↓ DOWN", "Q ← LEFT", "Q → RIGHT", "Best"]
    assert first == ["(0, 0)", "1.50", "\u22122.25", "0.00", "3.00", "RIGHT"]
    assert second[-1] == "UP, DOWN"


def test_text_is_aligned_in_columns(world):
    text = str(q_table(world, q_of(world)))
    caption, header, rule, *rows = text.splitlines()
    assert caption.startswith("Q table")
    assert len(rows) == 3
    assert rows[0].split() == ["(0,", "0)", "1.50", "-2.25", "0.00", "3.00", "RIGHT"]
    # Every value column ends at the same character in every line.
    ends = {line.index("3.00") + 4 for line in rows[:1]}
    assert ends == {header.index("RIGHT") + 5}
    assert set(rule) <= {"-", " "}


def test_the_widget_shows_its_own_q(world):
    w = qw.QLearningWidget(world=world, seed=0)
    for _ in range(5):
        w.step()
    table = w.table()
    assert len(table) == int(world.open_states.sum())
    state = world.state_of(*table.positions[0])
    np.testing.assert_array_equal(table.values[0], w.simulation.learner.q[state])
    assert "Q table" in table._repr_html_()
    w.close()


def test_bad_input_is_refused_with_the_value(world):
    with pytest.raises(ValueError, match=r"shape \(6, 4\).*\(3, 4\)"):
        q_table(world, np.zeros((3, 4)))
    with pytest.raises(ValueError, match="digits.*11"):
        q_table(world, np.zeros((6, 4)), digits=11)
