"""Word-less training copies and their stop rule (goes past the paper; docs/sweep.md)."""

from __future__ import annotations

import numpy as np

from icubwords_lib.experiments.protocol import VARIANTS, PaperReading, eyes_open_readings, grid, reading_ids
from icubwords_lib.learning.files import load_controllers, save_controllers
from icubwords_lib.learning.network import ROUNDNESS_UNIT, WORD_UNITS
from icubwords_lib.learning.stop_rules import (
    checked_outputs,
    indistinguishable,
    stop_mask,
    with_wordless_copies,
)
from icubwords_lib.learning.training import (
    TrainingSettings,
    recipe,
    synthetic_training_set,
    train_replications,
)


def test_copies_lose_only_the_start_word():
    s = synthetic_training_set()
    both = with_wordless_copies(s)
    assert both.shape == (12, *s.shape[1:])
    assert np.array_equal(both[:6], s)
    assert np.all(both[6:, 0, WORD_UNITS] == 0)
    assert np.array_equal(both[6:, 1:], s[:, 1:])  # targets keep the word
    assert np.array_equal(both[6:, 0, :5], s[:, 0, :5])


def test_stop_mask_checks_the_copies_words_only_at_the_last_step():
    mask = stop_mask(6, 6, 30)
    assert mask.shape == (8, 29, 12)
    assert mask[:, :, :6].all()  # the paper's sequences: everything
    assert mask[:5, :, 6:].all()  # the copies' sensors: everything
    assert not mask[WORD_UNITS, :-1, 6:].any()  # the copies' words before the end: not checked
    assert mask[WORD_UNITS, -1, 6:].all()


def test_training_with_copies_reports_the_checked_error_and_round_trips(tmp_path):
    s = synthetic_training_set()
    plain = train_replications(s, 2, seed=3, max_epochs=30)
    copies = train_replications(s, 2, seed=3, max_epochs=30, wordless_copies=True)
    assert copies.settings.wordless_copies and not plain.settings.wordless_copies
    assert np.all(copies.max_abs <= 1.0) and np.all(np.isfinite(copies.E))
    # more sequences, different fit
    assert not np.allclose(copies.sse, plain.sse)
    save_controllers(tmp_path / "c.npz", copies)
    assert load_controllers(tmp_path / "c.npz").settings == TrainingSettings(
        max_epochs=30, wordless_copies=True
    )


def _desk_like_set() -> np.ndarray:
    """Three objects whose recorded inputs agree until contact at t = 10 (as with desk fixation and no
    roundness), then differ: touch comes on at t = 10 for objects 0 and 1, and at t = 12 for object 2."""
    s = np.zeros((3, 20, 8))
    s[:, :, 0] = np.linspace(0.2, 0.8, 20)
    for k, onset in enumerate((10, 10, 12)):
        s[k, onset:, 3] = 1.0
        s[k, onset:, 1] = 0.5 + 0.1 * k  # the neck follows each object differently after contact
        s[k, :, 5 + k] = 1.0
    return s


def test_outputs_no_network_can_fit_are_the_ones_where_same_inputs_meet_far_targets():
    copies = with_wordless_copies(_desk_like_set())[3:]  # the word-less copies only
    never = indistinguishable(copies, 0.1)
    assert never.shape == (3, 19, 8)
    # the touch prediction at t = 9 (of reading 10): objects 0, 1 get touch 1, object 2 gets 0, same inputs
    assert never[0, 9, 3] and never[1, 9, 3] and never[2, 9, 3]
    # at t = 10 object 2 has seen touch 0 where 0 and 1 saw 1: told apart; and 0 vs 1 have the same targets
    assert not never[:, 10:, 3].any()
    # the words: every copy has another word and the same inputs until contact
    assert never[:, :9, 5:8].any() and not never[:, 12:, 5:8].any()
    # a tolerance of 0.5 makes no pair of targets "far" (a difference of 1 is not more than 2 x 0.5)
    assert not indistinguishable(copies, 0.5).any()


def test_the_distinguishable_rule_checks_the_last_step_rule_minus_the_unfittable_outputs():
    s = with_wordless_copies(_desk_like_set())
    last = checked_outputs(s, 3, "last-step", 0.1)
    dist = checked_outputs(s, 3, "distinguishable", 0.1)
    assert np.array_equal(last, stop_mask(3, 3, 20))
    assert not (dist & ~last).any()  # never checks more
    removed = last & ~dist
    assert removed[:, :, :3].sum() == 0  # the sequences with the word given: all checked
    # exactly the copies' touch and neck pan predictions at the onset (object 2 touches later, so its
    # targets there, touch 0 and pan 0, are far from the others' although all saw the same inputs)
    assert np.array_equal(
        np.argwhere(removed), [[1, 9, 3], [1, 9, 4], [1, 9, 5], [3, 9, 3], [3, 9, 4], [3, 9, 5]]
    )


