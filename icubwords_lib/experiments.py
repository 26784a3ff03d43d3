"""Open-loop tests: the trained network drives the simulated robot (the paper's Figure 2B).

Each cycle the network reads the real sensors and a word input; its shoulder
output becomes the shoulder's target angle for the next cycle, the neck stays
with the fixation routine, and all eight outputs (the predicted next input:
the word outputs and the roundness prediction among them) and the hidden
activations are recorded.

Word input (decided and measured; ``docs/training_decisions.md``, section "Open-loop
tests: Ling vs NoLing"). The paper gives the word "explicitly only at the beginning
of the sequence" in training, with m = 0.1 m* + 0.9 m+; "Ling" is "identical to the
training process", and in "NoLing" "the linguistic input is set to zero". Read
together with the training decision (the word enters at t = 0 as 0.1 m*, and after
that only the network's own word output m+ is fed back):

* ``ling``: the word unit's input at t = 0 is 0.1 (:attr:`BatterySettings.ling_start_word`,
  as in training), after that the network's own word output of the previous cycle;
* ``noling`` and the variation conditions: the external word is 0; the network's own
  word output of the previous cycle still flows back (0 at t = 0)
  (:attr:`BatterySettings.noling_word_feedback`). With ``noling_word_feedback=False``
  (word input 0 at every cycle) NoLing fails in most trials (measured in the docs
  section above).

Trial-to-trial variation (the paper: "given the variation of the initial
condition"): every trial displaces the object by a uniform random offset of at
most :attr:`BatterySettings.jitter` (5 mm) in x and y, drawn from a Generator seeded
by (seed, condition, controller, trial), so results do not depend on the number
of worker processes. ``position`` adds an offset along the hand's path, uniform
in +-10 cm (moving the object earlier or later on the hand's arc; a radial
offset of 10 cm would move it outside the hand's reach, where no controller
can succeed); ``size`` scales the object uniformly in 0.8 to 1.2. Trial i of
a condition uses object i mod 3 (sphere, box, cylinder): 100 trials are 34
spheres, 33 boxes, 33 cylinders. Roundness is available in all conditions.

Success (the paper: "at the end of 30 sensorimotor cycles ... the activation
of the output units were the same as the desired output ... a deviation of
+-0.1 was allowed for every output unit"): the three word outputs at the last
cycle are each within :attr:`BatterySettings.tolerance` of the object's one-hot
word. Only the word units are checked: the desired value of the sensory
outputs depends on the varied world (where the arm stops, where the object
rolls), so there is no fixed "desired output" for them; their prediction error
at the last cycle is recorded beside (``final_prediction_error``).
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field, fields
from typing import TYPE_CHECKING

import numpy as np

from .checks import check_cycles, check_float, check_seed, check_trials, check_type
from .errors import InputError
from .fileio import read_json
from .network import (
    N_SENSORS,
    SENSORY_UNITS,
    WORD_UNITS,
    check_params,
    hidden_size,
    initial_hidden,
    step,
    word_count,
)
from .objects import MAX_SCALE, MIN_SCALE, TRAINING_OBJECTS, ObjectSpec, get_object
from .recording import N_CYCLES, Trial, run_trial
from .workers import run_tasks

if TYPE_CHECKING:
    from .early_runs import EarlyRuns
from .world import DEFAULT_SETTINGS, MAX_OFFSET, SENSOR_NAMES, Reading, WorldSettings, path_direction

CONDITIONS: tuple[str, ...] = ("ling", "noling", "position", "size")
_OFFSET_WHY = "with the jitter, offsets stay within the desk and the hand's reach"

ROUNDNESS = SENSOR_NAMES.index("roundness")
WORD_SLICE = WORD_UNITS  # the word units (network.UNIT_NAMES): every unit after the sensory ones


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


def word_success(final_words: Sequence[float], correct_word: int, tolerance: float = 0.1) -> bool:
    """The paper's success test: each of the word outputs (activations in [0, 1]; the paper has
    three, :data:`~icubwords_lib.network.N_WORDS`) within ``tolerance`` of the one-hot word of
    ``correct_word`` (0, 1 or 2)."""
    final = np.asarray(final_words, dtype=float)
    desired = np.eye(final.shape[-1])[int(correct_word)]
    return bool(np.all(np.abs(final - desired) <= tolerance))


@dataclass
class OpenLoopTrial:
    """One open-loop trial: the world's record plus the network's side.

    ``inputs`` (T, 8) what the network read; ``outputs`` (T, 8) what it produced
    (output k predicts reading k + 1; output k's shoulder unit was the target
    after reading k); ``hidden`` (T, 10).
    """

    trial: Trial
    word: int | None
    roundness_input: bool
    inputs: np.ndarray
    outputs: np.ndarray
    hidden: np.ndarray

    @classmethod
    def of_policy(
        cls, trial: Trial, word: int | None, roundness_input: bool, policy: NetworkPolicy
    ) -> OpenLoopTrial:
        """The trial with what ``policy`` read, produced and held at every cycle (copied)."""
        return cls(
            trial=trial,
            word=word,
            roundness_input=roundness_input,
            inputs=np.array(policy.inputs),
            outputs=np.array(policy.outputs),
            hidden=np.array(policy.hidden),
        )

    @property
    def word_outputs(self) -> np.ndarray:
        """The word outputs over the cycles, shape (T, number of words): (T, 3) in the paper's layout."""
        return self.outputs[:, WORD_SLICE]

    @property
    def label(self) -> int:
        """The label (1, 2 or 3) the network gives at the last cycle: its largest word output."""
        return int(np.argmax(self.outputs[-1, WORD_SLICE])) + 1

    @property
    def label_track(self) -> list[int]:
        """The label (1-3, the largest word output) at every cycle: length T."""
        return [int(v) + 1 for v in np.argmax(self.word_outputs, axis=1)]

    def success(self, correct_word: int, tolerance: float = 0.1) -> bool:
        """True when every word output at the last cycle is within ``tolerance`` of the one-hot word."""
        return word_success(self.outputs[-1, WORD_SLICE], correct_word, tolerance)

    @property
    def final_prediction_error(self) -> float:
        """Largest |predicted - actual| of the five sensory units over the last predicted cycle."""
        return float(np.max(np.abs(self.outputs[-2, SENSORY_UNITS] - self.inputs[-1, SENSORY_UNITS])))


