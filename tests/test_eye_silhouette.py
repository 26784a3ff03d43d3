"""The analytic eye against TinyRenderer, and the eye_renderer setting that chooses it."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

from icubwords_lib.base.errors import InputError
from icubwords_lib.base.stage_cache import stage_key
from icubwords_lib.experiments.reproduce_settings import ReproduceSettings, results_settings
from icubwords_lib.runs import stages
from icubwords_lib.sim import silhouette, vision
from icubwords_lib.sim.objects import OBJECT_NAMES, get_object
from icubwords_lib.sim.recording import run_trial, scripted_targets
from icubwords_lib.sim.world import DEFAULT_SETTINGS, World, WorldSettings, p

FIGURES = Path(__file__).resolve().parents[1] / "figures"

#: The default world's JSON before the eye_renderer field existed (the key of every committed run).
WORLD_JSON_BEFORE_EYE_RENDERER = {
    "cycle": 0.5,
    "desk_friction": 0.5,
    "desk_near_edge": 0.2,
    "desk_size": [1.2, 1.6],
    "desk_top": 0.775,
    "eye_fov_deg": 70.0,
    "eye_height": 96,
    "eye_width": 128,
    "fixation": "centroid",
    "gravity": -9.81,
    "hand_friction": 0.6,
    "neck_force": 20.0,
    "neck_max_speed": 3.0,
    "object_angle_deg": -15.0,
    "object_radius": 0.34,
    "root_height": 0.6,
    "shoulder_kd": 3.0,
    "shoulder_ki": 15.0,
    "shoulder_kp": 30.0,
    "shoulder_max_torque": 6.0,
    "shoulder_speed": 0.45,
    "shoulder_start": 1.4,
    "solver_iterations": 30,
    "time_step": 0.01,
}


def both_eyes_on_the_scripted_reach(name: str, fixation: str) -> list[dict]:
    """Per cycle of the scripted reach of ``name`` (TinyRenderer's world, ``fixation``): both eyes'
    masks and measures (centroid and fixated point None where the object is out of view)."""
    rows = []
    with World(name, settings=WorldSettings(fixation=fixation, eye_renderer="tinyrenderer")) as w:
        w.reset()
        lo, hi = w.shoulder_limits
        script = scripted_targets()
        for k in range(len(script)):
            drawn, computed = w.rendered_eye_frame(), w.analytic_eye_frame()
            seen = drawn.centroid_px is not None and computed.centroid_px is not None
            rows.append(
                {
                    "pixels": int(drawn.mask.sum()),
                    "differ": int((drawn.mask ^ computed.mask).sum()),
                    "roundness": abs(drawn.roundness - computed.roundness),
                    "centroid": math.dist(drawn.centroid_px, computed.centroid_px) if seen else None,
                    "fixation": math.dist(w._fixated_point(drawn), w._fixated_point(computed))
                    if seen
                    else None,
                }
            )
            if k < len(script) - 1:
                w.step((script[k] - lo) / (hi - lo))
    return rows


@pytest.mark.parametrize("fixation", ["desk", "centroid"])
def test_the_analytic_eye_sees_what_tinyrenderer_draws_on_every_cycle_of_the_scripted_reach(fixation):
    """Masks within 1 % of the object's pixels, roundness within 0.005, centroid and fixated point
    within 0.5 pixel, on each of the 30 frames of every preset's reach, with the default (desk) and
    the centroid fixation.

    Measured (7 presets, 210 frames per fixation): with desk fixation every frame identical (the
    rolling cylinder leaves the view at cycle 14 after rolling off the desk: both eyes then see
    nothing); with centroid fixation 208 identical and two frames of the rolling cylinder differ
    by one pixel. At t = 0.5 s (350 pixels) a pixel centre lies 0.0006 pixel inside the polygon's
    edge (a rounding tie with TinyRenderer's float arithmetic); at t = 7.5 s the cylinder has rolled
    off the desk and lies on the floor 1.4 m from the eye (21 pixels): one pixel 0.04 pixel inside
    the edge (0.75 mm at that distance, below the margin bumps of pybullet's tessellated cylinder)
    is not drawn, which moves the roundness of that tiny silhouette by 0.03. For silhouettes under
    100 pixels (only that off-desk cylinder) the test therefore asks at most one differing pixel.
    """
    frames = identical = 0
    for name in OBJECT_NAMES:
        for k, row in enumerate(both_eyes_on_the_scripted_reach(name, fixation)):
            where = f"{name} cycle {k}: {row}"
            frames += 1
            identical += row["differ"] == 0
            if row["centroid"] is None:  # out of view: then for both eyes
                assert row["pixels"] == 0 and row["differ"] == 0, where
                continue
            assert row["centroid"] <= 0.5 and row["fixation"] <= 0.5, where
            if row["pixels"] >= 100:
                assert row["differ"] <= 0.01 * row["pixels"] and row["roundness"] <= 0.005, where
            else:
                assert row["differ"] <= 1, where
    assert frames == 30 * len(OBJECT_NAMES) and identical >= frames - 2


def test_an_analytic_eye_trial_moves_the_object_exactly_as_a_tinyrenderer_trial():
    """The eye only steers the neck, which never touches the object: the object's path is the same."""
    analytic = dataclasses.replace(DEFAULT_SETTINGS, eye_renderer="analytic")
    for name in ("box", "sphere"):
        drawn, computed = run_trial(name), run_trial(name, settings=analytic)
        assert np.array_equal(drawn.object_xyz, computed.object_xyz)
        assert np.array_equal(drawn.sensors, computed.sensors)  # identical masks on every cycle


def test_hull_directions_are_bullets_unit_sphere_points():
    d = silhouette.HULL_DIRECTIONS
    assert d.shape == (42, 3)
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0)
    # entries of btShapeHull's table (6 decimals): the south pole, the first ring vertex, an edge midpoint
    for point in ((0.0, 0.0, -1.0), (0.723608, -0.525725, -0.447219), (0.425323, -0.309011, -0.850654)):
        assert np.min(np.linalg.norm(d - np.array(point), axis=1)) < 1e-5


def test_visual_vertices_of_each_shape():
    box = silhouette.visual_vertices(get_object("box"))
    assert box.shape == (8, 3) and np.allclose(np.abs(box), [0.06, 0.035, 0.035])
    sphere = silhouette.visual_vertices(get_object("sphere"))
    assert np.allclose(np.linalg.norm(sphere, axis=1), 0.06)
    cyl = silhouette.visual_vertices(get_object("cylinder"))
    # a rim vertex (radius 2 cm, half length 12.5 cm) pushed out by the 1 mm margin
    assert np.all(np.abs(np.abs(cyl[:, 2]) - 0.125) <= 0.001 + 1e-12)
    assert np.all(np.hypot(cyl[:, 0], cyl[:, 1]) <= 0.02 + 0.001 + 1e-12)
    assert not cyl.flags.writeable


def test_convex_mask_takes_pixel_centres_inside_and_nothing_for_a_line():
    square = np.array([[2.0, 2.0], [5.0, 2.0], [5.0, 4.0], [2.0, 4.0], [3.0, 3.0]])
    mask = silhouette.convex_mask(square, 8, 6)
    assert mask.sum() == 4 * 3 and mask[2:5, 2:6].all()
    line = np.array([[1.0, 1.0], [2.0, 2.0], [3.0, 3.0]])
    assert not silhouette.convex_mask(line, 8, 6).any()


def test_image_points_of_a_camera_and_refusal_behind_its_near_plane():
    """A camera at the origin looking along +x: a point on its axis falls on TinyRenderer's pixel
    (width / 2, height / 2 - 1); a point behind the eye, or nearer than the near plane, has none."""
    view = p.computeViewMatrix([0, 0, 0], [1, 0, 0], [0, 0, 1])
    proj = p.computeProjectionMatrixFOV(70.0, 128 / 96, vision.NEAR, vision.FAR)
    clip = silhouette.clip_from_world(view, proj)
    ahead = silhouette.image_points(np.array([[1.0, 0.0, 0.0]]), clip, 128, 96, vision.NEAR)
    np.testing.assert_allclose(ahead, [[64.0, 47.0]], atol=1e-9)
    for x in (-1.0, 0.01):
        assert silhouette.image_points(np.array([[x, 0.0, 0.0]]), clip, 128, 96, vision.NEAR) is None


# ---------------------------------------------------------------- the setting
def test_eye_renderer_setting_is_checked():
    assert WorldSettings().eye_renderer == "analytic"
    assert vision.EYE_RENDERERS == ("tinyrenderer", "analytic")
    with pytest.raises(
        InputError, match=r"eye renderer 'opengl' is not allowed; allowed: tinyrenderer, analytic"
    ):
        WorldSettings(eye_renderer="opengl")


def test_a_world_from_before_the_eye_renderer_keeps_its_json_and_stage_keys():
    """A world with TinyRenderer's eye (every world before the field existed) has the JSON it had
    then, and a stored world without the field reads back as such; the analytic eye is in the key."""
    before = WorldSettings(fixation="centroid", eye_renderer="tinyrenderer")
    assert json.loads(json.dumps(before.to_json())) == WORLD_JSON_BEFORE_EYE_RENDERER
    assert WorldSettings.from_json(WORLD_JSON_BEFORE_EYE_RENDERER) == before
    assert DEFAULT_SETTINGS.to_json()["eye_renderer"] == "analytic"
    assert WorldSettings.from_json(DEFAULT_SETTINGS.to_json()) == DEFAULT_SETTINGS
    drawn = dataclasses.replace(DEFAULT_SETTINGS, eye_renderer="tinyrenderer")
    run = stages.Run(Path("x"), ReproduceSettings(), 1, False)
    drawn_run = stages.Run(Path("x"), ReproduceSettings(world=drawn), 1, False)
    assert stage_key(stages.record_key(run)) != stage_key(stages.record_key(drawn_run))
    back = ReproduceSettings.from_json(json.loads(json.dumps(ReproduceSettings(world=drawn).to_json())))
    assert back.world == drawn and "eye_renderer" not in ReproduceSettings(world=drawn).to_json()["world"]


@pytest.mark.parametrize("folder", [FIGURES, FIGURES / "desk-wordless-noise0.1-feedback"])
def test_every_stage_of_the_committed_runs_is_up_to_date(folder):
    """What ``reproduce --out figures`` checks before reusing a stage: its key equals its marker's."""
    run = stages.Run(folder, results_settings(folder), 1, False)
    for stage in stages.STAGES:
        marker = json.loads((folder / f".stage-{stage.name}.json").read_text())
        assert stage_key(stage.key(run)) == marker["key"], stage.name
