"""The stages of a reproduction (:data:`STAGES`): what each computes into the run folder, the
files it writes and the key of its settings and inputs (:mod:`icubwords_lib.base.stage_cache`).

Each stage is a top-level function of a :class:`Run` (the folder, the settings, the workers):

1. ``record``: the training set (``training_set.npz``) and Figures 3 and 4;
2. ``train``: the replications (``controllers.npz``; ten unless said) and Figure 5;
3. ``test``: the 4 x 100-trial open-loop battery (``battery.json``) and Figure 6; with more
   than one worker its trials start while the controllers train (:mod:`.early_runs`);
4. ``meaning``: Figures 7 and 8, the probes for all controllers, the meaning map
   and the hidden-state trajectories (``probes.json`` and their figures; :mod:`.meaning_stage`);
5. ``cue``: the cue-conflict test of every controller (``cue_conflict.json``), its figure
   and Figure 7 with roundness in the input, per controller.

:mod:`icubwords_lib.runs.pipeline` runs them in order, reusing the finished ones.
"""

from __future__ import annotations

import contextlib
import dataclasses
from collections.abc import Callable
from dataclasses import asdict, dataclass
from functools import cached_property
from pathlib import Path

from icubwords_lib import __version__
from icubwords_lib.base.fileio import save_json
from icubwords_lib.base.progress import progress_bar
from icubwords_lib.base.stage_cache import arrays_digest
from icubwords_lib.experiments import analysis, battery
from icubwords_lib.experiments.cue_conflict import (
    CueConflictSettings,
    cue_conflict_scores,
    cue_conflict_summary,
    run_cue_conflict,
)
from icubwords_lib.experiments.early_runs import EarlyRuns, early_runs
from icubwords_lib.experiments.reproduce_settings import ReproduceSettings
from icubwords_lib.experiments.results import CueConflict, Generalization
from icubwords_lib.learning.files import load_controller_list, load_training_set, save_controllers
from icubwords_lib.learning.training import TrainingResult, TrainingSettings, train_replications
from icubwords_lib.reports import plots_cue_conflict, plots_experiments, plots_training, plots_world
from icubwords_lib.runs.meaning_stage import meaning_stage
from icubwords_lib.sim.objects import PROBE_OBJECTS
from icubwords_lib.sim.recording import (
    REACH_END,
    REACH_SPEED,
    record_training_set,
    run_trial,
    save_training_set,
)
from icubwords_lib.sim.world import WorldSettings


@dataclass
class Run:
    """One reproduction run into ``out``: its settings and what the finished stages wrote."""

    out: Path
    settings: ReproduceSettings
    workers: int
    show_progress: bool
    #: the battery trials started while the controllers train (train and test stages, > 1 worker)
    early: EarlyRuns | None = None
    #: what holds the pool of ``early`` open until the test stage has ended
    #: (:func:`icubwords_lib.runs.pipeline.reproduce`)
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
    def test(self) -> battery.BatterySettings:
        """The battery's settings."""
        return self.settings.battery

    @cached_property
    def controllers(self) -> tuple[list[dict], TrainingResult]:
        """The trained controllers (one parameter dict each) and the training result."""
        return load_controller_list(self.out / "controllers.npz")

    @cached_property
    def generalization(self) -> Generalization:
        """The battery's results (``battery.json``)."""
        return Generalization.from_battery_summary(battery.load_battery_summary(self.out / "battery.json"))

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
        "data": arrays_digest(run.out / "training_set.npz"),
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
        "controllers": arrays_digest(run.out / "controllers.npz"),
        "test": asdict(run.test),
        "world": run.world.to_json(),
    }


def do_test(run: Run) -> None:
    """Run the open-loop battery; draw Figure 6."""
    controllers, _ = run.controllers
    total = len(battery.CONDITIONS) * len(controllers) * run.test.trials
    with progress_bar(total, "open-loop trials", disable=not run.show_progress) as bar:
        outcomes = battery.run_battery(
            controllers,
            run.test,
            workers=run.workers,
            settings=run.world,
            progress=bar.update,
            early=run.early,
        )
    summary = battery.battery_summary(outcomes)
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
