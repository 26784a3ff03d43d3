"""The settings of the simulated world, and where the object stands on the desk.

:class:`WorldSettings` fixes the physics and the geometry of a trial, and validates itself
when made (:func:`check_world_settings`); the functions below place the object from them
(:func:`object_anchor`, :func:`path_direction`) and check a user's offset
(:func:`check_offset`). :mod:`icubwords_lib.sim.world` builds the trial from these and
re-exports every name.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from icubwords_lib.base.checks import check_float, check_int
from icubwords_lib.base.errors import InputError
from icubwords_lib.base.settings_json import settings_from_json
from icubwords_lib.sim import vision
from icubwords_lib.sim.objects import ObjectSpec

DESK_RGBA = (0.72, 0.6, 0.45, 1.0)

#: Names of the five sensory values, in order.
SENSOR_NAMES: tuple[str, ...] = ("shoulder", "neck_pan", "neck_tilt", "touch", "roundness")


#: The desk's centre line (m, world y); it spans desk_size[1] across it.
DESK_CENTRE_Y = -0.15

#: Largest displacement (m) of an object in x and in y: it stays on the desk and within the hand's reach.
MAX_OFFSET = 0.15

#: Vertical axis of the right shoulder roll in the world frame (x, y), measured from the model.
SHOULDER_AXIS_XY = (0.0106, -0.1094)


@dataclass(frozen=True)
class WorldSettings:
    """Everything that fixes the physics and the geometry of a trial (SI units, radians)."""

    time_step: float = 1.0 / 100.0
    cycle: float = 0.5
    solver_iterations: int = 30
    gravity: float = -9.81
    root_height: float = 0.60
    desk_top: float = 0.775
    desk_size: tuple[float, float] = (1.2, 1.6)
    desk_near_edge: float = 0.20
    desk_friction: float = 0.5
    #: Where an object stands: at this distance (m) from the shoulder's vertical axis...
    object_radius: float = 0.34
    #: ...at this angle (deg) from straight ahead (negative = to the robot's right).
    object_angle_deg: float = -15.0
    #: Shoulder roll at the start (rad): arm out to the side.
    shoulder_start: float = 1.4
    shoulder_kp: float = 30.0
    shoulder_ki: float = 15.0
    shoulder_kd: float = 3.0
    shoulder_max_torque: float = 6.0
    shoulder_speed: float = 0.45
    neck_max_speed: float = 3.0
    neck_force: float = 20.0
    hand_friction: float = 0.6
    #: The point the eye fixates: "centroid", "base" or "desk" (see :mod:`icubwords_lib.sim.vision`);
    #: the default is the default reading's (:data:`icubwords_lib.experiments.protocol.DEFAULT_READING`).
    fixation: str = "desk"
    #: The eye camera: vertical field of view (degrees) and image size (pixels).
    eye_fov_deg: float = vision.FOV_DEG
    eye_width: int = vision.IMAGE_WIDTH
    eye_height: int = vision.IMAGE_HEIGHT
    #: How the measuring frame is made: "analytic" (computed, the default: the same masks as drawn
    #: on all but 2 of 210 frames of the scripted reaches, at a fraction of the cost) or
    #: "tinyrenderer" (drawn; see :data:`icubwords_lib.sim.vision.EYE_RENDERERS`). Pictures are drawn
    #: by TinyRenderer whatever this says.
    eye_renderer: str = "analytic"

    def __post_init__(self) -> None:
        vision.check_fixation(self.fixation)
        vision.check_camera(self.eye_fov_deg, self.eye_width, self.eye_height)
        vision.check_eye_renderer(self.eye_renderer)
        check_world_settings(self)

    def to_json(self) -> dict:
        """The settings as plain JSON (``asdict``; tuples stay tuples), as stage keys and files store them.

        The fields of :data:`BEFORE_THE_FIELD` are left out while they hold the value every world
        had before the field existed, so that such a world keeps the JSON, and the stage keys, it
        had then; :meth:`from_json` reads a missing field as that value.
        """
        data = asdict(self)
        for name, value in BEFORE_THE_FIELD.items():
            if data[name] == value:
                del data[name]
        return data

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> WorldSettings:
        """Inverse of :meth:`to_json`: unknown keys dropped, lists back to tuples, a field of
        :data:`BEFORE_THE_FIELD` that is missing read as the value it stands for."""
        return settings_from_json(cls, data, BEFORE_THE_FIELD)


#: Fields added after results were stored, with the value every world had before:
#: :meth:`WorldSettings.to_json` leaves them out at that value, :meth:`WorldSettings.from_json`
#: reads them back as it.
BEFORE_THE_FIELD: dict[str, object] = {"eye_renderer": "tinyrenderer"}


def check_world_settings(s: WorldSettings) -> None:
    """Raise InputError (one line) for a WorldSettings that makes no working world (run when made)."""
    step = check_float(
        s.time_step, "time_step", 0, 0.05, lo_open=True, unit="s", why="contacts need small steps"
    )
    cycle = check_float(s.cycle, "cycle", step, 10, unit="s", why="20 times the paper's 0.5 s")
    if abs(cycle / step - round(cycle / step)) > 1e-6:
        raise InputError(f"cycle {cycle:g} s is not allowed; give a whole multiple of time_step {step:g} s")
    check_int(
        s.solver_iterations,
        "solver_iterations",
        1,
        1000,
        "20 times Bullet's default of 50; more costs time only",
    )
    check_float(
        s.gravity, "gravity", -50, 0, hi_open=True, unit="m/s^2", why="it must pull down, as on Earth"
    )
    check_float(s.root_height, "root_height", 0, 2, lo_open=True, unit="m")
    check_float(s.desk_top, "desk_top", 0, 2, lo_open=True, unit="m")
    if not isinstance(s.desk_size, tuple) or len(s.desk_size) != 2:
        raise InputError(f"desk_size {s.desk_size!r} is not allowed; give two lengths (m)")
    for v in s.desk_size:
        check_float(v, "desk_size", 0.2, 5, unit="m")
    check_float(s.desk_near_edge, "desk_near_edge", 0, 1, unit="m")
    check_float(s.object_angle_deg, "object_angle_deg", -90, 90, unit="deg")
    check_float(s.object_radius, "object_radius", 0.2, 0.5, unit="m", why="within the hand's reach")
    for name in ("desk_friction", "hand_friction"):
        check_float(getattr(s, name), name, 0)
    for name in ("shoulder_kp", "shoulder_ki", "shoulder_kd"):
        check_float(getattr(s, name), name, 0)
    check_float(s.shoulder_start, "shoulder_start", 0, 2.8, unit="rad", why="the joint's range")
    for name in ("shoulder_max_torque", "shoulder_speed", "neck_max_speed", "neck_force"):
        check_float(getattr(s, name), name, 0, lo_open=True)
    x = SHOULDER_AXIS_XY[0] + s.object_radius * math.cos(math.radians(s.object_angle_deg))
    y = SHOULDER_AXIS_XY[1] + s.object_radius * math.sin(math.radians(s.object_angle_deg))
    x_lo, x_hi = s.desk_near_edge, s.desk_near_edge + s.desk_size[0]
    y_lo, y_hi = DESK_CENTRE_Y - s.desk_size[1] / 2, DESK_CENTRE_Y + s.desk_size[1] / 2
    if not (x_lo <= x <= x_hi and y_lo <= y <= y_hi):
        raise InputError(
            f"object_radius {s.object_radius:g} m and object_angle_deg {s.object_angle_deg:g} put the object "
            f"at ({x:.2f}, {y:.2f}) m, off the desk "
            f"(x {x_lo:.2f} to {x_hi:.2f}, y {y_lo:.2f} to {y_hi:.2f} m)"
        )


DEFAULT_SETTINGS = WorldSettings()

#: The default eye camera, which keeps every object and probe whole in the image before contact:
#: 70 degrees, 128 x 96 pixels (:mod:`icubwords_lib.sim.vision`). Measured with desk fixation
#: (docs/sweep.md): pre-contact roundness sphere 0.896, box 0.762, cylinder 0.377; 60 degrees cuts
#: the rolling cylinder.
WHOLE_VIEW_EYE: dict[str, float | int] = {
    "eye_fov_deg": vision.FOV_DEG,
    "eye_width": vision.IMAGE_WIDTH,
    "eye_height": vision.IMAGE_HEIGHT,
}
#: The narrow eye camera, 40 degrees, 64 x 48 pixels: it cuts the 25 cm cylinder at the top and
#: the bottom (the committed runs in figures/v0.2-narrow-eye/ and figures/base-fixation/ use it).
NARROW_EYE: dict[str, float | int] = {"eye_fov_deg": 40.0, "eye_width": 64, "eye_height": 48}


def object_anchor(spec: ObjectSpec, settings: WorldSettings = DEFAULT_SETTINGS) -> np.ndarray:
    """World position (m) of the object's centre when placed without offset."""
    a = math.radians(settings.object_angle_deg)
    x = SHOULDER_AXIS_XY[0] + settings.object_radius * math.cos(a)
    y = SHOULDER_AXIS_XY[1] + settings.object_radius * math.sin(a)
    return np.array([x, y, settings.desk_top + spec.height / 2])


def path_direction(settings: WorldSettings = DEFAULT_SETTINGS) -> float:
    """Heading (rad, world yaw) of the hand's motion where it meets the object."""
    a = math.radians(settings.object_angle_deg)
    return a + math.pi / 2  # roll decreasing moves the hand anticlockwise seen from above


def check_offset(offset: tuple[float, float], settings: WorldSettings = DEFAULT_SETTINGS) -> np.ndarray:
    """Check that an (dx, dy) offset (m) keeps the object on the desk and within the hand's reach."""
    try:
        off = np.array([float(v) for v in offset], dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"offset {offset!r} is not two numbers (metres)") from None
    if off.shape != (2,) or not np.all(np.isfinite(off)):
        raise InputError(f"offset {offset!r} must be two finite numbers DX DY in metres")
    limit = MAX_OFFSET
    if np.any(np.abs(off) > limit):
        raise InputError(
            f"offset ({off[0]:g}, {off[1]:g}) m puts the object off the desk or out of the hand's reach; "
            f"each of DX, DY must be within +-{limit:g} m"
        )
    return off
