"""The paper's Figure 5: training error over epochs, and epochs to threshold per replication."""

from __future__ import annotations

import os
from pathlib import Path

from .figure_backend import use_file_backend

use_file_backend()  # before pyplot: no display, draw to files (a notebook keeps its inline backend)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .fileio import atomic_path  # noqa: E402
from .training import PAPER_EPOCHS_FASTEST, PAPER_EPOCHS_MOST, PAPER_EPOCHS_SLOWEST, TrainingResult  # noqa: E402


def plot_figure5(result: TrainingResult, path: str | os.PathLike[str], title: str | None = None) -> Path:
    """Draw Figure 5 for ``result`` and save it (PNG) atomically to ``path``; return the path.

    Left: E averaged over the replications against epochs (log scale; a stopped
    replication counts with its final E), with the threshold, and the plain mean squared
    error beside it. Right: epochs to threshold per replication (hatched: not converged
    within max_epochs), with the paper's 22,695 (fastest), 42,254 (slowest) and ~28,000.
    """
    path = Path(path)
    fig, (ax_l, ax_r) = plt.subplots(1, 2, figsize=(11, 4.2))
    n_out = result.sse / np.where(result.mse > 0, result.mse, np.nan)
    n_out = float(np.nanmedian(n_out)) if np.any(np.isfinite(n_out)) else 1.0
    ax_l.semilogy(
        result.curve_epochs, result.curve_E.mean(axis=1), color="k", label="E (Eq. 3), mean of replications"
    )
    ax_l.semilogy(
        result.curve_epochs,
        (result.curve_sse / n_out).mean(axis=1),
        color="tab:blue",
        ls="--",
        label="plain mean squared error",
    )
    ax_l.axhline(
        result.settings.threshold, color="tab:red", lw=1, label=f"E threshold {result.settings.threshold:g}"
    )
    if result.settings.stop == "fit":
        ax_l.semilogy(
            result.curve_epochs,
            result.curve_max_abs.mean(axis=1),
            color="tab:green",
            ls=":",
            label=f"max |err| (stop when < {result.settings.fit_tolerance:g})",
        )
    ax_l.set_xlabel("epoch")
    ax_l.set_ylabel("error")
    ax_l.set_title("average error over epochs")
    ax_l.legend(fontsize=8)

    reps = np.asarray(result.replication_ids)  # 0-9, as in the tables and results.json
    colors = np.where(result.converged, "tab:gray", "white")
    ax_r.bar(reps, result.epochs, color=colors, edgecolor="k", hatch=None)
    for r, conv, ep in zip(reps, result.converged, result.epochs, strict=True):
        if not conv:
            ax_r.text(r, ep, "not\nconv.", ha="center", va="bottom", fontsize=7)
    for value, label, ls in (
        (PAPER_EPOCHS_FASTEST, "paper fastest 22,695", ":"),
        (PAPER_EPOCHS_MOST, "paper: most by ~28,000", "--"),
        (PAPER_EPOCHS_SLOWEST, "paper slowest 42,254", "-."),
    ):
        ax_r.axhline(value, color="tab:red", ls=ls, lw=1, label=label)
    ax_r.set_xticks(reps)
    ax_r.set_xlabel("replication (index, as in the tables)")
    stop = (
        "E < threshold" if result.settings.stop == "E" else f"max |err| < {result.settings.fit_tolerance:g}"
    )
    ax_r.set_ylabel(f"epochs to {stop}")
    ax_r.set_title("epochs to threshold per replication")
    ax_r.legend(fontsize=8, loc="upper right")
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return path
