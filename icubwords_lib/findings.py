"""The paper's findings judged over open-loop runs: one rule for each, one table of the paper's values.

Every finding is judged on :class:`~icubwords_lib.open_loop.RunRecord` objects, the one record
of an open-loop run that the battery, the probes, ``reproduce`` (Figure 7) and the sweep make,
so the same function judges a sweep cell, a full reproduction or a hand-made run in a test.
``REPRODUCTION.md`` (:mod:`icubwords_lib.report`) and ``sweep.md`` (:mod:`icubwords_lib.sweep`)
only render what is judged here.

A run's *label* at cycle k is the largest of its word outputs at k (1, 2 or 3). Output k is
produced after reading k, so the last output made *before contact* is the one at
``first_contact - 1`` (:func:`label_before_contact`); a run that never touches is "before
contact" throughout (its last label); a run touching at its first reading has no output before
contact. *Named before contact* (:func:`named_before_contact`): that label is the object's own.

*The roundness dip* (:func:`dips`; the paper's Figure 7, sphere: "after the activation of the
touch sensor, the prediction switches from 'sphere' (~0.87) to 'cube' (~0.71)"): the mean of the
last :data:`DIP_BEFORE` roundness outputs before the first contact (1.5 s: the value the
prediction switches *from*) minus the lowest of the :data:`DIP_AFTER` outputs from the contact on
(3 s: until the sphere has rolled off the hand) is at least :data:`DIP_DROP`. Why these windows:
``docs/meaning.md``, "The roundness dip".

:data:`FINDINGS` is the table of the scored findings (the paper's value of each, what is counted,
its title in the sweep's report); adding a score is one row there (and a per-run function here).
:func:`distances` turns each score into a distance from the paper's value in [0, 1] (0: as in the
paper); :func:`overall_distance` is their plain mean, the rule of ``docs/sweep.md``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from .intervals import Interval, over_controllers
from .network import N_WORDS
from .objects import PAPER_PROBE_LABELS
from .open_loop import RunRecord

#: A drop of the roundness prediction of at least this much counts as a dip (the paper's: 0.16)...
DIP_DROP = 0.05
#: ...from the mean of this many outputs before the first contact (3 cycles = 1.5 s)...
DIP_BEFORE = 3
#: ...to the lowest of this many outputs from the first contact on (6 cycles = 3 s).
DIP_AFTER = 6


# --------------------------------------------------------------------------- one run
def label_before_contact(labels: Sequence[int], first_contact: int | None) -> int | None:
    """The label of the last output made before the first contact (``labels[first_contact - 1]``);
    the last label of a run that never touches; None when the contact is at the first reading."""
    if first_contact is None:
        return int(labels[-1])
    return int(labels[first_contact - 1]) if first_contact >= 1 else None


def named_before_contact(run: RunRecord) -> bool:
    """The label before contact (:func:`label_before_contact`) is the object's own word."""
    return label_before_contact(run.labels, run.first_contact) == run.own_label


def switches_after_contact(run: RunRecord) -> bool:
    """Named wrong before contact, touched, and the object's own word at the end."""
    before = label_before_contact(run.labels, run.first_contact)
    return run.touched and before is not None and before != run.own_label and run.final_label == run.own_label


def roundness_around_contact(
    roundness_prediction: Sequence[float], first_contact: int | None
) -> tuple[float, float] | None:
    """(mean of the last :data:`DIP_BEFORE` roundness outputs before the first contact, lowest of
    the :data:`DIP_AFTER` outputs from it on), activations in [0, 1]; None for a run that never
    touches or touches at its first reading (no output before contact)."""
    if first_contact is None or first_contact < 1:
        return None
    rp = np.asarray(roundness_prediction, dtype=float)
    after = rp[first_contact : first_contact + DIP_AFTER]
    if not after.size:
        return None
    return float(np.mean(rp[max(0, first_contact - DIP_BEFORE) : first_contact])), float(np.min(after))


