"""Notebook 03, the open-loop tests: runs of one controller, the battery's tables, the widget."""

from __future__ import annotations

import hashlib
from collections.abc import Mapping, Sequence
from functools import partial

import ipywidgets as widgets
import numpy as np

from icubwords_lib.base.intervals import over_controllers
from icubwords_lib.course.display import (
    PicturedInteractive,
    call_safely,
    figure_png,
    first_difference,
    matches,
    not_yet,
    own_work,
    plt,
    short,
    show_and_close,
    text_table,
    verdict,
)
from icubwords_lib.experiments.analysis import spearman
from icubwords_lib.experiments.battery import CONDITIONS, BatterySettings, trial_conditions
from icubwords_lib.experiments.open_loop import NetworkPolicy, OpenLoopTrial, open_loop_trial, word_success
from icubwords_lib.experiments.results import Generalization, Results
from icubwords_lib.learning.network import UNIT_NAMES, run_given_inputs
from icubwords_lib.reports.plots_experiments import plot_word_outputs
from icubwords_lib.sim.objects import OBJECT_NAMES, ObjectSpec, get_object
from icubwords_lib.sim.world import DEFAULT_SETTINGS, World, WorldSettings

_RUN_CACHE: dict[tuple, object] = {}


def _params_key(params: dict[str, np.ndarray]) -> str:
    h = hashlib.sha1()
    for k in sorted(params):
        h.update(np.ascontiguousarray(params[k], dtype=np.float64).tobytes())
    return h.hexdigest()


def open_loop_run(
    params: dict[str, np.ndarray],
    obj: str | ObjectSpec = "sphere",
    word_on: bool = True,
    roundness_on: bool = True,
    world: WorldSettings = DEFAULT_SETTINGS,
    word_feedback: bool = True,
) -> OpenLoopTrial:
    """One open-loop trial (cached): ``word_on`` gives the object's own word at t = 0 (Ling).

    ``obj`` is a preset name or an :class:`~icubwords_lib.sim.objects.ObjectSpec`; a probe has no word,
    so it always runs without word input. ``world`` and ``word_feedback`` (the word input of a
    run without a word) as in the results the controller comes from (:attr:`CourseRun.world`).
    """

    spec = get_object(obj)
    word = spec.word if word_on else None
    key = (_params_key(params), spec, word, bool(roundness_on), world, bool(word_feedback))
    if key not in _RUN_CACHE:
        if len(_RUN_CACHE) > 64:
            _RUN_CACHE.clear()
        _RUN_CACHE[key] = open_loop_trial(
            params,
            spec,
            word=word,
            roundness_input=bool(roundness_on),
            settings=world,
            word_feedback=bool(word_feedback),
        )
    return _RUN_CACHE[key]


def plot_open_loop(run: OpenLoopTrial, title: str = "") -> plt.Figure:
    """Left: word outputs and roundness prediction (``plot_word_outputs``). Right: shoulder and touch."""

    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.2))
    plot_word_outputs(run, a, title or run.trial.object_name)
    a.legend(fontsize=7, loc="center right")
    t = run.trial.t
    b.plot(t, run.inputs[:, 0], color="k", lw=1.8, label="shoulder read")
    b.plot(t, run.outputs[:, 0], color="tab:orange", ls="--", lw=1.5, label="shoulder output (next target)")
    b.step(t, run.inputs[:, 3], where="mid", color="tab:purple", lw=1.2, label="touch read")
    b.set_ylim(-0.05, 1.05)
    b.set_xlabel("time (s)")
    b.set_ylabel("shoulder, touch (0-1)")
    b.set_title("the network drives the arm", fontsize=9)
    b.legend(fontsize=7)
    fig.tight_layout()
    return fig


def success_report(run: OpenLoopTrial, correct_word: int, tolerance: float = 0.1) -> str:
    """The success test on one run: word outputs at the last cycle next to the desired one-hot word."""
    final = run.word_outputs[-1]
    desired = np.eye(len(final))[correct_word]
    columns = [("unit", "<8"), ("output", ">8.3f"), ("desired", ">9.0f"), ("|diff|", ">8.3f")]
    rows = [[f"word{i + 1}", final[i], desired[i], abs(final[i] - desired[i])] for i in range(len(final))]
    ok = run.success(correct_word, tolerance)
    return text_table(columns, rows) + f"\nlabel {run.label}; success (every |diff| <= {tolerance:g}): {ok}"


