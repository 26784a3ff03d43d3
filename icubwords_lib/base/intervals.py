"""95 % intervals over controllers: the unit that varies.

Every score of the project counts open-loop runs, but the runs of one controller are not
independent draws: a controller's probe runs give the same label 90-100 % of the time. What
varies from one training to the next is the controller, so every interval here resamples
*controllers* (with replacement, a percentile bootstrap; Efron & Tibshirani 1993, ch. 13),
never runs.

A score is computed from per-controller sums (for instance, per controller: runs that
succeeded, runs made), so a resample of controllers is a sum of rows:
:func:`over_controllers` takes the (C, K) table of per-controller quantities and a function
of their column sums. Resampling uses ``scipy.stats.bootstrap`` with a fixed generator
(:data:`SEED`), so the same table always gives the same interval.

Two scores whose intervals overlap are not different (:meth:`Interval.overlaps`): that is how
runs are compared (:mod:`icubwords_lib.findings.compare`) and how sweep cells are tied
(:mod:`icubwords_lib.findings.sweep`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import stats

from icubwords_lib.base.errors import InputError

#: Confidence level of every interval.
LEVEL = 0.95
#: Bootstrap resamples of the controllers.
RESAMPLES = 4000
#: Seed of the resampling generator (fixed: an interval is a function of its data).
SEED = 0


@dataclass(frozen=True)
class Interval:
    """A score and its 95 % interval over controllers (all in the score's own units)."""

    value: float  #: the score over all controllers
    low: float  #: lower end of the 95 % interval
    high: float  #: upper end
    controllers: int  #: how many controllers it rests on

    def overlaps(self, other: Interval) -> bool:
        """True when the two intervals share a point: the scores are not different."""
        return self.low <= other.high and other.low <= self.high

    def contains(self, x: float) -> bool:
        """True when ``x`` lies in the interval (ends included)."""
        return self.low <= x <= self.high

    @property
    def width(self) -> float:
        """high - low."""
        return self.high - self.low

    def text(self, digits: int = 2, percent: bool = False) -> str:
        """E.g. ``0.93 [0.88, 0.97]`` or, with ``percent``, ``93 % [88, 97]``."""
        if percent:
            f = 100.0
            return f"{f * self.value:.{digits}f} % [{f * self.low:.{digits}f}, {f * self.high:.{digits}f}]"
        return f"{self.value:.{digits}f} [{self.low:.{digits}f}, {self.high:.{digits}f}]"

    def to_json(self) -> dict[str, Any]:
        """Plain JSON."""
        return {"value": self.value, "low": self.low, "high": self.high, "controllers": self.controllers}

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> Interval:
        """Inverse of :meth:`to_json`."""
        return cls(float(data["value"]), float(data["low"]), float(data["high"]), int(data["controllers"]))


def over_controllers(
    per_controller: np.ndarray | Sequence[Sequence[float]],
    statistic: Callable[[np.ndarray], Sequence[float] | np.ndarray],
    names: Sequence[str],
) -> dict[str, Interval]:
    """Scores and their 95 % intervals, resampling controllers.

    Args:
        per_controller: shape (C, K): K quantities per controller (counts, rates, ...).
        statistic: maps the column sums over a set of controllers, shape (K,), to the
            M scores, shape (M,) (e.g. ``lambda s: [s[0] / s[1]]`` for a pooled fraction).
        names: the M scores' names, in the order ``statistic`` returns them.

    Returns:
        name -> :class:`Interval`. With one controller the interval is the value itself.
    """
    x = np.asarray(per_controller, dtype=float)
    if x.ndim != 2 or x.shape[0] < 1:
        raise InputError(f"per-controller table has shape {x.shape}; expected (controllers >= 1, K)")
    n = x.shape[0]
    value = np.asarray(statistic(x.sum(axis=0)), dtype=float)
    if value.shape != (len(names),):
        raise InputError(
            f"the statistic gives {value.shape[0] if value.ndim else 1} scores for {len(names)} names"
        )
    if n == 1 or np.all(x == x[0]):
        low = high = value
    else:

        def resampled(idx: np.ndarray) -> np.ndarray:
            return np.asarray(statistic(x[idx.astype(int)].sum(axis=0)), dtype=float)

        res = stats.bootstrap(
            (np.arange(n),),
            resampled,
            vectorized=False,
            n_resamples=RESAMPLES,
            confidence_level=LEVEL,
            method="percentile",
            rng=np.random.default_rng(SEED),
        )
        low = np.minimum(np.atleast_1d(res.confidence_interval.low), value)
        high = np.maximum(np.atleast_1d(res.confidence_interval.high), value)
    return {
        name: Interval(float(v), float(lo), float(hi), n)
        for name, v, lo, hi in zip(names, value, low, high, strict=True)
    }


def mean_over_controllers(values: Sequence[float] | np.ndarray) -> Interval:
    """The mean of one number per controller (e.g. a success rate) with its 95 % interval."""
    v = np.asarray(values, dtype=float).reshape(-1, 1)
    table = np.hstack([v, np.ones_like(v)])
    return over_controllers(table, lambda s: [s[0] / s[1]], ["mean"])["mean"]
