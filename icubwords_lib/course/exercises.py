"""The course's checked exercises in one table: what each asks, where its answer lives, how it is checked.

Every checked exercise of the notebooks is one :class:`Exercise`. A student writes the answer into
a notebook variable (``answer``: ``distance_moved``, ``my_step``, ...) and runs the check cell,
``course.check("0.1", distance_moved, trials)``, which calls the exercise's ``check`` with that variable
and the notebook variables named in ``context``.
The worked solutions are the teacher's (``teacher/solutions.py``, outside the installed library:
:mod:`.teacher`): in the teacher's copy :func:`show_solution` prints one (it sets no variable and runs
nothing); in a student's copy, which holds none, it says the solution is with the teacher. The
grader (:mod:`icubwords_lib.course.grading`, ``python -m icubwords_lib grade NOTEBOOK``) runs a notebook and
applies every check of its chapter to the notebook's own variables.

"Your task" exercises (``task=True``) ask the student to write a real piece of the model (the
network step, a backward-pass term, the closed-loop input, the open-loop control loop, roundness,
the fixation servo, ...); the others ask to read a result.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from dataclasses import dataclass

from IPython import display as ipython_display

from icubwords_lib.base.errors import InputError
from icubwords_lib.course import teacher
from icubwords_lib.course.ch00_question import check_distance_moved, check_first_contact
from icubwords_lib.course.ch01_recording import (
    check_disc_mask,
    check_roundness,
    check_servo_step,
    check_touch_counter,
)
from icubwords_lib.course.ch02_network import (
    check_closed_loop_input,
    check_count_weights,
    check_hidden_gradient,
    check_network_step,
    check_output_delta,
)
from icubwords_lib.course.ch03_open_loop import check_drive, check_lowest_condition, check_success_fn
from icubwords_lib.course.ch04_findings import check_label_shares, check_named_before_contact
from icubwords_lib.course.ch04_meaning import check_label_track
from icubwords_lib.course.ch05_questions import check_relabel, check_zero_unit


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
    #: the name of the worked solution, a function of the teacher's ``solutions.py``
    #: (:mod:`icubwords_lib.course.teacher`; not in the student release)
    solution: str
    #: the line that sets ``answer`` from the solution, e.g. "my_step = ex2_2_network_step"
    use: str
    #: True for a "your task" exercise: the student writes a real piece of the model
    task: bool = False
    #: the hints, in stages (:func:`show_hint`): first an idea, last the formula; a wrong answer's
    #: check says only which case differs and points here
    hints: tuple[str, ...] = ()

    @property
    def chapter(self) -> int:
        """The chapter (notebook number) the exercise belongs to."""
        return int(self.id.split(".")[0])


EXERCISES: tuple[Exercise, ...] = (
    Exercise(
        "0.1",
        "distance_moved(trial): how far the object ends from its start",
        "distance_moved",
        ("trials",),
        check_distance_moved,
        "ex0_1_distance_moved",
        "distance_moved = ex0_1_distance_moved",
        task=True,
        hints=(
            "trial.object_xyz holds where the object is at every reading; compare the last reading "
            "with the first, on the desk only (a lift is not a move on the desk).",
            "xy = trial.object_xyz[:, :2] (x and y, not the height z); return "
            "float(np.linalg.norm(xy[-1] - xy[0])): the distance between the end and the start, "
            "not the length of the path between them.",
        ),
    ),
    Exercise(
        "0.2",
        "first_contact(trial): the time of the first touch",
        "first_contact",
        ("trials",),
        check_first_contact,
        "ex0_2_first_contact",
        "first_contact = ex0_2_first_contact",
        task=True,
        hints=(
            "The touch sensor is column 3 of trial.sensors (1 while the hand touches the object); "
            "the time of each reading is in trial.t.",
            "k = the first index where trial.sensors[:, 3] > 0.5; return float(trial.t[k]), or "
            "None when there is no such k (np.flatnonzero gives the indices).",
        ),
    ),
    Exercise(
        "1.1",
        "touch_counter(trial): cycles with touch = 1",
        "touch_counter",
        ("trials",),
        check_touch_counter,
        "ex1_1_touch_counter",
        "touch_counter = ex1_1_touch_counter",
        task=True,
        hints=(
            "The touch sensor is column 3 of trial.sensors.",
            "Count the readings with trial.sensors[:, 3] > 0.5 and return the count as an int.",
        ),
    ),
    Exercise(
        "1.2",
        "a disc mask and its roundness",
        "mask",
        (),
        check_disc_mask,
        "ex1_2_disc_mask",
        "mask = ex1_2_disc_mask()",
        hints=(
            "A pixel (row, col) belongs to the disc when its distance from the image centre is at "
            "most the radius.",
            "rows, cols = np.mgrid[0:96, 0:128]; mask = (rows - 47.5) ** 2 + (cols - 63.5) ** 2 <= 15 ** 2.",
        ),
    ),
    Exercise(
        "1.3",
        "my_roundness(mask): circularity from a silhouette",
        "my_roundness",
        (),
        check_roundness,
        "ex1_3_roundness",
        "my_roundness = ex1_3_roundness",
        task=True,
        hints=(
            "Two numbers of the silhouette, both in pixels: its area (count the object's pixels) "
            "and the length of its outline; the outline must be closed even where the shape "
            "touches the image border.",
            "A = number of True pixels; P = total length of the contours that "
            "skimage.measure.find_contours gives for the mask padded by one empty pixel "
            "(np.pad(mask, 1)), at level 0.5; roundness = 4 pi A / P^2.",
        ),
    ),
    Exercise(
        "1.4",
        "servo_step(pan, tilt, point_px): one step of the fixation servo",
        "servo_step",
        (),
        check_servo_step,
        "ex1_4_servo_step",
        "servo_step = ex1_4_servo_step",
        task=True,
        hints=(
            "Each neck angle turns by the gain times the angle between the optical axis and the "
            "point; a point left of (above) the centre turns the eye left (up), to a larger pan "
            "(tilt).",
            "The angle of pixel column c from the optical axis is arctan((63.5 - c) / f), with f ="
            " vision.focal_px() (rows likewise with 47.5); return (pan + vision.FIXATION_GAIN * "
            "that angle, tilt + vision.FIXATION_GAIN * the row's angle).",
        ),
    ),
    Exercise(
        "2.1",
        "count_weights(n_input, n_hidden, n_output): the weights and biases of a network",
        "count_weights",
        (),
        check_count_weights,
        "ex2_1_count_weights",
        "count_weights = ex2_1_count_weights",
        task=True,
        hints=(
            "Go through Eqs. 1-2 unit by unit: what feeds one hidden unit (this cycle's inputs and "
            "the hidden units of the cycle before), what feeds one output unit, and one bias k each.",
            "n_hidden * n_input (w_hx) + n_hidden * n_hidden (w_hh) + n_hidden (k_h) + "
            "n_output * n_hidden (w_yh) + n_output (k_y).",
        ),
    ),
    Exercise(
        "2.2",
        "my_step(params, x, h_prev): the network step, Eqs. 1-2",
        "my_step",
        (),
        check_network_step,
        "ex2_2_network_step",
        "my_step = ex2_2_network_step",
        task=True,
        hints=(
            "Eqs. 1-2: the hidden units from the input and the previous hidden state, then the "
            "outputs from the new hidden units; the biases k are subtracted, and sigma is the "
            "logistic.",
            "Return (y, h): u_h = w_hx x + w_hh h_prev - k_h, h = sigma(u_h), u_y = w_yh h - k_y, "
            "y = sigma(u_y), with sigma(u) = 1 / (1 + exp(-u)).",
        ),
    ),
    Exercise(
        "2.3",
        "next_input(s_star_next, y): the closed-loop input",
        "next_input",
        ("training_set",),
        check_closed_loop_input,
        "ex2_3_closed_loop_input",
        "next_input = ex2_3_closed_loop_input",
        task=True,
        hints=(
            "In training the network mostly hears its own prediction and only a little of the "
            "recording; the word is given at t = 0 only.",
            "x(t+1) = 0.1 s*(t+1) + 0.9 y(t) for the five sensors; the word units get 0.9 y(t) "
            "only (m* = 0 after t = 0).",
        ),
    ),
    Exercise(
        "2.4",
        "output_delta(y_star, y): the delta of Eq. 3",
        "output_delta",
        (),
        check_output_delta,
        "ex2_4_output_delta",
        "output_delta = ex2_4_output_delta",
        task=True,
        hints=(
            "Eq. 3 multiplies the output's error by how steep the logistic is where the output sits; "
            "the logistic's slope can be written with its own output y.",
            "delta = (y* - y) y (1 - y), elementwise.",
        ),
    ),
    Exercise(
        "2.5",
        "hidden_gradient(...): a term of the backward pass, by the gradient check",
        "hidden_gradient",
        ("training_set",),
        check_hidden_gradient,
        "ex2_5_hidden_gradient",
        "hidden_gradient = ex2_5_hidden_gradient",
        task=True,
        hints=(
            "The error reaching h(t) comes from two places: the outputs at t (through w_yh) and "
            "the hidden units at t + 1 (dh_next); then it goes back through the logistic of Eq. 2.",
            "(du_y @ w_yh + dh_next) * h_t * (1 - h_t).",
        ),
    ),
    Exercise(
        "3.1",
        "is_success(final_words, correct_word): the paper's success test",
        "is_success",
        (),
        check_success_fn,
        "ex3_1_is_success",
        "is_success = ex3_1_is_success",
        task=True,
        hints=(
            "The paper's test looks at all three word outputs at the last cycle, not only the largest one.",
            "Success when every |final_words[i] - d[i]| <= 0.1, where d is the one-hot word: "
            "d[correct_word] = 1, the others 0.",
        ),
    ),
    Exercise(
        "3.2",
        "lowest_condition(rates): the condition of lowest mean success",
        "lowest_condition",
        ("rates",),
        check_lowest_condition,
        "ex3_2_lowest_condition",
        "lowest_condition = ex3_2_lowest_condition",
        task=True,
        hints=(
            "For each condition, average the success rates of its controllers; the answer is the "
            "name (the key of rates) whose average is smallest.",
            "means = {c: np.mean(v) for c, v in rates.items()}; return min(means, key=means.get).",
        ),
    ),
    Exercise(
        "3.3",
        "drive(params, world, word): the open-loop control loop",
        "drive",
        ("params", "world"),
        check_drive,
        "ex3_3_drive",
        "drive = ex3_3_drive",
        task=True,
        hints=(
            "Each cycle: build the input from the sensor values and the word, step the network "
            "(keeping its hidden state), and send the shoulder output to the arm.",
            "Each cycle k: x = the five sensor values (sensed.sensors), then the word (k = 0: 0.1 on the "
            "given word, 0 elsewhere; later: the network's own word outputs y[5:8] of the cycle "
            "before); (y, h) = network.step(params, x, h) with h carried from cycle to cycle "
            "(network.initial_hidden() at the start); then, except after the last cycle, sensed ="
            " world.step(y[0]). Return the 30 outputs y.",
        ),
    ),
    Exercise(
        "4.1",
        "label_shares(labels): the share of each label",
        "label_shares",
        ("cue_runs",),
        check_label_shares,
        "ex4_1_label_shares",
        "label_shares = ex4_1_label_shares",
        task=True,
        hints=(
            "Count how many of the labels are 1, how many 2 and how many 3, and divide each count "
            "by the number of labels.",
            "counts = np.bincount(np.asarray(labels) - 1, minlength=3); return counts / len(labels).",
        ),
    ),
    Exercise(
        "4.2",
        "labels_over_time(run): the label at every cycle",
        "labels_over_time",
        ("with_roundness",),
        check_label_track,
        "ex4_2_labels_over_time",
        "labels_over_time = ex4_2_labels_over_time",
        task=True,
        hints=(
            "The label at a cycle is the word unit with the largest output, numbered 1 to 3.",
            "np.argmax(run.word_outputs, axis=1) + 1 (run.word_outputs is run.outputs[:, 5:8]), as"
            " a list of ints.",
        ),
    ),
    Exercise(
        "4.3",
        "count_named_before_contact(runs): named before contact",
        "count_named_before_contact",
        ("cue_runs",),
        check_named_before_contact,
        "ex4_3_count_named_before_contact",
        "count_named_before_contact = ex4_3_count_named_before_contact",
        task=True,
        hints=(
            "For each run find the first cycle at which the touch sensor is 1; the label of the "
            "cycle before it is the name given before contact (a run never touched: its last "
            "label; touched at cycle 0: no output came before the touch, so it is not named "
            "before contact).",
            "k = first index with run.touch[k] == 1; skip the run if k == 0; label = "
            "run.cycle_labels[k - 1] (or run.cycle_labels[-1] if never touched); count the runs "
            "with label == expected_label(run.object_name).",
        ),
    ),
    Exercise(
        "5.1",
        "without_unit(training_set, unit): a sensor removed",
        "without_unit",
        ("training_set",),
        check_zero_unit,
        "ex5_1_without_unit",
        "without_unit = ex5_1_without_unit",
        task=True,
        hints=(
            "Work on a copy: only the unit's column changes, in every sequence and cycle.",
            "out = np.array(training_set); out[..., UNIT_NAMES.index(unit)] = 0.0; return out "
            "(from icubwords_lib.learning.network import UNIT_NAMES).",
        ),
    ),
    Exercise(
        "5.2",
        "with_words(training_set, words): other words",
        "with_words",
        ("training_set",),
        check_relabel,
        "ex5_2_with_words",
        "with_words = ex5_2_with_words",
        task=True,
        hints=(
            "Work on a copy: only the word columns 5-7 change; sequence i + 3 is the no-roundness "
            "copy of sequence i.",
            "out = np.array(training_set); for i in range(6): out[i, :, 5:8] = 0 and out[i, :, 5 +"
            " words[i % 3]] = 1.",
        ),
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
    """Check a student's answer to an exercise (e.g. ``course.check("0.1", distance_moved, trials)``).

    Prints ``right: ...`` or ``not yet: ...`` with a hint and returns nothing, so a notebook cell
    shows the verdict only (the exercise's own ``check`` function returns True or False; the
    grader uses that).
    """
    exercise(exercise_id).check(answer, *context)


def hint_text(exercise_id: str, level: int = 1) -> str:
    """Hint ``level`` (1 = the first) of an exercise, with where the next one is.

    The hints come in stages: first an idea, last the formula; after the last comes the worked
    solution (:func:`show_solution`). A level past the last gives the last hint. InputError for an
    unknown exercise or a level that is not a whole number from 1.
    """
    ex = exercise(exercise_id)
    if isinstance(level, bool) or not isinstance(level, int) or level < 1:
        raise InputError(f"hint level {level!r} is not allowed; give 1, 2, ... (1 is the first hint)")
    if not ex.hints:
        return f"Exercise {ex.id} has no hints; {_after_the_hints(ex)}"
    n = len(ex.hints)
    k = min(level, n)
    head = f"Hint {k} of {n} for Exercise {ex.id} ({ex.title}): {ex.hints[k - 1]}"
    if k < n:
        return f'{head}\nStill stuck? The next hint: course.show_hint("{ex.id}", {k + 1})'
    return f"{head}\nStill stuck? {_after_the_hints(ex)}"


def _after_the_hints(ex: Exercise) -> str:
    """What comes after the last hint: the worked solution in the teacher's copy, the teacher otherwise."""
    if teacher.has_teacher_files():
        return f'The worked solution: course.show_solution("{ex.id}")'
    return "Ask your teacher: the worked solutions are with the teacher, not in this copy of the course"


