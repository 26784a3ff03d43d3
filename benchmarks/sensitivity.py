"""How far each score of a reading moves when the training set moves by one ulp, or the seed changes.

Trains the reading's controllers again and runs its open-loop protocol (the sweep's cell: 10
controllers, ``--trials`` runs per condition and controller) for each variant:

* ``ulp+1``: the training set moved by one ulp (``learning.files.moved_one_ulp``), the size of
  the difference another CPU's recording makes (``../shared/GUIDE.md`` section 6), seed 0;
* ``seed S``: another seed (other initial weights, other trial jitter), the training set as
  recorded.

and prints, score by score, the reference (the same reading with the recorded set and seed 0)
with its 95 % interval over controllers, each variant's value, and whether the variant's value
lies outside the reference's interval or their intervals do not overlap. The aim: no conclusion
moves by more than its own interval. Each variant is a sweep folder under
``--out``, restartable. About 4 minutes per variant for a reading without word-less copies on
2 workers; a word-less reading trains far longer::

    python benchmarks/sensitivity.py --reading desk-given-noise0-zero --out runs/sensitivity [--seeds 1 2]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from icubwords_lib.base.fileio import read_npz
from icubwords_lib.experiments.protocol import PaperReading, reading_ids
from icubwords_lib.findings.scores import interval_names
from icubwords_lib.findings.sweep import SweepSettings
from icubwords_lib.learning.files import moved_one_ulp
from icubwords_lib.learning.training import RECIPES
from icubwords_lib.runs.sweep_runner import run_sweep, start_from_training_set


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reading", choices=reading_ids(), default="desk-given-noise0-zero", metavar="ID")
    parser.add_argument("--out", type=Path, default=Path("runs/sensitivity"))
    parser.add_argument("--seeds", type=int, nargs="*", default=[1, 2])
    parser.add_argument("--trials", type=int, default=6, help="runs per condition and controller (default 6)")
    parser.add_argument("--recipe", choices=RECIPES, default="default")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    reading = PaperReading.from_id(args.reading)

    def cell(name: str, seed: int, ulp: bool):
        out = args.out / args.reading / name
        settings = SweepSettings(trials=args.trials, seed=seed, recipe=args.recipe)
        if ulp:  # the reference's recorded training set, moved by one ulp (the reference runs first)
            recorded = read_npz(
                args.out / args.reading / "reference" / "record" / f"{reading.fixation}.npz", "sweep"
            )
            start_from_training_set(out, reading.fixation, moved_one_ulp(recorded["training_set"], 1))
        result = run_sweep(out, [reading], settings, workers=args.workers, progress=False, log=lambda s: None)
        print(f"  {name}: done ({result.wall_seconds:.0f} s)", flush=True)
        return result.cells[0]

    print(f"{args.reading}, recipe {args.recipe}, {args.trials} runs per condition and controller")
    reference = cell("reference", 0, False)
    variants = {"ulp+1": cell("ulp+1", 0, True)}
    for s in args.seeds:
        variants[f"seed {s}"] = cell(f"seed{s}", s, False)

    print(f"\n{'score':<36} {'reference [95 %]':>22} " + " ".join(f"{n:>14}" for n in variants))
    moved = []
    for name in interval_names():
        ref = reference.intervals[name]
        row = f"{name:<36} {ref.text(3):>22} "
        for vname, c in variants.items():
            v = c.intervals[name]
            outside = not ref.contains(v.value)
            apart = not ref.overlaps(v)
            mark = "!!" if apart else ("!" if outside else "")
            row += f"{v.value:>12.3f}{mark:<2} "
            if apart:
                moved.append(f"{name} ({vname})")
        print(row)
    print("\n! value outside the reference's interval; !! intervals that do not overlap (a different result)")
    print("moved by more than its interval:", ", ".join(moved) or "none")
    return 0


if __name__ == "__main__":
    sys.exit(main())
