"""Notebook 00, the question and the world: the scripted reach, what happens to each object."""

from __future__ import annotations

import dataclasses
from collections.abc import Collection, Sequence

import numpy as np

from icubwords_lib.course.display import (
    FRAME_SIZE,
    call_safely,
    check_cases,
    not_yet,
    own_work,
    plt,
    short,
    text_table,
    verdict,
)
from icubwords_lib.reports import plots_world
from icubwords_lib.sim.objects import TRAINING_OBJECTS
from icubwords_lib.sim.recording import N_CYCLES, Trial, run_trial
from icubwords_lib.sim.world import DEFAULT_SETTINGS, SENSOR_NAMES, WorldSettings

TOUCH = SENSOR_NAMES.index("touch")
ROUNDNESS = SENSOR_NAMES.index("roundness")


def training_trials(
    frames: bool = False,
    cycles: int = N_CYCLES,
    frame_size: tuple[int, int] = FRAME_SIZE,
    frame_cycles: Collection[int] | None = None,
    objects: Sequence[str] = TRAINING_OBJECTS,
    world: WorldSettings = DEFAULT_SETTINGS,
) -> list[Trial]:
    """The scripted reach for ``objects`` (default sphere, box and cylinder, in word order) in
    ``world``, optionally with pictures (at every reading, or only at the readings in
    ``frame_cycles``: a viewer picture costs far more than the physics)."""
    return [
        run_trial(
            name,
            cycles=cycles,
            frames=frames,
            frame_size=frame_size,
            frame_cycles=frame_cycles,
            settings=world,
        )
        for name in objects
    ]


def touch_cycles(trial: Trial) -> int:
    """Number of readings in which the touch sensor is 1."""
    return int(np.sum(trial.sensors[:, TOUCH] > 0.5))


def summarise(trial: Trial) -> dict:
    """What happened in one trial: first contact time (s, or None), touch cycles,
    final displacement of the object (m) and final shoulder encoder (scaled to [0, 1])."""
    k = trial.first_contact
    return {
        "object": trial.object_name,
        "first_contact_s": None if k is None else float(trial.t[k]),
        "touch_readings": touch_cycles(trial),
        "moved_m": float(np.round(trial.displacement[-1], 3)),
        "final_shoulder": float(np.round(trial.sensors[-1, 0], 3)),
    }


def summary_table(trials: Sequence[Trial], with_roundness: bool = False) -> str:
    """A plain-text table of :func:`summarise` for each trial (one line per object); with
    ``with_roundness``, also the roundness the eye measures at t = 0 (what the object looks like)."""
    width = max([10, *(len(t.object_name) + 1 for t in trials)])  # the longest name, aligned
    columns = [
        ("object", f"<{width}"),
        ("first contact (s)", ">18"),
        ("touch cycles", ">16d"),
        ("moved (m)", ">11.3f"),
        ("shoulder", ">10.3f"),
    ]
    if with_roundness:
        columns.append(("roundness at t = 0", ">20.3f"))
    rows = []
    for trial, s in zip(trials, map(summarise, trials), strict=True):
        fc = "never" if s["first_contact_s"] is None else f"{s['first_contact_s']:.1f}"
        row = [s["object"], fc, s["touch_readings"], s["moved_m"], s["final_shoulder"]]
        rows.append([*row, float(trial.sensors[0, ROUNDNESS])] if with_roundness else row)
    return text_table(columns, rows)


def plot_displacement(trials: Sequence[Trial]) -> plt.Figure:
    """How far each object has moved (m) over time, with its touch cycles marked as dots."""
    fig, ax = plt.subplots(figsize=(6, 3.2))
    for trial in trials:
        d = trial.displacement
        (line,) = ax.plot(trial.t, d, lw=1.8, label=trial.object_name)
        touched = trial.sensors[:, TOUCH] > 0.5
        ax.plot(trial.t[touched], d[touched], "o", color=line.get_color(), ms=4)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("object moved (m)")
    ax.set_title("Object displacement (dots: touch = 1)")
    ax.legend()
    fig.tight_layout()
    return fig


def show_cycle(trial: Trial, k: int) -> plt.Figure:
    """Cycle ``k`` of a trial recorded with frames: viewer, eye and sensor traces (clamped to 0..T-1)."""
    if not trial.frames:
        raise ValueError("this trial has no frames; run it with frames=True (or use explore_trial)")
    k = int(min(max(int(k), 0), len(trial.frames) - 1))
    return plots_world.trial_frame(trial, k)


def farthest_object(trials: Sequence[Trial]) -> str:
    """Name of the object that ends the trial farthest from where it started."""
    return max(trials, key=lambda tr: tr.displacement[-1]).object_name


