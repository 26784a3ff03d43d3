"""Figures of the open-loop tests and of the meaning analysis (the paper's 6, 7, 8, and beyond)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from matplotlib.colors import ListedColormap

from icubwords_lib.base.intervals import over_controllers
from icubwords_lib.base.tables import text_table
from icubwords_lib.experiments.results import Generalization, MeaningMap, ProbeCounts
from icubwords_lib.learning.network import N_WORDS, ROUNDNESS_UNIT
from icubwords_lib.reports.plots_world import plt, save_figure
from icubwords_lib.sim.objects import PAPER_PROBE_LABELS

WORD_COLOURS = ("tab:red", "tab:blue", "tab:green")
WORD_LABELS = ("linguistic_output_1", "linguistic_output_2", "linguistic_output_3")
CONDITION_TITLES = {
    "ling": "Ling",
    "noling": "NoLing",
    "position": "NoLing\npos. +-10 cm",
    "size": "NoLing\nsize +-20 %",
}


def figure6(
    rates: Mapping[str, Sequence[float]],
    path: str | Path | None = None,
    note: str = "",
    touched: Mapping[str, Sequence[float]] | None = None,
) -> plt.Figure:
    """Figure 6: success rate (%) per condition, mean and standard deviation over the controllers.

    ``rates[condition]`` lists the success rate (0 to 1) of each controller. With
    ``touched`` (the same shape: the fraction of trials in which the hand touched the
    object), a white bar beside each condition shows how often the arm reached the object.
    """
    conds = list(rates)
    fig, ax = plt.subplots(figsize=(6.4 if touched else 6, 3.8))
    x = np.arange(len(conds), dtype=float)
    width = 0.4 if touched else 0.8
    series = [(rates, -width / 2 if touched else 0.0, {"color": "0.7"}, "word outputs right (success)")]
    if touched:
        series.append((touched, width / 2, {"color": "white", "hatch": "//"}, "hand touched the object"))
    for values, shift, style, label in series:
        vals = [100 * np.asarray(values[c], dtype=float) for c in conds]
        ax.bar(
            x + shift,
            [v.mean() for v in vals],
            width,
            yerr=[v.std() for v in vals],
            capsize=4,
            edgecolor="k",
            label=label,
            **style,
        )
        if values is rates:  # one dot per controller on the success bars
            for i, v in enumerate(vals):
                offsets = np.linspace(-0.3, 0.3, len(v)) * width
                ax.scatter(np.full(len(v), x[i] + shift) + offsets, v, s=9, color="k", zorder=3)
    if touched:
        ax.legend(fontsize=7, loc="lower left")
    ax.set_xticks(x, [CONDITION_TITLES.get(c, c) for c in conds])
    ax.set_ylim(0, 105)
    ax.set_ylabel("trials (%)" if touched else "successful trials (%)")
    ax.set_title("Generalisation: mean +- s.d. over controllers (dots: each controller)" + note, fontsize=9)
    fig.tight_layout()
    return save_figure(fig, path)


def figure6_of(gen: Generalization, path: str | Path | None = None, quick: bool = False) -> plt.Figure:
    """Figure 6 of a battery's results: success and touch bars, with the trial count in the title."""
    return figure6(
        gen.rates,
        path,
        note=f"\n{gen.test_settings.trials} trials per condition and controller"
        + (" (QUICK RUN)" if quick else ""),
        touched=gen.touched or None,
    )


def battery_table(gen: Generalization, epochs: Sequence[int] | None = None) -> str:
    """Success (%) per replication and condition as text, mean and sd, with epochs to threshold when known."""
    conds = list(gen.rates)
    columns = (
        [("rep", "<4")] + [(c, ">10") for c in conds] + ([("epochs", ">9d")] if epochs is not None else [])
    )
    rows: list[list[object]] = []
    for r in range(len(gen.rates[conds[0]])):
        rows.append([f"{r:3d} ", *(f"{100 * gen.rates[c][r]:.0f}%" for c in conds)])
        if epochs is not None:
            rows[-1].append(int(epochs[r]))
    for name, stat in (("mean", np.mean), (" sd ", np.std)):
        rows.append(
            [name, *(f"{100 * stat(gen.rates[c]):.1f}%" for c in conds)]
            + ([""] if epochs is not None else [])
        )
    return text_table(columns, rows)


def plot_word_outputs(run, ax: plt.Axes, title: str) -> plt.Axes:
    """Word outputs and roundness prediction of one open-loop run over time, dashed line at first contact."""
    t = run.trial.t
    for i in range(N_WORDS):
        ax.plot(t, run.word_outputs[:, i], color=WORD_COLOURS[i], lw=1.8, label=WORD_LABELS[i])
    ax.plot(t, run.outputs[:, ROUNDNESS_UNIT], color="k", ls=":", lw=1.6, label="roundness prediction")
    k = run.trial.first_contact
    if k is not None:
        ax.axvline(t[k], color="grey", ls="--", lw=1)
    ax.set_ylim(-0.05, 1.05)
    ax.set_title(f"{title}: label {run.label}", fontsize=9)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("output (activation)")
    return ax


