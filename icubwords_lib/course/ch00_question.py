"""Notebook 00, the question and the world: the scripted reach, what happens to each object."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .. import plots_world
from ..objects import TRAINING_OBJECTS
from ..recording import N_CYCLES, Trial, run_trial
from ..world import SENSOR_NAMES
from .display import FRAME_SIZE, plt, verdict

TOUCH = SENSOR_NAMES.index("touch")


def training_trials(
    frames: bool = False, cycles: int = N_CYCLES, frame_size: tuple[int, int] = FRAME_SIZE
) -> list[Trial]:
    """The scripted reach for sphere, box and cylinder (in word order), optionally with pictures."""
    return [run_trial(name, cycles=cycles, frames=frames, frame_size=frame_size) for name in TRAINING_OBJECTS]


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
    lines = [
        f"{'object':<10}{'first contact (s)':>18}{'touch readings':>16}{'moved (m)':>11}{'shoulder':>10}"
    ]
    for trial in trials:
        s = summarise(trial)
        fc = "never" if s["first_contact_s"] is None else f"{s['first_contact_s']:.1f}"
        lines.append(
            f"{s['object']:<10}{fc:>18}{s['touch_readings']:>16d}{s['moved_m']:>11.3f}{s['final_shoulder']:>10.3f}"
        )
    return "\n".join(lines)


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
        return verdict(False, "", "set `answer` to one of the names 'sphere', 'box', 'cylinder'")
    return verdict(
        answer.strip().lower() == truth,
        f"the {truth} moves farthest ({moved:.2f} m)",
        "compare trial.displacement[-1] for the three trials",
    )


def check_first_contact(answer: object, trial: Trial) -> bool:
    """Exercise 0.2: at what time (s) does the hand first touch ``trial``'s object?"""
    truth = trial.first_contact_s
    try:
        value = float(answer)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return verdict(False, "", "set `answer` to a number of seconds, e.g. 2.5")
    return verdict(
        truth is not None and abs(value - truth) < 1e-6,
        f"the first contact with the {trial.object_name} is at t = {truth:.1f} s"
        if truth is not None
        else "",
        "find the first index where trial.sensors[:, 3] is 1 and read trial.t there",
    )
