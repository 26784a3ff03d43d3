"""Command ``reproduce``: the whole pipeline, restartable, into one folder (default ``figures/``)."""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

from .cli_args import positive_int
from .pipeline import ReproduceSettings, reproduce, results_world
from .vision import FIXATION_MODES
from .world import DEFAULT_SETTINGS


def cmd_reproduce(args: argparse.Namespace) -> int:
    """Record, train 10 replications, run the 4 x 100-trial battery, the meaning analysis and the
    probes; write every figure, results.json and REPRODUCTION.md. Finished stages are reused."""
    world = results_world(args.out)  # the world the folder was made in, else the default world
    if args.fixation is not None:
        world = dataclasses.replace(world, fixation=args.fixation)
    settings = ReproduceSettings.quick_settings(world) if args.quick else ReproduceSettings(world=world)
    t0 = time.perf_counter()
    results = reproduce(
        args.out, settings, workers=args.workers, force=args.force, show_progress=not args.no_progress
    )
    print(
        f"reproduction {'(QUICK) ' if args.quick else ''}written to {args.out} in "
        f"{time.perf_counter() - t0:.0f} s (stage times in results.json)"
    )
    print(
        f"analysis controller {results.meaning.analysis_controller}; probe labels: "
        + ", ".join(f"{k} {v.label}" for k, v in results.meaning.probes.items())
    )
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``reproduce`` command."""
    r = sub.add_parser(
        "reproduce", help="run the whole reproduction (restartable)", description=cmd_reproduce.__doc__
    )
    r.add_argument("--out", type=Path, default=Path("figures"), help="output folder (default: figures)")
    r.add_argument("--workers", type=positive_int, default=None, help="worker processes (default: CPUs)")
    r.add_argument(
        "--quick", action="store_true", help="reduced run (under a minute), marked QUICK in every output"
    )
    r.add_argument("--force", action="store_true", help="recompute every stage")
    r.add_argument(
        "--fixation",
        choices=FIXATION_MODES,
        default=None,
        help="the point the eye fixates (default: as in the folder's results.json, else "
        f"{DEFAULT_SETTINGS.fixation}; see docs/meaning.md)",
    )
    r.add_argument("--no-progress", action="store_true", help="no progress bars")
    r.set_defaults(func=cmd_reproduce)
