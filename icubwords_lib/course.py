"""Helpers behind the course notebooks: trial summaries, widget callbacks and exercise checks.

The notebooks stay thin: every computation or picture they show is one call here
(or in :mod:`icubwords_lib.recording` / :mod:`icubwords_lib.plots_world`), and each
function has a unit test in ``tests/test_course.py``.

Exercise checks (``check_*``) never raise: they print ``right: ...`` or
``not yet: ...`` with a hint and return True or False, so a notebook with a
blank answer still runs from top to bottom.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import matplotlib

if matplotlib.get_backend().lower() not in ("agg", "module://matplotlib_inline.backend_inline"):
    matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from . import pipeline, plots_world, vision  # noqa: E402
from .analysis import spearman  # noqa: E402
from .experiments import CONDITIONS  # noqa: E402
from .objects import OBJECT_NAMES, TRAINING_OBJECTS  # noqa: E402
from .recording import N_CYCLES, Trial, run_trial, scripted_targets  # noqa: E402
from .results import MeaningMap, ReproduceSettings, Results, read_results_file  # noqa: E402
from .training import Replication, TrainingResult, load_controller_list, load_training_set  # noqa: E402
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


# ================================================================ notebooks 02-05: the trained controllers
# The expensive results (controllers, battery, probes) come from pipeline.reproduce, which reuses
# every finished stage of a results folder; the notebooks only compute what is cheap.

#: Environment variable naming the results folder (default: the repository's ``figures/``).
RESULTS_ENV = "ICUBWORDS_RESULTS"
#: Environment variable that makes :func:`load_results` use the quick settings (development only).
QUICK_ENV = "ICUBWORDS_COURSE_QUICK"


def results_dir() -> Path:
    """The results folder: ``$ICUBWORDS_RESULTS`` if set, else the repository's ``figures/``."""
    env = os.environ.get(RESULTS_ENV)
    if env:
        return Path(env)
    import icubwords_lib

    return Path(icubwords_lib.__file__).resolve().parents[1] / "figures"


def _quick_from_env() -> bool:
    return os.environ.get(QUICK_ENV, "").strip().lower() in ("1", "true", "yes", "on")


@dataclass(frozen=True)
class CourseRun:
    """A results folder as the notebooks use it: the results, the controllers and the folder."""

    results: Results
    controllers: list[dict[str, np.ndarray]]  #: one parameter dict per replication
    training: TrainingResult
    folder: Path

    @property
    def analysis_params(self) -> dict[str, np.ndarray]:
        """The analysis controller's parameters (the best in the position and size tests)."""
        return self.controllers[self.results.meaning.analysis_controller]


def load_results(quick: bool | None = None) -> CourseRun:
    """Run or reuse the reproduction in :func:`results_dir` and return it.

    ``quick``: None reads ``$ICUBWORDS_COURSE_QUICK`` (default: the full settings); True uses
    :meth:`ReproduceSettings.quick_settings`. Every finished stage is reused, so this only
    computes what is missing.
    """
    if quick is None:
        quick = _quick_from_env()
    out = results_dir()
    world = pipeline.results_world(out)
    settings = ReproduceSettings.quick_settings(world) if quick else ReproduceSettings(world=world)
    pipeline.reproduce(out, settings, workers=None, show_progress=False, log=lambda _msg: None)
    results = read_results_file(Results, out / "results.json", "results")
    controllers, training = load_controller_list(out / "controllers.npz")
    return CourseRun(results, controllers, training, out)


def results_banner(results: Results) -> str:
    """One line saying which run the results come from (QUICK RUN: not the reproduction)."""
    n = len(results.training.replications)
    trials = results.generalization.test_settings.trials
    head = f"{n} controllers, {trials} open-loop trials per condition and controller"
    return f"{head}. {results.note}" if results.quick else f"{head} (full run)."


def load_course_training_set(run: CourseRun) -> np.ndarray:
    """The (6, 30, 8) training set the run's controllers were trained on."""
    return load_training_set(run.folder / "training_set.npz")