def test_the_best_iterate_is_kept_when_the_stop_rule_is_never_met():
    s = synthetic_training_set()
    # lr 0.2 without clipping wanders: the last iterate is worse than the best one
    wander = {"learning_rate": 0.2, "clip_norm": 0.0, "max_epochs": 400, "record_every": 1}
    last = train_replications(s, 2, seed=0, keep="last", **wander)
    best = train_replications(s, 2, seed=0, keep="best", **wander)
    assert not last.converged.any() and not best.converged.any()
    assert np.allclose(best.max_abs, last.curve_max_abs.min(axis=0))  # the best recorded epoch
    assert np.all(best.max_abs <= last.max_abs) and np.any(best.max_abs < last.max_abs)


def test_best_sse_keeps_the_iterate_with_the_lowest_plain_error():
    s = synthetic_training_set()
    wander = {"learning_rate": 0.2, "clip_norm": 0.0, "max_epochs": 400, "record_every": 1}
    last = train_replications(s, 2, seed=0, keep="last", **wander)
    kept = train_replications(s, 2, seed=0, keep="best-sse", **wander)
    assert np.allclose(kept.sse, last.curve_sse.min(axis=0))
    assert np.all(kept.sse <= last.sse) and np.any(kept.sse < last.sse)


def test_the_plateau_schedule_lowers_the_step_only_after_patience():
    s = synthetic_training_set()
    base = train_replications(s, 1, seed=0, max_epochs=300)
    long_patience = train_replications(s, 1, seed=0, max_epochs=300, lr_patience=10_000)
    short = train_replications(s, 1, seed=0, max_epochs=300, lr_patience=5)
    assert np.array_equal(base.params["w_hh"], long_patience.params["w_hh"])  # never lowered: the same
    assert not np.array_equal(base.params["w_hh"], short.params["w_hh"])


def test_new_fields_at_their_values_of_version_02_leave_its_stage_key():
    key = recipe("keep-last").key()
    new = {"keep", "lr_patience", "lr_factor", "wordless_stop", "wordless_roundness", "roundness_noise"}
    assert not new & set(key)
    assert TrainingSettings().key()["keep"] == "best-sse"  # the default of 0.3.0 is in the key
    assert TrainingSettings().key()["wordless_stop"] == "distinguishable"
    assert TrainingSettings.settled().key()["keep"] == "best"
    assert TrainingSettings.settled().key()["wordless_stop"] == "distinguishable"


def test_copies_without_the_look_have_roundness_zero_as_input_and_target():
    s = synthetic_training_set()
    both = with_wordless_copies(s, roundness=False)
    assert np.all(both[6:, :, ROUNDNESS_UNIT] == 0)
    assert np.array_equal(both[:6], s)  # the sequences with the word keep their roundness
    kept = [u for u in range(8) if u != ROUNDNESS_UNIT]
    assert np.array_equal(both[6:, 1:, kept], with_wordless_copies(s)[6:, 1:, kept])
    a = train_replications(s, 1, seed=0, max_epochs=20, wordless_copies=True)
    b = train_replications(s, 1, seed=0, max_epochs=20, wordless_copies=True, wordless_roundness=False)
    assert not np.array_equal(a.params["w_hx"], b.params["w_hx"])


def test_roundness_noise_replaces_the_input_noise_on_roundness_only():
    s = synthetic_training_set()
    base = train_replications(s, 1, seed=0, max_epochs=20, input_noise=0.1)
    same = train_replications(s, 1, seed=0, max_epochs=20, input_noise=0.1, roundness_noise=0.1)
    other = train_replications(s, 1, seed=0, max_epochs=20, input_noise=0.1, roundness_noise=0.2)
    # sd 0.1 on every unit drawn either way: the same noise, to rounding (0.1 z against normal(0, 0.1))
    np.testing.assert_allclose(same.params["w_hx"], base.params["w_hx"], rtol=0, atol=1e-9)
    assert np.abs(other.params["w_hx"] - base.params["w_hx"]).max() > 1e-6


def test_the_variant_readings_are_named_settings_that_go_past_the_paper():
    readings = eyes_open_readings()
    assert [r.variant for r in readings] == ["", *VARIANTS]
    for r in readings[1:]:
        assert r.beyond_paper and r.cell_id in reading_ids()
        assert PaperReading.from_id(r.cell_id) == r
        assert PaperReading.from_json(r.to_json()) == r
        assert r.training_id.endswith(r.variant)
    nolook, noise, exact = (r.training() for r in readings[1:])
    assert (nolook.wordless_roundness, noise.roundness_noise, exact.feedback_gradient) == (False, 0.2, True)
    assert readings[0].training() == PaperReading.from_id("desk-wordless-noise0.1-feedback").training()
    # a reading without a variant keeps the JSON it had before variants existed
    assert all("variant" not in r.to_json() for r in grid())


def test_a_variant_that_needs_word_less_copies_is_refused_without_them():
    import pytest

    from icubwords_lib.base.errors import InputError

    with pytest.raises(InputError, match="needs wordless_training"):
        PaperReading("desk", "feedback", False, 0.1, "nolook")
    with pytest.raises(InputError, match="variant 'blind' is not allowed"):
        PaperReading(variant="blind")
