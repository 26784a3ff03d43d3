"""Shared checks of single values: each raises :class:`~icubwords_lib.base.errors.InputError` with one line.

The message names the value, says what is allowed and, for an upper bound, why the
bound is there (``why``). Every settings dataclass, loader and command-line type of
the library uses these (the command line through
:func:`icubwords_lib.cli.args.checked_int`), so that a bound and its message live in
one place each: here for the counts several modules share (cycles, trials, workers, seeds,
epochs, replications, the grader's timeout), next to their default for the others
(:data:`icubwords_lib.learning.network.MAX_HIDDEN`).
"""

from __future__ import annotations

import math
import numbers
import os
from collections.abc import Iterable

from icubwords_lib.base.errors import InputError

#: Largest seed: 2**32 - 1, the range of a 32-bit seed (NumPy takes larger ones, no one needs them).
MAX_SEED = 2**32 - 1


def check_int(value: object, name: str, lo: int, hi: int | None = None, why: str = "") -> int:
    """Return ``value`` as an int if it is a whole number in [lo, hi] (hi None: no upper bound).

    Booleans, floats and strings are refused; NumPy integers are accepted. ``why`` is
    appended to the message of a value above ``hi`` (the reason for the bound).
    """
    allowed = f"a whole number from {lo:,} to {hi:,}" if hi is not None else f"a whole number >= {lo:,}"
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise InputError(f"{name} {value!r} is not allowed; give {allowed}")
    v = int(value)
    if v < lo or (hi is not None and v > hi):
        reason = f" ({why})" if why and hi is not None and v > hi else ""
        raise InputError(f"{name} {v:,} is not allowed; give {allowed}{reason}")
    return v


