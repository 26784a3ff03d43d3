"""The world's scripted trials are bit-identical to the recorded ones of tests/data/scripted_trials.npz."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from icubwords_lib.sim.objects import OBJECT_NAMES
from icubwords_lib.sim.recording import run_trial
from icubwords_lib.sim.world import WorldSettings

#: The six scripted trials recorded by commit dfcaa89 (before the batched queries of a physics step).
REFERENCE = Path(__file__).resolve().parent / "data" / "scripted_trials.npz"
FIELDS = ("sensors", "object_xyz", "object_quat", "object_velocity", "object_angular_velocity", "targets")


#: The world the reference was recorded in: the default world of dfcaa89 (centroid fixation, the
#: eye drawn by TinyRenderer).
REFERENCE_WORLD = WorldSettings(fixation="centroid", eye_renderer="tinyrenderer")
#: The presets the reference holds, by the name it stores them under (its "sliding-cylinder" is
#: today's low-friction one; presets made later have no reference).
REFERENCE_OBJECTS = {
    "sphere": "sphere",
    "box": "box",
    "cylinder": "cylinder",
    "rolling-cylinder": "rolling-cylinder",
    "sliding-cylinder": "low-friction-sliding-cylinder",
    "fixed-box": "fixed-box",
}


def test_the_reference_objects_are_presets():
    assert set(REFERENCE_OBJECTS.values()) <= set(OBJECT_NAMES)


@pytest.mark.parametrize("name", REFERENCE_OBJECTS)
def test_the_scripted_trial_is_bit_identical_to_the_recorded_one(name):
    trial = run_trial(REFERENCE_OBJECTS[name], settings=REFERENCE_WORLD)
    with np.load(REFERENCE, allow_pickle=False) as ref:
        for field in FIELDS:
            assert np.array_equal(getattr(trial, field), ref[f"{name}/{field}"]), field