class NetworkPolicy:
    """A trained controller as a world policy (see the module docstring for the word input).

    Call it with (cycle index, reading); it returns the next shoulder target, scaled
    to [0, 1], and records what the network read and produced.
    """

    def __init__(
        self,
        params: dict[str, np.ndarray],
        word: int | None,
        roundness_input: bool = True,
        word_feedback: bool = True,
        start_word: float = 0.1,
    ):
        self.params = check_params(params)
        self.start_word = check_float(start_word, "start_word", 0.0, 1.0)
        n_words = word_count(self.params)
        whole = isinstance(word, int | np.integer) and not isinstance(word, bool)
        if word is not None and not (whole and 0 <= word < n_words):
            named = f" ({', '.join(TRAINING_OBJECTS)})" if n_words == len(TRAINING_OBJECTS) else ""
            choices = ", ".join(str(i) for i in range(n_words))
            raise InputError(f"word {word!r} is not allowed; give {choices}{named} or None")
        for name, flag in (("roundness_input", roundness_input), ("word_feedback", word_feedback)):
            check_type(flag, name, bool, "True or False")
        self.word = word
        self.word_feedback = word_feedback
        self.roundness_input = roundness_input
        self.h = initial_hidden(n_hidden=hidden_size(params))
        self.n_units = N_SENSORS + n_words  # inputs and outputs
        self.inputs: list[np.ndarray] = []
        self.outputs: list[np.ndarray] = []
        self.hidden: list[np.ndarray] = []

    def __call__(self, k: int, reading: Reading) -> float:
        x = np.zeros(self.n_units)
        x[SENSORY_UNITS] = reading.sensors
        if not self.roundness_input:
            x[ROUNDNESS] = 0.0
        if self.word is not None:
            if k == 0:
                x[N_SENSORS + self.word] = self.start_word
            else:
                x[WORD_SLICE] = self.outputs[-1][WORD_SLICE]
        elif self.word_feedback and k > 0:
            x[WORD_SLICE] = self.outputs[-1][WORD_SLICE]
        y, self.h = step(self.params, x, self.h)
        self.inputs.append(x)
        self.outputs.append(y)
        self.hidden.append(self.h)
        return float(y[0])


def open_loop_trial(
    params: dict[str, np.ndarray],
    obj: str | ObjectSpec,
    word: int | None = None,
    offset: tuple[float, float] = (0.0, 0.0),
    scale: float = 1.0,
    roundness_input: bool = True,
    cycles: int = N_CYCLES,
    settings: WorldSettings = DEFAULT_SETTINGS,
    frames: bool = False,
    frame_size: tuple[int, int] = (320, 240),
    word_feedback: bool = True,
    start_word: float = 0.1,
) -> OpenLoopTrial:
    """Run one controller on the robot for ``cycles`` cycles (fresh pybullet client).

    ``word`` is the index 0, 1, 2 given at t = 0 (``ling``), or None (no word input).
    ``word_feedback`` (only with ``word=None``): word input 0 at t = 0, then the
    network's own word output of the previous cycle (the default; False: 0 at every cycle).
    ``start_word``: the value of the word unit at t = 0 when ``word`` is given (default 0.1, as in training).
    """
    policy = NetworkPolicy(params, word, roundness_input, word_feedback=word_feedback, start_word=start_word)
    trial = run_trial(
        obj,
        offset=offset,
        scale=scale,
        cycles=cycles,
        policy=policy,
        settings=settings,
        frames=frames,
        frame_size=frame_size,
    )
    return OpenLoopTrial.of_policy(trial, word, roundness_input, policy)