def conditions_table(condition: str, controller: int = 0, n: int = 6, test=None) -> str:
    """Object, offset (mm) and scale of the first ``n`` trials of a battery condition for one controller."""

    test = test or BatterySettings()
    rows = []
    for i in range(n):
        name, (dx, dy), scale = trial_conditions(condition, controller, i, test)
        rows.append([i, f"  {name}", 1000 * dx, 1000 * dy, scale])
    columns = [
        ("trial", ">5"),
        ("  object", "<11"),
        ("dx (mm)", ">9.1f"),
        ("dy (mm)", ">9.1f"),
        ("scale", ">7.3f"),
    ]
    return text_table(columns, rows)


def replication_table(results: Results) -> str:
    """Success (%) per replication and condition, with the epochs of training; the mean over the
    controllers and its 95 % interval (resampling controllers, :mod:`icubwords_lib.base.intervals`)."""
    g = results.generalization.rates
    columns = [("rep", ">3"), ("epochs", ">8d")] + [(c, ">10") for c in CONDITIONS]
    rows = [
        [r, rep.epochs, *(f"{100 * g[c][r]:.0f}%" for c in CONDITIONS)]
        for r, rep in enumerate(results.training.replications)
    ]
    iv = results.intervals()
    rows.append(["", "mean", *(f"{100 * iv[c].value:.1f}%" for c in CONDITIONS)])
    rows.append(["", "95% from", *(f"{100 * iv[c].low:.1f}%" for c in CONDITIONS)])
    rows.append(["", "to", *(f"{100 * iv[c].high:.1f}%" for c in CONDITIONS)])
    return text_table(columns, rows)


def speed_vs_success(results: Results, condition: str = "position") -> str:
    """Are the worst and best replications in ``condition`` the slowest and fastest to train?"""
    epochs = results.training.epochs.astype(float)
    rates = np.array(results.generalization.rates[condition], dtype=float)
    worst = np.flatnonzero(rates == rates.min()).tolist()
    best = np.flatnonzero(rates == rates.max()).tolist()
    slow = np.flatnonzero(epochs == epochs.max()).tolist()
    fast = np.flatnonzero(epochs == epochs.min()).tolist()
    rho = spearman(epochs, rates)
    return "\n".join(
        [
            f"slowest to train: {slow} ({int(epochs.max())} epochs); "
            f"fastest: {fast} ({int(epochs.min())} epochs)",
            f"worst in the {condition} test: {worst} ({100 * rates.min():.0f} %); "
            f"best: {best} ({100 * rates.max():.0f} %)",
            f"a worst one is a slowest one: {bool(set(slow) & set(worst))}; "
            f"a best one is a fastest one: {bool(set(fast) & set(best))}",
            f"Spearman rank correlation (epochs, {condition} success): {rho:.2f}",
        ]
    )


def open_loop_view(
    controllers: Sequence[dict],
    controller: int = 0,
    obj: str = "sphere",
    word_on: bool = True,
    roundness_on: bool = True,
    world: WorldSettings = DEFAULT_SETTINGS,
    word_feedback: bool = True,
) -> plt.Figure:
    """The open-loop widget's picture: :func:`plot_open_loop` of the (cached) run for these settings,
    in ``world`` with ``word_feedback`` (the word input of a run without a word) as in the results the
    controllers come from (:attr:`CourseRun.world`, :attr:`CourseRun.word_feedback`)."""
    run = open_loop_run(controllers[int(controller)], obj, word_on, roundness_on, world, word_feedback)
    word = "Ling" if run.word is not None else "NoLing"
    rnd = "roundness on" if roundness_on else "roundness off"
    return plot_open_loop(run, f"controller {controller}, {run.trial.object_name}, {word}, {rnd}")


