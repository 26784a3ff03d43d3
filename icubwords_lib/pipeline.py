"""The whole reproduction as restartable stages: ``python -m icubwords_lib reproduce``.

Stages, each writing its outputs atomically into the output folder and then a
marker ``.stage-NAME.json`` holding the key of its settings and inputs:

1. ``record``: the training set (``training_set.npz``) and Figures 3 and 4;
2. ``train``: ten replications (``controllers.npz``) and Figure 5;
3. ``test``: the 4 x 100-trial open-loop battery (``battery.json``) and Figure 6;
4. ``meaning``: Figures 7 and 8, the probes for all controllers, the meaning map
   and the hidden-state trajectories (``probes.json`` and their figures);
5. ``report``: ``results.json`` and ``REPRODUCTION.md``, the paper's numbers next
   to ours.

A stage whose marker matches its key and whose outputs exist is reused; an
interrupted stage leaves no marker (and no half-written file), so the next run
redoes exactly that stage. ``force=True`` recomputes everything. ``quick=True``
runs a reduced version (fewer trials, capped epochs) and says so in every output.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from . import __version__
from .errors import InputError
from .fileio import ensure_writable_dir, save_json, save_text
from .objects import PROBE_OBJECTS, TRAINING_OBJECTS
from .progress import progress_bar
from .world import DEFAULT_SETTINGS as DEFAULT_WORLD
from .world import WorldSettings

PAPER = {
    "epochs_fastest": 22695,
    "epochs_slowest": 42254,
    "epochs_most_below": 28000,
    "roundness": {"sphere": 0.87, "box": 0.71, "cylinder": 0.43},
    "probe_labels": {"rolling-cylinder": 1, "sliding-cylinder": 2, "fixed-box": 3},
}


@dataclass(frozen=True)
class ReproduceSettings:
    """What a reproduction run does (the full run: the paper's sizes)."""

    replications: int = 10
    seed: int = 0
    trials: int = 100
    probe_trials: int = 10
    max_epochs: int | None = None  # None: the training recipe's own cap
    quick: bool = False
    #: The simulated world of every stage (the default: the library's default world).
    world: WorldSettings = DEFAULT_WORLD

    @staticmethod
    def quick_settings(world: WorldSettings = DEFAULT_WORLD) -> ReproduceSettings:
        """The reduced run of ``--quick``: 3 trials per condition, 2,000 epochs at most, 1 probe trial."""
        return ReproduceSettings(trials=3, probe_trials=1, max_epochs=2000, quick=True, world=world)


def _key(obj: object) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True, default=str).encode()).hexdigest()[:16]


def _file_digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()[:16]


class Stages:
    """Run-or-reuse bookkeeping for the stages in one output folder."""

    def __init__(self, out: Path, force: bool, log: Callable[[str], None]):
        self.out = out
        self.force = force
        self.log = log
        self.timings: dict[str, float] = {}

    def run(self, name: str, key: object, outputs: list[str], fn: Callable[[], None]) -> bool:
        """Run ``fn`` unless stage ``name`` is complete with the same key; return True if it ran."""
        marker = self.out / f".stage-{name}.json"
        k = _key(key)
        if not self.force and marker.exists() and all((self.out / o).exists() for o in outputs):
            try:
                if json.loads(marker.read_text()).get("key") == k:
                    self.log(f"[{name}] up to date, reused")
                    self.timings[name] = float(json.loads(marker.read_text()).get("seconds", 0.0))
                    return False
            except (OSError, ValueError):
                pass
        marker.unlink(missing_ok=True)
        self.log(f"[{name}] running ...")
        t0 = time.perf_counter()
        fn()
        seconds = time.perf_counter() - t0
        self.timings[name] = round(seconds, 2)
        save_json(marker, {"key": k, "seconds": round(seconds, 2)})
        self.log(f"[{name}] done in {seconds:.1f} s")
        return True


