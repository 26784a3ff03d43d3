"""Measurement: contact cycles and turn of lying-cylinder settings in the scripted reach.

Prints the four tables of ``docs/sliding_probe.md`` as Markdown rows: every setting tried for a
sliding probe that slides (at least 20 of 30 cycles of contact, turn below 0.35 rad). Each row is
one scripted trial (a fresh pybullet client); table 4 runs each candidate at the nine offsets of a
3 x 3 grid of +-5 mm. About 300 trials, under a minute on one core.

    python benchmarks/sliding_probe.py [--table N]
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import math

import numpy as np

from icubwords_lib.sim.objects import ObjectSpec, get_object
from icubwords_lib.sim.recording import run_trial
from icubwords_lib.sim.world import DEFAULT_SETTINGS, path_direction

BASE = get_object("sliding-cylinder")
#: The rolling probe's contact: lateral friction 0.8, rolling and spinning friction 0.002.
ROLLING_CONTACT = {"lateral_friction": 0.8, "rolling_friction": 2e-3, "spinning_friction": 2e-3}
CANDIDATES: tuple[dict[str, float], ...] = (
    {},
    {"spinning_friction": 0.02, "rolling_friction": 0.02},
    {"spinning_friction": 0.02, "rolling_friction": 0.01},
    {"spinning_friction": 0.05, "rolling_friction": 0.02},
    {"spinning_friction": 0.02, "rolling_friction": 0.01, "lateral_friction": 0.8},
    {"spinning_friction": 0.02, "rolling_friction": 0.01, "lateral_friction": 0.8, "mass": 0.5},
    {"spinning_friction": 0.02, "rolling_friction": 0.01, "lateral_friction": 0.8, "mass": 1.0},
    {"spinning_friction": 0.02, "rolling_friction": 0.02, "lateral_friction": 0.8},
    {"lateral_friction": 0.05},
    {"lateral_friction": 0.1},
    {"lateral_friction": 0.2},
    {"lateral_friction": 0.1, "spinning_friction": 0.02},
)


def measure(
    spec: ObjectSpec, offset: tuple[float, float] = (0.0, 0.0)
) -> tuple[int, float, float, float, float]:
    """(contact cycles, turn at the end (rad), largest turn (rad), largest axis turn (rad), distance
    moved (m)) in the scripted reach; the axis turn is the change of direction of the cylinder's axis."""
    t = run_trial(spec, offset=offset)
    x, y, z, w = (t.object_quat / np.linalg.norm(t.object_quat, axis=1, keepdims=True)).T
    axis = np.stack([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x**2 + y**2)], axis=1)  # local z
    axis_turn = np.arccos(np.clip(np.abs(axis @ axis[0]), 0.0, 1.0))
    return (
        t.contact_cycles,
        float(t.turn[-1]),
        float(t.turn.max()),
        float(axis_turn.max()),
        float(t.displacement[-1]),
    )


def grid(**values: tuple[float, ...]) -> list[dict[str, float]]:
    """Every combination of the given parameter values, as keyword dicts."""
    return [dict(zip(values, combo, strict=True)) for combo in itertools.product(*values.values())]


def table(number: int) -> None:
    """Print the rows of table ``number`` (1 to 4)."""
    if number == 1:  # a coarse grid, then a finer one around what kept contact (repeats left out)
        rows = grid(
            axis_angle_deg=(60, 70, 75, 80, 85, 90, 95, 100, 110),
            spinning_friction=(0.002, 0.02, 0.1),
            rolling_friction=(0.002, 0.02),
        )
        finer = grid(
            axis_angle_deg=(0, 85, 90, 95),
            spinning_friction=(0.002, 0.01, 0.02, 0.05),
            rolling_friction=(0.003, 0.005, 0.0075, 0.01, 0.02),
        )
        rows += [kw for kw in finer if kw not in rows]
    elif number == 2:
        rows = grid(
            mass=(0.1, 0.5, 1.0),
            lateral_friction=(0.3, 0.8),
            spinning_friction=(0.002, 0.02),
            rolling_friction=(0.002, 0.01),
        )
    if number in (1, 2):
        for kw in rows:
            c, end, top, axis, moved = measure(dataclasses.replace(BASE, **kw))
            values = " | ".join(f"{v:g}" for v in kw.values())
            print(f"| {values} | {c} | {end:.3f} | {top:.3f} | {axis:.3f} | {moved:.3f} |")
    elif number == 3:
        radial = path_direction(DEFAULT_SETTINGS) - math.pi / 2
        for angle, r in itertools.product((80, 85, 88, 90, 92, 95, 100), (-0.02, -0.01, 0.0, 0.01, 0.02)):
            spec = dataclasses.replace(BASE, axis_angle_deg=float(angle), **ROLLING_CONTACT)
            c, end, top, axis, moved = measure(spec, (r * math.cos(radial), r * math.sin(radial)))
            print(f"| {angle} | {r:+.2f} | {c} | {end:.3f} | {top:.3f} | {axis:.3f} | {moved:.3f} |")
    else:
        offsets = list(itertools.product((-0.005, 0.0, 0.005), repeat=2))
        for kw in CANDIDATES:
            rows3 = np.array([measure(dataclasses.replace(BASE, **kw), off)[:3] for off in offsets])
            name = ", ".join(f"{k} {v:g}" for k, v in kw.items()) or "none (today's probe)"
            print(
                f"| {name} | {rows3[:, 0].min():.0f} | {np.median(rows3[:, 0]):g} | {rows3[:, 1].max():.3f} "
                f"| {rows3[:, 2].max():.3f} | {np.median(rows3[:, 2]):.3f} |"
            )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--table", type=int, choices=(1, 2, 3, 4), help="only this table (default: all)")
    args = parser.parse_args()
    for number in (args.table,) if args.table else (1, 2, 3, 4):
        print(f"\ntable {number}")
        table(number)


if __name__ == "__main__":
    main()
