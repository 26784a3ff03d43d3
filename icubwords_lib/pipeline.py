"""The whole reproduction as restartable stages: ``python -m icubwords_lib reproduce``.

:data:`STAGES` is the table of stages, run in order, each a top-level function writing
its outputs atomically into the output folder, followed by a marker
``.stage-NAME.json`` holding the key of its settings and inputs:

1. ``record``: the training set (``training_set.npz``) and Figures 3 and 4;
2. ``train``: the replications (``controllers.npz``; ten unless said) and Figure 5;
3. ``test``: the 4 x 100-trial open-loop battery (``battery.json``) and Figure 6; with more
   than one worker its trials start while the controllers train (:mod:`.early_runs`);
4. ``meaning``: Figures 7 and 8, the probes for all controllers, the meaning map
   and the hidden-state trajectories (``probes.json`` and their figures);
5. ``cue``: the cue-conflict test of every controller (``cue_conflict.json``), its figure
   and Figure 7 with roundness in the input, per controller.

Then the report, always rewritten: ``results.json`` (a
:class:`~icubwords_lib.results.Results`) and ``REPRODUCTION.md``
(:mod:`icubwords_lib.report`).

A stage whose marker matches its key and whose outputs exist is reused; an
interrupted stage leaves no marker (and no half-written file), so the next run
redoes exactly that stage. ``force=True`` recomputes everything. ``quick=True``
runs a reduced version (fewer trials, capped epochs) and says so in every output.
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import sys
from collections.abc import Callable
from dataclasses import asdict, dataclass
from functools import cached_property
from pathlib import Path

from . import (
    __version__,
    analysis,
    experiments,
    plots_cue_conflict,
    plots_experiments,
    plots_training,
    plots_world,
)
from .checks import check_type, check_workers
from .cue_conflict import CueConflictSettings, cue_conflict_scores, cue_conflict_summary, run_cue_conflict
from .early_runs import EarlyRuns, early_runs
from .errors import InputError
from .fileio import ensure_writable_dir, read_json, save_json, save_text
from .objects import PROBE_OBJECTS, TRAINING_OBJECTS
from .progress import progress_bar
from .recording import REACH_END, REACH_SPEED, record_training_set, run_trial, save_training_set
from .report import reproduction_report
from .results import (
    CueConflict,
    Figure7,
    Generalization,
    Meaning,
    MeaningMap,
    ProbeCounts,
    ReproduceSettings,
    Results,
    TrainingSummary,
    read_results_file,
)
from .run_folder import (  # noqa: F401 - re-exported: pipeline.Stages, pipeline.damage, ... (run_folder)
    MAX_STAGE_SECONDS,
    PNG_END,
    PNG_START,
    Stages,
    _file_digest,
    _key,
    _read_marker,
    damage,
    guard_run_files,
    holds_full_run,
    holds_run,
    marker_problem,
)
from .training import TrainingResult, TrainingSettings, train_replications
from .training_files import load_controller_list, load_training_set, save_controllers
from .world import DEFAULT_SETTINGS as DEFAULT_WORLD
from .world import WorldSettings

__all__ = [
    "STAGES",
    "ReproduceSettings",
    "StageState",
    "stage_states",
    "Stages",
    "meaning_stage",
    "reproduce",
    "results_settings",
    "results_world",
]


# --------------------------------------------------------------------------- the meaning analysis
def meaning_stage(
    controllers: list[dict],
    analysis_controller: int,
    out: Path,
    trials: int,
    test: experiments.BatterySettings | None = None,
    workers: int = 1,
    show_progress: bool = True,
    quick: bool = False,
    map_grid: tuple | None = None,
    world: WorldSettings = DEFAULT_WORLD,
) -> Meaning:
    """Figures 7 and 8, probe statistics, meaning map and hidden states into ``out``; return their numbers.

    ``trials`` probe trials per probe and controller; every trial runs in the world ``world``.
    """
    test = test or experiments.BatterySettings()
    params = controllers[analysis_controller]
    fb = test.noling_word_feedback  # the word input of every no-word run
    with_r = analysis.word_runs(params, TRAINING_OBJECTS, True, world, fb)
    without_r = analysis.word_runs(params, TRAINING_OBJECTS, False, world, fb)
    plots_experiments.figure7(with_r, without_r, out / "fig7_word_outputs.png", analysis_controller)
    probes = analysis.probe_runs(params, settings=world, word_feedback=fb)
    plots_experiments.figure8(probes, out / "fig8_probes.png", analysis_controller)
    total = len(PROBE_OBJECTS) * len(controllers) * trials
    with progress_bar(total, "probe trials", disable=not show_progress) as bar:
        stats = analysis.probe_statistics(
            controllers, trials, test, workers=workers, settings=world, progress=bar.update
        )
    quick_grid = ((0.0, 45.0, 90.0), (0.2, 3.0, 40.0))
    angles, masses = map_grid or (quick_grid if quick else (analysis.MAP_ANGLES_DEG, analysis.MAP_MASSES_KG))
    with progress_bar(len(angles) * len(masses), "meaning map", disable=not show_progress) as bar:
        mmap = MeaningMap.from_json(
            analysis.meaning_map(
                params, angles, masses, workers=workers, settings=world, progress=bar.update, word_feedback=fb
            )
        )
    plots_experiments.meaning_map_figure(mmap, out / "fig_meaning_map.png")
    hidden = analysis.hidden_trajectories(params, settings=world, word_feedback=fb)
    plots_experiments.hidden_figure(hidden, out / "fig_hidden_pca.png")
    return Meaning(
        analysis_controller=analysis_controller,
        figure7=Figure7(
            {n: analysis.label_run(r) for n, r in with_r.items()},
            {n: analysis.label_run(r) for n, r in without_r.items()},
        ),
        probes={n: analysis.probe_run(r) for n, r in probes.items()},
        probe_statistics={n: ProbeCounts.from_json(s) for n, s in stats.items()},
        meaning_map=mmap,
        hidden_states=analysis.hidden_states_summary(hidden),
    )


def results_settings(folder: Path, if_damaged: ReproduceSettings | None = None) -> ReproduceSettings:
    """The settings a results folder was made with (its ``results.json``), as a full run; the default
    full run when the folder has none.

    So that a folder made in another world or protocol (``reproduce --fixation base``,
    ``--reading ID``) is reused as it is, not recomputed in the default one. A damaged
    ``results.json`` raises :class:`InputError` naming it (its run could be replaced by one in
    another world), unless ``if_damaged`` gives the settings to use then.
    """
    if not isinstance(folder, (str, os.PathLike)) or not str(folder).strip():
        raise InputError(f"results folder {folder!r} is not a folder name; give a path")
    path = Path(folder) / "results.json"
    if not path.exists():
        return ReproduceSettings()
    try:
        data = read_json(path, "results")
        if not isinstance(data, dict) or not isinstance(data.get("settings"), dict):
            raise InputError(f"results file {str(path)!r} has no object 'settings'")
        return ReproduceSettings.from_json(data["settings"]).full()
    except (InputError, KeyError, TypeError, AttributeError) as exc:
        if if_damaged is not None:
            return if_damaged
        raise InputError(
            f"{exc if isinstance(exc, InputError) else f'results file {str(path)!r} is damaged ({exc})'}; "
            "it names the world of that folder's run: repair or delete it, or give --fixation or --reading"
        ) from None


def results_world(folder: Path, if_damaged: WorldSettings | None = None) -> WorldSettings:
    """The world of :func:`results_settings` (``if_damaged``: the world to use for a damaged file)."""
    fallback = None if if_damaged is None else ReproduceSettings(world=if_damaged)
    return results_settings(folder, fallback).world


# --------------------------------------------------------------------------- the stages
@dataclass
class Run:
    """One reproduction run into ``out``: its settings and what the finished stages wrote."""

    out: Path
    settings: ReproduceSettings
    workers: int
    show_progress: bool
    #: the battery trials started while the controllers train (train and test stages, > 1 worker)
    early: EarlyRuns | None = None
    #: what holds the pool of ``early`` open until the test stage has ended (:func:`reproduce`)
    pools: contextlib.ExitStack | None = None

    @property
    def tag(self) -> dict:
        """Part of every stage key: the library's version (a change of code bumps it) and quick."""
        return {"version": __version__, "quick": self.settings.quick}

    @property
    def world(self) -> WorldSettings:
        """The simulated world of every stage."""
        return self.settings.world

    @property
    def train_settings(self) -> TrainingSettings:
        """The training recipe of the run's settings."""
        return self.settings.training

    @property
    def test(self) -> experiments.BatterySettings:
        """The battery's settings."""
        return self.settings.battery

    @cached_property
    def controllers(self) -> tuple[list[dict], TrainingResult]:
        """The trained controllers (one parameter dict each) and the training result."""
        return load_controller_list(self.out / "controllers.npz")

    @cached_property
    def generalization(self) -> Generalization:
        """The battery's results (``battery.json``)."""
        return Generalization.from_battery_summary(
            experiments.load_battery_summary(self.out / "battery.json")
        )

    @property
    def analysis_controller(self) -> int:
        """The controller best in the generalisation tests."""
        return analysis.best_in_generalisation(self.generalization.rates)


