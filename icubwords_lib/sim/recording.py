"""Recording sensorimotor sequences: the scripted reach and the training set.

The paper records one sequence per object while "the shoulder joint of the
robot is activated so as to move the right arm from the side of the robot to
the front"; the vision routine keeps the object fixated meanwhile. Here the
scripted reach is one list of shoulder targets, the same for every object:
hold the start posture for the first cycle, then move the target towards the
front at :data:`REACH_SPEED` rad/s until it reaches the front (roll 0) and hold
it there. The world's PID follows the target; a fixed object stops the arm.

A trial is :data:`N_CYCLES` readings 500 ms apart (t = 0, 0.5, ..., 14.5 s):
reading k is taken, then target k is applied for one cycle.

The training set (:func:`record_training_set`) is a float array of shape
(6, 30, 8): sequences 0-2 are the sphere, box and cylinder, 3-5 the same with
roundness set to 0; along the last axis the five sensors (see
:data:`icubwords_lib.sim.world.SENSOR_NAMES`) and the three word units, one-hot
at every step (the network's training code decides how much of the word it
is shown after t = 0).
"""

from __future__ import annotations

import json
from collections.abc import Callable, Collection
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from icubwords_lib import __version__
from icubwords_lib.base.checks import MAX_CYCLES, MIN_CYCLES, check_cycles, check_type  # noqa: F401 - re-exported
from icubwords_lib.base.errors import InputError
from icubwords_lib.base.fileio import save_npz
from icubwords_lib.sim.objects import TRAINING_OBJECTS, ObjectSpec, get_object
from icubwords_lib.sim.units import N_WORDS, UNIT_NAMES, WORD_UNIT_NAMES, check_training_set
from icubwords_lib.sim.vision import check_frame_size
from icubwords_lib.sim.world import DEFAULT_SETTINGS, SENSOR_NAMES, SensorSample, World, WorldSettings

N_CYCLES = 30
#: Speed (rad/s) at which the scripted reach moves the shoulder target towards the front.
REACH_SPEED = 0.25
#: Shoulder roll (rad) at the end of the reach: the arm points to the front.
REACH_END = 0.0
#: The word units of the training set, one per training object (the network's: word1, word2, word3).
WORD_NAMES: tuple[str, ...] = WORD_UNIT_NAMES
#: A policy maps (cycle index, reading) to the next shoulder target scaled to [0, 1].
Policy = Callable[[int, SensorSample], float]


def scripted_targets(cycles: int = N_CYCLES, settings: WorldSettings = DEFAULT_SETTINGS) -> np.ndarray:
    """Shoulder targets (rad) of the scripted reach, shape (cycles,): target k is applied after reading k."""
    cycles = check_cycles(cycles)
    t_end = settings.cycle * (np.arange(cycles) + 1)  # the time at which cycle k's movement ends
    moving = np.maximum(0.0, t_end - settings.cycle)
    return np.maximum(REACH_END, settings.shoulder_start - REACH_SPEED * moving)


@dataclass
class Trial:
    """The record of one trial: arrays over the cycles (T readings).

    ``sensors`` (T, 5) in [0, 1]; ``object_xyz`` (T, 3) m; ``object_quat`` (T, 4)
    (x, y, z, w); ``object_velocity`` (T, 3) m/s and ``object_angular_velocity`` (T, 3) rad/s; ``t`` (T,) s;
    ``targets`` (T,) the scaled shoulder targets applied after each reading;
    ``object_whole`` (T,) bool: the object's silhouette was whole in the eye image (not cut
    by the border); ``frames``: optional list of (viewer RGB, eye RGB) pictures, one per reading
    (None at the readings a trial run with ``frame_cycles`` did not picture).
    """

    object_name: str
    offset: tuple[float, float]
    scale: float
    t: np.ndarray
    sensors: np.ndarray
    object_xyz: np.ndarray
    object_quat: np.ndarray
    object_velocity: np.ndarray
    object_angular_velocity: np.ndarray
    targets: np.ndarray
    frames: list[tuple[np.ndarray, np.ndarray] | None] = field(default_factory=list)
    object_whole: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))

    @property
    def first_contact(self) -> int | None:
        """Index of the first reading with touch = 1, or None."""
        idx = np.flatnonzero(self.sensors[:, 3] > 0.5)
        return int(idx[0]) if idx.size else None

    @property
    def first_contact_s(self) -> float | None:
        """Time (s) of the first reading with touch = 1, or None."""
        k = self.first_contact
        return None if k is None else float(self.t[k])

    @property
    def contact_cycles(self) -> int:
        """Number of cycles with touch = 1 (the hand touched the object during that cycle)."""
        return int(np.count_nonzero(self.sensors[:, 3] > 0.5))

    @property
    def turn(self) -> np.ndarray:
        """Angle (rad, 0 to pi) of the rotation that takes the object from its pose at the first
        reading to its pose at each reading, about any axis (rolling included): shape (T,)."""
        q = self.object_quat / np.linalg.norm(self.object_quat, axis=1, keepdims=True)
        return 2.0 * np.arccos(np.clip(np.abs(q @ q[0]), 0.0, 1.0))

    @property
    def displacement(self) -> np.ndarray:
        """Horizontal distance (m) of the object from where it started, at every reading: shape (T,)."""
        xy = self.object_xyz[:, :2]
        return np.linalg.norm(xy - xy[0], axis=1)

    def to_json(self) -> dict:
        """The trial as plain JSON types (the ``simulate --json`` output)."""
        return {
            "object": self.object_name,
            "offset": list(self.offset),
            "scale": self.scale,
            "sensor_names": list(SENSOR_NAMES),
            "cycles": [
                {
                    "t": float(self.t[k]),
                    "sensors": [float(v) for v in self.sensors[k]],
                    "object_xyz": [float(v) for v in self.object_xyz[k]],
                    "object_quat": [float(v) for v in self.object_quat[k]],
                    "shoulder_target": float(self.targets[k]),
                }
                for k in range(len(self.t))
            ],
        }


