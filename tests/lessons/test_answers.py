"""The exercises: right answers pass, wrong ones get a nudge then the worked reasoning, never the
answer; confirming cells stay locked until the check succeeded; teachers can add their own."""

import re

import pytest

from qwidget import lessons
from qwidget.lessons import answers

# Every package exercise's answer, written out: the engine computes them, and a change in the
# engine (or in an exercise) that moves a number must show up here.
PINNED = {
    "welcome-shortest-path": 8,
    "rewards-shortest-episode": 93,
    "rewards-bump-episode": 88,
    "q-table-size": 192,
    "q-lookahead-value": 8.6,
    "q-lookahead-action": ("down", "1", "↓", "action.down"),
    "update-second-step": -0.19,
    "update-with-lookahead": 0.71,
    "bellman-bump": 85,
    "ripple-three-back": 79.1,
    "greedy-share": 0.775,
    "epsilon-floor": 0.04,
    "slip-into-pit": 0.1,
    "reward-before-or-after": ("after",),
    "shortsighted-value": -0.1,
    "td-error": -2.4,
    "edge-path-length": 13,
    "walk-td-target-variance": 1 / 36,
    "n-step-return": 0.9025,
    "q-pi-left": 85,
    "truncated-target": 17,
}

# The lessons' closing checks, with each student's numbers, are pinned in test_closing_checks.py.
BUILTIN = sorted(name for name, ex in lessons.EXERCISES.items() if ex.builtin and not ex.varies)


@pytest.fixture(autouse=True)
def fresh_session():
    """Each test starts as a new kernel would: no progress, no teacher exercises."""
    answers._forget()
    yield
    answers._forget()
    for name in [n for n, ex in lessons.EXERCISES.items() if not ex.builtin]:
        del answers._REGISTRY[name]


def first_accepted(name):
    expected = answers._solution(name)
    return expected[0] if isinstance(expected, tuple) else expected


def test_every_package_exercise_is_pinned():
    assert set(BUILTIN) == set(PINNED)


@pytest.mark.parametrize("name", sorted(PINNED))
def test_the_engine_computes_the_pinned_answer(name):
    expected = answers._solution(name)
    if isinstance(PINNED[name], tuple):
        assert expected == PINNED[name]
    else:
        assert expected == pytest.approx(PINNED[name], abs=1e-9)


@pytest.mark.parametrize("name", BUILTIN)
def test_every_solution_is_accepted(name, capsys):
    answer = first_accepted(name)
    assert lessons.is_right(name, answer)
    lessons.check(name, answer)
    assert capsys.readouterr().out.startswith("✅ Right!")


@pytest.mark.parametrize("name", BUILTIN)
def test_help_comes_in_two_levels_and_never_gives_the_explanation(name, capsys):
    exercise = lessons.EXERCISES[name]
    assert exercise.hint and exercise.worked and exercise.hint != exercise.worked
    lessons.check(name, "surely not this")
    first = capsys.readouterr().out
    assert first.startswith("❌ Not yet") and f"Hint: {exercise.hint}" in first
    assert exercise.worked not in first
    for _ in range(2):  # the second and every later wrong answer get the worked reasoning
        lessons.check(name, "still not this")
        later = capsys.readouterr().out
        assert later.startswith("❌ Not yet") and f"Worked reasoning: {exercise.worked}" in later
        assert exercise.hint not in later
    for text in (first, later):
        assert exercise.explanation not in text


def test_wrong_answers_are_counted_per_exercise(capsys):
    lessons.check("td-error", 1)
    lessons.check("td-error", 2)
    capsys.readouterr()
    lessons.check("greedy-share", 1)  # another exercise starts again with the nudge
    assert "Hint:" in capsys.readouterr().out


