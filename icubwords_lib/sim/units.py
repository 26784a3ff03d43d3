"""The sensorimotor vector the robot records and the network reads: which unit is which.

One cycle of a recording is a vector of :data:`N_INPUT` values in [0, 1]: the five sensors of the
robot's body and eye (:data:`SENSOR_UNIT_NAMES`), then one unit per word (:data:`WORD_UNIT_NAMES`).
A training set is an array (S sequences, T cycles, :data:`N_INPUT` units); :func:`check_training_set`
checks one. The network (:mod:`icubwords_lib.learning.network`) has as many inputs and outputs.
"""

from __future__ import annotations

import numpy as np

from icubwords_lib.base.checks import MAX_CYCLES, MIN_CYCLES
from icubwords_lib.base.errors import InputError
from icubwords_lib.sim.settings import SENSOR_NAMES

#: Names of the sensory input units, in order: readings of the robot's body and eye, in [0, 1].
SENSOR_UNIT_NAMES: tuple[str, ...] = SENSOR_NAMES  # the world's readings (sim.settings), in order
#: Number of sensory input units (the paper: 5).
N_SENSORS: int = len(SENSOR_UNIT_NAMES)
#: Number of words, one linguistic unit each (the paper: 3, one per training object).
N_WORDS: int = 3
#: Names of the linguistic (word) units, in order: word1, word2, ...
WORD_UNIT_NAMES: tuple[str, ...] = tuple(f"word{i + 1}" for i in range(N_WORDS))
#: Number of input units: the sensory units, then the word units (the paper: 5 + 3 = 8).
N_INPUT: int = N_SENSORS + N_WORDS

#: Names of the input units, in order (the output units predict the same quantities).
UNIT_NAMES: tuple[str, ...] = SENSOR_UNIT_NAMES + WORD_UNIT_NAMES
#: The sensory units (indices 0-4) of an input or output vector.
SENSORY_UNITS: slice = slice(0, N_SENSORS)
#: The word units: every unit after the sensory ones (indices 5-7 in the paper's layout of
#: :data:`N_INPUT` units; a variant with k words, 5 + k units, has k of them).
WORD_UNITS: slice = slice(N_SENSORS, None)
#: The roundness unit (the eye's measure of the object's shape).
ROUNDNESS_UNIT: int = UNIT_NAMES.index("roundness")


def check_training_set(
    s_star: np.ndarray, where: str = "training set", n_words: int | None = N_WORDS
) -> None:
    """Raise :class:`InputError` unless ``s_star`` is a finite array (S >= 1, T, 5 + ``n_words``) in
    [0, 1], with T from :data:`~icubwords_lib.base.checks.MIN_CYCLES` to
    :data:`~icubwords_lib.base.checks.MAX_CYCLES`.

    ``n_words``: the number of word units (default :data:`~icubwords_lib.learning.network.N_WORDS`, so 8
    units); None accepts any number from 1 (a variant with other words than the paper's three)."""
    steps_ok = s_star.ndim == 3 and MIN_CYCLES <= s_star.shape[1] <= MAX_CYCLES
    n_units = f"{N_INPUT}" if n_words == N_WORDS else f"{N_SENSORS} + {n_words or 'words'}"
    units_ok = s_star.ndim == 3 and (
        s_star.shape[2] == N_SENSORS + n_words if n_words is not None else s_star.shape[2] > N_SENSORS
    )
    if not steps_ok or s_star.shape[0] < 1 or not units_ok:
        raise InputError(
            f"{where} has shape {s_star.shape}; expected (sequences >= 1, steps {MIN_CYCLES} to "
            f"{MAX_CYCLES:,}, {n_units}), e.g. (6, 30, 8)"
        )
    if not np.all(np.isfinite(s_star)):
        raise InputError(f"{where} contains NaN or infinite values")
    if s_star.min() < 0 or s_star.max() > 1:
        raise InputError(
            f"{where} has values in [{s_star.min():.3g}, {s_star.max():.3g}]; all must be in [0, 1]"
        )