# --------------------------------------------------------------------------- helpers used by the CLI
def draw_figure6(summary: dict, path: Path, quick: bool = False) -> None:
    """Figure 6 from a battery summary (see :func:`icubwords_lib.experiments.battery_summary`)."""
    from .plots_experiments import figure6  # noqa: PLC0415

    rates = {c: v["rates"] for c, v in summary["conditions"].items()}
    touched = {c: v["touched"] for c, v in summary["conditions"].items() if "touched" in v}
    n = summary["settings"]["trials"]
    figure6(
        rates,
        path,
        note=f"\n{n} trials per condition and controller" + (" (QUICK RUN)" if quick else ""),
        touched=touched or None,
    )


def battery_table(summary: dict, epochs: np.ndarray | None = None) -> str:
    """Per-replication success table (%) as text, with epochs to threshold when known."""
    conds = list(summary["conditions"])
    head = "rep " + "".join(f"{c:>10s}" for c in conds) + ("   epochs" if epochs is not None else "")
    lines = [head]
    n = len(summary["conditions"][conds[0]]["rates"])
    for r in range(n):
        row = f"{r:3d} " + "".join(f"{100 * summary['conditions'][c]['rates'][r]:9.0f}%" for c in conds)
        if epochs is not None:
            row += f" {int(epochs[r]):8d}"
        lines.append(row)
    lines.append("mean" + "".join(f"{100 * summary['conditions'][c]['mean']:9.1f}%" for c in conds))
    lines.append(" sd " + "".join(f"{100 * summary['conditions'][c]['std']:9.1f}%" for c in conds))
    return "\n".join(lines)


def analysis_controller_from_summary(summary: dict) -> int:
    """The controller best in the generalisation tests (same rule as analysis.choose_analysis_controller)."""
    c = summary["conditions"]
    gen = (np.array(c["position"]["rates"]) + np.array(c["size"]["rates"])) / 2
    noling = np.array(c["noling"]["rates"])
    return int(sorted(range(len(gen)), key=lambda r: (-gen[r], -noling[r], r))[0])


def _label_track(run) -> list[int]:
    return [int(v) + 1 for v in np.argmax(run.word_outputs, axis=1)]


def figure7_summary(runs: dict) -> dict:
    """Numbers behind Figure 7: labels over time, around contact, roundness prediction before/after."""
    out = {}
    for name, run in runs.items():
        track = _label_track(run)
        k = run.trial.first_contact
        pred = run.outputs[:, 4]
        entry = {
            "label_track": track,
            "first_contact_s": None if k is None else float(run.trial.t[k]),
            "final_label": run.label,
            "start_label": track[0],
        }
        if k is not None:
            window = track[k : min(len(track), k + 5)]
            entry["labels_after_contact"] = window
            entry["roundness_prediction_before_contact"] = (
                float(np.mean(pred[max(0, k - 3) : k])) if k else None
            )
            entry["roundness_prediction_min_after_contact"] = float(np.min(pred[k : k + 6]))
        out[name] = entry
    return out