def record_key(run: Run) -> dict:
    """The world's settings and the scripted reach."""
    return {**run.tag, "world": run.world.to_json(), "reach": [REACH_SPEED, REACH_END]}


def do_record(run: Run) -> None:
    """Record the training set; draw Figures 4 and 3."""
    ts, trials = record_training_set(run.world)
    save_training_set(run.out / "training_set.npz", ts, run.world)
    plots_world.figure4(trials, run.out / "fig4_sensors.png")
    size = (160, 120) if run.settings.quick else (320, 240)
    shown = plots_world.FIGURE3_CYCLES  # pictures only where Figure 3 shows them
    pictured = [
        run_trial(n, frames=True, frame_size=size, settings=run.world, frame_cycles=shown)
        for n in ("sphere", "box")
    ]
    plots_world.figure3(pictured, path=run.out / "fig3_reach_strip.png")


def train_key(run: Run) -> dict:
    """The training set's digest, the recipe, the replications and the seed."""
    return {
        **run.tag,
        "data": _file_digest(run.out / "training_set.npz"),
        "train": run.train_settings.key(),
        "reps": run.settings.replications,
        "seed": run.settings.seed,
    }


def do_train(run: Run) -> None:
    """Train the replications; draw Figure 5."""
    ts = load_training_set(run.out / "training_set.npz")
    settings = run.train_settings
    with progress_bar(settings.max_epochs, "training", disable=not run.show_progress, unit="epoch") as bar:

        def prog(epoch, e, done):
            bar.n = epoch
            bar.set_postfix_str(f"done {int(done.sum())}/{done.size}", refresh=False)
            bar.refresh()

        # each controller's battery trials start as soon as it stops (EarlyRuns), on the other cores
        if run.pools is not None:
            run.early = run.pools.enter_context(early_runs(run.workers, run.test, run.world))
        on_done = run.early.submit if run.early is not None else None
        result = train_replications(
            ts, run.settings.replications, run.settings.seed, settings, progress=prog, on_done=on_done
        )
    save_controllers(run.out / "controllers.npz", result)
    title = "Figure 5 (QUICK RUN: epochs capped)" if run.settings.quick else None
    plots_training.plot_figure5(result, run.out / "fig5_training.png", title=title)