def trial_conditions(
    condition: str,
    controller: int,
    index: int,
    test: BatterySettings,
    settings: WorldSettings = DEFAULT_SETTINGS,
) -> tuple[str, tuple[float, float], float]:
    """Object name, offset (m) and scale of trial ``index`` of ``condition`` for ``controller``.

    Drawn from ``default_rng([seed, condition number, controller, index])``.
    """
    if condition not in CONDITIONS:
        raise InputError(f"unknown condition {condition!r}; allowed: {', '.join(CONDITIONS)}")
    rng = np.random.default_rng([test.seed, CONDITIONS.index(condition), controller, index])
    name = TRAINING_OBJECTS[index % len(TRAINING_OBJECTS)]
    offset = rng.uniform(-test.jitter, test.jitter, size=2)
    scale = 1.0
    if condition == "position":
        along = rng.uniform(-test.position_range, test.position_range)
        heading = path_direction(settings)
        offset = offset + along * np.array([math.cos(heading), math.sin(heading)])
    elif condition == "size":
        scale = float(rng.uniform(1.0 - test.size_range, 1.0 + test.size_range))
    return name, (float(offset[0]), float(offset[1])), scale


@dataclass
class TrialOutcome:
    """What the battery keeps of one trial."""

    condition: str
    controller: int
    index: int
    object_name: str
    offset: tuple[float, float]
    scale: float
    success: bool
    label: int
    final_words: tuple[float, float, float]
    final_prediction_error: float
    first_contact: int | None


def run_battery_task(task: tuple) -> TrialOutcome:
    """Worker entry point: one battery trial, a task of :func:`battery_tasks` (module level so that
    it pickles)."""
    condition, controller, index, params, test, settings = task
    name, offset, scale = trial_conditions(condition, controller, index, test, settings)
    word = get_object(name).word
    result = open_loop_trial(
        params,
        name,
        word=word if condition == "ling" else None,
        offset=offset,
        scale=scale,
        cycles=test.cycles,
        settings=settings,
        word_feedback=test.noling_word_feedback,
        start_word=test.ling_start_word,
    )
    return TrialOutcome(
        condition=condition,
        controller=controller,
        index=index,
        object_name=name,
        offset=offset,
        scale=scale,
        success=result.success(word, test.tolerance),
        label=result.label,
        final_words=tuple(float(v) for v in result.word_outputs[-1]),
        final_prediction_error=result.final_prediction_error,
        first_contact=result.trial.first_contact,
    )


@dataclass
class BatteryResult:
    """The generalisation battery: ``success[condition]`` is an (R, trials) bool array."""

    test: BatterySettings
    conditions: tuple[str, ...]
    n_controllers: int
    outcomes: list[TrialOutcome] = field(default_factory=list)

    def _trial_matrix(self, condition: str, value: Callable[[TrialOutcome], bool]) -> np.ndarray:
        """(R, trials) bool array of ``value(outcome)`` for one condition."""
        out = np.zeros((self.n_controllers, self.test.trials), dtype=bool)
        for o in self.outcomes:
            if o.condition == condition:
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
        return self._trial_matrix(condition, lambda o: o.first_contact is not None)

    def touch_by_object(self, condition: str) -> dict[str, np.ndarray]:
        """Fraction of trials (0 to 1) in which the hand touched the object, per controller, per object."""
        return self._by_object(self.touched(condition))

    def rates_by_object(self, condition: str) -> dict[str, np.ndarray]:
        """Success rate per controller for each training object."""
        return self._by_object(self.success(condition))


def check_controllers(controllers: object) -> None:
    """Raise InputError unless ``controllers`` is a non-empty list of controllers' parameters
    (:func:`icubwords_lib.network.check_params`), as ``training_files.load_controller_list`` gives."""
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
) -> list[tuple]:
    """The tasks of :func:`run_battery_task` for the controllers ``{index: params}``: condition by
    condition, controller by controller, trial by trial."""
    return [
        (c, r, i, params, test, settings)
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
    (:class:`icubwords_lib.early_runs.EarlyRuns`); those started for exactly these parameters and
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
        outcomes = run_tasks(run_battery_task, tasks, workers, progress)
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
