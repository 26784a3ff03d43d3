"""The simulated world: the iCub at a desk with one object, in pybullet.

A :class:`World` is one trial. :meth:`World.reset` makes a fresh pybullet client
(DIRECT, headless, unless ``gui=True``), loads the reduced official iCub
(:mod:`icubwords_lib.sim.robot`), the desk and the object, points the eye at the
object and returns the first reading. :meth:`World.step` takes a shoulder target
(scaled to [0, 1] by the joint's range, like the encoder), simulates one 500 ms
sensorimotor cycle and returns the next reading.

Each sample (:class:`SensorSample`) holds the paper's five sensory values:

0. shoulder: the right shoulder roll encoder, scaled to [0, 1] by its range;
1. neck pan and 2. neck tilt: the neck yaw and pitch encoders, scaled likewise;
3. touch: 1 if the hand touched the object at any physics step of the cycle that
   ended with this reading (so a brief contact is never missed between two
   readings), else 0;
4. roundness of the object's silhouette in the left-eye image.

The shoulder is driven by a PID controller in torque mode (the paper's
"pre-programmed PID") whose set-point moves towards the target at most
:attr:`WorldSettings.shoulder_speed` rad/s, as a robot's trajectory generator
does; the neck follows the fixation routine of :mod:`icubwords_lib.sim.vision`.
World frame: x forward from the robot, y to its left, z up, metres.
"""

from __future__ import annotations

import math
import os
import sys
from dataclasses import dataclass

import numpy as np

from icubwords_lib.base.checks import check_float, check_type
from icubwords_lib.base.errors import InputError
from icubwords_lib.base.quiet import import_pybullet, silenced_fds
from icubwords_lib.sim import objects as objects_mod
from icubwords_lib.sim import robot, vision
from icubwords_lib.sim.camera import WorldEye
from icubwords_lib.sim.objects import ObjectSpec
from icubwords_lib.sim.settings import (
    DEFAULT_SETTINGS,
    DESK_CENTRE_Y,
    DESK_RGBA,
    MAX_OFFSET,
    NARROW_EYE,
    SENSOR_NAMES,
    SHOULDER_AXIS_XY,
    WHOLE_VIEW_EYE,
    WorldSettings,
    check_offset,
    check_world_settings,
    object_anchor,
    path_direction,
)

__all__ = [
    "DEFAULT_SETTINGS",
    "DESK_CENTRE_Y",
    "DESK_RGBA",
    "MAX_OFFSET",
    "NARROW_EYE",
    "SENSOR_NAMES",
    "SHOULDER_AXIS_XY",
    "WHOLE_VIEW_EYE",
    "SensorSample",
    "World",
    "WorldSettings",
    "check_display",
    "check_offset",
    "check_world_settings",
    "object_anchor",
    "p",
    "path_direction",
]

p = import_pybullet()


@dataclass
class SensorSample:
    """One sensorimotor sample at time ``t`` (s).

    ``sensors`` is a float array of shape (5,) in :data:`SENSOR_NAMES` order;
    ``object_xyz`` (m) and ``object_quat`` (x, y, z, w) give the object's pose, with its
    linear (m/s) and angular (rad/s) velocity;
    ``image_centre_offset_px`` is the fixated point's offset (column, row; pixels) from
    where fixation aims it (the image centre for centroid fixation), None when the
    object is out of view.
    """

    t: float
    sensors: np.ndarray
    object_xyz: np.ndarray
    object_quat: np.ndarray
    object_velocity: np.ndarray
    object_angular_velocity: np.ndarray
    image_centre_offset_px: tuple[float, float] | None
    #: the object's silhouette is in the eye image and not cut by its border
    object_whole: bool = False


def check_display() -> None:
    """Raise InputError unless a display is there for pybullet's GUI (on Linux: DISPLAY or WAYLAND).

    Without one, pybullet's GUI connect ends the whole process with status 1 and no message.
    """
    if sys.platform.startswith("linux") and not (
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    ):
        raise InputError("the GUI needs a display, and DISPLAY is not set; run without --gui (or gui=False)")


