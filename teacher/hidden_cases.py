"""The hidden cases of the course's "your task" exercises: the teacher's, never in the student release.

The public check of an exercise (``course.check``) prints what it tried and what it wanted, so an
answer could hard-code those results. When the teacher's folder is present, the grader
(``python -m icubwords_lib grade`` and ``grade-all``) also calls the student's function on the
cases below and compares each result with the worked solution's (``solutions.py`` beside this
file); an exercise is right only when its public check and every hidden case pass.

:data:`HIDDEN_CASES` maps an exercise id to a function of the notebook variables its check reads
(``Exercise.context``, in that order) that returns the cases
(:class:`icubwords_lib.course.teacher.HiddenCase`). The inputs differ from the public check's:
other trials, shapes, seeds, words and objects. The exercise that takes a value (1.2) has
none: their check computes the value from the notebook's own results.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence

import numpy as np

from icubwords_lib.course.teacher import HiddenCase
from icubwords_lib.learning.network import N_HIDDEN, N_INPUT, UNIT_NAMES, init_params
from icubwords_lib.sim.objects import get_object
from icubwords_lib.sim.recording import Trial
from icubwords_lib.sim.world import World, WorldSettings

#: Column of the touch sensor in ``Trial.sensors``.
TOUCH = 3


def _with_touch(trial: Trial, cycles: Sequence[int]) -> Trial:
    """A copy of ``trial`` whose touch sensor is 1 exactly at ``cycles``."""
    sensors = np.array(trial.sensors, dtype=float)
    sensors[:, TOUCH] = 0.0
    sensors[list(cycles), TOUCH] = 1.0
    return dataclasses.replace(trial, sensors=sensors)


def _distance_cases(trials: Sequence[Trial]) -> list[HiddenCase]:
    """Objects the public check does not move: one that starts away from the desk's origin and moves
    diagonally towards negative x, one that slides in a square and ends 0.1 m from its start, and a
    trial of 4 readings."""
    base = trials[1]
    start = np.array([-0.2, 0.35, 0.8])
    diagonal = np.linspace(start, start + [-0.12, -0.09, 0.0], len(base.t))
    square = np.repeat(start[None], len(base.t), axis=0)
    square[5:, 0] += 0.2
    square[10:, 1] += 0.2
    square[15:, 0] -= 0.2
    square[20:, 1] -= 0.1
    short = np.array([[0.1, 0.1, 0.8], [0.1, 0.1, 0.9], [0.14, 0.13, 0.8], [0.16, 0.18, 0.8]])
    return [
        HiddenCase.of("an object moved 0.15 m diagonally", dataclasses.replace(base, object_xyz=diagonal)),
        HiddenCase.of(
            "an object slid round a square, ending 0.1 m from its start",
            dataclasses.replace(base, object_xyz=square),
        ),
        HiddenCase.of(
            "a trial of 4 readings",
            dataclasses.replace(base, object_xyz=short, t=base.t[:4], sensors=base.sensors[:4]),
        ),
    ]


def _touch_cases(trials: Sequence[Trial]) -> list[HiddenCase]:
    """Trials with touch patterns the scripted reach does not give: a touch only at the last reading,
    only at the first, and three readings in two separate touches."""
    base = trials[-1]
    n = len(base.t)
    patterns = (("only at the last reading", [n - 1]), ("only at the first reading", [0]))
    patterns += (("at readings 5, 6 and 20", [5, 6, 20]),)
    return [
        HiddenCase.of(f"the {base.object_name} touched {what}", _with_touch(base, at))
        for what, at in patterns
    ]


def _masks() -> list[tuple[str, np.ndarray]]:
    """Eye-sized silhouettes the public check does not use: an ellipse, a ring (two contours), an
    L-shaped block, one pixel row along the bottom border, two separate discs."""
    rows, cols = np.mgrid[0:96, 0:128]
    ellipse = ((rows - 40) / 12.0) ** 2 + ((cols - 70) / 30.0) ** 2 <= 1
    r2 = (rows - 50) ** 2 + (cols - 60) ** 2
    ring = (r2 <= 20**2) & (r2 >= 9**2)
    block = np.zeros((96, 128), dtype=bool)
    block[60:90, 10:20] = True
    block[80:90, 10:45] = True
    edge = np.zeros((96, 128), dtype=bool)
    edge[95, 30:90] = True
    two = ((rows - 30) ** 2 + (cols - 30) ** 2 <= 8**2) | ((rows - 70) ** 2 + (cols - 100) ** 2 <= 11**2)
    names = ("an ellipse", "a ring", "an L-shaped block", "a bottom row", "two discs")
    return list(zip(names, (ellipse, ring, block, edge, two), strict=True))


def _step_cases() -> list[HiddenCase]:
    """Random controllers (seed 2024) with inputs outside [0, 1] and negative hidden states."""
    rng = np.random.default_rng(2024)
    cases = []
    for scale in (0.3, 2.0):
        params = init_params(rng, scale=scale)
        x, h = rng.normal(size=N_INPUT), rng.uniform(-1, 1, size=N_HIDDEN)
        cases.append(
            HiddenCase.of(f"random weights of size {scale}, x normal, h_prev in [-1, 1]", params, x, h)
        )
    return cases


def _closed_loop_cases(training_set: np.ndarray) -> list[HiddenCase]:
    """Random recorded patterns and outputs: one sequence (8,), and a batch of 4 sequences (4, 8)."""
    rng = np.random.default_rng(77)
    return [
        HiddenCase.of("one sequence, random s* and y", rng.uniform(size=8), rng.uniform(size=8)),
        HiddenCase.of("4 sequences, random s* and y", rng.uniform(size=(4, 8)), rng.uniform(size=(4, 8))),
    ]


def _delta_cases() -> list[HiddenCase]:
    """Random targets and outputs (11 units), and outputs saturated at both ends."""
    rng = np.random.default_rng(5)
    saturated = np.array([1e-9, 1 - 1e-9, 0.5, 1e-4])
    return [
        HiddenCase.of(
            "11 random targets and outputs", rng.integers(0, 2, size=11).astype(float), rng.uniform(size=11)
        ),
        HiddenCase.of("outputs saturated at both ends", np.array([1.0, 0.0, 0.0, 1.0]), saturated),
    ]


def _gradient_cases(training_set: np.ndarray) -> list[HiddenCase]:
    """Random terms for S = 3 sequences and H = 10 hidden units, and for S = 1 with H = 4."""
    rng = np.random.default_rng(11)
    cases = []
    for s, h in ((3, 10), (1, 4)):
        args = (
            rng.normal(size=(s, 8)),
            rng.normal(size=(8, h)),
            rng.normal(size=(s, h)),
            rng.uniform(size=(s, h)),
        )
        cases.append(HiddenCase.of(f"random du_y ({s}, 8), w_yh (8, {h}), dh_next and h_t ({s}, {h})", *args))
    return cases


def _success_cases() -> list[HiddenCase]:
    """Outputs at the edges of the tolerance and of the words, as lists and arrays."""
    cases = [
        ([0.05, 0.05, 0.92], 2),
        ([0.05, 0.05, 0.92], 0),
        (np.array([0.2, 0.95, 0.0]), 1),
        (np.array([0.0, 1.0, 0.0]), 1),
        ([0.09, 0.91, 0.09], 1),
        ([0.5, 0.5, 0.5], 1),
    ]
    return [HiddenCase.of(f"outputs {list(map(float, w))}, correct_word {c}", w, c) for w, c in cases]


def _lowest_cases(rates: dict) -> list[HiddenCase]:
    """Random rates (seed 41) for five conditions and 7 controllers, and the notebook's rates with
    every condition's order reversed and one controller's rates dropped."""
    rng = np.random.default_rng(41)
    random = {f"condition{i}": rng.uniform(size=7).tolist() for i in range(5)}
    reversed_rates = {c: list(v)[1:] for c, v in reversed(list(rates.items()))}
    return [
        HiddenCase.of("random rates of five conditions", random),
        HiddenCase.of("the notebook's rates in reverse order, less one controller", reversed_rates),
    ]


def _drive_cases(params: dict[str, np.ndarray], world: WorldSettings) -> list[HiddenCase]:
    """The control loop on objects the public check does not drive: the cylinder with its word, and
    the sphere given the cylinder's word."""

    def on(name: str, word: int) -> HiddenCase:
        def call(fn: Callable[..., object]) -> object:
            with World(get_object(name), settings=world) as w:
                return fn(params, w, word)

        return HiddenCase(f"the {name} with word {word}", call)

    return [on("cylinder", get_object("cylinder").word), on("sphere", get_object("cylinder").word)]


