"""Open-loop control, the success test, the trial variation, and worker-count independence."""

from __future__ import annotations

import math

import numpy as np
import pytest

from icubwords_lib.base.checks import check_workers
from icubwords_lib.base.errors import InputError
from icubwords_lib.experiments import battery as E
from icubwords_lib.experiments.open_loop import OpenLoopTrial, open_loop_trial
from icubwords_lib.learning.network import init_params
from icubwords_lib.sim.world import path_direction


def constant_controller(shoulder: float, words=(0.9, 0.05, 0.05)) -> dict:
    """A controller whose outputs are constants: shoulder target ``shoulder``, the given word outputs."""
    params = init_params(np.random.default_rng(0))
    params["w_yh"][:] = 0.0
    outputs = np.array([shoulder, 0.5, 0.5, 0.0, 0.5, *words])
    outputs = np.clip(outputs, 1e-6, 1 - 1e-6)
    params["k_y"][:] = -np.log(outputs / (1 - outputs))  # y = sigmoid(-k) = outputs
    return params


def test_policy_word_input_ling_then_self_generated():
    params = init_params(np.random.default_rng(1), scale=1.0)
    tr = open_loop_trial(params, "box", word=1, cycles=4)
    assert tr.inputs.shape == (4, 8) and tr.outputs.shape == (4, 8) and tr.hidden.shape == (4, 10)
    assert np.array_equal(tr.inputs[0, 5:], [0, 0.1, 0])  # the word at t = 0, as in training (0.1 m*)
    assert np.allclose(tr.inputs[1:, 5:], tr.outputs[:-1, 5:])  # then its own word output
    assert np.allclose(tr.inputs[:, :5], tr.trial.sensors)  # the real sensors


def test_policy_noling_and_no_roundness():
    params = init_params(np.random.default_rng(2), scale=1.0)
    tr = open_loop_trial(params, "sphere", word=None, roundness_input=False, cycles=3, word_feedback=False)
    assert np.all(tr.inputs[:, 5:] == 0) and np.all(tr.inputs[:, 4] == 0)
    fed = open_loop_trial(params, "sphere", word=None, cycles=3)  # default: own word output fed back
    assert np.all(fed.inputs[0, 5:] == 0) and np.allclose(fed.inputs[1:, 5:], fed.outputs[:-1, 5:])
    assert np.all(tr.trial.sensors[:, 4] > 0.5)  # the eye still sees the sphere


def test_network_shoulder_output_drives_the_arm():
    tr = open_loop_trial(constant_controller(0.35), "cylinder", cycles=12)
    assert np.allclose(tr.trial.targets, 0.35, atol=1e-9)
    assert tr.trial.sensors[-1, 0] == pytest.approx(0.35, abs=0.01)  # the PID reached the target
    tr2 = open_loop_trial(constant_controller(0.0), "cylinder", cycles=16)
    assert tr2.trial.sensors[-1, 0] > 0.2  # the fixed cylinder stops the arm short of 0


def make_trial(final_words) -> OpenLoopTrial:
    outputs = np.zeros((3, 8))
    outputs[-1, 5:] = final_words
    return OpenLoopTrial(
        trial=None,
        word=None,
        roundness_input=True,
        inputs=np.zeros((3, 8)),
        outputs=outputs,
        hidden=np.zeros((3, 10)),
    )


@pytest.mark.parametrize(
    "words, word, ok",
    [
        ((0.95, 0.05, 0.0), 0, True),
        ((0.91, 0.09, 0.09), 0, True),
        ((0.89, 0.0, 0.0), 0, False),  # a word unit 0.11 from its target
        ((0.95, 0.11, 0.0), 0, False),
        ((0.05, 0.95, 0.0), 0, False),
        ((0.0, 0.0, 1.0), 2, True),
    ],
)
def test_success_test(words, word, ok):
    tr = make_trial(words)
    assert tr.success(word, 0.1) is ok
    assert tr.label == int(np.argmax(words)) + 1


