"""The readings of the paper's protocol: each open point as a named setting (``docs/sweep.md``).

A :class:`PaperReading` fixes one way of reading the protocol of Marocco et al. (2010):

* ``fixation``: the point the eye fixates (one of
  :data:`icubwords_lib.sim.vision.FIXATION_MODES`), with the whole-view eye camera
  (:data:`icubwords_lib.sim.world.WHOLE_VIEW_EYE`);
* ``noling_word``: the word input of the runs without a word (NoLing and the probes):
  ``"feedback"`` (0 at t = 0, then the net's own word output of the previous cycle) or
  ``"zero"`` (0 at every cycle: the paper's words);
* ``wordless_training``: also train on word-less copies of the six sequences (goes past
  the paper; :func:`icubwords_lib.learning.stop_rules.with_wordless_copies`);
* ``input_noise``: sd of the Gaussian noise on the sensory inputs in training (0: the paper);
* ``variant``: one change of the training that gives the behaviour a fair chance against the
  look (:data:`VARIANTS`; ``docs/eyes_open.md``), or none (``""``).

:func:`grid` is the sweep's 24 readings and :func:`eyes_open_readings` the readings of the
variants; a reading is named by its :attr:`PaperReading.cell_id` (e.g. ``desk-given-noise0-zero``)
and can be made back from it (:meth:`PaperReading.from_id`). A reproduction run holds its
reading (:class:`icubwords_lib.experiments.reproduce_settings.ReproduceSettings`), and the sweep runs
each cell in
its reading: :meth:`PaperReading.training` and :meth:`PaperReading.battery` are the one builder of
the training recipe and of the open-loop settings of a reading. Each field is checked here, when
the reading is made, by the library's one check of that value.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass, replace

from icubwords_lib.base.checks import check_choice, check_input_noise, check_type
from icubwords_lib.base.errors import InputError
from icubwords_lib.experiments.battery import BatterySettings
from icubwords_lib.learning.training import TrainingSettings, recipe
from icubwords_lib.sim.vision import FIXATION_MODES, check_fixation
from icubwords_lib.sim.world import WHOLE_VIEW_EYE, WorldSettings

NOLING_WORDS: tuple[str, ...] = ("feedback", "zero")
WORDLESS: tuple[bool, ...] = (False, True)
NOISES: tuple[float, ...] = (0.0, 0.1)
#: The training variants of ``docs/eyes_open.md`` (each goes past the paper), by name: what it
#: changes in the training recipe (:class:`~icubwords_lib.learning.recipe.TrainingSettings`).
VARIANTS: dict[str, dict[str, object]] = {
    # the word-less copies see no shape: roundness 0 as input and target
    "nolook": {"wordless_roundness": False},
    # vision less reliable than touch and the arm's own sense: noise sd 0.2 on roundness
    "roundnoise0.2": {"roundness_noise": 0.2},
    # BPTT through the fed-back 0.9 y(t), as the printed recipe's full gradient
    "exactgrad": {"feedback_gradient": True},
}


@dataclass(frozen=True)
class PaperReading:
    """One reading of the paper's protocol (see the module docstring).

    The defaults are :data:`DEFAULT_READING`, the reading the sweep's rule chose
    (``docs/sweep.md``): desk fixation, word input 0 at every cycle of a no-word run, the six
    sequences only, no noise.
    """

    fixation: str = "desk"
    noling_word: str = "zero"
    wordless_training: bool = False
    input_noise: float = 0.0
    variant: str = ""

    def __post_init__(self) -> None:
        check_fixation(self.fixation)
        check_choice(self.noling_word, "noling_word", NOLING_WORDS)
        check_type(self.wordless_training, "wordless_training", bool, "true or false")
        check_input_noise(self.input_noise)
        if self.variant and self.variant not in VARIANTS:
            raise InputError(f"variant {self.variant!r} is not allowed; allowed: none, {', '.join(VARIANTS)}")
        if self.variant == "nolook" and not self.wordless_training:
            raise InputError("variant 'nolook' changes the word-less copies; it needs wordless_training")

    @property
    def training_id(self) -> str:
        """Name of the controllers this reading trains (shared by both ``noling_word`` values)."""
        words = "wordless" if self.wordless_training else "given"
        variant = f"-{self.variant}" if self.variant else ""
        return f"{self.fixation}-{words}-noise{self.input_noise:g}{variant}"

    @property
    def cell_id(self) -> str:
        """Name of this reading's cell: the training id and the word input of no-word runs."""
        return f"{self.training_id}-{self.noling_word}"

    @property
    def beyond_paper(self) -> bool:
        """True when the reading adds something the paper does not describe (word-less copies, noise,
        a variant)."""
        return self.wordless_training or self.input_noise > 0 or bool(self.variant)

    def world(self) -> WorldSettings:
        """The world of this reading: its fixation, with the whole-view eye camera."""
        return WorldSettings(fixation=self.fixation, **WHOLE_VIEW_EYE)

    def training(self, max_epochs: int | None = None, recipe_name: str = "default") -> TrainingSettings:
        """The training recipe (``recipe_name``: one of :data:`icubwords_lib.learning.recipe.RECIPES`, the
        default one unless said), with this reading's copies and noise."""
        extra = {} if max_epochs is None else {"max_epochs": max_epochs}
        extra.update(VARIANTS.get(self.variant, {}))
        return recipe(
            recipe_name, wordless_copies=self.wordless_training, input_noise=float(self.input_noise), **extra
        )

    def battery(self, trials: int, seed: int = 0) -> BatterySettings:
        """The open-loop settings: ``trials`` runs per condition, this reading's word input."""
        return BatterySettings(trials=trials, seed=seed, noling_word_feedback=self.noling_word == "feedback")

    def to_json(self) -> dict:
        """Plain JSON (the keys of ``sweep.json``'s ``reading``); ``variant`` only when there is one
        (a reading without keeps the JSON and the stage keys it had before variants existed)."""
        data = asdict(self)
        if not self.variant:
            del data["variant"]
        return data

    @classmethod
    def from_id(cls, cell_id: str) -> PaperReading:
        """The reading named ``cell_id`` (one of :func:`reading_ids`); InputError otherwise."""
        for r in [*grid(), *eyes_open_readings()]:
            if r.cell_id == cell_id:
                return r
        raise InputError(f"unknown reading {cell_id!r}; allowed: {', '.join(reading_ids())}")

    @classmethod
    def from_json(cls, data: dict) -> PaperReading:
        """Inverse of :meth:`to_json`; InputError (one line) for anything else."""
        needed = {f for f in cls.__dataclass_fields__} - {"variant"}
        if not isinstance(data, dict) or not needed <= set(data) <= needed | {"variant"}:
            raise InputError(f"reading {data!r} must be an object with keys {sorted(needed)} (and variant)")
        return cls(**data)