def meaning_stage(
    controllers: list[dict],
    analysis_controller: int,
    out: Path,
    trials: int,
    test=None,
    workers: int = 1,
    show_progress: bool = True,
    quick: bool = False,
    map_grid: tuple | None = None,
    world: WorldSettings = DEFAULT_WORLD,
) -> dict:
    """Figures 7 and 8, probe statistics, meaning map and hidden states; return their numbers.

    Every trial runs in the world ``world``.
    """
    from . import analysis, experiments, plots_experiments  # noqa: PLC0415

    test = test or experiments.BatterySettings()
    params = controllers[analysis_controller]
    with_r = analysis.word_runs(params, TRAINING_OBJECTS, roundness_input=True, settings=world)
    without_r = analysis.word_runs(params, TRAINING_OBJECTS, roundness_input=False, settings=world)
    plots_experiments.figure7(with_r, without_r, out / "fig7_word_outputs.png", analysis_controller)
    probes = analysis.probe_runs(params, settings=world)
    plots_experiments.figure8(probes, out / "fig8_probes.png", analysis_controller)
    total = len(PROBE_OBJECTS) * len(controllers) * trials
    with progress_bar(total, "probe trials", disable=not show_progress) as bar:
        stats = analysis.probe_statistics(
            controllers, trials, test, workers=workers, settings=world, progress=bar.update
        )
    angles, masses = map_grid or (
        ((0.0, 45.0, 90.0), (0.2, 3.0, 40.0)) if quick else (analysis.MAP_ANGLES_DEG, analysis.MAP_MASSES_KG)
    )
    with progress_bar(len(angles) * len(masses), "meaning map", disable=not show_progress) as bar:
        mmap = analysis.meaning_map(
            params, angles, masses, workers=workers, settings=world, progress=bar.update
        )
    plots_experiments.meaning_map_figure(mmap, out / "fig_meaning_map.png")
    hidden = analysis.hidden_trajectories(params, settings=world)
    plots_experiments.hidden_figure(hidden, out / "fig_hidden_pca.png")
    return {
        "analysis_controller": analysis_controller,
        "figure7": {
            "with_roundness": figure7_summary(with_r),
            "without_roundness": figure7_summary(without_r),
        },
        "probes": {
            name: {
                "label": run.label,
                "final_words": [float(v) for v in run.word_outputs[-1]],
                "label_track": _label_track(run),
                "first_contact_s": None
                if run.trial.first_contact is None
                else float(run.trial.t[run.trial.first_contact]),
            }
            for name, run in probes.items()
        },
        "probe_statistics": stats,
        "meaning_map": mmap,
        "hidden_states": {
            "explained_variance": [float(v) for v in hidden["explained_variance"]],
            "separation": [float(v) for v in hidden["separation"]],
            "first_contact": hidden["first_contact"],
            "separation_before_contact": hidden["separation_before_contact"],
            "separation_after_contact": hidden["separation_after_contact"],
        },
    }


def results_world(folder: Path) -> WorldSettings:
    """The world a results folder was made in (its ``results.json``), or the default world.

    So that a folder made with another world (``reproduce --fixation base``) is reused as it
    is, not recomputed in the default world.
    """
    path = Path(folder) / "results.json"
    if path.is_file():
        try:
            world = json.loads(path.read_text()).get("settings", {}).get("world")
        except (json.JSONDecodeError, AttributeError):
            world = None  # unreadable: the run rewrites results.json at its end
        if world:
            known = {f.name for f in dataclasses.fields(WorldSettings)}
            return WorldSettings(
                **{k: tuple(v) if isinstance(v, list) else v for k, v in world.items() if k in known}
            )
    return DEFAULT_WORLD


