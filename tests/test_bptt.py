"""Tests of the hand-written BPTT: gradient check, batched == single, closed-loop forward."""

import dataclasses

import numpy as np
import pytest

from icubwords_lib.base.errors import InputError
from icubwords_lib.learning import bptt, bptt_batched
from icubwords_lib.learning import network as net
from icubwords_lib.learning.training import TrainingSettings, synthetic_training_set

#: The loop of the paper as printed, with the word at every step (the checks below were made in it).
PRINTED = bptt.ClosedLoopSpec(
    feedback_gradient=True, word_after_start="recorded", loss="squared", mix_start_word=False
)


def loop(**changes) -> bptt.ClosedLoopSpec:
    return dataclasses.replace(PRINTED, **changes)


@pytest.fixture(scope="module")
def s_star():
    return synthetic_training_set()


def _random_params(seed, scale):
    rng = np.random.default_rng(seed)
    return {k: rng.uniform(-scale, scale, s) for k, s in net.PARAM_SHAPES.items()}


def test_gradient_check_near_init(s_star):
    p = net.init_params(np.random.default_rng(0))
    assert bptt.gradient_check(p, s_star, PRINTED) < 1e-6


@pytest.mark.parametrize("seed", [1, 2])
def test_gradient_check_far_from_init(s_star, seed):
    assert bptt.gradient_check(_random_params(seed, 2.0), s_star, PRINTED) < 1e-6


@pytest.mark.parametrize("kw", [{"normalisation": "mean"}, {"word_after_start": "zero"}])
def test_gradient_check_other_settings(s_star, kw):
    assert bptt.gradient_check(_random_params(3, 1.0), s_star[:, :12], loop(**kw)) < 1e-6


def test_gradient_check_detects_a_wrong_gradient(s_star, monkeypatch):
    """The check must fail when the gradient is wrong: drop the closed-loop term."""
    p = _random_params(4, 1.0)
    real = bptt.loss_and_training_direction

    def wrong(params, training_set, spec, **kw):
        return real(params, training_set, dataclasses.replace(spec, feedback_gradient=False), **kw)

    monkeypatch.setattr(bptt, "loss_and_training_direction", wrong)
    assert bptt.gradient_check(p, s_star[:, :10], PRINTED) > 1e-3


def test_loss_and_training_direction_shapes_and_value(s_star):
    p = _random_params(5, 1.0)
    loss, g = bptt.loss_and_training_direction(p, s_star, PRINTED)
    assert isinstance(loss, float)
    assert set(g) == set(p) and all(g[k].shape == p[k].shape for k in p)
    fwd = bptt.forward_closed_loop(p, s_star, PRINTED)
    assert fwd["y"].shape == (6, 29, 8)
    assert loss == pytest.approx(0.5 * np.sum((fwd["y"] - s_star[:, 1:]) ** 2), rel=1e-12)


def test_closed_loop_inputs_follow_the_mixing_rule(s_star):
    p = _random_params(6, 1.0)
    fwd = bptt.forward_closed_loop(p, s_star, PRINTED)
    np.testing.assert_array_equal(fwd["x"][:, 0], s_star[:, 0])  # first input: the recorded pattern
    np.testing.assert_allclose(fwd["x"][:, 1:], 0.1 * s_star[:, 1:-1] + 0.9 * fwd["y"][:, :-1], rtol=1e-14)
    fz = bptt.forward_closed_loop(p, s_star, loop(word_after_start="zero"))
    np.testing.assert_allclose(fz["x"][:, 1:, 5:], 0.9 * fz["y"][:, :-1, 5:], rtol=1e-14)


@pytest.mark.parametrize("feedback", [True, False])
@pytest.mark.parametrize("word", ["recorded", "zero"])
@pytest.mark.parametrize("norm", ["sum", "mean"])
def test_batched_equals_single(s_star, feedback, word, norm):
    ps = [_random_params(10 + r, 2.0 if r % 2 else 0.01) for r in range(3)]
    kw = {"feedback_gradient": feedback, "word_after_start": word, "normalisation": norm}
    losses, grads = bptt_batched.batched_loss_and_training_direction(net.stack_params(ps), s_star, loop(**kw))
    assert losses.shape == (3,)
    for r, p in enumerate(ps):
        loss, g = bptt.loss_and_training_direction(p, s_star, loop(**kw))
        assert losses[r] == pytest.approx(loss, rel=1e-12, abs=1e-15)
        for k in p:
            assert grads[k].shape == (3, *p[k].shape)
            np.testing.assert_allclose(grads[k][r], g[k], rtol=1e-10, atol=1e-13 * np.abs(g[k]).max())


