"""Which outputs the stop rule checks, and the word-less copies it checks them in.

The "fit" stop rule (:class:`~icubwords_lib.learning.training.TrainingSettings`, ``stop="fit"``) ends a
replication's training when every checked output is within ``fit_tolerance`` of its target.
With word-less copies of the sequences (``wordless_copies=True``: word input 0 at t = 0, the
object's word kept in the targets; goes past the paper) some outputs can never be checked:

* ``wordless_stop="last-step"`` (the rule the committed sweep was trained with): every output
  of the sequences with the word given, every sensory output of the copies, and the copies'
  word outputs only at the last step (the paper's success test "after 30 cycles").
* ``wordless_stop="distinguishable"`` (the default): as ``"last-step"``, and also not a copy's
  output at a step where nothing in the recorded inputs so far tells its object from another
  sequence's whose target there is more than 2 x ``fit_tolerance`` away. No network can put one
  output within the tolerance of two targets that far apart when it has seen the same inputs
  (within :data:`SAME_INPUTS`): with desk fixation and no roundness the copies' inputs agree
  within 0.006 before contact, and their touch targets at the contact steps differ by 1, so
  "last-step" cannot be met (0 of 10 replications met it in every desk x word-less cell).
"""

from __future__ import annotations

import numpy as np

from icubwords_lib.base.errors import InputError
from icubwords_lib.learning.network import N_INPUT, ROUNDNESS_UNIT, WORD_UNITS

#: Ways of checking the word-less copies' outputs (see the module docstring).
WORDLESS_STOPS: tuple[str, ...] = ("last-step", "distinguishable")
#: Two sequences have seen "the same inputs" up to step t when every recorded input unit of both
#: differs by at most this at every step 0..t (touch is 0/1, so a touch difference always counts).
#: Measured: the desk-fixation copies without roundness agree within 0.006 before contact; the
#: smallest pre-contact difference between sequences that do differ (roundness 0.38 vs 0.73, or
#: the word input 0.1 vs 0) is 0.1.
SAME_INPUTS = 0.02


def with_wordless_copies(training_set: np.ndarray, roundness: bool = True) -> np.ndarray:
    """The training set (S, T, 8) followed by its word-less copies: shape (2 S, T, 8).

    Copy s is sequence s with the word units at t = 0 set to 0, so that the word is never
    given (with ``mix_start_word`` the start word is 0.1 m*(0) = 0); its targets y*(t) =
    s*(t + 1) keep the object's word. Goes past the paper (which always gives the word).
    ``roundness=False``: the copies' roundness is 0 at every step, as input and as target (the
    eye gives no shape: a copy must be named from what happens to the object).
    """
    s_star = np.asarray(training_set, dtype=float)
    copies = s_star.copy()
    copies[:, 0, WORD_UNITS] = 0.0
    if not roundness:
        copies[:, :, ROUNDNESS_UNIT] = 0.0
    return np.concatenate([s_star, copies], axis=0)


def stop_mask(n_given: int, n_wordless: int, n_steps: int, n_units: int = N_INPUT) -> np.ndarray:
    """Which outputs the "fit" stop rule checks with ``wordless_stop="last-step"``: bool
    (U, T-1, S) in the engine's (unit, t, s) order, U = ``n_units`` (the paper: 8).

    Every output of the ``n_given`` sequences with the word given, and every sensory output of
    the ``n_wordless`` word-less copies; their word outputs only at the last step (the
    prediction of reading T - 1), the paper's success test "after 30 cycles".
    """
    mask = np.ones((n_units, n_steps - 1, n_given + n_wordless), dtype=bool)
    mask[WORD_UNITS, :-1, n_given:] = False
    return mask


def seen_inputs(s_star: np.ndarray, mix_start_word: bool = True) -> np.ndarray:
    """The recorded inputs each sequence has seen, as the closed loop is given them: (S, T, 8).

    The word units after t = 0 are not given (the network makes its own), and at t = 0 the word
    is 0.1 m*(0) with ``mix_start_word`` (a copy's is 0).
    """
    seen = np.array(s_star, dtype=float)
    seen[:, 1:, WORD_UNITS] = 0.0
    if mix_start_word:
        seen[:, 0, WORD_UNITS] *= 0.1
    return seen


def indistinguishable(s_star: np.ndarray, tolerance: float, mix_start_word: bool = True) -> np.ndarray:
    """Outputs no network can fit: bool (S, T-1, 8), True where sequence s's output at step t
    (the prediction of s*(t+1)) must be within ``tolerance`` of its target while another
    sequence has seen the same inputs up to t (:data:`SAME_INPUTS`) and has a target there more
    than 2 ``tolerance`` away in the same unit."""
    seen = seen_inputs(s_star, mix_start_word)
    n_seq, n_t = seen.shape[:2]
    # apart[s, s', t]: the largest input difference of s and s' over steps 0..t
    diff = np.abs(seen[:, None] - seen[None]).max(axis=3)  # (S, S, T)
    apart = np.maximum.accumulate(diff, axis=2)[:, :, : n_t - 1]
    same = apart <= SAME_INPUTS  # (S, S, T-1)
    target = np.asarray(s_star, dtype=float)[:, 1:]  # (S, T-1, 8)
    far = np.abs(target[:, None] - target[None]) > 2 * tolerance  # (S, S, T-1, 8)
    clash = same[..., None] & far
    clash[np.arange(n_seq), np.arange(n_seq)] = False
    return clash.any(axis=1)


def checked_outputs(
    s_star: np.ndarray, n_given: int, wordless_stop: str, tolerance: float, mix_start_word: bool = True
) -> np.ndarray:
    """The outputs the "fit" rule checks for a training set with word-less copies: bool (8, T-1, S).

    ``s_star``: the training set with its copies (:func:`with_wordless_copies`), the first
    ``n_given`` sequences with the word given; ``wordless_stop``: one of :data:`WORDLESS_STOPS`.
    """
    if wordless_stop not in WORDLESS_STOPS:
        raise InputError(
            f"wordless_stop {wordless_stop!r} is not allowed; allowed: {', '.join(WORDLESS_STOPS)}"
        )
    n_seq, n_t, n_units = s_star.shape
    mask = stop_mask(n_given, n_seq - n_given, n_t, n_units)
    if wordless_stop == "distinguishable":
        never = indistinguishable(s_star, tolerance, mix_start_word).transpose(2, 1, 0)  # (8, T-1, S)
        never[:, :, :n_given] = False  # the sequences with the word given are always checked
        mask &= ~never
    return mask
