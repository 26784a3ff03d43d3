"""The cue-conflict test on hand-made networks of known answer, and on a real one (docs/eyes_open.md)."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from icubwords_lib.base.errors import InputError
from icubwords_lib.experiments.cue_conflict import (
    BEHAVIOUR_TWINS,
    CueConflictResult,
    CueConflictSettings,
    cue_conflict_scores,
    cue_conflict_summary,
    expected_label,
    run_cue_conflict,
    swapped_trial,
)
from icubwords_lib.learning.files import load_controller_list
from icubwords_lib.learning.network import UNIT_NAMES
from icubwords_lib.reports.plots_cue_conflict import cue_conflict_figure, label_grid
from icubwords_lib.sim.recording import scripted_targets

#: The committed runs (read only).
COMMITTED = Path(__file__).resolve().parents[1] / "figures"
ROUND, TOUCH = UNIT_NAMES.index("roundness"), UNIT_NAMES.index("touch")
WORD1, WORD2, WORD3 = 5, 6, 7
#: Roundness between the rolling cylinder's (0.44-0.55 in the reach) and the box's (0.72-0.75).
THRESHOLD = 0.64


def hand_made(copies: str) -> dict[str, np.ndarray]:
    """A 1-hidden-unit network whose hidden unit reads one input at the current cycle:

    * ``copies="roundness"``: h = sigmoid(40 (roundness - 0.64)); word 1 follows h, word 3 its opposite,
      so a round-looking object gets label 1 and a thin-looking one label 3;
    * ``copies="touch"``: h = sigmoid(20 (touch - 0.5)); word 2 follows h, word 1 its opposite, so a
      touched object gets label 2 and an untouched one label 1.

    The shoulder output is constant, sigmoid(-6) = 0.0025: about the scripted reach's end (the
    front, scaled 0), so the arm reaches as in the scripted reach.
    """
    w_hx, k_h = np.zeros((1, 8)), np.zeros(1)
    w_yh, k_y = np.zeros((8, 1)), np.full(8, 6.0)  # every output sigmoid(-6), the shoulder too
    if copies == "roundness":
        w_hx[0, ROUND], k_h[0] = 40.0, 40.0 * THRESHOLD
        on, off = WORD1, WORD3
    else:
        w_hx[0, TOUCH], k_h[0] = 20.0, 10.0
        on, off = WORD2, WORD1
    w_yh[on, 0], k_y[on] = 12.0, 6.0  # h = 1: sigmoid(6); h = 0: sigmoid(-6)
    w_yh[off, 0], k_y[off] = -12.0, -6.0
    return {"w_hx": w_hx, "w_hh": np.zeros((1, 1)), "k_h": k_h, "w_yh": w_yh, "k_y": k_y}


@pytest.fixture(scope="module")
def hand_made_result():
    """Controller 0 copies roundness, controller 1 touch; four objects; twin and zero donors."""
    settings = CueConflictSettings(
        objects=("sphere", "rolling-cylinder", "cylinder", "fixed-box"), units=("roundness", "touch")
    )
    return run_cue_conflict([hand_made("roundness"), hand_made("touch")], settings)


def test_the_hand_made_networks_label_as_built(hand_made_result):
    r = hand_made_result
    assert [r.clean_label(n, 0) for n in ("sphere", "rolling-cylinder", "cylinder", "fixed-box")] == [
        1,
        3,
        3,
        1,
    ]
    # touch at the last cycle: the sphere and rolling cylinder are gone, the fixed objects stop the arm
    assert [r.clean_label(n, 1) for n in ("sphere", "rolling-cylinder", "cylinder", "fixed-box")] == [
        1,
        1,
        2,
        2,
    ]


def test_swapping_roundness_flips_the_roundness_copier_and_touch_does_not(hand_made_result):
    r = hand_made_result
    for name, clean in (("sphere", 1), ("rolling-cylinder", 3), ("cylinder", 3), ("fixed-box", 1)):
        assert r.label(name, "roundness", "twin", 0) == 4 - clean  # the twin looks the other way
        assert r.follows_donor(r.run(name, "roundness", "twin", 0)) is True
        for donor in ("twin", "zero"):
            assert r.label(name, "touch", donor, 0) == clean  # touch is not read by this network
        assert r.label(name, "roundness", "zero", 0) == 3  # roundness 0: thin
    assert r.follows_donor(r.run("sphere", "roundness", "zero", 0)) is None


def test_swapping_touch_flips_the_touch_copier_and_roundness_does_not(hand_made_result):
    r = hand_made_result
    for name in ("sphere", "rolling-cylinder", "cylinder", "fixed-box"):
        clean = r.clean_label(name, 1)
        assert r.label(name, "roundness", "twin", 1) == clean
        assert r.label(name, "roundness", "zero", 1) == clean
        assert r.label(name, "touch", "twin", 1) == clean  # the twin behaves alike: same touch at the end
        assert r.label(name, "touch", "zero", 1) == 1  # never touched: label 1


def test_the_summary_names_the_deciding_unit(hand_made_result):
    summary = cue_conflict_summary(hand_made_result)
    assert summary["by_unit"]["roundness"]["twin"] == {"changed": 0.5, "follows_donor": 0.5, "runs": 8}
    assert summary["by_unit"]["touch"]["twin"]["changed"] == 0.0
    assert summary["per_controller"][0]["decides"] == ["roundness"]
    assert summary["per_controller"][0]["changed"] == {"roundness": 0.75, "touch": 0.0}
    assert summary["per_controller"][1]["decides"] == ["touch"]
    assert summary["per_controller"][1]["changed"] == {"roundness": 0.0, "touch": 0.25}
    assert summary["labels"]["fixed-box"] == [1, 2]


def test_the_scores_count_the_paper_labels_per_controller(hand_made_result):
    scores = cue_conflict_scores(hand_made_result)
    assert [expected_label(n) for n in ("sphere", "rolling-cylinder", "cylinder", "fixed-box")] == [
        1,
        1,
        3,
        3,
    ]
    # clean labels: roundness copier 1, 3, 3, 1; touch copier 1, 1, 2, 2
    assert scores["label.sphere.clean"].value == 1.0
    assert scores["label.rolling-cylinder.clean"].value == 0.5
    assert scores["label.fixed-box.clean"].value == 0.0
    assert scores["label.cylinder.clean"].value == 0.5
    # roundness read as 0: the roundness copier says 3 for all, the touch copier is unmoved
    assert scores["label.fixed-box.zero"].value == 0.5 and scores["label.sphere.zero"].value == 0.5
    assert scores["changed.roundness.twin"].value == 0.5  # all four runs of one of the two controllers
    assert scores["changed.roundness.twin"].low == 0.0 and scores["changed.roundness.twin"].high == 1.0
    assert scores["changed.touch.zero"].controllers == 2


def test_clean_runs_keep_their_traces_and_the_result_round_trips(hand_made_result):
    run = hand_made_result.clean_run("fixed-box", 1)
    assert len(run.cycle_labels) == len(run.roundness_prediction) == len(run.touch) == 30
    assert run.cycle_labels[-1] == run.label == 2 and max(run.touch) == 1
    assert all(len(r.cycle_labels) == 0 for r in hand_made_result.swapped)
    back = CueConflictResult.from_json(json.loads(json.dumps(hand_made_result.to_json())))
    assert back == hand_made_result
    with pytest.raises(InputError, match="not a cue-conflict result"):
        CueConflictResult.from_json({"settings": {}})


def test_only_what_the_network_reads_is_replaced():
    params = hand_made("roundness")
    clean = swapped_trial(params, "cylinder")
    swapped = swapped_trial(params, "cylinder", "roundness", np.full(30, 0.9))
    assert np.all(swapped.inputs[:, ROUND] == 0.9)  # the network read the donor's trace...
    np.testing.assert_array_equal(swapped.trial.sensors, clean.trial.sensors)  # ...the world is the same
    assert swapped.trial.sensors[:, ROUND].max() < 0.5
    assert (clean.label, swapped.label) == (3, 1)
    shoulder = swapped_trial(params, "cylinder", "shoulder", np.zeros(30))
    assert np.all(shoulder.inputs[:, 0] == 0.0)  # it reads the arm at the front...
    np.testing.assert_array_equal(shoulder.trial.sensors, clean.trial.sensors)
    assert shoulder.trial.sensors[-1, 0] > 0.05  # ...where the cylinder stops it short


def test_the_figure_shows_every_run(hand_made_result, tmp_path):
    grid, names = label_grid(hand_made_result, "twin")
    assert grid.shape == (4 * 3, 2) and names[:3] == ["sphere", "  roundness", "  touch"]
    assert grid[:, 0].tolist() == [1, 3, 1, 3, 1, 3, 3, 1, 3, 1, 3, 1]
    fig = cue_conflict_figure(hand_made_result, tmp_path / "cue.png")
    assert (tmp_path / "cue.png").stat().st_size > 1000 and len(fig.axes) == 2


def test_the_hand_made_arm_reaches_the_front():
    assert scripted_targets()[-1] == 0.0  # the reach ends at roll 0, the lower end of the joint's range
    touch = swapped_trial(hand_made("touch"), "cylinder")
    assert touch.trial.sensors[-1, 3] == 1.0 and np.all(touch.outputs[:, 0] < 0.003)


def test_settings_are_checked():
    with pytest.raises(InputError, match="unit"):
        CueConflictSettings(units=("colour",))
    with pytest.raises(InputError, match="object"):
        CueConflictSettings(objects=("teapot",))
    assert set(BEHAVIOUR_TWINS) >= set(CueConflictSettings().objects)
    s = CueConflictSettings(seed=3)
    assert s.offset("box", 1, 0) == CueConflictSettings(seed=3).offset("box", 1, 0)
    assert s.offset("box", 1, 0) != s.offset("box", 2, 0) and max(map(abs, s.offset("box", 1, 0))) <= 0.005


def test_a_real_controller_is_deterministic_and_the_same_with_two_workers():
    """A committed controller, the fixed box and its twin, roundness swapped; the scripted donor too."""
    controllers, _ = load_controller_list(COMMITTED / "desk-wordless-noise0.1-feedback" / "controllers.npz")
    s = CueConflictSettings(objects=("fixed-box",), units=("roundness",), donors=("twin", "zero"))
    one = run_cue_conflict(controllers[:2], s)
    two = run_cue_conflict(controllers[:2], s, workers=2)
    assert one == two and len(one.swapped) == 4 and len(one.clean) == 4  # fixed box and cylinder
    scripted = run_cue_conflict(controllers[:1], dataclasses.replace(s, donor_source="scripted"))
    assert {r.label for r in one.swapped + scripted.swapped} <= {1, 2, 3}
