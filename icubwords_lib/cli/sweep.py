"""Command ``sweep``: the grid of readings of the protocol, each cell scored against the paper."""

from __future__ import annotations

import argparse
import re
from pathlib import Path

from icubwords_lib.base.checks import check_workers
from icubwords_lib.base.errors import InputError
from icubwords_lib.cli.args import checked_int, positive_int
from icubwords_lib.learning.training import RECIPES


def cmd_sweep(args: argparse.Namespace) -> int:
    """Run every reading of the protocol (fixation x NoLing word input x word-less training x
    training noise: 24 cells; or the --cells named, the variants of docs/eyes_open.md among them)
    with 10 controllers each, score each cell against the paper's findings,
    and write sweep.json, sweep.md and sweep_map.png. Finished stages are reused (restartable)."""
    from icubwords_lib.experiments.protocol import eyes_open_readings, grid
    from icubwords_lib.findings.sweep import SweepSettings, cell_cost
    from icubwords_lib.runs.sweep_runner import run_sweep

    readings = grid()
    if args.cells is not None:  # the grid's cells or the variants' (docs/eyes_open.md)
        known = {r.cell_id: r for r in [*readings, *eyes_open_readings()]}
        readings = [known[c] for c in chosen_cells(args.cells, list(known))]
    settings = SweepSettings(
        trials=args.trials, replications=args.replications, max_epochs=args.max_epochs, recipe=args.recipe
    )
    result = run_sweep(
        args.out,
        readings,
        settings,
        workers=args.workers,
        scheduler=args.scheduler,
        progress=not args.no_progress,
        force=args.force,
    )
    cost = cell_cost(result)
    print(
        f"sweep of {len(result.cells)} cells written to {args.out} in {result.wall_seconds / 60:.1f} min "
        f"({result.workers}); worker time per training {cost['train_seconds_per_training']:.0f} s, "
        f"per cell's runs {cost['test_seconds_per_cell']:.0f} s"
    )
    choice = result.to_json()["choice"]
    print(
        f"default by the rule of docs/sweep.md: {choice.get('default')}; runner-up {choice.get('runner_up')}"
    )
    return 0


def chosen_cells(text: str, known: list[str]) -> list[str]:
    """The cell ids of ``--cells`` text (comma-separated, each once); InputError for an empty list, an
    empty item, an unknown or a repeated id."""
    wanted = [c.strip() for c in text.split(",")]
    if not any(wanted):
        raise InputError(
            f"--cells {text!r} names no cell; give comma-separated cell ids, or leave --cells out"
        )
    if not all(wanted):
        raise InputError(f"--cells {text!r} has an empty item; give comma-separated cell ids")
    unknown = [c for c in wanted if c not in known]
    if unknown:
        raise InputError(f"unknown cell {unknown[0]!r}; allowed: {', '.join(known)}")
    repeated = sorted({c for c in wanted if wanted.count(c) > 1}, key=wanted.index)
    if repeated:
        raise InputError(f"--cells names {repeated[0]!r} more than once; give each cell once")
    return wanted


#: A Dask scheduler's address: PROTOCOL://HOST[:PORT] (tcp, tls, ws, wss, ucx, inproc) or HOST:PORT.
_ADDRESS = re.compile(r"^((tcp|tls|ws|wss|ucx|inproc)://\S+|[^\s:/]+:\d{1,5})$")


def check_choices(args: argparse.Namespace) -> None:
    """Refuse an empty or contradictory choice before the folder is made (see :func:`chosen_cells`)."""
    from icubwords_lib.experiments.protocol import reading_ids

    if args.cells is not None:
        chosen_cells(args.cells, reading_ids())
    if args.scheduler is not None:
        if not _ADDRESS.match(args.scheduler):
            raise InputError(
                f"--scheduler {args.scheduler!r} is not a Dask scheduler address; give tcp://HOST:PORT "
                "(or leave --scheduler out to run on local worker processes)"
            )
        if args.workers is not None:
            raise InputError(
                "--workers sets local worker processes, and --scheduler runs the tasks on the cluster's "
                "workers; give one of them"
            )


def _folder(text: str) -> Path:
    """An output folder: any non-empty path."""
    if not text.strip():
        raise argparse.ArgumentTypeError(f"{text!r} is not a folder name; give a non-empty path")
    return Path(text)


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``sweep`` command."""
    s = sub.add_parser(
        "sweep", help="run the grid of readings of the protocol", description=cmd_sweep.__doc__
    )
    s.add_argument("--out", type=_folder, required=True, help="output folder")
    s.add_argument(
        "--trials", type=positive_int, default=12, help="runs per condition per controller (default 12)"
    )
    s.add_argument(
        "--workers",
        type=checked_int(check_workers),
        default=None,
        help="local worker processes (default: CPUs; not with --scheduler)",
    )
    s.add_argument(
        "--scheduler", default=None, help="address of a Dask scheduler (tcp://HOST:PORT): run the tasks there"
    )
    s.add_argument(
        "--replications", type=positive_int, default=10, help="controllers per training (default 10)"
    )
    s.add_argument("--max-epochs", type=positive_int, default=None, help="training cap (default: 100,000)")
    s.add_argument(
        "--recipe",
        choices=RECIPES,
        default="default",
        help="training recipe of every cell (default: the default; docs/training_decisions.md)",
    )
    s.add_argument("--cells", default=None, help="comma-separated cell ids (default: the whole grid)")
    s.add_argument(
        "--force",
        action="store_true",
        help="recompute files made with other settings, and replace a finished sweep",
    )
    s.add_argument("--no-progress", action="store_true", help="no progress bars")
    s.set_defaults(func=cmd_sweep, check=check_choices, writes=lambda args: [args.out])