def show_hint(exercise_id: str, level: int = 1) -> None:
    """Print hint ``level`` of an exercise (e.g. ``course.show_hint("2.2")``, then ``("2.2", 2)``).

    A wrong answer's check says which case differs and points here; the formula is the last hint,
    shown only when asked for. Nothing of the notebook is set or changed.
    """
    print(hint_text(exercise_id, level))


def worked_solution(exercise_id: str) -> Callable[..., object]:
    """The worked solution function of an exercise, from the teacher's ``solutions.py``;
    :class:`~.teacher.TeacherFilesMissing` in a student's copy."""
    return teacher.solution(exercise(exercise_id).solution)


def solution_text(exercise_id: str) -> str:
    """The worked solution of an exercise as text (its source and how to use it); in a copy without
    the teacher's files, one line saying that the solution is with the teacher."""
    ex = exercise(exercise_id)
    if not teacher.has_teacher_files():
        return (
            f"The worked solution to Exercise {ex.id} ({ex.title}) is with your teacher: this copy of "
            f'the course holds no solutions. The hints: course.show_hint("{ex.id}"), then '
            f'course.show_hint("{ex.id}", 2).'
        )
    return (
        f"# Worked solution to Exercise {ex.id}: {ex.title}\n"
        f"# (the teacher's solutions.py; this only shows it: none of your variables changed)\n\n"
        f"{inspect.getsource(worked_solution(ex.id))}\n"
        f"# To use it instead of your own answer (in the teacher's copy only):\n"
        f"# from icubwords_lib.course.teacher import solution\n"
        f'# {ex.solution} = solution("{ex.solution}")\n'
        f"# {ex.use}\n"
    )


def show_solution(exercise_id: str) -> None:
    """Show the worked solution of an exercise (e.g. ``course.show_solution("2.3")``), highlighted; in
    a copy without the teacher's files, say that it is with the teacher.

    It only displays text: no variable of the notebook is set or changed.
    """
    text = solution_text(exercise_id)
    if not teacher.has_teacher_files():
        print(text)
        return
    ipython_display.display(ipython_display.Code(text, language="python"))