#: The default reading: the one closest to the paper's findings among those its text supports, by the
#: rule of docs/sweep.md applied to the committed sweep (figures/sweep/). The default world and
#: protocol of the library and of ``reproduce`` are this reading's.
DEFAULT_READING = PaperReading()


def grid(
    fixations: Sequence[str] = FIXATION_MODES,
    noling_words: Sequence[str] = NOLING_WORDS,
    wordless: Sequence[bool] = WORDLESS,
    noises: Sequence[float] = NOISES,
) -> list[PaperReading]:
    """Every combination of the given values, in a fixed order (24 readings by default)."""
    return [
        PaperReading(f, w, bool(wl), float(n))
        for f in fixations
        for wl in wordless
        for n in noises
        for w in noling_words
    ]


#: The reading the variants change: the closest to the paper's findings in the sweep.
EYES_OPEN_BASE = PaperReading("desk", "feedback", True, 0.1)


def eyes_open_readings() -> list[PaperReading]:
    """The base reading and each of :data:`VARIANTS` applied to it (``docs/eyes_open.md``)."""
    return [EYES_OPEN_BASE] + [replace(EYES_OPEN_BASE, variant=v) for v in VARIANTS]


def reading_ids() -> list[str]:
    """The ids of every reading: the grid's, then the variants'."""
    return [r.cell_id for r in grid()] + [r.cell_id for r in eyes_open_readings()[1:]]
