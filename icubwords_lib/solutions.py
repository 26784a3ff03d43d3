"""Worked solutions to the course exercises (opt-in: the notebooks reveal them on request).

Each function is the answer to one exercise; ``tests/test_course.py`` checks that
every solution passes its ``course.check_*`` function.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .recording import Trial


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


def ex1_2_disc_mask(radius: float = 15.0, height: int = 48, width: int = 64) -> np.ndarray:
    """Exercise 1.2: a (height, width) boolean mask holding a disc of ``radius`` px at the centre."""
    rows, cols = np.mgrid[0:height, 0:width]
    return (rows - (height - 1) / 2) ** 2 + (cols - (width - 1) / 2) ** 2 <= radius**2
