"""What the words mean: Figure 7 and 8 runs, the probes for all controllers,
the meaning map and the hidden-state trajectories.

All runs are open loop without word input (the paper's "no linguistic input"),
through :func:`icubwords_lib.experiments.open_loop.open_loop_trial`; those run in worker processes (the
probes, the map) are :class:`~icubwords_lib.experiments.open_loop.RunTask` objects of the one worker entry
point :func:`~icubwords_lib.experiments.open_loop.run_open_loop`, which returns their records.

* :func:`choose_analysis_controller`: the paper used "the controller of
  replication 2 ... the best one in the previous generalisation tests"; here the
  controller with the highest mean success over the ``position`` and ``size``
  conditions (ties: the higher NoLing rate, then the lower index).
* :func:`probe_statistics`: each Figure 8 probe for every controller over many
  trials (each with the battery's 5 mm position jitter), as label counts.
* :func:`meaning_map`: the label given to a lying cylinder as two physical
  properties are swept on a grid: the angle of its axis (0 deg: along the arm,
  it rolls; 90 deg: along the hand's path, it slides) and its mass (light: it
  moves; heavy: the arm's torque limit cannot move it, like a fixed object).
* :func:`hidden_trajectories` / :func:`pca_project`: hidden activations of the
  three training objects projected on their first two principal components, and
  the distance between the categories over time.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence

import numpy as np

from icubwords_lib.base.checks import check_float
from icubwords_lib.base.errors import InputError
from icubwords_lib.base.workers import run_tasks
from icubwords_lib.experiments.battery import BatteryResult, BatterySettings, jitter_offset
from icubwords_lib.experiments.open_loop import (
    OpenLoopTrial,
    RunRecord,
    RunTask,
    open_loop_trial,
    roundness_around_contact,
    run_open_loop,
)
from icubwords_lib.experiments.results import HiddenStates, LabelRun, ProbeRun, StaticCues
from icubwords_lib.learning.network import N_WORDS
from icubwords_lib.sim.objects import PROBE_OBJECTS, ROLLING_CYLINDER, TRAINING_OBJECTS, ObjectSpec
from icubwords_lib.sim.world import DEFAULT_SETTINGS, SENSOR_NAMES, WorldSettings


def best_in_generalisation(rates: Mapping[str, Sequence[float]]) -> int:
    """Index of the controller best in the generalisation tests (see the module docstring).

    ``rates``: success rates per controller, shape (R,), of at least ``position``, ``size``
    and ``noling``.
    """
    needed = ("position", "size", "noling")
    if not isinstance(rates, Mapping) or any(c not in rates for c in needed):
        raise InputError(
            f"rates must map each of {', '.join(needed)} to success rates per controller, "
            f"not {type(rates).__name__} {str(rates)[:60]}"
        )
    try:
        gen = (np.asarray(rates["position"], float) + np.asarray(rates["size"], float)) / 2
        noling = np.asarray(rates["noling"], float)
    except (TypeError, ValueError):
        raise InputError(f"rates {str(rates)[:60]} must be lists of numbers of one length") from None
    if gen.ndim != 1 or gen.shape != noling.shape or gen.size == 0 or not np.all(np.isfinite(gen)):
        raise InputError(f"rates {str(rates)[:60]} must be non-empty lists of numbers of one length")
    order = sorted(range(len(gen)), key=lambda r: (-gen[r], -noling[r], r))
    return int(order[0])


def choose_analysis_controller(battery: BatteryResult) -> int:
    """Index of the controller best in the generalisation tests (see the module docstring)."""
    return best_in_generalisation({c: battery.rates(c) for c in ("position", "size", "noling")})


def spearman(a: Sequence[float], b: Sequence[float]) -> float:
    """Spearman rank correlation of two sequences of equal length (ties get average ranks); NaN if
    either is constant."""

    def rank(x: np.ndarray) -> np.ndarray:
        order = np.argsort(x, kind="stable")
        r = np.empty(len(x))
        r[order] = np.arange(len(x))
        for v in np.unique(x):  # average ranks of ties
            r[x == v] = r[x == v].mean()
        return r

    ra, rb = rank(np.asarray(a, float)), rank(np.asarray(b, float))
    if ra.std() == 0 or rb.std() == 0:
        return float("nan")
    return float(np.corrcoef(ra, rb)[0, 1])


def static_cues(training_set: np.ndarray) -> StaticCues:
    """The sensor values at t = 0 of the three recorded sequences of a (6, T, 8) training set.

    What a network can name the objects by before the arm has touched anything.
    """
    ts = np.asarray(training_set, dtype=float)
    tilt = {n: float(ts[i, 0, SENSOR_NAMES.index("neck_tilt")]) for i, n in enumerate(TRAINING_OBJECTS)}
    rnd = {n: float(ts[i, 0, SENSOR_NAMES.index("roundness")]) for i, n in enumerate(TRAINING_OBJECTS)}
    return StaticCues(tilt, rnd, max(tilt.values()) - min(tilt.values()))


def label_run(run: OpenLoopTrial) -> LabelRun:
    """The labels of one no-word run: over time, around contact, and the roundness prediction around
    contact (:func:`label_run_of` of its record)."""
    return label_run_of(RunRecord.of_trial(run, "figure7", 0, 0, None), run.trial.first_contact_s)


def label_run_of(record: RunRecord, first_contact_s: float | None) -> LabelRun:
    """The :class:`LabelRun` of a run's record (first touch at ``first_contact_s`` s): its labels, the
    five from contact on, and the roundness prediction around contact as the findings judge it
    (:func:`icubwords_lib.experiments.open_loop.roundness_around_contact`)."""
    track, k = record.labels, record.first_contact
    contact: dict = {}
    if k is not None:
        around = roundness_around_contact(record.roundness_prediction, k)
        contact = {
            "labels_after_contact": tuple(track[k : min(len(track), k + 5)]),
            "roundness_prediction_before_contact": None if around is None else around[0],
            "roundness_prediction_min_after_contact": None if around is None else around[1],
        }
    return LabelRun(
        label_track=tuple(track),
        first_contact_s=first_contact_s,
        final_label=record.final_label,
        start_label=track[0],
        **contact,
    )


def probe_run(run: OpenLoopTrial) -> ProbeRun:
    """One Figure 8 run as its label, final word outputs, labels over time and first contact."""
    return ProbeRun(
        label=run.label,
        final_words=tuple(float(v) for v in run.word_outputs[-1]),
        label_track=tuple(run.label_track),
        first_contact_s=run.trial.first_contact_s,
    )


def hidden_states_summary(hidden: Mapping) -> HiddenStates:
    """The numbers of :func:`hidden_trajectories` that go into the results."""
    return HiddenStates(
        explained_variance=tuple(float(v) for v in hidden["explained_variance"]),
        separation=tuple(float(v) for v in hidden["separation"]),
        first_contact=tuple(hidden["first_contact"]),
        separation_before_contact=hidden["separation_before_contact"],
        separation_after_contact=hidden["separation_after_contact"],
    )


def word_runs(
    params: dict[str, np.ndarray],
    objects: Sequence[str] = TRAINING_OBJECTS,
    roundness_input: bool = True,
    settings: WorldSettings = DEFAULT_SETTINGS,
    word_feedback: bool = True,
) -> dict[str, OpenLoopTrial]:
    """Open-loop trials without word input for each object (Figure 7 and 8 runs).

    ``word_feedback``: the net's own word output is fed back after t = 0 (False: word input 0
    at every cycle; see :class:`~icubwords_lib.experiments.battery.BatterySettings`).
    """
    return {
        name: open_loop_trial(
            params,
            name,
            word=None,
            roundness_input=roundness_input,
            settings=settings,
            word_feedback=word_feedback,
        )
        for name in objects
    }


def probe_offset(test: BatterySettings, name: str, controller: int, index: int) -> tuple[float, float]:
    """Offset (m) of probe trial ``index`` of ``name`` for ``controller``: the battery's jitter,
    stream ``100 +`` the probe's number (:func:`~icubwords_lib.experiments.battery.jitter_offset`)."""
    return jitter_offset(test.seed, 100 + PROBE_OBJECTS.index(name), controller, index, test.jitter)[0]