def test_batched_metrics(s_star):
    p = _random_params(20, 1.0)
    w_h, w_y = bptt_batched.fuse_params(net.stack_params([p]))
    m, _, _ = bptt_batched.BatchedBPTT(s_star, 1, PRINTED).run(w_h, w_y)
    ref = bptt.fit_metrics(bptt.forward_closed_loop(p, s_star, PRINTED)["y"], s_star[:, 1:])
    assert m.E[0] == pytest.approx(ref["E"], rel=1e-10)
    assert m.sse[0] == pytest.approx(ref["sse"], rel=1e-10)
    assert m.max_abs[0] == pytest.approx(ref["max_abs"], rel=1e-10)


def test_fuse_split_roundtrip():
    p = net.stack_params([_random_params(r, 1.0) for r in range(2)])
    q = bptt_batched.split_params(*bptt_batched.fuse_params(p))
    assert all(np.array_equal(p[k], q[k]) for k in p)


def test_bad_loop_settings_raise():
    with pytest.raises(ValueError, match="normalisation must be one of"):
        bptt.ClosedLoopSpec(normalisation="median")
    with pytest.raises(ValueError, match="word_after_start must be one of"):
        bptt.ClosedLoopSpec(word_after_start="always")


def test_the_default_recipe_has_one_closed_loop():
    """The keyword defaults of the BPTT are the training recipe's loop; the printed recipe's loop too."""
    assert TrainingSettings().closed_loop() == bptt.DEFAULT_LOOP == bptt.ClosedLoopSpec()
    printed = TrainingSettings.printed().closed_loop()
    assert printed.feedback_gradient and printed.loss == "squared" and printed.word_after_start == "zero"
    changed = TrainingSettings(word_after_start="recorded", mix_start_word=False, normalisation="mean")
    assert changed.closed_loop() == bptt.ClosedLoopSpec(
        normalisation="mean", word_after_start="recorded", mix_start_word=False
    )


def test_batched_equals_reference_at_the_default_recipe(s_star):
    """The engine that trains and the readable reference agree in the loop the controllers are trained in."""
    ps = [_random_params(40 + r, 2.0 if r % 2 else 0.01) for r in range(3)]
    loop = TrainingSettings().closed_loop()
    losses, grads = bptt_batched.batched_loss_and_training_direction(net.stack_params(ps), s_star, loop)
    w_h, w_y = bptt_batched.fuse_params(net.stack_params(ps))
    metrics, _, _ = bptt_batched.BatchedBPTT(s_star, 3, loop).run(w_h, w_y)
    for r, p in enumerate(ps):
        loss, g = bptt.loss_and_training_direction(p, s_star, loop)
        assert losses[r] == pytest.approx(loss, rel=1e-12)
        for k in p:
            np.testing.assert_allclose(grads[k][r], g[k], rtol=1e-10, atol=1e-13 * np.abs(g[k]).max())
        ref = bptt.fit_metrics(bptt.forward_closed_loop(p, s_star, loop)["y"], s_star[:, 1:])
        assert metrics.E[r] == pytest.approx(ref["E"], rel=1e-10)
        assert metrics.max_abs[r] == pytest.approx(ref["max_abs"], rel=1e-10)
    fwd = bptt.forward_closed_loop(ps[0], s_star, loop)
    np.testing.assert_allclose(fwd["x"][:, 0, 5:], 0.1 * s_star[:, 0, 5:])  # the word mixed at t = 0
    np.testing.assert_allclose(fwd["x"][:, 1:, 5:], 0.9 * fwd["y"][:, :-1, 5:], rtol=1e-14)  # m* = 0 after
    assert bptt.gradient_check(ps[0], s_star[:, :8], loop) < 1e-6


def test_gradient_check_cross_entropy(s_star):
    assert bptt.gradient_check(_random_params(7, 1.0), s_star[:, :12], loop(loss="cross_entropy")) < 1e-6