def _label_cases(runs: dict) -> list[HiddenCase]:
    """Runs whose word outputs are random (seed 9), so the label changes often, and a run of 12 cycles."""
    rng = np.random.default_rng(9)
    run = next(iter(runs.values()))
    outputs = rng.uniform(size=np.shape(run.outputs))
    short = rng.uniform(size=(12, 8))
    return [
        HiddenCase.of("random word outputs over 30 cycles", dataclasses.replace(run, outputs=outputs)),
        HiddenCase.of("random word outputs over 12 cycles", dataclasses.replace(run, outputs=short)),
    ]


def _share_cases(cue) -> list[HiddenCase]:
    """Random labels (seed 43) of 50 controllers, one label, and the sphere's labels of the run."""
    rng = np.random.default_rng(43)
    sphere = [r.label for r in cue.clean if r.object_name == "sphere"]
    return [
        HiddenCase.of("50 random labels", rng.integers(1, 4, size=50).tolist()),
        HiddenCase.of("the one label 2", [2]),
        HiddenCase.of("the sphere's labels", sphere),
    ]


def _named_cases(cue) -> list[HiddenCase]:
    """The sphere's runs with random touch (seed 47), every clean run, and runs touched at cycle 1."""
    rng = np.random.default_rng(47)
    spheres = [r for r in cue.clean if r.object_name == "sphere"]
    n = len(spheres[0].touch)
    random = [
        dataclasses.replace(r, touch=tuple(int(v) for v in rng.integers(0, 2, size=n))) for r in spheres
    ]
    at_one = [dataclasses.replace(r, touch=tuple(int(k >= 1) for k in range(n))) for r in cue.clean]
    return [
        HiddenCase.of("the sphere's runs with random touch", random),
        HiddenCase.of("every clean run", list(cue.clean)),
        HiddenCase.of("every clean run touched from cycle 1 on", at_one),
    ]


