"""The open-loop battery: the paper's generalisation tests (Ling, NoLing, position, size; Figure 6).

Every trial is one open-loop run of a trained controller (:mod:`icubwords_lib.experiments.open_loop`: the
policy, the word input and the success test), made by the one worker entry point
:func:`~icubwords_lib.experiments.open_loop.run_open_loop` and kept as its
:class:`~icubwords_lib.experiments.open_loop.RunRecord` (``kind`` is the condition).

Trial-to-trial variation (the paper: "given the variation of the initial
condition"): every trial displaces the object by a uniform random offset of at
most :attr:`BatterySettings.jitter` (5 mm) in x and y, drawn from a Generator seeded
by (seed, condition, controller, trial) (:func:`jitter_offset`, the probes' and the cue
conflict's jitter too), so results do not depend on the number of worker processes.
``position`` adds an offset along the hand's path, uniform
in +-10 cm (moving the object earlier or later on the hand's arc; a radial
offset of 10 cm would move it outside the hand's reach, where no controller
can succeed); ``size`` scales the object uniformly in 0.8 to 1.2. Trial i of
a condition uses object i mod 3 (sphere, box, cylinder): 100 trials are 34
spheres, 33 boxes, 33 cylinders. Roundness is available in all conditions.

One open-loop run (the policy, the trial, its record) is :mod:`icubwords_lib.experiments.open_loop`.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field, fields
from typing import TYPE_CHECKING

import numpy as np

from icubwords_lib.base.checks import check_cycles, check_float, check_seed, check_trials, check_type
from icubwords_lib.base.errors import InputError
from icubwords_lib.base.fileio import read_json
from icubwords_lib.base.workers import run_tasks
from icubwords_lib.experiments.open_loop import RunRecord, RunTask, run_open_loop
from icubwords_lib.learning.network import check_params
from icubwords_lib.sim.objects import MAX_SCALE, MIN_SCALE, TRAINING_OBJECTS, get_object
from icubwords_lib.sim.recording import N_CYCLES
from icubwords_lib.sim.world import DEFAULT_SETTINGS, MAX_OFFSET, WorldSettings, path_direction

if TYPE_CHECKING:
    from icubwords_lib.experiments.early_runs import EarlyRuns

CONDITIONS: tuple[str, ...] = ("ling", "noling", "position", "size")
_OFFSET_WHY = "with the jitter, offsets stay within the desk and the hand's reach"


@dataclass(frozen=True)
class BatterySettings:
    """How the open-loop battery is run (lengths in m, scale factors dimensionless)."""

    trials: int = 100
    jitter: float = 0.005
    position_range: float = 0.10
    size_range: float = 0.20
    tolerance: float = 0.1
    cycles: int = N_CYCLES
    seed: int = 0
    #: no-word trials: 0 at t = 0, then the network's own word output (False: 0 at every cycle)
    noling_word_feedback: bool = True
    #: ling trials: the word unit's input at t = 0 (0.1, as in ``mix_start_word`` training; 1 = in full)
    ling_start_word: float = 0.1

    def __post_init__(self) -> None:
        self.validate()

    def validate(self) -> None:
        """Raise InputError (one line) if a setting is out of range (checked when made)."""
        check_trials(self.trials)
        check_seed(self.seed)
        check_cycles(self.cycles)
        check_float(self.ling_start_word, "ling_start_word", 0, 1, lo_open=True)
        jitter = check_float(self.jitter, "jitter", 0, MAX_OFFSET, unit="m", why=_OFFSET_WHY)
        check_float(self.position_range, "position_range", 0, MAX_OFFSET - jitter, unit="m", why=_OFFSET_WHY)
        check_float(
            self.size_range,
            "size_range",
            0,
            1 - MIN_SCALE,
            why=f"scales stay in {MIN_SCALE:g} to {MAX_SCALE:g}",
        )
        check_float(self.tolerance, "tolerance", 0, 1, why="word outputs are in [0, 1]")
        check_type(self.noling_word_feedback, "noling_word_feedback", bool, "true or false")


def jitter_offset(
    seed: int, stream: int, controller: int, index: int, jitter: float
) -> tuple[tuple[float, float], np.random.Generator]:
    """The jitter offset (m, x and y, each uniform in +-``jitter``) of trial ``index`` of
    ``stream`` for ``controller``, and the Generator it was drawn from (a trial's further draws
    continue it).

    The one trial-to-trial variation of every open-loop experiment (module docstring): drawn
    from ``default_rng([seed, stream, controller, index])``; ``stream`` tells the experiments'
    trials apart (a battery condition's number, ``100 +`` a probe's number, a cue-conflict
    object's ``crc32``).
    """
    rng = np.random.default_rng([seed, stream, controller, index])
    dx, dy = rng.uniform(-jitter, jitter, size=2)
    return (float(dx), float(dy)), rng


def trial_conditions(
    condition: str,
    controller: int,
    index: int,
    test: BatterySettings,
    settings: WorldSettings = DEFAULT_SETTINGS,
) -> tuple[str, tuple[float, float], float]:
    """Object name, offset (m) and scale of trial ``index`` of ``condition`` for ``controller``.

    Drawn from ``default_rng([seed, condition number, controller, index])``
    (:func:`jitter_offset`).
    """
    if condition not in CONDITIONS:
        raise InputError(f"unknown condition {condition!r}; allowed: {', '.join(CONDITIONS)}")
    offset, rng = jitter_offset(test.seed, CONDITIONS.index(condition), controller, index, test.jitter)
    name = TRAINING_OBJECTS[index % len(TRAINING_OBJECTS)]
    scale = 1.0
    if condition == "position":
        along = rng.uniform(-test.position_range, test.position_range)
        heading = path_direction(settings)
        offset = (offset[0] + along * math.cos(heading), offset[1] + along * math.sin(heading))
    elif condition == "size":
        scale = float(rng.uniform(1.0 - test.size_range, 1.0 + test.size_range))
    return name, (float(offset[0]), float(offset[1])), scale


def battery_task(
    condition: str,
    controller: int,
    index: int,
    params: dict[str, np.ndarray],
    test: BatterySettings,
    settings: WorldSettings = DEFAULT_SETTINGS,
) -> RunTask:
    """Trial ``index`` of ``condition`` for ``controller`` (:func:`trial_conditions`) as a task of
    :func:`~icubwords_lib.experiments.open_loop.run_open_loop`: the word at t = 0 in ``ling``, none
    otherwise."""
    name, offset, scale = trial_conditions(condition, controller, index, test, settings)
    return RunTask(
        kind=condition,
        controller=controller,
        index=index,
        params=params,
        obj=name,
        word=get_object(name).word if condition == "ling" else None,
        offset=offset,
        scale=scale,
        cycles=test.cycles,
        world=settings,
        word_feedback=test.noling_word_feedback,
        start_word=test.ling_start_word,
        tolerance=test.tolerance,
    )


@dataclass
class BatteryResult:
    """The generalisation battery: every trial's record (``kind`` is its condition);
    ``success(condition)`` is an (R, trials) bool array."""

    test: BatterySettings
    conditions: tuple[str, ...]
    n_controllers: int
    outcomes: list[RunRecord] = field(default_factory=list)

    def _trial_matrix(self, condition: str, value: Callable[[RunRecord], bool]) -> np.ndarray:
        """(R, trials) bool array of ``value(outcome)`` for one condition."""
        out = np.zeros((self.n_controllers, self.test.trials), dtype=bool)
        for o in self.outcomes:
            if o.kind == condition:
                out[o.controller, o.index] = value(o)
        return out

    def _by_object(self, matrix: np.ndarray) -> dict[str, np.ndarray]:
        """Per training object, the mean over its trials of an (R, trials) array, shape (R,) each."""
        obj = np.arange(self.test.trials) % len(TRAINING_OBJECTS)  # trial i uses object i mod 3
        return {
            name: matrix[:, obj == i].mean(axis=1)
            for i, name in enumerate(TRAINING_OBJECTS)
            if np.any(obj == i)
        }

    def success(self, condition: str) -> np.ndarray:
        """(R, trials) bool array of successes for one condition."""
        return self._trial_matrix(condition, lambda o: o.success)

    def rates(self, condition: str) -> np.ndarray:
        """Success rate (0 to 1) per controller, shape (R,)."""
        return self.success(condition).mean(axis=1)

    def touched(self, condition: str) -> np.ndarray:
        """(R, trials) bool array: did the hand touch the object at any cycle of the trial?"""
        return self._trial_matrix(condition, lambda o: o.touched)

    def touch_by_object(self, condition: str) -> dict[str, np.ndarray]:
        """Fraction of trials (0 to 1) in which the hand touched the object, per controller, per object."""
        return self._by_object(self.touched(condition))

    def rates_by_object(self, condition: str) -> dict[str, np.ndarray]:
        """Success rate per controller for each training object."""
        return self._by_object(self.success(condition))


def check_controllers(controllers: object) -> None:
    """Raise InputError unless ``controllers`` is a non-empty list of controllers' parameters
    (:func:`icubwords_lib.learning.network.check_params`), as ``training_files.load_controller_list``
    gives."""
    if isinstance(controllers, dict) or not isinstance(controllers, Sequence) or not controllers:
        raise InputError(
            f"controllers must be a non-empty list of parameter dicts (load_controller_list gives one), "
            f"not {type(controllers).__name__} {str(controllers)[:40]}"
        )
    for i, params in enumerate(controllers):
        check_params(params, f"controller {i}")


def battery_tasks(
    controllers: Mapping[int, dict[str, np.ndarray]],
    test: BatterySettings,
    conditions: Sequence[str],
    settings: WorldSettings,
) -> list[RunTask]:
    """The tasks (:func:`battery_task`) for the controllers ``{index: params}``: condition by
    condition, controller by controller, trial by trial."""
    return [
        battery_task(c, r, i, params, test, settings)
        for c in conditions
        for r, params in controllers.items()
        for i in range(test.trials)
    ]


def run_battery(
    controllers: Sequence[dict[str, np.ndarray]],
    test: BatterySettings | None = None,
    conditions: Sequence[str] = CONDITIONS,
    workers: int = 1,
    settings: WorldSettings = DEFAULT_SETTINGS,
    progress: Callable[[int], None] | None = None,
    early: EarlyRuns | None = None,
) -> BatteryResult:
    """Run ``test.trials`` trials of each condition for each controller (see the module docstring).

    ``early``: the trials already started while the controllers trained
    (:class:`icubwords_lib.experiments.early_runs.EarlyRuns`); those started for exactly these parameters and
    settings are taken from it, the others run in its pool. The outcomes are the same as without.
    """
    test = test or BatterySettings()
    check_type(test, "test", BatterySettings, "a BatterySettings")
    test.validate()
    check_controllers(controllers)
    check_type(settings, "settings", WorldSettings, "a WorldSettings")
    if isinstance(conditions, str) or not isinstance(conditions, Sequence) or not conditions:
        raise InputError(f"conditions {conditions!r} is not allowed; give a list of: {', '.join(CONDITIONS)}")
    for c in conditions:
        if c not in CONDITIONS:
            raise InputError(f"unknown condition {c!r}; allowed: {', '.join(CONDITIONS)}")
    if early is None or not early.matches(test, settings, conditions):
        tasks = battery_tasks(dict(enumerate(controllers)), test, conditions, settings)
        outcomes = run_tasks(run_open_loop, tasks, workers, progress)
    else:
        outcomes = early.outcomes(controllers, progress)
    return BatteryResult(
        test=test, conditions=tuple(conditions), n_controllers=len(controllers), outcomes=outcomes
    )


def battery_summary(battery: BatteryResult) -> dict:
    """Plain-JSON summary per condition: success rates per controller and by object, and the
    fraction of trials in which the hand touched the object (``touched``, ``touched_by_object``)."""
    return {
        "settings": asdict(battery.test),
        "conditions": {
            c: {
                "rates": [float(v) for v in battery.rates(c)],
                "mean": float(battery.rates(c).mean()),
                "std": float(battery.rates(c).std()),
                "by_object": {k: [float(x) for x in v] for k, v in battery.rates_by_object(c).items()},
                "touched": [float(v) for v in battery.touched(c).mean(axis=1)],
                "touched_by_object": {
                    k: [float(x) for x in v] for k, v in battery.touch_by_object(c).items()
                },
            }
            for c in battery.conditions
        },
    }


#: The lists of fractions in [0, 1] of each condition of a battery summary, one per controller; the
#: ``*_by_object`` ones hold such a list for each training object.
_RATE_LISTS = ("rates", "touched")
_RATE_LISTS_BY_OBJECT = ("by_object", "touched_by_object")


def check_battery_summary(summary: object, where: str, n_controllers: int | None = None) -> dict:
    """Return ``summary`` if it is a :func:`battery_summary`, with every key its readers use; else
    InputError naming ``where`` and the first bad key.

    Checked: ``settings`` (the :class:`BatterySettings`), and for every condition ``rates`` and
    ``touched`` (fractions in [0, 1], one per controller, ``n_controllers`` of them if given),
    ``by_object`` and ``touched_by_object`` (such a list for each training object).
    """
    conditions = summary.get("conditions") if isinstance(summary, dict) else None
    if not isinstance(conditions, dict):
        raise InputError(f"{where} is not a battery summary: it has no object 'conditions' (see 'test')")
    counts = set()
    for c in CONDITIONS:
        entry = conditions.get(c)
        rates = entry.get("rates") if isinstance(entry, dict) else None
        if not _is_rate_list(rates):
            raise InputError(f"{where}: conditions.{c}.rates must be a list of success rates in [0, 1]")
        counts.add(len(rates))
    if len(counts) > 1 or (n_controllers is not None and counts != {n_controllers}):
        expected = f"{n_controllers}, as the controllers file" if n_controllers is not None else "one count"
        raise InputError(f"{where} holds rates for {sorted(counts)} controllers; expected {expected}")
    (n,) = counts
    for c, entry in conditions.items():
        if c not in CONDITIONS or not isinstance(entry, dict):
            raise InputError(f"{where}: conditions.{c} is not a condition; allowed: {', '.join(CONDITIONS)}")
        for key in _RATE_LISTS:
            if not _is_rate_list(entry.get(key), n):
                raise InputError(f"{where}: conditions.{c}.{key} must be a list of {n} fractions in [0, 1]")
        for key in _RATE_LISTS_BY_OBJECT:
            by_object = entry.get(key)
            if not isinstance(by_object, dict) or set(by_object) - set(TRAINING_OBJECTS) or not by_object:
                raise InputError(
                    f"{where}: conditions.{c}.{key} must be an object with a list for each of "
                    f"{', '.join(TRAINING_OBJECTS)}"
                )
            for name, values in by_object.items():
                if not _is_rate_list(values, n):
                    raise InputError(
                        f"{where}: conditions.{c}.{key}.{name} must be a list of {n} fractions in [0, 1]"
                    )
    settings = summary.get("settings")
    if not isinstance(settings, dict):
        raise InputError(f"{where}: settings must be an object (the battery's settings)")
    known = {f.name for f in fields(BatterySettings)}
    try:
        BatterySettings(**{k: v for k, v in settings.items() if k in known})
    except (InputError, TypeError) as exc:
        raise InputError(f"{where}: settings are not a battery's settings ({exc})") from None
    return summary


def _is_rate(v: object) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and 0 <= v <= 1


def _is_rate_list(values: object, n: int | None = None) -> bool:
    """True if ``values`` is a non-empty list of fractions in [0, 1] (``n`` of them if given)."""
    return (
        isinstance(values, list)
        and bool(values)
        and (n is None or len(values) == n)
        and all(_is_rate(v) for v in values)
    )


def load_battery_summary(path: str | os.PathLike[str], n_controllers: int | None = None) -> dict:
    """Read and check a ``battery.json`` written by ``test`` (see :func:`check_battery_summary`)."""
    return check_battery_summary(read_json(path, "battery"), f"battery file {str(path)!r}", n_controllers)