def show_result_image(run: CourseRun, name: str, width: int = 800):
    """An IPython Image of a figure file of the results folder (e.g. ``"fig5_training.png"``)."""
    from IPython.display import Image

    return Image(filename=str(run.folder / name), width=width)


# ---------------------------------------------------------------- 02: network and BPTT
def count_parameters(params: dict[str, np.ndarray]) -> int:
    """Number of weights and biases of one controller."""
    return int(sum(np.asarray(v).size for v in params.values()))


def parameter_table(params: dict[str, np.ndarray]) -> str:
    """Name, shape and size of each parameter array of one controller, and the total."""
    lines = [f"{'parameter':<10}{'shape':>10}{'size':>6}"]
    for name, v in params.items():
        lines.append(f"{name:<10}{str(tuple(np.shape(v))):>10}{np.size(v):>6d}")
    lines.append(f"{'total':<10}{'':>10}{count_parameters(params):>6d}")
    return "\n".join(lines)


def training_log(result, every: int = 2000, replication: int = 0) -> str:
    """E, SSE and max |y* - y| of one replication every ``every`` epochs, from the recorded curves."""
    ep = np.asarray(result.curve_epochs)
    keep = (ep % every == 0) | (ep == ep[-1])
    lines = [f"{'epoch':>7}{'E':>12}{'SSE':>10}{'max err':>9}"]
    for k in np.flatnonzero(keep):
        lines.append(
            f"{int(ep[k]):>7d}{result.curve_E[k, replication]:>12.3e}"
            f"{result.curve_sse[k, replication]:>10.3f}{result.curve_max_abs[k, replication]:>9.3f}"
        )
    return "\n".join(lines)


def _fit_rows(rows: Sequence[Replication]) -> str:
    lines = [f"{'rep':>3}{'epochs':>8}{'converged':>11}{'E':>12}{'SSE':>10}{'max err':>9}{'fits':>6}"]
    for r in rows:
        lines.append(
            f"{r.index:>3d}{r.epochs:>8d}{'yes' if r.converged else 'no':>11}"
            f"{r.E:>12.3e}{r.sse:>10.3f}{r.max_abs_error:>9.3f}{'yes' if r.fits() else 'no':>6}"
        )
    return "\n".join(lines)


def fit_table(result) -> str:
    """Per-replication epochs, converged, E, SSE, max error and whether every output is within 0.1."""
    return _fit_rows(result.summary_rows())


def replication_summary(results: Results) -> str:
    """:func:`fit_table` for the replications of a results folder (from ``results.json``)."""
    return _fit_rows(results.training.replications)


def saturation_report(params: dict[str, np.ndarray], training_set: np.ndarray) -> str:
    """How many closed-loop outputs are saturated (y < 0.01 or y > 0.99) and how many of those are wrong."""
    from .bptt import forward_closed_loop

    fwd = forward_closed_loop(params, training_set)
    y, target = fwd["y"], fwd["target"]
    sat = (y < 0.01) | (y > 0.99)
    wrong = sat & (np.abs(target - y) > 0.5)
    delta = (target - y) * y * (1 - y)
    return (
        f"outputs: {y.size}, saturated: {int(sat.sum())}, saturated at the wrong value: {int(wrong.sum())}; "
        f"largest |delta| among those: {float(np.abs(delta[wrong]).max()) if wrong.any() else 0.0:.1e}"
    )


def check_parameter_count(answer: object) -> bool:
    """Exercise 2.1: how many weights and biases does one controller have?"""
    from .network import PARAM_SHAPES

    truth = int(sum(np.prod(s) for s in PARAM_SHAPES.values()))
    if isinstance(answer, bool) or not isinstance(answer, int | np.integer):
        return _verdict(False, "", "set `answer` to a whole number")
    return _verdict(
        int(answer) == truth,
        f"{truth} = 10 x 8 + 10 x 10 + 10 + 8 x 10 + 8",
        "count w_hx (10 x 8), w_hh (10 x 10), k_h (10), w_yh (8 x 10) and k_y (8)",
    )