def _unit_cases(training_set: np.ndarray) -> list[HiddenCase]:
    """Every unit but touch removed from a random training set of the same shape."""
    rng = np.random.default_rng(31)
    data = rng.uniform(size=np.shape(training_set))
    return [
        HiddenCase.of(f"unit {unit!r} of a random set", data, unit) for unit in UNIT_NAMES if unit != "touch"
    ]


def _word_cases(training_set: np.ndarray) -> list[HiddenCase]:
    """Other words on a random training set of the same shape."""
    rng = np.random.default_rng(32)
    data = rng.uniform(size=np.shape(training_set))
    return [
        HiddenCase.of(f"words {words} on a random set", data, words)
        for words in ((1, 1, 1), (1, 2, 0), [2, 0, 1])
    ]


#: The hidden cases, by exercise id: a function of the check's context variables.
HIDDEN_CASES: dict[str, Callable[..., list[HiddenCase]]] = {
    "0.1": _distance_cases,
    "0.2": _touch_cases,
    "1.1": _touch_cases,
    "1.3": lambda: [HiddenCase.of(name, mask) for name, mask in _masks()],
    "1.4": lambda: [
        HiddenCase.of(f"pan {p:g}, tilt {t:g}, point ({c:g}, {r:g})", p, t, (c, r))
        for p, t, (c, r) in ((0.3, 0.0, (0.0, 0.0)), (-0.5, 0.4, (127.0, 95.0)), (0.0, 0.0, (70.25, 30.5)))
    ],
    "2.1": lambda: [
        HiddenCase.of(f"{i} inputs, {h} hidden, {o} outputs", i, h, o)
        for i, h, o in ((1, 1, 1), (12, 7, 3), (8, 0, 8), (100, 50, 2))
    ],
    "2.2": _step_cases,
    "2.3": _closed_loop_cases,
    "2.4": _delta_cases,
    "2.5": _gradient_cases,
    "3.1": _success_cases,
    "3.2": _lowest_cases,
    "3.3": _drive_cases,
    "4.1": _share_cases,
    "4.2": _label_cases,
    "4.3": _named_cases,
    "5.1": _unit_cases,
    "5.2": _word_cases,
}
