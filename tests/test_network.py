"""Tests of the network (Eqs. 1-2): shapes, initial range, seeds, single vs batched steps."""

import numpy as np
import pytest

from icubwords_lib.learning import network as net


def test_init_params_shapes_and_range():
    p = net.init_params(np.random.default_rng(0))
    assert set(p) == set(net.PARAM_SHAPES)
    for name, shape in net.PARAM_SHAPES.items():
        assert p[name].shape == shape
        assert p[name].dtype == np.float64
        assert np.all(np.abs(p[name]) <= 0.01)
    # not all equal / not degenerate: values spread over most of the range
    allv = np.concatenate([v.ravel() for v in p.values()])
    assert allv.max() > 0.009 and allv.min() < -0.009
    assert net.N_INPUT == 8 and net.N_HIDDEN == 10 and net.N_OUTPUT == 8
    assert len(net.UNIT_NAMES) == net.N_INPUT


def test_init_params_deterministic_and_seed_dependent():
    a = net.init_params(np.random.default_rng(5))
    b = net.init_params(np.random.default_rng(5))
    c = net.init_params(np.random.default_rng(6))
    assert all(np.array_equal(a[k], b[k]) for k in a)
    assert not np.array_equal(a["w_hx"], c["w_hx"])


def test_sigmoid_is_logistic_with_plus_sign():
    assert net.sigmoid(np.array(0.0)) == pytest.approx(0.5)
    assert net.sigmoid(np.array(2.0)) == pytest.approx(1 / (1 + np.exp(-2.0)))


def test_step_matches_equations_1_and_2():
    rng = np.random.default_rng(1)
    p = {k: rng.uniform(-1, 1, s) for k, s in net.PARAM_SHAPES.items()}
    x = rng.uniform(0, 1, 8)
    h0 = net.initial_hidden()
    assert h0.shape == (10,) and np.all(h0 == net.H_INIT)
    y, h = net.step(p, x, h0)
    u_h = p["w_hx"] @ x + p["w_hh"] @ h0 - p["k_h"]  # bias subtracted (Eq. 1)
    h_ref = 1 / (1 + np.exp(-u_h))
    y_ref = 1 / (1 + np.exp(-(p["w_yh"] @ h_ref - p["k_y"])))
    np.testing.assert_allclose(h, h_ref, rtol=1e-14)
    np.testing.assert_allclose(y, y_ref, rtol=1e-14)


def test_step_batched_over_replications_equals_single():
    rng = np.random.default_rng(2)
    ps = [{k: rng.uniform(-1, 1, s) for k, s in net.PARAM_SHAPES.items()} for _ in range(3)]
    stacked = net.stack_params(ps)
    x = rng.uniform(0, 1, (3, 6, 8))
    h = rng.uniform(0, 1, (3, 6, 10))
    y_b, h_b = net.step(stacked, x, h)
    assert y_b.shape == (3, 6, 8) and h_b.shape == (3, 6, 10)
    for r in range(3):
        y_r, h_r = net.step(net.unstack_params(stacked, r), x[r], h[r])
        np.testing.assert_allclose(y_b[r], y_r, rtol=1e-13)
        np.testing.assert_allclose(h_b[r], h_r, rtol=1e-13)
    y1, h1 = net.step(stacked, x[:, 0], h[:, 0])  # (R, 8) without a sequence axis
    np.testing.assert_allclose(y1, y_b[:, 0], rtol=1e-13)


def test_run_given_inputs_chains_steps():
    rng = np.random.default_rng(3)
    p = {k: rng.uniform(-1, 1, s) for k, s in net.PARAM_SHAPES.items()}
    inputs = rng.uniform(0, 1, (5, 8))
    y, h = net.run_given_inputs(p, inputs)
    hh = net.initial_hidden()
    for t in range(5):
        yt, hh = net.step(p, inputs[t], hh)
        np.testing.assert_allclose(y[t], yt)
