"""The sweep of readings: every open point of the protocol as a named setting, run the same way.

A :class:`PaperReading` fixes one way of reading the paper's protocol (``docs/sweep.md``
quotes the sentence each setting reads):

* ``fixation``: the point the eye fixates (``"centroid"``, ``"base"``, ``"desk"``;
  :mod:`icubwords_lib.vision`);
* ``noling_word``: the word input of the runs without a word (NoLing and the probes):
  ``"feedback"`` (0 at t = 0, then the net's own word output of the previous cycle) or
  ``"zero"`` (0 at every cycle: the paper's words);
* ``wordless_training``: also train on word-less copies of the six sequences (goes past
  the paper; :func:`icubwords_lib.training.with_wordless_copies`);
* ``input_noise``: sd of the Gaussian noise on the sensory inputs in training (0: the paper).

Every cell uses the same eye camera, :data:`icubwords_lib.world.WHOLE_VIEW_EYE`, which
keeps every object and probe whole in the image. A sweep has three stages, each
restartable on its own (a finished file is reused when it was made with the same
settings, and redone when it is damaged or was made otherwise):

1. ``record/<fixation>.npz``: the scripted reach for each fixation (the training set);
2. ``train/<training id>.npz``: ten controllers per (fixation, word-less training,
   noise); cells that differ only in the test protocol share them;
3. ``cells/<cell id>.npz``: the open-loop runs of one cell (:class:`~icubwords_lib.scores.RunRecord`
   fields as arrays), and its scores (:mod:`icubwords_lib.scores`).

The runs of one cell, per controller, with ``trials`` = n: n Ling runs, n NoLing runs,
n runs without word and roundness at the NoLing positions, and n // 3 runs of each probe
with and without roundness (trial i of the training-object runs uses object i mod 3, as
in the battery; positions jittered by 5 mm from seeded generators, as in the battery and
the probes). Tasks run on local worker processes, or on a Dask cluster given its
scheduler's address; every task builds its own pybullet client from explicit seeds, so
results are identical whichever runs them.
"""

from __future__ import annotations

import contextlib
import json
import math
import multiprocessing
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Executor, Future, ProcessPoolExecutor, as_completed, wait
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from .analysis import probe_offset
from .errors import InputError
from .experiments import BatterySettings, check_workers, open_loop_trial, trial_conditions
from .fileio import ensure_writable_dir, save_json, save_npz, save_text
from .objects import PROBE_OBJECTS, get_object
from .progress import progress_bar
from .recording import N_CYCLES, record_training_set
from .scores import RunRecord, Scores, distances, overall_distance, score_runs
from .training import (
    TrainingResult,
    TrainingSettings,
    _read_npz,
    load_controllers,
    save_controllers,
    train_replications,
)
from .world import SENSOR_NAMES, WHOLE_VIEW_EYE, WorldSettings

FIXATIONS: tuple[str, ...] = ("centroid", "base", "desk")
NOLING_WORDS: tuple[str, ...] = ("feedback", "zero")
WORDLESS: tuple[bool, ...] = (False, True)
NOISES: tuple[float, ...] = (0.0, 0.1)
#: Format version of the cell files.
CELL_FORMAT = 1
ROUNDNESS = SENSOR_NAMES.index("roundness")


