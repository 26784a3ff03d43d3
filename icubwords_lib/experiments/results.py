"""What a reproduction run is asked to do and what it found: the typed ``results.json``.

The run (:func:`icubwords_lib.runs.pipeline.reproduce`) builds one :class:`Results`; the report
(:mod:`icubwords_lib.reports.report`), the course and the worked solutions read its fields.
Every type is a frozen dataclass with ``to_json`` (plain JSON: lists, dicts, numbers)
and ``from_json`` (its inverse), so ``Results.from_json(r.to_json()) == r``.

Layout of ``results.json`` (the keys are the field names):

* ``settings`` (:class:`ReproduceSettings`), ``version``, ``quick``, ``note``;
* ``training``: the recipe and one :class:`Replication` row per controller;
* ``generalization`` (:class:`Generalization`): success and touch rates of the battery;
* ``static_cues`` (:class:`StaticCues`): the training objects' sensors at t = 0;
* the meaning stage's numbers (:class:`Meaning`, also written alone as ``probes.json``):
  ``analysis_controller``, ``figure7``, ``probes``, ``probe_statistics``, ``meaning_map``,
  ``hidden_states``;
* ``timings``: seconds per stage, and ``total``;
* beside the scores, their 95 % intervals over controllers (:meth:`Results.intervals`; derived:
  written for the reader, recomputed, never read back): ``generalization.intervals`` (the success
  and touch rates), ``training.intervals`` (fits, epochs) and ``probe_statistics.NAME.
  paper_label_interval`` (the share of the probe's runs given the paper's label).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from icubwords_lib.base.errors import InputError
from icubwords_lib.base.fileio import read_json
from icubwords_lib.base.intervals import Interval
from icubwords_lib.experiments.battery import CONDITIONS, BatterySettings
from icubwords_lib.experiments.reproduce_settings import ReproduceSettings as ReproduceSettings
from icubwords_lib.experiments.reproduce_settings import settings_from_json as settings_from_json
from icubwords_lib.learning.training import Replication, TrainingSettings

J = TypeVar("J")


#: Rates per controller, shape (R,), in [0, 1], keyed by condition or object.
Rates = tuple[float, ...]


def _floats(values: Sequence[float]) -> Rates:
    return tuple(float(v) for v in values)


def _rates_json(rates: Mapping[str, Rates]) -> dict[str, list[float]]:
    return {k: list(v) for k, v in rates.items()}


@dataclass(frozen=True)
class TrainingSummary:
    """The recipe and the end of training of every replication."""

    settings: TrainingSettings
    replications: tuple[Replication, ...]

    @property
    def epochs(self) -> np.ndarray:
        """Epochs per replication, shape (R,), int."""
        return np.array([r.epochs for r in self.replications], dtype=int)

    @property
    def converged(self) -> np.ndarray:
        """Stop rule met per replication, shape (R,), bool."""
        return np.array([r.converged for r in self.replications], dtype=bool)

    def to_json(self) -> dict:
        """Plain JSON."""
        return {"settings": asdict(self.settings), "replications": [r.to_json() for r in self.replications]}

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> TrainingSummary:
        """Inverse of :meth:`to_json`."""
        return cls(
            TrainingSettings.from_json(data["settings"]),
            tuple(Replication.from_json(r) for r in data["replications"]),
        )


@dataclass(frozen=True)
class Generalization:
    """The open-loop battery: per condition, rates per controller, shape (R,), in [0, 1]."""

    rates: dict[str, Rates]  #: success rate per condition
    by_object: dict[str, dict[str, Rates]]  #: success rate per condition and object
    touched: dict[str, Rates]  #: share of trials in which the hand touched the object
    touched_by_object: dict[str, dict[str, Rates]]  #: the same per object
    test_settings: BatterySettings

    def mean(self, condition: str) -> float:
        """Mean success of ``condition`` over the controllers, in [0, 1]."""
        return float(np.mean(self.rates[condition]))

    @classmethod
    def from_battery_summary(cls, summary: Mapping[str, Any]) -> Generalization:
        """From ``battery.json`` (:func:`icubwords_lib.experiments.battery.battery_summary`)."""
        c = summary["conditions"]
        return cls(
            rates={k: _floats(v["rates"]) for k, v in c.items()},
            by_object={k: {n: _floats(x) for n, x in v["by_object"].items()} for k, v in c.items()},
            touched={k: _floats(v["touched"]) for k, v in c.items()},
            touched_by_object={
                k: {n: _floats(x) for n, x in v["touched_by_object"].items()} for k, v in c.items()
            },
            test_settings=settings_from_json(BatterySettings, summary["settings"]),
        )

    def to_json(self) -> dict:
        """Plain JSON: each condition's rates under its name, then the other fields."""
        return {
            **_rates_json(self.rates),
            "by_object": {k: _rates_json(v) for k, v in self.by_object.items()},
            "touched": _rates_json(self.touched),
            "touched_by_object": {k: _rates_json(v) for k, v in self.touched_by_object.items()},
            "test_settings": asdict(self.test_settings),
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> Generalization:
        """Inverse of :meth:`to_json`."""
        return cls(
            rates={c: _floats(data[c]) for c in CONDITIONS if c in data},
            by_object={k: {n: _floats(x) for n, x in v.items()} for k, v in data["by_object"].items()},
            touched={k: _floats(v) for k, v in data["touched"].items()},
            touched_by_object={
                k: {n: _floats(x) for n, x in v.items()} for k, v in data["touched_by_object"].items()
            },
            test_settings=settings_from_json(BatterySettings, data["test_settings"]),
        )


@dataclass(frozen=True)
class StaticCues:
    """The training objects' sensors at t = 0 (scaled to [0, 1]): what names them before any contact."""

    neck_tilt: dict[str, float]
    roundness: dict[str, float]
    tilt_spread: float  #: max - min of ``neck_tilt``

    def to_json(self) -> dict:
        """Plain JSON."""
        return asdict(self)

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> StaticCues:
        """Inverse of :meth:`to_json`."""
        return cls(dict(data["neck_tilt"]), dict(data["roundness"]), float(data["tilt_spread"]))


@dataclass(frozen=True)
class LabelRun:
    """One open-loop run without word input, as labels: the numbers behind a Figure 7 panel.

    The three contact fields are None when the hand never touched the object.
    """

    label_track: tuple[int, ...]  #: the label (1-3, the largest word output) at every cycle
    first_contact_s: float | None  #: time of the first touch reading (s)
    final_label: int
    start_label: int
    labels_after_contact: tuple[int, ...] | None = None  #: the labels of the 5 cycles from contact on
    #: mean roundness prediction of the 3 cycles before contact (:data:`~icubwords_lib.experiments.open_loop.
    #: DIP_BEFORE`; None if contact at t = 0)
    roundness_prediction_before_contact: float | None = None
    #: lowest of the 6 cycles from contact (:data:`~icubwords_lib.experiments.open_loop.DIP_AFTER`; None
    #: if at t = 0)
    roundness_prediction_min_after_contact: float | None = None

    def to_json(self) -> dict:
        """Plain JSON; the contact fields only when there was a contact."""
        out: dict[str, Any] = {
            "label_track": list(self.label_track),
            "first_contact_s": self.first_contact_s,
            "final_label": self.final_label,
            "start_label": self.start_label,
        }
        if self.first_contact_s is not None:
            out["labels_after_contact"] = list(self.labels_after_contact or ())
            out["roundness_prediction_before_contact"] = self.roundness_prediction_before_contact
            out["roundness_prediction_min_after_contact"] = self.roundness_prediction_min_after_contact
        return out

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> LabelRun:
        """Inverse of :meth:`to_json`."""
        after = data.get("labels_after_contact")
        return cls(
            label_track=tuple(int(v) for v in data["label_track"]),
            first_contact_s=data["first_contact_s"],
            final_label=int(data["final_label"]),
            start_label=int(data["start_label"]),
            labels_after_contact=None if after is None else tuple(int(v) for v in after),
            roundness_prediction_before_contact=data.get("roundness_prediction_before_contact"),
            roundness_prediction_min_after_contact=data.get("roundness_prediction_min_after_contact"),
        )


@dataclass(frozen=True)
class Figure7:
    """Figure 7's runs of the analysis controller, by training object, with and without roundness."""

    with_roundness: dict[str, LabelRun]
    without_roundness: dict[str, LabelRun]

    def to_json(self) -> dict:
        """Plain JSON."""
        return {
            "with_roundness": {n: r.to_json() for n, r in self.with_roundness.items()},
            "without_roundness": {n: r.to_json() for n, r in self.without_roundness.items()},
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> Figure7:
        """Inverse of :meth:`to_json`."""
        return cls(
            {n: LabelRun.from_json(r) for n, r in data["with_roundness"].items()},
            {n: LabelRun.from_json(r) for n, r in data["without_roundness"].items()},
        )


@dataclass(frozen=True)
class ProbeRun:
    """One Figure 8 probe run of the analysis controller (no word input)."""

    label: int  #: the final label, 1-3
    final_words: tuple[float, ...]  #: the three word outputs at the last cycle
    label_track: tuple[int, ...]  #: the label at every cycle
    first_contact_s: float | None  #: time of the first touch reading (s), None if never

    def to_json(self) -> dict:
        """Plain JSON."""
        return {
            "label": self.label,
            "final_words": list(self.final_words),
            "label_track": list(self.label_track),
            "first_contact_s": self.first_contact_s,
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> ProbeRun:
        """Inverse of :meth:`to_json`."""
        return cls(
            int(data["label"]),
            _floats(data["final_words"]),
            tuple(int(v) for v in data["label_track"]),
            data["first_contact_s"],
        )


@dataclass(frozen=True)
class ProbeCounts:
    """One probe's labels over every controller and trial (:func:`analysis.probe_statistics`)."""

    counts: tuple[int, int, int]  #: trials given label 1, 2, 3
    rates: tuple[float, float, float]  #: the same as shares, rounded to 4 decimals
    per_controller: tuple[tuple[int, int, int], ...]  #: counts per controller, shape (R, 3)
    majority_label: int

    def to_json(self) -> dict:
        """Plain JSON."""
        return {
            "counts": list(self.counts),
            "rates": list(self.rates),
            "per_controller": [list(r) for r in self.per_controller],
            "majority_label": self.majority_label,
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> ProbeCounts:
        """Inverse of :meth:`to_json`."""
        return cls(
            tuple(int(v) for v in data["counts"]),  # type: ignore[arg-type]
            _floats(data["rates"]),  # type: ignore[arg-type]
            tuple(tuple(int(v) for v in r) for r in data["per_controller"]),  # type: ignore[misc]
            int(data["majority_label"]),
        )


@dataclass(frozen=True)
class MeaningMap:
    """Labels of a lying cylinder on a (mass, axis angle) grid (:func:`analysis.meaning_map`)."""

    angles_deg: tuple[float, ...]  #: columns
    masses_kg: tuple[float, ...]  #: rows
    labels: tuple[tuple[int, ...], ...]  #: shape (masses, angles), 1-3
    moved_m: tuple[tuple[float, ...], ...]  #: how far the object moved (m), same shape

    def to_json(self) -> dict:
        """Plain JSON."""
        return {
            "angles_deg": list(self.angles_deg),
            "masses_kg": list(self.masses_kg),
            "labels": [list(r) for r in self.labels],
            "moved_m": [list(r) for r in self.moved_m],
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> MeaningMap:
        """Inverse of :meth:`to_json`."""
        return cls(
            _floats(data["angles_deg"]),
            _floats(data["masses_kg"]),
            tuple(tuple(int(v) for v in r) for r in data["labels"]),
            tuple(_floats(r) for r in data["moved_m"]),
        )


@dataclass(frozen=True)
class HiddenStates:
    """The analysis controller's hidden states for the training objects (no word input)."""

    explained_variance: tuple[float, ...]  #: of the first two principal components
    separation: tuple[float, ...]  #: smallest distance between the objects' states, per cycle
    first_contact: tuple[int | None, ...]  #: first touch cycle of sphere, box, cylinder
    separation_before_contact: float  #: largest ``separation`` before the first contact
    separation_after_contact: float  #: largest ``separation`` from the first contact on

    def to_json(self) -> dict:
        """Plain JSON."""
        return {
            "explained_variance": list(self.explained_variance),
            "separation": list(self.separation),
            "first_contact": list(self.first_contact),
            "separation_before_contact": self.separation_before_contact,
            "separation_after_contact": self.separation_after_contact,
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> HiddenStates:
        """Inverse of :meth:`to_json`."""
        return cls(
            _floats(data["explained_variance"]),
            _floats(data["separation"]),
            tuple(data["first_contact"]),
            float(data["separation_before_contact"]),
            float(data["separation_after_contact"]),
        )


@dataclass(frozen=True)
class Meaning:
    """The meaning stage's numbers (``probes.json``): Figures 7 and 8, probes, map, hidden states."""

    analysis_controller: int
    figure7: Figure7
    probes: dict[str, ProbeRun]
    probe_statistics: dict[str, ProbeCounts]
    meaning_map: MeaningMap
    hidden_states: HiddenStates

    def to_json(self) -> dict:
        """Plain JSON (the fields under their names)."""
        return {
            "analysis_controller": self.analysis_controller,
            "figure7": self.figure7.to_json(),
            "probes": {n: p.to_json() for n, p in self.probes.items()},
            "probe_statistics": {n: p.to_json() for n, p in self.probe_statistics.items()},
            "meaning_map": self.meaning_map.to_json(),
            "hidden_states": self.hidden_states.to_json(),
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> Meaning:
        """Inverse of :meth:`to_json` (other keys, such as ``quick``, are ignored)."""
        return cls(
            int(data["analysis_controller"]),
            Figure7.from_json(data["figure7"]),
            {n: ProbeRun.from_json(p) for n, p in data["probes"].items()},
            {n: ProbeCounts.from_json(p) for n, p in data["probe_statistics"].items()},
            MeaningMap.from_json(data["meaning_map"]),
            HiddenStates.from_json(data["hidden_states"]),
        )


@dataclass(frozen=True)
class CueConflict:
    """The cue-conflict stage's scores (``cue_conflict.json``; :mod:`icubwords_lib.experiments.cue_conflict`):
    each a share in [0, 1] with its 95 % interval over controllers, by the names of
    :func:`~icubwords_lib.experiments.cue_conflict.cue_conflict_scores`, and per controller the input units
    whose swap changes its labels most often (empty when none does)."""

    scores: dict[str, Interval]
    decides: tuple[tuple[str, ...], ...]

    def to_json(self) -> dict:
        """Plain JSON."""
        return {
            "scores": {k: v.to_json() for k, v in self.scores.items()},
            "decides": [list(d) for d in self.decides],
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> CueConflict:
        """Inverse of :meth:`to_json` (other keys, such as the runs, are ignored)."""
        return cls(
            {k: Interval.from_json(v) for k, v in data["scores"].items()},
            tuple(tuple(str(u) for u in d) for d in data["decides"]),
        )


QUICK_NOTE = "QUICK RUN: reduced trials and capped epochs; not the reproduction"


@dataclass(frozen=True)
class Results:
    """Everything a reproduction run measured (``results.json``)."""

    settings: ReproduceSettings
    version: str
    training: TrainingSummary
    generalization: Generalization
    static_cues: StaticCues
    meaning: Meaning
    timings: dict[str, float]  #: seconds per stage, and "total"
    #: the cue-conflict test (None for a run made before the stage existed)
    cue_conflict: CueConflict | None = None

    @property
    def quick(self) -> bool:
        """A reduced run (``--quick``), not the reproduction."""
        return self.settings.quick

    @property
    def note(self) -> str:
        """What a quick run is ("" for a full run)."""
        return QUICK_NOTE if self.quick else ""

    def to_json(self) -> dict:
        """Plain JSON: ``results.json``."""
        return {
            "quick": self.quick,
            "note": self.note,
            "version": self.version,
            "settings": self.settings.to_json(),
            **self._with_intervals(),
            "static_cues": self.static_cues.to_json(),
            **({"cue_conflict": self.cue_conflict.to_json()} if self.cue_conflict is not None else {}),
            "timings": dict(self.timings),
        }

    def _with_intervals(self) -> dict:
        """The training, battery and meaning sections, each score's interval beside it (derived)."""
        iv = {k: v.to_json() for k, v in self.intervals().items()}
        training = {**self.training.to_json(), "intervals": {k: iv[k] for k in ("fits", "epochs") if k in iv}}
        battery = ("ling", "noling", "position", "size", "ling_noling_difference", "touch_noling")
        generalization = {
            **self.generalization.to_json(),
            "intervals": {k: iv[k] for k in battery if k in iv},
        }
        meaning = self.meaning.to_json()
        for name, stat in meaning["probe_statistics"].items():
            if f"probe.{name}" in iv:
                stat["paper_label_interval"] = iv[f"probe.{name}"]
        return {"training": training, "generalization": generalization, **meaning}

    def intervals(self) -> dict[str, Interval]:
        """Every score of the run with its 95 % interval over controllers (:mod:`.run_intervals`)."""
        from icubwords_lib.experiments.run_intervals import run_intervals

        return run_intervals(self)

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> Results:
        """Inverse of :meth:`to_json`."""
        return cls(
            settings=ReproduceSettings.from_json(data["settings"]),
            version=str(data["version"]),
            training=TrainingSummary.from_json(data["training"]),
            generalization=Generalization.from_json(data["generalization"]),
            static_cues=StaticCues.from_json(data["static_cues"]),
            meaning=Meaning.from_json(data),
            timings={k: float(v) for k, v in data["timings"].items()},
            cue_conflict=CueConflict.from_json(data["cue_conflict"]) if "cue_conflict" in data else None,
        )


def read_results_file(cls: type[J], path: str | Path, what: str) -> J:
    """``cls.from_json`` of the JSON file ``path`` (a results.json, a probes.json).

    Raises :class:`InputError` naming the file when it is missing, not JSON, or not what
    ``cls`` reads (a key missing, a value of the wrong type or out of range).
    """
    data = read_json(path, what)
    try:
        if not isinstance(data, Mapping):
            raise TypeError(f"it holds {type(data).__name__}, not an object")
        return cls.from_json(data)  # type: ignore[attr-defined]
    except KeyError as exc:
        raise InputError(f"{what} file {str(path)!r} lacks {exc}; is it written by 'reproduce'?") from None
    except (TypeError, ValueError, AttributeError) as exc:  # InputError is a ValueError
        raise InputError(f"{what} file {str(path)!r} is not what 'reproduce' writes ({exc})") from None
