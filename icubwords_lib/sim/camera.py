"""The eye of the world: the left-eye camera, its silhouette measures and the fixation servo.

:class:`WorldEye` holds the eye's part of :class:`icubwords_lib.sim.world.World` (which inherits
it): the camera pose and image (:mod:`icubwords_lib.sim.vision` for the measures), the aim of each
fixation mode, the aim before t = 0 and the proportional servo that moves the neck every cycle.
It uses the world's pybullet client, robot, joints, object and settings. The measuring frame
is drawn by TinyRenderer or computed (:mod:`icubwords_lib.sim.silhouette`), as
``WorldSettings.eye_renderer`` says; pictures are always drawn.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from icubwords_lib.base.quiet import import_pybullet
from icubwords_lib.sim import silhouette, vision

p = import_pybullet()


def _measured(rgb: np.ndarray, mask: np.ndarray) -> vision.EyeFrame:
    """An eye frame of picture ``rgb`` (H, W, 3) uint8 and object ``mask`` (H, W) bool, with its measures
    (:func:`icubwords_lib.sim.vision.measure`: the same numbers as its centroid, roundness and base point)."""
    m = vision.measure(mask)
    return vision.EyeFrame(
        rgb=rgb, mask=mask, centroid_px=m.centroid_px, roundness=m.roundness, base_px=m.base_px
    )


@functools.lru_cache(maxsize=64)
def _colour(rgba: tuple[float, float, float, float]) -> np.ndarray:
    """The RGB (3,) uint8 in which the analytic eye's picture shows an object of colour ``rgba`` (0 to 1)."""
    out = np.round(np.asarray(rgba[:3]) * 255).astype(np.uint8)
    out.setflags(write=False)
    return out


@functools.lru_cache(maxsize=16)
def _projection(fov_deg: float, width: int, height: int) -> tuple[float, ...]:
    """pybullet's projection matrix (16 numbers, column-major) of the eye: the same every frame."""
    return tuple(p.computeProjectionMatrixFOV(fov_deg, width / height, vision.NEAR, vision.FAR))