class World(WorldEye):
    """One trial of the iCub at the desk with one object (see the module docstring).

    Args:
        obj: an object name from :data:`icubwords_lib.sim.objects.OBJECT_NAMES` or an ObjectSpec.
        offset: (dx, dy) displacement of the object on the desk (m), at most 0.15 each.
        scale: size factor of the object (the paper's +-20 % test uses 0.8 to 1.2).
        settings: physics and geometry.
        gui: open pybullet's GUI window instead of the headless DIRECT mode.
        visuals: also load the robot's visual meshes, for pictures (slower to load).
    """

    def __init__(
        self,
        obj: str | ObjectSpec = "sphere",
        offset: tuple[float, float] = (0.0, 0.0),
        scale: float = 1.0,
        settings: WorldSettings = DEFAULT_SETTINGS,
        gui: bool = False,
        visuals: bool = False,
    ) -> None:
        check_type(settings, "settings", WorldSettings, "a WorldSettings")
        check_type(gui, "gui", bool, "True or False")
        check_type(visuals, "visuals", bool, "True or False")
        self.spec = objects_mod.get_object(obj).scaled(objects_mod.check_scale(scale))
        self.offset = check_offset(offset, settings)
        if gui:
            check_display()
        self.settings = settings
        self.gui = gui
        self.visuals = visuals
        self.client: int | None = None
        self._steps_per_cycle = int(round(settings.cycle / settings.time_step))

    # ------------------------------------------------------------------ setup
    def reset(self) -> SensorSample:
        """Start the trial in a fresh pybullet client; return the reading at t = 0."""
        self.close()
        s = self.settings
        with silenced_fds():
            self.client = p.connect(p.GUI if self.gui else p.DIRECT)
            c = self.client
            p.setTimeStep(s.time_step, physicsClientId=c)
            p.setGravity(0, 0, s.gravity, physicsClientId=c)
            p.setPhysicsEngineParameter(
                numSolverIterations=s.solver_iterations, deterministicOverlappingPairs=1, physicsClientId=c
            )
            model = robot.reduced_urdf(visuals=self.visuals)
            self.robot = p.loadURDF(
                str(model.path),
                [0, 0, s.root_height],
                p.getQuaternionFromEuler([0, 0, math.pi]),
                useFixedBase=True,
                flags=p.URDF_MERGE_FIXED_LINKS | p.URDF_USE_INERTIA_FROM_FILE,
                physicsClientId=c,
            )
            self._desk()
            self._object()
        self._joints = {
            p.getJointInfo(self.robot, i, physicsClientId=c)[1].decode(): i
            for i in range(p.getNumJoints(self.robot, physicsClientId=c))
        }
        self.j_shoulder = self._joints[robot.SHOULDER_JOINT]
        self.j_pan = self._joints[robot.NECK_PAN_JOINT]
        self.j_tilt = self._joints[robot.NECK_TILT_JOINT]
        self.j_wrist = self._joints[robot.WRIST_JOINT]
        self.hand_link = self.j_wrist  # the wrist yaw joint's child is the hand
        self.head_link = self.j_pan
        self._limits = {
            j: p.getJointInfo(self.robot, j, physicsClientId=c)[8:10]
            for j in (self.j_shoulder, self.j_pan, self.j_tilt)
        }
        p.changeDynamics(self.robot, self.hand_link, lateralFriction=s.hand_friction, physicsClientId=c)
        p.changeDynamics(self.robot, self.j_shoulder, lateralFriction=s.hand_friction, physicsClientId=c)
        p.resetJointState(self.robot, self.j_shoulder, s.shoulder_start, physicsClientId=c)
        # Shoulder: torque mode under our PID, so switch off the default velocity motor.
        p.setJointMotorControl2(self.robot, self.j_shoulder, p.VELOCITY_CONTROL, force=0, physicsClientId=c)
        p.setJointMotorControl2(
            self.robot, self.j_wrist, p.POSITION_CONTROL, targetPosition=0.0, force=20.0, physicsClientId=c
        )
        self._robot_visual_shapes = p.getVisualShapeData(self.robot, physicsClientId=c)
        self._set_robot_visible(False)
        # The eye's measuring frame draws the object alone: the silhouette is all it needs, a frame
        # costs about a third less, and the object's bottom edge never z-fights with the desk top.
        # Pictures (viewer_image, eye_picture) show the desk.
        self._set_desk_visible(False)
        self._setpoint = s.shoulder_start
        self._target = s.shoulder_start
        self._integral = 0.0
        self.t = 0.0
        self._contact_steps = 0
        self._aim_eye_at_object()
        return self._read()

    def _desk(self) -> None:
        s, c = self.settings, self.client
        half = [s.desk_size[0] / 2, s.desk_size[1] / 2, 0.02]
        col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=c)
        vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=list(DESK_RGBA), physicsClientId=c)
        centre = [s.desk_near_edge + half[0], DESK_CENTRE_Y, s.desk_top - half[2]]
        self.desk = p.createMultiBody(0, col, vis, centre, physicsClientId=c)
        p.changeDynamics(self.desk, -1, lateralFriction=s.desk_friction, physicsClientId=c)
        # The floor catches an object that leaves the desk. A thin static box, not a GEOM_PLANE: a
        # plane costs 3 to 15 ms to create in a fresh client (measured), up to a tenth of a trial.
        floor = p.createCollisionShape(p.GEOM_BOX, halfExtents=[5.0, 5.0, 0.05], physicsClientId=c)
        self.floor = p.createMultiBody(0, floor, -1, [0, 0, -0.05], physicsClientId=c)

    def _object(self) -> None:
        s, c, o = self.settings, self.client, self.spec
        if o.shape == "sphere":
            geom = {"shapeType": p.GEOM_SPHERE, "radius": o.size[0] / 2}
            vgeom = dict(geom)
        elif o.shape == "box":
            half = [o.size[0] / 2, o.size[1] / 2, o.size[2] / 2]
            geom = {"shapeType": p.GEOM_BOX, "halfExtents": half}
            vgeom = dict(geom)
        else:
            geom = {"shapeType": p.GEOM_CYLINDER, "radius": o.size[0] / 2, "height": o.size[1]}
            vgeom = {"shapeType": p.GEOM_CYLINDER, "radius": o.size[0] / 2, "length": o.size[1]}
        col = p.createCollisionShape(**geom, physicsClientId=c)
        vis = p.createVisualShape(**vgeom, rgbaColor=list(o.rgba), physicsClientId=c)
        pos = object_anchor(o, s)
        pos[:2] += self.offset
        heading = path_direction(s)
        if o.shape == "cylinder" and o.lying:
            # Lying cylinder: its axis (local z) horizontal, turned axis_angle_deg from the arm's
            # direction (rolls) towards the hand's path (slides). Along the path, the axis follows the
            # hand's heading where the hand meets the near end face (half a length before the
            # centre on the arc), so that the push is head-on.
            frac = o.axis_angle_deg / 90.0
            axis_yaw = (
                heading
                - math.pi / 2
                + math.radians(o.axis_angle_deg)
                - frac * (o.size[1] / 2) / s.object_radius
            )
            orn = p.getQuaternionFromEuler([0, math.pi / 2, axis_yaw])
        else:
            orn = p.getQuaternionFromEuler([0, 0, heading])  # box: length along the hand's path
        mass = 0.0 if o.fixed else o.mass
        self.obj = p.createMultiBody(mass, col, vis, pos.tolist(), orn, physicsClientId=c)
        p.changeDynamics(
            self.obj,
            -1,
            lateralFriction=o.lateral_friction,
            rollingFriction=o.rolling_friction,
            spinningFriction=o.spinning_friction,
            restitution=o.restitution,
            physicsClientId=c,
        )
        self.object_start = np.array(pos)

    def _set_desk_visible(self, visible: bool) -> None:
        rgba = list(DESK_RGBA) if visible else [0, 0, 0, 0]
        p.changeVisualShape(self.desk, -1, rgbaColor=rgba, physicsClientId=self.client)

    def eye_picture(self, width: int | None = None, height: int | None = None) -> np.ndarray:
        """RGB picture (height, width, 3) uint8 of what the left eye sees, desk included.

        The same camera as :meth:`eye_frame` (default size: the settings' eye image), always
        drawn by TinyRenderer whatever the settings' eye renderer; for showing only (the measured
        silhouette comes from :meth:`eye_frame`, which sees the object alone).
        """
        self._set_desk_visible(True)
        try:
            return self.rendered_eye_frame(width, height).rgb
        finally:
            self._set_desk_visible(False)

    def _set_robot_visible(self, visible: bool) -> None:
        """Show or hide the robot's body in rendered images (it never changes the physics)."""
        for shape in self._robot_visual_shapes:
            rgba = list(shape[7])
            rgba[3] = rgba[3] if visible else 0.0
            p.changeVisualShape(self.robot, shape[1], rgbaColor=rgba, physicsClientId=self.client)

    # ------------------------------------------------------------------ stepping
    def _angle(self, j: int) -> float:
        """Joint ``j``'s angle (rad) now."""
        return p.getJointState(self.robot, j, physicsClientId=self.client)[0]

    def _joint_angles(self) -> dict[int, float]:
        """The angles (rad) of the shoulder, neck pan and neck tilt now, by joint index: one batched query."""
        joints = (self.j_shoulder, self.j_pan, self.j_tilt)
        states = p.getJointStates(self.robot, joints, physicsClientId=self.client)
        return {j: state[0] for j, state in zip(joints, states, strict=True)}

    def scale_angle(self, j: int, angle: float) -> float:
        lo, hi = self._limits[j]
        return (angle - lo) / (hi - lo)

    def unscale_shoulder(self, value: float) -> float:
        """Shoulder angle (rad) for a scaled value in [0, 1]."""
        lo, hi = self._limits[self.j_shoulder]
        return lo + float(np.clip(value, 0.0, 1.0)) * (hi - lo)

    def step(self, shoulder_target: float) -> SensorSample:
        """Simulate one cycle towards ``shoulder_target`` (scaled to [0, 1]); return the next reading."""
        if self.client is None:
            raise RuntimeError("call reset() before step()")
        check_float(shoulder_target, "shoulder target", 0, 1, why="scaled by the joint's range")
        s, c, r = self.settings, self.client, self.robot
        self._target = target = self.unscale_shoulder(shoulder_target)
        dt = s.time_step
        max_move = s.shoulder_speed * dt
        tau_max = s.shoulder_max_torque
        kp, ki, kd = s.shoulder_kp, s.shoulder_ki, s.shoulder_kd
        joint, obj, hand, torque_mode = self.j_shoulder, self.obj, self.hand_link, p.TORQUE_CONTROL
        # One physics step queries only what it needs, with positional arguments only (pybullet
        # parses keywords more slowly): the shoulder's angle and speed, and the hand-object contacts.
        # The motor command spells out pybullet's defaults for the gains and the speed limit (0.1,
        # 1.0, -1: none), which torque control does not read, to pass the client by position.
        get_state, set_motor, step, contacts_of = (
            p.getJointState,
            p.setJointMotorControl2,
            p.stepSimulation,
            p.getContactPoints,
        )
        setpoint, integral = self._setpoint, self._integral
        contacts = 0
        for _ in range(self._steps_per_cycle):
            # Trajectory generator: the set-point approaches the target at most shoulder_speed rad/s.
            move = target - setpoint
            if move > max_move:
                move = max_move
            elif move < -max_move:
                move = -max_move
            setpoint += move
            q, dq = get_state(r, joint, c)[:2]
            error = setpoint - q
            # PID: torque = Kp e + Ki integral(e) - Kd dq/dt, clamped to the motor's torque limit.
            torque = kp * error + ki * integral - kd * dq
            if -tau_max < torque < tau_max:  # anti-windup: integrate only while not saturated
                integral += error * dt
            else:
                torque = tau_max if torque > 0 else -tau_max
            set_motor(r, joint, torque_mode, 0.0, 0.0, torque, 0.1, 1.0, -1.0, c)
            step(c)
            if contacts_of(r, obj, hand, -1, c):
                contacts += 1
        self._setpoint, self._integral = setpoint, integral
        self.t += s.cycle
        self._contact_steps = contacts
        return self._read()

    def _read(self) -> SensorSample:
        c = self.client
        angles = self._joint_angles()
        frame = self.eye_frame()
        point = self._fixated_point(frame)
        if point is not None:
            self._neck_targets = self._fixation_targets(frame, angles)
            self._apply_neck()
            aim = self._aim(self.settings.fixation)
            off = (point[0] - aim[0], point[1] - aim[1])
        else:
            off = None
        if self.t == 0.0:
            touching = bool(p.getContactPoints(self.robot, self.obj, self.hand_link, -1, physicsClientId=c))
        else:
            touching = self._contact_steps > 0
        q_s, q_p, q_t = (angles[j] for j in (self.j_shoulder, self.j_pan, self.j_tilt))
        sensors = np.clip(
            [
                self.scale_angle(self.j_shoulder, q_s),
                self.scale_angle(self.j_pan, q_p),
                self.scale_angle(self.j_tilt, q_t),
                1.0 if touching else 0.0,
                frame.roundness,
            ],
            0.0,
            1.0,
        )
        pos, orn = p.getBasePositionAndOrientation(self.obj, physicsClientId=c)
        vel, ang = p.getBaseVelocity(self.obj, physicsClientId=c)
        return SensorSample(
            t=self.t,
            sensors=sensors,
            object_xyz=np.array(pos),
            object_quat=np.array(orn),
            object_velocity=np.array(vel),
            object_angular_velocity=np.array(ang),
            image_centre_offset_px=off,
            object_whole=frame.whole,
        )

    @property
    def shoulder_limits(self) -> tuple[float, float]:
        """The shoulder joint's range (rad) used to scale its encoder to [0, 1]."""
        return self._limits[self.j_shoulder]

    def viewer_image(
        self,
        width: int = 320,
        height: int = 240,
        yaw: float = 70.0,
        pitch: float = -35.0,
        distance: float = 1.0,
    ) -> np.ndarray:
        """RGB picture (height, width, 3) uint8 of the scene from a viewer's camera.

        ``yaw``/``pitch`` (degrees) and ``distance`` (m) place the camera around the
        desk's working area. Shows the robot's meshes when the world was made with
        ``visuals=True`` (otherwise only its hand and wrist collision shapes). Sides of 16 to 2,048
        pixels (:data:`icubwords_lib.sim.vision.MAX_PICTURE_SIDE`).
        """
        width, height = vision.check_picture_size(width, height, "viewer picture size")
        for name, value in (("yaw", yaw), ("pitch", pitch)):
            check_float(value, f"viewer {name}", -360.0, 360.0, unit="degrees")
        check_float(distance, "viewer distance", 0.1, 5.0, unit="m", why="the far plane is at 5 m")
        target = [0.3, -0.1, 0.8]
        view = p.computeViewMatrixFromYawPitchRoll(target, distance, yaw, pitch, 0.0, 2)
        proj = p.computeProjectionMatrixFOV(45.0, width / height, 0.05, 5.0)
        self._set_robot_visible(True)
        self._set_desk_visible(True)
        try:
            img = p.getCameraImage(
                width, height, view, proj, renderer=p.ER_TINY_RENDERER, physicsClientId=self.client
            )[2]
        finally:
            self._set_robot_visible(False)
            self._set_desk_visible(False)
        return np.reshape(np.asarray(img, dtype=np.uint8), (height, width, 4))[..., :3]

    def close(self) -> None:
        """Disconnect this trial's pybullet client (safe to call twice)."""
        if self.client is not None:
            with silenced_fds():
                p.disconnect(physicsClientId=self.client)
            self.client = None

    def __enter__(self) -> World:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
