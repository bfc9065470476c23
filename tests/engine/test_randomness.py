"""The random stream: the same numbers whether drawn one by one, saved, copied or pickled."""

import copy
import pickle

import numpy as np
import pytest

from qwidget.engine.agents import Choice, make_record
from qwidget.engine.randomness import UniformStream, check_seed


def _draw(stream: UniformStream, n: int) -> list[float]:
    return [stream.random() for _ in range(n)]


def test_the_stream_is_numpys_sequence_of_doubles():
    expected = np.random.default_rng(7).random(3000).tolist()
    assert _draw(UniformStream(7), 3000) == expected


@pytest.mark.parametrize("used", [0, 1, 1023, 1024, 1025, 2500])
def test_a_saved_state_continues_exactly_across_block_edges(used):
    stream = UniformStream(11)
    _draw(stream, used)
    state = stream.get_state()
    ahead = _draw(stream, 1500)
    again = UniformStream(0)
    again.set_state(state)
    assert _draw(again, 1500) == ahead


@pytest.mark.parametrize("clone", [copy.deepcopy, lambda s: pickle.loads(pickle.dumps(s))])
def test_copies_continue_where_the_original_stood(clone):
    stream = UniformStream(3)
    _draw(stream, 1030)
    twin = clone(stream)
    assert _draw(twin, 100) == _draw(stream, 100)


def test_below_gives_every_integer_and_nothing_else():
    stream = UniformStream(5)
    picks = [stream.below(3) for _ in range(3000)]
    assert set(picks) == {0, 1, 2}
    assert min(picks.count(k) for k in range(3)) > 900


@pytest.mark.parametrize(
    "state", [{}, {"position": 0}, {"position": 5000, "generator": UniformStream(1).get_state()}]
)
def test_a_malformed_state_is_refused_and_the_stream_is_unchanged(state):
    stream = UniformStream(2)
    before = stream.get_state()
    with pytest.raises(ValueError, match="random-stream"):
        stream.set_state(state)
    assert stream.get_state() == before


@pytest.mark.parametrize("seed", [-1, 1.5, "0", True])
def test_seeds_must_be_non_negative_integers(seed):
    with pytest.raises(ValueError, match="seed must be a non-negative integer or None"):
        check_seed(seed)


def test_a_record_built_fast_equals_one_built_by_its_constructor():
    fields = {
        "state": 3,
        "action": 1,
        "explored": False,
        "roll": 0.5,
        "epsilon": 0.3,
        "q_values": (0.0, 1.0, 0.0, 0.0),
        "greedy": (1,),
    }
    fast, slow = make_record(Choice, dict(fields)), Choice(**fields)
    assert fast == slow and repr(fast) == repr(slow) and hash(fast) == hash(slow)
    with pytest.raises(AttributeError):
        fast.action = 2
