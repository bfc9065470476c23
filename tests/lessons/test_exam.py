"""The exam questions of the teacher's guide: the engine's answers, pinned, and the guide asks
every question the answer sheet answers, in the same order."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from qwidget.lessons import exam

GUIDE = Path(__file__).parents[2] / "notebooks" / "TEACHING.md"

PINNED = [93, -0.1, -0.19, -2.4, 42.6127, 0.7453, 0.925, -13, 1 / 36, 0.9025]


def test_the_engine_computes_the_pinned_answers():
    assert [q.compute() for q in exam.QUESTIONS] == pytest.approx(PINNED, abs=1e-4)


def test_the_sheet_numbers_each_question_with_its_lesson_and_answer():
    sheet = exam.answer_sheet().splitlines()
    assert len(sheet) == 2 * len(exam.QUESTIONS)
    assert sheet[0].startswith("1. (lesson 1) Simple with γ = 1")
    assert sheet[1].strip().startswith("answer: 93 ")
    assert "answer: -0.1 " in sheet[3]


def test_the_guide_asks_every_question_in_order_without_the_answers():
    guide = GUIDE.read_text(encoding="utf-8")
    section = guide.split("## Exam questions", 1)[1].split("\n## ", 1)[0]
    asked = re.findall(r"^(\d+)\. \(lesson (\d+)\) (.+)$", section, flags=re.MULTILINE)
    assert [(int(n), int(lesson), text) for n, lesson, text in asked] == [
        (i, q.lesson, q.text) for i, q in enumerate(exam.QUESTIONS, start=1)
    ]
    assert "answer:" not in section
