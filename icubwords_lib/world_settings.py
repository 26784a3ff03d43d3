"""The settings of the simulated world, and where the object stands on the desk.

:class:`WorldSettings` fixes the physics and the geometry of a trial; the functions
below place the object from them (:func:`object_anchor`, :func:`path_direction`) and
check a user's offset (:func:`check_offset`). :mod:`icubwords_lib.world` builds the
trial from these and re-exports every name.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import vision
from .errors import InputError
from .objects import ObjectSpec

#: Colour (RGBA) of the desk in pictures.
DESK_RGBA = (0.72, 0.6, 0.45, 1.0)

#: Names of the five sensory values, in order.
SENSOR_NAMES: tuple[str, ...] = ("shoulder", "neck_pan", "neck_tilt", "touch", "roundness")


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
    #: The point the eye fixates: "centroid" or "base" (see :mod:`icubwords_lib.vision`).
    fixation: str = "centroid"

    def __post_init__(self) -> None:
        vision.check_fixation(self.fixation)


DEFAULT_SETTINGS = WorldSettings()

#: Vertical axis of the right shoulder roll in the world frame (x, y), measured from the model.
SHOULDER_AXIS_XY = (0.0106, -0.1094)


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
    limit = 0.15
    if np.any(np.abs(off) > limit):
        raise InputError(
            f"offset ({off[0]:g}, {off[1]:g}) m puts the object off the desk or out of the hand's reach; "
            f"each of DX, DY must be within +-{limit:g} m"
        )
    return off