# --------------------------------------------------------------------------- the run
def reproduce(
    out: str | Path = "figures",
    settings: ReproduceSettings = ReproduceSettings(),
    workers: int | None = None,
    force: bool = False,
    show_progress: bool = True,
    log: Callable[[str], None] | None = None,
) -> dict:
    """Run (or resume) every stage into ``out``; return the contents of ``results.json``."""
    from . import experiments  # noqa: PLC0415

    out = ensure_writable_dir(out)
    workers = experiments.check_workers(workers)
    if settings.replications < 1 or settings.trials < 1 or settings.probe_trials < 1:
        raise InputError("replications, trials and probe trials must be positive integers")
    log = log or (lambda s: print(s, file=sys.stderr))
    stages = Stages(out, force, log)
    tag = {"version": __version__, "quick": settings.quick}
    world = settings.world

    # 1. record ----------------------------------------------------------------------------
    def do_record() -> None:
        from . import plots_world  # noqa: PLC0415
        from .recording import record_training_set, run_trial, save_training_set  # noqa: PLC0415

        ts, trials = record_training_set(world)
        save_training_set(out / "training_set.npz", ts, world)
        plots_world.figure4(trials, out / "fig4_sensors.png")
        size = (160, 120) if settings.quick else (320, 240)
        pictured = [run_trial(n, frames=True, frame_size=size, settings=world) for n in ("sphere", "box")]
        plots_world.figure3(pictured, path=out / "fig3_reach_strip.png")

    from .recording import REACH_END, REACH_SPEED  # noqa: PLC0415

    # The key holds the world's settings; a change of the simulation's code bumps __version__.
    record_key = {**tag, "world": asdict(world), "reach": [REACH_SPEED, REACH_END]}
    record_files = ["training_set.npz", "fig4_sensors.png", "fig3_reach_strip.png"]
    stages.run("record", record_key, record_files, do_record)
    ts_digest = _file_digest(out / "training_set.npz")

    # 2. train -----------------------------------------------------------------------------
    from .training import TrainingSettings, load_training_set  # noqa: PLC0415

    train_settings = TrainingSettings()
    if settings.max_epochs is not None:
        train_settings = TrainingSettings(**{**asdict(train_settings), "max_epochs": settings.max_epochs})
    train_key = {
        **tag,
        "data": ts_digest,
        "train": asdict(train_settings),
        "reps": settings.replications,
        "seed": settings.seed,
    }

    def do_train() -> None:
        from .plots_training import plot_figure5  # noqa: PLC0415
        from .training import save_controllers, train_replications  # noqa: PLC0415

        ts = load_training_set(out / "training_set.npz")
        with progress_bar(
            train_settings.max_epochs, "training", disable=not show_progress, unit="epoch"
        ) as bar:

            def prog(epoch, e, done):
                bar.n = epoch
                bar.set_postfix_str(f"done {int(done.sum())}/{done.size}", refresh=False)
                bar.refresh()

            result = train_replications(
                ts, settings.replications, settings.seed, train_settings, progress=prog
            )
        save_controllers(out / "controllers.npz", result)
        title = "Figure 5 (QUICK RUN: epochs capped)" if settings.quick else None
        plot_figure5(result, out / "fig5_training.png", title=title)

    stages.run("train", train_key, ["controllers.npz", "fig5_training.png"], do_train)
    from .cli_experiments import load_controller_list  # noqa: PLC0415

    controllers, training = load_controller_list(out / "controllers.npz")
    ctrl_digest = _file_digest(out / "controllers.npz")

    # 3. test ------------------------------------------------------------------------------
    test = experiments.BatterySettings(trials=settings.trials, seed=settings.seed)
    test_key = {**tag, "controllers": ctrl_digest, "test": asdict(test), "world": asdict(world)}

    def do_test() -> None:
        total = len(experiments.CONDITIONS) * len(controllers) * test.trials
        with progress_bar(total, "open-loop trials", disable=not show_progress) as bar:
            battery = experiments.run_battery(
                controllers, test, workers=workers, settings=world, progress=bar.update
            )
        summary = experiments.battery_summary(battery)
        summary["quick"] = settings.quick
        save_json(out / "battery.json", summary)
        draw_figure6(summary, out / "fig6_generalization.png", settings.quick)

    stages.run("test", test_key, ["battery.json", "fig6_generalization.png"], do_test)
    summary = json.loads((out / "battery.json").read_text())
    analysis_controller = analysis_controller_from_summary(summary)

    # 4. meaning ---------------------------------------------------------------------------
    meaning_key = {**test_key, "probe_trials": settings.probe_trials, "analysis": analysis_controller}
    meaning_files = [
        "probes.json",
        "fig7_word_outputs.png",
        "fig8_probes.png",
        "fig_meaning_map.png",
        "fig_hidden_pca.png",
    ]

    def do_meaning() -> None:
        result = meaning_stage(
            controllers,
            analysis_controller,
            out,
            settings.probe_trials,
            test,
            workers,
            show_progress,
            quick=settings.quick,
            world=world,
        )
        result["quick"] = settings.quick
        save_json(out / "probes.json", result)

    stages.run("meaning", meaning_key, meaning_files, do_meaning)
    meaning = json.loads((out / "probes.json").read_text())

    # 5. report ----------------------------------------------------------------------------
    cues = static_cues(load_training_set(out / "training_set.npz"))
    results = build_results(settings, training, summary, meaning, stages.timings, cues)
    save_json(out / "results.json", results)
    save_text(out / "REPRODUCTION.md", reproduction_report(results))
    log(f"wrote {out / 'results.json'} and {out / 'REPRODUCTION.md'}")
    return results


