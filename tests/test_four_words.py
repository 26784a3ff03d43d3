"""A variant with four words: the network, the BPTT, training and the open-loop controller take
5 + k units (the paper's layout is 5 + N_WORDS = 8), trained and run end to end on a tiny set."""

import numpy as np
import pytest

from icubwords_lib.base.errors import InputError
from icubwords_lib.experiments.open_loop import open_loop_trial
from icubwords_lib.learning import bptt, bptt_batched
from icubwords_lib.learning import network as net
from icubwords_lib.learning.network import N_SENSORS, WORD_UNITS
from icubwords_lib.learning.training import synthetic_training_set, train_replications
from icubwords_lib.sim.units import check_training_set

N_FOUR = 4
STEPS = 12


def four_word_set(n_steps: int = STEPS) -> np.ndarray:
    """(8, T, 9): the synthetic set's sphere, box and cylinder and a fourth object (the sphere's reach
    with roundness 0.6 and a later, lasting touch), each with its own word; sequences 4-7 are the
    same with roundness 0, as in the paper's training set."""
    three = synthetic_training_set(n_steps)
    sensors = [three[k, :, :N_SENSORS] for k in range(3)]
    fourth = three[0, :, :N_SENSORS].copy()
    fourth[:, 4] = 0.6
    fourth[:, 3] = 0.0
    fourth[n_steps // 3 + 2 :, 3] = 1.0
    sensors.append(fourth)
    out = np.zeros((2 * N_FOUR, n_steps, N_SENSORS + N_FOUR))
    for k, s in enumerate(sensors):
        for j in (k, k + N_FOUR):
            out[j, :, :N_SENSORS] = s
            out[j, :, N_SENSORS + k] = 1.0
        out[k + N_FOUR, :, 4] = 0.0  # the copy without roundness
    return out


@pytest.fixture(scope="module")
def s_four():
    return four_word_set()


@pytest.fixture(scope="module")
def trained(s_four):
    """Two four-word controllers trained to fit the tiny set (a faster learning rate than the
    recipe's 0.004: the set is small; 3,000 epochs take about half a second)."""
    return train_replications(s_four, 2, seed=0, max_epochs=3000, learning_rate=0.05)


def test_the_paper_layout_is_made_from_n_words():
    assert net.N_WORDS == 3 and net.N_SENSORS == 5 and net.N_INPUT == net.N_OUTPUT == 8
    assert net.UNIT_NAMES[WORD_UNITS] == net.WORD_UNIT_NAMES == ("word1", "word2", "word3")
    assert net.UNIT_NAMES[net.SENSORY_UNITS] == net.SENSOR_UNIT_NAMES
    assert net.param_shapes() == net.PARAM_SHAPES == net.param_shapes(net.N_HIDDEN, net.N_WORDS)
    p = net.init_params(np.random.default_rng(0))
    assert net.word_count(p) == net.N_WORDS and net.check_params(p) is p


def test_four_word_controller_shapes_and_checks():
    p = net.init_params(np.random.default_rng(0), n_words=N_FOUR)
    assert p["w_hx"].shape == (10, 9) and p["w_yh"].shape == (9, 10) and p["k_y"].shape == (9,)
    assert net.word_count(p) == N_FOUR and net.check_params(p) is p
    bad = {**p, "w_hx": p["w_hx"][:, :8]}
    with pytest.raises(InputError, match=r"w_hx has shape \(10, 8\).*expected \(10, 9\)"):
        net.check_params(bad)
    with pytest.raises(InputError, match="number of words 0 is not allowed"):
        net.init_params(np.random.default_rng(0), n_words=0)


def test_four_word_set_is_a_training_set_only_where_other_word_counts_are_allowed(s_four):
    check_training_set(s_four, n_words=None)
    check_training_set(s_four, n_words=N_FOUR)
    with pytest.raises(InputError, match=r"has shape \(8, 12, 9\); expected .*, 8\), e.g. \(6, 30, 8\)"):
        check_training_set(s_four)  # files and the command line keep the paper's layout


def test_four_word_bptt_gradient_check_and_batched_equals_reference(s_four):
    rng = np.random.default_rng(1)
    ps = [net.init_params(rng, scale=1.0, n_words=N_FOUR) for _ in range(2)]
    short = s_four[:, :6]
    for loop in (bptt.DEFAULT_LOOP, bptt.ClosedLoopSpec(loss="squared", normalisation="mean")):
        assert bptt.gradient_check(ps[0], short, loop) < 1e-6
        losses, grads = bptt_batched.batched_loss_and_training_direction(net.stack_params(ps), short, loop)
        for r, p in enumerate(ps):
            loss, g = bptt.loss_and_training_direction(p, short, loop)
            assert losses[r] == pytest.approx(loss, rel=1e-12)
            for k in p:
                np.testing.assert_allclose(grads[k][r], g[k], rtol=1e-10, atol=1e-13 * np.abs(g[k]).max())


def test_four_word_training_names_every_sequence(s_four, trained):
    assert trained.params["w_hx"].shape == (2, 10, 9) and trained.params["k_y"].shape == (2, 9)
    assert np.all(trained.curve_sse[-1] < 0.05 * trained.curve_sse[0])
    loop = trained.settings.closed_loop()
    for params in trained.controller_list():
        y = bptt.forward_closed_loop(params, s_four, loop)["y"]
        # at the last step every sequence's largest word output is its own word, with or without roundness
        np.testing.assert_array_equal(np.argmax(y[:, -1, WORD_UNITS], axis=1), np.tile(np.arange(N_FOUR), 2))


def test_four_word_controller_drives_the_robot(trained):
    params = trained.controller_list()[0]
    run = open_loop_trial(params, "box", word=3, cycles=4)
    assert run.inputs.shape == run.outputs.shape == (4, 9) and run.hidden.shape == (4, 10)
    np.testing.assert_array_equal(run.inputs[0, WORD_UNITS], [0.0, 0.0, 0.0, 0.1])  # word 4 at t = 0
    np.testing.assert_array_equal(run.inputs[1:, WORD_UNITS], run.outputs[:-1, WORD_UNITS])  # then its own
    assert run.word_outputs.shape == (4, N_FOUR) and run.label in (1, 2, 3, 4)
    assert run.success(3, tolerance=1.0) and not run.success(3, tolerance=0.0)
    silent = open_loop_trial(params, "box", word=None, cycles=3)
    np.testing.assert_array_equal(silent.inputs[0, WORD_UNITS], np.zeros(N_FOUR))
    with pytest.raises(InputError, match=r"word 4 is not allowed; give 0, 1, 2, 3 or None"):
        open_loop_trial(params, "box", word=4, cycles=3)


def test_three_word_controller_refuses_a_fourth_word():
    p = net.init_params(np.random.default_rng(0))
    with pytest.raises(
        InputError, match=r"word 3 is not allowed; give 0, 1, 2 \(sphere, box, cylinder\) or None"
    ):
        open_loop_trial(p, "box", word=3, cycles=3)
