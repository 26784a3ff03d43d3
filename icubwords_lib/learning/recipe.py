"""The training recipe: :class:`TrainingSettings`, its named variants (:func:`recipe`) and bounds.

The recipe of Marocco et al. (2010), "Training phase", as printed (:meth:`TrainingSettings.printed`),
the measured change the reproduction trains with (the defaults; ``docs/training_decisions.md``) and
the measured alternatives of "Training that settles" there (:meth:`TrainingSettings.settled` and
:data:`RECIPES`). The training
itself, which reads these settings, is :mod:`icubwords_lib.learning.training`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import Any

from icubwords_lib.base.checks import (
    MAX_EPOCHS,
    check_choice,
    check_float,
    check_input_noise,
    check_int,
    check_max_epochs,
    check_type,
)
from icubwords_lib.base.settings_json import settings_from_json
from icubwords_lib.learning.bptt import DEFAULT_LOOP, LOSSES, NORMALISATIONS, WORD_MODES, ClosedLoopSpec
from icubwords_lib.learning.network import N_HIDDEN, check_hidden
from icubwords_lib.learning.stop_rules import WORDLESS_STOPS

#: Epochs to threshold reported by the paper (fastest, slowest, "most below by").
PAPER_EPOCHS_FASTEST = 22_695
PAPER_EPOCHS_SLOWEST = 42_254
PAPER_EPOCHS_MOST = 28_000

#: Third seed word of the input-noise streams, default_rng([seed, replication, NOISE_STREAM]).
NOISE_STREAM = 1
#: Stop rules: the paper's E < threshold, or every output within fit_tolerance of its target.
STOP_RULES: tuple[str, ...] = ("E", "fit")
#: Which weights a replication that never meets its stop rule ends with: the last (at the cap), the
#: best by the stop rule's own measure (max |err| over the checked outputs, or E: "best"), or the one
#: with the lowest SSE over the checked outputs ("best-sse"; docs/training_decisions.md measures why).
KEEP: tuple[str, ...] = ("last", "best", "best-sse")
#: With the plateau schedule (lr_patience > 0) the learning rate never falls below this share of
#: ``learning_rate``; an improvement is a new best smaller by at least this share.
LR_FLOOR, LR_IMPROVEMENT = 1.0 / 16.0, 0.01
#: Fields absent from the stage keys of the runs committed with version 0.2.0, with the values that
#: train as those runs were trained: a stage key holds them only when they differ from these
#: (:meth:`TrainingSettings.key`), so that the keys of runs made without the fields still describe them.
POST_02_DEFAULTS: dict[str, object] = {
    "keep": "last",
    "lr_patience": 0,
    "lr_factor": 0.5,
    "wordless_stop": "last-step",
    "wordless_roundness": True,
    "roundness_noise": 0.0,
}


@dataclass(frozen=True)
class TrainingSettings:
    """The training recipe. Defaults: the measured change of the printed recipe (see below).

    The paper prints: squared error (Eq. 3's delta (y* - y) y (1 - y)), learning rate 0.2,
    momentum 0.3, weights in [-0.01, 0.01], batch, stop at E < 0.001;
    :meth:`printed` gives exactly that. Run as printed it stops on outputs saturated at
    the wrong value (``docs/training_decisions.md``). The defaults change, and only
    change: the output delta to y* - y (``loss="cross_entropy"``, no y (1 - y) factor, so
    a saturated wrong output is not a flat spot), the learning rate 0.2 -> 0.004, the
    gradient clipped to norm 10, no gradient through the fed-back 0.9 y(t), and the stop
    rule to "every output within 0.1 of its target" (E, SSE, MSE and max |err| are all
    still reported). Momentum 0.3, the initial weights and batch mode are the paper's. Two
    decisions on points the paper leaves open ("Training that settles" in the docs): a
    replication that never meets the stop rule ends with its lowest-SSE iterate, not the last
    (``keep``), and the word-less copies' outputs are not checked where nothing in the inputs
    yet tells the objects apart (``wordless_stop``).
    """

    learning_rate: float = 0.004  #: eta of Eq. 4 (paper: 0.2; see the class docstring)
    momentum: float = 0.3  #: alpha of Eq. 4 (paper: 0.3)
    threshold: float = 0.001  #: E threshold of the paper's stop rule (paper: 0.001)
    max_epochs: int = 100_000  #: cap; a replication not stopped by then is "not converged"
    init_scale: float = 0.01  #: initial weights uniform in [-init_scale, init_scale] (paper: 0.01)
    # The five fields of the closed loop (bptt.ClosedLoopSpec, whose defaults these are; see closed_loop):
    normalisation: str = DEFAULT_LOOP.normalisation  #: factor c of L and E: "sum", "sequence" or "mean"
    feedback_gradient: bool = DEFAULT_LOOP.feedback_gradient  #: BPTT through the fed-back 0.9 y(t)
    word_after_start: str = DEFAULT_LOOP.word_after_start  #: m* after t = 0: "zero" or "recorded"
    mix_start_word: bool = DEFAULT_LOOP.mix_start_word  #: x(0) word = 0.1 m*(0)
    record_every: int = 10  #: record the error curves every this many epochs
    loss: str = DEFAULT_LOOP.loss  #: minimised loss: "squared" (the paper's delta) or "cross_entropy"
    stop: str = "fit"  #: stop when "E" < threshold (paper) or when max |err| < fit_tolerance ("fit")
    fit_tolerance: float = 0.1  #: "fit": every output within this of its target (paper's test: 0.1)
    clip_norm: float = 10.0  #: rescale a replication's gradient to at most this norm (0: no clipping)
    n_hidden: int = N_HIDDEN  #: number of hidden (recurrent) units (paper: 10)
    #: sd of Gaussian noise added to the five sensory inputs at every step, drawn anew every epoch
    #: (0: none, as in the paper; docs/meaning.md measures what it does to the open-loop reach)
    input_noise: float = 0.0
    #: also train on word-less copies of the sequences (word input 0 at t = 0, word targets kept):
    #: the net must name the object from the sensorimotor flow. This goes past the paper; see
    #: :func:`with_wordless_copies` for the copies and their stop rule (docs/sweep.md)
    wordless_copies: bool = False
    #: the weights a replication that never meets the stop rule ends with (:data:`KEEP`): "last",
    #: "best" by the stop rule's own measure over the epochs, or "best-sse" (the default: the lowest
    #: SSE over the checked outputs; docs/training_decisions.md, "Training that settles")
    keep: str = "best-sse"
    #: 0: a constant learning rate (the paper); P > 0: the plateau schedule, learning rate times
    #: ``lr_factor`` when a replication's best iterate has not improved by 1 % for P epochs, by the
    #: measure ``keep`` ranks iterates by (with "best-sse" the checked SSE, else the stop rule's own
    #: measure), down to ``learning_rate`` x :data:`LR_FLOOR`
    lr_patience: int = 0
    lr_factor: float = 0.5  #: the plateau schedule's factor (see ``lr_patience``)
    #: which outputs of the word-less copies the "fit" rule checks (:mod:`icubwords_lib.learning.stop_rules`):
    #: by default not those where nothing in the inputs so far tells the objects apart
    wordless_stop: str = "distinguishable"
    #: False: the word-less copies' roundness is 0 at every step, as input and target (goes past the
    #: paper; docs/eyes_open.md): the eye gives no shape and the copy must be named from behaviour
    wordless_roundness: bool = True
    #: > 0: the sd of the training noise on the roundness input, in place of ``input_noise`` for that
    #: unit (goes past the paper; docs/eyes_open.md: vision less reliable than touch and the arm)
    roundness_noise: float = 0.0

    @classmethod
    def settled(cls, **overrides: object) -> TrainingSettings:
        """The recipe candidate of ``docs/training_decisions.md``, "Training that settles" (measured
        and not the default): the best iterate kept, the plateau schedule (patience 5,000 epochs, factor 0.5)
        and a stop rule the word-less copies can meet (``wordless_stop="distinguishable"``)."""
        base = {"keep": "best", "lr_patience": 5000, "lr_factor": 0.5, "wordless_stop": "distinguishable"}
        return cls(**{**base, **overrides})

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> TrainingSettings:
        """The recipe from its ``asdict`` JSON: unknown keys dropped, and a field of
        :data:`POST_02_DEFAULTS` that is missing (a file written before it existed) read as the value
        that recipe trained with, not as today's default."""
        return settings_from_json(cls, data, POST_02_DEFAULTS)

    def key(self) -> dict[str, object]:
        """The recipe as a stage key: :func:`dataclasses.asdict` without the fields of
        :data:`POST_02_DEFAULTS` that are at their default (so the keys of earlier runs still match)."""
        out = asdict(self)
        for name, default in POST_02_DEFAULTS.items():
            if out[name] == default:
                del out[name]
        return out

    @classmethod
    def printed(cls, **overrides: object) -> TrainingSettings:
        """The recipe exactly as printed: squared error, lr 0.2, momentum 0.3, full BPTT, stop on E."""
        base = {
            "learning_rate": 0.2,
            "momentum": 0.3,
            "threshold": 0.001,
            "normalisation": "sum",
            "feedback_gradient": True,
            "loss": "squared",
            "stop": "E",
            "clip_norm": 0.0,
            "keep": "last",
        }
        return cls(**{**base, **overrides})

    def __post_init__(self) -> None:
        self.validate()

    def closed_loop(self) -> ClosedLoopSpec:
        """The closed loop these controllers are trained in (and must be evaluated in)."""
        return ClosedLoopSpec(
            normalisation=self.normalisation,
            feedback_gradient=self.feedback_gradient,
            word_after_start=self.word_after_start,
            loss=self.loss,
            mix_start_word=self.mix_start_word,
        )

    def validate(self) -> None:
        """Raise :class:`InputError` with one line if a setting is out of range (checked when made)."""
        check_float(self.learning_rate, "learning rate", 0, lo_open=True)
        check_float(self.momentum, "momentum", 0, 1, hi_open=True)
        check_float(self.threshold, "threshold", 0, lo_open=True)
        check_max_epochs(self.max_epochs)
        check_float(self.init_scale, "init scale", 0, lo_open=True)
        check_choice(self.normalisation, "normalisation", NORMALISATIONS)
        check_choice(self.word_after_start, "word_after_start", WORD_MODES)
        check_choice(self.loss, "loss", LOSSES)
        check_choice(self.stop, "stop", STOP_RULES)
        check_float(self.fit_tolerance, "fit tolerance", 0, 1, lo_open=True)
        check_float(self.clip_norm, "clip norm (0: no clipping)", 0)
        check_int(self.record_every, "record_every", 1, MAX_EPOCHS)
        check_hidden(self.n_hidden)
        check_input_noise(self.input_noise)
        for name in ("feedback_gradient", "mix_start_word", "wordless_copies"):
            check_type(getattr(self, name), name, bool, "true or false")
        check_choice(self.keep, "keep", KEEP)
        check_int(self.lr_patience, "lr_patience (0: a constant learning rate)", 0, MAX_EPOCHS)
        check_float(self.lr_factor, "lr_factor", 0, 1, lo_open=True, hi_open=True)
        check_choice(self.wordless_stop, "wordless_stop", WORDLESS_STOPS)
        check_type(self.wordless_roundness, "wordless_roundness", bool, "True or False")
        check_input_noise(self.roundness_noise, "roundness_noise")


def recipe(name: str, **overrides: object) -> TrainingSettings:
    """The named recipe (one of :data:`RECIPES`): ``"default"`` (:class:`TrainingSettings`),
    ``"keep-last"`` (the last iterate kept, every word-less copy's word output checked at its last
    step: the recipe of the runs committed with version 0.2.0), the rejected candidates of "Training
    that settles" (``docs/training_decisions.md``): ``"settled"``
    (:meth:`TrainingSettings.settled`), ``"settled-noschedule"`` (the same without the plateau
    schedule), ``"settled-sse-schedule"`` (the default with the schedule watching the checked SSE),
    or ``"printed"`` (:meth:`TrainingSettings.printed`)."""
    check_choice(name, "recipe", RECIPES)
    if name == "keep-last":
        return TrainingSettings(**{"keep": "last", "wordless_stop": "last-step", **overrides})
    if name == "settled":
        return TrainingSettings.settled(**overrides)
    if name == "settled-noschedule":
        return TrainingSettings.settled(**{"lr_patience": 0, **overrides})
    if name == "settled-sse-schedule":
        return TrainingSettings.settled(**{"keep": "best-sse", **overrides})
    if name == "printed":
        return TrainingSettings.printed(**overrides)
    return TrainingSettings(**overrides)


#: The named recipes of :func:`recipe` (the command line's ``--recipe``).
RECIPES: tuple[str, ...] = (
    "default",
    "keep-last",
    "settled",
    "settled-noschedule",
    "settled-sse-schedule",
    "printed",
)