def _call(fn: Callable, *args: object) -> tuple[bool, object]:
    """Call a student's function; (True, value) or (False, error message). Never raises."""
    try:
        return True, fn(*args)
    except Exception as exc:  # a student's function may fail in any way: report, never raise
        return False, f"your function raised {type(exc).__name__}: {exc}"


def check_closed_loop_input(fn: object) -> bool:
    """Exercise 2.2: ``fn(s_star_next, y)`` must return the closed-loop input 0.1 s* + 0.9 y."""
    if not callable(fn):
        return _verdict(False, "", "define a function next_input(s_star_next, y) returning an array")
    rng = np.random.default_rng(2)
    s, y = rng.uniform(size=(6, 8)), rng.uniform(size=(6, 8))
    ok, got = _call(fn, s, y)
    if not ok:
        return _verdict(False, "", str(got))
    try:
        good = np.allclose(np.asarray(got, dtype=float), 0.1 * s + 0.9 * y)
    except (TypeError, ValueError):
        good = False
    return _verdict(
        good,
        "x(t+1) = 0.1 s*(t+1) + 0.9 y(t): the network mostly hears its own prediction",
        "the recorded pattern gets weight 0.1 and the network's own output 0.9",
    )


def check_output_delta(fn: object) -> bool:
    """Exercise 2.3: ``fn(y_star, y)`` must return the output delta of Eq. 3, (y* - y) y (1 - y)."""
    if not callable(fn):
        return _verdict(False, "", "define a function output_delta(y_star, y) returning an array")
    y_star = np.array([1.0, 0.0, 1.0, 0.5])
    y = np.array([0.9, 0.2, 1e-6, 0.5])
    ok, got = _call(fn, y_star, y)
    if not ok:
        return _verdict(False, "", str(got))
    want = (y_star - y) * y * (1 - y)
    try:
        good = np.allclose(np.asarray(got, dtype=float), want, rtol=1e-9, atol=1e-15)
    except (TypeError, ValueError):
        good = False
    return _verdict(
        good,
        f"delta for y* = 1 and a saturated y = 1e-6: {want[2]:.1e}, almost 0 although the output is wrong",
        "delta = (y* - y) y (1 - y), elementwise",
    )


# ---------------------------------------------------------------- 03: open-loop tests
_RUN_CACHE: dict[tuple, object] = {}


def _params_key(params: dict[str, np.ndarray]) -> str:
    h = hashlib.sha1()
    for k in sorted(params):
        h.update(np.ascontiguousarray(params[k], dtype=np.float64).tobytes())
    return h.hexdigest()


def open_loop_run(
    params: dict[str, np.ndarray], obj="sphere", word_on: bool = True, roundness_on: bool = True
):
    """One open-loop trial (cached): ``word_on`` gives the object's own word at t = 0 (Ling).

    ``obj`` is a preset name or an :class:`~icubwords_lib.objects.ObjectSpec`; a probe has no word,
    so it always runs without word input.
    """
    from .experiments import open_loop_trial
    from .objects import get_object

    spec = get_object(obj)
    word = spec.word if word_on else None
    key = (_params_key(params), spec, word, bool(roundness_on))
    if key not in _RUN_CACHE:
        if len(_RUN_CACHE) > 64:
            _RUN_CACHE.clear()
        _RUN_CACHE[key] = open_loop_trial(params, spec, word=word, roundness_input=bool(roundness_on))
    return _RUN_CACHE[key]


def plot_open_loop(run, title: str = "") -> plt.Figure:
    """Left: word outputs and roundness prediction (``plot_word_outputs``). Right: shoulder and touch."""
    from .plots_experiments import plot_word_outputs

    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.2))
    plot_word_outputs(run, a, title or run.trial.object_name)
    a.legend(fontsize=7, loc="center right")
    t = run.trial.t
    b.plot(t, run.inputs[:, 0], color="k", lw=1.8, label="shoulder read")
    b.plot(t, run.outputs[:, 0], color="tab:orange", ls="--", lw=1.5, label="shoulder output (next target)")
    b.step(t, run.inputs[:, 3], where="mid", color="tab:purple", lw=1.2, label="touch read")
    b.set_ylim(-0.05, 1.05)
    b.set_xlabel("time (s)")
    b.set_title("the network drives the arm", fontsize=9)
    b.legend(fontsize=7)
    fig.tight_layout()
    return fig


