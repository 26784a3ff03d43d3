"""Worked solutions to the course exercises (opt-in: the notebooks reveal them on request).

Each function is the answer to one exercise; ``tests/test_course.py`` checks that
every solution passes its ``course.check_*`` function.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .recording import Trial
from .results import Results


def ex0_1_farthest(trials: Sequence[Trial]) -> str:
    """Exercise 0.1: the object that ends farthest from its start (horizontal distance, m)."""
    moved = {t.object_name: float(np.linalg.norm(t.object_xyz[-1, :2] - t.object_xyz[0, :2])) for t in trials}
    return max(moved, key=moved.get)


def ex0_2_first_contact(trial: Trial) -> float:
    """Exercise 0.2: time (s) of the first reading whose touch sensor (column 3) is 1."""
    k = int(np.flatnonzero(trial.sensors[:, 3] > 0.5)[0])
    return float(trial.t[k])


def ex1_1_touch_counter(trial: Trial) -> int:
    """Exercise 1.1: number of readings with touch = 1."""
    return int((trial.sensors[:, 3] > 0.5).sum())


def ex1_2_disc_mask(radius: float = 15.0, height: int = 96, width: int = 128) -> np.ndarray:
    """Exercise 1.2: a (height, width) boolean mask holding a disc of ``radius`` px at the centre."""
    rows, cols = np.mgrid[0:height, 0:width]
    return (rows - (height - 1) / 2) ** 2 + (cols - (width - 1) / 2) ** 2 <= radius**2


def ex2_1_parameter_count() -> int:
    """Exercise 2.1: weights and biases of one controller, from the parameter shapes."""
    from .network import PARAM_SHAPES

    return int(sum(np.prod(shape) for shape in PARAM_SHAPES.values()))


def ex2_2_closed_loop_input(s_star_next: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Exercise 2.2: the closed-loop input x(t+1) = 0.1 s*(t+1) + 0.9 y(t)."""
    return 0.1 * np.asarray(s_star_next) + 0.9 * np.asarray(y)


def ex2_3_output_delta(y_star: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Exercise 2.3: the delta of a logistic output unit (Eq. 3 as interpreted)."""
    y_star, y = np.asarray(y_star, dtype=float), np.asarray(y, dtype=float)
    return (y_star - y) * y * (1 - y)


def ex3_1_is_success(final_words: Sequence[float], correct_word: int) -> bool:
    """Exercise 3.1: every word output within 0.1 of the one-hot word of ``correct_word``."""
    desired = np.zeros(3)
    desired[correct_word] = 1.0
    return bool(np.all(np.abs(np.asarray(final_words, dtype=float) - desired) <= 0.1))


def ex3_2_lowest_condition(results: Results) -> str:
    """Exercise 3.2: the condition with the lowest mean success rate over the controllers."""
    means = {c: float(np.mean(rates)) for c, rates in results.generalization.rates.items()}
    return min(means, key=means.get)


def ex4_1_probe_label(results: Results, probe: str = "fixed-box") -> int:
    """Exercise 4.1: the label the analysis controller gives a probe (from results.json)."""
    return results.meaning.probes[probe].label


def ex4_2_labels_over_time(run) -> list[int]:
    """Exercise 4.2: the label (1-3, the largest word output) at every cycle."""
    return [int(k) + 1 for k in np.argmax(run.outputs[:, 5:8], axis=1)]


def ex5_1_without_unit(training_set: np.ndarray, unit: str) -> np.ndarray:
    """Exercise 5.1: a copy of the training set with one unit set to 0 everywhere."""
    from .network import UNIT_NAMES

    out = np.array(training_set, dtype=float)  # a copy: the original stays as it is
    out[:, :, UNIT_NAMES.index(unit)] = 0.0
    return out


def ex5_2_with_words(training_set: np.ndarray, words: Sequence[int]) -> np.ndarray:
    """Exercise 5.2: object i (sequences i and i + 3) gets the one-hot word words[i]."""
    out = np.array(training_set, dtype=float)
    for i in range(6):
        out[i, :, 5:8] = 0.0
        out[i, :, 5 + words[i % 3]] = 1.0
    return out