def is_dip(before: float, lowest_after: float) -> bool:
    """The roundness prediction fell by at least :data:`DIP_DROP` from ``before`` to ``lowest_after``."""
    return before - lowest_after >= DIP_DROP


def dips(run: RunRecord) -> bool:
    """The run's roundness prediction dips at contact (:func:`roundness_around_contact`, :func:`is_dip`)."""
    around = roundness_around_contact(run.roundness_prediction, run.first_contact)
    return around is not None and is_dip(*around)


def given_paper_label(run: RunRecord) -> bool:
    """A probe run ends with the paper's label of that probe (Figure 8: :data:`PAPER_PROBE_LABELS`)."""
    return run.final_label == PAPER_PROBE_LABELS.get(run.object_name)


# --------------------------------------------------------------------------- the table
@dataclass(frozen=True)
class Finding:
    """One scored finding: ``paper`` its value in the paper (a fraction in [0, 1]); ``counted`` what
    is counted, in words; ``title`` its column in ``sweep.md``. A *rate* finding (``holds`` given)
    is the fraction of the runs of ``kind`` (of ``objects`` only, when given) for which ``holds``
    is true; the others are derived from the rates or from the probes' label counts."""

    name: str
    title: str
    paper: float
    counted: str
    kind: str = ""
    objects: tuple[str, ...] = ()
    holds: Callable[[RunRecord], bool] | None = field(default=None, compare=False)

    def counts_run(self, run: RunRecord) -> bool:
        """Whether ``run`` is one of the runs this rate finding counts over."""
        return run.kind == self.kind and (not self.objects or run.object_name in self.objects)


FINDINGS: tuple[Finding, ...] = (
    Finding("ling", "Ling", 1.0, "success with the word given", "ling", holds=lambda r: r.success),
    Finding("noling", "NoLing", 1.0, "success without the word", "noling", holds=lambda r: r.success),
    Finding("ling_noling_difference", "abs(Ling-NoLing)", 0.0, '|ling - noling| ("exactly the same")'),
    Finding(
        "touch_noling",
        "touch",
        1.0,
        "NoLing runs in which the hand touches",
        "noling",
        holds=lambda r: r.touched,
    ),
    Finding(
        "named_before_contact",
        "named before contact",
        1.0 / 3.0,
        "no word, no roundness: named before contact (Figure 7 right: a default label 1, right by chance "
        "for the sphere)",
        "noround",
        holds=named_before_contact,
    ),
    Finding(
        "switch_after_contact",
        "switch after contact",
        2.0 / 3.0,
        "no word, no roundness: wrong before contact, touched, own word at the end (box and cylinder)",
        "noround",
        holds=switches_after_contact,
    ),
    Finding(
        "probes",
        "probes as paper",
        1.0,
        "probe runs given the paper's label (Figure 8), mean over the probes",
    ),
    Finding(
        "roundness_dip",
        "roundness dip",
        1.0,
        "sphere NoLing runs whose roundness prediction dips at contact",
        "noling",
        ("sphere",),
        holds=dips,
    ),
)
#: The paper's value of each scored finding, by name (from :data:`FINDINGS`).
PAPER_SCORES: dict[str, float] = {f.name: f.paper for f in FINDINGS}
#: The rate findings: fractions of runs (:attr:`Finding.holds`).
RATES: tuple[Finding, ...] = tuple(f for f in FINDINGS if f.holds is not None)


def _mean(flags: Sequence[bool]) -> float:
    """Fraction of True in ``flags`` (0.0 for none)."""
    return float(np.mean(flags)) if len(flags) else 0.0


def rate(finding: Finding, runs: Sequence[RunRecord]) -> float:
    """The fraction of the runs ``finding`` counts over for which it holds (0.0 for none)."""
    assert finding.holds is not None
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
        assert f.holds is not None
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
    from :func:`icubwords_lib.intervals.over_controllers` (names: :func:`interval_names`).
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