def test_trial_conditions_are_seeded_and_in_range():
    test = E.BatterySettings()
    heading = path_direction()
    along = np.array([math.cos(heading), math.sin(heading)])
    for cond in E.CONDITIONS:
        seen = []
        for i in range(30):
            name, off, scale = E.trial_conditions(cond, 3, i, test)
            assert name == ("sphere", "box", "cylinder")[i % 3]
            assert (name, off, scale) == E.trial_conditions(cond, 3, i, test)  # same seed, same trial
            off = np.array(off)
            if cond == "position":
                across = off - (off @ along) * along
                assert abs(off @ along) <= 0.10 + 0.005 * 2 and np.all(np.abs(across) <= 0.0075)
            else:
                assert np.all(np.abs(off) <= 0.005)
            assert (0.8 <= scale <= 1.2) if cond == "size" else scale == 1.0
            seen.append(tuple(off))
        assert len(set(seen)) == 30  # trials differ
    assert E.trial_conditions("ling", 0, 0, test) != E.trial_conditions("ling", 1, 0, test)


def _reference_offsets(
    seed: int, stream: int, controller: int, index: int, jitter: float, cond: str = ""
) -> tuple:
    """The jitter as the battery, the probes and the cue conflict each drew it before
    :func:`~icubwords_lib.experiments.battery.jitter_offset` (the reference), with the battery's
    position and size draws continuing the same Generator."""
    rng = np.random.default_rng([seed, stream, controller, index])
    offset = rng.uniform(-jitter, jitter, size=2)
    scale = 1.0
    if cond == "position":
        heading = path_direction()
        offset = offset + rng.uniform(-0.07, 0.07) * np.array([math.cos(heading), math.sin(heading)])
    elif cond == "size":
        scale = float(rng.uniform(1.0 - 0.15, 1.0 + 0.15))
    return (float(offset[0]), float(offset[1])), scale


def test_jitter_offset_is_the_formula_each_experiment_drew_by_hand():
    import zlib

    from icubwords_lib.experiments.analysis import probe_offset
    from icubwords_lib.experiments.cue_conflict import CueConflictSettings
    from icubwords_lib.sim.objects import PROBE_OBJECTS

    for seed in (0, 7):
        for jitter in (0.005, 0.02):
            test = E.BatterySettings(seed=seed, jitter=jitter, position_range=0.07, size_range=0.15)
            cues = CueConflictSettings(seed=seed, jitter=jitter)
            for r in range(3):
                for i in range(12):
                    for k, cond in enumerate(E.CONDITIONS):
                        name, off, scale = E.trial_conditions(cond, r, i, test)
                        assert (off, scale) == _reference_offsets(seed, k, r, i, jitter, cond)
                    for k, name in enumerate(PROBE_OBJECTS):
                        assert (
                            probe_offset(test, name, r, i)
                            == _reference_offsets(seed, 100 + k, r, i, jitter)[0]
                        )
                    for name in cues.objects:
                        stream = zlib.crc32(name.encode())
                        assert cues.offset(name, r, i) == _reference_offsets(seed, stream, r, i, jitter)[0]


def test_battery_identical_for_one_and_two_workers():
    ctrls = [constant_controller(0.3), init_params(np.random.default_rng(5), scale=1.0)]
    test = E.BatterySettings(trials=2, cycles=10)  # a third of a trial: enough to compare the outcomes
    one = E.run_battery(ctrls, test, conditions=("ling", "position"), workers=1)
    two = E.run_battery(ctrls, test, conditions=("ling", "position"), workers=2)
    assert [o.__dict__ for o in one.outcomes] == [o.__dict__ for o in two.outcomes]
    assert one.success("ling").shape == (2, 2)
    s = E.battery_summary(one)
    assert set(s["conditions"]) == {"ling", "position"}


