"""Notebook 04, what the words mean: label tracks, static cues, the variant run, the meaning map."""

from __future__ import annotations

from functools import partial

import ipywidgets as widgets
import numpy as np

from icubwords_lib.base.errors import InputError
from icubwords_lib.course.ch00_question import training_trials
from icubwords_lib.course.ch03_open_loop import open_loop_run, plot_open_loop
from icubwords_lib.course.display import (
    PicturedInteractive,
    call_safely,
    figure_png,
    not_yet,
    own_work,
    plt,
    short,
    show_and_close,
    text_table,
    verdict,
)
from icubwords_lib.course.runs import VARIANT_DIR, CourseRun
from icubwords_lib.experiments.analysis import (
    MAP_ANGLES_DEG,
    MAP_MASSES_KG,
    label_name,
    map_object,
    word_runs,
)
from icubwords_lib.experiments.battery import CONDITIONS
from icubwords_lib.experiments.open_loop import OpenLoopTrial
from icubwords_lib.experiments.protocol import PaperReading
from icubwords_lib.experiments.results import MeaningMap, Results
from icubwords_lib.findings.judge import FINDINGS
from icubwords_lib.findings.sweep import read_sweep_cells
from icubwords_lib.reports import plots_world
from icubwords_lib.sim.objects import PROBE_OBJECTS, TRAINING_OBJECTS
from icubwords_lib.sim.recording import Trial
from icubwords_lib.sim.world import DEFAULT_SETTINGS, WorldSettings


def label_tracks_text(runs: dict) -> str:
    """Per run: first contact (s), the label at every cycle as a string of digits, the final label."""
    lines = []
    for name, run in runs.items():
        k = run.trial.first_contact
        fc = "never" if k is None else f"{run.trial.t[k]:.1f} s"
        track = "".join(map(str, run.label_track))
        lines.append(f"{name:<17} contact {fc:>6}  labels {track}  final {run.label}")
    return "\n".join(lines)


def hidden_report(results: Results) -> str:
    """The hidden-state numbers of the results: explained variance and separation before/after contact."""
    h = results.meaning.hidden_states
    ev = h.explained_variance
    return "\n".join(
        [
            f"variance explained by PC1, PC2: {100 * ev[0]:.0f} %, {100 * ev[1]:.0f} %",
            f"first contact (cycle) sphere, box, cylinder: {list(h.first_contact)}",
            f"largest smallest-distance between objects before first contact: "
            f"{h.separation_before_contact:.3f}",
            f"largest smallest-distance between objects from first contact on:  "
            f"{h.separation_after_contact:.3f}",
        ]
    )


def static_cues_text(results: Results) -> str:
    """What tells the training objects apart at t = 0, before the arm moves: neck tilt and roundness."""
    cues, fixation = results.static_cues, results.settings.world.fixation
    columns = [
        ("object", "<9"),
        ("neck tilt", ">10.3f"),
        ("roundness", ">10.3f"),
        (f"   (t = 0, {fixation} fixation)", "<"),
    ]
    rows = [[name, cues.neck_tilt[name], cues.roundness[name], ""] for name in TRAINING_OBJECTS]
    return text_table(columns, rows) + f"\nspread of the tilt (max - min): {cues.tilt_spread:.3f}"


def touch_table(results: Results) -> str:
    """How often the hand touched the object in the open-loop battery (%), per condition and object.

    The mean over the controllers, and the analysis controller's own rate.
    """
    g = results.generalization
    a = results.meaning.analysis_controller
    columns = [("condition", "<9"), ("all", ">6")] + [(n, ">10") for n in TRAINING_OBJECTS]
    columns.append((f"   controller {a}", "<"))
    rows = []
    for c, rates in g.touched.items():
        by = g.touched_by_object[c]
        own = "   " + " ".join(f"{n} {100 * by[n][a]:.0f}%" for n in TRAINING_OBJECTS)
        rows.append(
            [
                c,
                f"{100 * np.mean(rates):.0f}%",
                *(f"{100 * np.mean(by[n]):.0f}%" for n in TRAINING_OBJECTS),
                own,
            ]
        )
    return text_table(columns, rows)