def static_cues(training_set: np.ndarray) -> dict:
    """The sensor values at t = 0 of the three recorded training sequences (before any movement).

    ``{"neck_tilt": {object: value}, "roundness": {...}, "tilt_spread": max - min}``: what a
    network can name the objects by before the arm has touched anything.
    """
    from .world import SENSOR_NAMES  # noqa: PLC0415

    ts = np.asarray(training_set, dtype=float)
    tilt = {n: float(ts[i, 0, SENSOR_NAMES.index("neck_tilt")]) for i, n in enumerate(TRAINING_OBJECTS)}
    rnd = {n: float(ts[i, 0, SENSOR_NAMES.index("roundness")]) for i, n in enumerate(TRAINING_OBJECTS)}
    return {"neck_tilt": tilt, "roundness": rnd, "tilt_spread": max(tilt.values()) - min(tilt.values())}


def build_results(
    settings: ReproduceSettings,
    training,
    summary: dict,
    meaning: dict,
    timings: dict,
    cues: dict | None = None,
) -> dict:
    """Assemble ``results.json`` (plain JSON; identical across runs apart from ``timings``)."""
    reps = [
        {
            "index": int(i),
            "epochs": int(training.epochs[i]),
            "converged": bool(training.converged[i]),
            "E": float(training.E[i]),
            "sse": float(training.sse[i]),
            "mse": float(training.mse[i]),
            "max_abs_error": float(training.max_abs[i]),
        }
        for i in range(len(training.epochs))
    ]
    gen = {c: v["rates"] for c, v in summary["conditions"].items()}
    return {
        "quick": settings.quick,
        "note": "QUICK RUN: reduced trials and capped epochs; not the reproduction" if settings.quick else "",
        "version": __version__,
        "settings": asdict(settings),
        "training": {"settings": asdict(training.settings), "replications": reps},
        "generalization": {
            **gen,
            "by_object": {c: v["by_object"] for c, v in summary["conditions"].items()},
            "touched": {c: v["touched"] for c, v in summary["conditions"].items()},
            "touched_by_object": {c: v["touched_by_object"] for c, v in summary["conditions"].items()},
            "test_settings": summary["settings"],
        },
        "static_cues": cues or {},
        "analysis_controller": meaning["analysis_controller"],
        "figure7": meaning["figure7"],
        "probes": meaning["probes"],
        "probe_statistics": meaning["probe_statistics"],
        "meaning_map": meaning["meaning_map"],
        "hidden_states": meaning["hidden_states"],
        "timings": {**timings, "total": round(sum(timings.values()), 2)},
    }


def _verdict(ok: bool, partly: bool = False) -> str:
    return "reproduced" if ok else ("partly" if partly else "not reproduced")


