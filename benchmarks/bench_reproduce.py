"""Benchmark: a full ``reproduce`` from an empty folder, with the analytic eye and with TinyRenderer's.

Runs :func:`icubwords_lib.runs.pipeline.reproduce` of the default reading (10 controllers, the 4 x
100-trial battery, the probes, the cue-conflict test) into a fresh temporary folder, first with the
analytic eye (the default) and then, in the same run, with the eye drawn by TinyRenderer, and prints
the wall time of each stage and of the whole. Target (issue 21): at most 240 s on this 2-core
machine with the analytic eye. Takes about 10 minutes in all.

    python benchmarks/bench_reproduce.py [--workers N] [--replications N]
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
import time

from icubwords_lib.base.checks import check_workers
from icubwords_lib.experiments.reproduce_settings import ReproduceSettings
from icubwords_lib.runs.pipeline import reproduce

#: The analytic eye's target for the whole run (s).
TARGET_S = 240.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--replications", type=int, default=10)
    args = parser.parse_args()
    workers = check_workers(args.workers)
    base = ReproduceSettings(replications=args.replications)
    print(f"reproduce {base.describe()}, {workers} workers, from an empty folder")
    for eye in ("analytic", "tinyrenderer"):
        settings = dataclasses.replace(base, world=dataclasses.replace(base.world, eye_renderer=eye))
        with tempfile.TemporaryDirectory() as out:
            t0 = time.perf_counter()
            results = reproduce(out, settings, workers=workers, show_progress=False, log=lambda s: None)
            wall = time.perf_counter() - t0
        stages = ", ".join(f"{k} {v:.0f}" for k, v in results.timings.items() if k != "total")
        target = f" (target <= {TARGET_S:.0f} s)" if eye == "analytic" else ""
        print(f"  {eye:12s} {wall:6.1f} s{target}; stages (s): {stages}")


if __name__ == "__main__":
    main()
