"""The worked solutions of the course's exercises: the teacher's, never in the student release.

Each function is the answer to one exercise (:data:`icubwords_lib.course.exercises.EXERCISES` names
it); ``tests/test_exercises.py`` checks that every solution passes its ``course.check_*`` function.
This file lives outside the installed library, in the teacher's folder: the library loads it when it
is there (:mod:`icubwords_lib.course.teacher`), and ``python -m icubwords_lib release`` leaves it out.
The grader also uses each solution as the reference of the exercise's hidden cases
(``hidden_cases.py`` beside this file).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from icubwords_lib.learning.network import N_INPUT, N_SENSORS, N_WORDS, SENSORY_UNITS, WORD_UNITS
from icubwords_lib.sim.recording import Trial


def ex0_1_distance_moved(trial: Trial) -> float:
    """Exercise 0.1: how far (m) the object ends from where it started, on the desk (x and y only)."""
    xy = np.asarray(trial.object_xyz, dtype=float)[:, :2]  # the height z is not a move on the desk
    return float(np.linalg.norm(xy[-1] - xy[0]))  # end against start, not the path between them


def ex0_2_first_contact(trial: Trial) -> float | None:
    """Exercise 0.2: time (s) of the first reading whose touch sensor (column 3) is 1, or None."""
    touching = np.flatnonzero(trial.sensors[:, 3] > 0.5)  # indices of the cycles with touch = 1
    if touching.size == 0:
        return None
    return float(trial.t[touching[0]])


def ex1_1_touch_counter(trial: Trial) -> int:
    """Exercise 1.1: number of cycles with touch = 1."""
    return int((trial.sensors[:, 3] > 0.5).sum())


def ex1_2_disc_mask(radius: float = 15.0, height: int = 96, width: int = 128) -> np.ndarray:
    """Exercise 1.2: a (height, width) boolean mask holding a disc of ``radius`` px at the centre."""
    rows, cols = np.mgrid[0:height, 0:width]
    return (rows - (height - 1) / 2) ** 2 + (cols - (width - 1) / 2) ** 2 <= radius**2


def ex1_3_roundness(mask: np.ndarray) -> float:
    """Exercise 1.3: circularity 4 pi A / P^2 of a boolean mask (A in pixels, P the marching-squares
    contour length in pixels of the mask padded by one empty pixel)."""
    from skimage.measure import find_contours

    mask = np.asarray(mask, dtype=bool)
    area = int(mask.sum())
    padded = np.pad(mask, 1).astype(float)  # so that a shape touching the border gets a closed contour
    perimeter = 0.0
    for contour in find_contours(padded, 0.5):  # each contour: (n, 2) points, in pixels
        perimeter += float(np.linalg.norm(np.diff(contour, axis=0), axis=1).sum())
    return 4.0 * np.pi * area / perimeter**2


def ex1_4_servo_step(pan: float, tilt: float, point_px: tuple[float, float]) -> tuple[float, float]:
    """Exercise 1.4: the neck angles (rad) after one servo step towards ``point_px`` (column, row)."""
    from icubwords_lib.sim import vision

    f = vision.focal_px()  # focal length (px) of the 96-row, 70-degree eye
    centre_col, centre_row = (vision.IMAGE_WIDTH - 1) / 2, (vision.IMAGE_HEIGHT - 1) / 2
    col, row = point_px
    d_pan = np.arctan2(centre_col - col, f)  # left of the centre: positive, turn left
    d_tilt = np.arctan2(centre_row - row, f)  # above the centre (smaller row): positive, look up
    return pan + vision.FIXATION_GAIN * d_pan, tilt + vision.FIXATION_GAIN * d_tilt


def ex2_1_count_weights(n_input: int, n_hidden: int, n_output: int) -> int:
    """Exercise 2.1: weights and biases of the network of Eqs. 1-2 with these sizes."""
    hidden = n_hidden * n_input + n_hidden * n_hidden + n_hidden  # w_hx, w_hh (the recurrence), k_h
    output = n_output * n_hidden + n_output  # w_yh, k_y
    return hidden + output


def ex2_2_network_step(
    params: dict[str, np.ndarray], x: np.ndarray, h_prev: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Exercise 2.2: one step of one controller (Eqs. 1-2): x (8,), h_prev (10,) -> (y (8,), h (10,))."""
    u_h = params["w_hx"] @ x + params["w_hh"] @ h_prev - params["k_h"]  # Eq. 1, hidden units
    h = 1.0 / (1.0 + np.exp(-u_h))  # Eq. 2
    u_y = params["w_yh"] @ h - params["k_y"]  # Eq. 1, output units
    y = 1.0 / (1.0 + np.exp(-u_y))  # Eq. 2
    return y, h


