"""The scores of one reproduction run, each with its 95 % interval over controllers.

:meth:`icubwords_lib.experiments.results.Results.intervals` (and so ``results.json`` and ``REPRODUCTION.md``)
reads them from here; the resampling is :func:`icubwords_lib.base.intervals.over_controllers`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from icubwords_lib.base.intervals import Interval, over_controllers
from icubwords_lib.learning.network import N_WORDS
from icubwords_lib.sim.objects import PAPER_PROBE_LABELS

if TYPE_CHECKING:
    from icubwords_lib.experiments.results import Results


def run_intervals(results: Results) -> dict[str, Interval]:
    """Every score of the run with its 95 % interval, resampling controllers (:mod:`.intervals`).

    ``ling``, ``noling``, ``position``, ``size``: mean success rate over the controllers;
    ``ling_noling_difference``: |Ling - NoLing|; ``touch_noling``: share of NoLing trials in
    which the hand touched; ``fits``: share of controllers whose every training output is
    within 0.1; ``epochs``: mean epochs to the stop; ``probe.NAME``: share of the probe's
    runs (every controller) given the paper's label (Figure 8).
    """
    g = results.generalization
    conditions = [c for c in ("ling", "noling", "position", "size") if c in g.rates]
    columns = [np.asarray(g.rates[c], dtype=float) for c in conditions]
    names = list(conditions)
    if {"ling", "noling"} <= set(conditions):
        names.append("ling_noling_difference")
    if "noling" in g.touched:
        columns.append(np.asarray(g.touched["noling"], dtype=float))
        names.append("touch_noling")
    reps = results.training.replications
    columns += [np.array([float(r.fits()) for r in reps]), np.array([float(r.epochs) for r in reps])]
    names += ["fits", "epochs"]
    n_ctrl = len(reps)
    probes = [(n, p) for n, p in results.meaning.probe_statistics.items() if n in PAPER_PROBE_LABELS]
    for name, stat in probes:
        per = np.asarray(stat.per_controller, dtype=float).reshape(-1, N_WORDS)
        if per.shape[0] != n_ctrl:
            continue
        columns += [per[:, PAPER_PROBE_LABELS[name] - 1], per.sum(axis=1)]
        names.append(f"probe.{name}")
    table = np.column_stack([*columns, np.ones(n_ctrl)])
    has_diff = "ling_noling_difference" in names

    def statistic(s: np.ndarray) -> list[float]:
        n = s[-1]
        out = [s[i] / n for i in range(len(conditions))]
        if has_diff:
            out.append(abs(s[conditions.index("ling")] - s[conditions.index("noling")]) / n)
        k = len(conditions)
        rest = names[len(out) :]
        for name in rest:
            if name.startswith("probe."):
                out.append(s[k] / s[k + 1] if s[k + 1] > 0 else 0.0)
                k += 2
            else:
                out.append(s[k] / n)
                k += 1
        return out

    return over_controllers(table, statistic, names)