def run_trial(
    obj: str | ObjectSpec = "sphere",
    offset: tuple[float, float] = (0.0, 0.0),
    scale: float = 1.0,
    cycles: int = N_CYCLES,
    policy: Policy | None = None,
    settings: WorldSettings = DEFAULT_SETTINGS,
    frames: bool = False,
    frame_size: tuple[int, int] = (320, 240),
    gui: bool = False,
    frame_cycles: Collection[int] | None = None,
) -> Trial:
    """Run one trial in a fresh pybullet client and return its record.

    ``policy(k, reading)`` gives the scaled shoulder target after reading k; the
    default is the scripted reach. With ``frames=True`` a viewer picture and an
    eye picture are rendered at every reading (slower: the robot's meshes are loaded), or only at
    the readings in ``frame_cycles`` (the others get None: a viewer picture costs a tenth to a
    third of a second, the physics is the same either way).
    ``gui=True`` opens pybullet's window (needs a display); the physics is the same. ``frame_size``
    is (width, height), 16 to 2,048 pixels each (:func:`icubwords_lib.sim.vision.check_frame_size`).
    """
    cycles = check_cycles(cycles)
    check_type(frames, "frames", bool, "True or False")
    if frames:
        frame_size = check_frame_size(frame_size)
    if policy is not None and not callable(policy):
        raise InputError(f"policy {policy!r} is not allowed; give a function (k, reading) -> target, or None")
    if frame_cycles is not None and (
        isinstance(frame_cycles, str)
        or not isinstance(frame_cycles, Collection)
        or not all(isinstance(k, int | np.integer) and not isinstance(k, bool) for k in frame_cycles)
    ):
        raise InputError(
            f"frame_cycles {frame_cycles!r} is not allowed; give a set of cycle numbers, or None"
        )
    spec = get_object(obj)
    world = World(spec, offset=offset, scale=scale, settings=settings, visuals=frames or gui, gui=gui)
    script = scripted_targets(cycles, settings)
    rows: list[SensorSample] = []
    targets = np.zeros(cycles)
    pictures: list[tuple[np.ndarray, np.ndarray]] = []
    with world:
        reading = world.reset()
        for k in range(cycles):
            rows.append(reading)
            if frames and (frame_cycles is None or k in frame_cycles):
                pictures.append((world.viewer_image(*frame_size), world.eye_picture()))
            elif frames:
                pictures.append(None)
            if policy is None:
                lo, hi = world.shoulder_limits
                targets[k] = (script[k] - lo) / (hi - lo)
            else:
                targets[k] = float(policy(k, reading))
            if k < cycles - 1:
                reading = world.step(targets[k])
    return Trial(
        object_name=spec.name,
        offset=(float(world.offset[0]), float(world.offset[1])),
        scale=float(scale),
        t=np.array([r.t for r in rows]),
        sensors=np.array([r.sensors for r in rows]),
        object_xyz=np.array([r.object_xyz for r in rows]),
        object_quat=np.array([r.object_quat for r in rows]),
        object_velocity=np.array([r.object_velocity for r in rows]),
        object_angular_velocity=np.array([r.object_angular_velocity for r in rows]),
        targets=targets,
        frames=pictures,
        object_whole=np.array([r.object_whole for r in rows], dtype=bool),
    )


def training_set_from_trials(trials: list[Trial]) -> np.ndarray:
    """Build the (2 * n, T, 8) training set from trials of the training objects, in word order (trial
    i gets word i of :data:`~icubwords_lib.sim.units.N_WORDS`)."""
    seqs = []
    for word, trial in enumerate(trials):
        words = np.zeros((len(trial.t), N_WORDS))
        words[:, word] = 1.0
        seqs.append(np.concatenate([trial.sensors, words], axis=1))
    with_roundness = np.stack(seqs)
    without = with_roundness.copy()
    without[:, :, SENSOR_NAMES.index("roundness")] = 0.0
    return np.concatenate([with_roundness, without]).astype(np.float64)


def record_training_set(
    settings: WorldSettings = DEFAULT_SETTINGS, cycles: int = N_CYCLES
) -> tuple[np.ndarray, list[Trial]]:
    """Record the scripted reach for sphere, box and cylinder; return (training set, trials)."""
    trials = [run_trial(name, cycles=cycles, settings=settings) for name in TRAINING_OBJECTS]
    return training_set_from_trials(trials), trials


def save_training_set(path: str | Path, training_set: np.ndarray, settings: WorldSettings = DEFAULT_SETTINGS):
    """Write the training set and what made it to ``path`` (.npz, no pickles), atomically.

    The training set is checked as it is when read (:func:`~icubwords_lib.sim.units.check_training_set`:
    shape (S, T, 8), finite values in [0, 1]): a file is not written that could not be read back.
    """
    check_type(settings, "settings", WorldSettings, "a WorldSettings")
    try:
        array = np.asarray(training_set, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"training set {type(training_set).__name__} is not an array of numbers") from None
    check_training_set(array, "training set")
    return save_npz(
        path,
        training_set=array,
        unit_names=np.array(UNIT_NAMES),
        objects=np.array(TRAINING_OBJECTS),
        settings_json=np.array(json.dumps(settings.to_json(), sort_keys=True)),
        reach_json=np.array(json.dumps({"reach_speed": REACH_SPEED, "reach_end": REACH_END})),
        version=np.array(__version__),
    )
