"""Scores that count the paper's findings over many open-loop runs, and how close they come.

Every score is computed from :class:`RunRecord` objects, the part of an open-loop trial
(:class:`~icubwords_lib.experiments.OpenLoopTrial`) that the findings need, so that the
same function scores a sweep cell, a full reproduction or a hand-made run in a test.

A run's *label* at cycle k is the largest of its three word outputs at k (1, 2 or 3).
Output k is produced after reading k, so the last output made *before contact* is the
one at ``first_contact - 1``; a run that never touches is "before contact" throughout.

The paper's findings (``../shared/paper``, "Results") and how each is scored, in [0, 1]:

=============================  =====================================================  ========
score                          what is counted                                        paper
=============================  =====================================================  ========
``ling``                       success (every word output within 0.1 of the word      1
                               after 30 cycles) with the word given
``noling``                     success without the word                               1
``ling_noling_difference``     ``|ling - noling|`` ("exactly the same")               0
``touch_noling``               runs without the word in which the hand touches        1
``named_before_contact``       no word, no roundness: label before contact is the     1/3
                               object's own (the paper: a default label 1 for all
                               objects, right "by chance" for the sphere only)
``switch_after_contact``       no word, no roundness: wrong before contact, touched,  2/3
                               and right at the end (box and cylinder in Fig. 7)
``probes``                     fraction of probe runs given the paper's label         1
                               (rolling cylinder 1, sliding cylinder 2, fixed box 3;
                               no word, roundness in the input, Fig. 8)
``roundness_dip``              sphere runs without the word whose roundness           1
                               prediction drops by >= 0.05 within 2 s of contact
=============================  =====================================================  ========

:func:`distances` turns each score into a distance from the paper's value in [0, 1]
(0: as in the paper); :func:`overall_distance` is their plain mean, the rule written
down in ``docs/sweep.md`` before the sweep was run.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .intervals import Interval, over_controllers
from .network import N_WORDS
from .objects import PAPER_PROBE_LABELS

#: The paper's value of each scored finding (see the module docstring).
PAPER_SCORES: dict[str, float] = {
    "ling": 1.0,
    "noling": 1.0,
    "ling_noling_difference": 0.0,
    "touch_noling": 1.0,
    "named_before_contact": 1.0 / 3.0,
    "switch_after_contact": 2.0 / 3.0,
    "probes": 1.0,
    "roundness_dip": 1.0,
}
#: A drop of the roundness prediction of at least this much counts as a dip...
DIP_DROP = 0.05
#: ...when it happens within this many cycles from the first contact (4 cycles = 2 s).
DIP_WINDOW = 4


@dataclass(frozen=True)
class RunRecord:
    """What the scores need of one open-loop run.

    ``kind``: which protocol the run belongs to (e.g. ``"ling"``, ``"noling"``,
    ``"noround"``, ``"probe"``, ``"probe-noround"``); ``word``: the object's own word
    index (0, 1, 2) for a training object, None for a probe; ``labels``: the label
    (1..3) at every cycle, length T; ``first_contact``: index of the first reading with
    touch, or None; ``success``: the paper's success test at the last cycle;
    ``roundness_prediction``: the roundness output at every cycle, length T.
    """

    kind: str
    controller: int
    index: int
    object_name: str
    word: int | None
    labels: tuple[int, ...]
    first_contact: int | None
    success: bool
    roundness_prediction: tuple[float, ...]

    @property
    def touched(self) -> bool:
        """True when the hand touched the object at some cycle."""
        return self.first_contact is not None

    @property
    def label_before_contact(self) -> int:
        """The label of the last output made before the first contact (the last one if never touched)."""
        if self.first_contact is None:
            return self.labels[-1]
        return self.labels[max(0, self.first_contact - 1)]

    @property
    def final_label(self) -> int:
        """The label at the last cycle."""
        return self.labels[-1]


def _mean(flags: Sequence[bool]) -> float:
    """Fraction of True in ``flags`` (0.0 for none)."""
    return float(np.mean(flags)) if len(flags) else 0.0


def success_rate(runs: Sequence[RunRecord]) -> float:
    """Fraction of runs that pass the paper's success test."""
    return _mean([r.success for r in runs])


def touch_rate(runs: Sequence[RunRecord]) -> float:
    """Fraction of runs in which the hand touched the object."""
    return _mean([r.touched for r in runs])


def _own_label(run: RunRecord) -> int:
    if run.word is None:
        raise ValueError(f"run of {run.object_name!r} has no word of its own (a probe?)")
    return run.word + 1


