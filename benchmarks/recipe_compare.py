"""The table of "Training that settles" (docs/training_decisions.md): recipes side by side.

For each sweep folder given (one per recipe, the same cells, made with ``sweep --recipe NAME``),
prints per training: the replications that met the stop rule, the median epochs, the kept
controllers' SSE, the lowest SSE each replication reached (recorded every 10 epochs) and the SSE
of the iterate training ended on (the last recorded epoch before the stop, so that a kept best
iterate does not hide it) over that lowest SSE (condition (a') of the fourth candidate); and per
cell the distance, Ling, NoLing, the switch after contact and the probes with their 95 % intervals.
With ``--json DIR`` it also writes ``DIR/NAME/training.json`` (per replication) and copies
``sweep.json`` and ``sweep.md`` there (docs/measurements/recipes/)::

    python benchmarks/recipe_compare.py runs/default-sweep runs/settled-sse-schedule-sweep \
        [--json docs/measurements/recipes]
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

import numpy as np

from icubwords_lib.learning.files import load_controllers

SCORES = ("ling", "noling", "switch_after_contact", "probes")


def training_rows(folder: Path) -> dict[str, dict]:
    """Per training of a sweep folder: the per-replication numbers."""
    rows = {}
    for path in sorted((folder / "train").glob("*.npz")):
        res = load_controllers(path)
        ended = []
        lowest = []
        for r in range(res.n_replications):
            before = res.curve_epochs < res.epochs[r]  # the curve holds the kept value from the stop on
            curve = res.curve_sse[before, r]
            ended.append(float(curve[-1]) if curve.size else float(res.sse[r]))
            lowest.append(float(np.nanmin(res.curve_sse[:, r])))
        rows[path.stem] = {
            "recipe": res.settings.key(),
            "converged": [bool(c) for c in res.converged],
            "epochs": [int(e) for e in res.epochs],
            "kept_sse": [round(float(v), 4) for v in res.sse],
            "kept_max_abs": [round(float(v), 4) for v in res.max_abs],
            "lowest_recorded_sse": [round(v, 4) for v in lowest],
            "ended_sse": [round(v, 4) for v in ended],
        }
    return rows


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folders", type=Path, nargs="+")
    parser.add_argument("--json", type=Path, help="write training.json and the sweep files here, per recipe")
    args = parser.parse_args()
    for folder in args.folders:
        sweep = json.loads((folder / "sweep.json").read_text())
        name = sweep["settings"].get("recipe", "default")
        print(f"== {folder} (recipe {name})")
        rows = training_rows(folder)
        for tid, row in rows.items():
            ratio = np.median(np.array(row["ended_sse"]) / np.array(row["lowest_recorded_sse"]))
            print(
                f"  {tid}: fit {sum(row['converged'])}/{len(row['converged'])}, median epochs "
                f"{np.median(row['epochs']):,.0f}, "
                f"kept SSE {min(row['kept_sse']):.1f}-{max(row['kept_sse']):.1f}, "
                f"lowest {min(row['lowest_recorded_sse']):.1f}-{max(row['lowest_recorded_sse']):.1f}, "
                f"ended {min(row['ended_sse']):.1f}-{max(row['ended_sse']):.1f}, "
                f"median ended/lowest {ratio:.2f}"
            )
        for cell in sweep["cells"]:
            iv = cell["intervals"]
            parts = [
                f"{s} {iv[s]['value']:.2f} [{iv[s]['low']:.2f}, {iv[s]['high']:.2f}]"
                for s in ("distance", *SCORES)
            ]
            print(f"  {cell['id']}: " + ", ".join(parts))
        if args.json:
            dest = args.json / name
            dest.mkdir(parents=True, exist_ok=True)
            (dest / "training.json").write_text(json.dumps(rows, indent=1, sort_keys=True) + "\n")
            for f in ("sweep.json", "sweep.md"):
                shutil.copy(folder / f, dest / f)
    return 0


if __name__ == "__main__":
    sys.exit(main())