def success_report(run, correct_word: int, tolerance: float = 0.1) -> str:
    """The success test on one run: word outputs at the last cycle next to the desired one-hot word."""
    final = run.word_outputs[-1]
    desired = np.eye(3)[correct_word]
    lines = [f"{'unit':<8}{'output':>8}{'desired':>9}{'|diff|':>8}"]
    for i in range(3):
        lines.append(f"word{i + 1:<4}{final[i]:>8.3f}{desired[i]:>9.0f}{abs(final[i] - desired[i]):>8.3f}")
    ok = run.success(correct_word, tolerance)
    lines.append(f"label {run.label}; success (every |diff| <= {tolerance:g}): {ok}")
    return "\n".join(lines)


def conditions_table(condition: str, controller: int = 0, n: int = 6, test=None) -> str:
    """Object, offset (mm) and scale of the first ``n`` trials of a battery condition for one controller."""
    from .experiments import BatterySettings, trial_conditions

    test = test or BatterySettings()
    lines = [f"{'trial':>5}  {'object':<9}{'dx (mm)':>9}{'dy (mm)':>9}{'scale':>7}"]
    for i in range(n):
        name, (dx, dy), scale = trial_conditions(condition, controller, i, test)
        lines.append(f"{i:>5}  {name:<9}{1000 * dx:>9.1f}{1000 * dy:>9.1f}{scale:>7.3f}")
    return "\n".join(lines)


def replication_table(results: Results) -> str:
    """Success (%) per replication and condition, with the epochs of training."""
    g = results.generalization.rates
    lines = [f"{'rep':>3}{'epochs':>8}" + "".join(f"{c:>10}" for c in CONDITIONS)]
    for r, rep in enumerate(results.training.replications):
        lines.append(f"{r:>3}{rep.epochs:>8d}" + "".join(f"{100 * g[c][r]:>9.0f}%" for c in CONDITIONS))
    lines.append(f"{'mean':>11}" + "".join(f"{100 * np.mean(g[c]):>9.1f}%" for c in CONDITIONS))
    lines.append(f"{'sd':>11}" + "".join(f"{100 * np.std(g[c]):>9.1f}%" for c in CONDITIONS))
    return "\n".join(lines)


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
) -> plt.Figure:
    """The open-loop widget's picture: :func:`plot_open_loop` of the (cached) run for these settings."""
    run = open_loop_run(controllers[int(controller)], obj, word_on, roundness_on)
    word = "Ling" if run.word is not None else "NoLing"
    rnd = "roundness on" if roundness_on else "roundness off"
    return plot_open_loop(run, f"controller {controller}, {run.trial.object_name}, {word}, {rnd}")


def make_open_loop_widget(controllers: Sequence[dict]):
    """An ipywidgets panel: controller, object, word on/off, roundness on/off -> one open-loop trial."""
    import ipywidgets as w

    from .objects import OBJECT_NAMES

    def callback(controller: int, obj: str, word_on: bool, roundness_on: bool) -> None:
        _show_and_close(open_loop_view(controllers, controller, obj, word_on, roundness_on))

    return w.interactive(
        callback,
        controller=w.Dropdown(options=list(range(len(controllers))), value=0, description="controller"),
        obj=w.Dropdown(options=list(OBJECT_NAMES), value="sphere", description="object"),
        word_on=w.Checkbox(value=True, description="word at t = 0"),
        roundness_on=w.Checkbox(value=True, description="roundness input"),
    )


def _show_and_close(fig: plt.Figure) -> None:
    from IPython.display import display

    display(fig)
    plt.close(fig)


