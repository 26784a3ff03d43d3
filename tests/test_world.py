"""The simulated world: model, physics behaviours, touch, fixation, roundness, determinism."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from icubwords_lib.base.errors import InputError
from icubwords_lib.sim import robot, vision
from icubwords_lib.sim.objects import get_object
from icubwords_lib.sim.recording import run_trial, scripted_targets
from icubwords_lib.sim.world import NARROW_EYE, World, WorldSettings, p


def rolling_ratio(trial) -> np.ndarray:
    """Per reading, how much of a lying cylinder's motion is rolling: |w . axis| r / |v| (1 = pure roll)."""
    radius = get_object(trial.object_name).size[0] / 2
    axes = Rotation.from_quat(trial.object_quat).apply([0, 0, 1.0])  # cylinder axis = local z
    spin = np.abs(np.sum(trial.object_angular_velocity * axes, axis=1))
    speed = np.linalg.norm(trial.object_velocity[:, :2], axis=1)
    return np.where(speed > 0.01, spin * radius / np.maximum(speed, 1e-9), np.nan)


# ---------------------------------------------------------------- the model
def test_official_model_with_realistic_mass():
    src = robot.source_urdf()
    assert src.name == "model.urdf" and "iCubGazeboV2_5" in str(src)
    text = robot.reduced_urdf_text()
    # The official links' masses (33 kg) plus 1 g for each of the 174 massless ones, not 174 kg more.
    mass = robot.urdf_total_mass(text)
    assert 30.0 < mass < 36.0, mass
    shipped = robot.urdf_total_mass(src.read_text())
    assert mass - shipped == pytest.approx(174 * robot.TINY_MASS_KG, abs=0.01)


def test_reduced_model_keeps_only_the_moving_joints_and_real_link_masses():
    with World("sphere") as w:
        w.reset()
        c = w.client
        names = {
            p.getJointInfo(w.robot, i, physicsClientId=c)[1].decode()
            for i in range(p.getNumJoints(w.robot, physicsClientId=c))
        }
        assert names == set(robot.MOVABLE_JOINTS)
        arm = p.getDynamicsInfo(w.robot, w.j_shoulder, physicsClientId=c)[0]
        hand = p.getDynamicsInfo(w.robot, w.hand_link, physicsClientId=c)[0]
        assert 1.5 < arm < 3.0  # upper arm + forearm + wrist of the official model, about 2.3 kg
        assert 0.2 < hand < 0.3
        for j in (w.j_shoulder, w.j_pan, w.j_tilt):
            info = p.getJointInfo(w.robot, j, physicsClientId=c)
            assert info[10] <= 20 and info[11] <= 2  # explicit force and velocity, not 50000


# ---------------------------------------------------------------- behaviours
def test_sphere_rolls_away_after_brief_contact(trials):
    t = trials["sphere"]
    touch = t.sensors[:, 3]
    k = t.first_contact
    assert k is not None and 4 <= k <= 8  # contact about 3 s into the reach, as in the paper
    assert touch.sum() <= 3  # brief
    assert touch[k + 3 :].sum() == 0  # then no contact...
    d = t.displacement
    assert d[-1] > 0.3  # ...while it rolls away from the hand
    assert np.all(np.diff(d[k : k + 8]) > 0)  # moving away, cycle after cycle


def test_box_slides_with_continuous_contact(trials):
    t = trials["box"]
    k = t.first_contact
    assert k is not None
    assert t.sensors[k:, 3].min() == 1.0  # continuous contact from first touch to the end
    d = t.displacement
    moving = np.flatnonzero(np.diff(d) > 0.005)
    assert d[-1] > 0.1 and moving.size >= 3
    assert np.all(t.sensors[moving + 1, 3] == 1.0)  # it moves only while pushed
    assert np.all(np.abs(np.diff(d[-8:])) < 1e-3)  # and stops when the hand stops


@pytest.mark.parametrize("name", ["cylinder", "fixed-box"])
def test_fixed_objects_stop_the_arm(trials, name):
    t = trials[name]
    assert t.displacement.max() < 1e-6  # never moves
    k = t.first_contact
    assert k is not None and t.sensors[k:, 3].min() == 1.0  # continuous contact
    final = t.sensors[-1, 0]
    assert final > 0.05  # stopped short of the target (the front, scaled 0)...
    assert abs(t.targets[-1] - final) > 0.05
    assert np.ptp(t.sensors[k + 1 :, 0]) < 0.02  # ...and held there


