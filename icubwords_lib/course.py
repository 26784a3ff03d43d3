"""Helpers behind the course notebooks: trial summaries, widget callbacks and exercise checks.

The notebooks stay thin: every computation or picture they show is one call here
(or in :mod:`icubwords_lib.recording` / :mod:`icubwords_lib.plots_world`), and each
function has a unit test in ``tests/test_course.py``.

Exercise checks (``check_*``) never raise: they print ``right: ...`` or
``not yet: ...`` with a hint and return True or False, so a notebook with a
blank answer still runs from top to bottom.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from functools import lru_cache

import matplotlib

if matplotlib.get_backend().lower() not in ("agg", "module://matplotlib_inline.backend_inline"):
    matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from . import plots_world, vision  # noqa: E402
from .objects import OBJECT_NAMES, TRAINING_OBJECTS  # noqa: E402
from .recording import N_CYCLES, Trial, run_trial, scripted_targets  # noqa: E402
from .world import DEFAULT_SETTINGS, SENSOR_NAMES, World  # noqa: E402

#: Picture size (width, height) in pixels of the viewer frames the notebooks record.
FRAME_SIZE: tuple[int, int] = (240, 180)
TOUCH = SENSOR_NAMES.index("touch")


# ---------------------------------------------------------------- trials and summaries
def training_trials(
    frames: bool = False, cycles: int = N_CYCLES, frame_size: tuple[int, int] = FRAME_SIZE
) -> list[Trial]:
    """The scripted reach for sphere, box and cylinder (in word order), optionally with pictures."""
    return [run_trial(name, cycles=cycles, frames=frames, frame_size=frame_size) for name in TRAINING_OBJECTS]


def displacement(trial: Trial) -> np.ndarray:
    """Horizontal distance (m) of the object from where it started, at every reading: shape (T,)."""
    xy = trial.object_xyz[:, :2]
    return np.linalg.norm(xy - xy[0], axis=1)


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
        "moved_m": float(np.round(displacement(trial)[-1], 3)),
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
        d = displacement(trial)
        (line,) = ax.plot(trial.t, d, lw=1.8, label=trial.object_name)
        touched = trial.sensors[:, TOUCH] > 0.5
        ax.plot(trial.t[touched], d[touched], "o", color=line.get_color(), ms=4)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("object moved (m)")
    ax.set_title("Object displacement (dots: touch = 1)")
    ax.legend()
    fig.tight_layout()
    return fig


def plot_reach(cycles: int = N_CYCLES) -> plt.Figure:
    """The scripted reach: shoulder target (rad) applied after each reading."""
    targets = scripted_targets(cycles)
    t = DEFAULT_SETTINGS.cycle * np.arange(cycles)
    fig, ax = plt.subplots(figsize=(5, 3))
    ax.step(t, targets, where="post")
    ax.set_xlabel("time of reading (s)")
    ax.set_ylabel("shoulder roll target (rad)")
    ax.set_title("Scripted reach: side (1.4 rad) to front (0 rad)")
    fig.tight_layout()
    return fig


# ---------------------------------------------------------------- the eye
def eye_at_start(
    object_name: str = "sphere", offset: tuple[float, float] = (0.0, 0.0), scale: float = 1.0
) -> vision.EyeFrame:
    """The left eye's 64 x 48 frame at t = 0 (RGB, object mask, centroid, roundness)."""
    with World(object_name, offset=offset, scale=scale) as world:
        world.reset()
        return world.eye_frame()


def plot_eye(frame: vision.EyeFrame, title: str = "") -> plt.Figure:
    """An eye frame next to its object mask, titled with the mask's roundness."""
    fig, (a, b) = plt.subplots(1, 2, figsize=(6, 2.4))
    a.imshow(frame.rgb)
    a.set_title(f"{title} eye image (64 x 48)".strip(), fontsize=9)
    b.imshow(frame.mask, cmap="gray")
    b.set_title(f"mask, roundness {vision.roundness(frame.mask):.3f}", fontsize=9)
    for x in (a, b):
        x.set_xticks([])
        x.set_yticks([])
    fig.tight_layout()
    return fig


