"""The cue-conflict test: which input unit decides the label a controller gives.

For each object (the Figure 8 probes and the training objects) and each controller, the
open loop is run as for the probes (no word input; the network's own word output of the
previous cycle flows back; roundness in the input), once as it is (the *clean* run) and
once for each swapped unit and donor, and the label at the end is recorded: the largest
word output at the last cycle (:attr:`icubwords_lib.experiments.open_loop.OpenLoopTrial.label`).

What "replace a unit's trace" means here (a decision). The open loop is closed through the
world: the network's shoulder output moves the arm, and the arm moves the object. A run
with a swapped unit is therefore the *real* trial of the object, in which only what the
network **reads** for that unit at cycle k is replaced by the donor's value at cycle k:

* ``donor_source="open-loop"`` (the default): the donor's trace is what the network read
  for that unit in the donor object's clean open-loop run with the **same controller**
  and the same trial number (its own 5 mm jitter): the value the controller would have
  seen had the donor been on the desk;
* ``donor_source="scripted"``: the donor's trace is its sensor reading in the scripted
  reach (:func:`icubwords_lib.sim.recording.run_trial` without a policy, the recording that
  training sequences are made of), the same for every controller;
* the donor ``"zero"``: the unit reads 0 at every cycle (for roundness: the no-roundness
  probe condition of ``probes_no_roundness``).

Everything else is the world's: the arm goes where the network sends it, the touch sensor
reports real contacts, the neck follows the fixation routine. Swapping the shoulder unit
changes what the network believes about its arm, not where the arm is; the world's own
record is kept in each run (``OpenLoopTrial.trial.sensors``) beside what the network read.

Donors (:attr:`CueConflictSettings.donors`): an object name (the same donor for every
object; an object is never its own donor), ``"zero"``, or ``"twin"``: the object that
behaves the same way in the paper but looks different (:data:`BEHAVIOUR_TWINS`: rolling
cylinder and sphere, sliding cylinder and box, fixed box and cylinder). Swapping the
twin's roundness gives the look of an object with the same behaviour, so a label that
follows it is named by its look.

Determinism: trial ``i`` of object ``name`` for controller ``r`` is displaced by a uniform
offset of at most :attr:`CueConflictSettings.jitter` in x and y drawn from
``default_rng([seed, crc32(name), r, i])``; every run is a fresh pybullet client (a task of
:func:`icubwords_lib.base.workers.run_tasks`), so results do not depend on the number of workers.
Cost, measured: the default test over the 10 controllers of ``desk-wordless-noise0.1-feedback``
(6 objects x 5 units x 2 donors = 600 swapped runs, plus 60 clean runs) took 97.7 s in one
process on a shared 2-core machine, 148 ms a run (one controller, one object, 30 cycles).
"""

from __future__ import annotations

import dataclasses
import zlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from icubwords_lib.base.checks import check_choice, check_float, check_seed, check_trials, check_type
from icubwords_lib.base.errors import InputError
from icubwords_lib.base.intervals import Interval, over_controllers
from icubwords_lib.experiments.battery import check_controllers, jitter_offset
from icubwords_lib.experiments.open_loop import NetworkPolicy, OpenLoopTrial
from icubwords_lib.learning.network import ROUNDNESS_UNIT, SENSORY_UNITS
from icubwords_lib.sim.objects import PAPER_PROBE_LABELS, PRESETS, PROBE_OBJECTS, TRAINING_OBJECTS
from icubwords_lib.sim.recording import N_CYCLES, run_trial
from icubwords_lib.sim.world import DEFAULT_SETTINGS, MAX_OFFSET, SENSOR_NAMES, SensorSample, WorldSettings

#: The input units whose trace can be swapped, in the order the figure shows them.
CUE_UNITS: tuple[str, ...] = ("roundness", "touch", "shoulder", "neck_pan", "neck_tilt")
#: The donor that reads 0 at every cycle.
ZERO = "zero"
#: The donor that is the object's behaviour twin (:data:`BEHAVIOUR_TWINS`).
TWIN = "twin"
#: For each object, the one that behaves the same way in the paper (same label) but looks different.
BEHAVIOUR_TWINS: dict[str, str] = {
    "rolling-cylinder": "sphere",
    "sliding-cylinder": "box",
    "low-friction-sliding-cylinder": "box",
    "fixed-box": "cylinder",
    "sphere": "rolling-cylinder",
    "box": "sliding-cylinder",
    "cylinder": "fixed-box",
}
DONOR_SOURCES: tuple[str, ...] = ("open-loop", "scripted")


