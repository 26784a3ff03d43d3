"""The cue-conflict test (``icubwords_lib.experiments.cue_conflict``) on the controllers of one sweep cell.

A sweep reading that ``reproduce --reading`` does not take (the variants of ``docs/eyes_open.md``)
has no cue-conflict stage; this runs the same test as that stage (every probe and training object,
every sensory unit read as 0 or as the behaviour twin's trace, one run per controller and swap) on
the controllers a sweep folder stored for the reading, and prints the scores with their 95 %
intervals over controllers and the unit that decides, per controller::

    python benchmarks/cue_conflict_of_sweep_cell.py figures/eyes_open \
        desk-wordless-noise0.1-roundnoise0.2-feedback
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from icubwords_lib.experiments.cue_conflict import (
    CueConflictSettings,
    cue_conflict_scores,
    cue_conflict_summary,
    run_cue_conflict,
)
from icubwords_lib.experiments.protocol import PaperReading
from icubwords_lib.learning.files import load_controller_list


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sweep", type=Path, help="a sweep folder (its train/ holds the controllers)")
    parser.add_argument("cell", help="the cell id, e.g. desk-wordless-noise0.1-roundnoise0.2-feedback")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    reading = PaperReading.from_id(args.cell)
    controllers, _ = load_controller_list(args.sweep / "train" / f"{reading.training_id}.npz")
    settings = CueConflictSettings(word_feedback=reading.noling_word == "feedback")
    result = run_cue_conflict(controllers, settings, reading.world(), workers=args.workers)
    scores = cue_conflict_scores(result)
    print(f"cue conflict of {args.cell}: {len(controllers)} controllers, one run per object, unit and donor")
    for name, iv in scores.items():
        print(f"  {name:38s} {iv.text()}")
    decides = [c["decides"] for c in cue_conflict_summary(result)["per_controller"]]
    counts = {u: sum(u in d for d in decides) for u in settings.units}
    print(
        "  deciding unit, controllers (ties count for each):",
        ", ".join(f"{u} {n}" for u, n in counts.items()),
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