def probe_task(
    name: str,
    controller: int,
    index: int,
    params: dict[str, np.ndarray],
    test: BatterySettings,
    settings: WorldSettings = DEFAULT_SETTINGS,
    roundness_input: bool = True,
) -> RunTask:
    """Probe trial ``index`` of ``name`` for ``controller`` (offset :func:`probe_offset`) as a task of
    :func:`~icubwords_lib.experiments.open_loop.run_open_loop`: no word input, the word feedback of
    ``test.noling_word_feedback``, kind ``"probe"`` (``"probe-noround"`` without roundness input),
    the run's default length (:data:`~icubwords_lib.sim.recording.N_CYCLES` cycles)."""
    return RunTask(
        kind="probe" if roundness_input else "probe-noround",
        controller=controller,
        index=index,
        params=params,
        obj=name,
        offset=probe_offset(test, name, controller, index),
        roundness_input=roundness_input,
        world=settings,
        word_feedback=test.noling_word_feedback,
    )


def probe_statistics(
    controllers: Sequence[dict[str, np.ndarray]],
    trials: int = 10,
    test: BatterySettings | None = None,
    workers: int = 1,
    settings: WorldSettings = DEFAULT_SETTINGS,
    progress: Callable[[int], None] | None = None,
    roundness_input: bool = True,
) -> dict:
    """Label counts and rates of each probe, per controller and pooled (plain JSON).

    No word input; the word feedback of ``test.noling_word_feedback``; roundness in the
    input unless ``roundness_input`` is False. Returns ``{probe: {"counts": [n1, n2, n3],
    "rates": [...], "per_controller": [[n1, n2, n3], ...], "majority_label": L}}``.
    """
    test = test or BatterySettings()
    tasks = [
        probe_task(name, r, i, controllers[r], test, settings, roundness_input)
        for name in PROBE_OBJECTS
        for r in range(len(controllers))
        for i in range(trials)
    ]
    records: list[RunRecord] = run_tasks(run_open_loop, tasks, workers, progress)
    out = {}
    for name in PROBE_OBJECTS:
        per = np.zeros((len(controllers), N_WORDS), dtype=int)
        for rec in records:
            if rec.object_name == name:
                per[rec.controller, rec.final_label - 1] += 1
        counts = per.sum(axis=0)
        out[name] = {
            "counts": counts.tolist(),
            "rates": (counts / counts.sum()).round(4).tolist(),
            "per_controller": per.tolist(),
            "majority_label": int(np.argmax(counts)) + 1,
        }
    return out


