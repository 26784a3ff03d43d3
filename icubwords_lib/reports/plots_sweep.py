"""The map of readings: one row per reading of the protocol, one column per finding of the paper."""

from __future__ import annotations

import os
from pathlib import Path

from icubwords_lib.reports.figure_backend import use_file_backend

use_file_backend()  # before pyplot: no display, draw to files (a notebook keeps its inline backend)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from icubwords_lib.base.fileio import atomic_path  # noqa: E402
from icubwords_lib.findings.judge import FINDINGS  # noqa: E402
from icubwords_lib.findings.scores import distances, overall_distance  # noqa: E402
from icubwords_lib.findings.sweep import SweepResult, choose_default  # noqa: E402


def sweep_map_figure(result: SweepResult) -> plt.Figure:
    """Readings (rows, closest to the paper first) x findings (columns): each cell shows the score and
    is coloured by its distance from the paper's value (green: as in the paper, red: as far as can be;
    grey and "-": a finding the stored sweep was scored without); the last column is the overall distance."""
    cells = sorted(result.cells, key=lambda c: overall_distance(c.scores))
    keys = [f.name for f in FINDINGS]
    dist = np.array(
        [[distances(c.scores).get(k, np.nan) for k in keys] + [overall_distance(c.scores)] for c in cells]
    )
    vals = [[c.scores.values()[k] for k in keys] + [overall_distance(c.scores)] for c in cells]
    choice = choose_default(result.cells)
    fig, ax = plt.subplots(figsize=(11.5, 0.34 * len(cells) + 1.8))
    cmap = plt.get_cmap("RdYlGn_r").with_extremes(bad="lightgrey")
    ax.imshow(dist, cmap=cmap, vmin=0, vmax=1, aspect="auto")
    for i, row in enumerate(vals):
        for j, v in enumerate(row):
            ax.text(j, i, "-" if v is None else f"{v:.2f}", ha="center", va="center", fontsize=7)
    labels = []
    for c in cells:
        mark = " *" if c.reading.beyond_paper else ""
        if c.reading.cell_id == choice.get("default"):
            mark += "  <- default"
        labels.append(c.reading.cell_id + mark)
    ax.set_yticks(range(len(cells)), labels, fontsize=7)
    ax.set_xticks(
        range(len(keys) + 1), [*(f.title for f in FINDINGS), "distance"], rotation=30, ha="right", fontsize=8
    )
    ax.set_title(
        "Readings of the protocol x the paper's findings "
        "(colour: distance from the paper; * goes past the paper)",
        fontsize=9,
    )
    fig.tight_layout()
    return fig


def draw_sweep_map(result: SweepResult, path: str | os.PathLike[str]) -> Path:
    """Save :func:`sweep_map_figure` as PNG, atomically; return the path."""
    fig = sweep_map_figure(result)
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return path
