"""Benchmark: wall time of one 30-cycle scripted trial, vision included, on one core, for both eyes.

Prints, in one run, the median and best of N trials per object (a fresh pybullet client each,
as in every experiment) with the eye drawn by TinyRenderer and with the analytic eye
(``WorldSettings.eye_renderer``) side by side, the speed-up over real time (a trial is 15 s of
simulated time), and the median over the six objects (the training objects and the probes) of
each. The two eyes' trials alternate so that a change in the machine's load hits both alike.
Target: at most 0.060 s per trial with the analytic eye.

    python benchmarks/bench_world.py [--repeats N]
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

from icubwords_lib.sim.objects import PROBE_OBJECTS, TRAINING_OBJECTS  # noqa: E402
from icubwords_lib.sim.recording import run_trial  # noqa: E402
from icubwords_lib.sim.vision import EYE_RENDERERS  # noqa: E402
from icubwords_lib.sim.world import DEFAULT_SETTINGS  # noqa: E402

#: The analytic eye's target (s per trial, median over the six objects).
TARGET_S = 0.060


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=10)
    args = parser.parse_args()
    worlds = {r: dataclasses.replace(DEFAULT_SETTINGS, eye_renderer=r) for r in EYE_RENDERERS}
    for world in worlds.values():
        run_trial("sphere", settings=world)  # warm-up: builds the cached reduced URDF
    simulated = 30 * DEFAULT_SETTINGS.cycle
    print(f"one 30-cycle trial ({simulated:.0f} s simulated), {args.repeats} repeats each, one core")
    print(f"{'eye:':18s}" + "".join(f"{r:>30s}" for r in EYE_RENDERERS))
    print(f"{'object':18s}" + f"{'median s':>12s}{'best s':>9s}{'x real':>9s}" * len(EYE_RENDERERS))
    medians: dict[str, list[float]] = {r: [] for r in EYE_RENDERERS}
    for name in (*TRAINING_OBJECTS, *PROBE_OBJECTS):
        times: dict[str, list[float]] = {r: [] for r in EYE_RENDERERS}
        for _ in range(args.repeats):
            for renderer, world in worlds.items():
                t0 = time.perf_counter()
                run_trial(name, settings=world)
                times[renderer].append(time.perf_counter() - t0)
        line = f"{name:18s}"
        for renderer in EYE_RENDERERS:
            med = statistics.median(times[renderer])
            medians[renderer].append(med)
            line += f"{med:12.3f}{min(times[renderer]):9.3f}{simulated / med:9.0f}"
        print(line)
    overall = {r: statistics.median(m) for r, m in medians.items()}
    print(
        "median over the six objects: "
        + ", ".join(f"{r} {s:.3f} s ({simulated / s:.0f}x real time)" for r, s in overall.items())
        + f"; target for the analytic eye <= {TARGET_S:.3f} s"
    )


if __name__ == "__main__":
    main()
