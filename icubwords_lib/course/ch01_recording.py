"""Notebook 01, recording: the reach, the eye, fixation, roundness, and the trial explorer widget."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from functools import lru_cache

import ipywidgets as widgets
import numpy as np

from icubwords_lib.course.ch00_question import show_cycle, summarise, touch_cycles
from icubwords_lib.course.display import (
    FRAME_SIZE,
    PicturedVBox,
    call_safely,
    check_cases,
    figure_png,
    not_yet,
    own_work,
    plt,
    short,
    show_and_close,
    text_table,
    verdict,
)
from icubwords_lib.reports import plots_world
from icubwords_lib.sim import vision
from icubwords_lib.sim.objects import OBJECT_NAMES
from icubwords_lib.sim.recording import N_CYCLES, Trial, run_trial, scripted_targets
from icubwords_lib.sim.world import DEFAULT_SETTINGS, World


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


def eye_at_start(
    object_name: str = "sphere", offset: tuple[float, float] = (0.0, 0.0), scale: float = 1.0
) -> vision.EyeFrame:
    """The left eye's frame at t = 0 (RGB, object mask, centroid, roundness), of the default eye's
    size (:data:`~icubwords_lib.sim.vision.IMAGE_WIDTH` x :data:`~icubwords_lib.sim.vision.IMAGE_HEIGHT`)."""
    with World(object_name, offset=offset, scale=scale) as world:
        world.reset()
        return world.eye_frame()


def plot_eye(frame: vision.EyeFrame, title: str = "") -> plt.Figure:
    """An eye frame next to its object mask, titled with the image size (pixels) and the mask's roundness."""
    fig, (a, b) = plt.subplots(1, 2, figsize=(6, 2.4))
    a.imshow(frame.rgb)
    height, width = frame.mask.shape
    a.set_title(f"{title} eye image ({width} x {height})".strip(), fontsize=9)
    b.imshow(frame.mask, cmap="gray")
    b.set_title(f"mask, roundness {vision.roundness(frame.mask):.3f}", fontsize=9)
    for x in (a, b):
        x.set_xticks([])
        x.set_yticks([])
    fig.tight_layout()
    return fig


def fixation_trace(object_name: str = "sphere", cycles: int = N_CYCLES) -> tuple[np.ndarray, np.ndarray]:
    """Run the scripted reach and return (t (T,) s, offset (T, 2) px): the fixated point's offset
    from the eye image's centre (columns right, rows down; the point ``WorldSettings.fixation``
    names) at every reading; NaN when the object is out of sight."""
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
    rows = [
        [name, measured, "" if paper is None else f"{paper:.2f}"]
        for name, measured, paper in plots_world.roundness_table(trials)
    ]
    return text_table([("object", "<10"), ("measured", ">10.3f"), ("paper", ">8")], rows)


@lru_cache(maxsize=8)
def explore_trial(
    object_name: str = "sphere", dx: float = 0.0, dy: float = 0.0, scale: float = 1.0, cycles: int = N_CYCLES
) -> Trial:
    """A trial with pictures at every cycle (viewer :data:`FRAME_SIZE` and eye), for the explorer.

    ``dx``, ``dy``: object offset on the desk (m, within +-0.15); ``scale``: size factor.
    Cached, so moving the cycle slider never re-runs the simulation (a new trial takes seconds).
    """
    return run_trial(
        object_name, offset=(dx, dy), scale=scale, cycles=cycles, frames=True, frame_size=FRAME_SIZE
    )


def explorer_view(
    object_name: str = "sphere", dx: float = 0.0, dy: float = 0.0, scale: float = 1.0, k: int = 6
) -> plt.Figure:
    """The explorer's picture: cycle ``k`` of the (cached) trial for these settings."""
    return show_cycle(explore_trial(object_name, float(dx), float(dy), float(scale)), k)


def _explorer_callback(object_name: str, dx: float, dy: float, scale: float, k: int) -> None:
    """Widget callback: display :func:`explorer_view` once (in the widget's output) and close it.

    The figure is closed even if displaying it fails: a figure left open in pyplot would be
    shown a second time, outside the widget, by the inline backend's flush (which
    ``ipywidgets.interactive`` runs before every update) or at the end of the next cell.
    """
    show_and_close(explorer_view(object_name, dx, dy, scale, k))


def make_explorer() -> PicturedVBox:
    """An ipywidgets panel: object, offset (m), scale, and a Play button / slider over the cycles.

    Changing the object, offset or scale runs one new trial with pictures (a few seconds);
    moving the cycle slider only redraws a precomputed frame.
    """

    style = {"description_width": "70px"}
    controls = {
        "object_name": widgets.Dropdown(
            options=list(OBJECT_NAMES), value="sphere", description="object", style=style
        ),
        "dx": widgets.FloatSlider(
            0.0, min=-0.1, max=0.1, step=0.02, description="dx (m)", continuous_update=False
        ),
        "dy": widgets.FloatSlider(
            0.0, min=-0.1, max=0.1, step=0.02, description="dy (m)", continuous_update=False
        ),
        "scale": widgets.FloatSlider(
            1.0, min=0.8, max=1.2, step=0.1, description="scale", continuous_update=False
        ),
        "k": widgets.IntSlider(6, min=0, max=N_CYCLES - 1, description="cycle", continuous_update=True),
    }
    play = widgets.Play(value=6, min=0, max=N_CYCLES - 1, interval=400, description="play")
    widgets.jslink((play, "value"), (controls["k"], "value"))
    panel = widgets.interactive(_explorer_callback, **controls)
    explorer = PicturedVBox([play, panel])
    explorer.fallback_png = figure_png(explorer_view(**{k: c.value for k, c in controls.items()}))
    return explorer


