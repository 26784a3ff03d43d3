"""Benchmark: the open-loop battery, 4 conditions x 100 trials x 10 controllers, on this machine.

Runs the battery with the first ``--n-controllers`` (10) controllers of a finished reproduction
(default ``figures/controllers.npz``), in the default world with the analytic eye and again with
the eye drawn by TinyRenderer, in one run, and prints for each the wall time, trials per second
and, when fewer trials than 100 are run, the time extrapolated to the full battery.
Target (issue 21): at most 120 s on 2 workers with the analytic eye.

    python benchmarks/bench_battery.py [--controllers FILE] [--trials N] [--workers N]
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import dataclasses  # noqa: E402

from icubwords_lib.base.checks import check_workers  # noqa: E402
from icubwords_lib.experiments.battery import CONDITIONS, BatterySettings, run_battery  # noqa: E402
from icubwords_lib.learning.files import load_controller_list  # noqa: E402
from icubwords_lib.sim.world import DEFAULT_SETTINGS  # noqa: E402

#: The analytic eye's target for the full battery on 2 workers (s).
TARGET_S = 120.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--controllers", type=Path, default=Path("figures/controllers.npz"))
    parser.add_argument("--trials", type=int, default=100)
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--n-controllers", type=int, default=10)
    args = parser.parse_args()
    workers = check_workers(args.workers)
    controllers = load_controller_list(args.controllers)[0][: args.n_controllers]
    n = len(CONDITIONS) * len(controllers) * args.trials
    full = len(CONDITIONS) * len(controllers) * 100
    print(
        f"{n} open-loop trials ({len(CONDITIONS)} conditions x {len(controllers)} controllers x "
        f"{args.trials}) on {workers} workers, default world ({DEFAULT_SETTINGS.fixation} fixation)"
    )
    for eye in ("analytic", "tinyrenderer"):
        world = dataclasses.replace(DEFAULT_SETTINGS, eye_renderer=eye)
        t0 = time.perf_counter()
        battery = run_battery(
            controllers, BatterySettings(trials=args.trials), workers=workers, settings=world
        )
        wall = time.perf_counter() - t0
        whole = wall if args.trials == 100 else full / (n / wall)
        what = "full battery" if args.trials == 100 else f"extrapolated to {full} trials"
        target = f" (target <= {TARGET_S:.0f} s)" if eye == "analytic" else ""
        print(f"  {eye:12s} {wall:6.1f} s, {n / wall:5.1f} trials/s; {what}: {whole:6.1f} s{target}")
        print(f"  {'':12s} mean success:", {c: round(float(battery.rates(c).mean()), 3) for c in CONDITIONS})


if __name__ == "__main__":
    main()
