"""Each lesson's closing check: the question quotes the student's own numbers, the grader
checks against them, the help speaks in them, and the lesson ends with it."""

import json
import re
from pathlib import Path

import pytest

from qwidget import lessons
from qwidget.cli import main
from qwidget.lessons import answers, quizzes

NOTEBOOKS = Path(__file__).resolve().parents[2] / "notebooks"

# Each check's answer with the lesson's own numbers and with student "s1234", worked by hand
# from the numbers its question prints: a change that moves a number must show up here.
PINNED = {
    # -3 + 0.1 × (-1 + 0.9 × 8 - (-3)); 4 + 0.2 × (-2 + 0.95 × 15 - 4)
    "check-update-rule": (-2.08, 5.65),
    # ε 0.3 over 7 steps: 1 - 0.7^7; the student's ε 0.3 over 6 steps: 1 - 0.7^6
    "check-exploration": (1 - 0.7**7, 1 - 0.7**6),
    # Simple from (0, 1): 4 across + 3 down; Walls from (1, 1): 3 down, 3 right, 4 up
    "check-welcome-route": (7, 10),
    # 8 × (-1) + 3 × (-5) + (-100); 9 × (-2) + 1 × (-5) + 200
    "check-rewards-episode": (-123, 177),
    # -1 + 0.9 × (-5) + 0.9² × 100; -2 + 0.95 × (-5) + 0.95² × 200
    "check-return": (-1 - 0.9 * 5 + 0.81 * 100, -2 - 0.95 * 5 + 0.9025 * 200),
    # Simple (0, 3), 5 moves: -(1 + 0.9 + 0.9² + 0.9³) + 0.9⁴ × 100;
    # Walls (3, 2), 3 moves: -2 × (1 + 0.95) + 0.95² × 200
    "check-bellman-value": (-(1 + 0.9 + 0.81 + 0.729) + 0.6561 * 100, -2 * 1.95 + 0.9025 * 200),
    # above 70 % of 100 with α 0.1: 0.9^11 = 0.314, 0.9^12 = 0.282 < 0.3;
    # above 60 % of 200 with α 0.2: 0.8^4 = 0.410, 0.8^5 = 0.328 < 0.4
    "check-ripple-repeats": (12, 5),
    # a bump: s' = s, so the max is the same row's, 10 and 11: -3 + 0.1 × (-5 + 0.9 × 10 - (-3));
    # -8 + 0.2 × (-5 + 0.95 × 11 - (-8))
    "check-bump-update": (-2.3, -5.31),
    # 0.8 × 0.98^38 = 0.371, above the floor 0.3; 0.8 × 0.97^11 = 0.572, above the floor 0.3
    "check-decay-schedule": (0.8 * 0.98**38, 0.8 * 0.97**11),
    # Sarsa bootstraps from a' (DOWN 10, LEFT -5), not the max: 7 + 0.1 × (-1 + 0.9 × 10 - 7);
    # -6 + 0.2 × (-2 + 0.95 × (-5) - (-6))
    "check-sarsa-update": (7.1, -6.15),
    # V(C) 0.25, the walk leaves on the right (G = 1): 0.25 + 0.1 × (1 - 0.25);
    # V(C) 0.25, C → D → E → D → E → the right end (G = 1): 0.25 + 0.2 × (1 - 0.25)
    "check-walk-mc": (0.325, 0.4),
    # 3 moves at -1, bootstrap 13: -1 + 0.9 × (-1) + 0.9^2 × (-1) + 0.9^3 × 13;
    # 3 moves at -2, bootstrap 13: -2 + 0.95 × (-2) + 0.95^2 × (-2) + 0.95^3 × 13
    "check-n-step-return": (-2.71 + 0.729 * 13, -5.705 + 0.857375 * 13),
    # S..G (3 moves), -1 a move, goal 100: -1 + 0.9 × (-1 + 0.9 × 100);
    # S.....G (6 moves), -2 a move, goal 200: -2 × (1 + 0.95 + ... + 0.95^4) + 0.95^5 × 200
    "check-corridor-value": (79.1, -2 * sum(0.95**k for k in range(5)) + 0.95**5 * 200),
    # cut off, so the target bootstraps: 20 + 0.1 × (-1 + 0.9 × 19 - 20);
    # 16 + 0.2 × (-2 + 0.95 × 20 - 16)
    "check-truncated-update": (19.61, 16.2),
    # the mean of the targets -1 + 0.9 × 3, -1 + 0.9 × 4, -1 + 0.9 × 0;
    # of -2 + 0.95 × 30, -2 + 0.95 × 17, -2 + 0.95 × 18
    "check-one-over-n": ((1.7 + 2.6 - 1.0) / 3, (26.5 + 14.15 + 15.1) / 3),
}

# The lessons that end with a check of their own; 10 ends with its graders and 14 with the
# design questions, both graded too.
WITHOUT_CLOSING_CHECK = {"10", "14"}

IDS = [f"student{n}" for n in range(60)]


@pytest.fixture(autouse=True)
def fresh_session():
    answers._forget()
    yield
    answers._forget()


