"""The ``train`` command: train R controllers on a recorded training set.

``python -m icubwords_lib train --data FILE [--replications N] [--seed S] [--recipe printed] --out DIR``
writes ``DIR/controllers.npz`` (see :func:`icubwords_lib.learning.files.save_controllers`)
and ``DIR/fig5_training.png`` (the paper's Figure 5 for this run), shows a tqdm
progress bar on stderr and prints one summary line per replication on stdout.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from icubwords_lib.base.checks import (
    MAX_EPOCHS,
    MAX_INPUT_NOISE,
    MAX_REPLICATIONS,
    check_input_noise,
    check_max_epochs,
    check_replications,
    check_seed,
)
from icubwords_lib.base.errors import InputError
from icubwords_lib.base.fileio import ensure_writable_dir
from icubwords_lib.base.tables import text_table
from icubwords_lib.cli.args import checked_float, checked_int, path_text, positive_float
from icubwords_lib.learning.bptt import NORMALISATIONS
from icubwords_lib.learning.files import load_training_set, save_controllers
from icubwords_lib.learning.network import MAX_HIDDEN, check_hidden
from icubwords_lib.learning.training import RECIPES, TrainingSettings, recipe, train_replications


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``train`` command."""
    p = subparsers.add_parser(
        "train",
        help="train controllers (BPTT, closed loop) on a training set",
        description="Train R controllers together on a training set (.npz with key 'training_set', "
        "shape (6, 30, 8), values in [0, 1]); each stops on its own, by default when every output is "
        "within 0.1 of its target (--recipe printed: when E < threshold, as printed in the paper).",
    )
    p.add_argument("--data", required=True, type=path_text, metavar="FILE", help="training-set .npz")
    p.add_argument(
        "--out",
        required=True,
        type=path_text,
        metavar="DIR",
        help="folder for controllers.npz and fig5_training.png",
    )
    p.add_argument(
        "--replications",
        type=checked_int(check_replications),
        default=10,
        metavar="N",
        help=f"replications (default 10, at most {MAX_REPLICATIONS})",
    )
    p.add_argument("--seed", type=checked_int(check_seed), default=0, metavar="S", help="seed (default 0)")
    p.add_argument(
        "--recipe",
        choices=RECIPES,
        default="default",
        help="'printed': the paper's recipe as printed (lr 0.2, squared error, stop at E < 0.001); "
        "'default': the measured change that fits; 'settled': the default with the best iterate kept, "
        "a plateau schedule and a word-less stop rule every replication can meet "
        "(docs/training_decisions.md)",
    )
    p.add_argument(
        "--max-epochs",
        type=checked_int(check_max_epochs),
        default=None,
        metavar="N",
        help=f"cap (default: the recipe's; at most {MAX_EPOCHS:,})",
    )
    p.add_argument(
        "--threshold",
        type=positive_float,
        default=None,
        metavar="E",
        help="E threshold of --recipe printed (default 0.001)",
    )
    p.add_argument(
        "--normalisation",
        choices=NORMALISATIONS,
        default=None,
        help="normalisation of E and the gradient (default: the documented decision)",
    )
    p.add_argument(
        "--learning-rate", type=positive_float, default=None, metavar="ETA", help="default: the recipe's"
    )
    p.add_argument(
        "--hidden",
        type=checked_int(check_hidden),
        default=None,
        metavar="H",
        help=f"hidden units (default 10, the paper's; at most {MAX_HIDDEN})",
    )
    p.add_argument(
        "--input-noise",
        type=checked_float(check_input_noise),
        default=None,
        metavar="SD",
        help="sd of Gaussian noise on the sensory inputs in training (default 0, as in the paper; "
        f"at most {MAX_INPUT_NOISE:g})",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument(
        "--force", action="store_true", help="replace the files of a folder that holds a reproduction run"
    )
    p.set_defaults(func=run, check=check_choices, writes=lambda args: [args.out])


def check_choices(args: argparse.Namespace) -> None:
    """Refuse a --threshold the recipe would ignore: only the printed recipe stops on E < threshold."""
    if args.threshold is not None and args.recipe != "printed":
        raise InputError(
            f"--threshold {args.threshold:g} is ignored by the default recipe, which stops when every "
            "output is within 0.1 of its target; give --recipe printed to stop on E < threshold"
        )


def run(args: argparse.Namespace) -> int:
    """Train, save, plot and print the summary; return 0."""
    from icubwords_lib.reports.plots_training import plot_figure5  # matplotlib only when needed

    s_star = load_training_set(args.data)
    from icubwords_lib.runs.run_folder import guard_run_files
    from icubwords_lib.runs.stages import STAGE_OUTPUTS

    guard_run_files(args.out, list(STAGE_OUTPUTS["train"]), "train", args.force)
    out = ensure_writable_dir(args.out)
    overrides: dict[str, object] = {}
    if args.max_epochs is not None:
        overrides["max_epochs"] = args.max_epochs
    if args.threshold is not None:
        overrides["threshold"] = args.threshold
    if args.normalisation is not None:
        overrides["normalisation"] = args.normalisation
    if args.learning_rate is not None:
        overrides["learning_rate"] = args.learning_rate
    if args.hidden is not None:
        overrides["n_hidden"] = args.hidden
    if args.input_noise is not None:
        overrides["input_noise"] = args.input_noise
    base = recipe(args.recipe)
    settings = TrainingSettings(**{**base.__dict__, **overrides})
    settings.validate()

    bar = None
    progress = None
    if not args.no_progress:
        from tqdm.auto import tqdm

        bar = tqdm(
            total=settings.max_epochs, unit="epoch", file=sys.stderr, dynamic_ncols=True, mininterval=0.5
        )

        def progress(epoch: int, e: np.ndarray, done: np.ndarray) -> None:
            bar.n = epoch
            bar.set_postfix_str(
                f"done {int(done.sum())}/{done.size} E " + " ".join(f"{v:.2g}" for v in e), refresh=False
            )
            bar.refresh()

    try:
        result = train_replications(
            s_star, args.replications, args.seed, settings, progress=progress, progress_every=200
        )
    finally:
        if bar is not None:
            bar.close()
    if not all(np.all(np.isfinite(v)) for v in result.params.values()):
        raise InputError(
            "training diverged (weights became NaN or infinite) with learning rate "
            f"{settings.learning_rate:g}; nothing was written; give a smaller --learning-rate"
        )
    ctrl = Path(out) / "controllers.npz"
    save_controllers(ctrl, result)
    fig = plot_figure5(result, Path(out) / "fig5_training.png")
    columns = [("rep", ">3"), ("epochs", ">8"), ("conv", ">6")]
    columns += [("E", ">11.3g"), ("SSE", ">11.3g"), ("MSE", ">11.3g"), ("max|err|", ">10.3g")]
    rows = [
        [r.index, r.epochs, "yes" if r.converged else "no", r.E, r.sse, r.mse, r.max_abs_error]
        for r in result.summary_rows()
    ]
    print(text_table(columns, rows))
    print(f"wrote {ctrl} and {fig}")
    return 0


__all__ = ["register", "run", "InputError"]
