"""Running the sweep of readings (:mod:`icubwords_lib.findings.sweep`): the tasks, the stored files, the
workers.

:func:`run_sweep` records a training set per fixation, trains the controllers of each training
and runs the open-loop runs of each cell, on local worker processes or a Dask cluster; every
stage file is written atomically and reused on a restart when it matches (see
:mod:`icubwords_lib.findings.sweep` for what is stored where).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Executor, Future, as_completed, wait
from pathlib import Path

import numpy as np

from icubwords_lib.base.checks import check_workers
from icubwords_lib.base.errors import InputError
from icubwords_lib.base.fileio import ensure_writable_dir, save_json, save_npz, save_text
from icubwords_lib.base.progress import progress_bar
from icubwords_lib.base.stage_cache import stage_key
from icubwords_lib.base.workers import executor, timed
from icubwords_lib.experiments.analysis import probe_task
from icubwords_lib.experiments.battery import battery_task
from icubwords_lib.experiments.open_loop import RunRecord, RunTask, run_open_loop
from icubwords_lib.experiments.protocol import PaperReading, grid
from icubwords_lib.findings.scores import score_intervals, score_runs
from icubwords_lib.findings.sweep import (
    CELL_FORMAT,
    Cell,
    SweepResult,
    SweepSettings,
    load_sweep,
    sweep_table,
)
from icubwords_lib.learning.files import load_controllers, save_controllers
from icubwords_lib.learning.training import TrainingResult, train_replications
from icubwords_lib.reports.plots_sweep import draw_sweep_map
from icubwords_lib.runs.sweep_files import load_cell_runs, load_matching, save_cell_runs, save_marked
from icubwords_lib.sim.objects import PROBE_OBJECTS
from icubwords_lib.sim.recording import record_training_set
from icubwords_lib.sim.vision import FIXATION_MODES
from icubwords_lib.sim.world import WorldSettings


# --------------------------------------------------------------------------- tasks
def _record_task(world: WorldSettings) -> tuple[np.ndarray, float]:
    t0 = time.perf_counter()
    training_set = record_training_set(world)[0]
    return training_set, time.perf_counter() - t0


def _train_task(task: tuple) -> tuple[TrainingResult, float]:
    training_set, settings, replications, seed = task
    t0 = time.perf_counter()
    result = train_replications(training_set, replications, seed, settings)
    return result, time.perf_counter() - t0


def unit_tasks(
    reading: PaperReading, part: str, controllers: Sequence[dict[str, np.ndarray]], settings: SweepSettings
) -> list[RunTask]:
    """The open-loop runs of one part of a cell, as tasks of
    :func:`~icubwords_lib.experiments.open_loop.run_open_loop`.

    ``part="ling"``: the Ling runs (the same for both ``noling_word`` values, so shared by the two
    cells of a training); ``part="noword"``: the NoLing runs, the runs without word and roundness,
    and the probes with and without roundness (see the module docstring).
    """
    test = reading.battery(settings.trials, settings.seed)
    world = reading.world()

    def cycled(task: RunTask) -> RunTask:
        return dataclasses.replace(task, cycles=settings.cycles)

    tasks: list[RunTask] = []
    for r, params in enumerate(controllers):
        if part == "ling":
            tasks += [cycled(battery_task("ling", r, i, params, test, world)) for i in range(settings.trials)]
            continue
        for i in range(settings.trials):
            noling = cycled(battery_task("noling", r, i, params, test, world))
            tasks += [noling, dataclasses.replace(noling, kind="noround", roundness_input=False)]
        for name in PROBE_OBJECTS:
            for i in range(settings.probe_trials):
                tasks += [cycled(probe_task(name, r, i, params, test, world, rnd)) for rnd in (True, False)]
    return tasks


def cell_units(reading: PaperReading) -> tuple[tuple[str, str], tuple[str, str]]:
    """The two stored parts of a cell: (file id, part) for its Ling runs and its no-word runs."""
    return (f"{reading.training_id}-ling", "ling"), (reading.cell_id, "noword")


def cell_key(reading: PaperReading, part: str, settings: SweepSettings) -> str:
    """The key a stored part of a cell (:func:`cell_units`) is made with: the reading (the training
    alone for the Ling runs, which do not depend on the test protocol), the settings, the format."""
    return stage_key(
        [reading.to_json() if part == "noword" else reading.training_id, settings.key(), CELL_FORMAT]
    )


# --------------------------------------------------------------------------- running
class _Jobs:
    """Tasks on a pool (or run here, in order, without one), tagged; results as they finish.

    Open-loop runs belong to units (a stored part of a cell): :meth:`record_run` collects them and
    returns the whole unit when its last run arrives.
    """

    def __init__(self, pool: Executor | None) -> None:
        self.pool = pool
        self.queue: list[tuple[Callable, object, tuple]] = []  # without a pool
        self.futures: dict[Future, tuple] = {}
        self.units: dict[str, list] = {}  # uid -> [key, runs, left, cpu seconds]
        self.n_runs = 0

    def submit(self, fn: Callable, task: object, tag: tuple) -> None:
        if self.pool is None:
            self.queue.append((fn, task, tag))
        else:
            self.futures[self.pool.submit(fn, task)] = tag

    def has_unit(self, uid: str) -> bool:
        return uid in self.units

    def add_unit(self, uid: str, key: str, tasks: list[RunTask]) -> None:
        self.units[uid] = [key, [None] * len(tasks), len(tasks), 0.0]
        self.n_runs += len(tasks)
        for j, t in enumerate(tasks):
            self.submit(timed, (run_open_loop, t), ("run", uid, j))

    def record_run(self, tag: tuple, value: tuple[RunRecord, float]) -> tuple | None:
        _, uid, j = tag
        unit = self.units[uid]
        unit[1][j], seconds = value
        unit[2] -= 1
        unit[3] += seconds
        return (uid, unit[0], unit[1], unit[3]) if unit[2] == 0 else None

    def results(self) -> Iterator[tuple[tuple, object]]:
        """(tag, result) of every task, including those submitted while iterating."""
        while True:
            if self.pool is None:
                if not self.queue:
                    return
                fn, task, tag = self.queue.pop(0)
                yield tag, fn(task)
                continue
            if not self.futures:
                return
            done, _ = wait(list(self.futures), return_when=FIRST_COMPLETED)
            for f in done:
                tag = self.futures.pop(f)
                yield tag, f.result()


def _each(pool: Executor | None, fn: Callable, tasks: Sequence) -> Iterator[tuple[int, object]]:
    """(task index, result) of ``fn`` over ``tasks``, as they finish (in order without a pool)."""
    if pool is None:
        for i, t in enumerate(tasks):
            yield i, fn(t)
        return
    futures: dict[Future, int] = {pool.submit(fn, t): i for i, t in enumerate(tasks)}
    for f in as_completed(futures):
        yield futures[f], f.result()


def run_sweep(
    out: str | Path,
    readings: Sequence[PaperReading] | None = None,
    settings: SweepSettings | None = None,
    workers: int = 1,
    scheduler: str | None = None,
    progress: bool = True,
    log: Callable[[str], None] = print,
    force: bool = False,
) -> SweepResult:
    """Run (or finish) the sweep into ``out``; write ``sweep.json``, ``sweep.md`` and ``sweep_map.png``.

    ``readings`` defaults to the full :func:`grid`. Finished stage files that match are reused; a
    file made with other settings is refused (InputError) unless ``force``, and so is a finished
    sweep (``sweep.json``) made with other settings or other cells.
    """
    readings = list(grid() if readings is None else readings)
    if not readings:
        raise InputError("no readings to run")
    settings = settings or SweepSettings()
    _refuse_other_sweep(Path(out), settings, readings, force)
    out = ensure_writable_dir(out)
    for sub in ("record", "train", "cells"):
        ensure_writable_dir(out / sub)
    t_start = time.perf_counter()
    with executor(workers, scheduler) as pool:
        # 1. the training set of each fixation
        fixations = sorted({r.fixation for r in readings}, key=FIXATION_MODES.index)
        sets: dict[str, np.ndarray] = {}
        todo = []
        for fix in fixations:
            world = PaperReading(fixation=fix).world()
            found = load_matching(out / "record" / f"{fix}.npz", stage_key(world.to_json()), force)
            if found is not None and "training_set" in found[0]:
                sets[fix] = found[0]["training_set"]
            else:
                todo.append((fix, world))
        for i, (ts, seconds) in _each(pool, _record_task, [w for _, w in todo]):
            fix, world = todo[i]
            key = stage_key(world.to_json())
            save_marked(
                out / "record" / f"{fix}.npz", key, seconds, lambda p, ts=ts: save_npz(p, training_set=ts)
            )
            sets[fix] = ts
            log(f"recorded the training set with {fix} fixation")
        # 2. the controllers of each training, and 3. the open-loop runs of each cell: a training's
        # runs are submitted as soon as it is saved, so that no worker waits for the last training
        # (the readings the paper's text supports first: the default is chosen among them)
        trainings: dict[str, PaperReading] = {}
        for r in sorted(readings, key=lambda r: r.beyond_paper):
            trainings.setdefault(r.training_id, r)
        controllers: dict[str, tuple[TrainingResult, float]] = {}
        units: dict[str, tuple[list[RunRecord], float]] = {}
        jobs = _Jobs(pool)

        def submit_units(tid: str) -> None:
            params = controllers[tid][0].controller_list()
            for r in readings:
                if r.training_id != tid:
                    continue
                for uid, part in cell_units(r):
                    if uid in units or jobs.has_unit(uid):
                        continue
                    key = cell_key(r, part, settings)
                    found = load_matching(out / "cells" / f"{uid}.npz", key, force)
                    if found is not None:
                        try:
                            units[uid] = (load_cell_runs(found[0]), found[1])
                            continue
                        except (KeyError, ValueError, IndexError):
                            pass
                    jobs.add_unit(uid, key, unit_tasks(r, part, params, settings))

        to_train = []
        for tid, r in trainings.items():
            tsettings = r.training(settings.max_epochs, settings.recipe)
            key = stage_key([tsettings.key(), settings.replications, settings.seed, r.fixation])
            path = out / "train" / f"{tid}.npz"
            found = load_matching(path, key, force)
            if found is not None:
                try:
                    controllers[tid] = (load_controllers(path), found[1])
                except InputError:  # damaged: trained again
                    pass
                else:
                    submit_units(tid)  # outside the try: a refused cell file must not retrain
                    continue
            to_train.append(tid)
            jobs.submit(
                _train_task,
                (sets[r.fixation], tsettings, settings.replications, settings.seed),
                ("train", tid, key),
            )
        if to_train:
            log(f"training {len(to_train)} sets of {settings.replications} controllers")
        with (
            progress_bar(len(to_train), "train", disable=not progress, unit="training") as t_bar,
            progress_bar(0, "runs", disable=not progress) as r_bar,
        ):
            for tag, value in jobs.results():
                if tag[0] == "train":
                    _, tid, key = tag
                    result, seconds = value
                    path = out / "train" / f"{tid}.npz"
                    save_marked(path, key, seconds, lambda p, result=result: save_controllers(p, result))
                    controllers[tid] = (result, seconds)
                    t_bar.update(1)
                    fit = f"{int(result.converged.sum())}/{len(result.converged)}"
                    log(f"trained {tid}: {fit} fit, {seconds:.0f} s")
                    submit_units(tid)
                    r_bar.total = jobs.n_runs
                    r_bar.refresh()
                else:
                    r_bar.update(1)
                    done = jobs.record_run(tag, value)
                    if done is not None:
                        uid, key, runs, cpu = done
                        save_cell_runs(out / "cells" / f"{uid}.npz", key, runs, cpu)
                        units[uid] = (runs, cpu)
    cells = []
    for r in readings:
        parts = [units[uid] for uid, _ in cell_units(r)]
        runs = [run for p in parts for run in p[0]]
        test_seconds = sum(p[1] for p in parts)
        trained, train_seconds = controllers[r.training_id]
        cells.append(
            Cell(
                reading=r,
                scores=score_runs(runs),
                intervals=score_intervals(runs),
                epochs=tuple(int(e) for e in trained.epochs),
                converged=tuple(bool(c) for c in trained.converged),
                train_seconds=train_seconds,
                test_seconds=test_seconds,
            )
        )
    where = f"Dask scheduler {scheduler}" if scheduler else f"{check_workers(workers)} local worker(s)"
    wall = time.perf_counter() - t_start
    computed = bool(todo or to_train or jobs.n_runs)
    stored = _stored_run(out / "sweep.json") if not computed else None
    if stored is not None:  # nothing ran: the finished sweep keeps the wall time and workers it took
        wall, where = stored
    result = SweepResult(settings=settings, cells=tuple(cells), wall_seconds=wall, workers=where)
    save_json(out / "sweep.json", result.to_json(), keep_same=True)
    save_text(out / "sweep.md", sweep_table(result), keep_same=True)
    if computed or not (out / "sweep_map.png").is_file():
        draw_sweep_map(result, out / "sweep_map.png")
    return result


def _stored_run(path: Path) -> tuple[float, str] | None:
    """The wall time (s) and the workers a finished ``sweep.json`` records; None if it has none."""
    try:
        doc = load_sweep(path)
        return float(doc["wall_seconds"]), str(doc["workers"])
    except (InputError, KeyError, TypeError, ValueError):
        return None


def _refuse_other_sweep(
    out: Path, settings: SweepSettings, readings: Sequence[PaperReading], force: bool
) -> None:
    """InputError unless ``out`` holds no finished sweep, or one made with these settings and cells."""
    if force or not (out / "sweep.json").is_file():
        return
    doc = load_sweep(out / "sweep.json")
    try:
        same = SweepSettings(**doc["settings"]) == settings
    except (KeyError, TypeError, InputError):
        same = False
    cells = sorted(str(c.get("id")) for c in doc["cells"] if isinstance(c, dict))
    if not same or cells != sorted(r.cell_id for r in readings):
        raise InputError(
            f"{str(out)!r} holds a finished sweep of {len(cells)} cells made with other settings or other "
            "cells; it would be replaced: give --force, or --out another folder"
        )


def start_from_training_set(out: str | Path, fixation: str, training_set: np.ndarray) -> None:
    """Make the sweep in ``out`` use ``training_set`` for ``fixation`` instead of recording one.

    The training set is stored as if it had been recorded (``record/<fixation>.npz`` with the
    record's key), so every cell of that fixation trains on it. Used to measure how far the
    scores move when the training set moves by one ulp (``benchmarks/sensitivity.py``).
    """
    from icubwords_lib.sim.units import check_training_set

    a = np.asarray(training_set, dtype=float)
    check_training_set(a)
    world = PaperReading(fixation=fixation).world()
    folder = ensure_writable_dir(Path(out) / "record")
    key = stage_key(world.to_json())  # nothing was recorded: 0 s
    save_marked(folder / f"{fixation}.npz", key, 0.0, lambda p: save_npz(p, training_set=a))


def rewrite_sweep_report(out: str | Path) -> SweepResult:
    """Rewrite ``sweep.json``, ``sweep.md`` and the map of a finished sweep from its stored runs.

    Nothing is run again: every cell's scores and intervals are judged again by the current
    findings (:mod:`icubwords_lib.findings.judge`) from its stored runs (``cells/<unit>.npz``), the
    settings, trainings, times and workers are kept from ``sweep.json``, and the current rule picks
    the default. Raises :class:`InputError` naming the file when a cell's runs are missing, damaged
    or made with other settings than the sweep's.
    """
    out = Path(out)
    doc = load_sweep(out / "sweep.json")
    try:
        old = [Cell.from_json(c) for c in doc["cells"]]
        settings = SweepSettings(**doc["settings"])
        wall, workers = float(doc.get("wall_seconds", 0.0)), str(doc.get("workers", ""))
    except (KeyError, TypeError, ValueError) as exc:
        where = str(out / "sweep.json")
        raise InputError(f"sweep file {where!r} is not what 'sweep' writes ({exc})") from None
    cells = []
    for cell in old:
        runs: list[RunRecord] = []
        for uid, part in cell_units(cell.reading):
            path = out / "cells" / f"{uid}.npz"
            found = load_matching(path, cell_key(cell.reading, part, settings))
            try:
                if found is None:
                    raise ValueError("missing or not a cell file")
                runs += load_cell_runs(found[0])
            except (KeyError, ValueError, IndexError) as exc:
                raise InputError(f"sweep cell file {str(path)!r} cannot be read ({exc})") from None
        cells.append(dataclasses.replace(cell, scores=score_runs(runs), intervals=score_intervals(runs)))
    result = SweepResult(settings=settings, cells=tuple(cells), wall_seconds=wall, workers=workers)
    save_json(out / "sweep.json", result.to_json())
    save_text(out / "sweep.md", sweep_table(result))
    draw_sweep_map(result, out / "sweep_map.png")
    return result