def figure7(with_roundness: Mapping, without_roundness: Mapping, path=None, controller: int | None = None):
    """Figure 7: word outputs over 15 s for each object, with (left) and without (right) roundness."""
    names = list(with_roundness)
    fig, axes = plt.subplots(len(names), 2, figsize=(10, 2.6 * len(names)), sharex=True, squeeze=False)
    for row, name in enumerate(names):
        plot_word_outputs(with_roundness[name], axes[row, 0], f"{name}, roundness in input")
        plot_word_outputs(without_roundness[name], axes[row, 1], f"{name}, no roundness")
    axes[0, 0].legend(fontsize=7, loc="center right")
    who = f" (controller {controller})" if controller is not None else ""
    fig.suptitle(
        f"No word input: word outputs and roundness prediction{who}; dashed: first contact", fontsize=10
    )
    fig.tight_layout()
    return save_figure(fig, path)


def figure8(runs: Mapping, path=None, controller: int | None = None) -> plt.Figure:
    """Figure 8: the three probes (no word input), word outputs over time and the final label."""
    names = list(runs)
    fig, axes = plt.subplots(1, len(names), figsize=(4.2 * len(names), 3.2), sharey=True, squeeze=False)
    for ax, name in zip(axes[0], names, strict=True):
        plot_word_outputs(runs[name], ax, name)
    axes[0, 0].legend(fontsize=7, loc="center right")
    who = f" (controller {controller})" if controller is not None else ""
    fig.suptitle(f"Probes, no word input{who}; dashed: first contact", fontsize=10)
    fig.tight_layout()
    return save_figure(fig, path)


def meaning_map_figure(result: MeaningMap, path=None) -> plt.Figure:
    """The label a controller gives as the cylinder's axis angle and mass are swept."""
    labels = np.asarray(result.labels)
    fig, ax = plt.subplots(figsize=(6, 3.8))
    ax.imshow(labels, cmap=ListedColormap(WORD_COLOURS), vmin=1, vmax=N_WORDS, origin="lower", aspect="auto")
    for (i, j), v in np.ndenumerate(labels):
        ax.text(j, i, str(v), ha="center", va="center", color="w", fontsize=9)
    ax.set_xticks(range(len(result.angles_deg)), [f"{a:g}" for a in result.angles_deg])
    ax.set_yticks(range(len(result.masses_kg)), [f"{m:g}" for m in result.masses_kg])
    ax.set_xlabel("axis angle of the lying cylinder (deg): 0 along the arm (rolls), 90 along the path")
    ax.set_ylabel("mass (kg)")
    ax.set_title("Meaning map: label 1 red, 2 blue, 3 green", fontsize=10)
    fig.tight_layout()
    return save_figure(fig, path)


def hidden_figure(result: Mapping, path=None) -> plt.Figure:
    """Hidden-unit trajectories on the first two principal components, and the category separation."""
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.8))
    for name, traj, colour, k in zip(
        result["objects"], result["projected"], WORD_COLOURS, result["first_contact"], strict=True
    ):
        a.plot(traj[:, 0], traj[:, 1], "-o", ms=2.5, color=colour, label=name)
        a.plot(*traj[0], "s", color=colour, ms=7)
        if k is not None:
            a.plot(*traj[k], "*", color="k", ms=10)
    ev = result["explained_variance"]
    a.set_xlabel(f"PC1 ({100 * ev[0]:.0f} % var.)")
    a.set_ylabel(f"PC2 ({100 * ev[1]:.0f} % var.)")
    a.set_title("hidden states (square: t = 0, star: first contact)", fontsize=9)
    a.legend(fontsize=8)
    b.plot(result["t"], result["separation"], color="k")
    for k in result["first_contact"]:
        if k is not None:
            b.axvline(result["t"][k], color="grey", ls="--", lw=1)
    b.set_xlabel("time (s)")
    b.set_ylabel("smallest distance between objects")
    b.set_title("when do the categories separate? (dashed: contacts)", fontsize=9)
    fig.tight_layout()
    return save_figure(fig, path)