def battery_key(run: Run) -> dict:
    """The controllers' digest, the battery's settings and the world."""
    return {
        **run.tag,
        "controllers": _file_digest(run.out / "controllers.npz"),
        "test": asdict(run.test),
        "world": run.world.to_json(),
    }


def do_test(run: Run) -> None:
    """Run the open-loop battery; draw Figure 6."""
    controllers, _ = run.controllers
    total = len(experiments.CONDITIONS) * len(controllers) * run.test.trials
    with progress_bar(total, "open-loop trials", disable=not run.show_progress) as bar:
        battery = experiments.run_battery(
            controllers,
            run.test,
            workers=run.workers,
            settings=run.world,
            progress=bar.update,
            early=run.early,
        )
    summary = experiments.battery_summary(battery)
    summary["quick"] = run.settings.quick
    save_json(run.out / "battery.json", summary)
    plots_experiments.figure6_of(
        Generalization.from_battery_summary(summary), run.out / "fig6_generalization.png", run.settings.quick
    )


def meaning_key(run: Run) -> dict:
    """The battery's key, the probe trials and the analysis controller."""
    return {
        **battery_key(run),
        "probe_trials": run.settings.probe_trials,
        "analysis": run.analysis_controller,
    }


def do_meaning(run: Run) -> None:
    """The meaning analysis of the analysis controller, the probes of every controller."""
    result = meaning_stage(
        run.controllers[0],
        run.analysis_controller,
        run.out,
        run.settings.probe_trials,
        run.test,
        run.workers,
        run.show_progress,
        quick=run.settings.quick,
        world=run.world,
    )
    save_json(run.out / "probes.json", {**result.to_json(), "quick": run.settings.quick})


def cue_settings(run: Run) -> CueConflictSettings:
    """The cue-conflict test of a run: every probe and training object, every sensory unit, the
    behaviour twin's trace and 0, one run per controller and swap, the run's word input of no-word
    runs (a quick run: the probes, roundness and touch only)."""
    if run.settings.quick:
        return CueConflictSettings(
            objects=PROBE_OBJECTS, units=("roundness", "touch"), word_feedback=run.test.noling_word_feedback
        )
    return CueConflictSettings(word_feedback=run.test.noling_word_feedback)