def fixation_trace(object_name: str = "sphere", cycles: int = N_CYCLES) -> tuple[np.ndarray, np.ndarray]:
    """Run the scripted reach and return (t (T,) s, offset (T, 2) px): the silhouette centroid's
    offset from the eye image's centre (columns right, rows down) at every reading; NaN when
    the object is out of sight."""
    script = scripted_targets(cycles)
    t = np.zeros(cycles)
    off = np.full((cycles, 2), np.nan)
    with World(object_name) as world:
        reading = world.reset()
        lo, hi = world.shoulder_limits
        for k in range(cycles):
            t[k] = reading.t
            if reading.image_centre_offset_px is not None:
                off[k] = reading.image_centre_offset_px
            if k < cycles - 1:
                reading = world.step((script[k] - lo) / (hi - lo))
    return t, off


def plot_fixation(traces: dict[str, tuple[np.ndarray, np.ndarray]]) -> plt.Figure:
    """Distance (px) of the silhouette from the image centre over time, one line per object."""
    fig, ax = plt.subplots(figsize=(6, 3))
    for name, (t, off) in traces.items():
        ax.plot(t, np.hypot(off[:, 0], off[:, 1]), label=name)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("offset from centre (px)")
    ax.set_title("Fixation: how far the object is from the eye's image centre")
    ax.legend()
    fig.tight_layout()
    return fig


def roundness_report(trials: Sequence[Trial]) -> str:
    """Plain-text table: roundness at t = 0 measured here and in the paper, per object."""
    lines = [f"{'object':<10}{'measured':>10}{'paper':>8}"]
    for name, measured, paper in plots_world.roundness_table(trials):
        lines.append(f"{name:<10}{measured:>10.3f}{'' if paper is None else f'{paper:.2f}':>8}")
    return "\n".join(lines)


# ---------------------------------------------------------------- the explorer widget
@lru_cache(maxsize=8)
def explore_trial(
    object_name: str = "sphere", dx: float = 0.0, dy: float = 0.0, scale: float = 1.0, cycles: int = N_CYCLES
) -> Trial:
    """A trial with pictures at every cycle (viewer :data:`FRAME_SIZE` and eye), for the explorer.

    ``dx``, ``dy``: object offset on the desk (m, within +-0.15); ``scale``: size factor.
    Cached, so moving the cycle slider never re-runs the simulation (about 3 s per new trial).
    """
    return run_trial(
        object_name, offset=(dx, dy), scale=scale, cycles=cycles, frames=True, frame_size=FRAME_SIZE
    )


def show_cycle(trial: Trial, k: int) -> plt.Figure:
    """Cycle ``k`` of a trial recorded with frames: viewer, eye and sensor traces (clamped to 0..T-1)."""
    if not trial.frames:
        raise ValueError("this trial has no frames; run it with frames=True (or use explore_trial)")
    k = int(min(max(int(k), 0), len(trial.frames) - 1))
    return plots_world.trial_frame(trial, k)


def explorer_view(
    object_name: str = "sphere", dx: float = 0.0, dy: float = 0.0, scale: float = 1.0, k: int = 6
) -> plt.Figure:
    """The explorer's picture: cycle ``k`` of the (cached) trial for these settings."""
    return show_cycle(explore_trial(object_name, float(dx), float(dy), float(scale)), k)


def _explorer_callback(object_name: str, dx: float, dy: float, scale: float, k: int) -> None:
    """Widget callback: draw :func:`explorer_view` into the widget's output and close the figure."""
    from IPython.display import display

    fig = explorer_view(object_name, dx, dy, scale, k)
    display(fig)
    plt.close(fig)


def make_explorer():
    """An ipywidgets panel: object, offset (m), scale, and a Play button / slider over the cycles.

    Changing the object, offset or scale runs one new trial with pictures (a few seconds);
    moving the cycle slider only redraws a precomputed frame.
    """
    import ipywidgets as w

    style = {"description_width": "70px"}
    controls = {
        "object_name": w.Dropdown(
            options=list(OBJECT_NAMES), value="sphere", description="object", style=style
        ),
        "dx": w.FloatSlider(0.0, min=-0.1, max=0.1, step=0.02, description="dx (m)", continuous_update=False),
        "dy": w.FloatSlider(0.0, min=-0.1, max=0.1, step=0.02, description="dy (m)", continuous_update=False),
        "scale": w.FloatSlider(1.0, min=0.8, max=1.2, step=0.1, description="scale", continuous_update=False),
        "k": w.IntSlider(6, min=0, max=N_CYCLES - 1, description="cycle", continuous_update=True),
    }
    play = w.Play(value=6, min=0, max=N_CYCLES - 1, interval=400, description="play")
    w.jslink((play, "value"), (controls["k"], "value"))
    panel = w.interactive(_explorer_callback, **controls)
    return w.VBox([play, panel])