@pytest.mark.parametrize("feedback", [True, False])
def test_batched_equals_single_cross_entropy(s_star, feedback):
    ps = [_random_params(30 + r, 2.0 if r % 2 else 0.01) for r in range(3)]
    kw = {"feedback_gradient": feedback, "loss": "cross_entropy"}
    losses, grads = bptt_batched.batched_loss_and_training_direction(net.stack_params(ps), s_star, loop(**kw))
    for r, p in enumerate(ps):
        loss, g = bptt.loss_and_training_direction(p, s_star, loop(**kw))
        assert losses[r] == pytest.approx(loss, rel=1e-12)
        for k in p:
            np.testing.assert_allclose(grads[k][r], g[k], rtol=1e-12, atol=1e-12 * np.abs(g[k]).max())


def test_cross_entropy_output_delta_has_no_sigmoid_factor(s_star):
    """A saturated wrong output still gets the full error signal with the cross-entropy."""
    p = _random_params(8, 0.01)
    p["k_y"] = np.full(8, 30.0)  # every output saturated near 0
    _, g_sq = bptt.loss_and_training_direction(p, s_star, loop(feedback_gradient=False))
    _, g_ce = bptt.loss_and_training_direction(p, s_star, loop(feedback_gradient=False, loss="cross_entropy"))
    # dL/dk_y = -sum (y - y*) (times y (1 - y) ~ 1e-13 for the squared loss)
    assert np.abs(g_sq["k_y"]).max() < 1e-9
    np.testing.assert_allclose(g_ce["k_y"], np.sum(s_star[:, 1:], axis=(0, 1)), rtol=1e-6)


def test_bad_loss_raises():
    with pytest.raises(ValueError, match="loss must be one of"):
        bptt.ClosedLoopSpec(loss="hinge")
    with pytest.raises(ValueError, match="loss must be one of"):
        bptt.loss_value(np.zeros(2), np.zeros(2), 1.0, "hinge")


@pytest.mark.parametrize("n_hidden", [1, 4, 13])
def test_other_network_sizes_gradient_check_and_batched_equals_single(s_star, n_hidden):
    rng = np.random.default_rng(n_hidden)
    ps = [net.init_params(rng, scale=1.0, n_hidden=n_hidden) for _ in range(2)]
    assert ps[0]["w_hh"].shape == (n_hidden, n_hidden) and ps[0]["w_yh"].shape == (8, n_hidden)
    assert bptt.gradient_check(ps[0], s_star[:, :8], loop(loss="cross_entropy")) < 1e-6
    fwd = bptt.forward_closed_loop(ps[0], s_star, PRINTED)
    assert fwd["h"].shape == (s_star.shape[0], s_star.shape[1] - 1, n_hidden)
    kw = {"feedback_gradient": True, "loss": "cross_entropy"}
    losses, grads = bptt_batched.batched_loss_and_training_direction(net.stack_params(ps), s_star, loop(**kw))
    for r, p in enumerate(ps):
        loss, g = bptt.loss_and_training_direction(p, s_star, loop(**kw))
        assert losses[r] == pytest.approx(loss, rel=1e-12)
        for k in p:
            np.testing.assert_allclose(grads[k][r], g[k], rtol=1e-10, atol=1e-13 * np.abs(g[k]).max())
    q = bptt_batched.split_params(*bptt_batched.fuse_params(net.stack_params(ps)))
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
    ce = loop(loss="cross_entropy")
    assert bptt.gradient_check(ps[0], s_star[:, :8], ce, input_noise=noise[0, :, :8]) < 1e-6
    clean = bptt.forward_closed_loop(ps[0], s_star, PRINTED)["x"]
    noisy = bptt.forward_closed_loop(ps[0], s_star, PRINTED, input_noise=noise[0])["x"]
    np.testing.assert_array_equal(noisy[:, 0, 5:], clean[:, 0, 5:])  # no noise on the word inputs
    np.testing.assert_allclose(noisy[:, 0, :5] - clean[:, 0, :5], noise[0, :, 0])  # x(0) gets it too
    kw = {"feedback_gradient": False, "loss": "cross_entropy", "word_after_start": "zero"}
    w_h, w_y = bptt_batched.fuse_params(net.stack_params(ps))
    engine = bptt_batched.BatchedBPTT(s_star, 2, loop(**kw))
    assert engine.noise_shape == (5, n_t, n_seq)
    engine.set_input_noise(noise.transpose(0, 3, 2, 1))  # (R, 5, T, S)
    _, g_h, g_y = engine.run(w_h, w_y)
    grads = bptt_batched.split_params(g_h, g_y)
    for r, p in enumerate(ps):
        _, g = bptt.loss_and_training_direction(p, s_star, loop(**kw), input_noise=noise[r])
        for k in p:
            np.testing.assert_allclose(grads[k][r], g[k], rtol=1e-10, atol=1e-13 * np.abs(g[k]).max())
    engine.set_input_noise(None)  # back to the noise-free inputs
    _, g_h0, _ = engine.run(w_h, w_y)
    _, g0 = bptt.loss_and_training_direction(ps[0], s_star, loop(**kw))
    np.testing.assert_allclose(bptt_batched.split_params(g_h0, g_y)["w_hx"][0], g0["w_hx"], rtol=1e-10)


