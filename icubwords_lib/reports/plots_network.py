"""The paper's Figure 2 as a diagram: the network in closed-loop training (A) and in open-loop testing (B).

Drawn from the library's own constants (unit names and counts, the mixing factor), so the picture
says what the code does. Every function returns a matplotlib Figure; ``path`` also writes it
atomically.
"""

from __future__ import annotations

from pathlib import Path

from icubwords_lib.reports.figure_backend import use_file_backend

use_file_backend()  # before pyplot: no display, draw to files (a notebook keeps its inline backend)
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import FancyArrowPatch, FancyBboxPatch  # noqa: E402

from icubwords_lib.learning.bptt import MIX_RECORDED  # noqa: E402
from icubwords_lib.learning.network import N_HIDDEN, SENSORY_UNITS, UNIT_NAMES, WORD_UNITS  # noqa: E402
from icubwords_lib.reports.plots_world import save_figure  # noqa: E402

_SENSORS = ", ".join(UNIT_NAMES[SENSORY_UNITS]).replace("_", " ")
_WORDS = ", ".join(UNIT_NAMES[WORD_UNITS])


def _box(ax: plt.Axes, x: float, y: float, w: float, h: float, text: str, colour: str) -> None:
    """A rounded box centred at (x, y) of size (w, h) in axes units, with centred text."""
    ax.add_patch(
        FancyBboxPatch((x - w / 2, y - h / 2), w, h, boxstyle="round,pad=0.01", fc=colour, ec="k", lw=1.0)
    )
    ax.text(x, y, text, ha="center", va="center", fontsize=7)


def _arrow(ax: plt.Axes, a: tuple[float, float], b: tuple[float, float], text: str = "", **kw) -> None:
    """An arrow from a to b (axes units), labelled at its middle."""
    ax.add_patch(FancyArrowPatch(a, b, arrowstyle="-|>", mutation_scale=12, lw=1.2, **kw))
    if text:
        ax.text((a[0] + b[0]) / 2 + 0.01, (a[1] + b[1]) / 2, text, fontsize=7, ha="left", va="center")


def _network(ax: plt.Axes) -> None:
    """The three layers shared by both panels: inputs (bottom), hidden (middle), outputs (top)."""
    inputs = f"input x(t)\n5 sensors: {_SENSORS}\n3 word units: {_WORDS}"
    _box(ax, 0.5, 0.15, 0.8, 0.13, inputs, "#dbe9f6")
    _box(ax, 0.5, 0.45, 0.3, 0.1, f"{N_HIDDEN} hidden units h(t)\n(Eqs. 1-2)", "#fde2c8")
    _box(ax, 0.5, 0.75, 0.56, 0.1, "output y(t)\npredicted 5 sensors s+, 3 word outputs m+", "#d9f0d3")
    _arrow(ax, (0.5, 0.22), (0.5, 0.4), "w_hx")
    _arrow(ax, (0.5, 0.5), (0.5, 0.7), "w_yh")
    ax.add_patch(
        FancyArrowPatch(
            (0.65, 0.47), (0.65, 0.43), connectionstyle="arc3,rad=-2.5", arrowstyle="-|>", mutation_scale=10
        )
    )
    ax.text(0.72, 0.45, "w_hh: h(t-1)", fontsize=7, va="center")


def figure2(path: str | Path | None = None) -> plt.Figure:
    """Figure 2 as a diagram: (A) closed-loop training, (B) open-loop testing on the robot."""
    fig, (ax_a, ax_b) = plt.subplots(1, 2, figsize=(11, 4.6))
    for ax in (ax_a, ax_b):
        ax.set_xlim(0, 1)
        ax.set_ylim(0, 1)
        ax.axis("off")
        _network(ax)

    mix = MIX_RECORDED
    _box(ax_a, 0.12, 0.93, 0.22, 0.09, "recorded s*(t+1)\n(training set)", "#eeeeee")
    _box(ax_a, 0.55, 0.93, 0.44, 0.08, f"x(t+1) = {mix:g} s*(t+1) + {1 - mix:g} y(t)", "#fff7bc")
    _arrow(ax_a, (0.5, 0.8), (0.5, 0.89))
    _arrow(ax_a, (0.23, 0.93), (0.33, 0.93))
    _arrow(
        ax_a,
        (0.77, 0.93),
        (0.9, 0.17),
        "",
        connectionstyle="arc3,rad=-0.45",
        color="tab:purple",
    )
    ax_a.text(0.96, 0.55, "next\ninput", fontsize=7, color="tab:purple", ha="center")
    ax_a.text(
        0.5,
        0.02,
        "error: y(t) against s*(t+1), back-propagated through time; the word's m* only at t = 0",
        ha="center",
        fontsize=8,
    )
    ax_a.set_title("A. Closed loop (training)", fontsize=10, loc="left")

    _box(ax_b, 0.13, 0.93, 0.24, 0.09, "the robot in pybullet\n(arm, neck, hand, eye)", "#eeeeee")
    _arrow(ax_b, (0.5, 0.8), (0.25, 0.9), "shoulder output\n= arm's next target", color="tab:red")
    _arrow(
        ax_b,
        (0.06, 0.88),
        (0.1, 0.15),
        "",
        connectionstyle="arc3,rad=0.2",
        color="tab:blue",
    )
    ax_b.text(0.0, 0.5, "5 real sensor\nreadings s(t+1)", fontsize=7, color="tab:blue")
    _arrow(ax_b, (0.75, 0.8), (0.85, 0.22), "", connectionstyle="arc3,rad=-0.5", color="tab:green")
    ax_b.text(
        0.9, 0.52, "word outputs\nm+ fed back\nas word input", fontsize=7, color="tab:green", ha="center"
    )
    ax_b.text(
        0.5,
        0.02,
        f"Ling: the word's unit {mix:g} at t = 0, then fed back; NoLing: 0 at t = 0, then fed back",
        ha="center",
        fontsize=8,
    )
    ax_b.set_title("B. Open loop (testing): the network drives the arm", fontsize=10, loc="left")
    fig.tight_layout()
    return save_figure(fig, path)
