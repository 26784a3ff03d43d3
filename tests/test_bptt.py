"""Tests of the hand-written BPTT: gradient check, batched == single, closed-loop forward."""

import numpy as np
import pytest

from icubwords_lib import bptt
from icubwords_lib import network as net
from icubwords_lib.errors import InputError
from icubwords_lib.training import synthetic_training_set


@pytest.fixture(scope="module")
def s_star():
    return synthetic_training_set()


def _random_params(seed, scale):
    rng = np.random.default_rng(seed)
    return {k: rng.uniform(-scale, scale, s) for k, s in net.PARAM_SHAPES.items()}


def test_gradient_check_near_init(s_star):
    p = net.init_params(np.random.default_rng(0))
    assert bptt.gradient_check(p, s_star) < 1e-6


@pytest.mark.parametrize("seed", [1, 2])
def test_gradient_check_far_from_init(s_star, seed):
    assert bptt.gradient_check(_random_params(seed, 2.0), s_star) < 1e-6


@pytest.mark.parametrize("kw", [{"normalisation": "mean"}, {"word_after_start": "zero"}])
def test_gradient_check_other_settings(s_star, kw):
    assert bptt.gradient_check(_random_params(3, 1.0), s_star[:, :12], **kw) < 1e-6


def test_gradient_check_detects_a_wrong_gradient(s_star, monkeypatch):
    """The check must fail when the gradient is wrong: drop the closed-loop term."""
    p = _random_params(4, 1.0)
    real = bptt.loss_and_gradients

    def wrong(params, training_set, **kw):
        kw["feedback_gradient"] = False
        return real(params, training_set, **kw)

    monkeypatch.setattr(bptt, "loss_and_gradients", wrong)
    assert bptt.gradient_check(p, s_star[:, :10]) > 1e-3


def test_loss_and_gradients_shapes_and_value(s_star):
    p = _random_params(5, 1.0)
    loss, g = bptt.loss_and_gradients(p, s_star)
    assert isinstance(loss, float)
    assert set(g) == set(p) and all(g[k].shape == p[k].shape for k in p)
    fwd = bptt.forward_closed_loop(p, s_star)
    assert fwd["y"].shape == (6, 29, 8)
    assert loss == pytest.approx(0.5 * np.sum((fwd["y"] - s_star[:, 1:]) ** 2), rel=1e-12)


def test_closed_loop_inputs_follow_the_mixing_rule(s_star):
    p = _random_params(6, 1.0)
    fwd = bptt.forward_closed_loop(p, s_star)
    np.testing.assert_array_equal(fwd["x"][:, 0], s_star[:, 0])  # first input: the recorded pattern
    np.testing.assert_allclose(fwd["x"][:, 1:], 0.1 * s_star[:, 1:-1] + 0.9 * fwd["y"][:, :-1], rtol=1e-14)
    fz = bptt.forward_closed_loop(p, s_star, word_after_start="zero")
    np.testing.assert_allclose(fz["x"][:, 1:, 5:], 0.9 * fz["y"][:, :-1, 5:], rtol=1e-14)


@pytest.mark.parametrize("feedback", [True, False])
@pytest.mark.parametrize("word", ["recorded", "zero"])
@pytest.mark.parametrize("norm", ["sum", "mean"])
def test_batched_equals_single(s_star, feedback, word, norm):
    ps = [_random_params(10 + r, 2.0 if r % 2 else 0.01) for r in range(3)]
    kw = {"feedback_gradient": feedback, "word_after_start": word, "normalisation": norm}
    losses, grads = bptt.batched_loss_and_gradients(net.stack_params(ps), s_star, **kw)
    assert losses.shape == (3,)
    for r, p in enumerate(ps):
        loss, g = bptt.loss_and_gradients(p, s_star, **kw)
        assert losses[r] == pytest.approx(loss, rel=1e-12, abs=1e-15)
        for k in p:
            assert grads[k].shape == (3, *p[k].shape)
            np.testing.assert_allclose(grads[k][r], g[k], rtol=1e-10, atol=1e-13 * np.abs(g[k]).max())


def test_batched_metrics(s_star):
    p = _random_params(20, 1.0)
    w_h, w_y = bptt.fuse_params(net.stack_params([p]))
    m, _, _ = bptt.BatchedBPTT(s_star, 1).run(w_h, w_y)
    ref = bptt.fit_metrics(bptt.forward_closed_loop(p, s_star)["y"], s_star[:, 1:])
    assert m.E[0] == pytest.approx(ref["E"], rel=1e-10)
    assert m.sse[0] == pytest.approx(ref["sse"], rel=1e-10)
    assert m.max_abs[0] == pytest.approx(ref["max_abs"], rel=1e-10)


def test_fuse_split_roundtrip():
    p = net.stack_params([_random_params(r, 1.0) for r in range(2)])
    q = bptt.split_params(*bptt.fuse_params(p))
    assert all(np.array_equal(p[k], q[k]) for k in p)


def test_bad_normalisation_raises(s_star):
    with pytest.raises(ValueError):
        bptt.loss_and_gradients(_random_params(0, 1.0), s_star, normalisation="median")


def test_no_autograd_library_imported():
    import icubwords_lib.bptt as mod

    src = open(mod.__file__).read()
    for lib in ("torch", "jax", "autograd", "tensorflow"):
        assert f"import {lib}" not in src


def test_gradient_check_cross_entropy(s_star):
    assert bptt.gradient_check(_random_params(7, 1.0), s_star[:, :12], loss="cross_entropy") < 1e-6


