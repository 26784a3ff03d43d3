"""How far the trainings of notebooks 02 and 05 move under a one-ulp change; whether their statements hold.

The notebooks print robust statements (``course.live_training_claims``, ``printed_recipe_claims``,
``variant_claims``) under tables whose numbers vary from machine to machine. This script trains
what the notebooks train on the committed training set and on six one-ulp moves of it (all
values up, all down, and three random mixes of up, down and unchanged, seeds 1-3), prints the
range of the numbers behind each statement and the statements themselves, and exits 1 if a
statement changes. About 4 minutes on one core::

    python benchmarks/notebook_claims.py [--data figures/training_set.npz]
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from icubwords_lib import course
from icubwords_lib.learning.files import load_training_set, moved_one_ulp
from icubwords_lib.learning.training import TrainingSettings, train_replications


def moves(ts: np.ndarray) -> dict[str, np.ndarray]:
    """The committed set and six one-ulp moves of it."""
    out = {"committed": ts, "+1 ulp": moved_one_ulp(ts, 1), "-1 ulp": moved_one_ulp(ts, -1)}
    up, down = moved_one_ulp(ts, 1), moved_one_ulp(ts, -1)
    for seed in (1, 2, 3):
        pick = np.random.default_rng(seed).integers(-1, 2, ts.shape)
        out[f"mixed {seed}"] = np.where(pick > 0, up, np.where(pick < 0, down, ts))
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", default="figures/training_set.npz")
    args = parser.parse_args()
    ts0 = load_training_set(args.data)
    texts: dict[str, list[str]] = {}
    variants = {
        "paper's words": lambda ts: ts,
        "moves / stays put": lambda ts: course.relabel(ts, (0, 0, 2)),
        "without touch": lambda ts: course.zero_unit(ts, "touch"),
    }
    for name, ts in moves(ts0).items():
        live = train_replications(ts, 1, 0, TrainingSettings(), max_epochs=course.ch02_network.LIVE_EPOCHS)
        printed = course.train_printed(ts)
        rows = printed.summary_rows()
        stopped = [r for r in rows if r.converged]
        parts = [course.live_training_claims(live), course.printed_recipe_claims(printed)]
        line = (
            f"{name:<10} live end: SSE {live.curve_sse[-1, 0]:.3f}, E {live.curve_E[-1, 0]:.2e}, "
            f"max err {live.curve_max_abs[-1, 0]:.3f} | printed: {len(stopped)} of {len(rows)} stopped, "
            f"smallest max err of those {min((r.max_abs_error for r in stopped), default=float('nan')):.4f}"
        )
        for vname, make in variants.items():
            data = make(ts)
            result = course.train_variant(data, 2)
            err = course.unit_error_array(result, data)
            parts.append(course.variant_claims(result, data))
            line += f" | {vname}: touch {err[:, 3].min():.3f}-{err[:, 3].max():.3f}, any {err.max():.3f}"
        for hidden in (4, 20):
            result = course.train_variant(ts, 2, n_hidden=hidden)
            err = course.unit_error_array(result, ts)
            parts.append(course.variant_claims(result, ts))
            line += f" | {hidden} hidden: touch {err[:, 3].min():.3f}-{err[:, 3].max():.3f}"
        print(line, flush=True)
        texts[name] = parts
    reference = texts["committed"]
    changed = [name for name, parts in texts.items() if parts != reference]
    print("\nstatements on the committed set:\n" + "\n".join(reference))
    print("\nstatements that changed under a move:", ", ".join(changed) or "none")
    return 1 if changed else 0


if __name__ == "__main__":
    sys.exit(main())
