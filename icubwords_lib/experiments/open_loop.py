"""One open-loop run: the trained network drives the simulated robot (the paper's Figure 2B).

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

* ``ling``: the word unit's input at t = 0 is 0.1
  (:attr:`~icubwords_lib.experiments.battery.BatterySettings.ling_start_word`, as in training), after that
  the network's own word output of the previous cycle;
* ``noling`` and the variation conditions: the external word is 0; the network's own
  word output of the previous cycle still flows back (0 at t = 0)
  (:attr:`~icubwords_lib.experiments.battery.BatterySettings.noling_word_feedback`). With
  ``noling_word_feedback=False`` (word input 0 at every cycle) NoLing fails in most trials
  (measured in the docs section above).

Success (the paper: "at the end of 30 sensorimotor cycles ... the activation
of the output units were the same as the desired output ... a deviation of
+-0.1 was allowed for every output unit"): the three word outputs at the last
cycle are each within ``tolerance`` (0.1) of the object's one-hot word. Only the
word units are checked: the desired value of the sensory outputs depends on the
varied world (where the arm stops, where the object rolls), so there is no fixed
"desired output" for them; their prediction error at the last cycle is kept beside
(:attr:`OpenLoopTrial.final_prediction_error`).

Every open-loop run that an experiment makes in a worker process is a :class:`RunTask`
run by :func:`run_open_loop`, the one worker entry point: the battery
(:mod:`icubwords_lib.experiments.battery`), the probes and the meaning map
(:mod:`icubwords_lib.experiments.analysis`)
and the sweep (:mod:`icubwords_lib.runs.sweep_runner`). It returns a :class:`RunRecord`, the one
record of a run that the findings (:mod:`icubwords_lib.findings.judge`) judge.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from icubwords_lib.base.checks import check_float, check_type
from icubwords_lib.base.errors import InputError
from icubwords_lib.learning.network import (
    N_SENSORS,
    ROUNDNESS_UNIT,
    SENSORY_UNITS,
    WORD_UNITS,
    check_params,
    hidden_size,
    initial_hidden,
    step,
    word_count,
)
from icubwords_lib.sim.objects import TRAINING_OBJECTS, ObjectSpec, get_object
from icubwords_lib.sim.recording import N_CYCLES, Trial, run_trial
from icubwords_lib.sim.world import DEFAULT_SETTINGS, SensorSample, WorldSettings

WORD_SLICE = WORD_UNITS  # the word units (network.UNIT_NAMES): every unit after the sensory ones


def word_success(final_words: Sequence[float], correct_word: int, tolerance: float = 0.1) -> bool:
    """The paper's success test: each of the word outputs (activations in [0, 1]; the paper has
    three, :data:`~icubwords_lib.learning.network.N_WORDS`) within ``tolerance`` of the one-hot word of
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

    def __call__(self, k: int, sample: SensorSample) -> float:
        x = np.zeros(self.n_units)
        x[SENSORY_UNITS] = sample.sensors
        if not self.roundness_input:
            x[ROUNDNESS_UNIT] = 0.0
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


# --------------------------------------------------------------------------- around the contact
#: The roundness dip is measured from the mean of this many outputs before the first contact
#: (3 cycles = 1.5 s)...
DIP_BEFORE = 3
#: ...to the lowest of this many outputs from the first contact on (6 cycles = 3 s).
DIP_AFTER = 6


def roundness_around_contact(
    roundness_prediction: Sequence[float], first_contact: int | None
) -> tuple[float, float] | None:
    """(mean of the last :data:`DIP_BEFORE` roundness outputs before the first contact, lowest of
    the :data:`DIP_AFTER` outputs from it on), activations in [0, 1]; None for a run that never
    touches or touches at its first reading (no output before contact)."""
    if first_contact is None or first_contact < 1:
        return None
    rp = np.asarray(roundness_prediction, dtype=float)
    after = rp[first_contact : first_contact + DIP_AFTER]
    if not after.size:
        return None
    return float(np.mean(rp[max(0, first_contact - DIP_BEFORE) : first_contact])), float(np.min(after))