def fixation_comparison_text(run: CourseRun, variant: Results | None) -> str:
    """The default run next to a variant run (e.g. base fixation): training, battery, reach, labels."""
    if variant is None:
        return (
            f"no variant run found in {run.folder / VARIANT_DIR}; make it with\n"
            f"  python -m icubwords_lib reproduce --fixation base --out {run.folder / VARIANT_DIR}"
        )
    return runs_comparison_text([run.results, variant])


def runs_comparison_text(runs: list[Results]) -> str:
    """Runs side by side, one column each: reading, training, battery, reach, labels, probes; every
    score over controllers with its 95 % interval in brackets (:meth:`Results.intervals`)."""

    def column(r: Results) -> list[str]:
        eps, conv = r.training.epochs, r.training.converged
        m, iv = r.meaning, r.intervals()
        w = r.settings.world
        return [
            w.fixation,
            f"{w.eye_fov_deg:g} deg, {w.eye_width}x{w.eye_height}",
            r.settings.reading.noling_word,
            f"{r.static_cues.tilt_spread:.3f}",
            f"{int(conv.sum())}/{len(eps)}, {eps.min()}-{eps.max()}",
            *(iv[c].text(0, percent=True) for c in CONDITIONS),
            iv["touch_noling"].text(0, percent=True),
            str(m.analysis_controller),
            *("".join(map(str, m.figure7.without_roundness[n].label_track)) for n in TRAINING_OBJECTS),
            *(
                f"{m.probes[n].label} (all: the paper's label in {iv[f'probe.{n}'].text(0, percent=True)})"
                for n in ("rolling-cylinder", "sliding-cylinder", "fixed-box")
            ),
        ]

    names = [
        "fixation",
        "eye camera",
        "no-word runs: word input",
        "tilt spread at t = 0",
        "training: fit, epochs",
        "Ling",
        "NoLing",
        "position",
        "size",
        "NoLing: hand touched",
        "analysis controller",
        *(f"Fig. 7, no roundness, {n}" for n in TRAINING_OBJECTS),
        *(f"Fig. 8, {n} (paper {v})" for n, v in (("rolling", 1), ("sliding", 2), ("fixed box", 3))),
    ]
    columns = [column(r) for r in runs]
    widths = [max(len(x) for x in c) + 2 for c in columns]
    return "\n".join(
        f"{n:<30} " + "".join(f"{c[i]:<{w}}" for c, w in zip(columns, widths, strict=True)).rstrip()
        for i, n in enumerate(names)
    )


#: The findings :func:`sweep_text` shows (names of :data:`~icubwords_lib.findings.judge.FINDINGS`), in its
#: column order, with the column's short title (the table leaves out |Ling - NoLing|, which follows).
SWEEP_COLUMNS: tuple[tuple[str, str], ...] = (
    ("ling", "Ling"),
    ("noling", "NoLg"),
    ("touch_noling", "touch"),
    ("named_before_contact", "named"),
    ("switch_after_contact", "switch"),
    ("probes", "probes"),
    ("roundness_dip", "dip"),
)


def reading_in_words(reading: PaperReading) -> str:
    """A reading of the protocol in plain words, e.g. ``eye on where it stands, no word input, the
    paper's sequences``."""
    eye = {"desk": "where it stands", "centroid": "its centre", "base": "its lowest row"}[reading.fixation]
    word = "no word input" if reading.noling_word == "zero" else "its own word fed back"
    words = [f"eye on {eye}", word]
    words.append("+ word-less copies" if reading.wordless_training else "the paper's sequences")
    if reading.input_noise:
        words.append(f"+ noise {reading.input_noise:g}")
    if reading.variant:
        words.append(f"+ {reading.variant}")
    return ", ".join(words)