MAP_ANGLES_DEG: tuple[float, ...] = (0.0, 15.0, 30.0, 45.0, 60.0, 75.0, 90.0)
MAP_MASSES_KG: tuple[float, ...] = (0.05, 0.2, 0.8, 3.0, 10.0, 40.0)


def map_object(angle_deg: float, mass: float) -> ObjectSpec:
    """The lying cylinder with its axis turned ``angle_deg`` from the arm towards the path, of ``mass`` kg."""
    return dataclasses.replace(
        ROLLING_CYLINDER,
        name=f"cylinder-{angle_deg:g}deg-{mass:g}kg",
        axis_angle_deg=float(angle_deg),
        mass=float(mass),
    )


def meaning_map(
    params: dict[str, np.ndarray],
    angles_deg: Sequence[float] = MAP_ANGLES_DEG,
    masses_kg: Sequence[float] = MAP_MASSES_KG,
    workers: int = 1,
    settings: WorldSettings = DEFAULT_SETTINGS,
    progress: Callable[[int], None] | None = None,
    word_feedback: bool = True,
) -> dict:
    """Labels (1-3) on the (mass, angle) grid; also how far the object moved (m). No word input;
    ``word_feedback`` as in :func:`word_runs`. ``angles_deg`` and ``masses_kg``: at least one
    finite value each, masses > 0 (InputError otherwise)."""
    for name, values in (("angles_deg", angles_deg), ("masses_kg", masses_kg)):
        if isinstance(values, (str, bytes)) or not hasattr(values, "__len__") or len(values) == 0:
            raise InputError(f"{name} {values!r} is not allowed; give at least one number")
        for v in values:
            check_float(v, f"a value of {name}", 0 if name == "masses_kg" else None, lo_open=True)
    n = len(angles_deg)
    tasks = [
        RunTask("map", 0, i * n + j, params, map_object(a, m), world=settings, word_feedback=word_feedback)
        for i, m in enumerate(masses_kg)
        for j, a in enumerate(angles_deg)
    ]
    labels = np.zeros((len(masses_kg), n), dtype=int)
    moved = np.zeros_like(labels, dtype=float)
    for rec in run_tasks(run_open_loop, tasks, workers, progress):
        i, j = divmod(rec.index, n)
        labels[i, j] = rec.final_label
        moved[i, j] = rec.moved
    return {
        "angles_deg": [float(a) for a in angles_deg],
        "masses_kg": [float(m) for m in masses_kg],
        "labels": labels.tolist(),
        "moved_m": moved.round(4).tolist(),
    }


