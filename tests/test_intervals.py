"""Intervals over controllers: hand-made cases whose answer is known."""

from __future__ import annotations

import numpy as np
import pytest

from icubwords_lib.base.errors import InputError
from icubwords_lib.base.intervals import Interval, mean_over_controllers, over_controllers


def test_equal_controllers_give_an_interval_of_width_zero():
    iv = mean_over_controllers([0.8] * 10)
    assert (iv.value, iv.low, iv.high, iv.controllers) == pytest.approx((0.8, 0.8, 0.8, 10))


def test_half_the_controllers_right_gives_the_binomial_spread():
    # ten controllers, five at 1 and five at 0: resampled means have sd 0.158, so the 95 %
    # percentile interval is about [0.2, 0.8]
    iv = mean_over_controllers([1.0, 0.0] * 5)
    assert iv.value == pytest.approx(0.5)
    assert 0.1 <= iv.low <= 0.3 and 0.7 <= iv.high <= 0.9


def test_the_interval_is_a_function_of_its_data():
    values = np.random.default_rng(3).random(12)
    assert mean_over_controllers(values) == mean_over_controllers(values.copy())
    assert mean_over_controllers(values) != mean_over_controllers(values[:-1])


def test_a_pooled_fraction_resamples_whole_controllers():
    # controller 0: 9 of 10 runs right; controller 1: 0 of 30. Pooled: 9 / 40.
    table = np.array([[9, 10], [0, 30]])
    iv = over_controllers(table, lambda s: [s[0] / s[1]], ["rate"])["rate"]
    assert iv.value == pytest.approx(9 / 40)
    # a resample holds controller 0 twice (0.9), once (9/40) or never (0)
    assert iv.low == pytest.approx(0.0) and iv.high == pytest.approx(0.9)


def test_overlap_is_what_makes_two_scores_not_different():
    a, b, c = Interval(0.5, 0.4, 0.6, 10), Interval(0.65, 0.6, 0.7, 10), Interval(0.8, 0.61, 0.9, 10)
    assert a.overlaps(b) and b.overlaps(a) and not a.overlaps(c) and b.overlaps(c)
    assert a.text(2) == "0.50 [0.40, 0.60]" and a.text(0, percent=True) == "50 % [40, 60]"
    assert Interval.from_json(a.to_json()) == a


def test_bad_tables_get_one_line():
    with pytest.raises(InputError, match=r"shape \(3,\)"):
        over_controllers(np.ones(3), lambda s: [s[0]], ["x"])
    with pytest.raises(InputError, match="2 names"):
        over_controllers(np.ones((3, 2)), lambda s: [s[0]], ["x", "y"])


def test_a_run_has_every_score_with_an_interval(tiny_run):
    _, results = tiny_run
    iv = results.intervals()
    assert {"ling", "noling", "position", "size", "ling_noling_difference", "fits", "epochs"} <= set(iv)
    assert any(name.startswith("probe.") for name in iv)
    assert iv["ling"].value == pytest.approx(results.generalization.mean("ling"))
    assert all(v.low <= v.value <= v.high and v.controllers == 2 for v in iv.values())
    written = results.to_json()
    assert written["generalization"]["intervals"]["noling"] == iv["noling"].to_json()
    assert written["training"]["intervals"]["epochs"] == iv["epochs"].to_json()
    name = next(n for n in iv if n.startswith("probe."))
    assert written["probe_statistics"][name[6:]]["paper_label_interval"] == iv[name].to_json()
    assert "intervals" not in written  # beside each score, not in a section of their own