def compare_with_paper(results: dict) -> list[dict]:
    """Each of the paper's findings next to ours, with a verdict and the measured reason."""
    rows = []
    reps = results["training"]["replications"]
    epochs = np.array([r["epochs"] for r in reps])
    conv = np.array([r["converged"] for r in reps])
    fit = np.array([r["max_abs_error"] <= 0.1 for r in reps])
    lo, hi = PAPER["epochs_fastest"], PAPER["epochs_slowest"]
    rule = results["training"].get("settings", {}).get("stop", "E")
    stop_text = "every output within 0.1 (the documented stop rule)" if rule == "fit" else "E < 0.001"
    in_range = conv.all() and epochs[conv].min() >= lo / 2 and epochs[conv].max() <= hi * 2
    rows.append(
        {
            "finding": "epochs to E < 0.001: fastest 22,695, slowest 42,254 (10 of 10 converge)",
            "ours": f"{int(conv.sum())} of {len(conv)} stop at {stop_text} within the cap; "
            f"epochs {epochs.min()}-{epochs.max()} (median {int(np.median(epochs))})"
            + ("" if rule == "fit" else f"; {int(fit.sum())} of {len(fit)} fit every output within 0.1"),
            "verdict": _verdict(bool(in_range and fit.all()), bool(conv.all())),
            "reason": "the printed recipe reaches E < 0.001 with some outputs stuck at the wrong value "
            "(a saturated logistic unit gets almost no error signal from the paper's delta); the documented "
            "change (cross-entropy delta, lr 0.004, gradient clipped at 10, stop when every output is within "
            "0.1) is measured in docs/training_decisions.md",
        }
    )
    g = results["generalization"]
    ling, noling, pos, size = (np.array(g[c]) for c in ("ling", "noling", "position", "size"))
    same = bool(np.array_equal(ling, noling))
    rows.append(
        {
            "finding": "Ling and NoLing identical for all 10 replications",
            "ours": f"Ling {100 * ling.mean():.1f} %, NoLing {100 * noling.mean():.1f} %; "
            "identical per replication: "
            f"{'yes' if same else 'no'} (differ for {int(np.sum(ling != noling))})",
            # The paper's controllers succeed in (nearly) every Ling trial; equal rates near 0 are no match.
            "verdict": _verdict(same and ling.mean() >= 0.9, bool(abs(ling.mean() - noling.mean()) < 0.05)),
            "reason": "; ".join(
                part
                for part in (
                    "" if same else _noling_reason(g, ling, noling),
                    ""
                    if ling.mean() >= 0.9
                    else f"Ling itself succeeds in only {100 * ling.mean():.0f} % of trials",
                )
                if part
            ),
        }
    )
    order_ok = bool(pos.mean() <= noling.mean() and size.mean() >= pos.mean() and noling.mean() >= 0.8)
    # "slightly": each gap at most 10 percentage points
    gaps = (100 * (noling.mean() - pos.mean()), 100 * (size.mean() - pos.mean()))
    slight = bool(max(gaps) <= 10.0)
    rows.append(
        {
            "finding": "position variation slightly worse than NoLing; size slightly better than position",
            "ours": f"NoLing {100 * noling.mean():.1f} %, "
            f"position {100 * pos.mean():.1f} % (sd {100 * pos.std():.1f}), "
            f"size {100 * size.mean():.1f} % (sd {100 * size.std():.1f})",
            "verdict": _verdict(
                order_ok and slight, bool(order_ok or (pos.mean() <= noling.mean() and noling.mean() >= 0.5))
            ),
            "reason": (
                f"NoLing succeeds in only {100 * noling.mean():.0f} % of trials"
                if noling.mean() < 0.8
                else (
                    ""
                    if slight or not order_ok
                    else f"the order is the paper's, but the gaps are {gaps[0]:.0f} and {gaps[1]:.0f} "
                    "percentage points, more than slight"
                )
            ),
        }
    )
    slow, fast = int(np.argmax(epochs)), int(np.argmin(epochs))
    ties_w = np.flatnonzero(pos == pos.min()).tolist()
    ties_b = np.flatnonzero(pos == pos.max()).tolist()
    ok_w, ok_b = slow in ties_w, fast in ties_b
    rows.append(
        {
            "finding": "the worst replication in the position test was the slowest to converge, "
            "the best the fastest",
            "ours": f"worst {ties_w} vs slowest {slow}; best {ties_b} vs fastest {fast}; "
            f"Spearman(epochs, position success) = {_spearman(epochs, pos):.2f}",
            "verdict": _verdict(ok_w and ok_b, ok_w or ok_b),
            "reason": "",
        }
    )
    f7 = results["figure7"]["with_roundness"]
    sph = f7.get("sphere", {})
    switched = 2 in sph.get("labels_after_contact", [])
    back = sph.get("final_label") == 1
    before, dip = (
        sph.get("roundness_prediction_before_contact"),
        sph.get("roundness_prediction_min_after_contact"),
    )
    dipped = before is not None and dip is not None and before - dip > 0.05
    # Is the label given before any contact? Then it cannot come from the dynamics of the push.
    no_r = results["figure7"].get("without_roundness", {})
    from_start = [
        n
        for n, e in no_r.items()
        if e.get("label_track")
        and len(set(e["label_track"])) == 1
        and e["final_label"] == TRAINING_OBJECTS.index(n) + 1
    ]
    cues = results.get("static_cues") or {}
    fixation = results.get("settings", {}).get("world", {}).get("fixation", "centroid")
    cue_text = ""
    if cues.get("neck_tilt"):
        cue_text = (
            f" (neck tilt at t = 0 with {fixation} fixation: "
            + ", ".join(f"{n} {v:.3f}" for n, v in cues["neck_tilt"].items())
            + "; roundness "
            + ", ".join(f"{n} {v:.2f}" for n, v in cues["roundness"].items())
            + ")"
        )
    probe_reason = ""
    if len(from_start) == len(TRAINING_OBJECTS):
        probe_reason = (
            "without word or roundness the analysis controller gives each training object its label from "
            "t = 0, before any contact: the inputs at t = 0 already tell them apart" + cue_text + ", so "
            "objects are named by how they look, not by how they move (docs/meaning.md)"
        )
    rows.append(
        {
            "finding": "Figure 7, sphere: label 1, switches to label 2 around contact, "
            "back to 1 as it rolls away",
            "ours": f"labels over time {''.join(map(str, sph.get('label_track', [])))}; "
            + (
                "no contact"
                if sph.get("first_contact_s") is None
                else f"contact at {sph['first_contact_s']} s"
            ),
            "verdict": _verdict(
                switched and back and sph.get("start_label") == 1,
                bool(back and sph.get("first_contact_s") is not None),
            ),
            "reason": ("the label is right from t = 0 and never switches: " + probe_reason)
            if probe_reason and not switched
            else ("" if sph.get("first_contact_s") is not None else "the arm does not touch the sphere"),
        }
    )
    rows.append(
        {
            "finding": "Figure 7, sphere: roundness prediction dips from ~0.87 towards ~0.71 after contact",
            "ours": "no contact"
            if before is None
            else f"before contact {before:.2f}, lowest after contact {dip:.2f}",
            "verdict": _verdict(bool(dipped)),
            "reason": "in this run the analysis controller's arm does not reach the sphere "
            "(no touch reading), "
            "so there is no contact to react to"
            if before is None
            else "",
        }
    )
    touched = g.get("touched")
    if touched:
        nol = np.array(touched["noling"])
        by = {
            n: g["touched_by_object"]["noling"][n]
            for n in TRAINING_OBJECTS
            if n in g["touched_by_object"]["noling"]
        }
        ac = results["analysis_controller"]
        rows.append(
            {
                "finding": "Figure 7 (no word input): the arm reaches and touches the object (at about 3 s)",
                "ours": f"the hand touched the object in {100 * nol.mean():.0f} % of NoLing trials ("
                + ", ".join(f"{n} {100 * np.mean(v):.0f} %" for n, v in by.items())
                + f"); analysis controller {ac}: "
                + ", ".join(f"{n} {100 * v[ac]:.0f} %" for n, v in by.items()),
                "verdict": _verdict(bool(nol.mean() >= 0.9), bool(nol.mean() >= 0.5)),
                "reason": ""
                if nol.mean() >= 0.9
                else "in the open loop the network's shoulder output often settles before the arm reaches "
                "the object; the word outputs are right anyway, since the object is named before contact "
                "(docs/meaning.md, 'Reaching in the open loop')",
            }
        )
    same_label = len({results["probes"][n]["label"] for n in PAPER["probe_labels"]}) == 1
    for name, paper_label in PAPER["probe_labels"].items():
        got = results["probes"][name]["label"]
        stat = results["probe_statistics"][name]
        rate = stat["rates"][paper_label - 1]
        rows.append(
            {
                "finding": f"Figure 8, {name}: label {paper_label}",
                "ours": f"analysis controller: label {got}; "
                f"all controllers: label {paper_label} in {100 * rate:.0f} % "
                f"of {sum(stat['counts'])} trials",
                "verdict": _verdict(
                    got == paper_label and rate > 0.5 and not same_label, got == paper_label or rate > 0.5
                ),
                "reason": (
                    f"every probe gets label {got}, so this match says nothing about meaning"
                    if same_label
                    else ""
                )
                if got == paper_label and rate > 0.5
                else _probe_reason(results["probes"][name]),
            }
        )
    return rows


