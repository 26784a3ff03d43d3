"""The scores of a reading: the paper's findings counted over many open-loop runs, and how close they come.

Each score is the fraction of a reading's runs for which one finding of
:data:`icubwords_lib.findings.judge.FINDINGS` holds (the rule is there, not here), or derived from them
(``ling_noling_difference``) or from the probes' label counts (``probes``). :func:`distances` turns
each score into a distance from the paper's value in [0, 1] (0: as in the paper);
:func:`overall_distance` is their plain mean, the rule of ``docs/sweep.md``;
:func:`score_intervals` gives each with its 95 % interval over the controllers.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from icubwords_lib.base.intervals import Interval, over_controllers
from icubwords_lib.experiments.open_loop import RunRecord
from icubwords_lib.findings.judge import FINDINGS, PAPER_SCORES, RATES, ScoredFinding
from icubwords_lib.learning.network import N_WORDS
from icubwords_lib.sim.objects import PAPER_PROBE_LABELS


def _mean(flags: Sequence[bool]) -> float:
    """Fraction of True in ``flags`` (0.0 for none)."""
    return float(np.mean(flags)) if len(flags) else 0.0


def rate(finding: ScoredFinding, runs: Sequence[RunRecord]) -> float:
    """The fraction of the runs ``finding`` counts over for which it holds (0.0 for none)."""
    if finding.holds is None:
        raise ValueError(f"{finding.name} is derived, not a rate of runs")
    return _mean([finding.holds(r) for r in runs if finding.counts_run(r)])


def label_counts(runs: Sequence[RunRecord]) -> tuple[int, ...]:
    """How many runs end with label 1, 2 and 3."""
    counts = np.bincount([r.final_label - 1 for r in runs], minlength=N_WORDS)
    return tuple(int(c) for c in counts)


def paper_label_share(counts: Mapping[str, Sequence[int]], probe: str) -> float:
    """The share of ``probe``'s runs (label counts ``counts[probe]``) given the paper's label (0: no runs)."""
    c = counts.get(probe, (0,) * N_WORDS)
    return c[PAPER_PROBE_LABELS[probe] - 1] / sum(c) if sum(c) else 0.0


def probe_agreement(counts: Mapping[str, Sequence[int]]) -> float:
    """Mean over the probes of the fraction of runs with the paper's label (0 for no runs)."""
    return float(np.mean([paper_label_share(counts, p) for p in PAPER_PROBE_LABELS]))


# --------------------------------------------------------------------------- a reading's scores
@dataclass(frozen=True)
class Scores:
    """The scored findings of one reading: ``rates`` the rate findings by name (fractions in [0, 1];
    None for one a stored file was written without); label counts of the probes over all runs."""

    rates: dict[str, float | None]
    #: probe name -> (n1, n2, n3): final labels, no word, roundness in the input
    probes: dict[str, tuple[int, ...]]
    #: the same without roundness in the input
    probes_no_roundness: dict[str, tuple[int, ...]]

    @property
    def probe_agreement(self) -> float:
        """Fraction of probe runs (roundness in the input) given the paper's label, mean over probes."""
        return probe_agreement(self.probes)

    def values(self) -> dict[str, float | None]:
        """Every scored finding by name, in the order of :data:`FINDINGS` (None: not in the file read)."""
        ling, noling = self.rates.get("ling"), self.rates.get("noling")
        derived = {
            "ling_noling_difference": None if ling is None or noling is None else abs(ling - noling),
            "probes": self.probe_agreement,
        }
        return {f.name: self.rates.get(f.name) if f.holds else derived[f.name] for f in FINDINGS}

    def to_json(self) -> dict:
        """Plain JSON: the scored findings (the probes as label counts), ``probes_no_roundness``,
        ``probe_agreement`` and ``distance``."""
        out: dict = {k: v for k, v in self.values().items() if k != "probes" and v is not None}
        out["probes"] = {k: list(v) for k, v in self.probes.items()}
        out["probes_no_roundness"] = {k: list(v) for k, v in self.probes_no_roundness.items()}
        out["probe_agreement"] = self.probe_agreement
        out["distance"] = overall_distance(self)
        return out

    @classmethod
    def from_json(cls, data: Mapping) -> Scores:
        """Inverse of :meth:`to_json` (derived keys are recomputed, not read). A rate finding the file
        lacks (written before the finding was scored) is None; keys of no current finding are ignored."""

        def counts(d: Mapping) -> dict[str, tuple[int, ...]]:
            return {k: tuple(int(x) for x in v) for k, v in d.items()}

        return cls(
            rates={f.name: float(data[f.name]) if f.name in data else None for f in RATES},
            probes=counts(data["probes"]),
            probes_no_roundness=counts(data["probes_no_roundness"]),
        )