@dataclass(frozen=True)
class PaperReading:
    """One reading of the paper's protocol (see the module docstring)."""

    fixation: str = "desk"
    noling_word: str = "zero"
    wordless_training: bool = False
    input_noise: float = 0.0

    def __post_init__(self) -> None:
        if self.fixation not in FIXATIONS:
            raise InputError(f"fixation {self.fixation!r} is not allowed; allowed: {', '.join(FIXATIONS)}")
        if self.noling_word not in NOLING_WORDS:
            raise InputError(
                f"noling_word {self.noling_word!r} is not allowed; allowed: {', '.join(NOLING_WORDS)}"
            )
        if not isinstance(self.wordless_training, bool):
            raise InputError(
                f"wordless_training {self.wordless_training!r} is not allowed; give true or false"
            )
        noise = self.input_noise
        if isinstance(noise, bool) or not isinstance(noise, int | float) or not (0 <= noise <= 1):
            raise InputError(f"input_noise {noise!r} is not allowed; give a number in [0, 1]")

    @property
    def training_id(self) -> str:
        """Name of the controllers this reading trains (shared by both ``noling_word`` values)."""
        words = "wordless" if self.wordless_training else "given"
        return f"{self.fixation}-{words}-noise{self.input_noise:g}"

    @property
    def cell_id(self) -> str:
        """Name of this reading's cell: the training id and the word input of no-word runs."""
        return f"{self.training_id}-{self.noling_word}"

    @property
    def beyond_paper(self) -> bool:
        """True when the reading adds something the paper does not describe (word-less copies, noise)."""
        return self.wordless_training or self.input_noise > 0

    def world(self) -> WorldSettings:
        """The world of this reading: its fixation, with the whole-view eye camera."""
        return WorldSettings(fixation=self.fixation, **WHOLE_VIEW_EYE)

    def training(self, max_epochs: int | None = None) -> TrainingSettings:
        """The training recipe: the default one, with this reading's copies and noise."""
        extra = {} if max_epochs is None else {"max_epochs": max_epochs}
        return TrainingSettings(
            wordless_copies=self.wordless_training, input_noise=float(self.input_noise), **extra
        )

    def battery(self, trials: int, seed: int = 0) -> BatterySettings:
        """The open-loop settings: ``trials`` runs per condition, this reading's word input."""
        return BatterySettings(trials=trials, seed=seed, noling_word_feedback=self.noling_word == "feedback")

    def to_json(self) -> dict:
        """Plain JSON (the keys of ``sweep.json``'s ``reading``)."""
        return asdict(self)

    @classmethod
    def from_json(cls, data: dict) -> PaperReading:
        """Inverse of :meth:`to_json`; InputError (one line) for anything else."""
        if not isinstance(data, dict) or set(data) != {f for f in cls.__dataclass_fields__}:
            raise InputError(
                f"reading {data!r} must be an object with keys {sorted(cls.__dataclass_fields__)}"
            )
        return cls(**data)


def grid(
    fixations: Sequence[str] = FIXATIONS,
    noling_words: Sequence[str] = NOLING_WORDS,
    wordless: Sequence[bool] = WORDLESS,
    noises: Sequence[float] = NOISES,
) -> list[PaperReading]:
    """Every combination of the given values, in a fixed order (24 readings by default)."""
    return [
        PaperReading(f, w, bool(wl), float(n))
        for f in fixations
        for wl in wordless
        for n in noises
        for w in noling_words
    ]