@pytest.mark.parametrize("name", BUILTIN)
def test_neither_level_of_help_states_the_number(name):
    # The nudge points, the worked reasoning sets the sum up; the student does the last step.
    expected = answers._solution(name)
    if isinstance(expected, tuple):
        pytest.skip("a word answer: its help may name the idea")
    digits = re.escape(f"{round(abs(expected), 3):g}")
    sign = "[-−]" if expected < 0 else "(?<![-−])"
    number = re.compile(rf"(?<![\d.]){sign}{digits}(?![\d])")
    exercise = lessons.EXERCISES[name]
    assert not number.search(exercise.hint)
    assert not number.search(exercise.worked)


def test_numbers_are_compared_within_the_tolerance():
    assert lessons.is_right("update-second-step", -0.19)
    assert lessons.is_right("update-second-step", "-0.19")  # typed as text
    assert lessons.is_right("update-second-step", -0.192)  # within 0.005
    assert not lessons.is_right("update-second-step", -0.1)
    assert not lessons.is_right("update-second-step", float("nan"))
    lessons.exercise("one", 1, hint="h", worked="w")
    assert lessons.is_right("one", 1.0) and not lessons.is_right("one", True)


def test_words_ignore_case_and_spaces():
    assert lessons.is_right("q-lookahead-action", "  DOWN ")
    assert not lessons.is_right("q-lookahead-action", "right")


def test_the_unanswered_placeholder_asks_for_an_answer_and_counts_nothing(capsys):
    lessons.check("td-error", ...)
    lessons.check("td-error", ...)
    assert capsys.readouterr().out.count("Replace ... with your answer") == 2
    assert not lessons.is_right("td-error", ...)
    lessons.check("td-error", 0)
    assert "Hint:" in capsys.readouterr().out  # still the first wrong answer


def test_check_returns_nothing_so_a_cell_shows_only_the_verdict():
    assert lessons.check("td-error", -2.4) is None


def test_the_seeds_first_update_is_an_answer_the_engine_computes():
    # -0.1 after one update from zeros, -0.19 after the second identical one.
    assert answers._solution("update-second-step") == pytest.approx(-0.19)


def test_an_unknown_exercise_lists_the_known_ones():
    with pytest.raises(ValueError, match="unknown exercise 'nope'.*td-error"):
        lessons.check("nope", 1)
    with pytest.raises(ValueError, match="unknown exercise 'nope'"):
        lessons.confirm("nope")


def test_a_package_exercise_cannot_be_defined_twice():
    with pytest.raises(ValueError, match="defined twice"):
        answers._add("td-error", 1, "hint", "worked", "")


# -- confirming cells -------------------------------------------------------------------------


def test_confirm_stays_locked_until_the_check_succeeds(capsys):
    assert lessons.confirm("td-error") is False
    assert capsys.readouterr().out.strip() == answers.LOCKED
    lessons.check("td-error", ...)
    lessons.check("td-error", 3)
    lessons.check("td-error", 4)
    capsys.readouterr()
    assert lessons.confirm("td-error") is False  # wrong answers and the placeholder unlock nothing
    lessons.check("td-error", -2.4)
    capsys.readouterr()
    assert lessons.confirm("td-error") is True
    assert capsys.readouterr().out == ""  # the cell's own code shows the working
    assert lessons.confirm("greedy-share") is False  # per exercise


def test_the_locked_message_names_no_number():
    assert "Check your answer above first" in answers.LOCKED
    assert not any(character.isdigit() for character in answers.LOCKED)


# -- the public API ---------------------------------------------------------------------------


def test_solution_is_not_public():
    assert not hasattr(lessons, "solution") and "solution" not in lessons.__all__
    assert not hasattr(answers, "solution") and "solution" not in answers.__all__
    assert {"exercise", "check", "confirm", "is_right"} <= set(lessons.__all__)


def test_the_registry_is_read_only():
    with pytest.raises(TypeError):
        lessons.EXERCISES["td-error"] = None


def test_a_record_does_not_show_its_answer():
    record = lessons.exercise("secret", 42.5, hint="look", worked="work it out")
    assert "42.5" not in repr(record)
    assert "42.5" not in repr(lessons.EXERCISES["secret"])


