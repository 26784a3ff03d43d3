"""Bit-identity check for speed work: save, or compare against, every number the world and the eye give.

For each preset object, fixation mode and eye renderer this records the scripted trial's arrays
(sensors, the object's pose and velocities, targets, object_whole) and, on every cycle, the
analytic eye's frame (mask, picture, centroid, base point, roundness) and the drawn one. Run
``--save FILE`` on the code before a change and ``--check FILE`` after it: any array that
differs in any bit is named and the exit status is 1.

    python benchmarks/eye_snapshot.py --save /tmp/before.npz
    python benchmarks/eye_snapshot.py --check /tmp/before.npz
"""

from __future__ import annotations

import argparse
import dataclasses
import sys

import numpy as np

from icubwords_lib.sim.objects import OBJECT_NAMES
from icubwords_lib.sim.recording import scripted_targets
from icubwords_lib.sim.vision import EYE_RENDERERS, FIXATION_MODES, EyeFrame
from icubwords_lib.sim.world import DEFAULT_SETTINGS, World


def _frame_arrays(prefix: str, frame: EyeFrame) -> dict[str, np.ndarray]:
    """The arrays of one eye frame, keyed ``prefix/...`` (None becomes an empty array)."""

    def arr(value: object) -> np.ndarray:
        return np.zeros(0) if value is None else np.asarray(value)

    return {
        f"{prefix}/mask": frame.mask,
        f"{prefix}/rgb": frame.rgb,
        f"{prefix}/centroid": arr(frame.centroid_px),
        f"{prefix}/base": arr(frame.base_px),
        f"{prefix}/roundness": np.asarray(frame.roundness),
        f"{prefix}/whole": np.asarray(frame.whole),
    }


def snapshot() -> dict[str, np.ndarray]:
    """Every recorded array, keyed ``object/fixation/renderer/cycle/field``."""
    out: dict[str, np.ndarray] = {}
    script = scripted_targets()
    for name in OBJECT_NAMES:
        for fixation in FIXATION_MODES:
            for renderer in EYE_RENDERERS:
                settings = dataclasses.replace(DEFAULT_SETTINGS, eye_renderer=renderer, fixation=fixation)
                key = f"{name}/{fixation}/{renderer}"
                readings = []
                with World(name, settings=settings) as w:
                    reading = w.reset()
                    lo, hi = w.shoulder_limits
                    for k in range(len(script)):
                        readings.append(reading)
                        out.update(_frame_arrays(f"{key}/{k}/analytic", w.analytic_eye_frame()))
                        if renderer == "tinyrenderer" and fixation == "centroid":
                            out.update(_frame_arrays(f"{key}/{k}/drawn", w.rendered_eye_frame()))
                        if k < len(script) - 1:
                            reading = w.step((script[k] - lo) / (hi - lo))
                for field in ("sensors", "object_xyz", "object_quat", "object_velocity"):
                    out[f"{key}/{field}"] = np.array([getattr(r, field) for r in readings])
                out[f"{key}/angular"] = np.array([r.object_angular_velocity for r in readings])
                out[f"{key}/whole"] = np.array([r.object_whole for r in readings])
                out[f"{key}/offset"] = np.array(
                    [r.image_centre_offset_px or (np.nan, np.nan) for r in readings]
                )
    return out


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    """True when ``a`` and ``b`` have the same dtype, shape and values (NaN equal to NaN)."""
    return a.dtype == b.dtype and np.array_equal(a, b, equal_nan=a.dtype.kind == "f")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    group = parser.add_mutually_exclusive_group(required=True)
    group.add_argument("--save", metavar="FILE")
    group.add_argument("--check", metavar="FILE")
    args = parser.parse_args()
    now = snapshot()
    if args.save:
        np.savez_compressed(args.save, **now)
        print(f"saved {len(now)} arrays to {args.save}")
        return 0
    with np.load(args.check, allow_pickle=False) as ref:
        keys = set(ref.files)
        differ = sorted(k for k in keys & now.keys() if not _same(ref[k], now[k]))
    missing = sorted(keys ^ now.keys())
    for k in differ[:20]:
        print("differs:", k)
    for k in missing[:20]:
        print("in one only:", k)
    print(f"{len(keys & now.keys())} arrays compared: {len(differ)} differ, {len(missing)} in one only")
    return 1 if differ or missing else 0


if __name__ == "__main__":
    sys.exit(main())
