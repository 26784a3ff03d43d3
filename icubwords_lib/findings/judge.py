"""The paper's findings judged against a run: one rule for each, one table of the paper's values.

Every finding of an open-loop run is judged on its :class:`~icubwords_lib.experiments.open_loop.RunRecord`,
the one record of a run that the battery, the probes, ``reproduce`` (Figure 7) and the sweep make,
so the same function judges a sweep cell, a full reproduction or a hand-made run in a test. The
sweep's scores (:mod:`icubwords_lib.findings.scores`) count these judgements over many runs; the verdicts of
``REPRODUCTION.md`` (:func:`compare_with_paper`, one ``finding_*`` function per finding of the paper
over the typed :class:`~icubwords_lib.experiments.results.Results`) call the same rules on what
``results.json``
keeps. :mod:`icubwords_lib.reports.report` and :mod:`icubwords_lib.findings.sweep` only render.

A run's *label* at cycle k is the largest of its word outputs at k (1, 2 or 3). Output k is
produced after reading k, so the last output made *before contact* is the one at
``first_contact - 1`` (:func:`label_before_contact`); a run that never touches is "before
contact" throughout (its last label); a run touching at its first reading has no output before
contact. *Named before contact* (:func:`named_before_contact`): that label is the object's own.

*The roundness dip* (:func:`dips`; the paper's Figure 7, sphere: "after the activation of the
touch sensor, the prediction switches from 'sphere' (~0.87) to 'cube' (~0.71)"): the mean of the
last :data:`~icubwords_lib.experiments.open_loop.DIP_BEFORE` roundness outputs before the first
contact (1.5 s: the value the prediction switches *from*) minus the lowest of the
:data:`~icubwords_lib.experiments.open_loop.DIP_AFTER` outputs from the contact on
(3 s: until the sphere has rolled off the hand) is at least :data:`DIP_DROP`. Why these windows:
``docs/meaning.md``, section 8.

:data:`FINDINGS` is the table of the scored findings (the paper's value of each, what is counted,
its title in the sweep's report); adding a score is one row there (and a per-run function here).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from icubwords_lib.experiments.analysis import spearman
from icubwords_lib.experiments.open_loop import RunRecord, roundness_around_contact
from icubwords_lib.experiments.results import Generalization, LabelRun, ProbeRun, Results
from icubwords_lib.learning.training import PAPER_EPOCHS_FASTEST, PAPER_EPOCHS_SLOWEST
from icubwords_lib.sim.objects import PAPER_PROBE_LABELS, TRAINING_OBJECTS

#: A drop of the roundness prediction of at least this much counts as a dip (the paper's: 0.16), from the
#: mean of the :data:`~icubwords_lib.experiments.open_loop.DIP_BEFORE` outputs before the first contact to
#: the lowest of the :data:`~icubwords_lib.experiments.open_loop.DIP_AFTER` from it on
#: (:func:`~icubwords_lib.experiments.open_loop.roundness_around_contact`, the measurement).
DIP_DROP = 0.05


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
class ScoredFinding:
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


FINDINGS: tuple[ScoredFinding, ...] = (
    ScoredFinding("ling", "Ling", 1.0, "success with the word given", "ling", holds=lambda r: r.success),
    ScoredFinding("noling", "NoLing", 1.0, "success without the word", "noling", holds=lambda r: r.success),
    ScoredFinding("ling_noling_difference", "abs(Ling-NoLing)", 0.0, '|ling - noling| ("exactly the same")'),
    ScoredFinding(
        "touch_noling",
        "touch",
        1.0,
        "NoLing runs in which the hand touches",
        "noling",
        holds=lambda r: r.touched,
    ),
    ScoredFinding(
        "named_before_contact",
        "named before contact",
        1.0 / 3.0,
        "no word, no roundness: named before contact (Figure 7 right: a default label 1, right by chance "
        "for the sphere)",
        "noround",
        holds=named_before_contact,
    ),
    ScoredFinding(
        "switch_after_contact",
        "switch after contact",
        2.0 / 3.0,
        "no word, no roundness: wrong before contact, touched, own word at the end (box and cylinder)",
        "noround",
        holds=switches_after_contact,
    ),
    ScoredFinding(
        "probes",
        "probes as paper",
        1.0,
        "probe runs given the paper's label (Figure 8), mean over the probes",
    ),
    ScoredFinding(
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
#: The rate findings: fractions of runs (:attr:`ScoredFinding.holds`).
RATES: tuple[ScoredFinding, ...] = tuple(f for f in FINDINGS if f.holds is not None)


# --------------------------------------------------------------------------- the reproduction's verdicts
@dataclass(frozen=True)
class Finding:
    """One row of the report."""

    finding: str  #: what the paper reports
    ours: str  #: what we measured
    verdict: str  #: "reproduced", "partly" or "not reproduced"
    reason: str = ""  #: the measured reason of a difference ("" when none is needed)


def verdict(ok: bool, partly: bool = False) -> str:
    """ "reproduced" if ``ok``, else "partly" if ``partly``, else "not reproduced"."""
    if ok:
        return "reproduced"
    return "partly" if partly else "not reproduced"


def _pct(x: float, digits: int = 0) -> str:
    return f"{100 * x:.{digits}f} %"


def finding_epochs(r: Results) -> Finding:
    """Training: every replication converges, in 22,695 to 42,254 epochs."""
    reps = r.training.replications
    epochs, conv = r.training.epochs, r.training.converged
    fit = np.array([rep.fits() for rep in reps])
    by_fit = r.training.settings.stop == "fit"
    stop_text = "every output within 0.1 (the documented stop rule)" if by_fit else "E < 0.001"
    in_range = (
        conv.all()
        and epochs[conv].min() >= PAPER_EPOCHS_FASTEST / 2
        and epochs[conv].max() <= PAPER_EPOCHS_SLOWEST * 2
    )
    ours = (
        f"{int(conv.sum())} of {len(conv)} stop at {stop_text} within the cap; "
        f"epochs {epochs.min()}-{epochs.max()} (median {int(np.median(epochs))}; "
        f"mean {r.intervals()['epochs'].text(0)})"
    )
    if not by_fit:
        ours += f"; {int(fit.sum())} of {len(fit)} fit every output within 0.1"
    return Finding(
        "epochs to E < 0.001: fastest 22,695, slowest 42,254 (10 of 10 converge)",
        ours,
        verdict(bool(in_range and fit.all()), bool(conv.all())),
        "the printed recipe reaches E < 0.001 with some outputs stuck at the wrong value "
        "(a saturated logistic unit gets almost no error signal from the paper's delta); the documented "
        "change (cross-entropy delta, lr 0.004, gradient clipped at 10, stop when every output is within "
        "0.1) is measured in docs/training_decisions.md",
    )


def _noling_reason(g: Generalization) -> str:
    """Where NoLing falls short of Ling: how many controllers, and for which objects."""
    k = int(np.sum(np.array(g.rates["noling"]) < np.array(g.rates["ling"])))
    who = "1 controller fails" if k == 1 else f"{k} controllers fail"
    text = f"without the word at t = 0, {who} in some trials"
    by = g.by_object.get("noling")
    if by:
        text += (
            " (NoLing success: "
            + ", ".join(f"{n} {_pct(np.mean(by[n]))}" for n in TRAINING_OBJECTS if n in by)
            + ")"
        )
    return text


def finding_ling_noling(r: Results) -> Finding:
    """Ling and NoLing identical for all 10 replications."""
    g = r.generalization
    ling, noling = np.array(g.rates["ling"]), np.array(g.rates["noling"])
    same = bool(np.array_equal(ling, noling))
    reasons = []
    if not same:
        reasons.append(_noling_reason(g))
    if ling.mean() < 0.9:
        reasons.append(f"Ling itself succeeds in only {100 * ling.mean():.0f} % of trials")
    iv = r.intervals()
    return Finding(
        "Ling and NoLing identical for all 10 replications",
        f"Ling {iv['ling'].text(1, percent=True)}, NoLing {iv['noling'].text(1, percent=True)}; "
        "identical per replication: "
        f"{'yes' if same else 'no'} (differ for {int(np.sum(ling != noling))})",
        # The paper's controllers succeed in (nearly) every Ling trial; equal rates near 0 are no match.
        verdict(same and ling.mean() >= 0.9, bool(abs(ling.mean() - noling.mean()) < 0.05)),
        "; ".join(reasons),
    )


def finding_position_size(r: Results) -> Finding:
    """Position variation slightly worse than NoLing, size variation slightly better than position."""
    g = r.generalization
    noling, pos, size = (np.array(g.rates[c]) for c in ("noling", "position", "size"))
    order_ok = bool(pos.mean() <= noling.mean() and size.mean() >= pos.mean() and noling.mean() >= 0.8)
    gaps = (100 * (noling.mean() - pos.mean()), 100 * (size.mean() - pos.mean()))
    iv = r.intervals()
    slight = bool(max(gaps) <= 10.0)  # "slightly": each gap at most 10 percentage points
    if noling.mean() < 0.8:
        reason = f"NoLing succeeds in only {100 * noling.mean():.0f} % of trials"
    elif order_ok and not slight:
        reason = (
            f"the order is the paper's, but the gaps are {gaps[0]:.0f} and {gaps[1]:.0f} "
            "percentage points, more than slight"
        )
    else:
        reason = ""
    return Finding(
        "position variation slightly worse than NoLing; size slightly better than position",
        f"NoLing {iv['noling'].text(1, percent=True)}, position {iv['position'].text(1, percent=True)}, "
        f"size {iv['size'].text(1, percent=True)}",
        verdict(
            order_ok and slight, bool(order_ok or (pos.mean() <= noling.mean() and noling.mean() >= 0.5))
        ),
        reason,
    )


def finding_speed_and_position(r: Results) -> Finding:
    """The worst replication in the position test was the slowest to converge, the best the fastest."""

    epochs, pos = r.training.epochs, np.array(r.generalization.rates["position"])
    slow, fast = int(np.argmax(epochs)), int(np.argmin(epochs))
    worst = np.flatnonzero(pos == pos.min()).tolist()
    best = np.flatnonzero(pos == pos.max()).tolist()
    return Finding(
        "the worst replication in the position test was the slowest to converge, the best the fastest",
        f"worst {worst} vs slowest {slow}; best {best} vs fastest {fast}; "
        f"Spearman(epochs, position success) = {spearman(epochs, pos):.2f}",
        verdict(slow in worst and fast in best, slow in worst or fast in best),
    )


def first_contact_cycle(run: LabelRun, r: Results) -> int | None:
    """The index of the run's first reading with touch (from its time and the world's cycle), or None."""
    return None if run.first_contact_s is None else round(run.first_contact_s / r.settings.world.cycle)


def named_before_contact_reason(r: Results) -> str:
    """Why the objects cannot be named by their dynamics, if the analysis controller names every
    training object before contact without word and roundness (:func:`named_before_contact`'s rule,
    :func:`label_before_contact`, on its Figure 7 runs), else ""."""
    no_r = r.meaning.figure7.without_roundness
    named = [
        n
        for n, e in no_r.items()
        if e.label_track
        and label_before_contact(e.label_track, first_contact_cycle(e, r)) == TRAINING_OBJECTS.index(n) + 1
    ]
    if len(named) != len(TRAINING_OBJECTS):
        return ""
    cues = r.static_cues
    cue_text = (
        f" (neck tilt at t = 0 with {r.settings.world.fixation} fixation: "
        + ", ".join(f"{n} {cues.neck_tilt[n]:.3f}" for n in TRAINING_OBJECTS)
        + "; roundness "
        + ", ".join(f"{n} {cues.roundness[n]:.2f}" for n in TRAINING_OBJECTS)
        + ")"
    )
    return (
        "without word or roundness the analysis controller names each training object before any contact "
        "(its label just before the first touch, or at the end if it never touches, is the object's own): "
        "the inputs before contact already tell them apart" + cue_text + ", so "
        "objects are named by how they look, not by how they move (docs/meaning.md)"
    )


def finding_sphere_labels(r: Results) -> Finding:
    """Figure 7, sphere: label 1, switches to label 2 around contact, back to 1 as it rolls away."""
    sph = r.meaning.figure7.with_roundness["sphere"]
    switched = 2 in (sph.labels_after_contact or ())
    back = sph.final_label == 1
    touched = sph.first_contact_s is not None
    why = named_before_contact_reason(r)
    if why and not switched:
        reason = "the label does not switch to 2 around contact: " + why
    else:
        reason = "" if touched else "the arm does not touch the sphere"
    return Finding(
        "Figure 7, sphere: label 1, switches to label 2 around contact, back to 1 as it rolls away",
        f"labels over time {''.join(map(str, sph.label_track))}; "
        + (f"contact at {sph.first_contact_s} s" if touched else "no contact"),
        verdict(switched and back and sph.start_label == 1, bool(back and touched)),
        reason,
    )


def finding_roundness_dip(r: Results) -> Finding:
    """Figure 7, sphere: the roundness prediction dips from ~0.87 towards ~0.71 after contact."""
    sph = r.meaning.figure7.with_roundness["sphere"]
    before, dip = sph.roundness_prediction_before_contact, sph.roundness_prediction_min_after_contact
    paper = "Figure 7, sphere: roundness prediction dips from ~0.87 towards ~0.71 after contact"
    if before is None or dip is None:
        touched = sph.first_contact_s is not None
        return Finding(
            paper,
            "contact at the first reading" if touched else "no contact",
            verdict(False),
            "the hand touches the sphere at the first reading: no prediction was made before contact"
            if touched
            else "in this run the analysis controller's arm does not reach the sphere (no touch reading), "
            "so there is no contact to react to",
        )
    return Finding(
        paper,
        f"before contact {before:.2f}, lowest after contact {dip:.2f}",
        verdict(is_dip(before, dip)),
    )


def finding_reach(r: Results) -> Finding:
    """Figure 7 (no word input): the arm reaches and touches the object at about 3 s."""
    g = r.generalization
    touched = np.array(g.touched["noling"])
    by = {n: g.touched_by_object["noling"][n] for n in TRAINING_OBJECTS if n in g.touched_by_object["noling"]}
    a = r.meaning.analysis_controller
    return Finding(
        "Figure 7 (no word input): the arm reaches and touches the object (at about 3 s)",
        f"the hand touched the object in {r.intervals()['touch_noling'].text(0, percent=True)} of NoLing "
        "trials ("
        + ", ".join(f"{n} {_pct(np.mean(v))}" for n, v in by.items())
        + f"); analysis controller {a}: "
        + ", ".join(f"{n} {_pct(v[a])}" for n, v in by.items()),
        verdict(bool(touched.mean() >= 0.9), bool(touched.mean() >= 0.5)),
        ""
        if touched.mean() >= 0.9
        else "in the open loop the network's shoulder output often settles before the arm reaches "
        "the object; the word outputs are right anyway, since the object is named before contact "
        "(docs/meaning.md, 'Reaching in the open loop')",
    )


def probe_reason(probe: ProbeRun, cycle: float) -> str:
    """Why a probe got its label: when, against the first contact, its final label appeared
    (``cycle``: the world's sensorimotor cycle, s)."""
    track = probe.label_track
    if not track:
        return ""
    k = len(track) - 1
    while k > 0 and track[k - 1] == track[-1]:
        k -= 1
    since, contact = cycle * k, probe.first_contact_s
    if contact is not None and since > contact:
        return f"label {track[-1]} from t = {since:.1f} s, after the first contact at {contact:.1f} s"
    if contact is None:
        how = f"label {track[-1]} from t = {since:.1f} s; the arm never touches the probe"
    else:
        how = f"label {track[-1]} from t = {since:.1f} s, before the first contact at {contact:.1f} s"
    return how + ": the probe is named by how it looks, not by how it moves (docs/meaning.md)"


def finding_probe(r: Results, name: str) -> Finding:
    """Figure 8: probe ``name`` gets the paper's label."""
    paper_label = PAPER_PROBE_LABELS[name]
    probe, stat = r.meaning.probes[name], r.meaning.probe_statistics[name]
    got, rate = probe.label, stat.rates[paper_label - 1]
    one_label = len({r.meaning.probes[n].label for n in PAPER_PROBE_LABELS}) == 1
    if got == paper_label and rate > 0.5:
        reason = (
            f"every probe gets label {got}, so this match says nothing about meaning" if one_label else ""
        )
    else:
        reason = probe_reason(probe, r.settings.world.cycle)
    return Finding(
        f"Figure 8, {name}: label {paper_label}",
        f"analysis controller: label {got}; all controllers: label {paper_label} in "
        f"{_pct(rate)} of {sum(stat.counts)} trials"
        + (
            f" ({r.intervals()[f'probe.{name}'].text(0, percent=True)})"
            if f"probe.{name}" in r.intervals()
            else ""
        ),
        verdict(got == paper_label and rate > 0.5 and not one_label, got == paper_label or rate > 0.5),
        reason,
    )


def compare_with_paper(r: Results) -> list[Finding]:
    """Each of the paper's findings next to ours, with a verdict and the measured reason."""
    rows = [
        finding_epochs(r),
        finding_ling_noling(r),
        finding_position_size(r),
        finding_speed_and_position(r),
        finding_sphere_labels(r),
        finding_roundness_dip(r),
    ]
    if r.generalization.touched:
        rows.append(finding_reach(r))
    return rows + [finding_probe(r, name) for name in PAPER_PROBE_LABELS]