def _noling_reason(g: dict, ling: np.ndarray, noling: np.ndarray) -> str:
    """Where NoLing falls short of Ling: how many controllers, and for which objects."""
    k = int(np.sum(noling < ling))
    who = "1 controller fails" if k == 1 else f"{k} controllers fail"
    text = f"without the word at t = 0, {who} in some trials"
    by = (g.get("by_object") or {}).get("noling")
    if by:
        text += (
            " (NoLing success: "
            + ", ".join(f"{n} {100 * np.mean(by[n]):.0f} %" for n in TRAINING_OBJECTS if n in by)
            + ")"
        )
    return text


def _probe_reason(probe: dict) -> str:
    """Why a probe got its label: when, against the first contact, its final label appeared."""
    track = probe.get("label_track") or []
    if not track:
        return ""
    k = len(track) - 1
    while k > 0 and track[k - 1] == track[-1]:
        k -= 1
    since = 0.5 * k
    contact = probe.get("first_contact_s")
    if contact is None:
        how = f"label {track[-1]} from t = {since:.1f} s; the arm never touches the probe"
    elif since <= contact:
        how = f"label {track[-1]} from t = {since:.1f} s, before the first contact at {contact:.1f} s"
    else:
        return f"label {track[-1]} from t = {since:.1f} s, after the first contact at {contact:.1f} s"
    return how + ": the probe is named by how it looks, not by how it moves (docs/meaning.md)"