def named_before_contact(runs: Sequence[RunRecord]) -> float:
    """Fraction of runs whose label before contact is already the object's own word."""
    return _mean([r.label_before_contact == _own_label(r) for r in runs])


def switch_after_contact(runs: Sequence[RunRecord]) -> float:
    """Fraction of runs named wrong before contact that touch and end with the object's own word."""
    return _mean(
        [
            r.touched and r.label_before_contact != _own_label(r) and r.final_label == _own_label(r)
            for r in runs
        ]
    )


def label_counts(runs: Sequence[RunRecord]) -> tuple[int, int, int]:
    """How many runs end with label 1, 2 and 3."""
    counts = np.bincount([r.final_label - 1 for r in runs], minlength=N_WORDS)
    return tuple(int(c) for c in counts)


def probe_agreement(counts: dict[str, Sequence[int]]) -> float:
    """Mean over the probes of the fraction of runs with the paper's label (0 for no runs)."""
    fractions = []
    for name, label in PAPER_PROBE_LABELS.items():
        c = counts.get(name, (0,) * N_WORDS)
        total = sum(c)
        fractions.append(c[label - 1] / total if total else 0.0)
    return float(np.mean(fractions))


def dips(run: RunRecord, drop: float = DIP_DROP, window: int = DIP_WINDOW) -> bool:
    """True when the roundness prediction falls by at least ``drop`` below its pre-contact mean
    within ``window`` cycles from the first contact (False for a run that never touches)."""
    fc = run.first_contact
    if fc is None or fc < 1:
        return False
    rp = np.asarray(run.roundness_prediction, dtype=float)
    after = rp[fc : fc + window]
    return bool(after.size and rp[:fc].mean() - after.min() >= drop)


def roundness_dip(runs: Sequence[RunRecord]) -> float:
    """Fraction of the sphere runs whose roundness prediction dips at contact (see :func:`dips`)."""
    return _mean([dips(r) for r in runs if r.object_name == "sphere"])


@dataclass(frozen=True)
class Scores:
    """The scored findings of one reading (fractions in [0, 1]; label counts over all runs)."""

    ling: float
    noling: float
    touch_noling: float
    named_before_contact: float
    switch_after_contact: float
    #: probe name -> (n1, n2, n3): final labels, no word, roundness in the input
    probes: dict[str, tuple[int, int, int]]
    #: the same without roundness in the input
    probes_no_roundness: dict[str, tuple[int, int, int]]
    roundness_dip: float

    @property
    def ling_noling_difference(self) -> float:
        """|Ling - NoLing| success."""
        return abs(self.ling - self.noling)

    @property
    def probe_agreement(self) -> float:
        """Fraction of probe runs (roundness in the input) given the paper's label, mean over probes."""
        return probe_agreement(self.probes)

    def values(self) -> dict[str, float]:
        """The eight scored findings by name (the keys of :data:`PAPER_SCORES`)."""
        return {
            "ling": self.ling,
            "noling": self.noling,
            "ling_noling_difference": self.ling_noling_difference,
            "touch_noling": self.touch_noling,
            "named_before_contact": self.named_before_contact,
            "switch_after_contact": self.switch_after_contact,
            "probes": self.probe_agreement,
            "roundness_dip": self.roundness_dip,
        }

    def to_json(self) -> dict:
        """Plain JSON: the issue's keys, plus the difference, the probes without roundness and the dip."""
        out: dict = {k: v for k, v in self.values().items() if k != "probes"}
        out["probes"] = {k: list(v) for k, v in self.probes.items()}
        out["probes_no_roundness"] = {k: list(v) for k, v in self.probes_no_roundness.items()}
        out["probe_agreement"] = self.probe_agreement
        out["distance"] = overall_distance(self)
        return out

    @classmethod
    def from_json(cls, data: dict) -> Scores:
        """Inverse of :meth:`to_json` (derived keys are recomputed, not read)."""

        def counts(d: dict) -> dict[str, tuple[int, int, int]]:
            return {k: (int(v[0]), int(v[1]), int(v[2])) for k, v in d.items()}

        return cls(
            ling=float(data["ling"]),
            noling=float(data["noling"]),
            touch_noling=float(data["touch_noling"]),
            named_before_contact=float(data["named_before_contact"]),
            switch_after_contact=float(data["switch_after_contact"]),
            probes=counts(data["probes"]),
            probes_no_roundness=counts(data["probes_no_roundness"]),
            roundness_dip=float(data["roundness_dip"]),
        )


