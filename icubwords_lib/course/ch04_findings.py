"""Notebook 04's findings: the verdict, the look against the behaviour (and its widget), the
closest reading's weaknesses, and the exercises on the cue-conflict runs (4.1 and 4.3).

Everything here is computed from the stored results of a run (``results.json``,
``cue_conflict.json``, the sweep files), never from a report's text.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from functools import partial

import ipywidgets as widgets
import numpy as np

from icubwords_lib.base.errors import InputError
from icubwords_lib.base.fileio import read_json
from icubwords_lib.course.ch03_open_loop import _params_key, plot_open_loop
from icubwords_lib.course.display import (
    PicturedInteractive,
    call_safely,
    figure_png,
    first_difference,
    matches,
    not_yet,
    own_work,
    plt,
    short,
    show_and_close,
    text_table,
    verdict,
)
from icubwords_lib.course.runs import CourseRun
from icubwords_lib.experiments.analysis import label_name
from icubwords_lib.experiments.cue_conflict import (
    BEHAVIOUR_TWINS,
    TWIN,
    ZERO,
    CueConflictResult,
    CueConflictRun,
    CueConflictSettings,
    expected_label,
    swapped_trial,
)
from icubwords_lib.experiments.open_loop import OpenLoopTrial, RunRecord
from icubwords_lib.experiments.results import Results
from icubwords_lib.findings.judge import label_before_contact, named_before_contact
from icubwords_lib.findings.scores import label_counts
from icubwords_lib.findings.sweep import read_sweep_cells
from icubwords_lib.learning.network import N_WORDS
from icubwords_lib.reports.plots_experiments import probe_table_text
from icubwords_lib.sim.objects import PAPER_PROBE_LABELS, PROBE_OBJECTS, TRAINING_OBJECTS
from icubwords_lib.sim.world import DEFAULT_SETTINGS, SENSOR_NAMES, WorldSettings


def verdict_text(results: Results) -> str:
    """The verdict table of ``REPRODUCTION.md``: each finding of the paper, ours beside it, the verdict."""
    from icubwords_lib.findings.judge import compare_with_paper

    findings = compare_with_paper(results)
    width = max(len(f.verdict) for f in findings)
    lines = []
    for f in findings:
        lines += [f"{f.verdict:<{width}}  the paper: {f.finding}", f"{'':<{width}}  this run:  {f.ours}"]
    return "\n".join(lines)


def look_and_behaviour_text(results: Results) -> str:
    """The probes with and without the look (the cue-conflict stage): for each probe the share of
    controllers that give the paper's label with roundness in the input, without it, and with the
    look of the object that behaves the same, each with its 95 % interval over the controllers;
    or how to make the stage when the run has none."""
    cue = results.cue_conflict
    if cue is None:
        return "this run has no cue-conflict stage; run: python -m icubwords_lib reproduce --out FOLDER"
    sc = cue.scores
    rows = []
    for probe in PROBE_OBJECTS:
        cells = [
            sc[k].text() if (k := f"label.{probe}.{kind}") in sc else "-"
            for kind in ("clean", "zero", "twin")
        ]
        rows.append((probe, str(PAPER_PROBE_LABELS[probe]), *cells))
    table = text_table(
        (
            ("probe", "<17"),
            ("paper", ">6"),
            ("with roundness", ">20"),
            ("without roundness", ">20"),
            ("twin's look", ">20"),
        ),
        rows,
    )
    above = {
        kind: [p for p in PROBE_OBJECTS if (k := f"label.{p}.{kind}") in sc and sc[k].low > 1 / 3]
        for kind in ("clean", "zero")
    }
    return (
        f"{table}\nshare of the {len(cue.decides)} controllers giving the paper's label [95 % interval]; "
        f"chance 1/3\nabove chance with roundness: {', '.join(above['clean']) or 'none'}; "
        f"without roundness: {', '.join(above['zero']) or 'none'}"
    )


def eyes_open_text(run: CourseRun) -> str:
    """The readings of ``docs/eyes_open.md`` stored beside the run (``eyes_open/sweep.json``): each
    probe's share of runs with the paper's label, with and without roundness, with intervals, and
    whether the reading meets the target (every probe above 1/3 with roundness); or how to make them."""
    path = run.folder / "eyes_open" / "sweep.json"
    if not path.is_file():
        return f"no eyes-open runs in {path.parent}; docs/eyes_open.md gives the command"
    try:
        cells, _ = read_sweep_cells(path)
    except InputError as exc:
        return str(exc)
    rows = []
    for c in cells:
        iv = c.intervals
        with_look = [iv[f"probe.{p}"] for p in PROBE_OBJECTS]
        without = [iv[f"probe_no_roundness.{p}"] for p in PROBE_OBJECTS]
        meets = "yes" if all(v.low > 1 / 3 for v in with_look) else "no"
        rows.append(
            (
                c.reading.variant or "(base)",
                *(f"{v.value:.2f} [{v.low:.2f}, {v.high:.2f}]" for v in with_look),
                *(f"{v.value:.2f}" for v in without),
                meets,
            )
        )
    columns = [("variant", "<14")]
    columns += [(f"{p[:7]} look", ">19") for p in PROBE_OBJECTS]
    columns += [(f"{p[:7]} no look", ">16") for p in PROBE_OBJECTS]
    return text_table((*columns, ("target met", ">11")), rows) + (
        "\nshare of the probe's runs with the paper's label [95 % interval over controllers]; "
        "target: every probe's lower end above 1/3 with the look"
    )


def cue_conflict_runs(run: CourseRun) -> CueConflictResult | None:
    """Every run of the cue-conflict stage stored in the run's folder (``cue_conflict.json``): the
    clean runs (each object, each controller, no word, roundness in the input, with the label and
    the touch sensor at every cycle) and the swapped ones; None when the run has no such stage."""
    path = run.folder / "cue_conflict.json"
    if not path.is_file():
        return None
    data = read_json(path, "cue-conflict results")
    if not isinstance(data, dict) or "result" not in data:
        raise InputError(f"{path} holds no cue-conflict runs (no 'result'); run the cue stage again")
    return CueConflictResult.from_json(data["result"])


def clean_labels(cue: CueConflictResult, name: str) -> list[int]:
    """The label (1-3) each controller gives ``name`` at the end of its clean cue-conflict run."""
    return [cue.clean_label(name, c) for c in range(cue.n_controllers)]


def label_shares(labels: Sequence[int]) -> tuple[float, float, float]:
    """The share (in [0, 1]) of labels 1, 2 and 3 among ``labels``; InputError for no labels."""
    values = np.asarray(labels, dtype=int)
    if values.size == 0 or np.any((values < 1) | (values > N_WORDS)):
        raise InputError(f"labels must be 1, 2 or 3, at least one; got {list(labels)!r}")
    counts = np.bincount(values - 1, minlength=N_WORDS)
    return tuple(float(c) / values.size for c in counts)  # type: ignore[return-value]


#: Exercise 4.1's own cases besides the fixed box's labels: other lengths, labels that never occur.


#: Exercise 4.1's own cases besides the fixed box's labels: other lengths, labels that never occur.
SHARE_CASES: tuple[tuple[int, ...], ...] = ((1, 1, 2, 3), (3,), (2, 2, 2, 2, 2, 1))


def check_label_shares(fn: object, cue: CueConflictResult | None) -> bool:
    """Exercise 4.1 (your task): ``fn(labels)`` must return the shares of labels 1, 2 and 3 (three
    fractions), for the fixed box's labels over every controller of ``cue`` (the closest reading's
    cue-conflict runs) and :data:`SHARE_CASES` (:func:`label_shares` is not the student's own work)."""
    if not callable(fn):
        return verdict(False, "", "define a function label_shares(labels) returning three shares")
    if not own_work(fn, (label_shares, label_counts, probe_table_text)):
        return False
    if cue is None:
        return verdict(False, "", "this run has no cue-conflict runs (cue_runs is None)")
    fixed = clean_labels(cue, "fixed-box")
    cases = [(f"the fixed box's labels over {len(fixed)} controllers", fixed)]
    cases += [(f"labels {list(c)}", list(c)) for c in SHARE_CASES]
    for i, (name, labels) in enumerate(cases):
        what = f"case {i + 1} of {len(cases)} ({name})"
        ok, got = call_safely(fn, list(labels))
        if not ok:
            return not_yet("4.1", f"{what}: {got}")
        want = np.array(label_shares(labels))
        if not matches(got, want):
            differs = first_difference(got, want, where=lambda idx: f"the share of label {idx[0] + 1}")
            return not_yet("4.1", f"{what}: {differs}")
    shares = label_shares(fixed)
    paper = expected_label("fixed-box")
    return verdict(
        True,
        f"with roundness in the input the fixed box gets label 1, 2, 3 from "
        f"{', '.join(f'{100 * v:.0f} %' for v in shares)} of the controllers; the paper's label is {paper}",
        "",
    )


def _run_record(run: CueConflictRun) -> RunRecord:
    """A clean cue-conflict run as the findings see it
    (:class:`~icubwords_lib.experiments.open_loop.RunRecord`)."""
    touched = np.flatnonzero(np.asarray(run.touch, dtype=int) > 0)
    return RunRecord(
        "cue-clean",
        run.controller,
        run.trial,
        run.object_name,
        None,
        tuple(run.cycle_labels),
        int(touched[0]) if touched.size else None,
        False,
        tuple(run.roundness_prediction),
    )


def named_before_contact_count(runs: Sequence[CueConflictRun]) -> int:
    """How many of ``runs`` (clean cue-conflict runs) already give the paper's label
    (:func:`~icubwords_lib.experiments.cue_conflict.expected_label`) with the last output before the first
    contact (:func:`~icubwords_lib.findings.judge.label_before_contact`: the last output when the hand never
    touches; none, so not named, when it touches at the first cycle)."""
    count = 0
    for run in runs:
        record = _run_record(run)
        count += label_before_contact(record.labels, record.first_contact) == expected_label(run.object_name)
    return count


def training_object_runs(cue: CueConflictResult) -> list[CueConflictRun]:
    """The clean cue-conflict runs of the three training objects, every controller."""
    return [r for r in cue.clean if r.object_name in TRAINING_OBJECTS]


#: What answers exercise 4.3 in the library: an answer that uses it is not the student's own work.


#: What answers exercise 4.3 in the library: an answer that uses it is not the student's own work.
NAMED_LIBRARY: tuple[object, ...] = (
    named_before_contact_count,
    _run_record,
    named_before_contact,
    label_before_contact,
)


def check_named_before_contact(fn: object, cue: CueConflictResult | None) -> bool:
    """Exercise 4.3 (your task): ``fn(runs)`` must count the clean runs named before contact (the
    label before the first touch is already the paper's), for the training objects' runs of ``cue``,
    the probes' and a few runs with the touch moved (first cycle, never, last cycle)."""
    if not callable(fn):
        return verdict(False, "", "define a function count_named_before_contact(runs) returning an int")
    if not own_work(fn, NAMED_LIBRARY):
        return False
    if cue is None:
        return verdict(False, "", "this run has no cue-conflict runs (cue_runs is None)")
    train = training_object_runs(cue)
    probes = [r for r in cue.clean if r.object_name in PROBE_OBJECTS]
    first = train[0]
    n = len(first.touch)
    moved = [
        dataclasses.replace(first, touch=tuple(int(k == 0) for k in range(n))),
        dataclasses.replace(first, touch=(0,) * n),
        dataclasses.replace(first, touch=tuple(int(k == n - 1) for k in range(n))),
    ]
    cases = [
        (f"the training objects' {len(train)} runs", train),
        (f"the probes' {len(probes)} runs", probes),
        (f"one {first.object_name} run touched only at cycle 0, never, only at the last cycle", moved),
    ]
    for i, (name, runs) in enumerate(cases):
        what = f"case {i + 1} of {len(cases)} ({name})"
        ok, got = call_safely(fn, list(runs))
        if not ok:
            return not_yet("4.3", f"{what}: {got}")
        want = named_before_contact_count(runs)
        if isinstance(got, bool) or not isinstance(got, int | np.integer) or int(got) != want:
            return not_yet("4.3", f"{what}: got {short(got)}, wanted {want}")
    count = named_before_contact_count(train)
    return verdict(
        True,
        f"{count} of the {len(train)} runs of the training objects are named before the hand touches; "
        f"in the paper the label appears at contact (right before it only by chance, 1 in 3)",
        "",
    )


def label_changes(track: Sequence[int]) -> int:
    """How often the label changes from one cycle to the next in a label track."""
    return sum(a != b for a, b in zip(track, track[1:], strict=False))


def closest_weaknesses_text(closest: CourseRun, cue: CueConflictResult | None) -> str:
    """What the closest reading does not bring back, measured in its stored run: how many controllers
    meet the stop rule, Ling success, its analysis controller's probe labels with roundness, every
    controller's probe labels with roundness (the clean runs of ``cue``), and how often the labels
    of its Figure 7 runs change (the paper's Figure 7: twice for the sphere, once for the box and the
    cylinder)."""
    r = closest.results
    conv = r.training.converged
    by_fit = r.training.settings.stop == "fit"
    rule = "every output within 0.1" if by_fit else f"rule {r.training.settings.stop!r}"
    cap = r.training.settings.max_epochs
    stopped = "" if conv.all() else f"; {int((~conv).sum())} ran to the cap of {cap:,} epochs"
    if not by_fit:
        fits = sum(rep.fits() for rep in r.training.replications)
        stopped += f"; {fits} of {len(conv)} fit every output within 0.1"
    a = r.meaning.analysis_controller
    own = {p: r.meaning.probes[p].label for p in PROBE_OBJECTS}
    right = sum(own[p] == PAPER_PROBE_LABELS[p] for p in PROBE_OBJECTS)
    lines = [
        f"training: {int(conv.sum())} of {len(conv)} controllers meet the stop rule ({rule}){stopped}",
        f"word given (Ling): success {r.intervals()['ling'].text(0, percent=True)} (the paper: 100 %)",
        f"analysis controller {a}, roundness in the input: "
        + ", ".join(f"{p} label {own[p]}" for p in PROBE_OBJECTS)
        + f": the paper's label for {right} of {len(PROBE_OBJECTS)} probes",
    ]
    if cue is not None:
        n = cue.n_controllers
        counts = {p: clean_labels(cue, p).count(PAPER_PROBE_LABELS[p]) for p in PROBE_OBJECTS}
        lines.append(
            f"all {n} controllers, roundness in the input: the paper's label for "
            + ", ".join(f"{p} {counts[p]} of {n}" for p in PROBE_OBJECTS)
        )
    f7 = r.meaning.figure7
    for kind, runs in (("with", f7.with_roundness), ("without", f7.without_roundness)):
        names = [n for n in TRAINING_OBJECTS if n in runs] + [n for n in runs if n not in TRAINING_OBJECTS]
        changes = ", ".join(f"{n} {label_changes(runs[n].label_track)}" for n in names)
        lines.append(
            f"Figure 7 (controller {a}, no word), {kind} roundness, label changes in 15 s: {changes}"
        )
    lines.append(
        "(the paper's Figure 7: the sphere's label changes twice, the box's and the cylinder's once)"
    )
    return "\n".join(lines)


#: What the roundness input reads in the cue-conflict widget: the option's label, and the donor of
#: :mod:`icubwords_lib.experiments.cue_conflict` (None: nothing swapped).
CUE_SWAPS: dict[str, str | None] = {"its own look": None, "0 (no look)": ZERO, "the twin's look": TWIN}

_SWAP_CACHE: dict[tuple, OpenLoopTrial] = {}


def cue_swap_run(
    params: dict[str, np.ndarray],
    name: str,
    controller: int,
    swap: str | None = None,
    world: WorldSettings = DEFAULT_SETTINGS,
    word_feedback: bool = True,
) -> OpenLoopTrial:
    """One run of the cue-conflict test (cached): ``name`` with no word and roundness in the input,
    at the offset the test gives trial 0 of ``controller`` (:class:`CueConflictSettings` defaults),
    the roundness input reading what ``swap`` says: None its own, :data:`ZERO` 0 at every cycle,
    :data:`TWIN` what the same controller reads in its own run of the object that behaves the same
    (:data:`BEHAVIOUR_TWINS`). The same run as the stage's, so its label is the figure's."""
    if swap not in (None, ZERO, TWIN):
        raise InputError(f"swap {swap!r} is not allowed; give None, {ZERO!r} or {TWIN!r}")
    settings = CueConflictSettings()
    key = (_params_key(params), name, int(controller), swap, world, bool(word_feedback))
    if key in _SWAP_CACHE:
        return _SWAP_CACHE[key]
    where = {"world": world, "word_feedback": bool(word_feedback)}
    offset = settings.offset(name, int(controller), 0)
    if swap is None:
        run = swapped_trial(params, name, offset=offset, **where)
    else:
        trace = np.zeros(settings.cycles)
        if swap == TWIN:
            twin = BEHAVIOUR_TWINS[name]
            read = swapped_trial(params, twin, offset=settings.offset(twin, int(controller), 0), **where)
            trace = read.inputs[:, SENSOR_NAMES.index("roundness")]
        run = swapped_trial(params, name, "roundness", trace, offset, **where)
    if len(_SWAP_CACHE) > 64:
        _SWAP_CACHE.clear()
    _SWAP_CACHE[key] = run
    return run


def cue_swap_view(
    controllers: Sequence[dict[str, np.ndarray]],
    controller: int = 0,
    name: str = "fixed-box",
    swap: str = "its own look",
    world: WorldSettings = DEFAULT_SETTINGS,
    word_feedback: bool = True,
) -> plt.Figure:
    """The cue-conflict widget's picture: :func:`~.ch03_open_loop.plot_open_loop` of
    :func:`cue_swap_run` (``swap`` is a label of :data:`CUE_SWAPS`), titled with what was swapped."""
    if swap not in CUE_SWAPS:
        raise InputError(f"swap {swap!r} is not allowed; give one of {', '.join(map(repr, CUE_SWAPS))}")
    run = cue_swap_run(controllers[int(controller)], name, controller, CUE_SWAPS[swap], world, word_feedback)
    twin = f" ({BEHAVIOUR_TWINS[name]}'s)" if CUE_SWAPS[swap] == TWIN else ""
    fig = plot_open_loop(run, f"controller {controller}, {name}, roundness reads {swap}{twin}")
    fig.suptitle(f"{label_name(run.label)}; the paper's label: {expected_label(name)}", fontsize=10)
    fig.tight_layout()
    return fig


def _cue_swap_callback(
    controllers: Sequence[dict[str, np.ndarray]],
    world: WorldSettings,
    word_feedback: bool,
    controller: int,
    name: str,
    swap: str,
) -> None:
    """Widget callback: display :func:`cue_swap_view` once (in the widget's output) and close it."""
    show_and_close(cue_swap_view(controllers, controller, name, swap, world, word_feedback))


def make_cue_conflict_widget(
    controllers: Sequence[dict[str, np.ndarray]],
    world: WorldSettings = DEFAULT_SETTINGS,
    word_feedback: bool = True,
    controller: int = 0,
) -> PicturedInteractive:
    """An ipywidgets panel: a controller, an object and what its roundness input reads (its own look,
    0, the behaviour twin's look) -> the run of the cue-conflict test, word outputs and arm."""
    callback = partial(_cue_swap_callback, controllers, world, word_feedback)
    callback.__name__ = _cue_swap_callback.__name__  # interactive checks the call by the function's name
    panel = PicturedInteractive(
        callback,
        controller=widgets.Dropdown(
            options=list(range(len(controllers))), value=int(controller), description="controller"
        ),
        name=widgets.Dropdown(
            options=list(PROBE_OBJECTS + TRAINING_OBJECTS), value="fixed-box", description="object"
        ),
        swap=widgets.Dropdown(options=list(CUE_SWAPS), value="its own look", description="roundness reads"),
    )
    panel.fallback_png = figure_png(
        cue_swap_view(controllers, **panel.kwargs, world=world, word_feedback=word_feedback)
    )
    return panel
