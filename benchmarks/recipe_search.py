"""Reproduce the recipe table of ``docs/training_decisions.md`` on the real training set.

For each candidate (loss, feedback gradient, gradient rule, learning rate, momentum) it trains
``--replications`` controllers (seed 0, replication i from ``default_rng([0, i])``)
for ``--epochs`` epochs *without stopping*, and records per replication the first epoch
with E < 0.001 (the paper's rule), the first epoch with every output within 0.1 of its
target ("fit"), and SSE / max |err| at the end. All candidates sharing a loss and a
feedback-gradient setting are trained as one batch (learning rate and momentum per
replication). Takes about 15 minutes on one core.

Usage: ``python benchmarks/recipe_search.py [--data figures/training_set.npz] [--epochs 40000]``
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from icubwords_lib.learning.bptt import ClosedLoopSpec, momentum_step  # noqa: E402
from icubwords_lib.learning.bptt_batched import BatchedBPTT, fuse_params  # noqa: E402
from icubwords_lib.learning.files import load_training_set  # noqa: E402
from icubwords_lib.learning.training import initial_params  # noqa: E402

#: Rows of the table: (label, loss, feedback gradient, gradient rule, [(learning rate, momentum), ...]).
#: Gradient rule: "plain" (Eq. 4 as printed), "norm" (g / ||g||), or a number c (g min(1, c / ||g||)).
CANDIDATES = (
    ("printed; (a) stop on fit; (b) lr", "squared", True, "plain", [(0.2, 0.3), (0.02, 0.3), (0.002, 0.3)]),
    ("(c) momentum 0.9", "squared", True, "plain", [(0.002, 0.9)]),
    ("(b) no feedback gradient", "squared", False, "plain", [(0.2, 0.3), (0.02, 0.3), (0.002, 0.3)]),
    ("(c) momentum 0.9", "squared", False, "plain", [(0.002, 0.9), (0.02, 0.9)]),
    ("(d) normalised gradient", "squared", False, "norm", [(0.03, 0.3)]),
    ("(d) clipped gradient", "squared", False, 10.0, [(0.004, 0.3), (0.02, 0.3)]),
    ("cross-entropy delta", "cross_entropy", True, "plain", [(0.005, 0.3), (0.002, 0.3)]),
    (
        "cross-entropy delta",
        "cross_entropy",
        False,
        "plain",
        [(0.2, 0.3), (0.02, 0.3), (0.004, 0.3), (0.002, 0.3)],
    ),
    ("cross-entropy, normalised", "cross_entropy", False, "norm", [(0.03, 0.3)]),
    ("cross-entropy, clipped", "cross_entropy", True, 10.0, [(0.004, 0.3)]),
    ("cross-entropy, clipped", "cross_entropy", False, 10.0, [(0.002, 0.3), (0.004, 0.3)]),
)


def run_group(s_star, label, loss, feedback, rule, configs, n_rep, n_epochs, tol=0.1, thr=0.001):
    """Train every (lr, momentum) of one row for n_epochs without stopping; print one table row each."""
    n_c = len(configs)
    w_h, w_y = fuse_params(initial_params(n_rep, 0))
    w_h, w_y = np.tile(w_h, (n_c, 1, 1)), np.tile(w_y, (n_c, 1, 1))
    lr = np.repeat([c[0] for c in configs], n_rep)[:, None, None]
    mom = np.repeat([c[1] for c in configs], n_rep)[:, None, None]
    # the loop of the search as it was run (docs/training_decisions.md): the word at every step
    loop = ClosedLoopSpec(
        normalisation="sum",
        feedback_gradient=feedback,
        word_after_start="recorded",
        loss=loss,
        mix_start_word=False,
    )
    engine = BatchedBPTT(s_star, n_c * n_rep, loop)
    v_h, v_y = np.zeros_like(w_h), np.zeros_like(w_y)
    first_fit = np.full(n_c * n_rep, -1)
    first_e = np.full(n_c * n_rep, -1)
    max_at_e = np.full(n_c * n_rep, np.nan)
    with np.errstate(over="ignore"):
        for epoch in range(n_epochs + 1):
            m, g_h, g_y = engine.run(w_h, w_y, with_loss=False)
            new = (first_fit < 0) & (m.max_abs < tol)
            first_fit[new] = epoch
            new = (first_e < 0) & (m.E < thr)
            first_e[new], max_at_e[new] = epoch, m.max_abs[new]
            if epoch == n_epochs:
                break
            if rule != "plain":
                norm = np.sqrt(np.einsum("rij,rij->r", g_h, g_h) + np.einsum("rij,rij->r", g_y, g_y))
                norm = np.maximum(norm, 1e-300)
                scale = 1.0 / norm if rule == "norm" else np.minimum(1.0, rule / norm)
                g_h, g_y = g_h * scale[:, None, None], g_y * scale[:, None, None]
            momentum_step(w_h, v_h, g_h, lr, mom)  # Eq. 4
            momentum_step(w_y, v_y, g_y, lr, mom)
    for i, (eta, alpha) in enumerate(configs):
        sl = slice(i * n_rep, (i + 1) * n_rep)
        max_e = f"{np.nanmax(max_at_e[sl]):.2f}" if np.isfinite(max_at_e[sl]).any() else "-"
        fe = ", ".join("-" if v < 0 else str(int(v)) for v in first_e[sl])
        ff = ", ".join("-" if v < 0 else str(int(v)) for v in first_fit[sl])
        fb = "yes" if feedback else "no"
        n_fit = int((first_fit[sl] >= 0).sum())
        sse = f"{m.sse[sl].min():.2f}-{m.sse[sl].max():.2f}"
        mx = f"{m.max_abs[sl].min():.2f}-{m.max_abs[sl].max():.2f}"
        print(
            f"| {label} | {loss} | {fb} | {rule} | {eta:g} | {alpha:g} | {fe} | {max_e} "
            f"| {ff} | {n_fit}/{n_rep} | {sse} | {mx} |",
            flush=True,
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", default="figures/training_set.npz")
    ap.add_argument("--epochs", type=int, default=40_000)
    ap.add_argument("--replications", type=int, default=10)
    ap.add_argument(
        "--only", default=None, metavar="TEXT", help="only the candidates whose label contains TEXT"
    )
    ap.add_argument("--lr", type=float, default=None, help="only this learning rate")
    args = ap.parse_args()
    s_star = load_training_set(args.data)
    print(
        "| candidate | loss | feedback grad | gradient | lr | momentum "
        "| first epoch with E < 0.001, per replication | largest max err at that epoch "
        "| first epoch with every output within 0.1 | fit | SSE at end | max err at end |"
    )
    print("|" + "---|" * 12)
    t0 = time.perf_counter()
    for label, loss, feedback, rule, configs in CANDIDATES:
        if args.only is not None and args.only not in label:
            continue
        if args.lr is not None:
            configs = [c for c in configs if c[0] == args.lr]
            if not configs:
                continue
        run_group(s_star, label, loss, feedback, rule, configs, args.replications, args.epochs)
    print(f"({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
