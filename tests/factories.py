"""One factory of typed results for the tests (:class:`icubwords_lib.experiments.results.Results`).

``make_results()`` is a paper-like run of 3 controllers (every finding reproduced); each
keyword changes one part of it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from icubwords_lib.experiments.battery import BatterySettings
from icubwords_lib.experiments.open_loop import RunRecord
from icubwords_lib.experiments.results import (
    Figure7,
    Generalization,
    HiddenStates,
    LabelRun,
    Meaning,
    MeaningMap,
    ProbeCounts,
    ProbeRun,
    ReproduceSettings,
    Results,
    StaticCues,
    TrainingSummary,
)
from icubwords_lib.learning.training import Replication, TrainingSettings
from icubwords_lib.sim.objects import TRAINING_OBJECTS
from icubwords_lib.sim.world import WorldSettings

PROBES = ("rolling-cylinder", "sliding-cylinder", "fixed-box")
PAPER_SPHERE = LabelRun(
    label_track=(1, 1, 2, 2, 1),
    first_contact_s=3.0,
    final_label=1,
    start_label=1,
    labels_after_contact=(2, 2, 1),
    roundness_prediction_before_contact=0.87,
    roundness_prediction_min_after_contact=0.72,
)


def _per_object(values: Sequence[float]) -> dict[str, tuple[float, ...]]:
    return {n: tuple(values) for n in TRAINING_OBJECTS}


def make_results(
    *,
    epochs: Sequence[int] = (23000, 30000, 42000),
    converged: Sequence[bool] = (True, True, True),
    max_abs_error: Sequence[float] = (0.05, 0.05, 0.05),
    rates: Mapping[str, Sequence[float]] | None = None,
    by_object: Mapping[str, Mapping[str, Sequence[float]]] | None = None,
    touched: Mapping[str, Sequence[float]] | None = None,
    touched_by_object: Mapping[str, Mapping[str, Sequence[float]]] | None = None,
    trials: int = 100,
    quick: bool = False,
    fixation: str = "centroid",
    tilts: Sequence[float] = (0.43, 0.36, 0.61),
    sphere: LabelRun = PAPER_SPHERE,
    without_roundness_tracks: Sequence[Sequence[int]] | None = None,
    probe_labels: Sequence[int] = (1, 2, 3),
    probe_rates: Sequence[Sequence[float]] | None = None,
    probe_tracks: Mapping[str, tuple[Sequence[int], float | None]] | None = None,
    analysis_controller: int = 0,
    hidden: HiddenStates | None = None,
    meaning_map: MeaningMap | None = None,
) -> Results:
    """Typed results of a run of 3 controllers; see the module docstring."""
    n = len(epochs)
    reps = tuple(
        Replication(i, int(e), bool(c), 0.5, 2.0, 0.01, float(m))
        for i, (e, c, m) in enumerate(zip(epochs, converged, max_abs_error, strict=True))
    )
    rates = rates or {
        "ling": [1.0] * n,
        "noling": [1.0] * n,
        "position": [0.97, 0.93, 0.9],
        "size": [0.97, 0.95, 0.9],
    }
    touched = touched or {c: [1.0] * n for c in rates}
    gen = Generalization(
        rates={c: tuple(map(float, v)) for c, v in rates.items()},
        by_object={c: {k: tuple(x) for k, x in v.items()} for c, v in (by_object or {}).items()}
        or {c: _per_object(v) for c, v in rates.items()},
        touched={c: tuple(map(float, v)) for c, v in touched.items()},
        touched_by_object={
            c: {k: tuple(x) for k, x in v.items()} for c, v in (touched_by_object or {}).items()
        }
        or {c: _per_object(v) for c, v in touched.items()},
        test_settings=BatterySettings(trials=trials),
    )
    tracks = without_roundness_tracks or [[i + 1] * 30 for i in range(len(TRAINING_OBJECTS))]
    without = {
        name: LabelRun(tuple(t), None, t[-1], t[0]) for name, t in zip(TRAINING_OBJECTS, tracks, strict=True)
    }
    probe_rates = probe_rates or [np.eye(3)[label - 1].tolist() for label in probe_labels]
    probe_tracks = probe_tracks or {}
    probes = {
        name: ProbeRun(
            label,
            tuple(np.eye(3)[label - 1]),
            tuple(probe_tracks.get(name, ([label] * 30, 3.0))[0]),
            probe_tracks.get(name, ([label] * 30, 3.0))[1],
        )
        for name, label in zip(PROBES, probe_labels, strict=True)
    }
    stats = {
        name: ProbeCounts(
            tuple(int(round(100 * r)) for r in rate),  # type: ignore[arg-type]
            tuple(rate),  # type: ignore[arg-type]
            ((0, 0, 0),) * n,
            int(np.argmax(rate)) + 1,
        )
        for name, rate in zip(PROBES, probe_rates, strict=True)
    }
    meaning = Meaning(
        analysis_controller=analysis_controller,
        figure7=Figure7({"sphere": sphere}, without),
        probes=probes,
        probe_statistics=stats,
        meaning_map=meaning_map
        or MeaningMap((0.0, 90.0), (0.2, 40.0), ((1, 2), (3, 3)), ((0.0, 0.031), (0.0001, 0.0))),
        hidden_states=hidden or HiddenStates((0.7, 0.2), (0.1, 1.2), (6, 8, None), 0.1, 1.2),
    )
    roundness = (0.87, 0.74, 0.41)
    return Results(
        settings=ReproduceSettings(quick=quick).in_world(WorldSettings(fixation=fixation)),
        version="test",
        training=TrainingSummary(TrainingSettings(), reps),
        generalization=gen,
        static_cues=StaticCues(
            dict(zip(TRAINING_OBJECTS, tilts, strict=True)),
            dict(zip(TRAINING_OBJECTS, roundness, strict=True)),
            max(tilts) - min(tilts),
        ),
        meaning=meaning,
        timings={"record": 1.0, "total": 1.0},
    )


def run_record(
    labels, first_contact=None, word=0, kind="noround", name=None, success=False, rp=None, controller=0
) -> RunRecord:
    """A hand-made record of an open-loop run: ``labels`` a string of labels ("1122"), ``word`` the
    object's own word (its name from it unless ``name``; None: a probe), ``rp`` the roundness
    prediction at every cycle (0.8 throughout unless given)."""
    names = ("sphere", "box", "cylinder")
    labels = tuple(int(c) for c in labels)
    return RunRecord(
        kind=kind,
        controller=controller,
        index=0,
        object_name=name or (names[word] if word is not None else "rolling-cylinder"),
        word=word,
        labels=labels,
        first_contact=first_contact,
        success=success,
        roundness_prediction=tuple(rp if rp is not None else [0.8] * len(labels)),
    )


def make_cue_runs(n_controllers: int = 4, seed: int = 3, cycles: int = 30):
    """A cue-conflict result of hand-made clean runs (no swaps): every object of the default test,
    ``n_controllers`` controllers, random labels at each cycle and the touch from a random cycle on
    (never for every third run), from ``default_rng(seed)``."""
    from icubwords_lib.experiments.cue_conflict import CueConflictResult, CueConflictRun, CueConflictSettings

    rng = np.random.default_rng(seed)
    settings = CueConflictSettings()
    clean = []
    for name in settings.objects:
        for c in range(n_controllers):
            labels = tuple(int(v) for v in rng.integers(1, 4, size=cycles))
            start = int(rng.integers(0, cycles))
            touch = tuple(int(k >= start and (c + start) % 3 != 0) for k in range(cycles))
            words = tuple(float(w) for w in np.eye(3)[labels[-1] - 1])
            pred = tuple(float(v) for v in rng.uniform(size=cycles))
            clean.append(CueConflictRun(name, c, 0, None, None, None, labels[-1], words, labels, pred, touch))
    return CueConflictResult(settings, n_controllers, tuple(clean), ())
