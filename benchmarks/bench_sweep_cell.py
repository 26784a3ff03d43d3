"""Benchmark: one sweep cell from scratch (record, train 10 controllers, every open-loop run), timed.

Runs ``sweep`` for one reading into a fresh temporary folder (default: the paper's reading with
desk fixation, ``desk-given-noise0-zero``) and prints the wall time of the whole cell and the worker
seconds of its training and of its runs, with the analytic eye (the default) and, in the same run,
with the eye drawn by TinyRenderer (the reading's world with ``eye_renderer="tinyrenderer"``; the
training set and the controllers are then the drawn eye's). Target: at most 90 s on
this 2-core machine with 12 runs per condition and the analytic eye. It also prints how a sweep
of many cells spreads over a cluster: the worker time per cell and
the wall time for N cells on W workers when the work divides evenly.

    python benchmarks/bench_sweep_cell.py [--cell ID] [--trials N] [--workers N]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import dataclasses  # noqa: E402

from icubwords_lib.base.checks import check_workers  # noqa: E402
from icubwords_lib.experiments.protocol import PaperReading  # noqa: E402
from icubwords_lib.findings.sweep import SweepSettings  # noqa: E402
from icubwords_lib.runs.sweep_runner import run_sweep  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cell", default="desk-given-noise0-zero")
    parser.add_argument("--trials", type=int, default=SweepSettings().trials)
    parser.add_argument("--workers", type=int, default=None)
    args = parser.parse_args()
    workers = check_workers(args.workers)
    reading = PaperReading.from_id(args.cell)
    settings = SweepSettings(trials=args.trials)
    own_world = PaperReading.world
    print(f"cell {args.cell}: {settings.trials} runs per condition per controller, {workers} workers")
    for eye in ("analytic", "tinyrenderer"):
        # the reading's world with this eye (the workers are forked, so they see it too)
        PaperReading.world = lambda self, eye=eye: dataclasses.replace(own_world(self), eye_renderer=eye)
        try:
            with tempfile.TemporaryDirectory() as out:
                t0 = time.perf_counter()
                result = run_sweep(
                    out, [reading], settings, workers=workers, progress=False, log=lambda s: None
                )
                wall = time.perf_counter() - t0
        finally:
            PaperReading.world = own_world
        cell = result.cells[0]
        cpu = cell.train_seconds + cell.test_seconds
        target = " (target 90 s)" if eye == "analytic" else ""
        print(f"  {eye}: wall time {wall:7.1f} s{target}")
        print(f"    training (worker)   {cell.train_seconds:7.1f} s  ({sum(cell.converged)}/10 fit)")
        print(f"    open-loop runs (wkr){cell.test_seconds:7.1f} s")
        for n, w in ((24, 2), (200, 2), (200, 32), (200, 128)):
            print(f"    {n} cells on {w:3d} workers: about {n * cpu / w / 60:6.1f} min (evenly divided)")


if __name__ == "__main__":
    main()
