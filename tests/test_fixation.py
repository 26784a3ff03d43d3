"""Desk fixation and the whole-view eye: the world as the paper describes it (icubwords_lib.sim.vision)."""

from __future__ import annotations

import numpy as np
import pytest

from icubwords_lib.base.errors import InputError
from icubwords_lib.sim import vision
from icubwords_lib.sim.objects import OBJECT_NAMES, TRAINING_OBJECTS
from icubwords_lib.sim.recording import run_trial
from icubwords_lib.sim.world import NARROW_EYE, WHOLE_VIEW_EYE, WorldSettings

DESK = WorldSettings(fixation="desk", **WHOLE_VIEW_EYE)
#: Measured median pre-contact roundness with DESK (docs/sweep.md): the numbers the docs quote.
DOCUMENTED_ROUNDNESS = {"sphere": 0.896, "box": 0.762, "cylinder": 0.377}


@pytest.fixture(scope="module")
def desk_trials():
    """The scripted reach, 9 cycles (first contact at cycle 6), for every object and probe."""
    return {name: run_trial(name, cycles=9, settings=DESK) for name in OBJECT_NAMES}


def _pre_contact(trial):
    fc = trial.first_contact
    return slice(0, len(trial.t) if fc is None else fc)


def test_desk_fixation_gives_the_same_non_roundness_sensors_before_contact(desk_trials):
    trials = [desk_trials[n] for n in TRAINING_OBJECTS]
    n = min(t.first_contact for t in trials)
    assert n >= 4  # several pre-contact cycles to compare
    pre = np.stack([t.sensors[:n, :4] for t in trials])
    assert np.ptp(pre, axis=0).max() < 1e-3
    # and the tilt is not pinned at a joint limit: it follows the object's position
    moved = run_trial("sphere", offset=(0.05, 0.0), cycles=2, settings=DESK)
    assert abs(moved.sensors[0, 2] - trials[0].sensors[0, 2]) > 1e-3


def test_centroid_fixation_tells_the_objects_apart_before_contact():
    # the confound desk fixation removes: with centroid fixation the tilt at t = 0 differs by height
    centroid = WorldSettings(fixation="centroid", **WHOLE_VIEW_EYE)
    tilts = [run_trial(n, cycles=2, settings=centroid).sensors[0, 2] for n in TRAINING_OBJECTS]
    assert np.ptp(tilts) > 0.1


def test_every_object_and_probe_is_whole_in_view_before_contact(desk_trials):
    for name, trial in desk_trials.items():
        pre = _pre_contact(trial)
        assert trial.object_whole[pre].all(), name


def test_the_narrow_camera_of_version_0_2_cuts_the_cylinder():
    trial = run_trial("cylinder", cycles=2, settings=WorldSettings(fixation="desk", **NARROW_EYE))
    assert not trial.object_whole.any()


def test_roundness_is_the_documented_one(desk_trials):
    for name, value in DOCUMENTED_ROUNDNESS.items():
        trial = desk_trials[name]
        assert np.median(trial.sensors[_pre_contact(trial), 4]) == pytest.approx(value, abs=0.01), name


def test_whole_in_view_of_masks():
    mask = np.zeros((10, 12), dtype=bool)
    assert not vision.whole_in_view(mask)  # nothing in view
    mask[3:6, 4:8] = True
    assert vision.whole_in_view(mask)
    mask[0, 5] = True
    assert not vision.whole_in_view(mask)  # touches the top border


@pytest.mark.parametrize(
    "kwargs",
    [
        {"fixation": "eye"},
        {"eye_fov_deg": 0.0},
        {"eye_fov_deg": float("nan")},
        {"eye_width": 8},
        {"eye_height": 50.5},
        {"eye_width": True},
    ],
)
def test_bad_camera_or_fixation_is_refused(kwargs):
    with pytest.raises(InputError):
        WorldSettings(**kwargs)