def _open_loop_callback(
    controllers: Sequence[dict],
    world: WorldSettings,
    word_feedback: bool,
    controller: int,
    obj: str,
    word_on: bool,
    roundness_on: bool,
) -> None:
    """Widget callback: display :func:`open_loop_view` once (in the widget's output) and close it.

    (:func:`~.display.show_and_close` says why it must be closed.)
    """
    show_and_close(open_loop_view(controllers, controller, obj, word_on, roundness_on, world, word_feedback))


def make_open_loop_widget(
    controllers: Sequence[dict], world: WorldSettings = DEFAULT_SETTINGS, word_feedback: bool = True
) -> PicturedInteractive:
    """An ipywidgets panel: controller, object, word on/off, roundness on/off -> one open-loop trial
    (in ``world``, with ``word_feedback`` for the runs without a word, as :func:`open_loop_run`)."""

    callback = partial(_open_loop_callback, controllers, world, word_feedback)
    callback.__name__ = _open_loop_callback.__name__  # interactive checks the call by the function's name
    panel = PicturedInteractive(
        callback,
        controller=widgets.Dropdown(options=list(range(len(controllers))), value=0, description="controller"),
        obj=widgets.Dropdown(options=list(OBJECT_NAMES), value="sphere", description="object"),
        word_on=widgets.Checkbox(value=True, description="word at t = 0"),
        roundness_on=widgets.Checkbox(value=True, description="roundness input"),
    )
    panel.fallback_png = figure_png(
        open_loop_view(controllers, **panel.kwargs, world=world, word_feedback=word_feedback)
    )
    return panel


def check_success_fn(fn: object) -> bool:
    """Exercise 3.1: ``fn(final_words, correct_word)`` must apply the paper's success test
    (``experiments.word_success`` and ``OpenLoopTrial.success`` are not the student's own work)."""
    if not callable(fn):
        return verdict(False, "", "define a function is_success(final_words, correct_word) returning a bool")
    if not own_work(fn, (word_success, OpenLoopTrial.success)):
        return False
    cases = [
        ((0.95, 0.05, 0.0), 0),
        ((0.95, 0.05, 0.0), 1),
        ((0.85, 0.05, 0.05), 0),
        ((0.1, 0.9, 0.1), 1),
        ((0.0, 0.12, 0.95), 2),
        ((0.0, 0.0, 1.0), 2),
        ((0.6, 0.4, 0.0), 0),
    ]
    for words, correct in cases:
        ok, got = call_safely(fn, np.array(words), correct)
        what = f"for outputs {words} and correct_word {correct} (word {correct + 1})"
        if not ok:
            return not_yet("3.1", f"{what}: {got}")
        want = word_success(words, correct)
        if not isinstance(got, bool | np.bool_):
            return not_yet("3.1", f"{what}: got {short(got)}, wanted {want} (a bool)")
        if bool(got) != want:
            return not_yet("3.1", f"{what}: got {bool(got)}, wanted {want}")
    return verdict(True, "a label alone is not enough: all three outputs must be within 0.1", "")


def lowest_condition(rates: Mapping[str, Sequence[float]]) -> list[str]:
    """The condition(s) whose mean success over the controllers is lowest, in the order of ``rates``.

    ``rates``: per condition (e.g. ``"ling"``), the success rate of every controller, in [0, 1];
    ties are all listed.
    """
    means = {c: float(np.mean(np.asarray(v, dtype=float))) for c, v in rates.items()}
    low = min(means.values())
    return [c for c, v in means.items() if v == low]


#: Exercise 3.2's own cases besides the notebook's rates: other conditions, sizes and orders, so
#: that an answer must compute the means (a tie is never among them).
LOWEST_CASES: tuple[dict[str, list[float]], ...] = (
    {"ling": [1.0, 1.0], "noling": [0.2, 0.6], "position": [0.5, 0.5], "size": [0.6, 0.5]},
    {"size": [0.1], "ling": [0.3]},
    {"a": [0.9, 0.1, 0.5], "b": [0.0, 0.9, 0.9], "c": [0.45, 0.5, 0.5]},
)