def paper_success(final_words: Sequence[float], correct_word: int, tolerance: float = 0.1) -> bool:
    """The paper's success test on the three word outputs of the last cycle."""
    desired = np.eye(3)[int(correct_word)]
    return bool(np.all(np.abs(np.asarray(final_words, dtype=float) - desired) <= tolerance))


def check_success_fn(fn: object) -> bool:
    """Exercise 3.1: ``fn(final_words, correct_word)`` must apply the paper's success test."""
    if not callable(fn):
        return _verdict(False, "", "define a function is_success(final_words, correct_word) returning a bool")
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
        ok, got = _call(fn, np.array(words), correct)
        if not ok:
            return _verdict(False, "", str(got))
        if not isinstance(got, bool | np.bool_) or bool(got) != paper_success(words, correct):
            return _verdict(
                False,
                "",
                f"for outputs {words} and word {correct + 1} it returned {got!r}; "
                "every output must be within 0.1 of the one-hot word",
            )
    return _verdict(True, "a label alone is not enough: all three outputs must be within 0.1", "")


def lowest_condition(results: Results) -> list[str]:
    """The condition(s) with the lowest mean success over the controllers."""
    means = {c: results.generalization.mean(c) for c in CONDITIONS}
    low = min(means.values())
    return [c for c, v in means.items() if v == low]


def check_lowest_condition(answer: object, results: Results) -> bool:
    """Exercise 3.2: which condition has the lowest mean success rate over the controllers?"""
    truth = lowest_condition(results)
    if not isinstance(answer, str) or answer.strip().lower() not in CONDITIONS:
        return _verdict(False, "", f"set `answer` to one of {', '.join(map(repr, CONDITIONS))}")
    mean = 100 * results.generalization.mean(truth[0])
    return _verdict(
        answer.strip().lower() in truth,
        f"{' and '.join(truth)}: {mean:.1f} % on average",
        "average results.generalization.rates[condition] over the controllers, for each condition",
    )


# ---------------------------------------------------------------- 04: what the words mean
def label_tracks_text(runs: dict) -> str:
    """Per run: first contact (s), the label at every cycle as a string of digits, the final label."""
    lines = []
    for name, run in runs.items():
        k = run.trial.first_contact
        fc = "never" if k is None else f"{run.trial.t[k]:.1f} s"
        track = "".join(map(str, run.label_track))
        lines.append(f"{name:<17} contact {fc:>6}  labels {track}  final {run.label}")
    return "\n".join(lines)


def hidden_report(results: Results) -> str:
    """The hidden-state numbers of the results: explained variance and separation before/after contact."""
    h = results.meaning.hidden_states
    ev = h.explained_variance
    return "\n".join(
        [
            f"variance explained by PC1, PC2: {100 * ev[0]:.0f} %, {100 * ev[1]:.0f} %",
            f"first contact (cycle) sphere, box, cylinder: {list(h.first_contact)}",
            f"largest smallest-distance between objects before first contact: "
            f"{h.separation_before_contact:.3f}",
            f"largest smallest-distance between objects from first contact on:  "
            f"{h.separation_after_contact:.3f}",
        ]
    )


def static_cues_text(results: Results) -> str:
    """What tells the training objects apart at t = 0, before the arm moves: neck tilt and roundness."""
    cues, fixation = results.static_cues, results.settings.world.fixation
    lines = [f"{'object':<9} {'neck tilt':>9} {'roundness':>9}   (t = 0, {fixation} fixation)"]
    for name in TRAINING_OBJECTS:
        lines.append(f"{name:<9} {cues.neck_tilt[name]:9.3f} {cues.roundness[name]:9.3f}")
    lines.append(f"spread of the tilt (max - min): {cues.tilt_spread:.3f}")
    return "\n".join(lines)


