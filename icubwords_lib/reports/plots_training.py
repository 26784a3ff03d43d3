"""The paper's Figure 5: training error over epochs, and epochs to the stop rule per replication.

The reproduction does not stop where the paper does (``docs/training_decisions.md``): by default a
replication stops when every output is within ``fit_tolerance`` (0.1) of its target, not at the
paper's E < 0.001, which a network that fits does not reach. The figure is drawn against the stop
rule the run used (:func:`stop_rule_text`), and says which lines are the paper's and what they count.
"""

from __future__ import annotations

import os
from pathlib import Path

from icubwords_lib.reports.figure_backend import use_file_backend

use_file_backend()  # before pyplot: no display, draw to files (a notebook keeps its inline backend)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402

from icubwords_lib.base.fileio import atomic_path  # noqa: E402
from icubwords_lib.learning.recipe import TrainingSettings  # noqa: E402
from icubwords_lib.learning.training import (  # noqa: E402
    PAPER_EPOCHS_FASTEST,
    PAPER_EPOCHS_MOST,
    PAPER_EPOCHS_SLOWEST,
    TrainingResult,
)

#: The paper's stop rule, which its epochs of Figure 5 count up to.
PAPER_STOP = "E < 0.001"


def stop_rule_text(settings: TrainingSettings, long: bool = False) -> str:
    """The stop rule of a recipe in a few words: ``"max |err| < 0.1"`` or ``"E < 0.001"``; with
    ``long``, in a sentence (which outputs it checks)."""
    if settings.stop == "E":
        short = f"E < {settings.threshold:g}"
        return f"{short}: E (Eq. 3) below {settings.threshold:g}, the paper's rule" if long else short
    short = f"max |err| < {settings.fit_tolerance:g}" + (
        " (checked outputs)" if settings.wordless_copies else ""
    )
    if not long:
        return short
    which = (
        "every checked output (the word-less copies' outputs where nothing seen yet tells the objects "
        "apart are not checked)"
        if settings.wordless_copies
        else "every output, at every step of every sequence,"
    )
    return f"{short}: {which} within {settings.fit_tolerance:g} of its target"


def figure5(result: TrainingResult, title: str | None = None) -> plt.Figure:
    """Figure 5 of ``result``, drawn against the stop rule its recipe used.

    Left: the stop rule's measure and E against epochs (log scale): with the "fit" rule, the largest
    |y* - y| of each replication (thin) and their median (a stopped replication counts with its
    final value), with the rule's tolerance; E (Eq. 3) averaged over the replications, with the
    paper's E < 0.001 marked as the paper's (not the rule used, unless the recipe stops on E); and
    the plain mean squared error. Right: epochs until the stop rule per replication (white: not met
    within the cap), with the paper's 22,695 (fastest), ~28,000 (most) and 42,254 (slowest) epochs,
    which count to E < 0.001.
    """
    settings = result.settings
    ours = stop_rule_text(settings)
    on_e = settings.stop == "E"
    fig, (ax_l, ax_r) = plt.subplots(1, 2, figsize=(11, 5.6))
    n_out = result.sse / np.where(result.mse > 0, result.mse, np.nan)
    n_out = float(np.nanmedian(n_out)) if np.any(np.isfinite(n_out)) else 1.0
    epochs = result.curve_epochs
    if not on_e:
        ax_l.semilogy(epochs, result.curve_max_abs, color="tab:green", lw=0.4, alpha=0.25)
        ax_l.semilogy(
            epochs,
            np.median(result.curve_max_abs, axis=1),
            color="tab:green",
            label="max |err|, the stop rule's measure (median; thin: each replication)",
        )
        ax_l.axhline(
            settings.fit_tolerance, color="tab:green", ls="--", lw=1, label=f"stop rule used: {ours}"
        )
    ax_l.semilogy(epochs, result.curve_E.mean(axis=1), color="k", label="E (Eq. 3), mean of replications")
    ax_l.semilogy(
        epochs,
        (result.curve_sse / n_out).mean(axis=1),
        color="tab:blue",
        ls="--",
        label="plain mean squared error",
    )
    ax_l.axhline(
        settings.threshold,
        color="tab:red",
        lw=1,
        ls="-" if on_e else ":",
        label=f"stop rule used: {ours} (the paper's)"
        if on_e
        else f"the paper's stop rule {PAPER_STOP} (not used)",
    )
    ax_l.set_xlabel("epoch")
    ax_l.set_ylabel("error (log scale)")
    ax_l.set_title("error over epochs")
    ax_l.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), frameon=False)  # off the curves

    reps = np.asarray(result.replication_ids)  # as in the tables and results.json
    colors = np.where(result.converged, "tab:gray", "white")
    ax_r.bar(reps, result.epochs, color=colors, edgecolor="k")
    if not np.all(result.converged):  # one legend entry, not a label per bar (30 bars do not fit them)
        cap = int(np.max(result.epochs[~result.converged]))  # the cap the run trained to
        ax_r.add_patch(
            Rectangle((0, 0), 0, 0, facecolor="white", edgecolor="k", label=f"not met within {cap:,} epochs")
        )
    for value, label, ls in (
        (PAPER_EPOCHS_FASTEST, "fastest 22,695", ":"),
        (PAPER_EPOCHS_MOST, "most by ~28,000", "--"),
        (PAPER_EPOCHS_SLOWEST, "slowest 42,254", "-."),
    ):
        ax_r.axhline(value, color="tab:red", ls=ls, lw=1, label=f"paper, epochs to {PAPER_STOP}: {label}")
    ax_r.set_ylim(0, 1.15 * max(float(np.max(result.epochs)), PAPER_EPOCHS_SLOWEST))
    ax_r.set_xticks(reps)
    ax_r.tick_params(axis="x", labelsize=7 if len(reps) > 12 else 9)
    ax_r.set_xlabel("replication (index, as in the tables)")
    ax_r.set_ylabel(f"epochs until {ours}")
    ax_r.set_title(
        f"epochs to {PAPER_STOP} per replication"
        if on_e
        else f"bars: epochs to our stop rule; lines: the paper's, to {PAPER_STOP}",
        fontsize=10,
    )
    ax_r.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), frameon=False)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


def plot_figure5(result: TrainingResult, path: str | os.PathLike[str], title: str | None = None) -> Path:
    """Draw :func:`figure5` for ``result`` and save it (PNG) atomically to ``path``; return the path."""
    path = Path(path)
    fig = figure5(result, title)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return path
