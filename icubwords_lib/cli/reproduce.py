"""Command ``reproduce``: the whole pipeline, restartable, into a folder of its own.

A plain ``reproduce`` computes a new run in ``runs/full`` (``--quick``: ``runs/quick``) and
ends by saying whether it matches the committed reference run in ``figures/``
(:mod:`icubwords_lib.findings.compare`): bit-identical controllers and identical results, or
which numbers differ.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

from icubwords_lib.base.checks import check_replications, check_workers
from icubwords_lib.base.errors import InputError
from icubwords_lib.cli.args import checked_int, path_text
from icubwords_lib.experiments.protocol import PaperReading, reading_ids
from icubwords_lib.experiments.reproduce_settings import ReproduceSettings, results_settings
from icubwords_lib.findings.compare import compare_runs, reference_for
from icubwords_lib.runs.pipeline import reproduce, rewrite_report
from icubwords_lib.sim.vision import FIXATION_MODES
from icubwords_lib.sim.world import DEFAULT_SETTINGS

#: Where a run goes without --out: a folder of its own, never the committed figures/.
DEFAULT_OUT = {False: Path("runs/full"), True: Path("runs/quick")}


def cmd_reproduce(args: argparse.Namespace) -> int:
    """Record, train 10 replications, run the 4 x 100-trial battery, the meaning analysis and the
    probes; write every figure, results.json and REPRODUCTION.md into --out (default runs/full, or
    runs/quick), then compare with the committed run of the same reading in figures/. Finished
    stages are reused."""
    out = output_folder(args)
    if args.report_only:
        if args.quick or args.force or args.reading or args.fixation or args.replications:
            raise InputError(
                "--report-only recomputes nothing; it cannot be combined with --quick, "
                "--force, --reading, --fixation or --replications"
            )
        rewrite_report(out)
        print(
            f"rewrote {Path(out) / 'results.json'} and {Path(out) / 'REPRODUCTION.md'} "
            "from the stored results"
        )
        return 0
    if args.reading is not None:
        settings = ReproduceSettings.of_reading(PaperReading.from_id(args.reading))
    elif args.fixation is not None:
        base = results_settings(out, if_damaged=ReproduceSettings())
        settings = base.in_world(dataclasses.replace(base.world, fixation=args.fixation))
    else:
        settings = results_settings(out)  # the settings the folder was made with, else the default run
    if args.replications is not None:
        settings = dataclasses.replace(settings, replications=args.replications)
    if args.quick:
        settings = settings.reduced()
    t0 = time.perf_counter()
    results = reproduce(
        out, settings, workers=args.workers, force=args.force, show_progress=not args.no_progress
    )
    print(
        f"reproduction {'(QUICK) ' if args.quick else ''}written to {out} in "
        f"{time.perf_counter() - t0:.0f} s (stage times in results.json)"
    )
    print(
        f"analysis controller {results.meaning.analysis_controller}; probe labels: "
        + ", ".join(f"{k} {v.label}" for k, v in results.meaning.probes.items())
    )
    print(comparison_with_reference(out, settings))
    return 0


def output_folder(args: argparse.Namespace) -> Path:
    """The folder ``reproduce`` writes: --out, else the default of a full or quick run."""
    return args.out if args.out is not None else DEFAULT_OUT[args.quick]


def comparison_with_reference(out: Path, settings: ReproduceSettings) -> str:
    """Whether the run in ``out`` matches the committed run of its reading (one or a few lines)."""
    if settings.quick:
        return "a quick run is not compared with the committed full run"
    reference = reference_for(settings)
    if reference is None:
        return "no committed run of this reading to compare with"
    if Path(out).resolve() == reference.resolve():
        return f"{out} is the committed reference run itself; nothing to compare"
    return compare_runs(out, reference).text()


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``reproduce`` command."""
    r = sub.add_parser(
        "reproduce", help="run the whole reproduction (restartable)", description=cmd_reproduce.__doc__
    )
    r.add_argument(
        "--out",
        type=path_text,
        default=None,
        help=f"output folder (default: {DEFAULT_OUT[False]}, with --quick {DEFAULT_OUT[True]})",
    )
    r.add_argument(
        "--workers", type=checked_int(check_workers), default=None, help="worker processes (default: CPUs)"
    )
    r.add_argument(
        "--quick",
        action="store_true",
        help="reduced run (under a minute), marked QUICK in every output; never replaces a full run",
    )
    r.add_argument(
        "--force", action="store_true", help="recompute every stage (and let --quick replace a full run)"
    )
    world = r.add_mutually_exclusive_group()  # a reading fixes its own fixation
    world.add_argument(
        "--fixation",
        choices=FIXATION_MODES,
        default=None,
        help="the point the eye fixates (default: as in the folder's results.json, else "
        f"{DEFAULT_SETTINGS.fixation}; see docs/meaning.md)",
    )
    world.add_argument(
        "--reading",
        choices=reading_ids(),
        default=None,
        metavar="ID",
        help="run in one reading of the protocol, e.g. desk-given-noise0-zero: its fixation, eye camera, "
        "word input of no-word runs, word-less copies, noise and variant (docs/sweep.md, "
        "docs/eyes_open.md; ids: python -m icubwords_lib sweep --help); not with --fixation, since a "
        "reading has its own",
    )
    r.add_argument(
        "--replications",
        type=checked_int(check_replications),
        default=None,
        help="controllers to train (default: as in the folder's results.json, else 10, the paper's; "
        "the committed runs of figures/ use 30)",
    )
    r.add_argument(
        "--report-only",
        action="store_true",
        help="rewrite results.json and REPRODUCTION.md of a finished run from its stored results "
        "(nothing is recomputed: new intervals or judging reach committed runs without retraining)",
    )
    r.add_argument("--no-progress", action="store_true", help="no progress bars")
    r.set_defaults(func=cmd_reproduce, writes=lambda args: [output_folder(args)])