def cue_key(run: Run) -> dict:
    """The meaning stage's key and the cue-conflict settings."""
    return {**meaning_key(run), "cue": dataclasses.asdict(cue_settings(run))}


def do_cue(run: Run) -> None:
    """The cue-conflict test of every controller (which input decides the label); its figure and
    Figure 7 with roundness in the input, per controller."""
    controllers, _ = run.controllers
    settings = cue_settings(run)
    names = {*settings.objects} | {
        d for n in settings.objects for donor in settings.donors if (d := settings.donor_object(n, donor))
    }
    per_controller = settings.trials * (
        len(names) + len(settings.objects) * len(settings.units) * len(settings.donors)
    )
    with progress_bar(
        per_controller * len(controllers), "cue-conflict runs", disable=not run.show_progress
    ) as bar:
        result = run_cue_conflict(controllers, settings, run.world, run.workers, progress=bar.update)
    summary = cue_conflict_summary(result)
    scores = CueConflict(
        cue_conflict_scores(result), tuple(tuple(c["decides"]) for c in summary["per_controller"])
    )
    save_json(
        run.out / "cue_conflict.json",
        {**scores.to_json(), "result": result.to_json(), "quick": run.settings.quick},
    )
    plots_cue_conflict.cue_conflict_figure(result, run.out / "fig_cue_conflict.png")
    plots_cue_conflict.figure7_with_roundness(result, run.out / "fig7_roundness.png")


@dataclass(frozen=True)
class Stage:
    """One stage: its name, the files it writes, the key of its inputs, and the function that runs it."""

    name: str
    outputs: tuple[str, ...]
    key: Callable[[Run], dict]
    run: Callable[[Run], None]


STAGES: tuple[Stage, ...] = (
    Stage("record", ("training_set.npz", "fig4_sensors.png", "fig3_reach_strip.png"), record_key, do_record),
    Stage("train", ("controllers.npz", "fig5_training.png"), train_key, do_train),
    Stage("test", ("battery.json", "fig6_generalization.png"), battery_key, do_test),
    Stage(
        "meaning",
        (
            "probes.json",
            "fig7_word_outputs.png",
            "fig8_probes.png",
            "fig_meaning_map.png",
            "fig_hidden_pca.png",
        ),
        meaning_key,
        do_meaning,
    ),
    Stage("cue", ("cue_conflict.json", "fig_cue_conflict.png", "fig7_roundness.png"), cue_key, do_cue),
)
#: The files each stage writes, by stage name.
STAGE_OUTPUTS: dict[str, tuple[str, ...]] = {stage.name: tuple(stage.outputs) for stage in STAGES}


@dataclass(frozen=True)
class StageState:
    """Whether one stage of a folder is finished for some settings (:func:`stage_states`)."""

    name: str
    #: None when the stage is up to date (it would be reused), else why it would run
    problem: str | None
    #: how long the stage took when it last ran in this folder (its marker, if of the same kind,
    #: quick or full), or None
    seconds: float | None
    #: True when the folder holds this stage made with other settings (another key): running it
    #: would replace a run made otherwise
    replaces: bool = False


def stage_states(out: str | Path, settings: ReproduceSettings) -> list[StageState]:
    """What :func:`reproduce` would reuse and what it would run in ``out`` for ``settings``, in stage
    order, without running or writing anything.

    A stage is up to date when its marker holds the key of these settings and its outputs are
    whole (as :class:`Stages` decides); a stage after one that is not is "redone after" it, since its
    key depends on the earlier stage's outputs.
    """
    out = Path(out)
    run = Run(out, settings, 1, False)
    states: list[StageState] = []
    first_stale: str | None = None
    for stage in STAGES:
        marker = _read_marker(out / f".stage-{stage.name}.json")
        same_kind = marker is not None and bool(marker.get("quick", False)) == settings.quick
        seconds = float(marker["seconds"]) if marker is not None and same_kind else None
        if first_stale is not None:
            states.append(StageState(stage.name, f"redone after {first_stale}", seconds))
            continue
        problem: str | None
        replaces = False
        if marker is None:
            exists = (out / f".stage-{stage.name}.json").exists()
            problem = "its stage marker is damaged" if exists else "it has not run here"
        else:
            try:
                key = _key(stage.key(run))
            except (InputError, OSError) as exc:
                key, problem = None, f"an earlier output cannot be read ({exc})"
            if key is not None:
                if marker.get("key") != key:
                    problem = "it was made with other settings or by another version of the library"
                    replaces = True
                else:
                    problem = next((d for d in (damage(out / o) for o in stage.outputs) if d), None)
        if problem is not None:
            first_stale = stage.name
        states.append(StageState(stage.name, problem, seconds, replaces))
    return states