@dataclass(frozen=True)
class RunRecord:
    """What the experiments and the findings keep of one open-loop run (:func:`run_open_loop`).

    ``kind``: which protocol the run belongs to (the battery's conditions ``"ling"``, ``"noling"``,
    ``"position"``, ``"size"``; the sweep's ``"noround"``, ``"probe"``, ``"probe-noround"``;
    ``"map"``); ``controller`` and ``index``: the controller's and the run's number in it;
    ``word``: the object's own word index (0, 1, 2) for a training object, None otherwise;
    ``labels``: the label (1 to the number of words: the largest word output) at every cycle,
    length T; ``first_contact``: index of the first reading with touch, or None;
    ``success``: the paper's success test at the last cycle (False without a word of its own);
    ``roundness_prediction``: the roundness output (activation in [0, 1]) at every cycle,
    length T; ``moved``: how far the object moved from its start by the last cycle (m), None
    when not kept (a sweep's cell files do not store it).
    """

    kind: str
    controller: int
    index: int
    object_name: str
    word: int | None
    labels: tuple[int, ...]
    first_contact: int | None
    success: bool
    roundness_prediction: tuple[float, ...]
    moved: float | None = None

    @classmethod
    def of_trial(
        cls,
        run: OpenLoopTrial,
        kind: str,
        controller: int,
        index: int,
        word: int | None,
        tolerance: float = 0.1,
    ) -> RunRecord:
        """The record of ``run``, an object whose own word is ``word`` (None: it has none); the
        success is tested against that word within ``tolerance``."""
        return cls(
            kind=kind,
            controller=controller,
            index=index,
            object_name=run.trial.object_name,
            word=word,
            labels=tuple(run.label_track),
            first_contact=run.trial.first_contact,
            success=run.success(word, tolerance) if word is not None else False,
            roundness_prediction=tuple(float(v) for v in run.outputs[:, ROUNDNESS_UNIT]),
            moved=float(run.trial.displacement[-1]),
        )

    @property
    def touched(self) -> bool:
        """True when the hand touched the object at some cycle."""
        return self.first_contact is not None

    @property
    def final_label(self) -> int:
        """The label at the last cycle."""
        return self.labels[-1]

    @property
    def own_label(self) -> int:
        """The label of the object's own word (1 for the sphere); ValueError for an object without one."""
        if self.word is None:
            raise ValueError(f"run of {self.object_name!r} has no word of its own (a probe?)")
        return self.word + 1


@dataclass(frozen=True)
class RunTask:
    """One open-loop run to make in a worker (:func:`run_open_loop`); see :func:`open_loop_trial`
    for the run's arguments. ``kind``, ``controller`` and ``index`` name it in its record;
    ``tolerance``: of the success test."""

    kind: str
    controller: int
    index: int
    params: dict[str, np.ndarray]
    obj: str | ObjectSpec
    word: int | None = None
    offset: tuple[float, float] = (0.0, 0.0)
    scale: float = 1.0
    roundness_input: bool = True
    cycles: int = N_CYCLES
    world: WorldSettings = DEFAULT_SETTINGS
    word_feedback: bool = True
    start_word: float = 0.1
    tolerance: float = 0.1


def run_open_loop(task: RunTask) -> RunRecord:
    """Worker entry point of every experiment: run ``task`` (a fresh pybullet client) and return its
    record. A pure function of the task, so results do not depend on where or in which order it runs."""
    run = open_loop_trial(
        task.params,
        task.obj,
        word=task.word,
        offset=task.offset,
        scale=task.scale,
        roundness_input=task.roundness_input,
        cycles=task.cycles,
        settings=task.world,
        word_feedback=task.word_feedback,
        start_word=task.start_word,
    )
    own = get_object(task.obj).word
    return RunRecord.of_trial(run, task.kind, task.controller, task.index, own, task.tolerance)