def touch_table(results: Results) -> str:
    """How often the hand touched the object in the open-loop battery (%), per condition and object.

    The mean over the controllers, and the analysis controller's own rate.
    """
    g = results.generalization
    a = results.meaning.analysis_controller
    lines = [
        f"{'condition':<9} {'all':>5} " + " ".join(f"{n:>9}" for n in TRAINING_OBJECTS) + f"   controller {a}"
    ]
    for c, rates in g.touched.items():
        by = g.touched_by_object[c]
        row = f"{c:<9} {100 * np.mean(rates):4.0f}% " + " ".join(
            f"{100 * np.mean(by[n]):8.0f}%" for n in TRAINING_OBJECTS
        )
        row += "   " + " ".join(f"{n} {100 * by[n][a]:.0f}%" for n in TRAINING_OBJECTS)
        lines.append(row)
    return "\n".join(lines)


#: Sub-folder of the results folder holding the run with the object's base fixated (docs/meaning.md).
VARIANT_DIR = "base-fixation"


def load_variant(run: CourseRun, name: str = VARIANT_DIR) -> Results | None:
    """The results of a variant run stored in ``<results folder>/<name>``, or None if absent."""
    path = run.folder / name / "results.json"
    if not path.is_file():
        return None
    return read_results_file(Results, path, "results")


def fixation_comparison_text(run: CourseRun, variant: Results | None) -> str:
    """The default run next to a variant run (e.g. base fixation): training, battery, reach, labels."""
    if variant is None:
        return (
            f"no variant run found in {run.folder / VARIANT_DIR}; make it with\n"
            f"  python -m icubwords_lib reproduce --fixation base --out {run.folder / VARIANT_DIR}"
        )

    def column(r: Results) -> list[str]:
        eps, conv = r.training.epochs, r.training.converged
        g, m = r.generalization, r.meaning
        stats = m.probe_statistics
        return [
            r.settings.world.fixation,
            f"{r.static_cues.tilt_spread:.3f}",
            f"{int(conv.sum())}/{len(eps)}, {eps.min()}-{eps.max()}",
            *(f"{100 * g.mean(c):.1f} %" for c in CONDITIONS),
            f"{100 * np.mean(g.touched['noling']):.0f} %",
            str(m.analysis_controller),
            *("".join(map(str, m.figure7.without_roundness[n].label_track)) for n in TRAINING_OBJECTS),
            *(
                f"{m.probes[n].label} (all: {100 * max(stats[n].rates):.0f} % label "
                f"{int(np.argmax(stats[n].rates)) + 1})"
                for n in ("rolling-cylinder", "sliding-cylinder", "fixed-box")
            ),
        ]

    names = [
        "fixation",
        "tilt spread at t = 0",
        "training: fit, epochs",
        "Ling",
        "NoLing",
        "position",
        "size",
        "NoLing: hand touched",
        "analysis controller",
        *(f"Fig. 7, no roundness, {n}" for n in TRAINING_OBJECTS),
        *(f"Fig. 8, {n} (paper {v})" for n, v in (("rolling", 1), ("sliding", 2), ("fixed box", 3))),
    ]
    a, b = column(run.results), column(variant)
    w = max(len(x) for x in a) + 2
    return "\n".join(f"{n:<30} {x:<{w}} {y}" for n, x, y in zip(names, a, b, strict=True))


def meaning_map_text(result: MeaningMap) -> str:
    """The meaning map as text grids (rows: mass, heaviest first; columns: axis angle).

    The labels, and how far the object moved (cm): a label can only follow the object's
    behaviour where the object was pushed at all.
    """
    head = f"{'mass (kg)':>10} | " + " ".join(f"{a:>4g}" for a in result.angles_deg) + "  <- angle (deg)"
    lines = ["labels:", head]
    for m, row in reversed(list(zip(result.masses_kg, result.labels, strict=True))):
        lines.append(f"{m:>10g} | " + " ".join(f"{v:>4d}" for v in row))
    lines += ["moved (cm):", head]
    for m, row in reversed(list(zip(result.masses_kg, result.moved_m, strict=True))):
        lines.append(f"{m:>10g} | " + " ".join(f"{100 * v:>4.1f}" for v in row))
    return "\n".join(lines)


