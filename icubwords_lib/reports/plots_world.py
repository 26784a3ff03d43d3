"""Pictures of the world and the recordings: the paper's Figures 3 and 4.

Every function returns a matplotlib Figure and, given ``path``, also writes it
atomically (temporary name, then rename). Uses the Agg backend unless a
notebook has chosen another.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from icubwords_lib.reports.figure_backend import use_file_backend

use_file_backend()  # before pyplot: no display, draw to files (a notebook keeps its inline backend)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from icubwords_lib.base.fileio import atomic_path  # noqa: E402
from icubwords_lib.sim.objects import PAPER_ROUNDNESS  # noqa: E402
from icubwords_lib.sim.recording import Trial  # noqa: E402
from icubwords_lib.sim.world import SENSOR_NAMES  # noqa: E402

SENSOR_COLOURS = ("tab:blue", "tab:orange", "tab:green", "black", "tab:red")


def save_figure(fig: plt.Figure, path: str | Path | None, dpi: int = 120) -> plt.Figure:
    """Write ``fig`` to ``path`` atomically (if a path is given) and return it."""
    if path is not None:
        path = Path(path)
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=dpi, bbox_inches="tight", format=path.suffix.lstrip(".") or "png")
    return fig


def plot_sensors(trial: Trial, ax: plt.Axes | None = None, title: str | None = None) -> plt.Axes:
    """The five sensory units of one trial over time, a dashed line at first contact."""
    if ax is None:
        _, ax = plt.subplots(figsize=(5, 3))
    for i, name in enumerate(SENSOR_NAMES):
        ax.plot(trial.t, trial.sensors[:, i], color=SENSOR_COLOURS[i], label=name, lw=1.6)
    k = trial.first_contact
    if k is not None:
        ax.axvline(trial.t[k], color="grey", ls="--", lw=1, label="first contact")
    ax.set_ylim(-0.05, 1.05)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("activation")
    ax.set_title(title or trial.object_name)
    return ax


def figure4(trials: Sequence[Trial], path: str | Path | None = None) -> plt.Figure:
    """Figure 4: sensory units over the 30 cycles for each object (one panel per trial)."""
    fig, axes = plt.subplots(1, len(trials), figsize=(4.2 * len(trials), 3.4), sharey=True, squeeze=False)
    for ax, trial in zip(axes[0], trials, strict=True):
        paper = PAPER_ROUNDNESS.get(trial.object_name)
        title = trial.object_name + (
            f"  (roundness {trial.sensors[0, 4]:.2f}; paper {paper:.2f})" if paper else ""
        )
        plot_sensors(trial, ax, title)
    fig.suptitle("Sensory units during the scripted reach (dashed: first contact)")
    legend_below(fig, axes[0])
    return save_figure(fig, path)


def legend_below(fig: plt.Figure, axes: Sequence[plt.Axes], fontsize: int = 8) -> None:
    """One legend for the sensor traces of ``axes``, in a row under the panels, off every trace; the
    figure's layout is made to leave room for it."""
    entries: dict[str, object] = {}
    for ax in axes:
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            entries.setdefault(label, handle)
    fig.tight_layout(rect=(0, 0.1, 1, 1))
    fig.legend(
        list(entries.values()),
        list(entries),
        loc="lower center",
        ncol=len(entries),
        fontsize=fontsize,
        frameon=False,
        bbox_to_anchor=(0.5, 0.0),
    )


#: The cycles Figure 3 shows by default (a trial for it needs pictures only there: ``frame_cycles``).
FIGURE3_CYCLES = (0, 4, 6, 8, 12, 20)


def figure3(trials: Sequence[Trial], cycles: Sequence[int] = FIGURE3_CYCLES, path=None) -> plt.Figure:
    """Figure 3: a strip of viewer frames (and the eye's image) at selected cycles, one row per trial.

    The trials must have been run with ``frames=True`` (with pictures at least at ``cycles``).
    """
    cycles = [k for k in cycles if all(k < len(t.frames) for t in trials)]
    fig, axes = plt.subplots(
        2 * len(trials), len(cycles), figsize=(2.3 * len(cycles), 3.6 * len(trials)), squeeze=False
    )
    for row, trial in enumerate(trials):
        for col, k in enumerate(cycles):
            viewer, eye = trial.frames[k]
            a = axes[2 * row, col]
            a.imshow(viewer)
            a.set_title(f"{trial.object_name}, t = {trial.t[k]:.1f} s", fontsize=8)
            b = axes[2 * row + 1, col]
            b.imshow(eye)
            b.set_title(f"left eye, touch {int(trial.sensors[k, 3])}", fontsize=8)
            for x in (a, b):
                x.set_xticks([])
                x.set_yticks([])
    fig.tight_layout()
    return save_figure(fig, path)


def trial_frame(trial: Trial, k: int) -> plt.Figure:
    """One cycle of a trial as a picture: viewer, eye and the sensor traces up to cycle k.

    Used by the notebooks' Play/slider widget (frames must have been recorded).
    """
    fig, (a, b, c) = plt.subplots(1, 3, figsize=(12, 3.2), gridspec_kw={"width_ratios": [1.3, 1, 1.6]})
    viewer, eye = trial.frames[k]
    a.imshow(viewer)
    a.set_title(f"{trial.object_name}  t = {trial.t[k]:.1f} s")
    b.imshow(eye)
    b.set_title(f"left eye  roundness {trial.sensors[k, 4]:.2f}")
    for x in (a, b):
        x.set_xticks([])
        x.set_yticks([])
    plot_sensors(trial, c)
    c.axvline(trial.t[k], color="k", lw=0.8)
    legend_below(fig, [c], fontsize=7)
    return fig


def roundness_table(trials: Sequence[Trial]) -> list[tuple[str, float, float | None]]:
    """(object, measured roundness at t = 0, paper's value) for each trial."""
    return [
        (t.object_name, float(np.round(t.sensors[0, 4], 3)), PAPER_ROUNDNESS.get(t.object_name))
        for t in trials
    ]