def sweep_text(run: CourseRun, short: bool = False) -> str:
    """The sweep of readings stored beside the run (``sweep/sweep.json``): every reading's scores, closest
    to the paper first, and the rule's choice; or how to make it. ``short``: only the default, the
    runner-up and the closest overall, each named in plain words (:func:`reading_in_words`)."""
    path = run.folder / "sweep" / "sweep.json"
    if not path.is_file():
        return f"no sweep in {path.parent}; make it with: python -m icubwords_lib sweep --out {path.parent}"
    try:
        cells, choice = read_sweep_cells(path)
    except InputError as exc:
        return str(exc)
    head = f"{'reading':<34} " + " ".join(f"{t:>6}" for _, t in SWEEP_COLUMNS) + "  distance [95 % interval]"
    lines = [head]
    if short:
        wanted = [choice.get(k) for k in ("default", "runner_up", "closest_overall")]
        cells = [c for c in cells if c.reading.cell_id in wanted]
    for c in sorted(cells, key=lambda c: c.distance.value):
        v = c.scores.values()
        mark = " *" if c.reading.beyond_paper else ""
        d = c.intervals.get("distance")
        dist = f"{c.distance.value:.3f}" + (f" [{d.low:.3f}, {d.high:.3f}]" if d else "")
        lines.append(
            f"{c.reading.cell_id + mark:<34} "
            + " ".join("     -" if v[k] is None else f"{v[k]:6.2f}" for k, _ in SWEEP_COLUMNS)
            + f"  {dist}"
        )
        if short:
            lines.append(f"  ({reading_in_words(c.reading)})")
    tied = choice.get("tied", [])
    paper = {f.name: f.paper for f in FINDINGS}
    paper_values = ", ".join(f"{paper[k]:.2g}" for k, _ in SWEEP_COLUMNS)
    lines += [
        "(* adds to the paper's protocol: word-less training copies, input noise or a variant; "
        f"the paper's values: {paper_values}, distance 0)",
        f"default by the rule fixed before the sweep: {choice.get('default')}; "
        f"runner-up {choice.get('runner_up')}; closest overall {choice.get('closest_overall')}",
    ]
    if len(tied) > 1:
        lines.append(
            f"tied with the closest (overlapping distance intervals), so the text decided: {', '.join(tied)}"
        )
    return "\n".join(lines)


def meaning_map_text(result: MeaningMap) -> str:
    """The meaning map as text grids (rows: mass, heaviest first; columns: axis angle).

    The labels, and how far the object moved (cm): a label can only follow the object's
    behaviour where the object was pushed at all.
    """
    head = f"{'mass (kg)':>10} | " + " ".join(f"{a:>4g}" for a in result.angles_deg) + "  <- angle (deg)"
    lines = ["labels:", head]
    for m, row in reversed(list(zip(result.masses_kg, result.labels, strict=True))):
        lines.append(f"{m:>10g} | " + " ".join(f"{v:>4d}" for v in row))
    lines += ["moved (cm):", head]
    for m, row in reversed(list(zip(result.masses_kg, result.moved_m, strict=True))):
        lines.append(f"{m:>10g} | " + " ".join(f"{100 * v:>4.1f}" for v in row))
    return "\n".join(lines)


def map_run(
    params: dict[str, np.ndarray],
    angle_deg: float = 0.0,
    mass: float = 0.2,
    world: WorldSettings = DEFAULT_SETTINGS,
    word_feedback: bool = True,
) -> OpenLoopTrial:
    """The lying cylinder at ``angle_deg`` and ``mass`` kg, no word input (cached open-loop run)."""

    obj = map_object(float(angle_deg), float(mass))
    return open_loop_run(params, obj, word_on=False, world=world, word_feedback=word_feedback)


def map_view(
    params: dict[str, np.ndarray],
    angle_deg: float = 0.0,
    mass: float = 0.2,
    world: WorldSettings = DEFAULT_SETTINGS,
    word_feedback: bool = True,
) -> plt.Figure:
    """The meaning-map widget's picture: word outputs over time, title with label and distance moved."""

    run = map_run(params, angle_deg, mass, world, word_feedback)
    moved = float(run.trial.displacement[-1])
    title = f"lying cylinder, axis {angle_deg:g} deg, {mass:g} kg, moved {moved:.2f} m"
    fig = plot_open_loop(run, title)
    fig.suptitle(label_name(run.label), fontsize=10)
    fig.tight_layout()
    return fig


def _map_callback(
    params: dict[str, np.ndarray], world: WorldSettings, word_feedback: bool, angle_deg: float, mass: float
) -> None:
    """Widget callback: display :func:`map_view` once (in the widget's output) and close it.

    (:func:`~.display.show_and_close` says why it must be closed.)
    """
    show_and_close(map_view(params, angle_deg, mass, world, word_feedback))