def map_run(params: dict[str, np.ndarray], angle_deg: float = 0.0, mass: float = 0.2):
    """The lying cylinder at ``angle_deg`` and ``mass`` kg, no word input (cached open-loop run)."""
    from .analysis import map_object

    return open_loop_run(params, map_object(float(angle_deg), float(mass)), word_on=False)


def map_view(params: dict[str, np.ndarray], angle_deg: float = 0.0, mass: float = 0.2) -> plt.Figure:
    """The meaning-map widget's picture: word outputs over time, title with label and distance moved."""
    from .analysis import label_name

    run = map_run(params, angle_deg, mass)
    moved = float(np.linalg.norm(run.trial.object_xyz[-1, :2] - run.trial.object_xyz[0, :2]))
    title = f"lying cylinder, axis {angle_deg:g} deg, {mass:g} kg, moved {moved:.2f} m"
    fig = plot_open_loop(run, title)
    fig.suptitle(label_name(run.label), fontsize=10)
    fig.tight_layout()
    return fig


def make_map_widget(params: dict[str, np.ndarray]):
    """An ipywidgets panel sweeping the lying cylinder's axis angle and mass; shows the label."""
    import ipywidgets as w

    def callback(angle_deg: float, mass: float) -> None:
        _show_and_close(map_view(params, angle_deg, mass))

    return w.interactive(
        callback,
        angle_deg=w.FloatSlider(
            0.0, min=0.0, max=90.0, step=15.0, description="angle (deg)", continuous_update=False
        ),
        mass=w.SelectionSlider(
            options=[0.05, 0.2, 0.8, 3.0, 10.0, 40.0],
            value=0.2,
            description="mass (kg)",
            continuous_update=False,
        ),
    )


def check_probe_label(answer: object, results: Results, probe: str = "fixed-box") -> bool:
    """Exercise 4.1: which label (1, 2 or 3) does the analysis controller give ``probe``?"""
    truth = results.meaning.probes[probe].label
    if isinstance(answer, bool) or not isinstance(answer, int | np.integer) or answer not in (1, 2, 3):
        return _verdict(False, "", "set `answer` to 1, 2 or 3")
    from .analysis import label_name

    return _verdict(
        int(answer) == truth,
        f"the {probe} gets {label_name(truth)} from controller {results.meaning.analysis_controller}",
        f"read results.meaning.probes[{probe!r}] or the title of its panel in Figure 8",
    )


def check_label_track(fn: object, runs: dict) -> bool:
    """Exercise 4.2: ``fn(run)`` must return the label (1-3) at every cycle, as a list of ints."""
    if not callable(fn):
        return _verdict(False, "", "define a function labels_over_time(run) returning a list of ints")
    for name, run in runs.items():
        ok, got = _call(fn, run)
        if not ok:
            return _verdict(False, "", str(got))
        try:
            good = [int(v) for v in got] == run.label_track
        except (TypeError, ValueError):
            good = False
        if not good:
            return _verdict(
                False, "", f"for the {name} it returned {got!r}; use argmax of run.word_outputs + 1"
            )
    first = next(iter(runs))
    return _verdict(True, f"{first}: {''.join(map(str, runs[first].label_track))}", "")


# ---------------------------------------------------------------- 05: open questions
def zero_unit(training_set: np.ndarray, unit: str) -> np.ndarray:
    """A copy of the training set with one input unit (by name, e.g. ``"touch"``) set to 0 everywhere."""
    from .network import UNIT_NAMES

    out = np.array(training_set, dtype=float)
    out[..., UNIT_NAMES.index(unit)] = 0.0
    return out


def relabel(training_set: np.ndarray, words: Sequence[int]) -> np.ndarray:
    """A copy of the training set in which training object i (and its no-roundness copy i + 3) has
    word ``words[i]`` (0, 1 or 2): e.g. ``(0, 0, 2)`` gives the sphere and the box the same word."""
    out = np.array(training_set, dtype=float)
    n_obj = out.shape[0] // 2
    for i in range(out.shape[0]):
        out[i, :, 5:8] = 0.0
        out[i, :, 5 + int(words[i % n_obj])] = 1.0
    return out


