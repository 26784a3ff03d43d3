"""Tests of training: error decreases, freezing at threshold, 1 vs 10 replications, files."""

import dataclasses
import json
import zipfile

import numpy as np
import pytest

from icubwords_lib.base.errors import InputError
from icubwords_lib.experiments.open_loop import open_loop_trial
from icubwords_lib.learning import files as tf
from icubwords_lib.learning import training as tr
from icubwords_lib.learning.bptt import (
    ClosedLoopSpec,
    forward_closed_loop,
    gradient_check,
    loss_and_training_direction,
)
from icubwords_lib.learning.bptt_batched import batched_loss_and_training_direction
from icubwords_lib.learning.network import init_params, stack_params


@pytest.fixture(scope="module")
def s_star():
    return tr.synthetic_training_set()


@pytest.fixture(scope="module")
def short_run(s_star):
    return tr.train_replications(s_star, 3, seed=1, max_epochs=200, threshold=1e-12)


def test_training_reduces_error(short_run):
    assert short_run.curve_E.shape == (len(short_run.curve_epochs), 3)
    assert np.all(short_run.curve_E[-1] < 0.8 * short_run.curve_E[0])
    assert np.all(short_run.curve_sse[-1] < short_run.curve_sse[0])
    assert not short_run.converged.any()
    assert np.all(short_run.epochs == 200)


def test_one_vs_ten_replications_identical(s_star):
    ten = tr.train_replications(s_star, 10, seed=7, max_epochs=60, record_every=5)
    one = tr.train_replications(s_star, 1, seed=7, max_epochs=60, record_every=5)
    for k in one.params:
        assert np.array_equal(one.params[k][0], ten.params[k][0])
    assert np.array_equal(one.curve_E[:, 0], ten.curve_E[:, 0])
    assert one.E[0] == ten.E[0]
    # and different seeds give different controllers
    assert not np.array_equal(ten.params["w_hx"][0], ten.params["w_hx"][1])


def test_replication_freezes_at_its_threshold_epoch(s_star):
    # with a threshold between the replications' errors at some epoch, each stops on its own
    printed = tr.TrainingSettings.printed()
    probe = tr.train_replications(
        s_star, 4, seed=2, settings=printed, max_epochs=150, normalisation="mean", threshold=1e-12
    )
    thr = float(np.median(probe.curve_E[-1]))
    res = tr.train_replications(
        s_star,
        4,
        seed=2,
        settings=printed,
        max_epochs=150,
        normalisation="mean",
        threshold=thr,
        record_every=1,
    )
    assert res.converged.any() and not res.converged.all()
    for r in range(4):
        if res.converged[r]:
            n = res.epochs[r]
            assert res.E[r] < thr
            assert res.curve_E[res.curve_epochs == n - 1, r][0] >= thr  # not below one epoch earlier
            # frozen: the curve holds the final value afterwards
            assert np.all(res.curve_E[res.curve_epochs >= n, r] == res.E[r])
            # the saved weights are the ones of that epoch: retraining with max_epochs=n gives them
            alone = tr.train_replications(
                s_star,
                r + 1,
                seed=2,
                settings=printed,
                max_epochs=int(n),
                normalisation="mean",
                threshold=1e-12,
            )
            assert np.array_equal(alone.params["w_yh"][r], res.params["w_yh"][r])
        else:
            assert res.epochs[r] == 150 and res.E[r] >= thr


def test_momentum_update_matches_eq4(s_star):
    printed = tr.TrainingSettings.printed()
    res = tr.train_replications(s_star, 1, seed=3, settings=printed, max_epochs=2)
    p0 = tr.initial_params(1, 3)
    _, g0 = batched_loss_and_training_direction(p0, s_star, printed.closed_loop())
    p1 = {k: p0[k] - 0.2 * g0[k] for k in p0}
    _, g1 = batched_loss_and_training_direction(p1, s_star, printed.closed_loop())
    p2 = {k: p1[k] + (-0.2 * g1[k] + 0.3 * (-0.2 * g0[k])) for k in p0}
    for k in p0:
        np.testing.assert_allclose(res.params[k], p2[k], rtol=1e-12, atol=1e-15)


def test_save_load_roundtrip(tmp_path, short_run):
    path = tmp_path / "c.npz"
    tf.save_controllers(path, short_run)
    with np.load(path, allow_pickle=False) as d:
        assert "settings_json" in d.files
    back = tf.load_controllers(path)
    for k in short_run.params:
        assert np.array_equal(back.params[k], short_run.params[k])
    assert np.array_equal(back.epochs, short_run.epochs)
    assert np.array_equal(back.curve_E, short_run.curve_E)
    assert back.settings == short_run.settings and back.seed == 1


def _resave(src, dst, **changes):
    with np.load(src, allow_pickle=False) as d:
        arrays = {k: d[k] for k in d.files}
    arrays.update(changes)
    np.savez(dst, **arrays)