def test_rolling_cylinder_turns_about_its_axis(trials):
    t = trials["rolling-cylinder"]
    k = t.first_contact
    assert k is not None
    assert t.displacement[-1] > 0.1
    ratio = rolling_ratio(t)
    assert np.nanmedian(ratio[k : k + 4]) > 0.7  # it rolls as it moves away


def test_sliding_cylinder_translates_without_turning(trials):
    t = trials["sliding-cylinder"]
    k = t.first_contact
    assert k is not None
    assert t.displacement[-1] > 0.05
    pushed = (t.sensors[:, 3] == 1) & ~np.isnan(rolling_ratio(t))
    assert pushed.sum() >= 3
    ratio = rolling_ratio(t)[pushed]
    # While the hand pushes it head-on it slides; when the hand's arc turns away at the end of the
    # contact it is nudged sideways and may roll a little (see icubwords_lib.sim.objects).
    assert np.median(ratio) < 0.3 and np.sum(ratio < 0.1) >= 3


def test_objects_at_rest_stay_put_without_the_arm():
    with World("rolling-cylinder") as w:
        r0 = w.reset()
        lo, _ = w.shoulder_limits
        for _ in range(6):
            r = w.step((1.4 - lo) / 2.806)  # hold the start posture: the arm never reaches it
        assert np.linalg.norm(r.object_xyz - r0.object_xyz) < 2e-3


# ---------------------------------------------------------------- sensors
def test_readings_are_scaled_and_in_range(trials):
    for t in trials.values():
        assert t.sensors.shape == (30, 5)
        assert np.all((t.sensors >= 0) & (t.sensors <= 1))
        assert set(np.unique(t.sensors[:, 3])) <= {0.0, 1.0}
        assert np.allclose(np.diff(t.t), 0.5)


@pytest.mark.parametrize("fixation", vision.FIXATION_MODES)
def test_fixation_keeps_the_object_near_its_aim_point(fixation):
    settings = WorldSettings(fixation=fixation)
    for name in ("sphere", "box", "cylinder"):
        with World(name, settings=settings) as w:
            r = w.reset()
            offsets = [r.image_centre_offset_px]
            for target in scripted_targets()[:29]:
                lo, hi = w.shoulder_limits
                r = w.step((target - lo) / (hi - lo))
                offsets.append(r.image_centre_offset_px)
        assert all(o is not None for o in offsets), name  # never lost from view
        worst = max(np.hypot(*o) for o in offsets)
        assert worst < 0.35 * vision.IMAGE_WIDTH, (name, worst)
        assert np.hypot(*offsets[-1]) < 2.0  # centred once the object is at rest


def first_tilts(fixation: str) -> dict[str, float]:
    """Scaled neck tilt at t = 0 for the three training objects under one fixation mode."""
    settings = WorldSettings(fixation=fixation)
    out = {}
    for name in ("sphere", "box", "cylinder"):
        with World(name, settings=settings) as w:
            out[name] = float(w.reset().sensors[2])
    return out


def test_base_fixation_removes_the_height_cue_of_the_neck_tilt():
    # Centroid fixation: the tilt at t = 0 tells the 25 cm cylinder from the 7 cm box (measured 0.25).
    centroid = first_tilts("centroid")
    assert max(centroid.values()) - min(centroid.values()) > 0.2, centroid
    # Base fixation: the three objects stand at the same place, so the tilt hardly differs (0.04).
    base = first_tilts("base")
    assert max(base.values()) - min(base.values()) < 0.06, base


def test_base_fixation_holds_the_lowest_silhouette_row_at_base_row():
    with World("cylinder", settings=WorldSettings(fixation="base")) as w:
        w.reset()
        frame = w.eye_frame()
    rows = np.nonzero(frame.mask)[0]
    assert abs(rows.max() - vision.aim_px("base")[1]) <= 1.0
    assert frame.base_px == (pytest.approx(frame.centroid_px[0]), float(rows.max()))
    assert rows.min() > 0  # the default eye sees the whole 25 cm cylinder
    with World("cylinder", settings=WorldSettings(fixation="base", **NARROW_EYE)) as w:
        w.reset()
        frame = w.eye_frame()
    rows = np.nonzero(frame.mask)[0]
    assert abs(rows.max() - vision.BASE_ROW) <= 1.0  # row 40 of 48
    assert rows.min() == 0  # the narrow eye: the cylinder reaches the top of the image


