"""The paper's findings next to ours: ``REPRODUCTION.md``.

One function per finding of the paper (``finding_*``), each taking the typed
:class:`~icubwords_lib.results.Results` and returning a :class:`Finding`: what the
paper says, what we measured, a verdict ("reproduced", "partly", "not reproduced")
and the measured reason when it is not reproduced. :func:`compare_with_paper` runs
them all; :func:`reproduction_report` writes them as a Markdown table. The rules a run is
judged by (the roundness dip, named before contact) are the sweep's, in
:mod:`icubwords_lib.findings`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .analysis import spearman
from .cue_conflict import CUE_UNITS as CUE_ORDER
from .findings import is_dip, label_before_contact
from .objects import PAPER_PROBE_LABELS, TRAINING_OBJECTS
from .readings import grid
from .results import Generalization, LabelRun, ProbeRun, Results
from .training import PAPER_EPOCHS_FASTEST, PAPER_EPOCHS_SLOWEST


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


def named_before_contact(r: Results) -> str:
    """Why the objects cannot be named by their dynamics, if the analysis controller names every
    training object before contact without word and roundness (:func:`icubwords_lib.findings.
    named_before_contact`, on its Figure 7 runs), else ""."""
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
    why = named_before_contact(r)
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


def probe_reason(probe: ProbeRun) -> str:
    """Why a probe got its label: when, against the first contact, its final label appeared."""
    track = probe.label_track
    if not track:
        return ""
    k = len(track) - 1
    while k > 0 and track[k - 1] == track[-1]:
        k -= 1
    since, contact = 0.5 * k, probe.first_contact_s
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
        reason = probe_reason(probe)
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


#: What each score of :meth:`Results.intervals` counts, in the report's words.
SCORE_TEXT: dict[str, str] = {
    "ling": "success, word given (Ling)",
    "noling": "success, no word (NoLing)",
    "position": "success, NoLing, position varied by +-10 cm",
    "size": "success, NoLing, size varied by +-20 %",
    "ling_noling_difference": "abs(Ling - NoLing)",
    "touch_noling": "NoLing trials in which the hand touches",
    "fits": "controllers fitting every training output within 0.1",
    "epochs": "epochs to the stop (mean)",
}


def interval_lines(r: Results) -> list[str]:
    """The section of every score of the run with its 95 % interval over controllers."""
    rows = []
    for name, iv in r.intervals().items():
        if name.startswith("probe."):
            probe = name.split(".", 1)[1]
            what = f"{probe} runs given the paper's label {PAPER_PROBE_LABELS[probe]} (Figure 8)"
        else:
            what = SCORE_TEXT.get(name, name)
        value = iv.text(0) if name == "epochs" else iv.text(1, percent=True)
        rows.append(f"| {what} | {value} |")
    n = len(r.training.replications)
    return [
        f"## Every score with its 95 % interval over the {n} controllers",
        "",
        "Two runs whose intervals overlap do not differ (`compare`).",
        "",
        "| score | ours [95 % interval] |",
        "|---|---|",
        *rows,
        "",
    ]


def run_reading_id(r: Results) -> str | None:
    """The id of the sweep's reading this run was made in (e.g. ``centroid-given-noise0-feedback``),
    or None when its settings are not one of the sweep's readings."""
    s = r.settings
    wanted = (s.world.fixation, s.noling_word, s.wordless_training, float(s.input_noise))
    for reading in grid():
        if (reading.fixation, reading.noling_word, reading.wordless_training, reading.input_noise) == wanted:
            return reading.cell_id
    return None


def reading_lines(r: Results, sweep: dict | None = None) -> list[str]:
    """The reading of the protocol the run was made in, and (when given) the sweep's choice."""
    s, w = r.settings, r.settings.world
    lines = [
        "## The reading of the protocol",
        "",
        f"Fixation `{w.fixation}`; eye camera {w.eye_fov_deg:g} degrees, "
        f"{w.eye_width} x {w.eye_height} pixels; "
        f"word input of the runs without a word `{s.noling_word}`; word-less training copies "
        f"`{str(s.wordless_training).lower()}`; training input noise {s.input_noise:g} "
        "(`docs/sweep.md` names each setting and the sentence of the paper it reads).",
        "",
    ]
    if sweep:
        choice = sweep.get("choice", {})
        d_default = choice.get("default_distance", float("nan"))
        d_closest = choice.get("closest_overall_distance", float("nan"))
        lines += [
            f"The sweep of readings (`sweep/sweep.md`, the map `sweep/sweep_map.png`): "
            f"{len(sweep.get('cells', []))} readings x the paper's findings. By the rule of `docs/sweep.md` "
            f"the default is `{choice.get('default')}` (distance {d_default:.3f}), the runner-up "
            f"`{choice.get('runner_up')}`, the closest overall `{choice.get('closest_overall')}` "
            f"(distance {d_closest:.3f}).",
            "",
        ]
        this = run_reading_id(r)
        if this is not None and choice.get("default") not in (None, this):
            lines += [
                f"**This run's reading, `{this}`, is not the default the rule now picks** "
                f'(`{choice.get("default")}`; `docs/sweep.md`, "The rule with intervals").',
                "",
            ]
    return lines


