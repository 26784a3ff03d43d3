"""The paper's findings next to ours: ``REPRODUCTION.md``.

Only renders: each row is a verdict of :func:`icubwords_lib.findings.judge.compare_with_paper` (what the
paper says, what we measured, "reproduced", "partly" or "not reproduced", and the measured reason);
:func:`reproduction_report` writes them as a Markdown table, with every score's interval, the
reading of the protocol, the sweep's choice and the cue-conflict test.
"""

from __future__ import annotations

from icubwords_lib.experiments.cue_conflict import CUE_UNITS as CUE_ORDER
from icubwords_lib.experiments.protocol import grid
from icubwords_lib.experiments.results import Results
from icubwords_lib.findings.judge import compare_with_paper
from icubwords_lib.sim.objects import PAPER_PROBE_LABELS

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
    reading = r.settings.reading
    return reading.cell_id if reading in grid() else None


def reading_lines(r: Results, sweep: dict | None = None) -> list[str]:
    """The reading of the protocol the run was made in, and (when given) the sweep's choice."""
    s, w = r.settings.reading, r.settings.world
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
        "cylinder - sphere, sliding cylinder - box, fixed box - cylinder); "
        "`icubwords_lib/experiments/cue_conflict.py`,",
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
        "resamples controllers, not runs: `icubwords_lib/base/intervals.py`).",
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