class WorldEye:
    """The eye's methods of a :class:`~icubwords_lib.sim.world.World` (a mixin; see the module docstring)."""

    # ------------------------------------------------------------------ the eye
    def eye_pose(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """World position of the left eye, its viewing direction and its up vector."""
        state = p.getLinkState(
            self.robot, self.head_link, computeForwardKinematics=1, physicsClientId=self.client
        )
        pos, orn = np.array(state[4]), state[5]
        rot = np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3)
        return pos + rot @ vision.EYE_OFFSET, rot @ vision.HEAD_FORWARD, rot @ vision.HEAD_UP

    def eye_frame(self, width: int | None = None, height: int | None = None) -> vision.EyeFrame:
        """The left eye's measuring frame: the object's silhouette in it and its measures.

        ``width`` x ``height`` pixels (default: the settings' eye image, which is the one
        the sensors are measured on). Made as ``WorldSettings.eye_renderer`` says: drawn by
        TinyRenderer (:meth:`rendered_eye_frame`) or computed (:meth:`analytic_eye_frame`).
        """
        if self.settings.eye_renderer == "analytic":
            return self.analytic_eye_frame(width, height)
        return self.rendered_eye_frame(width, height)

    def _eye_camera(self, width: int, height: int) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """pybullet's view and projection matrices (16 numbers each) of the eye for a width x height image."""
        eye, fwd, up = self.eye_pose()
        view = p.computeViewMatrix(eye.tolist(), (eye + fwd).tolist(), up.tolist())
        return view, _projection(self.settings.eye_fov_deg, width, height)

    def rendered_eye_frame(self, width: int | None = None, height: int | None = None) -> vision.EyeFrame:
        """The eye frame drawn by TinyRenderer: the segmentation mask gives the object's pixels."""
        s = self.settings
        width = s.eye_width if width is None else width
        height = s.eye_height if height is None else height
        width, height = vision.check_picture_size(width, height, "eye picture size")
        view, proj = self._eye_camera(width, height)
        _, _, rgb, _, seg = p.getCameraImage(
            width, height, view, proj, renderer=p.ER_TINY_RENDERER, physicsClientId=self.client
        )
        rgb = np.reshape(np.asarray(rgb, dtype=np.uint8), (height, width, 4))[..., :3]
        mask = np.reshape(np.asarray(seg), (height, width)) == self.obj
        return _measured(rgb, mask)

    def analytic_eye_frame(self, width: int | None = None, height: int | None = None) -> vision.EyeFrame:
        """The eye frame computed from the object's pose and shape (:mod:`icubwords_lib.sim.silhouette`).

        The same pixels as :meth:`rendered_eye_frame` (see that module) at a fraction of the
        cost; its picture is the silhouette in the object's colour on TinyRenderer's white. Drawn
        by TinyRenderer instead in the case the computation does not cover: part of the object
        nearer the eye than the near plane.
        """
        s = self.settings
        width = s.eye_width if width is None else width
        height = s.eye_height if height is None else height
        view, proj = self._eye_camera(width, height)
        pos, orn = p.getBasePositionAndOrientation(self.obj, physicsClientId=self.client)
        clip = silhouette.clip_from_world(view, proj)
        mask = silhouette.object_mask(self.spec, pos, orn, clip, width, height, vision.NEAR)
        if mask is None:
            return self.rendered_eye_frame(width, height)
        rgb = np.full((height, width, 3), 255, dtype=np.uint8)
        rgb[mask] = _colour(tuple(self.spec.rgba))
        return _measured(rgb, mask)

    def _aim(self, mode: str) -> tuple[float, float]:
        """(column, row) pixel at which fixation ``mode`` holds its point, in this world's eye image."""
        s = self.settings
        return vision.aim_px(mode, s.eye_width, s.eye_height, s.eye_fov_deg)

    def _angles_to(self, target: np.ndarray, below: float) -> tuple[float, float]:
        """Angles (rad) to turn the eye left and up to see ``target`` ``below`` rad under its axis."""
        return vision.angles_to(*self.eye_pose(), target, below)

    def _desk_point(self) -> np.ndarray:
        """World point (m) of the desk under the object's centre now ("desk" fixation's target)."""
        pos = p.getBasePositionAndOrientation(self.obj, physicsClientId=self.client)[0]
        return np.array([pos[0], pos[1], self.settings.desk_top])

    def _below_axis(self, mode: str) -> float:
        """Angle (rad) below the optical axis at which fixation ``mode`` holds its point."""
        s = self.settings
        centre_row = self._aim("centroid")[1]
        return math.atan2(self._aim(mode)[1] - centre_row, vision.focal_px(s.eye_height, s.eye_fov_deg))

    def _aim_eye_at_object(self) -> None:
        """Before t = 0: turn the neck so that the eye fixates the object.

        Four passes of the same correction the fixation routine uses, computed from the
        object's known position instead of the image (at t = 0 the object may be outside
        the field of view): its centre for ``"centroid"`` fixation, the desk point under
        its centre, held the aim row's angle below the optical axis, for ``"base"`` and
        ``"desk"``. ``"base"`` then settles on the image with three passes of the
        fixation routine itself, so that the first cycle starts fixated; ``"desk"`` is
        the same geometric correction at every cycle (see :mod:`icubwords_lib.sim.vision`).
        """
        mode = self.settings.fixation
        base = mode == "base"
        target = self.object_start.copy()
        below = 0.0
        if mode in ("base", "desk"):
            target[2] = self.settings.desk_top
            below = self._below_axis(mode)
        for _ in range(4):
            d_pan, d_tilt = self._angles_to(target, below)
            pan = float(np.clip(self._angle(self.j_pan) + d_pan, *self._limits[self.j_pan]))
            tilt = float(np.clip(self._angle(self.j_tilt) + d_tilt, *self._limits[self.j_tilt]))
            p.resetJointState(self.robot, self.j_pan, pan, physicsClientId=self.client)
            p.resetJointState(self.robot, self.j_tilt, tilt, physicsClientId=self.client)
        if base:
            for _ in range(3):
                frame = self.eye_frame()
                if frame.base_px is None:
                    break
                pan, tilt = self._fixation_targets(frame, self._joint_angles())
                p.resetJointState(self.robot, self.j_pan, pan, physicsClientId=self.client)
                p.resetJointState(self.robot, self.j_tilt, tilt, physicsClientId=self.client)
        self._neck_targets = (self._angle(self.j_pan), self._angle(self.j_tilt))
        self._apply_neck()

    def _fixated_point(self, frame: vision.EyeFrame) -> tuple[float, float] | None:
        """The image point (column, row) the fixation routine holds at its aim, or None.

        For ``"desk"`` fixation: where the desk point under the object projects in the image.
        """
        mode = self.settings.fixation
        if mode == "desk":
            s = self.settings
            d_pan, d_tilt = self._angles_to(self._desk_point(), 0.0)
            f = vision.focal_px(s.eye_height, s.eye_fov_deg)
            return (s.eye_width - 1) / 2 - f * math.tan(d_pan), (s.eye_height - 1) / 2 - f * math.tan(d_tilt)
        return frame.base_px if mode == "base" else frame.centroid_px

    def _fixation_targets(self, frame: vision.EyeFrame, angles: dict[int, float]) -> tuple[float, float]:
        """Neck pan and tilt targets (rad) for the next cycle: the proportional visual servo.

        ``angles``: the joint angles (rad) now, by joint index (:meth:`_joint_angles`).
        """
        s = self.settings
        if s.fixation == "desk":
            d_pan, d_tilt = self._angles_to(self._desk_point(), self._below_axis("desk"))
        else:
            d_pan, d_tilt = vision.angular_error(
                self._fixated_point(frame),
                s.eye_width,
                s.eye_height,
                aim=self._aim(s.fixation),
                fov_deg=s.eye_fov_deg,
            )
        pan, tilt = vision.servo_step(angles[self.j_pan], angles[self.j_tilt], d_pan, d_tilt)
        lo_p, hi_p = self._limits[self.j_pan]
        lo_t, hi_t = self._limits[self.j_tilt]
        return float(np.clip(pan, lo_p, hi_p)), float(np.clip(tilt, lo_t, hi_t))

    def _apply_neck(self) -> None:
        s, c = self.settings, self.client
        for j, target in zip((self.j_pan, self.j_tilt), self._neck_targets, strict=True):
            p.setJointMotorControl2(
                self.robot,
                j,
                p.POSITION_CONTROL,
                targetPosition=target,
                force=s.neck_force,
                maxVelocity=s.neck_max_speed,
                physicsClientId=c,
            )