def train_variant(
    training_set: np.ndarray,
    replications: int = 2,
    max_epochs: int = 10_000,
    settings=None,
    n_hidden: int | None = None,
):
    """Train a few replications on a (changed) training set with the default recipe and an epoch cap.

    ``n_hidden``: the number of hidden units (None: the recipe's, 10 as in the paper).
    """
    from .training import TrainingSettings, train_replications

    settings = settings or TrainingSettings()
    overrides: dict[str, object] = {"max_epochs": max_epochs}
    if n_hidden is not None:
        overrides["n_hidden"] = n_hidden
    return train_replications(training_set, replications, 0, settings, **overrides)


def unit_errors(result, training_set: np.ndarray) -> str:
    """Largest |y* - y| of each output unit in closed loop, per replication (which units fit?)."""
    from .bptt import forward_closed_loop
    from .network import UNIT_NAMES, unstack_params

    lines = ["rep " + "".join(f"{n[:9]:>10}" for n in UNIT_NAMES)]
    for r in range(result.n_replications):
        fwd = forward_closed_loop(unstack_params(result.params, r), training_set)
        err = np.abs(fwd["target"] - fwd["y"]).max(axis=(0, 1))
        lines.append(f"{r:>3} " + "".join(f"{e:>10.3f}" for e in err))
    return "\n".join(lines)


def try_object(params: dict[str, np.ndarray], spec, word_on: bool = False) -> str:
    """Run a (new) object open loop and say what happened and which label the controller gives."""
    from .analysis import label_name

    run = open_loop_run(params, spec, word_on=word_on)
    s = summarise(run.trial)
    fc = "never" if s["first_contact_s"] is None else f"{s['first_contact_s']:.1f} s"
    return (
        f"{spec.name}: first contact {fc}, touch readings {s['touch_readings']}, moved {s['moved_m']:.3f} m, "
        f"roundness at t = 0 {run.inputs[0, 4]:.2f} -> {label_name(run.label)}"
    )


def check_zero_unit(fn: object, training_set: np.ndarray) -> bool:
    """Exercise 5.1: ``fn(training_set, "touch")``: a copy with the touch unit 0, the rest unchanged."""
    if not callable(fn):
        return _verdict(False, "", "define a function without_unit(training_set, unit) returning a new array")
    original = np.array(training_set, copy=True)
    ok, got = _call(fn, training_set, "touch")
    if not ok:
        return _verdict(False, "", str(got))
    if not np.array_equal(training_set, original):
        training_set[...] = original
        return _verdict(
            False, "", "your function changed the training set itself; work on a copy (np.array(...))"
        )
    try:
        good = np.array_equal(np.asarray(got, dtype=float), zero_unit(training_set, "touch"))
    except (TypeError, ValueError):
        good = False
    return _verdict(
        good,
        "column 3 (touch) is 0 everywhere, the other seven columns are untouched",
        "set column UNIT_NAMES.index(unit) of the last axis to 0, nothing else",
    )


def check_relabel(fn: object, training_set: np.ndarray) -> bool:
    """Exercise 5.2: ``fn(training_set, words)``: object i (and its copy i + 3) gets one-hot word words[i]."""
    if not callable(fn):
        return _verdict(False, "", "define a function with_words(training_set, words) returning a new array")
    original = np.array(training_set, copy=True)
    for words in ((0, 0, 2), (2, 1, 0)):
        ok, got = _call(fn, training_set, words)
        if not ok:
            return _verdict(False, "", str(got))
        if not np.array_equal(training_set, original):
            training_set[...] = original
            return _verdict(False, "", "your function changed the training set itself; work on a copy")
        try:
            good = np.array_equal(np.asarray(got, dtype=float), relabel(training_set, words))
        except (TypeError, ValueError):
            good = False
        if not good:
            return _verdict(
                False,
                "",
                f"with words {words}: sequence i and i + 3 must hold one-hot word words[i] in columns 5-7",
            )
    return _verdict(True, "the sensors are unchanged; only the word columns 5-7 are rewritten", "")
