"""Notebook 00, the question and the world: the scripted reach, what happens to each object."""

from __future__ import annotations

import dataclasses
from collections.abc import Collection, Sequence

import numpy as np

from .. import plots_world
from ..objects import TRAINING_OBJECTS
from ..recording import N_CYCLES, Trial, run_trial
from ..world import DEFAULT_SETTINGS, SENSOR_NAMES, WorldSettings
from .display import FRAME_SIZE, call_safely, not_yet, own_work, plt, short, text_table, verdict

TOUCH = SENSOR_NAMES.index("touch")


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
    """What happened in one trial: first contact time (s, or None), touch readings,
    final displacement of the object (m) and final shoulder encoder (scaled to [0, 1])."""
    k = trial.first_contact
    return {
        "object": trial.object_name,
        "first_contact_s": None if k is None else float(trial.t[k]),
        "touch_readings": touch_cycles(trial),
        "moved_m": float(np.round(trial.displacement[-1], 3)),
        "final_shoulder": float(np.round(trial.sensors[-1, 0], 3)),
    }


def summary_table(trials: Sequence[Trial]) -> str:
    """A plain-text table of :func:`summarise` for each trial (one line per object)."""
    width = max([10] + [len(t.object_name) + 2 for t in trials])  # probe names are longer
    columns = [
        ("object", f"<{width}"),
        ("first contact (s)", ">18"),
        ("touch readings", ">16d"),
        ("moved (m)", ">11.3f"),
        ("shoulder", ">10.3f"),
    ]
    rows = []
    for s in map(summarise, trials):
        fc = "never" if s["first_contact_s"] is None else f"{s['first_contact_s']:.1f}"
        rows.append([s["object"], fc, s["touch_readings"], s["moved_m"], s["final_shoulder"]])
    return text_table(columns, rows)


def plot_displacement(trials: Sequence[Trial]) -> plt.Figure:
    """How far each object has moved (m) over time, with its touch readings marked as dots."""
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


def check_farthest(answer: object, trials: Sequence[Trial]) -> bool:
    """Exercise 0.1: which object moves farthest? ``answer`` is an object name."""
    truth = farthest_object(trials)
    moved = next(t for t in trials if t.object_name == truth).displacement[-1]
    if not isinstance(answer, str):
        return verdict(False, "", "set `farthest` to one of the names 'sphere', 'box', 'cylinder'")
    if answer.strip().lower() != truth:
        return not_yet("0.1", f"the {answer.strip()!r} is not the object that ends farthest from its start")
    return verdict(True, f"the {truth} moves farthest ({moved:.2f} m)", "")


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
