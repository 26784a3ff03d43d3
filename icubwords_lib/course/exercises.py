"""The course's checked exercises in one table: what each asks, where its answer lives, how it is checked.

Every checked exercise of the notebooks is one :class:`Exercise`. A student writes the answer into
a notebook variable (``answer``: ``farthest``, ``my_step``, ...) and runs the check cell,
``course.check("0.1", farthest, trials)``, which calls the exercise's ``check`` with that variable
and the notebook variables named in ``context``.
The worked solution stays hidden until the student asks for it with :func:`show_solution`, which
only prints it: it sets no variable and runs nothing. The grader (:mod:`icubwords_lib.grading`,
``python -m icubwords_lib grade NOTEBOOK``) runs a notebook and applies every check of its chapter
to the notebook's own variables.

"Your task" exercises (``task=True``) ask the student to write a real piece of the model (the
network step, a backward-pass term, the closed-loop input, the open-loop control loop, roundness,
the fixation servo, ...); the others ask to read a result.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from dataclasses import dataclass

from IPython import display as ipython_display

from .. import solutions
from ..errors import InputError
from .ch00_question import check_farthest, check_first_contact
from .ch01_recording import check_disc_mask, check_roundness, check_servo_step, check_touch_counter
from .ch02_network import (
    check_closed_loop_input,
    check_hidden_gradient,
    check_network_step,
    check_output_delta,
    check_parameter_count,
)
from .ch03_open_loop import check_drive, check_lowest_condition, check_success_fn
from .ch04_meaning import check_label_track, check_probe_label
from .ch05_questions import check_relabel, check_zero_unit


@dataclass(frozen=True)
class Exercise:
    """One checked exercise of the course."""

    #: "chapter.number", as printed in the notebook, e.g. "2.3"
    id: str
    #: what the student is asked for, in a few words
    title: str
    #: the notebook variable that holds the student's answer (None means not answered yet)
    answer: str
    #: the notebook variables the check reads besides the answer, in the check's argument order
    context: tuple[str, ...]
    #: check(answer, *context) prints "right: ..." or "not yet: ..." and returns True or False
    check: Callable[..., bool]
    #: the worked solution (a function of :mod:`icubwords_lib.solutions`)
    solution: Callable[..., object]
    #: the line that sets ``answer`` from the solution, e.g. "farthest = solutions.ex0_1_farthest(trials)"
    use: str
    #: True for a "your task" exercise: the student writes a real piece of the model
    task: bool = False

    @property
    def chapter(self) -> int:
        """The chapter (notebook number) the exercise belongs to."""
        return int(self.id.split(".")[0])


EXERCISES: tuple[Exercise, ...] = (
    Exercise(
        "0.1",
        "the object that moves farthest",
        "farthest",
        ("trials",),
        check_farthest,
        solutions.ex0_1_farthest,
        "farthest = solutions.ex0_1_farthest(trials)",
    ),
    Exercise(
        "0.2",
        "first_contact(trial): the time of the first touch",
        "first_contact",
        ("trials",),
        check_first_contact,
        solutions.ex0_2_first_contact,
        "first_contact = solutions.ex0_2_first_contact",
        task=True,
    ),
    Exercise(
        "1.1",
        "touch_counter(trial): readings with touch = 1",
        "touch_counter",
        ("trials",),
        check_touch_counter,
        solutions.ex1_1_touch_counter,
        "touch_counter = solutions.ex1_1_touch_counter",
        task=True,
    ),
    Exercise(
        "1.2",
        "a disc mask and its roundness",
        "mask",
        (),
        check_disc_mask,
        solutions.ex1_2_disc_mask,
        "mask = solutions.ex1_2_disc_mask()",
    ),
    Exercise(
        "1.3",
        "my_roundness(mask): circularity from a silhouette",
        "my_roundness",
        (),
        check_roundness,
        solutions.ex1_3_roundness,
        "my_roundness = solutions.ex1_3_roundness",
        task=True,
    ),
    Exercise(
        "1.4",
        "servo_step(pan, tilt, point_px): one step of the fixation servo",
        "servo_step",
        (),
        check_servo_step,
        solutions.ex1_4_servo_step,
        "servo_step = solutions.ex1_4_servo_step",
        task=True,
    ),
    Exercise(
        "2.1",
        "the number of weights and biases",
        "n_parameters",
        (),
        check_parameter_count,
        solutions.ex2_1_parameter_count,
        "n_parameters = solutions.ex2_1_parameter_count()",
    ),
    Exercise(
        "2.2",
        "my_step(params, x, h_prev): the network step, Eqs. 1-2",
        "my_step",
        (),
        check_network_step,
        solutions.ex2_2_network_step,
        "my_step = solutions.ex2_2_network_step",
        task=True,
    ),
    Exercise(
        "2.3",
        "next_input(s_star_next, y): the closed-loop input",
        "next_input",
        ("training_set",),
        check_closed_loop_input,
        solutions.ex2_3_closed_loop_input,
        "next_input = solutions.ex2_3_closed_loop_input",
        task=True,
    ),
    Exercise(
        "2.4",
        "output_delta(y_star, y): the delta of Eq. 3",
        "output_delta",
        (),
        check_output_delta,
        solutions.ex2_4_output_delta,
        "output_delta = solutions.ex2_4_output_delta",
        task=True,
    ),
    Exercise(
        "2.5",
        "hidden_gradient(...): a term of the backward pass, by the gradient check",
        "hidden_gradient",
        ("training_set",),
        check_hidden_gradient,
        solutions.ex2_5_hidden_gradient,
        "hidden_gradient = solutions.ex2_5_hidden_gradient",
        task=True,
    ),
    Exercise(
        "3.1",
        "is_success(final_words, correct_word): the paper's success test",
        "is_success",
        (),
        check_success_fn,
        solutions.ex3_1_is_success,
        "is_success = solutions.ex3_1_is_success",
        task=True,
    ),
    Exercise(
        "3.2",
        "the condition with the lowest success",
        "lowest",
        ("results",),
        check_lowest_condition,
        solutions.ex3_2_lowest_condition,
        "lowest = solutions.ex3_2_lowest_condition(results)",
    ),
    Exercise(
        "3.3",
        "drive(params, world, word): the open-loop control loop",
        "drive",
        ("params", "world"),
        check_drive,
        solutions.ex3_3_drive,
        "drive = solutions.ex3_3_drive",
        task=True,
    ),
    Exercise(
        "4.1",
        "the label of the fixed box",
        "fixed_box_label",
        ("results",),
        check_probe_label,
        solutions.ex4_1_probe_label,
        'fixed_box_label = solutions.ex4_1_probe_label(results, "fixed-box")',
    ),
    Exercise(
        "4.2",
        "labels_over_time(run): the label at every cycle",
        "labels_over_time",
        ("with_roundness",),
        check_label_track,
        solutions.ex4_2_labels_over_time,
        "labels_over_time = solutions.ex4_2_labels_over_time",
        task=True,
    ),
    Exercise(
        "5.1",
        "without_unit(training_set, unit): a sensor removed",
        "without_unit",
        ("training_set",),
        check_zero_unit,
        solutions.ex5_1_without_unit,
        "without_unit = solutions.ex5_1_without_unit",
        task=True,
    ),
    Exercise(
        "5.2",
        "with_words(training_set, words): other words",
        "with_words",
        ("training_set",),
        check_relabel,
        solutions.ex5_2_with_words,
        "with_words = solutions.ex5_2_with_words",
        task=True,
    ),
)

_BY_ID = {e.id: e for e in EXERCISES}


def exercise(exercise_id: object) -> Exercise:
    """The exercise with this id (e.g. "2.3"); InputError naming the allowed ids otherwise."""
    if not isinstance(exercise_id, str) or exercise_id not in _BY_ID:
        raise InputError(f"exercise {exercise_id!r} does not exist; allowed: {', '.join(_BY_ID)}")
    return _BY_ID[exercise_id]


def chapter_exercises(chapter: int) -> list[Exercise]:
    """The checked exercises of one chapter (0-5), in order."""
    return [e for e in EXERCISES if e.chapter == chapter]


def check(exercise_id: str, answer: object, *context: object) -> None:
    """Check a student's answer to an exercise (e.g. ``course.check("0.1", farthest, trials)``).

    Prints ``right: ...`` or ``not yet: ...`` with a hint and returns nothing, so a notebook cell
    shows the verdict only (the exercise's own ``check`` function returns True or False; the
    grader uses that).
    """
    exercise(exercise_id).check(answer, *context)


def solution_text(exercise_id: str) -> str:
    """The worked solution of an exercise as text: the solution's source and how to use it."""
    ex = exercise(exercise_id)
    return (
        f"# Worked solution to Exercise {ex.id}: {ex.title}\n"
        f"# (icubwords_lib/solutions.py; this only shows it: none of your variables changed)\n\n"
        f"{inspect.getsource(ex.solution)}\n"
        f"# To use it instead of your own answer:\n"
        f"# from icubwords_lib import solutions\n"
        f"# {ex.use}\n"
    )


def show_solution(exercise_id: str) -> None:
    """Show the worked solution of an exercise (e.g. ``course.show_solution("2.3")``), highlighted.

    It only displays text: no variable of the notebook is set or changed.
    """
    ipython_display.display(ipython_display.Code(solution_text(exercise_id), language="python"))
