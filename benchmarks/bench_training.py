"""Training speed: replication-epochs per second on one core.

Prints, for the (6, 30, 8) training set (the real one if given with --data, else the
synthetic stand-in of the same shape):

* the vectorised trainer (:func:`icubwords_lib.learning.training.train_replications`), 10
  replications together, for the default recipe and for the printed one (the printed
  one also back-propagates through the fed-back output, 2 more NumPy calls per step);
* the straightforward reference: one replication at a time, a plain loop over epochs
  calling the readable :func:`icubwords_lib.learning.bptt.loss_and_training_direction` and Eq. 4
  (:func:`icubwords_lib.learning.bptt.momentum_step`), with
  the default recipe;
* their ratio.

Each figure is the best of ``--repeats`` timed blocks (the machine is a shared VM whose
speed varies by up to ~2x from one millisecond to the next), and the median is printed
beside it. Usage: ``python benchmarks/bench_training.py [--epochs 2000] [--data FILE]``.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS"):
    os.environ[_var] = "1"  # one core; must be set before numpy is imported

import argparse  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from icubwords_lib.learning import bptt  # noqa: E402
from icubwords_lib.learning.files import load_training_set  # noqa: E402
from icubwords_lib.learning.training import (  # noqa: E402
    TrainingSettings,
    initial_params,
    synthetic_training_set,
    train_replications,
)


def reference(s_star: np.ndarray, n_rep: int, n_epochs: int, settings: TrainingSettings) -> None:
    """One replication at a time, plain NumPy loop (readable BPTT, clipping, Eq. 4)."""
    lr, mom, clip = settings.learning_rate, settings.momentum, settings.clip_norm
    for r in range(n_rep):
        p = {k: v[r] for k, v in initial_params(n_rep, 0).items()}
        dw = {k: np.zeros_like(v) for k, v in p.items()}
        for _ in range(n_epochs):
            _, g = bptt.loss_and_training_direction(p, s_star, settings.closed_loop())
            if clip > 0:
                norm = np.sqrt(sum(np.sum(v**2) for v in g.values()))
                g = {k: v * min(1.0, clip / norm) for k, v in g.items()}
            for k in p:
                bptt.momentum_step(p[k], dw[k], g[k], lr, mom)


def timed(fn, repeats: int) -> tuple[float, float]:
    """(best, median) seconds of ``repeats`` calls."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times), float(np.median(times))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--epochs", type=int, default=2000, help="epochs per timed block (vectorised)")
    ap.add_argument("--ref-epochs", type=int, default=300, help="epochs per replication (reference)")
    ap.add_argument("--replications", type=int, default=10)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--data", default=None, help="training-set .npz (default: synthetic stand-in)")
    args = ap.parse_args()
    s_star = load_training_set(args.data) if args.data else synthetic_training_set()
    n_rep = args.replications
    source = f"file {args.data}" if args.data else "synthetic stand-in"
    print(f"training set {s_star.shape} ({source}), one core")

    recipes = {"default": TrainingSettings(), "printed": TrainingSettings.printed()}
    results = {}
    for name, settings in recipes.items():

        def vec(settings=settings) -> None:  # nobody stops early: every epoch counts R replications
            train_replications(
                s_star, n_rep, 0, settings, max_epochs=args.epochs - 1, stop="E", threshold=1e-300
            )

        vec()  # warm-up
        best, med = timed(vec, args.repeats)
        work = n_rep * args.epochs
        results[name] = (work / best, work / med)
        print(
            f"vectorised, {n_rep} replications together, {name} recipe: "
            f"{work / best:8.0f} rep-epochs/s (median {work / med:.0f})"
        )
    v_best, v_med = results["default"]

    ref_work = n_rep * args.ref_epochs
    r_best, r_med = timed(
        lambda: reference(s_star, n_rep, args.ref_epochs, recipes["default"]), max(1, args.repeats // 2)
    )
    print(
        f"reference, one replication at a time, default recipe: {ref_work / r_best:8.0f} rep-epochs/s "
        f"(median {ref_work / r_med:.0f})"
    )
    ratio_best, ratio_med = v_best / (ref_work / r_best), v_med / (ref_work / r_med)
    print(f"ratio vectorised / reference (default recipe): {ratio_best:.1f}x (medians {ratio_med:.1f}x)")
    for name, (best, med) in results.items():
        print(
            f"target >= 8000 rep-epochs/s, {name} recipe: {'met' if best >= 8000 else 'NOT met'} (best), "
            f"{'met' if med >= 8000 else 'NOT met'} (median)"
        )


if __name__ == "__main__":
    main()
