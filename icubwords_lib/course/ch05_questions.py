"""Notebook 05, open questions: changed training sets, retraining, new objects."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from icubwords_lib.course.ch00_question import summarise
from icubwords_lib.course.ch03_open_loop import open_loop_run
from icubwords_lib.course.display import (
    call_safely,
    claim,
    first_difference,
    not_yet,
    own_work,
    plt,
    text_table,
    verdict,
)
from icubwords_lib.experiments.analysis import label_name
from icubwords_lib.learning.bptt import forward_closed_loop
from icubwords_lib.learning.network import N_SENSORS, UNIT_NAMES, WORD_UNITS, unstack_params
from icubwords_lib.learning.training import (
    TrainingResult,
    TrainingSettings,
    train_replications,
)
from icubwords_lib.sim.objects import ObjectSpec
from icubwords_lib.sim.world import DEFAULT_SETTINGS, WorldSettings

#: Epoch cap of notebook 05's retrained variants (two replications each: seconds, not a result).
VARIANT_EPOCHS = 8_000
#: A unit's largest closed-loop error above this is "not learnt", below it "nearly learnt", in
#: :func:`variant_claims`; every value measured over six one-ulp moves of the training set lies at
#: least 0.13 away from it (touch: 0.44 to 0.99 where it is in the set; any unit without touch: at most 0.17).
LEARNT_BOUND = 0.3
#: The largest error above which a variant without touch is "not learnt" (measured 0.75 to 0.78).
NOT_LEARNT_BOUND = 0.5


def zero_unit(training_set: np.ndarray, unit: str) -> np.ndarray:
    """A copy of the training set with one input unit (by name, e.g. ``"touch"``) set to 0 everywhere."""

    out = np.array(training_set, dtype=float)
    out[..., UNIT_NAMES.index(unit)] = 0.0
    return out


def relabel(training_set: np.ndarray, words: Sequence[int]) -> np.ndarray:
    """A copy of the training set in which training object i (and its no-roundness copy i + 3) has
    word ``words[i]`` (0, 1 or 2): e.g. ``(0, 0, 2)`` gives the sphere and the box the same word."""
    out = np.array(training_set, dtype=float)
    n_obj = out.shape[0] // 2
    for i in range(out.shape[0]):
        out[i, :, WORD_UNITS] = 0.0
        out[i, :, N_SENSORS + int(words[i % n_obj])] = 1.0
    return out


def train_variant(
    training_set: np.ndarray,
    replications: int = 2,
    max_epochs: int = VARIANT_EPOCHS,
    settings: TrainingSettings | None = None,
    n_hidden: int | None = None,
) -> TrainingResult:
    """Train a few replications on a (changed) training set with the default recipe and an epoch cap.

    ``n_hidden``: the number of hidden units (None: the recipe's, 10 as in the paper).
    """

    settings = settings or TrainingSettings()
    overrides: dict[str, object] = {"max_epochs": max_epochs}
    if n_hidden is not None:
        overrides["n_hidden"] = n_hidden
    return train_replications(training_set, replications, 0, settings, **overrides)


def unit_error_array(result: TrainingResult, training_set: np.ndarray) -> np.ndarray:
    """Largest |y* - y| of each output unit in the closed loop each replication was trained in:
    shape (R, 8), units in the order of :data:`~icubwords_lib.learning.network.UNIT_NAMES`."""

    loop = result.settings.closed_loop()
    rows = []
    for r in range(result.n_replications):
        fwd = forward_closed_loop(unstack_params(result.params, r), training_set, loop)
        rows.append(np.abs(fwd["target"] - fwd["y"]).max(axis=(0, 1)))
    return np.array(rows)


def unit_errors(result: TrainingResult, training_set: np.ndarray) -> str:
    """Largest |y* - y| of each output unit, per replication, in the closed loop it was trained in."""

    rows = [[f"{r:>3}", *errors] for r, errors in enumerate(unit_error_array(result, training_set))]
    return text_table([("rep", "<4")] + [(n[:9], ">10.3f") for n in UNIT_NAMES], rows)


def variant_claims(result: TrainingResult, training_set: np.ndarray) -> str:
    """What a retrained variant shows on every machine, one line.

    With touch in the training set, the touch unit's largest error stays above
    :data:`LEARNT_BOUND` in every replication under the cap (the sphere's two-cycle pulse).
    Without it (on the desk-fixation training set of 0.3.0), some output stays wrong by more than
    :data:`NOT_LEARNT_BOUND` in one replication or more: before contact only roundness tells the
    objects apart, and without touch the contact is seen only in how the arm and the eye move.
    The numbers of :func:`unit_errors` and :func:`~.ch02_network.fit_table` move with a one-ulp
    change of the training set (another CPU's rounding): measured over six moves and the set itself
    (``benchmarks/notebook_claims.py``), the touch unit's largest error 0.78 to 0.92 with touch, the
    largest error of any unit 0.75 to 0.78 without; the statement did not change in any of them.
    """
    errors = unit_error_array(result, training_set)
    touch = UNIT_NAMES.index("touch")
    if np.any(np.asarray(training_set)[..., touch] > 0):
        return claim(
            f"the touch unit's largest error is above {LEARNT_BOUND} in every replication: not yet learnt",
            bool(np.all(errors[:, touch] > LEARNT_BOUND)),
        )
    return claim(
        f"some output's largest error is above {NOT_LEARNT_BOUND} in a replication: not learnt either",
        bool(np.any(errors > NOT_LEARNT_BOUND)),
    )


def try_object(
    params: dict[str, np.ndarray],
    spec: ObjectSpec,
    word_on: bool = False,
    world: WorldSettings = DEFAULT_SETTINGS,
    word_feedback: bool = True,
) -> str:
    """Run a (new) object open loop and say what happened and which label the controller gives;
    ``world`` and ``word_feedback`` (the word input without a word) as in the controller's results."""

    run = open_loop_run(params, spec, word_on=word_on, world=world, word_feedback=word_feedback)
    s = summarise(run.trial)
    fc = "never" if s["first_contact_s"] is None else f"{s['first_contact_s']:.1f} s"
    return (
        f"{spec.name}: first contact {fc}, touch in {s['touch_readings']} cycles, "
        f"moved {s['moved_m']:.3f} m, "
        f"roundness at t = 0 {run.inputs[0, 4]:.2f} -> {label_name(run.label)}"
    )


def _column_where(idx: tuple[int, ...]) -> str:
    """An element of a (6, 30, 8) training set in words: sequence, cycle and unit."""
    if len(idx) != 3:
        return f"at {idx}"
    return f"first at sequence {idx[0]}, cycle {idx[1]}, unit {UNIT_NAMES[idx[2]]}"


def check_zero_unit(fn: object, training_set: np.ndarray) -> bool:
    """Exercise 5.1: ``fn(training_set, "touch")``: a copy with the touch unit 0, the rest unchanged
    (``course.zero_unit`` is not the student's own work)."""
    if not callable(fn):
        return verdict(False, "", "define a function without_unit(training_set, unit) returning a new array")
    if not own_work(fn, (zero_unit,)):
        return False
    original = np.array(training_set, copy=True)
    ok, got = call_safely(fn, training_set, "touch")
    if not ok:
        return not_yet("5.1", f"for unit 'touch': {got}")
    if not np.array_equal(training_set, original):
        training_set[...] = original
        return not_yet("5.1", "your function changed the training set itself; work on a copy")
    want = zero_unit(training_set, "touch")
    try:
        good = np.array_equal(np.asarray(got, dtype=float), want)
    except (TypeError, ValueError):
        good = False
    if not good:
        return not_yet("5.1", f"for unit 'touch': {first_difference(got, want, 0.0, _column_where)}")
    return verdict(True, "column 3 (touch) is 0 everywhere, the other seven columns are untouched", "")


def check_relabel(fn: object, training_set: np.ndarray) -> bool:
    """Exercise 5.2: ``fn(training_set, words)``: object i (and its copy i + 3) gets one-hot word words[i]
    (``course.relabel`` is not the student's own work)."""
    if not callable(fn):
        return verdict(False, "", "define a function with_words(training_set, words) returning a new array")
    if not own_work(fn, (relabel,)):
        return False
    original = np.array(training_set, copy=True)
    for words in ((0, 0, 2), (2, 1, 0)):
        ok, got = call_safely(fn, training_set, words)
        if not ok:
            return not_yet("5.2", f"with words {words}: {got}")
        if not np.array_equal(training_set, original):
            training_set[...] = original
            return not_yet("5.2", "your function changed the training set itself; work on a copy")
        want = relabel(training_set, words)
        try:
            good = np.array_equal(np.asarray(got, dtype=float), want)
        except (TypeError, ValueError):
            good = False
        if not good:
            return not_yet("5.2", f"with words {words}: {first_difference(got, want, 0.0, _column_where)}")
    return verdict(True, "the sensors are unchanged; only the word columns 5-7 are rewritten", "")


def plot_variants(variants: Mapping[str, TrainingResult]) -> plt.Figure:
    """The largest output error over the epochs of each retrained variant (mean of its replications),
    with the paper's tolerance 0.1: which training sets and networks the same epoch cap can fit."""
    fig, ax = plt.subplots(figsize=(6.5, 3.4))
    for name, result in variants.items():
        ax.plot(result.curve_epochs, result.curve_max_abs.mean(axis=1), label=name)
    ax.axhline(0.1, color="tab:red", lw=1, ls="--", label="tolerance 0.1")
    ax.set_xlabel("epoch")
    ax.set_ylabel("largest |y* - y| (mean of replications)")
    ax.set_ylim(0, 1.05)
    ax.set_title("What the network can still learn under the same epoch cap", fontsize=9)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    return fig
