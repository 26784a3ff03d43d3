"""The whole reproduction as restartable stages: ``python -m icubwords_lib reproduce``.

:func:`reproduce` runs the stages of :data:`icubwords_lib.runs.stages.STAGES` (record, train,
test, meaning, cue) in order, each writing its outputs atomically into the output folder,
followed by its marker holding the key of its settings and inputs
(:mod:`icubwords_lib.base.stage_cache`).

Then the report, always rewritten: ``results.json`` (a
:class:`~icubwords_lib.experiments.results.Results`) and ``REPRODUCTION.md``
(:mod:`icubwords_lib.reports.report`).

A stage whose marker matches its key and whose outputs exist is reused; an
interrupted stage leaves no marker (and no half-written file), so the next run
redoes exactly that stage. ``force=True`` recomputes everything. ``quick=True``
runs a reduced version (fewer trials, capped epochs) and says so in every output.
"""

from __future__ import annotations

import contextlib
import dataclasses
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from icubwords_lib import __version__
from icubwords_lib.base.checks import check_type, check_workers
from icubwords_lib.base.errors import InputError
from icubwords_lib.base.fileio import ensure_writable_dir, read_json, save_json, save_text
from icubwords_lib.base.stage_cache import marker_path, read_marker, stage_key
from icubwords_lib.experiments import analysis
from icubwords_lib.experiments.reproduce_settings import ReproduceSettings, results_settings
from icubwords_lib.experiments.results import (
    CueConflict,
    Meaning,
    Results,
    TrainingSummary,
    read_results_file,
)
from icubwords_lib.learning.files import load_training_set
from icubwords_lib.reports.report import reproduction_report
from icubwords_lib.runs.run_folder import Stages, damage, holds_full_run
from icubwords_lib.runs.stages import STAGES, Run

__all__ = ["StageState", "stage_states", "reproduce", "rewrite_report"]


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
        marker = read_marker(out, stage.name)
        same_kind = marker is not None and bool(marker.quick) == settings.quick
        seconds = marker.seconds if marker is not None and same_kind else None
        if first_stale is not None:
            states.append(StageState(stage.name, f"redone after {first_stale}", seconds))
            continue
        problem: str | None
        replaces = False
        if marker is None:
            exists = marker_path(out, stage.name).exists()
            problem = "its stage marker is damaged" if exists else "it has not run here"
        else:
            try:
                key = stage_key(stage.key(run))
            except (InputError, OSError) as exc:
                key, problem = None, f"an earlier output cannot be read ({exc})"
            if key is not None:
                if marker.key != key:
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


def sweep_of(out: Path) -> dict | None:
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
    save_text(out / "REPRODUCTION.md", reproduction_report(results, sweep_of(out)), keep_same=True)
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
    save_text(out / "REPRODUCTION.md", reproduction_report(results, sweep_of(out)), keep_same=True)
    log(f"wrote {out / 'results.json'} and {out / 'REPRODUCTION.md'}")
    return results