#: What answers exercise 1.1 in the library: an answer that uses it is not the student's own work.
TOUCH_COUNT_LIBRARY: tuple[object, ...] = (touch_cycles, summarise, vars(Trial)["contact_cycles"])


def check_touch_counter(fn: Callable[[Trial], object] | None, trials: Sequence[Trial]) -> bool:
    """Exercise 1.1: ``fn(trial)`` must return the number of cycles with touch = 1
    (``course.touch_cycles`` and ``Trial.contact_cycles`` are not the student's own work)."""
    if not callable(fn):
        return verdict(False, "", "define a function touch_counter(trial) that returns an int")
    if not own_work(fn, TOUCH_COUNT_LIBRARY):
        return False
    for trial in trials:
        ok, got = call_safely(fn, trial)
        if not ok:
            return not_yet("1.1", f"for the {trial.object_name}: {got}")
        if got is None or isinstance(got, bool) or not np.isscalar(got) or got != touch_cycles(trial):
            return not_yet(
                "1.1", f"for the {trial.object_name}: got {short(got)}, wanted {touch_cycles(trial)}"
            )
    counts = ", ".join(f"{t.object_name} {touch_cycles(t)}" for t in trials)
    return verdict(True, f"touch cycles: {counts}", "")


def check_disc_mask(mask: object, radius: float = 15.0) -> bool:
    """Exercise 1.2: a boolean mask the size of the eye image holding one disc of ``radius`` px; its
    roundness is shown."""
    shape = (vision.IMAGE_HEIGHT, vision.IMAGE_WIDTH)
    if mask is None:
        return verdict(False, "", f"set `mask` to a {shape} boolean array holding a disc of radius 15 px")
    arr = np.asarray(mask)
    if arr.shape != (vision.IMAGE_HEIGHT, vision.IMAGE_WIDTH):
        return not_yet("1.2", f"the mask has shape {arr.shape}; it must be {shape} like the eye image")
    area = int(arr.astype(bool).sum())
    expected = np.pi * radius**2
    if abs(area - expected) > 0.1 * expected:
        return not_yet(
            "1.2", f"the mask has {area} pixels; a disc of radius {radius:g} has about {expected:.0f}"
        )
    r = vision.roundness(arr.astype(bool))
    if r <= 0.8:
        return not_yet("1.2", f"roundness {r:.3f} is too low for a disc")
    return verdict(True, f"roundness of your disc: {r:.3f} (a perfect circle would give 1)", "")


def _test_masks() -> list[np.ndarray]:
    """Eye-sized (96, 128) boolean masks with known shapes: a disc, a square, a tall 8 x 50 bar (a
    standing cylinder's silhouette) and a block in the image's corner (it touches the border)."""
    rows, cols = np.mgrid[0 : vision.IMAGE_HEIGHT, 0 : vision.IMAGE_WIDTH]
    disc = (rows - 47.5) ** 2 + (cols - 63.5) ** 2 <= 15**2
    shapes = [disc]
    for r0, r1, c0, c1 in ((30, 50, 40, 60), (20, 70, 60, 68), (0, 30, 0, 40)):
        m = np.zeros((vision.IMAGE_HEIGHT, vision.IMAGE_WIDTH), dtype=bool)
        m[r0:r1, c0:c1] = True
        shapes.append(m)
    return shapes


def check_roundness(fn: object) -> bool:
    """Exercise 1.3 (your task): ``fn(mask)`` must return the circularity 4 pi A / P^2 of a boolean
    mask, as :func:`icubwords_lib.sim.vision.roundness` measures it (which, like ``vision.measure``, is
    refused as the answer),
    within 1e-9."""
    masks = _test_masks()
    values = ", ".join(
        f"{name} {vision.roundness(m):.3f}" for name, m in zip(_MASK_NAMES, masks, strict=True)
    )
    return check_cases(
        fn,
        [(m,) for m in masks],
        vision.roundness,
        exercise="1.3",
        blank="define a function my_roundness(mask) returning a number",
        right=f"roundness of the test shapes: {values}",
        library=(vision.roundness, vision.measure),
        case_names=[f"the {name}, {int(m.sum())} pixels" for name, m in zip(_MASK_NAMES, masks, strict=True)],
    )


_MASK_NAMES = ("disc", "square", "bar", "corner block")


def check_servo_step(fn: object) -> bool:
    """Exercise 1.4 (your task): ``fn(pan, tilt, point_px)`` must return the neck angles (rad) after one
    step of the proportional visual servo that brings ``point_px`` (column, row) towards the centre of
    the default 128 x 96, 70-degree eye image, without clipping (``vision.servo_step`` and
    ``vision.angular_error`` are not the student's own work)."""

    def want(pan: float, tilt: float, point: tuple[float, float]) -> tuple[float, float]:
        return vision.servo_step(pan, tilt, *vision.angular_error(point))

    cases = [
        (0.0, 0.0, (63.5, 47.5)),
        (0.1, -0.2, (20.0, 47.5)),
        (0.0, 0.3, (63.5, 90.0)),
        (-0.2, 0.1, (110.0, 5.0)),
    ]
    pan, tilt = want(*cases[1])
    return check_cases(
        fn,
        cases,
        want,
        exercise="1.4",
        blank="define a function servo_step(pan, tilt, point_px) returning (pan, tilt)",
        library=(vision.servo_step, vision.angular_error),
        case_names=[f"pan {p:g}, tilt {t:g}, point ({c:g}, {r:g})" for p, t, (c, r) in cases],
        results=("the pan", "the tilt"),
        right=f"an object 43.5 px left of the centre: the pan goes from 0.100 to {pan:.3f} rad, "
        f"the tilt stays at {tilt:.3f} rad",
    )