def test_angular_error_aims_at_a_pixel():
    centre = ((vision.IMAGE_WIDTH - 1) / 2, (vision.IMAGE_HEIGHT - 1) / 2)
    assert vision.angular_error(centre) == (0.0, 0.0)
    assert vision.angular_error((10.0, 40.0), aim=(10.0, 40.0)) == pytest.approx((0.0, 0.0))
    pan, tilt = vision.angular_error((centre[0], vision.aim_px("base")[1] + 5), aim=vision.aim_px("base"))
    assert pan == pytest.approx(0.0) and tilt < 0  # below the aim point: look down
    f = vision.focal_px()
    assert vision.angular_error((centre[0] - f, centre[1])) == pytest.approx((np.pi / 4, 0.0))


def test_bad_fixation_mode():
    with pytest.raises(InputError, match="fixation 'eyes' is not allowed; allowed: centroid, base"):
        WorldSettings(fixation="eyes")


@pytest.mark.parametrize("name, paper", [("sphere", 0.87), ("box", 0.71)])
def test_roundness_matches_the_paper(trials, name, paper):
    assert abs(trials[name].sensors[0, 4] - paper) <= 0.05


def test_the_whole_cylinder_is_less_round_than_the_paper_says(trials):
    # a whole 25:4 silhouette has circularity 0.37 (docs/sweep.md): 0.43 +- 0.05 cannot be met
    assert trials["cylinder"].object_whole[0]
    assert trials["cylinder"].sensors[0, 4] == pytest.approx(0.379, abs=0.01)


def test_roundness_measure_on_ideal_masks():
    yy, xx = np.mgrid[:48, :64]
    disc = (xx - 32) ** 2 + (yy - 24) ** 2 <= 15**2
    assert vision.roundness(disc) == pytest.approx(0.86, abs=0.02)
    rect = np.zeros((48, 64), bool)
    rect[10:24, 10:34] = True  # 24 x 14, close to 12:7
    assert vision.roundness(rect) == pytest.approx(0.75, abs=0.03)
    assert vision.roundness(np.zeros((48, 64), bool)) == 0.0


def test_touch_reports_only_the_hand():
    with World("box") as w:
        w.reset()
        assert w.hand_link != w.j_shoulder
        names = p.getJointInfo(w.robot, w.hand_link, physicsClientId=w.client)[12].decode()
        assert names == robot.HAND_LINK


# ---------------------------------------------------------------- determinism and pictures
def test_bit_identical_reruns():
    a = run_trial("sphere", offset=(0.02, -0.01), scale=1.1)
    b = run_trial("sphere", offset=(0.02, -0.01), scale=1.1)
    assert np.array_equal(a.sensors, b.sensors)
    assert np.array_equal(a.object_xyz, b.object_xyz)


def test_pictures_do_not_change_the_physics():
    plain = run_trial("box", cycles=8)
    pictured = run_trial("box", cycles=8, frames=True, frame_size=(64, 48))
    assert np.array_equal(plain.sensors, pictured.sensors)
    viewer, eye = pictured.frames[0]
    assert viewer.shape == (48, 64, 3) and viewer.dtype == np.uint8
    assert eye.shape == (vision.IMAGE_HEIGHT, vision.IMAGE_WIDTH, 3)
    assert viewer.std() > 5  # a real picture, not a blank
    # pictures at chosen cycles only (Figure 3's): the same physics, the same pictures there
    some = run_trial("box", cycles=8, frames=True, frame_size=(64, 48), frame_cycles=(0, 5))
    assert np.array_equal(plain.sensors, some.sensors)
    assert [k for k, f in enumerate(some.frames) if f is not None] == [0, 5] and len(some.frames) == 8
    for k in (0, 5):
        assert all(np.array_equal(a, b) for a, b in zip(some.frames[k], pictured.frames[k], strict=True))


def test_offset_and_scale_change_the_object():
    with World("sphere", offset=(0.05, -0.03), scale=0.8) as w:
        r = w.reset()
        with World("sphere") as v:
            r0 = v.reset()
        assert np.allclose(r.object_xyz[:2] - r0.object_xyz[:2], [0.05, -0.03], atol=1e-6)
        assert r.object_xyz[2] - r0.object_xyz[2] == pytest.approx(-0.2 * 0.06, abs=1e-6)


# ---------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    "kwargs, fragment",
    [
        ({"obj": "ball"}, "unknown object 'ball'"),
        ({"offset": (0.3, 0.0)}, "off the desk"),
        ({"offset": (float("nan"), 0.0)}, "finite"),
        ({"scale": -1.0}, "positive finite"),
        ({"scale": float("inf")}, "positive finite"),
        ({"scale": 3.0}, "0.5 to 1.5"),
    ],
)
def test_bad_world_arguments(kwargs, fragment):
    with pytest.raises(InputError, match=fragment):
        World(**kwargs)


def test_get_object_returns_presets():
    assert get_object("fixed-box").fixed and get_object("box").word == 1