@dataclass(frozen=True)
class CueConflictSettings:
    """What the cue-conflict test runs (see the module docstring).

    ``objects``: preset names; ``units``: names from :data:`CUE_UNITS`; ``donors``: object
    names, :data:`TWIN` or :data:`ZERO`; ``trials``: runs per object, controller and swap;
    ``jitter``: largest offset (m) in x and y; ``seed``: of the offsets; ``cycles``: per run;
    ``word_feedback``: the network's own word output flows back (the probes' default).
    """

    objects: tuple[str, ...] = PROBE_OBJECTS + TRAINING_OBJECTS
    units: tuple[str, ...] = CUE_UNITS
    donors: tuple[str, ...] = (TWIN, ZERO)
    donor_source: str = "open-loop"
    trials: int = 1
    jitter: float = 0.005
    seed: int = 0
    cycles: int = N_CYCLES
    word_feedback: bool = True

    def __post_init__(self) -> None:
        for name in ("objects", "units", "donors"):
            value = getattr(self, name)
            if not isinstance(value, tuple) or not value or len(set(value)) != len(value):
                raise InputError(f"{name} must be a non-empty tuple without repeats, not {value!r}")
        for name in self.objects:
            check_choice(name, "object", PRESETS)
        for unit in self.units:
            check_choice(unit, "unit", CUE_UNITS)
        for donor in self.donors:
            check_choice(donor, "donor", (TWIN, ZERO, *PRESETS))
        if TWIN in self.donors:
            for name in self.objects:
                if name not in BEHAVIOUR_TWINS:
                    raise InputError(f"object {name!r} has no behaviour twin; give donors by name")
        check_choice(self.donor_source, "donor_source", DONOR_SOURCES)
        check_trials(self.trials)
        check_float(self.jitter, "jitter", 0, MAX_OFFSET, unit="m", why="the desk and the hand's reach")
        check_seed(self.seed)
        check_type(self.word_feedback, "word_feedback", bool, "True or False")

    def donor_object(self, name: str, donor: str) -> str | None:
        """The object whose trace ``donor`` gives to ``name`` (None for :data:`ZERO` or for itself)."""
        resolved = BEHAVIOUR_TWINS[name] if donor == TWIN else donor
        return None if resolved in (ZERO, name) else resolved

    def offset(self, name: str, controller: int, trial: int) -> tuple[float, float]:
        """Offset (m) of trial ``trial`` of object ``name`` for ``controller`` (module docstring)."""
        return jitter_offset(self.seed, zlib.crc32(name.encode()), controller, trial, self.jitter)[0]


@dataclass(frozen=True)
class CueConflictRun:
    """One open-loop run: ``unit`` and ``donor`` are None for the clean run; ``donor_object`` is
    the object whose trace was read (None for :data:`ZERO`); ``label`` 1-3; ``final_words`` the
    three word outputs (activations in [0, 1]) at the last cycle."""

    object_name: str
    controller: int
    trial: int
    unit: str | None
    donor: str | None
    donor_object: str | None
    label: int
    final_words: tuple[float, float, float]
    #: clean runs only (empty for a swapped one): the label (1-3) at every cycle, the network's
    #: roundness prediction (output unit 4, activation in [0, 1]) and the touch sensor (0/1)
    cycle_labels: tuple[int, ...] = ()
    roundness_prediction: tuple[float, ...] = ()
    touch: tuple[int, ...] = ()

    @classmethod
    def from_json(cls, data: dict) -> CueConflictRun:
        """Inverse of ``dataclasses.asdict`` (lists back to tuples)."""
        return cls(
            str(data["object_name"]),
            int(data["controller"]),
            int(data["trial"]),
            data["unit"],
            data["donor"],
            data["donor_object"],
            int(data["label"]),
            tuple(float(v) for v in data["final_words"]),  # type: ignore[arg-type]
            tuple(int(v) for v in data.get("cycle_labels", ())),
            tuple(float(v) for v in data.get("roundness_prediction", ())),
            tuple(int(v) for v in data.get("touch", ())),
        )


