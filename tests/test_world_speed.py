"""The faster world gives the same trials: bit-identical to the code before issue 21's changes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from icubwords_lib.objects import OBJECT_NAMES

#: The six scripted trials recorded by commit dfcaa89 (before the batched queries of a physics step).
REFERENCE = Path(__file__).resolve().parent / "data" / "scripted_trials.npz"
FIELDS = ("sensors", "object_xyz", "object_quat", "object_velocity", "object_angular_velocity", "targets")


#: The presets the reference holds (those made later, as ``sliding-cylinder-v2``, have no reference).
REFERENCE_OBJECTS = ("sphere", "box", "cylinder", "rolling-cylinder", "sliding-cylinder", "fixed-box")


def test_the_reference_objects_are_presets():
    assert set(REFERENCE_OBJECTS) <= set(OBJECT_NAMES)


@pytest.mark.parametrize("name", REFERENCE_OBJECTS)
def test_the_scripted_trial_is_bit_identical_to_the_recorded_one(trials, name):
    with np.load(REFERENCE, allow_pickle=False) as ref:
        for field in FIELDS:
            assert np.array_equal(getattr(trials[name], field), ref[f"{name}/{field}"]), field
