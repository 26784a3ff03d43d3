"""What a reproduction run is asked to do: :class:`ReproduceSettings` (the ``settings`` of
``results.json``), its world and its reading of the protocol, and the settings a results folder
was made with (:func:`results_settings`).
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from icubwords_lib.base.checks import (
    check_max_epochs,
    check_replications,
    check_seed,
    check_trials,
    check_type,
)
from icubwords_lib.base.errors import InputError
from icubwords_lib.base.fileio import read_json
from icubwords_lib.base.settings_json import settings_from_json as settings_from_json  # re-exported (results)
from icubwords_lib.experiments.battery import BatterySettings
from icubwords_lib.experiments.protocol import DEFAULT_READING, PaperReading, reading_ids
from icubwords_lib.learning.training import TrainingSettings
from icubwords_lib.sim.world import WorldSettings

#: The sizes of a run: every field of :class:`ReproduceSettings` but its reading and world.
SIZES = ("replications", "seed", "trials", "probe_trials", "max_epochs", "quick")


@dataclass(frozen=True)
class ReproduceSettings:
    """What a reproduction run does (the full run: the paper's sizes), in which reading of the
    protocol and in which world.

    The training recipe (:attr:`training`) and the battery (:attr:`battery`) are the reading's
    (:meth:`PaperReading.training`, :meth:`PaperReading.battery`) at this run's sizes.
    """

    replications: int = 10
    seed: int = 0
    trials: int = 100
    probe_trials: int = 10
    max_epochs: int | None = None  # None: the training recipe's own cap
    quick: bool = False
    #: The reading of the protocol: fixation, word input of the runs without a word (NoLing, the
    #: variations, Figures 7 and 8, the probes), word-less copies, training noise, variant.
    reading: PaperReading = DEFAULT_READING
    #: The simulated world of every stage, which fixates as the reading says; None (the default):
    #: the reading's world (:meth:`PaperReading.world`, the whole-view eye camera).
    world: WorldSettings = None  # type: ignore[assignment]  # set in __post_init__

    def __post_init__(self) -> None:
        check_replications(self.replications)
        check_seed(self.seed)
        check_trials(self.trials)
        check_trials(self.probe_trials, "probe trial count")
        if self.max_epochs is not None:
            check_max_epochs(self.max_epochs)
        check_type(self.quick, "quick", bool, "true or false")
        check_type(self.reading, "reading", PaperReading, "a PaperReading")
        if self.world is None:
            object.__setattr__(self, "world", self.reading.world())
        check_type(self.world, "world", WorldSettings, "a WorldSettings")
        if self.world.fixation != self.reading.fixation:
            raise InputError(
                f"the world's fixation {self.world.fixation!r} is not the reading's "
                f"{self.reading.fixation!r}; give a world with the reading's fixation (in_world)"
            )

    @classmethod
    def of_reading(cls, reading: PaperReading, **overrides: Any) -> ReproduceSettings:
        """A full run in ``reading``'s world and protocol (``overrides`` replace other fields)."""
        return cls(reading=reading, **overrides)

    def in_world(self, world: WorldSettings) -> ReproduceSettings:
        """These settings in ``world``: the reading's fixation becomes the world's."""
        reading = dataclasses.replace(self.reading, fixation=world.fixation)
        return dataclasses.replace(self, reading=reading, world=world)

    def describe(self) -> str:
        """These settings in a few words, e.g. ``reading desk-given-noise0-zero, 10 controllers, 100
        trials`` (the reading's id, or its fields when it is no reading of the sweep or the world
        is not the reading's, e.g. another eye camera)."""
        r, w = self.reading, self.world
        if w == r.world() and r.cell_id in reading_ids():
            what = f"reading {r.cell_id}"
        else:
            what = (
                f"fixation {w.fixation}, {w.eye_fov_deg:g}-degree {w.eye_width} x {w.eye_height} eye, "
                f"word input {r.noling_word}, word-less copies {str(r.wordless_training).lower()}, "
                f"noise {r.input_noise:g}{f', variant {r.variant}' if r.variant else ''}"
            )
        return (
            f"{what}, {self.replications} controllers, {self.trials} trials{' (quick)' if self.quick else ''}"
        )

    @property
    def training(self) -> TrainingSettings:
        """The training recipe: the reading's (:meth:`PaperReading.training`), with this run's epoch cap."""
        return self.reading.training(self.max_epochs)

    @property
    def battery(self) -> BatterySettings:
        """The open-loop settings: the reading's (:meth:`PaperReading.battery`), this run's trials
        and seed."""
        return self.reading.battery(self.trials, self.seed)

    def reduced(self) -> ReproduceSettings:
        """These settings as the quick run of ``--quick`` (the reading and world kept): 3 trials per
        condition, 2,000 epochs at most, 1 probe trial."""
        return dataclasses.replace(self, trials=3, probe_trials=1, max_epochs=2000, quick=True)

    def full(self) -> ReproduceSettings:
        """These settings as a full run: the paper's trials, the world and protocol kept, and the
        number of controllers kept too unless this is a quick run (whose reduced number becomes the
        paper's 10): a full run of 30 controllers stays one."""
        replications = ReproduceSettings().replications if self.quick else self.replications
        return ReproduceSettings(replications=replications, reading=self.reading, world=self.world)

    def protocol(self) -> tuple[WorldSettings, PaperReading]:
        """The world and the reading, without the sizes (controllers, trials): two runs with the same
        protocol can be compared score by score whatever their sizes."""
        return (self.world, self.reading)

    def to_json(self) -> dict:
        """Plain JSON: the sizes, the world (:meth:`WorldSettings.to_json`) and, beside them, the
        reading's fields but its fixation (the world's): ``noling_word``, ``wordless_training``,
        ``input_noise`` and, when there is one, ``variant``."""
        protocol = {k: v for k, v in self.reading.to_json().items() if k != "fixation"}
        return {**{k: getattr(self, k) for k in SIZES}, "world": self.world.to_json(), **protocol}

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> ReproduceSettings:
        """Inverse of :meth:`to_json`; a missing world is the default reading's, a missing field of
        the reading its default."""
        world = WorldSettings.from_json(data["world"]) if data.get("world") else DEFAULT_READING.world()
        reading = settings_from_json(PaperReading, {**data, "fixation": world.fixation})
        sizes = {k: v for k, v in data.items() if k in SIZES}
        return settings_from_json(cls, {**sizes, "reading": reading, "world": world})


def results_settings(folder: Path, if_damaged: ReproduceSettings | None = None) -> ReproduceSettings:
    """The settings a results folder was made with (its ``results.json``), as a full run; the default
    full run when the folder has none.

    So that a folder made in another world or protocol (``reproduce --fixation base``,
    ``--reading ID``) is reused as it is, not recomputed in the default one. A damaged
    ``results.json`` raises :class:`InputError` naming it (its run could be replaced by one in
    another world), unless ``if_damaged`` gives the settings to use then.
    """
    if not isinstance(folder, (str, os.PathLike)) or not str(folder).strip():
        raise InputError(f"results folder {folder!r} is not a folder name; give a path")
    path = Path(folder) / "results.json"
    if not path.exists():
        return ReproduceSettings()
    try:
        data = read_json(path, "results")
        if not isinstance(data, dict) or not isinstance(data.get("settings"), dict):
            raise InputError(f"results file {str(path)!r} has no object 'settings'")
        return ReproduceSettings.from_json(data["settings"]).full()
    except (InputError, KeyError, TypeError, AttributeError) as exc:
        if if_damaged is not None:
            return if_damaged
        raise InputError(
            f"{exc if isinstance(exc, InputError) else f'results file {str(path)!r} is damaged ({exc})'}; "
            "it names the world of that folder's run: repair or delete it, or give --fixation or --reading"
        ) from None


def results_world(folder: Path, if_damaged: WorldSettings | None = None) -> WorldSettings:
    """The world of :func:`results_settings` (``if_damaged``: the world to use for a damaged file)."""
    fallback = None if if_damaged is None else ReproduceSettings().in_world(if_damaged)
    return results_settings(folder, fallback).world