def _moved_trial(trial: Trial, name: str, dx: np.ndarray | float = 0.0, lift: float = 0.0) -> Trial:
    """A copy of ``trial`` renamed ``name`` whose object stands where it starts, moved by ``dx`` (m,
    along x; one value per reading, or one for all) and raised by ``lift`` m at the last reading (a
    test case of exercise 0.1)."""
    xyz = np.repeat(np.array(trial.object_xyz[:1], dtype=float), len(trial.object_xyz), axis=0)
    xyz[:, 0] += dx
    xyz[-1, 2] += lift
    return dataclasses.replace(trial, object_name=name, object_xyz=xyz)


def distance_cases(trials: Sequence[Trial]) -> list[Trial]:
    """The trials exercise 0.1 is checked on: the recorded ``trials`` and two made from the first: an
    object lifted 5 cm at the end without moving on the desk, and one pushed 0.3 m away and back."""
    base = trials[0]
    n = len(base.t)
    half = (n - 1) // 2
    away_and_back = 0.3 * np.concatenate([np.linspace(0, 1, half + 1), np.linspace(1, 0, n - half)[1:]])
    return [
        *trials,
        _moved_trial(base, "object lifted 5 cm, not moved on the desk", lift=0.05),
        _moved_trial(base, "object pushed 0.3 m away and back", dx=away_and_back),
    ]


#: What answers exercise 0.1 in the library: an answer that uses it is not the student's own work.
DISTANCE_LIBRARY: tuple[object, ...] = (vars(Trial)["displacement"], summarise, farthest_object)


def check_distance_moved(fn: object, trials: Sequence[Trial]) -> bool:
    """Exercise 0.1 (your task): ``fn(trial)`` must return how far (m) the object ends from where it
    started, on the desk (the horizontal distance between ``trial.object_xyz`` at the last and at the
    first reading), for the recorded trials and the made-up ones of :func:`distance_cases`; the
    verdict says which object moves farthest. ``Trial.displacement`` is not the student's own work."""
    cases = distance_cases(trials)
    names = [f"the {t.object_name}" for t in cases]
    wanted = [float(t.displacement[-1]) for t in cases]
    moved = ", ".join(f"{t.object_name} {d:.3f} m" for t, d in zip(trials, wanted, strict=False))
    return check_cases(
        fn,
        [(t,) for t in cases],
        wanted,
        exercise="0.1",
        blank="define a function distance_moved(trial) returning metres",
        library=DISTANCE_LIBRARY,
        case_names=names,
        right=f"{moved}: the {farthest_object(trials)} ends farthest from where it started",
    )


def _without_touch(trial: Trial) -> Trial:
    """A copy of ``trial`` in which the touch sensor never fires (a test case: no contact)."""
    sensors = np.array(trial.sensors, dtype=float)
    sensors[:, TOUCH] = 0.0
    return dataclasses.replace(trial, sensors=sensors)


#: What answers exercise 0.2 in the library: an answer that uses it is not the student's own work.
FIRST_CONTACT_LIBRARY: tuple[object, ...] = (
    vars(Trial)["first_contact"],
    vars(Trial)["first_contact_s"],
    summarise,
)


def check_first_contact(fn: object, trials: Sequence[Trial]) -> bool:
    """Exercise 0.2 (your task): ``fn(trial)`` must return the time (s) of the first reading whose
    touch sensor is 1, or None for a trial without contact; checked on every trial and on a copy of
    the first one with the touch removed. ``Trial.first_contact_s`` is not the student's own work."""
    if not callable(fn):
        return verdict(False, "", "define a function first_contact(trial) returning seconds or None")
    if not own_work(fn, FIRST_CONTACT_LIBRARY):
        return False
    cases = [*trials, _without_touch(trials[0])]
    for trial in cases:
        ok, got = call_safely(fn, trial)
        what = f"the {trial.object_name}" if trial.object_name else "the trial"
        truth = trial.first_contact_s
        if truth is None:
            what = f"the {trial.object_name} with its touch removed (no contact)"
        if not ok:
            return not_yet("0.2", f"for {what}: {got}")
        if truth is None:
            good = got is None
        else:
            good = isinstance(got, int | float | np.number) and not isinstance(got, bool)
            good = good and abs(float(got) - truth) < 1e-9
        if not good:
            return not_yet("0.2", f"for {what}: got {short(got)}, wanted {short(truth)}")
    times = ", ".join(f"{t.object_name} {t.first_contact_s} s" for t in trials)
    return verdict(True, f"first contact: {times}; None without contact", "")