def check_lowest_condition(fn: object, rates: Mapping[str, Sequence[float]]) -> bool:
    """Exercise 3.2 (your task): ``fn(rates)`` must return the name of the condition with the lowest
    mean success over the controllers, for the notebook's ``rates`` and :data:`LOWEST_CASES`
    (:func:`lowest_condition` and ``Generalization.mean`` are not the student's own work)."""
    if not callable(fn):
        return verdict(False, "", "define a function lowest_condition(rates) returning a condition's name")
    if not own_work(fn, (lowest_condition, Generalization.mean, replication_table)):
        return False
    cases = [("the notebook's rates", dict(rates))]
    cases += [(f"rates {case}", case) for case in LOWEST_CASES]
    for i, (name, case) in enumerate(cases):
        what = f"case {i + 1} of {len(cases)} ({name})"
        ok, got = call_safely(fn, {c: list(v) for c, v in case.items()})
        if not ok:
            return not_yet("3.2", f"{what}: {got}")
        want = lowest_condition(case)
        if not isinstance(got, str) or got not in want:
            return not_yet("3.2", f"{what}: got {short(got)}, wanted {want[0]!r}")
    low = lowest_condition(rates)
    mean = 100 * float(np.mean(rates[low[0]]))
    tied = tied_with_lowest(rates, low[0])
    caveat = (
        f"; but its 95 % interval over controllers overlaps those of {' and '.join(tied)}, so these "
        "conditions are not told apart (the unit that varies is the controller)"
        if tied
        else ""
    )
    return verdict(
        True,
        f"{' and '.join(low)}: {mean:.1f} % on average over {len(rates[low[0]])} controllers{caveat}",
        "",
    )


def tied_with_lowest(rates: Mapping[str, Sequence[float]], lowest: str) -> list[str]:
    """The conditions whose mean success (95 % interval over controllers,
    :func:`~icubwords_lib.base.intervals.over_controllers`) overlaps that of ``lowest``; ``rates``:
    condition -> success rate of each controller (none when the conditions have different numbers of
    controllers: then the intervals are not over the same controllers)."""
    names = list(rates)
    if len({len(rates[c]) for c in names}) != 1:
        return []
    table = np.column_stack([np.asarray(rates[c], dtype=float) for c in names])
    n = table.shape[0]
    iv = over_controllers(table, lambda s: s / n, names)
    return [c for c in names if c != lowest and iv[c].overlaps(iv[lowest])]


#: What answers exercise 3.3 in the library: an answer that uses it is not the student's own work.
DRIVE_LIBRARY: tuple[object, ...] = (open_loop_trial, NetworkPolicy, run_given_inputs, open_loop_run)


def check_drive(fn: object, params: dict[str, np.ndarray], world: WorldSettings = DEFAULT_SETTINGS) -> bool:
    """Exercise 3.3 (your task): ``fn(params, world, word)`` must run the open-loop control loop on a
    reset :class:`~icubwords_lib.sim.world.World` for 30 cycles and return the network's outputs (30, 8),
    equal (to 1e-9) to those of :func:`~icubwords_lib.experiments.open_loop.open_loop_trial`, word given.

    ``network.step`` may be used; :data:`DRIVE_LIBRARY` (the library's own loop) may not."""
    if not callable(fn):
        return verdict(False, "", "define a function drive(params, world, word) returning a (30, 8) array")
    if not own_work(fn, DRIVE_LIBRARY):
        return False
    for name in ("sphere", "box"):
        spec = get_object(name)
        want = open_loop_trial(params, spec, word=spec.word, settings=world)
        with World(spec, settings=world) as w:
            ok, got = call_safely(fn, params, w, spec.word)
        if not ok:
            return not_yet("3.3", f"for the {name} (word {spec.word}): {got}")
        if not matches(got, want.outputs):

            def where(idx: tuple[int, ...]) -> str:
                if len(idx) != 2:
                    return f"at {idx}"
                return f"first at cycle {idx[0]}, output {UNIT_NAMES[idx[1]]}"

            return not_yet(
                "3.3",
                f"for the {name} (word {spec.word}): {first_difference(got, want.outputs, 1e-9, where)}",
            )
    shoulder = want.trial.sensors[-1, 0]
    return verdict(
        True,
        f"your loop drives the arm exactly like the library's (box: shoulder ends at {shoulder:.2f}, "
        f"label {want.label})",
        "",
    )