def test_load_errors(tmp_path, short_run):
    good = tmp_path / "good.npz"
    tf.save_controllers(good, short_run)
    raw = good.read_bytes()
    (tmp_path / "trunc.npz").write_bytes(raw[: len(raw) // 2])
    with pytest.raises(InputError, match="truncated or corrupt"):
        tf.load_controllers(tmp_path / "trunc.npz")
    bad = short_run.params["w_hx"].copy()
    bad[0, 0, 0] = np.nan
    _resave(good, tmp_path / "nan.npz", param_w_hx=bad)
    with pytest.raises(InputError, match="NaN"):
        tf.load_controllers(tmp_path / "nan.npz")
    _resave(good, tmp_path / "shape.npz", param_w_hh=np.zeros((3, 10, 9)))
    with pytest.raises(InputError, match="w_hh has shape"):
        tf.load_controllers(tmp_path / "shape.npz")
    with pytest.raises(InputError, match="does not exist"):
        tf.load_controllers(tmp_path / "missing.npz")
    np.savez(tmp_path / "other.npz", a=np.zeros(3))
    with pytest.raises(InputError, match="lacks"):
        tf.load_controllers(tmp_path / "other.npz")
    _resave(good, tmp_path / "settings.npz", settings_json=np.asarray(json.dumps({"momentum": 5.0})))
    with pytest.raises(InputError, match="settings"):
        tf.load_controllers(tmp_path / "settings.npz")
    assert zipfile.is_zipfile(good)


def test_load_training_set(tmp_path, s_star):
    np.savez(tmp_path / "ok.npz", training_set=s_star)
    np.testing.assert_array_equal(tf.load_training_set(tmp_path / "ok.npz"), s_star)
    np.savez(tmp_path / "shape.npz", training_set=s_star[:, :, :7])
    with pytest.raises(InputError, match="shape"):
        tf.load_training_set(tmp_path / "shape.npz")
    high = s_star.copy()
    high[0, 0, 0] = 1.5
    np.savez(tmp_path / "high.npz", training_set=high)
    with pytest.raises(InputError, match=r"\[0, 1\]"):
        tf.load_training_set(tmp_path / "high.npz")
    nan = s_star.copy()
    nan[1, 2, 3] = np.nan
    np.savez(tmp_path / "nan.npz", training_set=nan)
    with pytest.raises(InputError, match="NaN"):
        tf.load_training_set(tmp_path / "nan.npz")
    np.savez(tmp_path / "key.npz", data=s_star)
    with pytest.raises(InputError, match="no array 'training_set'"):
        tf.load_training_set(tmp_path / "key.npz")


def test_bad_settings_raise(s_star):
    with pytest.raises(InputError):
        tr.train_replications(s_star, 0)
    with pytest.raises(InputError):
        tr.train_replications(s_star, 1, momentum=1.5)
    with pytest.raises(InputError):
        tr.train_replications(s_star, 1, seed=-1)


def test_progress_callback_is_called(s_star):
    calls = []
    tr.train_replications(
        s_star,
        2,
        max_epochs=20,
        progress=lambda e, E, d: calls.append((e, E.shape, d.copy())),
        progress_every=10,
    )
    assert calls[0][0] == 0 and calls[0][1] == (2,)
    assert calls[-1][2].all()


def test_printed_preset_and_default_differ():
    printed = tr.TrainingSettings.printed()
    assert (printed.learning_rate, printed.momentum, printed.threshold) == (0.2, 0.3, 0.001)
    assert printed.loss == "squared" and printed.feedback_gradient and printed.stop == "E"
    assert tr.TrainingSettings.printed(max_epochs=5).max_epochs == 5
    assert tr.TrainingSettings() != printed


def test_stop_on_fit(s_star):
    """stop='fit' stops a replication at the first epoch with every output within tolerance."""
    probe = tr.train_replications(s_star, 2, seed=4, max_epochs=100, threshold=1e-12, record_every=1)
    tol = float(probe.curve_max_abs[-1].max()) + 1e-9  # reached by both at or before epoch 100
    res = tr.train_replications(
        s_star, 2, seed=4, max_epochs=100, threshold=1e-12, record_every=1, stop="fit", fit_tolerance=tol
    )
    assert res.converged.all()
    for r in range(2):
        first = int(np.argmax(probe.curve_max_abs[:, r] < tol))
        assert res.epochs[r] == probe.curve_epochs[first]
        assert res.max_abs[r] < tol


def test_bad_loss_and_stop_raise(s_star):
    for kw in ({"loss": "hinge"}, {"stop": "never"}, {"fit_tolerance": 0.0}):
        with pytest.raises(InputError):
            tr.train_replications(s_star, 1, max_epochs=1, **kw)


def test_gradient_clipping_bounds_the_step(s_star):
    """One epoch from rest: the step is -lr g min(1, clip / ||g||), so its norm is lr * clip."""
    p0 = tr.initial_params(1, 5)
    res = tr.train_replications(s_star, 1, seed=5, max_epochs=1, stop="E", threshold=1e-12, clip_norm=1e-3)
    step = np.sqrt(sum(np.sum((res.params[k] - p0[k]) ** 2) for k in p0))
    assert step == pytest.approx(tr.TrainingSettings().learning_rate * 1e-3, rel=1e-9)
    free = tr.train_replications(s_star, 1, seed=5, max_epochs=1, stop="E", threshold=1e-12, clip_norm=0.0)
    assert np.sqrt(sum(np.sum((free.params[k] - p0[k]) ** 2) for k in p0)) > 10 * step


def test_mix_start_word_option(s_star):
    """mix_start_word: x(0) word = 0.1 m*(0), sensors in full; gradients still exact; the default."""
    assert tr.TrainingSettings().mix_start_word is True  # the decision (docs/training_decisions.md)
    p = init_params(np.random.default_rng(3), scale=1.0)
    short = s_star[:, :10]
    mixed = ClosedLoopSpec(feedback_gradient=True, word_after_start="recorded", loss="squared")
    unmixed = dataclasses.replace(mixed, mix_start_word=False)
    fwd = forward_closed_loop(p, short, mixed)
    np.testing.assert_array_equal(fwd["x"][:, 0, :5], short[:, 0, :5])
    np.testing.assert_allclose(fwd["x"][:, 0, 5:], 0.1 * short[:, 0, 5:])
    np.testing.assert_array_equal(forward_closed_loop(p, short, unmixed)["x"][:, 0], short[:, 0])
    assert gradient_check(p, short, mixed) < 1e-6
    ps = [p, init_params(np.random.default_rng(4), scale=0.01)]
    losses, grads = batched_loss_and_training_direction(stack_params(ps), short, mixed)
    for r, pr in enumerate(ps):
        loss, g = loss_and_training_direction(pr, short, mixed)
        assert losses[r] == pytest.approx(loss, rel=1e-12)
        for k in pr:
            np.testing.assert_allclose(grads[k][r], g[k], rtol=1e-10, atol=1e-13 * np.abs(g[k]).max())
    kw = {"max_epochs": 20, "stop": "E", "threshold": 1e-12}
    mixed = tr.train_replications(s_star, 1, seed=2, mix_start_word=True, **kw)
    plain = tr.train_replications(s_star, 1, seed=2, mix_start_word=False, **kw)
    assert mixed.settings.mix_start_word and not np.allclose(mixed.params["w_hx"], plain.params["w_hx"])


def test_another_network_size_trains_saves_and_runs_open_loop(tmp_path, s_star):
    result = tr.train_replications(s_star, 2, seed=0, max_epochs=50, n_hidden=4)
    assert result.params["w_hh"].shape == (2, 4, 4) and result.settings.n_hidden == 4
    assert result.curve_E[-1, 0] < result.curve_E[0, 0]  # it learns
    tf.save_controllers(tmp_path / "c.npz", result)
    back = tf.load_controllers(tmp_path / "c.npz")
    assert back.settings.n_hidden == 4
    assert all(np.array_equal(back.params[k], result.params[k]) for k in result.params)
    params = {k: v[0] for k, v in back.params.items()}
    run = open_loop_trial(params, "box", cycles=3)
    assert run.hidden.shape == (3, 4) and run.outputs.shape == (3, 8)
    with pytest.raises(InputError, match="number of hidden units 0"):
        tr.TrainingSettings(n_hidden=0).validate()


def test_default_network_size_is_the_papers_and_old_files_load(tmp_path, short_run):
    assert tr.TrainingSettings().n_hidden == 10 == short_run.params["w_hh"].shape[-1]
    # A file written before n_hidden existed (version 0.1.0) loads as 10 hidden units.
    tf.save_controllers(tmp_path / "c.npz", short_run)
    with np.load(tmp_path / "c.npz", allow_pickle=False) as data:
        arrays = {k: data[k] for k in data.files}
    settings = json.loads(str(arrays["settings_json"]))
    del settings["n_hidden"]
    arrays["settings_json"] = np.asarray(json.dumps(settings))
    np.savez(tmp_path / "old.npz", **arrays)
    assert tf.load_controllers(tmp_path / "old.npz").settings.n_hidden == 10


def test_input_noise_is_seeded_per_replication_and_changes_training(s_star):
    kw = {"max_epochs": 40, "threshold": 1e-12, "input_noise": 0.1}
    one = tr.train_replications(s_star, 1, seed=2, **kw)
    three = tr.train_replications(s_star, 3, seed=2, **kw)
    assert all(np.array_equal(one.params[k][0], three.params[k][0]) for k in one.params)  # independent of R
    again = tr.train_replications(s_star, 1, seed=2, **kw)
    assert all(np.array_equal(one.params[k], again.params[k]) for k in one.params)  # deterministic
    clean = tr.train_replications(s_star, 1, seed=2, max_epochs=40, threshold=1e-12)
    assert not np.array_equal(one.params["w_hx"], clean.params["w_hx"])
    assert one.settings.input_noise == 0.1
    with pytest.raises(InputError, match=r"input noise sd -0.1 is not allowed; give a number in \[0, 1\]"):
        tr.TrainingSettings(input_noise=-0.1).validate()
