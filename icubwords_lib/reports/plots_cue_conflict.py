"""The cue-conflict figure: the label each controller gives each object as one input unit is swapped."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.colors import ListedColormap
from matplotlib.patches import Patch

from icubwords_lib.experiments.cue_conflict import CueConflictResult
from icubwords_lib.reports.plots_experiments import WORD_COLOURS
from icubwords_lib.reports.plots_world import plt, save_figure
from icubwords_lib.sim.objects import PAPER_ROUNDNESS


def label_grid(result: CueConflictResult, donor: str, trial: int = 0) -> tuple[np.ndarray, list[str]]:
    """Labels (1-3) of one donor's panel: an int array of shape (objects x (1 + units), controllers),
    row ``o * (1 + U)`` the clean run of object ``o``, the next U rows its swapped units; and the
    row names (``"fixed-box"``, ``"  roundness"``, ...)."""
    s = result.settings
    rows, names = [], []
    controllers = range(result.n_controllers)
    for name in s.objects:
        rows.append([result.clean_label(name, c, trial) for c in controllers])
        names.append(name)
        for unit in s.units:
            rows.append([result.label(name, unit, donor, c, trial) for c in controllers])
            names.append(f"  {unit}")
    return np.array(rows, dtype=int), names


def cue_conflict_figure(
    result: CueConflictResult, path: str | Path | None = None, trial: int = 0
) -> plt.Figure:
    """A grid per donor: rows object x swapped unit (each object's first row: nothing swapped),
    columns controllers, colour the label at the last cycle (1 red, 2 blue, 3 green); a swapped
    cell whose label differs from the clean run's is marked with a black frame."""
    s = result.settings
    n_rows = len(s.objects) * (1 + len(s.units))
    width = 1.6 + 0.32 * result.n_controllers * len(s.donors)
    fig, axes = plt.subplots(
        1, len(s.donors), figsize=(max(5.0, width + 1.8), 1.2 + 0.22 * n_rows), squeeze=False, sharey=True
    )
    cmap = ListedColormap(WORD_COLOURS)
    for ax, donor in zip(axes[0], s.donors, strict=True):
        grid, names = label_grid(result, donor, trial)
        ax.imshow(grid, cmap=cmap, vmin=1, vmax=3, aspect="auto", interpolation="nearest")
        block = 1 + len(s.units)
        for (i, j), v in np.ndenumerate(grid):
            clean = grid[i - i % block, j]
            swapped = i % block != 0
            ax.text(j, i, str(v), ha="center", va="center", color="w", fontsize=7)
            if swapped and v != clean:
                ax.add_patch(plt.Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, ec="k", lw=1.4))
        for k in range(1, len(s.objects)):
            ax.axhline(k * block - 0.5, color="w", lw=3)
        ax.set_xticks(range(result.n_controllers), [str(c) for c in range(result.n_controllers)], fontsize=7)
        ax.set_yticks(range(len(names)), names, fontsize=7)
        ax.set_xlabel("controller")
        title = {"twin": "behaviour twin's trace", "zero": "0"}.get(donor, f"the {donor}'s trace")
        ax.set_title(f"swapped unit reads: {title}", fontsize=9)
    handles = [Patch(color=c, label=f"label {k + 1}") for k, c in enumerate(WORD_COLOURS)]
    handles.append(Patch(fill=False, ec="k", label="label changed by the swap"))
    fig.legend(handles=handles, loc="upper right", fontsize=7, ncol=4, frameon=False)
    fig.suptitle("Cue conflict: the label at the last cycle (no word input)", fontsize=10, x=0.02, ha="left")
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    return save_figure(fig, path)


def figure7_with_roundness(
    result: CueConflictResult, path: str | Path | None = None, name: str = "sphere", cycle_s: float = 0.5
) -> plt.Figure:
    """Figure 7 with roundness in the input, per controller: the label ``name`` gets at every cycle
    of its clean run (no word; top: rows controllers, colour the label, a dot where the hand touches)
    and the network's roundness prediction (bottom: one line per controller, the median in black;
    the paper's Figure 7 shows it dip towards 0.71, the box's roundness, after contact).
    ``cycle_s``: seconds per cycle."""
    runs = [result.clean_run(name, c) for c in range(result.n_controllers)]
    labels = np.array([r.cycle_labels for r in runs], dtype=int)
    touch = np.array([r.touch for r in runs], dtype=int)
    pred = np.array([r.roundness_prediction for r in runs], dtype=float)
    t = np.arange(labels.shape[1]) * cycle_s
    fig, (top, bottom) = plt.subplots(
        2,
        1,
        figsize=(7.0, 2.2 + 0.16 * len(runs) + 2.2),
        sharex=True,
        height_ratios=(0.16 * len(runs) + 0.6, 2.2),
    )
    extent = (t[0] - cycle_s / 2, t[-1] + cycle_s / 2, len(runs) - 0.5, -0.5)
    top.imshow(labels, cmap=ListedColormap(WORD_COLOURS), vmin=1, vmax=3, aspect="auto", extent=extent)
    rows, cols = np.nonzero(touch)
    top.plot(t[cols], rows, "k.", ms=3)
    top.set_ylabel("controller")
    top.set_title(f"{name}, no word, roundness in the input: the label at every cycle", fontsize=9)
    handles = [Patch(color=c, label=f"label {k + 1}") for k, c in enumerate(WORD_COLOURS)]
    handles.append(plt.Line2D([], [], color="k", marker=".", ls="", label="hand touches"))
    fig.legend(handles=handles, loc="upper right", fontsize=7, ncol=4, frameon=False)
    for row in pred:
        bottom.plot(t, row, color="0.6", lw=0.7)
    bottom.plot(t, np.median(pred, axis=0), color="k", lw=1.8, label="median over controllers")
    box = PAPER_ROUNDNESS["box"]
    bottom.axhline(
        box, color="tab:blue", ls="--", lw=1, label=f"{box:.2f} (the paper's dip: the box's roundness)"
    )
    bottom.set_ylim(0, 1)
    bottom.set_xlabel("time (s)")
    bottom.set_ylabel("roundness prediction")
    bottom.legend(fontsize=7, loc="lower left", frameon=False)
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    return save_figure(fig, path)
