"""What a reproduction run is asked to do: :class:`ReproduceSettings` (the ``settings`` of
``results.json``), its world and its reading of the protocol.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import Any

from .checks import (
    check_choice,
    check_float,
    check_max_epochs,
    check_replications,
    check_seed,
    check_trials,
    check_type,
)
from .experiments import BatterySettings
from .readings import DEFAULT_READING, NOLING_WORDS, PaperReading, grid
from .settings_json import settings_from_json as settings_from_json  # re-exported (results)
from .training import TrainingSettings
from .world import DEFAULT_SETTINGS as DEFAULT_WORLD
from .world import WorldSettings


@dataclass(frozen=True)
class ReproduceSettings:
    """What a reproduction run does (the full run: the paper's sizes)."""

    replications: int = 10
    seed: int = 0
    trials: int = 100
    probe_trials: int = 10
    max_epochs: int | None = None  # None: the training recipe's own cap
    quick: bool = False
    #: The simulated world of every stage (the default: the default reading's, the library's default world).
    world: WorldSettings = DEFAULT_READING.world()
    #: The word input of every run without a word (NoLing, the variations, Figures 7 and 8, the
    #: probes): "feedback" or "zero" (:data:`icubwords_lib.readings.NOLING_WORDS`).
    noling_word: str = DEFAULT_READING.noling_word
    #: Train also on word-less copies of the sequences (goes past the paper; docs/sweep.md).
    wordless_training: bool = False
    #: sd of the noise on the sensory inputs in training (0: the paper).
    input_noise: float = 0.0

    @classmethod
    def of_reading(cls, reading: PaperReading, **overrides: Any) -> ReproduceSettings:
        """A full run in ``reading``'s world and protocol (``overrides`` replace other fields)."""
        return cls(
            world=reading.world(),
            noling_word=reading.noling_word,
            wordless_training=reading.wordless_training,
            input_noise=reading.input_noise,
            **overrides,
        )

    def describe(self) -> str:
        """These settings in a few words, e.g. ``reading desk-given-noise0-zero, 10 controllers, 100
        trials`` (the reading's fixation and protocol, or the fields when they are no reading of the
        sweep; the eye camera when it is not the reading's)."""
        w = self.world
        wanted = (w.fixation, self.noling_word, self.wordless_training, float(self.input_noise))
        matches = [
            r for r in grid() if (r.fixation, r.noling_word, r.wordless_training, r.input_noise) == wanted
        ]
        if matches and matches[0].world() == w:
            what = f"reading {matches[0].cell_id}"
        else:
            what = (
                f"fixation {w.fixation}, {w.eye_fov_deg:g}-degree {w.eye_width} x {w.eye_height} eye, "
                f"word input {self.noling_word}, word-less copies {str(self.wordless_training).lower()}, "
                f"noise {self.input_noise:g}"
            )
        return (
            f"{what}, {self.replications} controllers, {self.trials} trials{' (quick)' if self.quick else ''}"
        )

    @property
    def training(self) -> TrainingSettings:
        """The training recipe: the default one, with this run's epoch cap, copies and noise."""
        extra = {} if self.max_epochs is None else {"max_epochs": self.max_epochs}
        return TrainingSettings(wordless_copies=self.wordless_training, input_noise=self.input_noise, **extra)

    @property
    def battery(self) -> BatterySettings:
        """The open-loop settings: this run's trials, seed and word input of the no-word runs."""
        return BatterySettings(
            trials=self.trials, seed=self.seed, noling_word_feedback=self.noling_word == "feedback"
        )

    def __post_init__(self) -> None:
        check_replications(self.replications)
        check_seed(self.seed)
        check_trials(self.trials)
        check_trials(self.probe_trials, "probe trial count")
        if self.max_epochs is not None:
            check_max_epochs(self.max_epochs)
        check_type(self.quick, "quick", bool, "true or false")
        check_type(self.world, "world", WorldSettings, "a WorldSettings")
        check_choice(self.noling_word, "noling_word", NOLING_WORDS)
        check_type(self.wordless_training, "wordless_training", bool, "true or false")
        check_float(self.input_noise, "input_noise", 0, 1, why="the inputs themselves are in [0, 1]")

    @staticmethod
    def quick_settings(world: WorldSettings = DEFAULT_WORLD) -> ReproduceSettings:
        """The reduced run of ``--quick``: 3 trials per condition, 2,000 epochs at most, 1 probe trial."""
        return ReproduceSettings(world=world).reduced()

    def reduced(self) -> ReproduceSettings:
        """These settings as a quick run (the world and protocol kept; see :meth:`quick_settings`)."""
        return dataclasses.replace(self, trials=3, probe_trials=1, max_epochs=2000, quick=True)

    def full(self) -> ReproduceSettings:
        """These settings as a full run: the paper's trials, the world and protocol kept, and the
        number of controllers kept too unless this is a quick run (whose reduced number becomes the
        paper's 10): a full run of 30 controllers stays one."""
        return dataclasses.replace(
            ReproduceSettings(),
            replications=ReproduceSettings().replications if self.quick else self.replications,
            world=self.world,
            noling_word=self.noling_word,
            wordless_training=self.wordless_training,
            input_noise=self.input_noise,
        )

    def protocol(self) -> tuple[WorldSettings, str, bool, float]:
        """The world and the protocol, without the sizes (controllers, trials): two runs with the same
        protocol can be compared score by score whatever their sizes."""
        return (self.world, self.noling_word, self.wordless_training, float(self.input_noise))

    def to_json(self) -> dict:
        """Plain JSON (the world's tuples become lists; the world as :meth:`WorldSettings.to_json`)."""
        return {**asdict(self), "world": self.world.to_json()}

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> ReproduceSettings:
        """Inverse of :meth:`to_json`; a missing world is the default world."""
        fields = {k: v for k, v in data.items() if k != "world"}
        world = WorldSettings.from_json(data["world"]) if data.get("world") else DEFAULT_WORLD
        return dataclasses.replace(settings_from_json(cls, fields), world=world)
