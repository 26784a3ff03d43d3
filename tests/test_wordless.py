"""Word-less training copies and their stop rule (goes past the paper; docs/sweep.md)."""

from __future__ import annotations

import numpy as np

from icubwords_lib.network import WORD_UNITS
from icubwords_lib.training import (
    TrainingSettings,
    stop_mask,
    synthetic_training_set,
    train_replications,
    with_wordless_copies,
)
from icubwords_lib.training_files import load_controllers, save_controllers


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