# -- teachers' exercises ----------------------------------------------------------------------


def test_a_teacher_registers_a_value_and_checks_it(capsys):
    record = lessons.exercise(
        "my-sum", 7, hint="Add them.", worked="3 + 4.", tolerance=0.5, explanation="Seven."
    )
    assert isinstance(record, lessons.Exercise) and not record.builtin
    lessons.check("my-sum", 7.4)
    assert capsys.readouterr().out == "✅ Right! Seven.\n"
    lessons.check("my-sum", 8)
    assert "Hint: Add them." in capsys.readouterr().out
    assert lessons.confirm("my-sum")


def test_a_teachers_expected_answer_can_be_computed_by_the_engine_when_checked():
    import qwidget as qw

    calls = []

    def start_value():
        calls.append(1)
        return qw.value_iteration(qw.presets.load("Walls"), gamma=0.9)[0].max()

    lessons.exercise("walls-start", start_value, hint="h", worked="w", tolerance=0.01)
    assert calls == []  # nothing is computed until an answer is checked
    assert lessons.is_right("walls-start", 24.52)
    assert not lessons.is_right("walls-start", 25)


def test_words_and_spellings_for_a_teacher(capsys):
    lessons.exercise("colour", ("green", "vert"), hint="h", worked="w")
    assert lessons.is_right("colour", " Vert ")
    lessons.exercise("word", "after", hint="h", worked="w")
    assert lessons.is_right("word", "AFTER")


def test_registering_again_replaces_the_exercise_and_forgets_progress(capsys):
    lessons.exercise("mine", 1, hint="first", worked="w")
    lessons.check("mine", 1)
    lessons.check("mine", 5)
    capsys.readouterr()
    assert lessons.confirm("mine")
    lessons.exercise("mine", 2, hint="second", worked="w")  # the teacher re-ran the cell
    assert lessons.is_right("mine", 2) and not lessons.is_right("mine", 1)
    assert not lessons.confirm("mine")
    capsys.readouterr()
    lessons.check("mine", 9)
    assert "Hint: second" in capsys.readouterr().out


@pytest.mark.parametrize("name", ["td-error", " td-error "])
def test_the_package_exercises_cannot_be_replaced(name):
    with pytest.raises(ValueError, match="one of qwidget's own exercises and cannot be replaced"):
        lessons.exercise(name, 0, hint="h", worked="w")
    assert answers._solution("td-error") == pytest.approx(-2.4)


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        ({"name": ""}, "name must be a non-empty string"),
        ({"name": 3}, "name must be a non-empty string"),
        ({"expected": True}, "must be a finite number, a non-empty string"),
        ({"expected": float("inf")}, "must be a finite number"),
        ({"expected": ()}, "must be a finite number"),
        ({"expected": ("a", 1)}, "or a tuple of non-empty strings"),
        ({"expected": None}, "got None"),
        ({"hint": ""}, "hint must be a non-empty string"),
        ({"worked": None}, "worked must be a non-empty string"),
        ({"explanation": 3}, "explanation must be a string"),
        ({"tolerance": -1}, "tolerance must be finite and at least 0"),
        ({"tolerance": "0.1"}, "tolerance must be a number"),
    ],
)
def test_a_malformed_exercise_is_refused_with_what_is_allowed(arguments, message):
    options = {"name": "bad", "expected": 1, "hint": "h", "worked": "w"} | arguments
    name, expected = options.pop("name"), options.pop("expected")
    with pytest.raises(ValueError, match=message):
        lessons.exercise(name, expected, **options)
    assert "bad" not in lessons.EXERCISES


def test_a_callable_with_an_answer_of_the_wrong_kind_is_reported_when_checked():
    lessons.exercise("broken", lambda: None, hint="h", worked="w")
    with pytest.raises(ValueError, match="expected answer of exercise 'broken'"):
        lessons.check("broken", 1)