def probe_table_text(stats: Mapping[str, ProbeCounts]) -> str:
    """The all-controller probe statistics as a plain-text table: the share of each label, the
    majority, and the share given the paper's label with its 95 % interval over controllers."""
    columns = [
        ("probe", "<18"),
        ("label 1", ">9.0%"),
        ("label 2", ">9.0%"),
        ("label 3", ">9.0%"),
        ("  majority", "<10"),
        ("  paper's label [95 % interval]", "<32"),
    ]
    rows = []
    for name, s in stats.items():
        paper = ""
        if name in PAPER_PROBE_LABELS:
            k = PAPER_PROBE_LABELS[name] - 1
            per = np.asarray(s.per_controller, dtype=float).reshape(-1, N_WORDS)
            table = np.column_stack([per[:, k], per.sum(axis=1)])
            iv = over_controllers(table, lambda t: [t[0] / t[1] if t[1] else 0.0], ["share"])["share"]
            paper = f"  {k + 1}: {iv.text(0, percent=True)}"
        rows.append([name, *s.rates, f"  label {s.majority_label}", paper])
    return text_table(columns, rows)


def open_loop_strip(
    run, cycles: Sequence[int] = (0, 4, 6, 8, 12, 20, 29), path: str | Path | None = None, title: str = ""
) -> plt.Figure:
    """Figure 3 under the network: viewer and eye frames of one open-loop trial at some cycles.

    ``run`` is an :class:`~icubwords_lib.experiments.open_loop.OpenLoopTrial` run with ``frames=True``. Each
    column is one reading: its time, the network's label (largest word output) there, and, framed
    in red, whether the hand touched the object in that cycle.
    """
    trial = run.trial
    cycles = [k for k in cycles if k < len(trial.frames)]
    fig, axes = plt.subplots(2, len(cycles), figsize=(2.2 * len(cycles), 4.3), squeeze=False)
    labels = run.label_track
    for col, k in enumerate(cycles):
        viewer, eye = trial.frames[k]
        touch = trial.sensors[k, 3] > 0.5
        for row, (img, what) in enumerate(((viewer, f"t = {trial.t[k]:.1f} s"), (eye, "left eye"))):
            ax = axes[row, col]
            ax.imshow(img)
            ax.set_xticks([])
            ax.set_yticks([])
            if row == 0:
                ax.set_title(f"{what}, label {labels[k]}", fontsize=8)
            else:
                ax.set_title(f"{what}{', TOUCH' if touch else ''}", fontsize=8, color="r" if touch else "k")
            for spine in ax.spines.values():
                spine.set_edgecolor("r" if touch else "k")
                spine.set_linewidth(3 if touch else 0.8)
    fig.suptitle(
        title or f"{trial.object_name}: the network drives the arm (red: the hand touches)", fontsize=9
    )
    fig.tight_layout()
    return save_figure(fig, path)


def arm_stopped_figure(
    trials: Sequence, fixed: str = "fixed-box", path: str | Path | None = None
) -> plt.Figure:
    """The arm stopped short by a fixed object, from real trials (:class:`~icubwords_lib.sim.recording.Trial`,
    run with ``frames=True``). Left: the shoulder each trial reads over time (0 = the arm at the end
    of its sweep, dots where the hand touches); right: the viewer's picture of the ``fixed`` object's
    trial at its last pictured cycle, the hand held against the object. InputError when no trial is
    of ``fixed`` or it has no picture."""
    from icubwords_lib.base.errors import InputError

    by_name = {t.object_name: t for t in trials}
    if fixed not in by_name:
        raise InputError(f"no trial of {fixed!r} among {sorted(by_name)}")
    stop = by_name[fixed]
    pictured = [k for k, f in enumerate(stop.frames) if f is not None]
    if not pictured:
        raise InputError(f"the {fixed} trial has no pictures; record it with frames=True")
    k = pictured[-1]
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.4), width_ratios=(1.4, 1))
    for i, trial in enumerate(trials):  # line styles: traces that coincide stay visible
        style = ("-", "--", ":", "-.")[i % 4]
        (line,) = a.plot(trial.t, trial.sensors[:, 0], lw=1.8, ls=style, label=trial.object_name)
        touched = trial.sensors[:, 3] > 0.5
        a.plot(trial.t[touched], trial.sensors[touched, 0], "o", color=line.get_color(), ms=3)
    a.axvline(stop.t[k], color="grey", ls=":", lw=1)
    a.set_xlabel("time (s)")
    a.set_ylabel("shoulder (read, 0-1)")
    a.set_ylim(-0.05, 1.05)
    a.set_title(f"the {fixed} stops the arm at shoulder {stop.sensors[-1, 0]:.2f} (dots: touch)", fontsize=9)
    a.legend(fontsize=7)
    b.imshow(stop.frames[k][0])
    b.set_xticks([])
    b.set_yticks([])
    b.set_title(f"{fixed} at t = {stop.t[k]:.1f} s (dotted line left): the hand held against it", fontsize=9)
    fig.tight_layout()
    return save_figure(fig, path)
