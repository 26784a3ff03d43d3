"""The rubric: how many points each checked exercise of the course is worth, in one place.

An exercise earns its points when the grader finds it right (its public check and, with the
teacher's files, its hidden cases pass), and none otherwise: the checks are right or not, so there
is no partial credit. "Your task" exercises, which ask for a piece of the model, are worth more than
the questions that read a result, and the backward pass (2.5) and the control loop (3.3) most. Open
exercises are for discussion and earn no points here. ``docs/teaching.md`` prints this table; a test
keeps the two the same.
"""

from __future__ import annotations

from collections.abc import Iterable

from icubwords_lib.base.errors import InputError
from icubwords_lib.course.exercises import EXERCISES, chapter_exercises

#: Points per exercise id.
POINTS: dict[str, int] = {
    "0.1": 2,
    "0.2": 2,
    "1.1": 1,
    "1.2": 1,
    "1.3": 3,
    "1.4": 3,
    "2.1": 2,
    "2.2": 3,
    "2.3": 2,
    "2.4": 2,
    "2.5": 4,
    "3.1": 2,
    "3.2": 2,
    "3.3": 4,
    "4.1": 2,
    "4.2": 2,
    "4.3": 3,
    "5.1": 2,
    "5.2": 2,
}

if set(POINTS) != {e.id for e in EXERCISES}:  # a new exercise needs its points here
    raise RuntimeError("the rubric's POINTS do not name every exercise of course.exercises.EXERCISES")


def points(exercise_id: str) -> int:
    """The points of one exercise (e.g. ``points("2.5")`` is 4); InputError for an unknown id."""
    if exercise_id not in POINTS:
        raise InputError(f"exercise {exercise_id!r} does not exist; allowed: {', '.join(POINTS)}")
    return POINTS[exercise_id]


def chapter_points(chapters: Iterable[int]) -> int:
    """The points of every exercise of these chapters together."""
    return sum(POINTS[e.id] for chapter in set(chapters) for e in chapter_exercises(chapter))