def lesson_numbers():
    return sorted(path.name[:2] for path in NOTEBOOKS.glob("[0-9][0-9]_*.ipynb"))


def test_every_check_is_pinned():
    assert set(PINNED) == set(quizzes.CLOSING_CHECKS.values())


@pytest.mark.parametrize("name", sorted(PINNED))
def test_the_pinned_answers(name):
    own, student = PINNED[name]
    assert answers._solution(name) == pytest.approx(own, abs=1e-9)
    assert answers._solution(name, lessons.variant("s1234")) == pytest.approx(student, abs=1e-9)


@pytest.mark.parametrize("name", sorted(PINNED))
def test_students_get_their_own_numbers(name):
    """Copying a neighbour's answer fails for most pairs of students."""
    own = answers._solution(name)
    others = [answers._solution(name, lessons.variant(i)) for i in IDS]
    assert sum(abs(other - own) > 1e-6 for other in others) >= 0.75 * len(IDS)


@pytest.mark.parametrize("name", sorted(PINNED))
def test_each_student_is_graded_against_their_own_numbers(name, capsys):
    me, neighbour = lessons.variant("s1234"), lessons.variant("s9999")
    mine = answers._solution(name, me)
    assert mine != pytest.approx(answers._solution(name, neighbour))
    lessons.check(name, mine, variant=me)
    assert capsys.readouterr().out.startswith("✅ Right!")
    lessons.check(name, mine, variant=neighbour)
    assert capsys.readouterr().out.startswith("❌ Not yet")


@pytest.mark.parametrize("name", sorted(PINNED))
def test_question_and_help_quote_the_students_numbers(name, capsys):
    for student in IDS[:20]:
        me = lessons.variant(student)
        answers._forget()
        lessons.ask(name, me)
        question = capsys.readouterr().out
        assert f"student {student!r}" in question
        rewards = me.rewards
        assert (
            f"{me.gamma:g}" in question
            or f"{me.alpha:g}" in question
            or (f"{me.epsilon:g}" in question)
            or f"map is {me.preset}" in question
            or all(f"{r:g}" in question for r in (rewards.step, rewards.wall, rewards.goal))
        )
        for _ in range(2):  # the hint, then the worked reasoning
            lessons.check(name, 1e6, variant=me)
        helped = capsys.readouterr().out
        assert "{" not in helped and "}" not in helped
        shown = re.escape(f"{answers._solution(name, me):.4g}")
        asked = question.split("\n", 1)[1]  # not the "With student 'student6':" line
        given_away = re.search(rf"(?<![\d.]){shown}(?![\d])", asked + helped)
        assert given_away is None, "the answer must not be given away"


def test_ask_and_variant_refuse_what_they_cannot_do(capsys):
    with pytest.raises(ValueError, match="no question to ask"):
        lessons.ask("q-table-size")
    with pytest.raises(ValueError, match="same numbers for every student"):
        lessons.check("q-table-size", 192, variant=lessons.variant("s1"))
    with pytest.raises(ValueError, match="lessons.variant"):
        lessons.check("check-update-rule", 1.0, variant="s1")
    assert capsys.readouterr().out == ""


def test_the_teacher_prints_a_students_answers(capsys):
    assert main(["answers", "--student", "s1234"]) == 0
    out = capsys.readouterr().out
    assert "student 's1234'" in out
    for name in quizzes.CLOSING_CHECKS.values():
        assert name in out
    assert f"{answers._solution('check-update-rule', lessons.variant('s1234')):.4g}" in out


def code_cells(path):
    cells = json.loads(path.read_text(encoding="utf-8"))["cells"]
    return [cell for cell in cells if cell["cell_type"] == "code"]


@pytest.mark.parametrize("lesson", lesson_numbers())
def test_the_lesson_ends_with_its_check(lesson):
    if lesson in WITHOUT_CLOSING_CHECK:
        assert lesson not in quizzes.CLOSING_CHECKS
        return
    assert lesson in quizzes.CLOSING_CHECKS, f"lesson {lesson} has no closing check"
    name = quizzes.CLOSING_CHECKS[lesson]
    (path,) = NOTEBOOKS.glob(f"{lesson}_*.ipynb")
    last = "".join("".join(cell["source"]) for cell in code_cells(path)[-3:])
    assert f'lessons.ask("{name}", me)' in last
    assert f'lessons.check("{name}", answer, variant=me)' in last
    outputs = "".join(
        "".join(out.get("text", "")) for cell in code_cells(path)[-3:] for out in cell["outputs"]
    )
    assert "the lesson's own numbers" in outputs
    assert "✏️" in outputs  # the stored notebook asks; it never answers


def test_the_walks_estimates_keep_the_true_values_order():
    """B is estimated below C and D above it, as their true values 2/6 < 3/6 < 4/6."""
    numbers = answers.EXERCISES["check-walk-mc"].numbers
    for student in IDS:
        drawn = numbers(lessons.variant(student))
        assert (drawn["v_next"] > drawn["v_c"]) == (drawn["first"] == "D"), student