def test_the_small_functions_default_to_the_training_loop(s_star):
    """loss_value, recorded_part, first_input and fit_metrics default to DEFAULT_LOOP's fields."""
    import inspect

    loop = bptt.DEFAULT_LOOP
    defaults = {
        (bptt.loss_value, "loss"): loop.loss,
        (bptt.recorded_part, "word_after_start"): loop.word_after_start,
        (bptt.first_input, "mix_start_word"): loop.mix_start_word,
        (bptt.fit_metrics, "normalisation"): loop.normalisation,
    }
    for (fn, name), value in defaults.items():
        assert inspect.signature(fn).parameters[name].default == value, fn.__name__
    np.testing.assert_array_equal(bptt.recorded_part(s_star)[:, 1:, 5:], 0.0)  # the word only at t = 0
    np.testing.assert_array_equal(bptt.first_input(s_star)[:, 5:], 0.1 * s_star[:, 0, 5:])
    y = np.full((2, 3, 8), 0.25)
    assert bptt.loss_value(y, np.ones_like(y), 1.0) == pytest.approx(-48 * np.log(0.25))  # cross-entropy


def test_the_training_direction_is_not_the_gradient_and_the_exact_gradient_is_one_call(s_star):
    """In the training loop (no feedback gradient) the direction differs from dL/dparam; the exact
    gradient is loss_and_exact_gradient, the direction with the feedback gradient switched on."""
    p = _random_params(50, 1.0)
    short = s_star[:, :10]
    loss_d, direction = bptt.loss_and_training_direction(p, short)
    loss_g, exact = bptt.loss_and_exact_gradient(p, short)
    assert loss_d == loss_g
    _, same = bptt.loss_and_training_direction(p, short, bptt.DEFAULT_LOOP.with_feedback_gradient())
    assert all(np.array_equal(exact[k], same[k]) for k in p)
    far = max(np.linalg.norm(direction[k] - exact[k]) / np.linalg.norm(exact[k]) for k in p)
    assert far > 1e-2  # the truncated direction is not the gradient ...
    assert bptt.gradient_check(p, short) < 1e-6  # ... which the finite differences confirm


def test_momentum_step_is_eq4_in_place_and_trains():
    """Delta w(n+1) = -eta g + alpha Delta w(n), w += Delta w, bit for bit, with per-replication rates."""
    rng = np.random.default_rng(0)
    w, dw, g = rng.normal(size=(3, 4, 5)), rng.normal(size=(3, 4, 5)), rng.normal(size=(3, 4, 5))
    eta = np.array([0.1, 0.2, 0.3])[:, None, None]
    want_dw = dw * 0.3
    want_dw -= eta * g
    want_w = w + want_dw
    bptt.momentum_step(w, dw, g, eta, 0.3)
    assert np.array_equal(dw, want_dw) and np.array_equal(w, want_w)


def test_training_updates_with_momentum_step(s_star, monkeypatch):
    from icubwords_lib.learning import training

    calls = []

    def counting(w, dw, g, eta, alpha):
        calls.append(w.shape)
        bptt.momentum_step(w, dw, g, eta, alpha)

    monkeypatch.setattr(training, "momentum_step", counting)
    training.train_replications(s_star, 2, seed=0, max_epochs=5)
    assert calls == [(2, 10, 19), (2, 8, 11)] * 5  # W_h and W_y of both replications, every update
