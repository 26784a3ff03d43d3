"""Benchmark: the open-loop battery, 4 conditions x 100 trials x 10 controllers, on this machine.

Runs the battery with the controllers of a finished reproduction (default
``figures/controllers.npz``) and prints the wall time, trials per second and,
when fewer trials than 100 are run, the time extrapolated to the full battery.
Target: at most 5 minutes on 2 cores; aim 3.

    python benchmarks/bench_battery.py [--controllers FILE] [--trials N] [--workers N]
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

from icubwords_lib.experiments import CONDITIONS, BatterySettings, check_workers, run_battery  # noqa: E402
from icubwords_lib.training_files import load_controller_list  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--controllers", type=Path, default=Path("figures/controllers.npz"))
    parser.add_argument("--trials", type=int, default=100)
    parser.add_argument("--workers", type=int, default=None)
    args = parser.parse_args()
    workers = check_workers(args.workers)
    controllers, _ = load_controller_list(args.controllers)
    n = len(CONDITIONS) * len(controllers) * args.trials
    t0 = time.perf_counter()
    battery = run_battery(controllers, BatterySettings(trials=args.trials), workers=workers)
    wall = time.perf_counter() - t0
    full = len(CONDITIONS) * len(controllers) * 100
    print(
        f"{n} open-loop trials ({len(CONDITIONS)} conditions x {len(controllers)} controllers x "
        f"{args.trials}) with {workers} workers: {wall:.1f} s, {n / wall:.1f} trials/s"
    )
    if args.trials != 100:
        print(f"extrapolated to the full battery ({full} trials): {full / (n / wall) / 60:.1f} min")
    else:
        print(f"full battery: {wall / 60:.1f} min (target <= 5 min, aim 3)")
    print("mean success:", {c: round(float(battery.rates(c).mean()), 3) for c in CONDITIONS})


if __name__ == "__main__":
    main()
