"""The sliding probe that slides: ``sliding-cylinder`` in the scripted reach.

The paper's Figure 8B: the cylinder turned 90 degrees "can easily slide but not roll" and "tends to
slide while in contact with the arm". Target: touched for at least 20 of 30 cycles, turned less
than 0.35 rad, at the battery's 5 mm jitter too; the other presets stay as they were.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from icubwords_lib.sim.objects import (
    LOW_FRICTION_SLIDING_CYLINDER,
    PAPER_PROBE_LABELS,
    PROBE_OBJECTS,
    ROLLING_CYLINDER,
    SLIDING_CYLINDER,
    get_object,
)
from icubwords_lib.sim.recording import run_trial

#: The issue's target for the sliding probe in the scripted reach.
MIN_CONTACT_CYCLES, MAX_TURN_RAD = 20, 0.35


@pytest.mark.parametrize(
    "offset", [(0.0, 0.0), (0.005, 0.005), (-0.005, 0.005), (0.005, -0.005), (-0.005, -0.005)]
)
def test_the_sliding_probe_stays_in_contact_and_does_not_turn(offset):
    t = run_trial("sliding-cylinder", offset=offset)
    assert t.contact_cycles >= MIN_CONTACT_CYCLES, t.contact_cycles
    assert t.turn.max() < MAX_TURN_RAD, t.turn.max()  # about any axis, rolling included


def test_the_sliding_probe_slides_while_pushed_like_the_box(trials):
    t = trials["sliding-cylinder"]
    k = t.first_contact
    assert k is not None and t.sensors[k:, 3].min() == 1.0  # continuous contact to the end, as the box
    d = t.displacement
    moving = np.flatnonzero(np.diff(d) > 0.005)
    assert d[-1] > 0.1 and moving.size >= 3
    assert np.all(t.sensors[moving + 1, 3] == 1.0)  # it moves only while pushed
    assert np.all(np.abs(np.diff(d[-8:])) < 1e-3)  # and stops when the hand stops


def test_with_the_rolling_probes_contact_the_sliding_probe_loses_the_hand(trials):
    # Why the sliding probe's contact resists rolling: measured 7 cycles of contact, 0.79 rad of turn.
    t = trials["low-friction-sliding-cylinder"]
    assert t.contact_cycles < MIN_CONTACT_CYCLES
    assert t.turn[-1] > MAX_TURN_RAD


def test_rolling_probe_still_rolls_away(trials):
    t = trials["rolling-cylinder"]
    assert t.contact_cycles <= 3  # a brief touch
    assert t.displacement[-1] > 0.3  # then it rolls away


def test_the_sliding_probe_differs_from_the_low_friction_one_in_its_desk_contact_only():
    changed = {
        f.name
        for f in dataclasses.fields(SLIDING_CYLINDER)
        if getattr(SLIDING_CYLINDER, f.name) != getattr(LOW_FRICTION_SLIDING_CYLINDER, f.name)
    }
    assert changed == {"name", "rolling_friction", "spinning_friction"}
    assert get_object("sliding-cylinder") is SLIDING_CYLINDER


def test_the_probes_and_their_contact_parameters():
    assert PROBE_OBJECTS == ("rolling-cylinder", "sliding-cylinder", "fixed-box")
    assert set(PAPER_PROBE_LABELS) == set(PROBE_OBJECTS)
    s, r = LOW_FRICTION_SLIDING_CYLINDER, ROLLING_CYLINDER
    assert (s.axis_angle_deg, s.lateral_friction, s.rolling_friction, s.spinning_friction) == (
        90.0,
        0.5,
        2e-3,
        2e-3,
    )
    assert (r.axis_angle_deg, r.lateral_friction, r.rolling_friction, r.spinning_friction) == (
        0.0,
        0.8,
        2e-3,
        2e-3,
    )
    assert (s.mass, r.mass, s.size, r.size) == (0.2, 0.2, (0.04, 0.25), (0.04, 0.25))
    assert (SLIDING_CYLINDER.rolling_friction, SLIDING_CYLINDER.spinning_friction) == (0.02, 0.02)