def ex2_3_closed_loop_input(s_star_next: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Exercise 2.3: x(t+1) = 0.1 s*(t+1) + 0.9 y(t), with the word's m*(t+1) = 0 (word only at t = 0)."""
    recorded = np.array(s_star_next, dtype=float)
    recorded[..., WORD_UNITS] = 0.0  # m* = 0 after t = 0: the word is given at the start only
    return 0.1 * recorded + 0.9 * np.asarray(y, dtype=float)


def ex2_4_output_delta(y_star: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Exercise 2.4: the delta of a logistic output unit (Eq. 3 as interpreted)."""
    y_star, y = np.asarray(y_star, dtype=float), np.asarray(y, dtype=float)
    return (y_star - y) * y * (1 - y)


def ex2_5_hidden_gradient(
    du_y: np.ndarray, w_yh: np.ndarray, dh_next: np.ndarray, h_t: np.ndarray
) -> np.ndarray:
    """Exercise 2.5: dL/du_h(t) (S, H) from dL/du_y(t) (S, 8), w_yh (8, H), dL/dh(t) from t+1 (S, H)
    and h(t) (S, H)."""
    dh = du_y @ w_yh + dh_next  # the error reaching h(t): from the outputs, and from step t+1
    return dh * h_t * (1 - h_t)  # back through the logistic: sigma'(u_h) = h (1 - h)


def ex3_1_is_success(final_words: Sequence[float], correct_word: int) -> bool:
    """Exercise 3.1: every word output within 0.1 of the one-hot word of ``correct_word``."""
    desired = np.zeros(N_WORDS)  # one output per word
    desired[correct_word] = 1.0
    return bool(np.all(np.abs(np.asarray(final_words, dtype=float) - desired) <= 0.1))


def ex3_2_lowest_condition(rates: Mapping[str, Sequence[float]]) -> str:
    """Exercise 3.2: the condition with the lowest mean success rate over the controllers."""
    means = {c: float(np.mean(v)) for c, v in rates.items()}  # one mean per condition
    return min(means, key=means.get)


def ex3_3_drive(params: dict[str, np.ndarray], world, word: int, cycles: int = 30) -> np.ndarray:
    """Exercise 3.3: the open-loop control loop; returns the network's outputs, shape (cycles, 8)."""
    from icubwords_lib.learning.network import initial_hidden, step

    h = initial_hidden()  # h(-1) = 0.5
    sensed = world.reset()  # the sensor values at t = 0
    outputs = []
    for k in range(cycles):
        x = np.zeros(N_INPUT)  # 5 sensory units, then 3 word units
        x[SENSORY_UNITS] = sensed.sensors  # shoulder, neck pan, neck tilt, touch, roundness
        if k == 0:
            x[N_SENSORS + word] = 0.1  # the word, given at the start only (as in training: 0.1 m*)
        else:
            x[WORD_UNITS] = outputs[-1][WORD_UNITS]  # then the network hears its own word outputs
        y, h = step(params, x, h)  # Eqs. 1-2
        outputs.append(y)
        if k < cycles - 1:
            sensed = world.step(y[0])  # the shoulder output is the arm's next target
    return np.array(outputs)


def ex4_1_label_shares(labels: Sequence[int]) -> np.ndarray:
    """Exercise 4.1: the share of labels 1, 2 and 3 among ``labels``, shape (3,)."""
    counts = np.bincount(np.asarray(labels, dtype=int) - 1, minlength=N_WORDS)  # labels 1-3 -> 0-2
    return counts / len(labels)


def ex4_2_labels_over_time(run) -> list[int]:
    """Exercise 4.2: the label (1-3, the largest word output) at every cycle."""
    return [int(k) + 1 for k in np.argmax(run.outputs[:, WORD_UNITS], axis=1)]


def ex4_3_count_named_before_contact(runs) -> int:
    """Exercise 4.3: how many runs give the paper's label with the last output before the first touch."""
    from icubwords_lib.experiments.cue_conflict import expected_label

    count = 0
    for run in runs:
        touched = np.flatnonzero(np.asarray(run.touch) > 0)  # the cycles at which the hand touches
        if touched.size == 0:
            before = run.cycle_labels[-1]  # never touched: its last label
        elif touched[0] == 0:
            continue  # touched at the first cycle: no output before contact, so not named before it
        else:
            before = run.cycle_labels[touched[0] - 1]
        count += int(before == expected_label(run.object_name))
    return count


def ex5_1_without_unit(training_set: np.ndarray, unit: str) -> np.ndarray:
    """Exercise 5.1: a copy of the training set with one unit set to 0 everywhere."""
    from icubwords_lib.learning.network import UNIT_NAMES

    out = np.array(training_set, dtype=float)  # a copy: the original stays as it is
    out[:, :, UNIT_NAMES.index(unit)] = 0.0
    return out


def ex5_2_with_words(training_set: np.ndarray, words: Sequence[int]) -> np.ndarray:
    """Exercise 5.2: object i (sequences i and i + 3) gets the one-hot word words[i]."""
    out = np.array(training_set, dtype=float)
    n_objects = out.shape[0] // 2  # sequences 0-2: the objects; 3-5: the same without roundness
    for i in range(out.shape[0]):
        out[i, :, WORD_UNITS] = 0.0
        out[i, :, N_SENSORS + words[i % n_objects]] = 1.0
    return out