def score_runs(runs: Sequence[RunRecord]) -> Scores:
    """Score a reading's runs, grouped by ``kind``: ``ling``, ``noling``, ``noround`` (no word, no
    roundness), ``probe`` and ``probe-noround``."""
    by_kind: dict[str, list[RunRecord]] = {}
    for r in runs:
        by_kind.setdefault(r.kind, []).append(r)

    def probe_counts(kind: str) -> dict[str, tuple[int, int, int]]:
        return {
            name: label_counts([r for r in by_kind.get(kind, []) if r.object_name == name])
            for name in PAPER_PROBE_LABELS
        }

    noling = by_kind.get("noling", [])
    noround = by_kind.get("noround", [])
    return Scores(
        ling=success_rate(by_kind.get("ling", [])),
        noling=success_rate(noling),
        touch_noling=touch_rate(noling),
        named_before_contact=named_before_contact(noround),
        switch_after_contact=switch_after_contact(noround),
        probes=probe_counts("probe"),
        probes_no_roundness=probe_counts("probe-noround"),
        roundness_dip=roundness_dip(noling),
    )


def distances(scores: Scores) -> dict[str, float]:
    """Distance of each scored finding from the paper's value, scaled to [0, 1] (0 = as in the paper).

    ``|score - paper| / (largest possible distance)``: for a paper value v in [0, 1] the
    largest distance is max(v, 1 - v).
    """
    out = {}
    for name, value in scores.values().items():
        paper = PAPER_SCORES[name]
        out[name] = float(min(1.0, abs(value - paper) / max(paper, 1.0 - paper)))
    return out


def overall_distance(scores: Scores) -> float:
    """The plain mean of :func:`distances`: 0 when every finding is as in the paper, 1 at worst."""
    return float(np.mean(list(distances(scores).values())))


#: Per controller and kind of run, the columns :func:`score_intervals` sums: how many runs, and
#: the count behind each fraction of :class:`Scores` (fraction x runs).
_RATE_COLUMNS: tuple[tuple[str, str], ...] = (
    ("ling", "ling"),
    ("noling", "noling"),
    ("touch_noling", "noling"),
    ("named_before_contact", "noround"),
    ("switch_after_contact", "noround"),
    ("roundness_dip", "noling-sphere"),
)


def _per_controller_counts(runs: Sequence[RunRecord]) -> np.ndarray:
    """One controller's (or any set of runs') sufficient counts: for each fraction of
    :data:`_RATE_COLUMNS` (count, runs), then the label counts (N_WORDS each) of every probe with and
    without roundness. The fractions come from :func:`score_runs` itself (one home per formula)."""
    s = score_runs(runs)
    n = {
        "ling": sum(r.kind == "ling" for r in runs),
        "noling": sum(r.kind == "noling" for r in runs),
        "noround": sum(r.kind == "noround" for r in runs),
        "noling-sphere": sum(r.kind == "noling" and r.object_name == "sphere" for r in runs),
    }
    row: list[float] = []
    for name, kind in _RATE_COLUMNS:
        row += [round(getattr(s, name) * n[kind]), n[kind]]
    for counts in (s.probes, s.probes_no_roundness):
        for probe in PAPER_PROBE_LABELS:
            row += list(counts[probe])
    return np.array(row, dtype=float)


def _scores_from_counts(total: np.ndarray) -> Scores:
    """The :class:`Scores` of summed :func:`_per_controller_counts` rows."""
    rates = {}
    for j, (name, _kind) in enumerate(_RATE_COLUMNS):
        count, n = total[2 * j], total[2 * j + 1]
        rates[name] = float(count / n) if n else 0.0
    k = 2 * len(_RATE_COLUMNS)
    probes: list[dict[str, tuple[int, int, int]]] = []
    for _ in range(2):
        d = {}
        for probe in PAPER_PROBE_LABELS:
            d[probe] = tuple(int(v) for v in total[k : k + N_WORDS])
            k += N_WORDS
        probes.append(d)
    return Scores(probes=probes[0], probes_no_roundness=probes[1], **rates)


def paper_label_share(counts: dict[str, tuple[int, int, int]], probe: str) -> float:
    """The share of ``probe``'s runs (label counts ``counts[probe]``) given the paper's label (0: no runs)."""
    c = counts.get(probe, (0,) * N_WORDS)
    return c[PAPER_PROBE_LABELS[probe] - 1] / sum(c) if sum(c) else 0.0


def interval_names() -> list[str]:
    """The scores :func:`score_intervals` gives: the eight findings, ``distance``, and each probe's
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
            *(values[k] for k in PAPER_SCORES),
            overall_distance(s),
            *(paper_label_share(s.probes, p) for p in PAPER_PROBE_LABELS),
            *(paper_label_share(s.probes_no_roundness, p) for p in PAPER_PROBE_LABELS),
        ]

    return over_controllers(table, statistic, interval_names())