def make_map_widget(
    params: dict[str, np.ndarray], world: WorldSettings = DEFAULT_SETTINGS, word_feedback: bool = True
) -> PicturedInteractive:
    """An ipywidgets panel sweeping the lying cylinder's axis angle and mass; shows the label."""

    callback = partial(_map_callback, params, world, word_feedback)
    callback.__name__ = _map_callback.__name__  # interactive checks the call by the function's name
    panel = PicturedInteractive(
        callback,
        angle_deg=widgets.SelectionSlider(
            options=list(MAP_ANGLES_DEG), value=0.0, description="angle (deg)", continuous_update=False
        ),
        mass=widgets.SelectionSlider(
            options=list(MAP_MASSES_KG),  # the meaning map's grid
            value=0.2,
            description="mass (kg)",
            continuous_update=False,
        ),
    )
    panel.fallback_png = figure_png(
        map_view(params, world=world, word_feedback=word_feedback, **panel.kwargs)
    )
    return panel


def check_label_track(fn: object, runs: dict) -> bool:
    """Exercise 4.2: ``fn(run)`` must return the label (1-3) at every cycle, as a list of ints
    (``OpenLoopTrial.label_track`` is not the student's own work)."""
    if not callable(fn):
        return verdict(False, "", "define a function labels_over_time(run) returning a list of ints")
    if not own_work(fn, (vars(OpenLoopTrial)["label_track"], label_tracks_text)):
        return False
    for name, run in runs.items():
        ok, got = call_safely(fn, run)
        if not ok:
            return not_yet("4.2", f"for the {name}: {got}")
        want = run.label_track
        try:
            mine = [int(v) for v in got]
        except (TypeError, ValueError):
            return not_yet("4.2", f"for the {name}: got {short(got)}, wanted a list of {len(want)} ints")
        if mine != want:
            if len(mine) != len(want):
                return not_yet("4.2", f"for the {name}: got {len(mine)} labels, wanted {len(want)}")
            k = next(i for i, (a, b) in enumerate(zip(mine, want, strict=True)) if a != b)
            return not_yet(
                "4.2", f"for the {name}, first at cycle {k}: got label {mine[k]}, wanted {want[k]}"
            )
    first = next(iter(runs))
    return verdict(True, f"{first}: {''.join(map(str, runs[first].label_track))}", "")


def touching_controller(run: CourseRun) -> int:
    """A controller whose hand touches every training object in both Figure 7 runs (NoLing, with and
    without the roundness input), in the run's world.

    Figure 7 asks when the label appears relative to the first contact, so it needs a controller that
    makes contact. Candidates are tried in the order of their smallest NoLing battery touch rate over
    sphere, box and cylinder (highest first; ties: the higher NoLing success, then the lower index);
    the first whose six Figure 7 runs all touch is returned, else the first candidate. The paper's
    analysis controller (the best in the position and size tests) may never touch some object.
    """
    results = run.results
    by = results.generalization.touched_by_object["noling"]
    rates = results.generalization.rates["noling"]
    order = sorted(range(len(rates)), key=lambda r: (-min(by[o][r] for o in TRAINING_OBJECTS), -rates[r], r))
    for r in order:
        if all(
            trial.trial.first_contact is not None
            for roundness in (True, False)
            for trial in word_runs(
                run.controllers[r],
                roundness_input=roundness,
                settings=run.world,
                word_feedback=run.word_feedback,
            ).values()
        ):
            return r
    return order[0]


def touching_text(results: Results, controller: int) -> str:
    """One line: how often ``controller``'s hand touched each training object in the NoLing battery."""
    by = results.generalization.touched_by_object["noling"]
    parts = ", ".join(f"{o} {100 * by[o][controller]:.0f} %" for o in TRAINING_OBJECTS)
    return f"controller {controller}: the hand touched the object in NoLing runs: {parts}"


def probe_trials(world: WorldSettings = DEFAULT_SETTINGS) -> list[Trial]:
    """The scripted reach for the three probes (rolling cylinder, sliding cylinder, fixed box) in
    ``world``, with pictures at Figure 3's cycles: what each does when pushed."""
    return training_trials(
        frames=True, frame_cycles=plots_world.FIGURE3_CYCLES, objects=PROBE_OBJECTS, world=world
    )
