"""Commands ``test`` (the open-loop battery, Figure 6) and ``probe`` (Figures 7, 8 and beyond)."""

from __future__ import annotations

import argparse
import sys

from icubwords_lib.base.checks import check_seed, check_trials, check_workers
from icubwords_lib.base.errors import InputError
from icubwords_lib.base.fileio import ensure_writable_dir, save_json
from icubwords_lib.base.progress import progress_bar
from icubwords_lib.cli.args import checked_int, nonneg_int, path_text
from icubwords_lib.experiments import analysis, battery
from icubwords_lib.experiments.results import Generalization
from icubwords_lib.learning.files import load_controller_list
from icubwords_lib.reports.plots_experiments import battery_table, figure6_of, probe_table_text
from icubwords_lib.runs.meaning_stage import meaning_stage
from icubwords_lib.runs.run_folder import guard_run_files
from icubwords_lib.runs.stages import STAGE_OUTPUTS


def cmd_test(args: argparse.Namespace) -> int:
    """Run the four conditions (Ling, NoLing, position, size) for every controller; draw Figure 6."""
    guard_run_files(args.out, list(STAGE_OUTPUTS["test"]), "test", args.force)
    out = ensure_writable_dir(args.out)
    workers = check_workers(args.workers)
    controllers, training = load_controller_list(args.controllers)
    test = battery.BatterySettings(trials=args.trials, seed=args.seed)
    test.validate()
    total = len(battery.CONDITIONS) * len(controllers) * test.trials
    with progress_bar(total, "open-loop trials", disable=args.no_progress) as bar:
        outcomes = battery.run_battery(controllers, test, workers=workers, progress=bar.update)
    summary = battery.battery_summary(outcomes)
    save_json(out / "battery.json", summary)
    gen = Generalization.from_battery_summary(summary)
    figure6_of(gen, out / "fig6_generalization.png")
    print(battery_table(gen, training.epochs))
    print(f"wrote {out / 'battery.json'} and {out / 'fig6_generalization.png'}")
    return 0


def cmd_probe(args: argparse.Namespace) -> int:
    """Figures 7 and 8 for one controller, the probe table for all, the meaning map and hidden states."""
    guard_run_files(args.out, list(STAGE_OUTPUTS["meaning"]), "probe", args.force)
    out = ensure_writable_dir(args.out)
    workers = check_workers(args.workers)
    controllers, _ = load_controller_list(args.controllers)
    if args.controller is not None:
        if args.controller >= len(controllers):
            raise InputError(
                f"controller {args.controller} does not exist; the file holds 0 to {len(controllers) - 1}"
            )
        analysis_controller = args.controller
    elif args.battery is not None:
        summary = battery.load_battery_summary(args.battery, len(controllers))
        rates = Generalization.from_battery_summary(summary).rates
        analysis_controller = analysis.best_in_generalisation(rates)
    else:
        raise InputError("say which controller to analyse: --controller I, or --battery FILE from 'test'")
    test = battery.BatterySettings(seed=args.seed)
    result = meaning_stage(
        controllers,
        analysis_controller,
        out,
        trials=args.trials,
        test=test,
        workers=workers,
        show_progress=not args.no_progress,
    )
    save_json(out / "probes.json", result.to_json())
    print(f"analysis controller: {analysis_controller}")
    for name, info in result.probes.items():
        print(f"{name:18s} label {info.label}")
    print(probe_table_text(result.probe_statistics))
    print(f"wrote {out / 'probes.json'} and the figures into {out}", file=sys.stderr)
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``test`` and ``probe`` commands."""
    t = sub.add_parser(
        "test",
        help="open-loop battery: 4 conditions x trials x controllers (Figure 6)",
        description=cmd_test.__doc__,
    )
    t.add_argument("--controllers", required=True, type=path_text, help="controllers.npz from 'train'")
    t.add_argument("--out", required=True, type=path_text, help="folder for battery.json and Figure 6")
    t.add_argument(
        "--trials",
        type=checked_int(check_trials),
        default=100,
        help="trials per condition and controller (100)",
    )
    t.add_argument(
        "--workers", type=checked_int(check_workers), default=None, help="worker processes (default: CPUs)"
    )
    t.add_argument(
        "--seed", type=checked_int(check_seed), default=0, help="seed of the trial-to-trial variation (0)"
    )
    t.add_argument("--no-progress", action="store_true", help="no progress bar")
    t.add_argument(
        "--force", action="store_true", help="replace the files of a folder that holds a reproduction run"
    )
    t.set_defaults(func=cmd_test, writes=lambda args: [args.out])

    p = sub.add_parser(
        "probe",
        help="what the words mean: Figures 7, 8, probe table, meaning map, PCA",
        description=cmd_probe.__doc__,
    )
    p.add_argument("--controllers", required=True, type=path_text, help="controllers.npz from 'train'")
    p.add_argument("--out", required=True, type=path_text, help="folder for probes.json and the figures")
    which = p.add_mutually_exclusive_group()
    which.add_argument(
        "--controller",
        type=nonneg_int,
        default=None,
        help="index of the controller to analyse",
    )
    which.add_argument(
        "--battery", type=path_text, default=None, help="battery.json from 'test': analyse the best"
    )
    p.add_argument(
        "--trials", type=checked_int(check_trials), default=10, help="trials per probe and controller (10)"
    )
    p.add_argument(
        "--workers", type=checked_int(check_workers), default=None, help="worker processes (default: CPUs)"
    )
    p.add_argument("--seed", type=checked_int(check_seed), default=0, help="seed of the position jitter (0)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument(
        "--force", action="store_true", help="replace the files of a folder that holds a reproduction run"
    )
    p.set_defaults(func=cmd_probe, check=check_probe_choice, writes=lambda args: [args.out])


def check_probe_choice(args: argparse.Namespace) -> None:
    """Refuse ``probe`` without a way to choose the controller (before its folder is made)."""
    if args.controller is None and args.battery is None:
        raise InputError("say which controller to analyse: --controller I, or --battery FILE from 'test'")