@dataclass(frozen=True)
class CueConflictResult:
    """All runs of a cue-conflict test: ``clean`` (one per object, controller, trial, plus the
    donors' own runs) and ``swapped`` (one per object, unit, donor, controller, trial)."""

    settings: CueConflictSettings
    n_controllers: int
    clean: tuple[CueConflictRun, ...]
    swapped: tuple[CueConflictRun, ...]

    @cached_property
    def _clean(self) -> dict[tuple[str, int, int], int]:
        return {(r.object_name, r.controller, r.trial): r.label for r in self.clean}

    @cached_property
    def _swapped(self) -> dict[tuple[str, str, str, int, int], CueConflictRun]:
        return {(r.object_name, r.unit, r.donor, r.controller, r.trial): r for r in self.swapped}

    def clean_label(self, name: str, controller: int, trial: int = 0) -> int:
        """The label (1-3) ``controller`` gives ``name`` with nothing swapped."""
        return self._clean[(name, controller, trial)]

    def run(self, name: str, unit: str, donor: str, controller: int, trial: int = 0) -> CueConflictRun:
        """The run of ``name`` with ``unit`` read from ``donor`` (KeyError if it was not run)."""
        return self._swapped[(name, unit, donor, controller, trial)]

    def label(self, name: str, unit: str, donor: str, controller: int, trial: int = 0) -> int:
        """The label (1-3) at the last cycle of :meth:`run`."""
        return self.run(name, unit, donor, controller, trial).label

    def follows_donor(self, run: CueConflictRun) -> bool | None:
        """True if the swapped run's label changed from the object's clean label to the donor's own
        clean label (same controller, trial); None when there is no donor label (:data:`ZERO`)."""
        if run.donor_object is None:
            return None
        own = self.clean_label(run.object_name, run.controller, run.trial)
        donor = self.clean_label(run.donor_object, run.controller, run.trial)
        return run.label == donor and run.label != own

    def changed(self, run: CueConflictRun) -> bool:
        """True if the swapped run's label differs from the object's clean label."""
        return run.label != self.clean_label(run.object_name, run.controller, run.trial)

    def clean_run(self, name: str, controller: int, trial: int = 0) -> CueConflictRun:
        """The clean run of ``name`` by ``controller`` (with its per-cycle traces)."""
        for r in self.clean:
            if (r.object_name, r.controller, r.trial) == (name, controller, trial):
                return r
        raise KeyError((name, controller, trial))

    def to_json(self) -> dict:
        """Plain JSON: the settings and every run."""
        return {
            "settings": dataclasses.asdict(self.settings),
            "n_controllers": self.n_controllers,
            "clean": [dataclasses.asdict(r) for r in self.clean],
            "swapped": [dataclasses.asdict(r) for r in self.swapped],
        }

    @classmethod
    def from_json(cls, data: dict) -> CueConflictResult:
        """Inverse of :meth:`to_json`; InputError (one line) for anything else."""
        try:
            raw = dict(data["settings"])
            for name in ("objects", "units", "donors"):
                raw[name] = tuple(raw[name])
            return cls(
                settings=CueConflictSettings(**raw),
                n_controllers=int(data["n_controllers"]),
                clean=tuple(CueConflictRun.from_json(r) for r in data["clean"]),
                swapped=tuple(CueConflictRun.from_json(r) for r in data["swapped"]),
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise InputError(f"not a cue-conflict result ({type(exc).__name__}: {exc})") from None


class _ReadOverride:
    """A policy that reads ``trace[k]`` (shape (T,), in [0, 1]) for sensor ``unit`` at cycle k and
    the world's reading for the other units, then lets ``policy`` act on it."""

    def __init__(self, policy: NetworkPolicy, unit: str, trace: np.ndarray):
        self.policy = policy
        self.index = SENSOR_NAMES.index(unit)
        self.trace = trace

    def __call__(self, k: int, sample: SensorSample) -> float:
        sensors = np.array(sample.sensors, dtype=float)
        sensors[self.index] = self.trace[k]
        return self.policy(k, dataclasses.replace(sample, sensors=sensors))


def swapped_trial(
    params: dict[str, np.ndarray],
    name: str,
    unit: str | None = None,
    trace: np.ndarray | None = None,
    offset: tuple[float, float] = (0.0, 0.0),
    cycles: int = N_CYCLES,
    world: WorldSettings = DEFAULT_SETTINGS,
    word_feedback: bool = True,
) -> OpenLoopTrial:
    """One open-loop run of ``name`` (no word input, roundness in the input) in which the network
    reads ``trace`` (shape (cycles,), values in [0, 1]) for the sensor ``unit`` at every cycle;
    ``unit=None`` is the clean run. ``offset`` (m) displaces the object on the desk."""
    policy = NetworkPolicy(params, None, True, word_feedback=word_feedback)
    acting: Callable[[int, SensorSample], float] = policy
    if unit is not None:
        check_choice(unit, "unit", CUE_UNITS)
        trace = np.asarray(trace, dtype=float)
        if trace.shape != (cycles,) or not np.all((trace >= 0) & (trace <= 1)):
            raise InputError(f"trace must be {cycles} values in [0, 1], not shape {trace.shape}")
        acting = _ReadOverride(policy, unit, trace)
    trial = run_trial(name, offset=offset, cycles=cycles, policy=acting, settings=world)
    return OpenLoopTrial.of_policy(trial, None, True, policy)


def _record(
    run: OpenLoopTrial,
    name: str,
    r: int,
    i: int,
    unit: str | None,
    donor: str | None,
    donor_object: str | None,
) -> CueConflictRun:
    """What is kept of one run: its label and final word outputs, with what was swapped; for a clean
    run also the label, the roundness prediction and the touch at every cycle."""
    w1, w2, w3 = (float(v) for v in run.word_outputs[-1])
    if unit is not None:
        return CueConflictRun(name, r, i, unit, donor, donor_object, run.label, (w1, w2, w3))
    return CueConflictRun(
        name,
        r,
        i,
        None,
        None,
        None,
        run.label,
        (w1, w2, w3),
        cycle_labels=tuple(int(v) for v in run.label_track),
        roundness_prediction=tuple(float(v) for v in run.outputs[:, ROUNDNESS_UNIT]),
        touch=tuple(int(v) for v in run.trial.sensors[:, SENSOR_NAMES.index("touch")]),
    )


def _clean_task(task: tuple) -> tuple[CueConflictRun, np.ndarray, np.ndarray]:
    """Worker: a clean run; returns it with what the network read (T, 5) and the scripted reach's
    sensors (T, 5) at the same offset (or an empty array when not asked for)."""
    params, r, name, i, s, world = task
    offset = s.offset(name, r, i)
    run = swapped_trial(
        params, name, offset=offset, cycles=s.cycles, world=world, word_feedback=s.word_feedback
    )
    scripted = np.zeros((0, 5))
    if s.donor_source == "scripted":
        scripted = run_trial(name, offset=offset, cycles=s.cycles, settings=world).sensors
    return _record(run, name, r, i, None, None, None), run.inputs[:, SENSORY_UNITS], scripted


def _swap_task(task: tuple) -> CueConflictRun:
    """Worker: one run with one unit read from a donor's trace."""
    params, r, name, i, unit, donor, donor_object, trace, s, world = task
    run = swapped_trial(
        params, name, unit, trace, s.offset(name, r, i), s.cycles, world, word_feedback=s.word_feedback
    )
    return _record(run, name, r, i, unit, donor, donor_object)


def run_cue_conflict(
    controllers: Sequence[dict[str, np.ndarray]],
    settings: CueConflictSettings | None = None,
    world: WorldSettings = DEFAULT_SETTINGS,
    workers: int = 1,
    progress: Callable[[int], None] | None = None,
) -> CueConflictResult:
    """Run the cue-conflict test (module docstring) for every controller; ``workers`` processes.

    First the clean run of every object and donor object (per controller and trial), then every
    swap. Returns a :class:`CueConflictResult`; the same whatever ``workers`` is.
    """
    s = settings or CueConflictSettings()
    check_type(s, "settings", CueConflictSettings, "a CueConflictSettings")
    check_type(world, "world", WorldSettings, "a WorldSettings")
    check_controllers(controllers)
    from icubwords_lib.base.workers import run_tasks  # the process pool only when a test is run

    resolved = (s.donor_object(n, d) for n in s.objects for d in s.donors)
    donor_objects = {name for name in resolved if name is not None}
    names = list(s.objects) + sorted(donor_objects - set(s.objects))
    runs = range(len(controllers))
    clean_tasks = [(controllers[r], r, n, i, s, world) for r in runs for n in names for i in range(s.trials)]
    clean_out = run_tasks(_clean_task, clean_tasks, workers, progress)
    traces = {}
    for rec, read, scripted in clean_out:
        traces[(rec.object_name, rec.controller, rec.trial)] = (
            scripted if s.donor_source == "scripted" else read
        )
    swap_tasks = []
    for r in runs:
        for n in s.objects:
            for unit in s.units:
                for d in s.donors:
                    donor_object = s.donor_object(n, d)
                    for i in range(s.trials):
                        if donor_object is None:
                            trace = np.zeros(s.cycles)
                        else:
                            trace = traces[(donor_object, r, i)][:, SENSOR_NAMES.index(unit)]
                        swap_tasks.append((controllers[r], r, n, i, unit, d, donor_object, trace, s, world))
    swapped = run_tasks(_swap_task, swap_tasks, workers, progress)
    return CueConflictResult(
        settings=s,
        n_controllers=len(controllers),
        clean=tuple(rec for rec, _, _ in clean_out),
        swapped=tuple(swapped),
    )


def _share(flags: Sequence[bool]) -> float | None:
    return float(np.mean(flags)) if flags else None


def cue_conflict_summary(result: CueConflictResult) -> dict:
    """Which unit decides, as plain JSON (shares are fractions in [0, 1], None where nothing counts).

    ``by_unit[unit][donor]``: over controllers, objects and trials, ``changed`` (the label differs
    from the clean run's) and ``follows_donor`` (it became the donor's own label; None for
    :data:`ZERO`). ``per_controller[r]``: ``changed[unit]`` over objects, donors and trials, and
    ``decides``: the units that change this controller's labels most often (empty if none does).
    ``labels[object]``: the clean labels, one per controller (trial 0).
    """
    s = result.settings
    by_unit: dict = {}
    for unit in s.units:
        by_unit[unit] = {}
        for d in s.donors:
            runs = [r for r in result.swapped if r.unit == unit and r.donor == d]
            follows = [result.follows_donor(r) for r in runs]
            by_unit[unit][d] = {
                "changed": _share([result.changed(r) for r in runs]),
                "follows_donor": _share([f for f in follows if f is not None]),
                "runs": len(runs),
            }
    per_controller = []
    for c in range(result.n_controllers):
        changed = {
            unit: _share([result.changed(r) for r in result.swapped if r.controller == c and r.unit == unit])
            for unit in s.units
        }
        top = max(changed.values())
        decides = [u for u, v in changed.items() if top and v == top]
        per_controller.append({"changed": changed, "decides": decides})
    labels = {n: [result.clean_label(n, c) for c in range(result.n_controllers)] for n in s.objects}
    return {"by_unit": by_unit, "per_controller": per_controller, "labels": labels}


def expected_label(name: str) -> int:
    """The label the paper gives ``name``: a training object's own word, a probe's Figure 8 label."""
    if name in PAPER_PROBE_LABELS:
        return PAPER_PROBE_LABELS[name]
    word = PRESETS[name].word
    if word is None:
        raise InputError(f"object {name!r} has no label in the paper; give a training object or a probe")
    return int(word) + 1  # words are numbered from 0, labels from 1


def cue_conflict_scores(result: CueConflictResult) -> dict[str, Interval]:
    """The test's scores, each with its 95 % interval over controllers (:mod:`.intervals`).

    ``label.NAME.clean``: share of ``NAME``'s clean runs (roundness in the input) that end with the
    paper's label (:func:`expected_label`); ``label.NAME.DONOR`` the same with the roundness unit
    reading ``DONOR``'s trace (``zero``: the probes without roundness; ``twin``: the look of the
    object that behaves the same); ``changed.UNIT.DONOR``: share of the runs, over every object,
    whose label the swap of ``UNIT`` changed.
    """
    s = result.settings
    names: list[str] = []
    columns: list[tuple[Callable[[CueConflictRun], bool], Callable[[CueConflictRun], bool]]] = []
    for name in s.objects:
        want = expected_label(name)
        names.append(f"label.{name}.clean")
        columns.append(
            (lambda r, n=name: r.unit is None and r.object_name == n, lambda r, w=want: r.label == w)
        )
        if "roundness" in s.units:
            for donor in s.donors:
                names.append(f"label.{name}.{donor}")
                columns.append(
                    (
                        lambda r, n=name, d=donor: (
                            r.object_name == n and r.unit == "roundness" and r.donor == d
                        ),
                        lambda r, w=want: r.label == w,
                    )
                )
    for unit in s.units:
        for donor in s.donors:
            names.append(f"changed.{unit}.{donor}")
            columns.append((lambda r, u=unit, d=donor: r.unit == u and r.donor == d, result.changed))
    # per controller: hits and counts of every score, columns (2 k, 2 k + 1)
    table = np.zeros((result.n_controllers, 2 * len(names)))
    for c in range(result.n_controllers):
        runs = [r for r in (*result.clean, *result.swapped) if r.controller == c]
        for k, (counted, hit) in enumerate(columns):
            chosen = [r for r in runs if counted(r)]
            table[c, 2 * k] = sum(hit(r) for r in chosen)
            table[c, 2 * k + 1] = len(chosen)
    return over_controllers(
        table, lambda t: [t[2 * k] / t[2 * k + 1] if t[2 * k + 1] else 0.0 for k in range(len(names))], names
    )
