"""Benchmark: wall time of one 30-cycle scripted trial, vision included, on one core.

Prints the median and best of N trials per object (fresh pybullet client each, as
in every experiment) and the speed-up over real time (a trial is 15 s of
simulated time). Target: at most 0.15 s per trial (100x real time); aim 0.075 s.

    python benchmarks/bench_world.py [--repeats N]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

from icubwords_lib.recording import run_trial  # noqa: E402
from icubwords_lib.world import DEFAULT_SETTINGS  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=10)
    args = parser.parse_args()
    run_trial("sphere")  # warm-up: builds the cached reduced URDF
    simulated = 30 * DEFAULT_SETTINGS.cycle
    print(f"one 30-cycle trial ({simulated:.0f} s simulated), {args.repeats} repeats each, one core")
    print(f"{'object':18s} {'median s':>9s} {'best s':>8s} {'x real time':>12s}")
    medians = []
    for name in ("sphere", "box", "cylinder", "rolling-cylinder", "sliding-cylinder", "fixed-box"):
        times = []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            run_trial(name)
            times.append(time.perf_counter() - t0)
        med = statistics.median(times)
        medians.append(med)
        print(f"{name:18s} {med:9.3f} {min(times):8.3f} {simulated / med:12.0f}")
    overall = statistics.median(medians)
    print(
        f"overall median {overall:.3f} s per trial = {simulated / overall:.0f}x real time "
        f"(target <= 0.150 s, aim 0.075 s)"
    )


if __name__ == "__main__":
    main()