#: The chance level of a label (three words): a share whose interval lies above it is more than chance.
CHANCE = 1.0 / 3.0


def cue_conflict_lines(r: Results) -> list[str]:
    """The cue-conflict section: each probe's paper label with and without roundness (intervals over
    controllers), which units' swaps change the labels, and what that says (empty before the stage)."""
    cue = r.cue_conflict
    if cue is None:
        return []
    sc = cue.scores
    probes = [n for n in PAPER_PROBE_LABELS if f"label.{n}.clean" in sc]
    lines = [
        "## What the network listens to: the probes with and without the look (cue conflict)",
        "",
        "Each controller runs each probe once with nothing changed (roundness in the input, no word: the",
        "paper's probe condition), once with the roundness unit reading 0 (no look) and once with it",
        "reading the behaviour twin's trace (the look of the object that behaves the same way: rolling",
        "cylinder - sphere, sliding cylinder - box, fixed box - cylinder); `icubwords_lib/cue_conflict.py`,",
        "figure `fig_cue_conflict.png`. Shares of controllers giving the paper's label, with 95 % intervals",
        "over the controllers; chance is 1/3.",
        "",
        "| probe | paper's label | with roundness (the paper's condition) | without roundness "
        "| with the twin's look |",
        "|---|---|---|---|---|",
    ]
    for n in probes:
        cells = [
            sc[f"label.{n}.{k}"].text() if f"label.{n}.{k}" in sc else "-" for k in ("clean", "zero", "twin")
        ]
        lines.append(f"| {n} | {PAPER_PROBE_LABELS[n]} | " + " | ".join(cells) + " |")

    def above(kind: str) -> list[str]:
        return [n for n in probes if f"label.{n}.{kind}" in sc and sc[f"label.{n}.{kind}"].low > CHANCE]

    with_look, without = above("clean"), above("zero")
    lines += [
        "",
        f"With roundness, {len(with_look)} of {len(probes)} probes get the paper's label above chance "
        f"(the interval's lower end above 1/3){': ' + ', '.join(with_look) if with_look else ''}; "
        f"without roundness, {len(without)} of {len(probes)}{': ' + ', '.join(without) if without else ''}.",
        "",
        "| input unit | label changed when it reads the twin's trace | when it reads 0 |",
        "|---|---|---|",
    ]
    units = sorted({k.split(".")[1] for k in sc if k.startswith("changed.")}, key=CUE_ORDER.index)
    for u in units:
        cells = [sc[f"changed.{u}.{d}"].text() if f"changed.{u}.{d}" in sc else "-" for d in ("twin", "zero")]
        lines.append(f"| {u} | " + " | ".join(cells) + " |")
    counts = {u: sum(u in d for d in cue.decides) for u in units}
    ranked = ", ".join(f"{u} {counts[u]}" for u in sorted(units, key=lambda u: -counts[u]) if counts[u])
    lines += [
        "",
        f"The unit whose swap changes a controller's labels most often, counted over the {len(cue.decides)} "
        f"controllers (ties count for each): {ranked or 'none changes any label'}.",
        "",
    ]
    return lines


def reproduction_report(r: Results, sweep: dict | None = None) -> str:
    """REPRODUCTION.md: the paper's findings next to ours, each with a verdict; the run's reading and,
    when ``sweep`` (a ``sweep.json`` document) is given, the sweep's choice."""
    lines = ["# Reproduction report", ""]
    if r.quick:
        lines += ["**QUICK RUN** (reduced trials, capped epochs): a first look, not the reproduction.", ""]
    lines += [
        "Marocco, Cangelosi, Fischer & Belpaeme (2010), reproduced by `python -m icubwords_lib reproduce`.",
        "Every number below was measured by that run (`results.json`); the differences are explained in",
        "`docs/training_decisions.md`, the module docstrings and the notebooks.",
        "",
        "| the paper | ours | verdict | reason |",
        "|---|---|---|---|",
    ]
    lines += [f"| {f.finding} | {f.ours} | {f.verdict} | {f.reason} |" for f in compare_with_paper(r)]
    lines += [
        "",
        "Every percentage in brackets is a 95 % interval over the controllers (a percentile bootstrap that",
        "resamples controllers, not runs: `icubwords_lib/intervals.py`).",
        "",
        *interval_lines(r),
        *reading_lines(r, sweep),
        *cue_conflict_lines(r),
    ]
    rates = r.generalization.rates
    lines += [
        "",
        "## Success per condition and replication (%)",
        "",
        "| rep | epochs | Ling | NoLing | position | size |",
        "|---|---|---|---|---|---|",
    ]
    for i, rep in enumerate(r.training.replications):
        cells = " | ".join(f"{100 * rates[c][i]:.0f}" for c in ("ling", "noling", "position", "size"))
        lines.append(f"| {i} | {rep.epochs} | {cells} |")
    lines += [
        "",
        f"Analysis controller (best in the position and size tests): {r.meaning.analysis_controller}.",
        "",
    ]
    lines += ["## Stage times (s)", ""] + [f"- {k}: {v}" for k, v in r.timings.items()] + [""]
    return "\n".join(lines)