def pca_project(hidden: Sequence[np.ndarray], n_components: int = 2) -> tuple[list[np.ndarray], np.ndarray]:
    """Project hidden trajectories (each (T, 10)) on the principal components of all of them.

    Returns the projected trajectories (each (T, n_components)) and the explained
    variance ratio of each component.
    """
    stacked = np.concatenate(hidden)
    mean = stacked.mean(axis=0)
    _, s, vt = np.linalg.svd(stacked - mean, full_matrices=False)
    var = s**2 / max(1, (len(stacked) - 1))
    ratio = var / var.sum() if var.sum() > 0 else np.zeros_like(var)
    return [(h - mean) @ vt[:n_components].T for h in hidden], ratio[:n_components]


def category_separation(hidden: Sequence[np.ndarray]) -> np.ndarray:
    """Smallest pairwise distance between the objects' hidden states at each cycle, shape (T,)."""
    h = np.stack(hidden)  # (objects, T, 10)
    n = len(h)
    d = [np.linalg.norm(h[a] - h[b], axis=1) for a in range(n) for b in range(a + 1, n)]
    return np.min(d, axis=0)


def hidden_trajectories(
    params: dict[str, np.ndarray],
    roundness_input: bool = True,
    settings: WorldSettings = DEFAULT_SETTINGS,
    word_feedback: bool = True,
) -> dict:
    """Hidden states of the three training objects (no word input), PCA and separation over time."""
    runs = word_runs(params, TRAINING_OBJECTS, roundness_input, settings, word_feedback)
    hidden = [runs[n].hidden for n in TRAINING_OBJECTS]
    projected, ratio = pca_project(hidden)
    sep = category_separation(hidden)
    contact = [runs[n].trial.first_contact for n in TRAINING_OBJECTS]
    first = min(c for c in contact if c is not None) if any(c is not None for c in contact) else None
    return {
        "objects": list(TRAINING_OBJECTS),
        "projected": projected,
        "explained_variance": ratio,
        "separation": sep,
        "first_contact": contact,
        "separation_before_contact": float(sep[:first].max()) if first else float("nan"),
        "separation_after_contact": float(sep[first:].max()) if first is not None else float("nan"),
        "t": runs[TRAINING_OBJECTS[0]].trial.t,
    }


def label_name(label: int) -> str:
    """A label with the training object whose word it is, and the paper's reading of that word."""
    return {
        1: "label 1 (the sphere's word; the paper: rolls)",
        2: "label 2 (the box's word; the paper: slides)",
        3: "label 3 (the cylinder's word; the paper: fixed)",
    }[int(label)]


def probe_runs(
    params: dict[str, np.ndarray], settings: WorldSettings = DEFAULT_SETTINGS, word_feedback: bool = True
) -> dict:
    """Figure 8 runs: each probe once with the given controller, no word input."""
    return word_runs(params, PROBE_OBJECTS, True, settings, word_feedback)
