"""Analysis helpers: analysis-controller choice, PCA, separation, the meaning-map object."""

from __future__ import annotations

import numpy as np
import pytest

from icubwords_lib.experiments import analysis as A
from icubwords_lib.experiments.battery import BatteryResult, BatterySettings
from icubwords_lib.experiments.open_loop import RunRecord


def battery_with(rates: dict[str, list[float]], trials: int = 10) -> BatteryResult:
    n = len(next(iter(rates.values())))
    b = BatteryResult(test=BatterySettings(trials=trials), conditions=tuple(rates), n_controllers=n)
    for c, rs in rates.items():
        for r, rate in enumerate(rs):
            for i in range(trials):
                b.outcomes.append(
                    RunRecord(c, r, i, "sphere", 0, (1,), None, i < round(rate * trials), (0.8,))
                )
    return b


def test_choose_analysis_controller_best_in_generalisation():
    b = battery_with(
        {"ling": [1, 1, 1], "noling": [1, 1, 0.9], "position": [0.6, 0.9, 0.9], "size": [0.9, 0.8, 0.8]}
    )
    # means of position and size: 0.75, 0.85, 0.85 -> tie broken by NoLing (1.0 vs 0.9): controller 1
    assert A.choose_analysis_controller(b) == 1
    assert b.rates("position").tolist() == [0.6, 0.9, 0.9]


def test_pca_projects_on_largest_variance():
    rng = np.random.default_rng(0)
    t = np.linspace(0, 1, 30)[:, None]
    base = np.hstack([10 * t, 3 * t**2, rng.normal(0, 0.01, (30, 8))])
    proj, ratio = A.pca_project([base, base + 1.0])
    assert proj[0].shape == (30, 2) and ratio[0] > 0.8 and ratio[0] >= ratio[1]
    with pytest.raises(ValueError):
        A.pca_project([])


def test_category_separation():
    a = np.zeros((5, 10))
    b = np.zeros((5, 10))
    b[3:, 0] = 2.0
    c = np.full((5, 10), 1.0)
    sep = A.category_separation([a, b, c])
    assert sep.tolist()[:3] == [0.0, 0.0, 0.0] and sep[3] > 0


def test_map_object_turns_and_weighs():
    o = A.map_object(45.0, 3.0)
    assert o.lying and o.axis_angle_deg == 45.0 and o.mass == 3.0 and not o.fixed


def test_label_names():
    assert A.label_name(1) == "label 1 (the sphere's word; the paper: rolls)"
    assert A.label_name(3).endswith("(the cylinder's word; the paper: fixed)")