def _spearman(a: np.ndarray, b: np.ndarray) -> float:
    def rank(x):
        order = np.argsort(x, kind="stable")
        r = np.empty(len(x))
        r[order] = np.arange(len(x))
        for v in np.unique(x):  # average ranks of ties
            m = x == v
            r[m] = r[m].mean()
        return r

    ra, rb = rank(np.asarray(a, float)), rank(np.asarray(b, float))
    if ra.std() == 0 or rb.std() == 0:
        return float("nan")
    return float(np.corrcoef(ra, rb)[0, 1])


def reproduction_report(results: dict) -> str:
    """REPRODUCTION.md: the paper's findings next to ours, each with a verdict."""
    lines = ["# Reproduction report", ""]
    if results["quick"]:
        lines += ["**QUICK RUN** (reduced trials, capped epochs): a first look, not the reproduction.", ""]
    lines += [
        "Marocco, Cangelosi, Fischer & Belpaeme (2010), reproduced by `python -m icubwords_lib reproduce`.",
        "Every number below was measured by that run (`results.json`); the differences are explained in",
        "`docs/training_decisions.md`, the module docstrings and the notebooks.",
        "",
        "| the paper | ours | verdict | reason |",
        "|---|---|---|---|",
    ]
    for row in compare_with_paper(results):
        lines.append(f"| {row['finding']} | {row['ours']} | {row['verdict']} | {row['reason']} |")
    g = results["generalization"]
    lines += [
        "",
        "## Success per condition and replication (%)",
        "",
        "| rep | epochs | Ling | NoLing | position | size |",
        "|---|---|---|---|---|---|",
    ]
    for r, rep in enumerate(results["training"]["replications"]):
        lines.append(
            f"| {r} | {rep['epochs']} | "
            + " | ".join(f"{100 * g[c][r]:.0f}" for c in ("ling", "noling", "position", "size"))
            + " |"
        )
    lines += [
        "",
        f"Analysis controller (best in the position and size tests): {results['analysis_controller']}.",
        "",
    ]
    lines += ["## Stage times (s)", ""] + [f"- {k}: {v}" for k, v in results["timings"].items()] + [""]
    return "\n".join(lines)