@pytest.mark.parametrize("feedback", [True, False])
def test_batched_equals_single_cross_entropy(s_star, feedback):
    ps = [_random_params(30 + r, 2.0 if r % 2 else 0.01) for r in range(3)]
    kw = {"feedback_gradient": feedback, "loss": "cross_entropy"}
    losses, grads = bptt.batched_loss_and_gradients(net.stack_params(ps), s_star, **kw)
    for r, p in enumerate(ps):
        loss, g = bptt.loss_and_gradients(p, s_star, **kw)
        assert losses[r] == pytest.approx(loss, rel=1e-12)
        for k in p:
            np.testing.assert_allclose(grads[k][r], g[k], rtol=1e-12, atol=1e-12 * np.abs(g[k]).max())


def test_cross_entropy_output_delta_has_no_sigmoid_factor(s_star):
    """A saturated wrong output still gets the full error signal with the cross-entropy."""
    p = _random_params(8, 0.01)
    p["k_y"] = np.full(8, 30.0)  # every output saturated near 0
    _, g_sq = bptt.loss_and_gradients(p, s_star, feedback_gradient=False)
    _, g_ce = bptt.loss_and_gradients(p, s_star, feedback_gradient=False, loss="cross_entropy")
    # dL/dk_y = -sum (y - y*) (times y (1 - y) ~ 1e-13 for the squared loss)
    assert np.abs(g_sq["k_y"]).max() < 1e-9
    np.testing.assert_allclose(g_ce["k_y"], np.sum(s_star[:, 1:], axis=(0, 1)), rtol=1e-6)


def test_bad_loss_raises(s_star):
    with pytest.raises(ValueError, match="loss"):
        bptt.loss_and_gradients(_random_params(0, 1.0), s_star, loss="hinge")


@pytest.mark.parametrize("n_hidden", [1, 4, 13])
def test_other_network_sizes_gradient_check_and_batched_equals_single(s_star, n_hidden):
    rng = np.random.default_rng(n_hidden)
    ps = [net.init_params(rng, scale=1.0, n_hidden=n_hidden) for _ in range(2)]
    assert ps[0]["w_hh"].shape == (n_hidden, n_hidden) and ps[0]["w_yh"].shape == (8, n_hidden)
    assert bptt.gradient_check(ps[0], s_star[:, :8], loss="cross_entropy") < 1e-6
    fwd = bptt.forward_closed_loop(ps[0], s_star)
    assert fwd["h"].shape == (s_star.shape[0], s_star.shape[1] - 1, n_hidden)
    kw = {"feedback_gradient": True, "loss": "cross_entropy"}
    losses, grads = bptt.batched_loss_and_gradients(net.stack_params(ps), s_star, **kw)
    for r, p in enumerate(ps):
        loss, g = bptt.loss_and_gradients(p, s_star, **kw)
        assert losses[r] == pytest.approx(loss, rel=1e-12)
        for k in p:
            np.testing.assert_allclose(grads[k][r], g[k], rtol=1e-10, atol=1e-13 * np.abs(g[k]).max())
    q = bptt.split_params(*bptt.fuse_params(net.stack_params(ps)))
    assert all(np.array_equal(q[k], net.stack_params(ps)[k]) for k in q)


def test_bad_network_size():
    with pytest.raises(InputError, match="number of hidden units 0 is not allowed"):
        net.init_params(np.random.default_rng(0), n_hidden=0)
    with pytest.raises(InputError, match="number of hidden units 2.5 is not allowed"):
        net.check_hidden(2.5)


def test_input_noise_gradient_check_and_batched_equals_single(s_star):
    rng = np.random.default_rng(4)
    ps = [_random_params(30 + r, 1.0) for r in range(2)]
    n_seq, n_t, _ = s_star.shape
    noise = rng.normal(0.0, 0.1, (2, n_seq, n_t, 5))  # per replication, (S, T, 5)
    assert bptt.gradient_check(ps[0], s_star[:, :8], input_noise=noise[0, :, :8], loss="cross_entropy") < 1e-6
    clean = bptt.forward_closed_loop(ps[0], s_star)["x"]
    noisy = bptt.forward_closed_loop(ps[0], s_star, input_noise=noise[0])["x"]
    np.testing.assert_array_equal(noisy[:, 0, 5:], clean[:, 0, 5:])  # no noise on the word inputs
    np.testing.assert_allclose(noisy[:, 0, :5] - clean[:, 0, :5], noise[0, :, 0])  # x(0) gets it too
    kw = {"feedback_gradient": False, "loss": "cross_entropy", "word_after_start": "zero"}
    w_h, w_y = bptt.fuse_params(net.stack_params(ps))
    engine = bptt.BatchedBPTT(s_star, 2, **kw)
    assert engine.noise_shape == (5, n_t, n_seq)
    engine.set_input_noise(noise.transpose(0, 3, 2, 1))  # (R, 5, T, S)
    _, g_h, g_y = engine.run(w_h, w_y)
    grads = bptt.split_params(g_h, g_y)
    for r, p in enumerate(ps):
        _, g = bptt.loss_and_gradients(p, s_star, input_noise=noise[r], **kw)
        for k in p:
            np.testing.assert_allclose(grads[k][r], g[k], rtol=1e-10, atol=1e-13 * np.abs(g[k]).max())
    engine.set_input_noise(None)  # back to the noise-free inputs
    _, g_h0, _ = engine.run(w_h, w_y)
    _, g0 = bptt.loss_and_gradients(ps[0], s_star, **kw)
    np.testing.assert_allclose(bptt.split_params(g_h0, g_y)["w_hx"][0], g0["w_hx"], rtol=1e-10)