def check_float(
    value: object,
    name: str,
    lo: float | None = None,
    hi: float | None = None,
    *,
    lo_open: bool = False,
    hi_open: bool = False,
    unit: str = "",
    why: str = "",
) -> float:
    """Return ``value`` as a float if it is a finite real number in the given interval.

    ``lo``/``hi`` None: unbounded on that side; ``lo_open``/``hi_open``: the bound itself
    is excluded. ``unit`` is printed after the bounds ("m", "s"); ``why`` says why.
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InputError(
            f"{name} {value!r} is not a number; give {_interval(lo, hi, lo_open, hi_open, unit)}"
        )
    v = float(value)
    bad = (
        not math.isfinite(v)
        or (lo is not None and (v < lo or (lo_open and v == lo)))
        or (hi is not None and (v > hi or (hi_open and v == hi)))
    )
    if bad:
        reason = f" ({why})" if why else ""
        raise InputError(
            f"{name} {v!r} is not allowed; give {_interval(lo, hi, lo_open, hi_open, unit)}{reason}"
        )
    return v


def _interval(lo: float | None, hi: float | None, lo_open: bool, hi_open: bool, unit: str) -> str:
    u = f" {unit}" if unit else ""
    if lo is None and hi is None:
        return "a finite number" + (f" ({unit})" if unit else "")
    if hi is None:
        return f"a finite number {'>' if lo_open else '>='} {lo:g}{u}"
    if lo is None:
        return f"a finite number {'<' if hi_open else '<='} {hi:g}{u}"
    return f"a number in {'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}{u}"


def check_choice(value: object, name: str, choices: Iterable[str]) -> str:
    """Return ``value`` if it is one of ``choices``, else raise InputError listing them."""
    choices = tuple(choices)
    if not isinstance(value, str) or value not in choices:
        raise InputError(f"{name} {value!r} is not allowed; allowed: {', '.join(choices)}")
    return value


def check_seed(value: object, name: str = "seed") -> int:
    """Return ``value`` if it is a whole number in [0, :data:`MAX_SEED`]."""
    return check_int(value, name, 0, MAX_SEED, "the range of a 32-bit seed")


def check_type(value: object, name: str, kind: type, what: str) -> None:
    """Raise InputError unless ``value`` is an instance of ``kind`` (``what``: how to describe it)."""
    if not isinstance(value, kind):
        raise InputError(f"{name} must be {what}, not {type(value).__name__} {value!r}")


#: Fewest cycles in a sequence: the network predicts each reading from the one before, so it needs two.
MIN_CYCLES = 2
#: Most cycles in a sequence: 1,000 cycles (8 minutes of simulated time at 0.5 s) are 33 times the
#: paper's 30, and the scripted reach is over after 12; more only costs time and memory.
MAX_CYCLES = 1000
_CYCLES_WHY = "33 times the paper's 30 cycles; the reach is over after 12"

#: Most trials per condition and controller (or per probe): 100 times the paper's 100. The full
#: battery of 4 x 10 x 100 trials takes about 4 minutes on two cores, so this bound is about 7 hours.
MAX_TRIALS = 10_000
#: Most worker processes: each is a copy of the Python process with its own pybullet.
MAX_WORKERS = 64


def check_cycles(cycles: object, name: str = "cycle count") -> int:
    """Return ``cycles`` if it is a whole number in [:data:`MIN_CYCLES`, :data:`MAX_CYCLES`]."""
    return check_int(cycles, name, MIN_CYCLES, MAX_CYCLES, _CYCLES_WHY)


def check_trials(trials: object, name: str = "trial count") -> int:
    """Return ``trials`` if it is a whole number in [1, :data:`MAX_TRIALS`]."""
    return check_int(trials, name, 1, MAX_TRIALS, "100 times the paper's 100; that battery takes hours")


def check_workers(workers: object) -> int:
    """Return a valid worker count: None gives the number of CPUs (at most :data:`MAX_WORKERS`)."""
    if workers is None:
        return max(1, min(MAX_WORKERS, os.cpu_count() or 1))
    return check_int(
        workers, "worker count", 1, MAX_WORKERS, "each worker is a process with its own pybullet"
    )


#: Most epochs a run may be capped at: 10 times the default cap; the full run's slowest
#: replication stops after 94,199. The error curves grow with it.
MAX_EPOCHS = 1_000_000
_EPOCHS_WHY = "10 times the default cap of 100,000"
#: Most replications trained together: 10 times the paper's 10 (memory grows with their number).
MAX_REPLICATIONS = 100


def check_max_epochs(n: object) -> int:
    """Return ``n`` if it is a whole number in [0, :data:`MAX_EPOCHS`], else raise InputError."""
    return check_int(n, "max epochs", 0, MAX_EPOCHS, _EPOCHS_WHY)


def check_replications(n: object) -> int:
    """Return ``n`` if it is a whole number in [1, :data:`MAX_REPLICATIONS`], else raise InputError."""
    return check_int(n, "number of replications", 1, MAX_REPLICATIONS, "10 times the paper's 10")


#: Largest sd of the training noise on the sensory inputs: 1. The inputs are in [0, 1], so noise of sd 1
#: already hides their whole range; the readings of the sweep use 0.1 (docs/sweep.md).
MAX_INPUT_NOISE = 1.0


def check_input_noise(sd: object, what: str = "input noise sd") -> float:
    """Return ``sd`` if it is a number in [0, :data:`MAX_INPUT_NOISE`], else raise InputError naming
    ``what``."""
    return check_float(sd, what, 0.0, MAX_INPUT_NOISE, why="the inputs are in [0, 1]; sd 1 hides their range")


#: Seconds a notebook cell may run when a notebook is graded, by default (ten minutes)...
DEFAULT_TIMEOUT = 600
#: ...and at most (one day; the notebook runner counts whole seconds).
MAX_TIMEOUT = 86_400


def check_timeout(seconds: object) -> int:
    """Return ``seconds`` if it is a whole number from 1 to :data:`MAX_TIMEOUT`, else InputError."""
    return check_int(seconds, "timeout", 1, MAX_TIMEOUT, "one day per cell")