def build_results(run: Run, timings: dict[str, float]) -> Results:
    """The typed ``results.json`` of a run whose stages have all finished."""
    _, training = run.controllers
    return Results(
        settings=run.settings,
        version=__version__,
        training=TrainingSummary(training.settings, tuple(training.summary_rows())),
        generalization=run.generalization,
        static_cues=analysis.static_cues(load_training_set(run.out / "training_set.npz")),
        meaning=read_results_file(Meaning, run.out / "probes.json", "probes"),
        timings={**timings, "total": round(sum(timings.values()), 2)},
        cue_conflict=read_results_file(CueConflict, run.out / "cue_conflict.json", "cue conflict"),
    )


def _sweep_of(out: Path) -> dict | None:
    """The sweep stored beside a run (``out/sweep/sweep.json``); None when absent or unreadable."""
    path = out / "sweep" / "sweep.json"
    if not path.is_file():
        return None
    try:
        data = read_json(path, "sweep")
    except InputError:
        return None
    return data if isinstance(data, dict) else None


def rewrite_report(out: str | Path) -> Results:
    """Rewrite ``results.json`` and ``REPRODUCTION.md`` of a finished run from its stored results.

    Nothing is recomputed: the results are read from ``out/results.json`` and written again
    by the current code (so a new derived part, such as the intervals, or a new way of judging
    the findings appears in the committed runs without retraining). Raises :class:`InputError`
    naming the file when the folder holds no readable results.
    """
    out = Path(out)
    results = read_results_file(Results, out / "results.json", "results")
    order = [stage.name for stage in STAGES] + ["total"]  # the stages' order (the JSON file sorts its keys)
    timings = {k: results.timings[k] for k in order if k in results.timings}
    results = dataclasses.replace(results, timings={**timings, **results.timings})
    save_json(out / "results.json", results.to_json(), keep_same=True)
    save_text(out / "REPRODUCTION.md", reproduction_report(results, _sweep_of(out)), keep_same=True)
    return results


def reproduce(
    out: str | Path = "figures",
    settings: ReproduceSettings | None = None,
    workers: int | None = None,
    force: bool = False,
    show_progress: bool = True,
    log: Callable[[str], None] | None = None,
) -> Results:
    """Run (or resume) every stage of :data:`STAGES` into ``out``; write and return the results.

    ``settings``: None is the full run, ``ReproduceSettings()``.
    """
    settings = ReproduceSettings() if settings is None else settings
    check_type(
        settings, "settings", ReproduceSettings, "a ReproduceSettings (ReproduceSettings().reduced(): quick)"
    )
    if settings.quick and not force and holds_full_run(Path(out)):
        raise InputError(
            f"{str(out)!r} holds a full run, and a quick run would replace it; "
            "give another folder (reproduce --quick alone uses runs/quick), or --force"
        )
    if not force and (Path(out) / "results.json").is_file():
        stored = results_settings(Path(out), if_damaged=settings)
        if stored.full() != settings.full():
            raise InputError(
                f"{str(out)!r} holds a run of {stored.describe()}; this command asks for "
                f"{settings.describe()}: give --force to replace it, or --out another folder"
            )
    out = ensure_writable_dir(out)
    run = Run(out, settings, check_workers(workers), show_progress)
    log = log or (lambda s: print(s, file=sys.stderr))
    stages = Stages(out, force, log, quick=settings.quick)
    with contextlib.ExitStack() as run.pools:  # a training that runs opens one pool for it and the battery
        for stage in STAGES:
            stages.run(stage.name, stage.key(run), list(stage.outputs), lambda stage=stage: stage.run(run))
            if stage.name == "test":
                run.pools.close()
                run.early = None
    run.pools = None
    results = build_results(run, stages.timings)
    # an up-to-date report is left as it is (the notebooks call this on the committed figures/)
    save_json(out / "results.json", results.to_json(), keep_same=True)
    save_text(out / "REPRODUCTION.md", reproduction_report(results, _sweep_of(out)), keep_same=True)
    log(f"wrote {out / 'results.json'} and {out / 'REPRODUCTION.md'}")
    return results