def score_runs(runs: Sequence[RunRecord]) -> Scores:
    """Score a reading's runs: each rate finding over the runs it counts, and the label counts of the
    probes with roundness (``kind="probe"``) and without (``"probe-noround"``)."""

    def probe_counts(kind: str) -> dict[str, tuple[int, ...]]:
        return {
            name: label_counts([r for r in runs if r.kind == kind and r.object_name == name])
            for name in PAPER_PROBE_LABELS
        }

    return Scores(
        rates={f.name: rate(f, runs) for f in RATES},
        probes=probe_counts("probe"),
        probes_no_roundness=probe_counts("probe-noround"),
    )


def distances(scores: Scores) -> dict[str, float]:
    """Distance of each scored finding from the paper's value, scaled to [0, 1] (0 = as in the paper);
    findings that are None (not in the file read) are left out.

    ``|score - paper| / (largest possible distance)``: for a paper value v in [0, 1] the
    largest distance is max(v, 1 - v).
    """
    out = {}
    for name, value in scores.values().items():
        if value is not None:
            paper = PAPER_SCORES[name]
            out[name] = float(min(1.0, abs(value - paper) / max(paper, 1.0 - paper)))
    return out


def overall_distance(scores: Scores) -> float:
    """The plain mean of :func:`distances`: 0 when every finding is as in the paper, 1 at worst."""
    return float(np.mean(list(distances(scores).values())))


# --------------------------------------------------------------------------- intervals
def _per_controller_counts(runs: Sequence[RunRecord]) -> np.ndarray:
    """One controller's (or any set of runs') sufficient counts: for each rate finding (how many runs
    it holds for, how many it counts), then the label counts (N_WORDS each) of every probe with and
    without roundness."""
    row: list[float] = []
    for f in RATES:
        counted = [r for r in runs if f.counts_run(r)]
        row += [sum(f.holds(r) for r in counted), len(counted)]
    s = score_runs(runs)
    for counts in (s.probes, s.probes_no_roundness):
        for probe in PAPER_PROBE_LABELS:
            row += list(counts[probe])
    return np.array(row, dtype=float)


def _scores_from_counts(total: np.ndarray) -> Scores:
    """The :class:`Scores` of summed :func:`_per_controller_counts` rows."""
    rates: dict[str, float | None] = {}
    for j, f in enumerate(RATES):
        count, n = total[2 * j], total[2 * j + 1]
        rates[f.name] = float(count / n) if n else 0.0
    k = 2 * len(RATES)
    probes: list[dict[str, tuple[int, ...]]] = []
    for _ in range(2):
        d = {}
        for probe in PAPER_PROBE_LABELS:
            d[probe] = tuple(int(v) for v in total[k : k + N_WORDS])
            k += N_WORDS
        probes.append(d)
    return Scores(rates=rates, probes=probes[0], probes_no_roundness=probes[1])


def interval_names() -> list[str]:
    """The scores :func:`score_intervals` gives: the scored findings, ``distance``, and each probe's
    share of runs given the paper's label, with roundness (``probe.NAME``) and without
    (``probe_no_roundness.NAME``)."""
    return [
        *PAPER_SCORES,
        "distance",
        *(f"probe.{p}" for p in PAPER_PROBE_LABELS),
        *(f"probe_no_roundness.{p}" for p in PAPER_PROBE_LABELS),
    ]


def score_intervals(runs: Sequence[RunRecord]) -> dict[str, Interval]:
    """Every score of a reading with its 95 % interval, resampling controllers with all their runs.

    The value of each score is the one :func:`score_runs` gives over all runs; the interval comes
    from :func:`icubwords_lib.base.intervals.over_controllers` (names: :func:`interval_names`).
    """
    by_controller: dict[int, list[RunRecord]] = {}
    for r in runs:
        by_controller.setdefault(r.controller, []).append(r)
    table = np.array([_per_controller_counts(by_controller[c]) for c in sorted(by_controller)])

    def statistic(total: np.ndarray) -> list[float]:
        s = _scores_from_counts(total)
        values = s.values()
        return [
            *(float(values[k]) for k in PAPER_SCORES),  # type: ignore[arg-type]
            overall_distance(s),
            *(paper_label_share(s.probes, p) for p in PAPER_PROBE_LABELS),
            *(paper_label_share(s.probes_no_roundness, p) for p in PAPER_PROBE_LABELS),
        ]

    return over_controllers(table, statistic, interval_names())
