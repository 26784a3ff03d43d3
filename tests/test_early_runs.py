"""Battery trials started while the controllers train (early_runs): the same outcomes as after."""

from __future__ import annotations

import numpy as np

from icubwords_lib.experiments import battery as E
from icubwords_lib.experiments.early_runs import EarlyRuns, early_runs
from icubwords_lib.learning.network import init_params
from icubwords_lib.learning.training import train_replications
from icubwords_lib.sim.world import DEFAULT_SETTINGS


def _dicts(battery: E.BatteryResult) -> list[dict]:
    return [o.__dict__ for o in battery.outcomes]


def test_early_trials_give_the_outcomes_of_a_battery_run_after_training():
    ctrls = [init_params(np.random.default_rng(r), scale=1.0) for r in range(3)]
    test = E.BatterySettings(trials=2, cycles=8)
    conditions = ("ling", "noling")
    after = E.run_battery(ctrls, test, conditions=conditions, workers=1)
    with early_runs(2, test, DEFAULT_SETTINGS, conditions) as early:
        assert isinstance(early, EarlyRuns)
        early.submit(2, ctrls[2])  # controllers 2 and 0 "finish training" first, 1 never does
        early.submit(0, ctrls[0])
        moved = {k: np.array(v) for k, v in ctrls[0].items()}
        moved["k_y"][0] = np.nextafter(moved["k_y"][0], np.inf)  # one ulp: not the same controller
        assert early.take(0, moved) is None and early.take(1, ctrls[1]) is None
        assert early.take(0, ctrls[0]) is not None and early.started == 2
        seen = []
        with_early = E.run_battery(
            ctrls, test, conditions=conditions, settings=DEFAULT_SETTINGS, early=early, progress=seen.append
        )
    assert _dicts(with_early) == _dicts(after)
    assert sum(seen) == len(after.outcomes) == 2 * 3 * 2


def test_trials_started_for_other_parameters_or_settings_are_not_used():
    ctrls = [init_params(np.random.default_rng(r), scale=1.0) for r in range(2)]
    test = E.BatterySettings(trials=1, cycles=6)
    after = E.run_battery(ctrls, test, conditions=("ling",), workers=1)
    with early_runs(2, test, DEFAULT_SETTINGS, ("ling",)) as early:
        early.submit(0, ctrls[1])  # the wrong controller's weights under index 0
        got = E.run_battery(ctrls, test, conditions=("ling",), early=early)
        assert _dicts(got) == _dicts(after)
        other = E.BatterySettings(trials=1, cycles=5)  # other settings: the early trials are ignored
        assert not early.matches(other, DEFAULT_SETTINGS, ("ling",))
        assert len(E.run_battery(ctrls, other, conditions=("ling",), early=early).outcomes) == 2
    with early_runs(1, test, DEFAULT_SETTINGS) as none:
        assert none is None  # one worker: nothing runs beside the training


def test_the_trainer_hands_over_each_replication_when_it_stops_with_its_final_weights():
    rng = np.random.default_rng(0)
    s = rng.uniform(0.2, 0.8, size=(2, 6, 8))
    handed: dict[int, dict] = {}
    result = train_replications(
        s, 3, seed=0, max_epochs=40, keep="best-sse", on_done=lambda r, p: handed.setdefault(r, p)
    )
    assert sorted(handed) == [0, 1, 2]
    for r in range(3):
        for name, arr in handed[r].items():
            assert np.array_equal(arr, result.params[name][r])