@dataclass(frozen=True)
class SweepSettings:
    """How much each cell runs: ``trials`` per condition per controller, R replications."""

    trials: int = 12
    replications: int = 10
    seed: int = 0
    #: cap of the training epochs (None: the recipe's default, 100,000)
    max_epochs: int | None = None
    #: cycles of every open-loop run (the paper: 30; fewer only to test the machinery quickly)
    cycles: int = N_CYCLES

    def __post_init__(self) -> None:
        for name, low, high in (("trials", 3, 1000), ("replications", 1, 100), ("cycles", 2, 1000)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or not low <= v <= high:
                raise InputError(f"{name} {v!r} is not allowed; give a whole number from {low} to {high}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise InputError(f"seed {self.seed!r} is not allowed; give a whole number >= 0")
        m = self.max_epochs
        if m is not None and (isinstance(m, bool) or not isinstance(m, int) or not 1 <= m <= 1_000_000):
            raise InputError(f"max_epochs {m!r} is not allowed; give a whole number from 1 to 1,000,000")

    @property
    def probe_trials(self) -> int:
        """Runs of each probe per controller and roundness condition: as many as of each training object."""
        return max(1, self.trials // 3)


@dataclass(frozen=True)
class Cell:
    """One reading's result: its scores, its controllers' training, and what it cost."""

    reading: PaperReading
    scores: Scores
    epochs: tuple[int, ...]
    converged: tuple[bool, ...]
    train_seconds: float
    test_seconds: float

    def to_json(self) -> dict:
        """Plain JSON: ``reading``, ``scores`` (with ``distance``), ``training`` and ``seconds``."""
        return {
            "id": self.reading.cell_id,
            "reading": self.reading.to_json(),
            "beyond_paper": self.reading.beyond_paper,
            "scores": self.scores.to_json(),
            "distances": distances(self.scores),
            "training": {"epochs": list(self.epochs), "converged": list(self.converged)},
            "seconds": {"train": round(self.train_seconds, 1), "test": round(self.test_seconds, 1)},
        }

    @classmethod
    def from_json(cls, data: dict) -> Cell:
        """Inverse of :meth:`to_json`."""
        return cls(
            reading=PaperReading.from_json(data["reading"]),
            scores=Scores.from_json(data["scores"]),
            epochs=tuple(int(e) for e in data["training"]["epochs"]),
            converged=tuple(bool(c) for c in data["training"]["converged"]),
            train_seconds=float(data["seconds"]["train"]),
            test_seconds=float(data["seconds"]["test"]),
        )


@dataclass(frozen=True)
class SweepResult:
    """All cells of a sweep, in grid order, with the settings they were run with."""

    settings: SweepSettings
    cells: tuple[Cell, ...]
    wall_seconds: float = 0.0
    workers: str = ""
    meta: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        """The ``sweep.json`` document: ``{"cells": [...], "settings": ..., "choice": ...}``."""
        return {
            "settings": asdict(self.settings),
            "camera": dict(WHOLE_VIEW_EYE),
            "cells": [c.to_json() for c in self.cells],
            "choice": choose_default(self.cells),
            "wall_seconds": round(self.wall_seconds, 1),
            "workers": self.workers,
        }


# --------------------------------------------------------------------------- the rule
#: Readings whose overall distances differ by less than this are a tie (docs/sweep.md).
TIE = 0.02
#: Order of closeness to the paper's text, used to break ties: the word input of no-word runs
#: first ("set to zero during the whole duration of the trial"), then the fixation ("the position
#: of the object in the visual field": where it stands; then "fixate the object": its centre).
TEXT_ORDER = {"noling_word": ("zero", "feedback"), "fixation": ("desk", "centroid", "base")}


def _text_rank(reading: PaperReading) -> tuple[int, int]:
    return (
        TEXT_ORDER["noling_word"].index(reading.noling_word),
        TEXT_ORDER["fixation"].index(reading.fixation),
    )


def rank(cells: Iterable[Cell]) -> list[Cell]:
    """Cells ordered by the rule of docs/sweep.md: overall distance, ties (< :data:`TIE`) by the text."""
    cells = sorted(cells, key=lambda c: overall_distance(c.scores))
    out: list[Cell] = []
    while cells:
        best = overall_distance(cells[0].scores)
        tied = [c for c in cells if overall_distance(c.scores) - best < TIE]
        winner = min(tied, key=lambda c: (_text_rank(c.reading), overall_distance(c.scores)))
        out.append(winner)
        cells.remove(winner)
    return out


def choose_default(cells: Sequence[Cell]) -> dict:
    """Apply the rule: the closest text-supported reading is the default; also name the runner-up
    and the closest reading overall (which may go past the paper)."""
    supported = rank([c for c in cells if not c.reading.beyond_paper])
    everything = rank(cells)
    out: dict = {"rule": "docs/sweep.md", "tie": TIE}
    if supported:
        out["default"] = supported[0].reading.cell_id
        out["default_distance"] = overall_distance(supported[0].scores)
    if len(supported) > 1:
        out["runner_up"] = supported[1].reading.cell_id
        out["runner_up_distance"] = overall_distance(supported[1].scores)
    if everything:
        out["closest_overall"] = everything[0].reading.cell_id
        out["closest_overall_distance"] = overall_distance(everything[0].scores)
    return out


# --------------------------------------------------------------------------- tasks
def _record_task(world: WorldSettings) -> np.ndarray:
    return record_training_set(world)[0]


def _train_task(task: tuple) -> tuple[TrainingResult, float]:
    training_set, settings, replications, seed = task
    t0 = time.perf_counter()
    result = train_replications(training_set, replications, seed, settings)
    return result, time.perf_counter() - t0


def _run_task(task: tuple) -> tuple[RunRecord, float]:
    """Worker entry point: one open-loop run of a sweep cell."""
    kind, controller, index, name, offset, word, roundness_input, params, world, feedback, cycles = task
    t0 = time.perf_counter()
    run = open_loop_trial(
        params,
        name,
        word=word,
        offset=offset,
        roundness_input=roundness_input,
        cycles=cycles,
        settings=world,
        word_feedback=feedback,
    )
    words = run.word_outputs
    record = RunRecord(
        kind=kind,
        controller=controller,
        index=index,
        object_name=run.trial.object_name,
        word=get_object(name).word,
        labels=tuple(int(v) + 1 for v in np.argmax(words, axis=1)),
        first_contact=run.trial.first_contact,
        success=run.success(get_object(name).word) if get_object(name).word is not None else False,
        roundness_prediction=tuple(float(v) for v in run.outputs[:, ROUNDNESS]),
    )
    return record, time.perf_counter() - t0


def unit_tasks(
    reading: PaperReading, part: str, controllers: Sequence[dict[str, np.ndarray]], settings: SweepSettings
) -> list[tuple]:
    """The open-loop runs of one part of a cell, as task tuples for :func:`_run_task`.

    ``part="ling"``: the Ling runs (the same for both ``noling_word`` values, so shared by the two
    cells of a training); ``part="noword"``: the NoLing runs, the runs without word and roundness,
    and the probes with and without roundness (see the module docstring).
    """
    test = reading.battery(settings.trials, settings.seed)
    world = reading.world()
    tasks = []

    def add(kind: str, r: int, i: int, name: str, offset: tuple[float, float], roundness: bool) -> None:
        word = get_object(name).word if kind == "ling" else None
        fb = test.noling_word_feedback
        tasks.append((kind, r, i, name, offset, word, roundness, controllers[r], world, fb, settings.cycles))

    for r in range(len(controllers)):
        if part == "ling":
            for i in range(settings.trials):
                name, offset, _ = trial_conditions("ling", r, i, test, world)
                add("ling", r, i, name, offset, True)
            continue
        for i in range(settings.trials):
            name, offset, _ = trial_conditions("noling", r, i, test, world)
            add("noling", r, i, name, offset, True)
            add("noround", r, i, name, offset, False)
        for name in PROBE_OBJECTS:
            for i in range(settings.probe_trials):
                offset = probe_offset(test, name, r, i)
                add("probe", r, i, name, offset, True)
                add("probe-noround", r, i, name, offset, False)
    return tasks


def cell_units(reading: PaperReading) -> tuple[tuple[str, str], tuple[str, str]]:
    """The two stored parts of a cell: (file id, part) for its Ling runs and its no-word runs."""
    return (f"{reading.training_id}-ling", "ling"), (reading.cell_id, "noword")


# --------------------------------------------------------------------------- files
def _key(obj: object) -> str:
    return json.dumps(obj, sort_keys=True, default=str)


def _load_matching(path: Path, key: str) -> dict[str, np.ndarray] | None:
    """The arrays of ``path`` if it exists, is readable and was made with ``key``; else None."""
    if not path.is_file():
        return None
    try:
        data = _read_npz(path, "sweep")
    except InputError:
        return None
    if "sweep_key" not in data or str(data["sweep_key"]) != key:
        return None
    return data


def save_cell_runs(path: Path, key: str, runs: Sequence[RunRecord], seconds: float) -> None:
    """Write a cell's runs (arrays, no pickles) atomically."""
    t = len(runs[0].labels)
    save_npz(
        path,
        sweep_key=np.array(key),
        format_version=np.array(CELL_FORMAT),
        kind=np.array([r.kind for r in runs]),
        controller=np.array([r.controller for r in runs], dtype=np.int64),
        index=np.array([r.index for r in runs], dtype=np.int64),
        object_name=np.array([r.object_name for r in runs]),
        word=np.array([-1 if r.word is None else r.word for r in runs], dtype=np.int64),
        labels=np.array([r.labels for r in runs], dtype=np.int8).reshape(len(runs), t),
        first_contact=np.array([-1 if r.first_contact is None else r.first_contact for r in runs]),
        success=np.array([r.success for r in runs], dtype=bool),
        roundness_prediction=np.array([r.roundness_prediction for r in runs], dtype=np.float64),
        seconds=np.array(seconds),
    )


def load_cell_runs(data: dict[str, np.ndarray]) -> tuple[list[RunRecord], float]:
    """The runs and CPU seconds stored by :func:`save_cell_runs`."""
    runs = [
        RunRecord(
            kind=str(data["kind"][j]),
            controller=int(data["controller"][j]),
            index=int(data["index"][j]),
            object_name=str(data["object_name"][j]),
            word=None if data["word"][j] < 0 else int(data["word"][j]),
            labels=tuple(int(v) for v in data["labels"][j]),
            first_contact=None if data["first_contact"][j] < 0 else int(data["first_contact"][j]),
            success=bool(data["success"][j]),
            roundness_prediction=tuple(float(v) for v in data["roundness_prediction"][j]),
        )
        for j in range(len(data["kind"]))
    ]
    return runs, float(data["seconds"])


# --------------------------------------------------------------------------- running
@contextlib.contextmanager
def executor(workers: int = 1, scheduler: str | None = None) -> Iterator[Executor | None]:
    """Where the tasks run: None (this process) for one worker, else a process pool, or the Dask
    cluster at ``scheduler`` (``dask.distributed``: ``Client(address).get_executor()``)."""
    if scheduler:
        try:
            from distributed import Client
        except ImportError:
            raise InputError(
                "--scheduler needs the dask.distributed package (pip install distributed)"
            ) from None
        try:
            client = Client(scheduler, timeout="20s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise InputError(f"cannot reach the Dask scheduler at {scheduler!r} ({exc})") from None
        try:
            yield client.get_executor()
        finally:
            client.close()
        return
    workers = check_workers(workers)
    if workers == 1:
        yield None
        return
    methods = multiprocessing.get_all_start_methods()
    ctx = multiprocessing.get_context("fork" if "fork" in methods else "spawn")
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
        yield pool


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

    def add_unit(self, uid: str, key: str, tasks: list[tuple]) -> None:
        self.units[uid] = [key, [None] * len(tasks), len(tasks), 0.0]
        self.n_runs += len(tasks)
        for j, t in enumerate(tasks):
            self.submit(_run_task, t, ("run", uid, j))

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
) -> SweepResult:
    """Run (or finish) the sweep into ``out``; write ``sweep.json``, ``sweep.md`` and ``sweep_map.png``.

    ``readings`` defaults to the full :func:`grid`. Finished stage files that match are reused.
    """
    from .plots_sweep import draw_sweep_map

    readings = list(grid() if readings is None else readings)
    if not readings:
        raise InputError("no readings to run")
    settings = settings or SweepSettings()
    out = ensure_writable_dir(out)
    for sub in ("record", "train", "cells"):
        ensure_writable_dir(out / sub)
    t_start = time.perf_counter()
    with executor(workers, scheduler) as pool:
        # 1. the training set of each fixation
        fixations = sorted({r.fixation for r in readings}, key=FIXATIONS.index)
        sets: dict[str, np.ndarray] = {}
        todo = []
        for fix in fixations:
            world = PaperReading(fixation=fix).world()
            data = _load_matching(out / "record" / f"{fix}.npz", _key(asdict(world)))
            if data is not None and "training_set" in data:
                sets[fix] = data["training_set"]
            else:
                todo.append((fix, world))
        for i, ts in _each(pool, _record_task, [w for _, w in todo]):
            fix, world = todo[i]
            save_npz(out / "record" / f"{fix}.npz", training_set=ts, sweep_key=np.array(_key(asdict(world))))
            sets[fix] = ts
            log(f"recorded the training set with {fix} fixation")
        # 2. the controllers of each training, and 3. the open-loop runs of each cell: a training's
        # runs are submitted as soon as it is saved, so that no worker waits for the last training
        trainings: dict[str, PaperReading] = {}
        for r in readings:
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
                    key = _key(
                        [r.to_json() if part == "noword" else r.training_id, asdict(settings), CELL_FORMAT]
                    )
                    data = _load_matching(out / "cells" / f"{uid}.npz", key)
                    if data is not None:
                        try:
                            units[uid] = load_cell_runs(data)
                            continue
                        except (KeyError, ValueError, IndexError):
                            pass
                    jobs.add_unit(uid, key, unit_tasks(r, part, params, settings))

        to_train = []
        for tid, r in trainings.items():
            tsettings = r.training(settings.max_epochs)
            key = _key([asdict(tsettings), settings.replications, settings.seed, r.fixation])
            path = out / "train" / f"{tid}.npz"
            data = _load_matching(path, key)
            if data is not None:
                try:
                    controllers[tid] = (load_controllers(path), float(data["train_seconds"]))
                    submit_units(tid)
                    continue
                except (InputError, KeyError):
                    pass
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
                    save_controllers(path, result)
                    _add_key(path, key, seconds)
                    controllers[tid] = (result, seconds)
                    t_bar.update(1)
                    log(
                        f"trained {tid}: {int(result.converged.sum())}/{len(result.converged)} fit, {seconds:.0f} s"
                    )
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
                epochs=tuple(int(e) for e in trained.epochs),
                converged=tuple(bool(c) for c in trained.converged),
                train_seconds=train_seconds,
                test_seconds=test_seconds,
            )
        )
    where = f"Dask scheduler {scheduler}" if scheduler else f"{check_workers(workers)} local worker(s)"
    result = SweepResult(
        settings=settings, cells=tuple(cells), wall_seconds=time.perf_counter() - t_start, workers=where
    )
    save_json(out / "sweep.json", result.to_json())
    save_text(out / "sweep.md", sweep_table(result))
    draw_sweep_map(result, out / "sweep_map.png")
    return result


def _add_key(path: Path, key: str, seconds: float) -> None:
    """Add the sweep key and the training time to a controllers file (rewritten atomically)."""
    data = _read_npz(path, "controllers")
    save_npz(path, **data, sweep_key=np.array(key), train_seconds=np.array(seconds))


def load_sweep(path: str | Path) -> dict:
    """Read ``sweep.json`` (InputError, one line, when it is missing or not a sweep)."""
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError(f"sweep file {str(path)!r} does not exist") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(f"sweep file {str(path)!r} is not readable JSON ({type(exc).__name__})") from None
    if not isinstance(data, dict) or not isinstance(data.get("cells"), list):
        raise InputError(f"sweep file {str(path)!r} has no list of cells")
    return data


# --------------------------------------------------------------------------- report
FINDING_TITLES: dict[str, str] = {
    "ling": "Ling",
    "noling": "NoLing",
    "ling_noling_difference": "|Ling-NoLing|",
    "touch_noling": "touch",
    "named_before_contact": "named before contact",
    "switch_after_contact": "switch after contact",
    "probes": "probes as paper",
    "roundness_dip": "roundness dip",
}


def sweep_table(result: SweepResult) -> str:
    """The markdown table of ``sweep.md``: one row per reading, the scores, the distance, the choice."""
    choice = choose_default(result.cells)
    head = [
        "reading",
        "beyond paper",
        "fit",
        *FINDING_TITLES.values(),
        "rolling cyl. (1/2/3)",
        "sliding cyl.",
        "fixed box",
        "distance",
    ]
    lines = [
        "# The sweep of readings",
        "",
        f"{len(result.cells)} readings, {result.settings.replications} controllers each, "
        f"{result.settings.trials} runs per condition per controller and {result.settings.probe_trials} per "
        f"probe; wall time {result.wall_seconds / 60:.1f} min on {result.workers}. Scores are fractions of "
        "runs (see `icubwords_lib/scores.py`); probe columns are label counts over all controllers, with "
        "roundness in the input. Distance: the mean over the eight findings of the distance from the "
        "paper's value (0 = as in the paper; rule in `docs/sweep.md`).",
        "",
        "| " + " | ".join(head) + " |",
        "|" + "---|" * len(head),
    ]
    for c in sorted(result.cells, key=lambda c: overall_distance(c.scores)):
        v = c.scores.values()
        mark = {
            choice.get("default"): " **(default)**",
            choice.get("runner_up"): " (runner-up)",
        }.get(c.reading.cell_id, "")
        row = [
            f"`{c.reading.cell_id}`{mark}",
            "yes" if c.reading.beyond_paper else "no",
            f"{sum(c.converged)}/{len(c.converged)}",
            *(f"{v[k]:.2f}" for k in FINDING_TITLES),
            *("/".join(str(n) for n in c.scores.probes[p]) for p in PROBE_OBJECTS),
            f"{overall_distance(c.scores):.3f}",
        ]
        lines.append("| " + " | ".join(row) + " |")
    lines += [
        "",
        f"Default by the rule (closest among the readings the paper's text supports): "
        f"`{choice.get('default')}`; runner-up `{choice.get('runner_up')}`; closest overall "
        f"`{choice.get('closest_overall')}`.",
        "",
    ]
    return "\n".join(lines)


def cell_cost(result: SweepResult) -> dict[str, float]:
    """CPU seconds per cell: training (shared by the two cells of a training) and open-loop runs."""
    train = {c.reading.training_id: c.train_seconds for c in result.cells}
    test = [c.test_seconds for c in result.cells]
    return {
        "train_seconds_per_training": float(np.mean(list(train.values()))) if train else math.nan,
        "test_seconds_per_cell": float(np.mean(test)) if test else math.nan,
    }