# ---------------------------------------------------------------- exercise checks
def _verdict(ok: bool, right: str, hint: str) -> bool:
    print(("right: " + right) if ok else ("not yet: " + hint))
    return ok


def farthest_object(trials: Sequence[Trial]) -> str:
    """Name of the object that ends the trial farthest from where it started."""
    return max(trials, key=lambda tr: displacement(tr)[-1]).object_name


def check_farthest(answer: object, trials: Sequence[Trial]) -> bool:
    """Exercise 0.1: which object moves farthest? ``answer`` is an object name."""
    truth = farthest_object(trials)
    moved = displacement(next(t for t in trials if t.object_name == truth))[-1]
    if not isinstance(answer, str):
        return _verdict(False, "", "set `answer` to one of the names 'sphere', 'box', 'cylinder'")
    return _verdict(
        answer.strip().lower() == truth,
        f"the {truth} moves farthest ({moved:.2f} m)",
        "compare displacement(trial)[-1] for the three trials",
    )


def first_contact_time(trial: Trial) -> float | None:
    """Time (s) of the first reading with touch = 1, or None if the hand never touches."""
    k = trial.first_contact
    return None if k is None else float(trial.t[k])


def check_first_contact(answer: object, trial: Trial) -> bool:
    """Exercise 0.2: at what time (s) does the hand first touch ``trial``'s object?"""
    truth = first_contact_time(trial)
    try:
        value = float(answer)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return _verdict(False, "", "set `answer` to a number of seconds, e.g. 2.5")
    return _verdict(
        truth is not None and abs(value - truth) < 1e-6,
        f"the first contact with the {trial.object_name} is at t = {truth:.1f} s"
        if truth is not None
        else "",
        "find the first index where trial.sensors[:, 3] is 1 and read trial.t there",
    )


def check_touch_counter(fn: Callable[[Trial], object] | None, trials: Sequence[Trial]) -> bool:
    """Exercise 1.1: ``fn(trial)`` must return the number of readings with touch = 1."""
    if not callable(fn):
        return _verdict(False, "", "define a function touch_counter(trial) that returns an int")
    for trial in trials:
        try:
            got = fn(trial)
        except Exception as exc:  # a student's function may fail in any way: report, never raise
            return _verdict(False, "", f"your function raised {type(exc).__name__}: {exc}")
        if got is None or isinstance(got, bool) or not np.isscalar(got) or got != touch_cycles(trial):
            return _verdict(
                False, "", f"for the {trial.object_name} it returned {got!r}; count sensors[:, 3] == 1"
            )
    counts = ", ".join(f"{t.object_name} {touch_cycles(t)}" for t in trials)
    return _verdict(True, f"touch readings: {counts}", "")


def check_disc_mask(mask: object, radius: float = 15.0) -> bool:
    """Exercise 1.2: a (48, 64) boolean mask holding one disc of ``radius`` px; its roundness is shown."""
    if mask is None:
        return _verdict(False, "", "set `mask` to a (48, 64) boolean array holding a disc of radius 15 px")
    arr = np.asarray(mask)
    if arr.shape != (vision.IMAGE_HEIGHT, vision.IMAGE_WIDTH):
        return _verdict(False, "", f"the mask has shape {arr.shape}; it must be (48, 64) like the eye image")
    area = int(arr.astype(bool).sum())
    expected = np.pi * radius**2
    if abs(area - expected) > 0.1 * expected:
        return _verdict(
            False, "", f"the mask has {area} pixels; a disc of radius {radius:g} has about {expected:.0f}"
        )
    r = vision.roundness(arr.astype(bool))
    return _verdict(
        r > 0.8,
        f"roundness of your disc: {r:.3f} (a perfect circle would give 1)",
        f"roundness {r:.3f} is too low for a disc",
    )