def test_one_worker_entry_point_runs_the_battery_the_probes_and_the_sweep():
    """Every experiment's run is a RunTask of run_open_loop: the battery's NoLing trials are the sweep's
    NoLing runs of the same reading, and the probes' label counts are those of the sweep's probe runs."""
    import dataclasses

    from icubwords_lib.experiments.analysis import probe_statistics
    from icubwords_lib.experiments.open_loop import RunRecord, run_open_loop
    from icubwords_lib.experiments.protocol import PaperReading
    from icubwords_lib.findings.compare import REFERENCE_ROOT
    from icubwords_lib.findings.scores import label_counts
    from icubwords_lib.findings.sweep import SweepSettings
    from icubwords_lib.learning.files import load_controller_list
    from icubwords_lib.runs.sweep_runner import unit_tasks

    params = load_controller_list(REFERENCE_ROOT / "controllers.npz")[0][0]  # a trained controller
    reading = PaperReading("desk", "zero", False, 0.0)
    settings = SweepSettings(trials=3, replications=1)  # the probes run the full 30 cycles
    test = dataclasses.replace(reading.battery(settings.trials, settings.seed), cycles=settings.cycles)
    battery = E.run_battery([params], test, conditions=("noling",), settings=reading.world())
    for rec in battery.outcomes:
        assert isinstance(rec, RunRecord) and len(rec.labels) == settings.cycles
        assert rec == run_open_loop(E.battery_task("noling", 0, rec.index, params, test, reading.world()))
    sweep_records = [run_open_loop(t) for t in unit_tasks(reading, "noword", [params], settings)]
    assert [r for r in sweep_records if r.kind == "noling"] == battery.outcomes
    counts = probe_statistics([params], settings.probe_trials, test, settings=reading.world())
    for name, stat in counts.items():
        probes = [r for r in sweep_records if r.kind == "probe" and r.object_name == name]
        assert tuple(stat["counts"]) == label_counts(probes)
    assert len({r.final_label for r in sweep_records}) > 1  # the labels differ: the counts can tell


def test_battery_counts_the_trials_in_which_the_hand_touched_the_object():
    # Target 0 (scaled): the arm sweeps to the front through every object; 0.5: it stays out at the side.
    reach, stay = constant_controller(0.0), constant_controller(0.5)
    battery = E.run_battery([reach, stay], E.BatterySettings(trials=3), conditions=("noling",))
    assert battery.touched("noling").tolist() == [[True] * 3, [False] * 3]
    summary = E.battery_summary(battery)["conditions"]["noling"]
    assert summary["touched"] == [1.0, 0.0]
    assert summary["touched_by_object"] == {"sphere": [1.0, 0.0], "box": [1.0, 0.0], "cylinder": [1.0, 0.0]}


@pytest.mark.parametrize(
    "call",
    [
        lambda: E.BatterySettings(trials=0).validate(),
        lambda: E.BatterySettings(jitter=float("nan")).validate(),
        lambda: E.trial_conditions("sideways", 0, 0, E.BatterySettings()),
        lambda: check_workers(0),
        lambda: E.run_battery([], E.BatterySettings(trials=1), conditions=("nope",)),
    ],
)
def test_bad_arguments(call):
    with pytest.raises(InputError):
        call()


def test_policy_noling_word_feedback_option():
    """word_feedback: no word at t = 0, then the network's own word output; on by default."""
    assert E.BatterySettings().noling_word_feedback is True
    params = init_params(np.random.default_rng(2), scale=1.0)
    tr = open_loop_trial(params, "sphere", word=None, word_feedback=True, cycles=4)
    assert np.all(tr.inputs[0, 5:] == 0)
    assert np.allclose(tr.inputs[1:, 5:], tr.outputs[:-1, 5:]) and np.any(tr.inputs[1:, 5:] != 0)
    assert np.allclose(tr.inputs[:, :5], tr.trial.sensors)


def test_policy_ling_start_word_option():
    """start_word scales the word given at t = 0; the default is 0.1, as in training; bad values raise."""
    assert E.BatterySettings().ling_start_word == 0.1
    params = init_params(np.random.default_rng(1), scale=1.0)
    tr = open_loop_trial(params, "box", word=1, start_word=0.1, cycles=3)
    assert np.allclose(tr.inputs[0, 5:], [0, 0.1, 0])
    assert np.allclose(tr.inputs[1:, 5:], tr.outputs[:-1, 5:])
    for bad in (0.0, 1.5, math.nan):
        with pytest.raises(InputError):
            E.BatterySettings(ling_start_word=bad).validate()
