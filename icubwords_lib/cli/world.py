"""Commands ``record`` and ``simulate``: the world and the training set."""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys

from icubwords_lib.base.errors import InputError
from icubwords_lib.base.fileio import ensure_writable_dir
from icubwords_lib.cli.args import checked_int, finite_float, path_text
from icubwords_lib.sim.objects import OBJECT_NAMES, TRAINING_OBJECTS, check_scale, get_object
from icubwords_lib.sim.recording import (
    MAX_CYCLES,
    MIN_CYCLES,
    N_CYCLES,
    check_cycles,
    record_training_set,
    run_trial,
    save_training_set,
)
from icubwords_lib.sim.vision import EYE_RENDERERS, FIXATION_MODES
from icubwords_lib.sim.world import DEFAULT_SETTINGS, NARROW_EYE, WHOLE_VIEW_EYE, WorldSettings, check_offset

CYCLES_RANGE = f"{MIN_CYCLES} to {MAX_CYCLES:,}"


def cmd_record(args: argparse.Namespace) -> int:
    """Record the training set (6, 30, 8) and draw Figures 3 and 4 into --out."""
    check_cycles(args.cycles)
    from icubwords_lib.runs.run_folder import guard_run_files
    from icubwords_lib.runs.stages import STAGE_OUTPUTS  # matplotlib only when needed

    guard_run_files(args.out, list(STAGE_OUTPUTS["record"]), "record", args.force)
    out = ensure_writable_dir(args.out)
    print(f"recording the scripted reach for {', '.join(TRAINING_OBJECTS)} ...", file=sys.stderr)
    training_set, trials = record_training_set(cycles=args.cycles)
    path = save_training_set(out / "training_set.npz", training_set)
    print(f"wrote {path}  shape {training_set.shape}")
    from icubwords_lib.reports import plots_world  # matplotlib only when needed

    if not args.no_figures:
        plots_world.figure4(trials, out / "fig4_sensors.png")
        print(f"wrote {out / 'fig4_sensors.png'}")
        pictured = [
            run_trial(name, cycles=args.cycles, frames=True, frame_cycles=plots_world.FIGURE3_CYCLES)
            for name in ("sphere", "box")
        ]
        plots_world.figure3(pictured, path=out / "fig3_reach_strip.png")
        print(f"wrote {out / 'fig3_reach_strip.png'}")
    for name, value, paper in plots_world.roundness_table(trials):
        print(f"roundness {name:9s} {value:.3f}  (paper {paper:.2f})")
    return 0


def cmd_simulate(args: argparse.Namespace) -> int:
    """Run one scripted 30-cycle trial and print its readings (a table, or JSON with --json)."""
    spec = get_object(args.object)
    offset = check_offset(args.offset)
    scale = check_scale(args.scale)
    cycles = check_cycles(args.cycles)
    world = simulated_world(args.fixation, args.camera, args.eye_renderer)
    trial = run_trial(
        spec, offset=(offset[0], offset[1]), scale=scale, cycles=cycles, gui=args.gui, settings=world
    )
    if args.json:
        print(json.dumps(trial.to_json()))
        return 0
    print(f"object {spec.name}  offset {offset.tolist()} m  scale {scale:g}  {world.fixation} fixation")
    print("   t(s)  shoulder  neck_pan  neck_tilt  touch  roundness   object x, y, z (m)")
    for k in range(cycles):
        s, xyz = trial.sensors[k], trial.object_xyz[k]
        print(
            f"{trial.t[k]:7.1f}  {s[0]:8.3f}  {s[1]:8.3f}  {s[2]:9.3f}  {int(s[3]):5d}  {s[4]:9.3f}   "
            f"{xyz[0]:.3f}, {xyz[1]:.3f}, {xyz[2]:.3f}"
        )
    return 0


#: The eye cameras ``simulate --camera`` offers: the one that sees every object whole, and the narrow one.
CAMERAS = {"whole": dict(WHOLE_VIEW_EYE), "narrow": dict(NARROW_EYE)}


def simulated_world(
    fixation: str | None, camera: str | None, eye_renderer: str | None = None
) -> WorldSettings:
    """The default world with ``fixation``, ``camera`` (a key of :data:`CAMERAS`) and ``eye_renderer``
    (one of :data:`icubwords_lib.sim.vision.EYE_RENDERERS`) where given."""
    changes: dict = {}
    if fixation is not None:
        changes["fixation"] = fixation
    if camera is not None:
        changes.update(CAMERAS[camera])
    if eye_renderer is not None:
        changes["eye_renderer"] = eye_renderer
    return dataclasses.replace(DEFAULT_SETTINGS, **changes)


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``record`` and ``simulate`` commands."""
    rec = sub.add_parser(
        "record", help="record the training set and draw Figures 3 and 4", description=cmd_record.__doc__
    )
    rec.add_argument(
        "--out", required=True, type=path_text, help="folder for training_set.npz and the figures"
    )
    rec.add_argument(
        "--cycles",
        type=checked_int(check_cycles),
        default=N_CYCLES,
        help=f"cycles per sequence (default 30; {CYCLES_RANGE})",
    )
    rec.add_argument("--no-figures", action="store_true", help="write only the training set")
    rec.add_argument(
        "--force", action="store_true", help="replace the files of a folder that holds a reproduction run"
    )
    rec.set_defaults(func=cmd_record, writes=lambda args: [args.out])

    sim = sub.add_parser("simulate", help="run one scripted trial", description=cmd_simulate.__doc__)
    sim.add_argument("--object", required=True, metavar="NAME", help=f"one of: {', '.join(OBJECT_NAMES)}")
    sim.add_argument(
        "--offset",
        nargs=2,
        type=finite_float,
        default=(0.0, 0.0),
        metavar=("DX", "DY"),
        help="displacement of the object on the desk, metres (each within +-0.15)",
    )
    sim.add_argument("--scale", type=finite_float, default=1.0, help="size factor of the object (0.5 to 1.5)")
    sim.add_argument(
        "--cycles",
        type=checked_int(check_cycles),
        default=N_CYCLES,
        help=f"number of 500 ms cycles (default 30; {CYCLES_RANGE})",
    )
    sim.add_argument(
        "--fixation",
        choices=FIXATION_MODES,
        default=None,
        help=f"the point the eye fixates (default {DEFAULT_SETTINGS.fixation}; see icubwords_lib.sim.vision)",
    )
    sim.add_argument(
        "--camera",
        choices=tuple(CAMERAS),
        default=None,
        help="the eye camera: whole (70 deg, 128 x 96, the default: every object whole in view) or narrow "
        "(40 deg, 64 x 48, which cuts the tall cylinder; docs/sweep.md)",
    )
    sim.add_argument(
        "--eye-renderer",
        choices=EYE_RENDERERS,
        default=None,
        help=f"how the eye's measuring frame is made (default {DEFAULT_SETTINGS.eye_renderer}): drawn by "
        "pybullet's TinyRenderer, or the object's silhouette computed from its pose and shape (the same "
        "pixels, about 2 ms less a cycle; icubwords_lib.sim.silhouette)",
    )
    sim.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    sim.add_argument("--gui", action="store_true", help="show pybullet's GUI window (needs a display)")
    sim.set_defaults(func=cmd_simulate)


__all__ = ["register", "cmd_record", "cmd_simulate", "InputError"]
