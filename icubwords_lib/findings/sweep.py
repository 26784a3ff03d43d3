"""The sweep of readings: every open point of the protocol as a named setting, run the same way.

The readings are :class:`~icubwords_lib.experiments.protocol.PaperReading` objects
(:mod:`icubwords_lib.experiments.protocol`
lists the four settings and ``docs/sweep.md`` quotes the sentence each one reads); this module
holds the sweep's settings, its cells and their scores, the rule that picks the default, and
the report; :mod:`icubwords_lib.runs.sweep_runner` runs it.

Every cell uses the same eye camera, :data:`icubwords_lib.sim.world.WHOLE_VIEW_EYE`, which
keeps every object and probe whole in the image. A sweep has three stages, each
restartable on its own: each file is followed by its stage marker ``.stage-<name>.json``
beside it (:mod:`icubwords_lib.base.stage_cache`, :mod:`icubwords_lib.runs.sweep_files`), and a finished
file is reused when its marker holds the key of the same settings, redone when it is damaged,
and refused without ``--force`` when it was made otherwise:

1. ``record/<fixation>.npz``: the scripted reach for each fixation (the training set);
2. ``train/<training id>.npz``: ten controllers per (fixation, word-less training,
   noise); cells that differ only in the test protocol share them;
3. ``cells/<cell id>.npz``: the open-loop runs of one cell
(:class:`~icubwords_lib.experiments.open_loop.RunRecord`
   fields as arrays), and its scores (:mod:`icubwords_lib.findings.scores` of
   :mod:`icubwords_lib.findings.judge`).

The runs of one cell, per controller, with ``trials`` = n: n Ling runs, n NoLing runs,
n runs without word and roundness at the NoLing positions, and n // 3 runs of each probe
with and without roundness (trial i of the training-object runs uses object i mod 3, as
in the battery; positions jittered by 5 mm from seeded generators, as in the battery and
the probes). Tasks run on local worker processes, or on a Dask cluster given its
scheduler's address; every task builds its own pybullet client from explicit seeds, so
results are identical whichever runs them.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from icubwords_lib.base.checks import (
    MAX_CYCLES,
    MAX_EPOCHS,
    MIN_CYCLES,
    check_choice,
    check_int,
    check_replications,
    check_seed,
)
from icubwords_lib.base.errors import InputError
from icubwords_lib.base.fileio import read_json
from icubwords_lib.base.intervals import Interval
from icubwords_lib.experiments.protocol import PaperReading
from icubwords_lib.findings.judge import FINDINGS
from icubwords_lib.findings.scores import Scores, distances, overall_distance, paper_label_share
from icubwords_lib.learning.training import RECIPES
from icubwords_lib.sim.objects import PAPER_PROBE_LABELS, TRAINING_OBJECTS
from icubwords_lib.sim.recording import N_CYCLES
from icubwords_lib.sim.world import WHOLE_VIEW_EYE

#: Format version of the cell files.
CELL_FORMAT = 1


#: Upper bound of the runs per condition per controller of a sweep cell (10 times the default).
MAX_TRIALS = 120


@dataclass(frozen=True)
class SweepSettings:
    """How much each cell runs: ``trials`` per condition per controller, R replications."""

    trials: int = 12
    replications: int = 10
    seed: int = 0
    #: cap of the training epochs (None: the recipe's default, 100,000)
    max_epochs: int | None = None
    #: cycles of every open-loop run (the paper: 30; fewer only to test the machinery quickly)
    cycles: int = N_CYCLES
    #: the training recipe of every cell (:data:`icubwords_lib.learning.training.RECIPES`;
    #: docs/training_decisions.md)
    recipe: str = "default"

    def __post_init__(self) -> None:
        n_obj = len(TRAINING_OBJECTS)
        check_int(
            self.trials, "trials", n_obj, MAX_TRIALS, "one run of each object at least; 10 x the default"
        )
        check_replications(self.replications)
        check_seed(self.seed)
        if self.max_epochs is not None:
            check_int(self.max_epochs, "max_epochs", 1, MAX_EPOCHS)
        check_int(self.cycles, "cycles", MIN_CYCLES, MAX_CYCLES)
        check_choice(self.recipe, "recipe", RECIPES)

    def key(self) -> dict:
        """These settings as part of a cell's key: without ``recipe`` when it is the default, so the
        cells of sweeps made before the field existed keep their keys."""
        out = asdict(self)
        if out["recipe"] == "default":
            del out["recipe"]
        return out

    @property
    def probe_trials(self) -> int:
        """Runs of each probe per controller and roundness condition: as many as of each training object."""
        return max(1, self.trials // len(TRAINING_OBJECTS))


@dataclass(frozen=True)
class Cell:
    """One reading's result: its scores, its controllers' training, and what it cost."""

    reading: PaperReading
    scores: Scores
    epochs: tuple[int, ...]
    converged: tuple[bool, ...]
    train_seconds: float
    test_seconds: float
    #: every score (and ``distance``) with its 95 % interval over controllers (scores.score_intervals)
    intervals: dict[str, Interval] = field(default_factory=dict)

    @property
    def distance(self) -> Interval:
        """The overall distance with its interval (a zero-width one if the cell has no intervals)."""
        d = overall_distance(self.scores)
        return self.intervals.get("distance", Interval(d, d, d, len(self.epochs)))

    def to_json(self) -> dict:
        """Plain JSON: the reading, its scores (with ``distance``) and intervals, training and times."""
        return {
            "id": self.reading.cell_id,
            "reading": self.reading.to_json(),
            "beyond_paper": self.reading.beyond_paper,
            "scores": self.scores.to_json(),
            "distances": distances(self.scores),
            "intervals": {k: v.to_json() for k, v in self.intervals.items()},
            "training": {"epochs": list(self.epochs), "converged": list(self.converged)},
            "seconds": {"train": round(self.train_seconds, 1), "test": round(self.test_seconds, 1)},
        }

    @classmethod
    def from_json(cls, data: dict) -> Cell:
        """Inverse of :meth:`to_json`."""
        return cls(
            reading=PaperReading.from_json(data["reading"]),
            scores=Scores.from_json(data["scores"]),
            epochs=tuple(int(e) for e in data["training"]["epochs"]),
            converged=tuple(bool(c) for c in data["training"]["converged"]),
            train_seconds=float(data["seconds"]["train"]),
            test_seconds=float(data["seconds"]["test"]),
            intervals={k: Interval.from_json(v) for k, v in data.get("intervals", {}).items()},
        )


@dataclass(frozen=True)
class SweepResult:
    """All cells of a sweep, in grid order, with the settings they were run with."""

    settings: SweepSettings
    cells: tuple[Cell, ...]
    wall_seconds: float = 0.0
    workers: str = ""
    meta: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        """The ``sweep.json`` document: ``{"cells": [...], "settings": ..., "choice": ...}``."""
        return {
            "settings": asdict(self.settings),
            "camera": dict(WHOLE_VIEW_EYE),
            "cells": [c.to_json() for c in self.cells],
            "choice": choose_default(self.cells),
            "wall_seconds": round(self.wall_seconds, 1),
            "workers": self.workers,
        }


# --------------------------------------------------------------------------- the rule
#: The tie of the rule (docs/sweep.md, "The rule with intervals"): two cells whose distance
#: intervals overlap are tied. (The first rule's fixed 0.02 was smaller than one standard deviation.)
TIE = "overlapping 95 % intervals of the distance"
#: Order of closeness to the paper's text, used to break ties: the word input of no-word runs
#: first ("set to zero during the whole duration of the trial"), then the fixation ("the position
#: of the object in the visual field": where it stands; then "fixate the object": its centre).
TEXT_ORDER = {"noling_word": ("zero", "feedback"), "fixation": ("desk", "centroid", "base")}


def _text_rank(reading: PaperReading) -> tuple[int, int]:
    return (
        TEXT_ORDER["noling_word"].index(reading.noling_word),
        TEXT_ORDER["fixation"].index(reading.fixation),
    )


def rank(cells: Iterable[Cell]) -> list[Cell]:
    """Cells ordered by the rule of docs/sweep.md: overall distance; the best remaining cell and every
    cell whose distance interval overlaps its interval are tied (:data:`TIE`), and the text decides."""
    cells = sorted(cells, key=lambda c: overall_distance(c.scores))
    out: list[Cell] = []
    while cells:
        best = cells[0].distance
        tied = [c for c in cells if c.distance.overlaps(best)]
        winner = min(tied, key=lambda c: (_text_rank(c.reading), overall_distance(c.scores)))
        out.append(winner)
        cells.remove(winner)
    return out


def choose_default(cells: Sequence[Cell]) -> dict:
    """Apply the rule: the closest text-supported reading is the default; also name the runner-up
    and the closest reading overall (which may go past the paper)."""
    supported = rank([c for c in cells if not c.reading.beyond_paper])
    everything = rank(cells)
    out: dict = {"rule": "docs/sweep.md", "tie": TIE}
    if supported:
        out["default"] = supported[0].reading.cell_id
        out["default_distance"] = overall_distance(supported[0].scores)
        closest = min(supported, key=lambda c: overall_distance(c.scores))
        out["tied"] = [c.reading.cell_id for c in supported if c.distance.overlaps(closest.distance)]
    if len(supported) > 1:
        out["runner_up"] = supported[1].reading.cell_id
        out["runner_up_distance"] = overall_distance(supported[1].scores)
    if everything:
        out["closest_overall"] = everything[0].reading.cell_id
        out["closest_overall_distance"] = overall_distance(everything[0].scores)
    return out


def load_sweep(path: str | Path) -> dict:
    """Read ``sweep.json`` (InputError, one line, when it is missing or not a sweep)."""
    path = Path(path)
    data = read_json(path, "sweep")
    if not isinstance(data, dict) or not isinstance(data.get("cells"), list):
        raise InputError(f"sweep file {str(path)!r} has no list of cells")
    return data


def read_sweep_cells(path: str | Path) -> tuple[list[Cell], dict]:
    """The cells of a ``sweep.json`` (typed) and its ``choice``; InputError naming the file and the
    missing or wrong part when it is not what ``sweep`` writes."""
    doc = load_sweep(path)
    try:
        cells = [Cell.from_json(c) for c in doc["cells"]]
        choice = doc.get("choice", {})
        if not isinstance(choice, dict):
            raise TypeError("its choice is not an object")
    except KeyError as exc:
        raise InputError(f"sweep file {str(path)!r} lacks {exc}; is it written by 'sweep'?") from None
    except (TypeError, ValueError, AttributeError) as exc:
        raise InputError(f"sweep file {str(path)!r} is not what 'sweep' writes ({exc})") from None
    return cells, choice


# --------------------------------------------------------------------------- report


def _with_interval(cell: Cell, name: str, value: float | None) -> str:
    """The value with its interval; "-" for a finding the stored sweep was scored without."""
    if value is None:
        return "-"
    iv = cell.intervals.get(name)
    return f"{value:.2f}" if iv is None else iv.text(2)


def _table_head(columns: list[str]) -> list[str]:
    """The two header lines of a Markdown table with these columns."""
    return ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]


def sweep_table(result: SweepResult) -> str:
    """``sweep.md``: the readings closest first, each score with its 95 % interval over controllers;
    the probes with and without roundness; the choice by the rule."""
    choice = choose_default(result.cells)
    ordered = sorted(result.cells, key=lambda c: overall_distance(c.scores))
    marks = {choice.get("default"): " **(default)**", choice.get("runner_up"): " (runner-up)"}
    probe_head = [f"{p} label {PAPER_PROBE_LABELS[p]}" for p in PAPER_PROBE_LABELS]
    head = [
        "reading",
        "beyond paper",
        "fit",
        "distance",
        *probe_head,
        *(f"{h}, no roundness" for h in probe_head),
    ]
    lines = [
        "# The sweep of readings",
        "",
        f"{len(result.cells)} readings, {result.settings.replications} controllers each, "
        f"{result.settings.trials} runs per condition per controller and {result.settings.probe_trials} per "
        f"probe; wall time {result.wall_seconds / 60:.1f} min on {result.workers}. Scores are fractions of "
        f"runs (see `icubwords_lib/findings/judge.py`). Distance: the mean over the {len(FINDINGS)} "
        f"findings of "
        "the distance from the paper's value (0 = as in the paper; rule in `docs/sweep.md`). **Every value "
        "carries its 95 % interval over the controllers** in brackets (a percentile bootstrap that resamples "
        "controllers with all their runs, `icubwords_lib/base/intervals.py`): two values whose intervals "
        "overlap are not different.",
        "",
        "## Distance and the probes (Figure 8), with and without roundness in the input",
        "",
        "Probe columns: the share of the probe's runs (no word) that end with the paper's label.",
        "",
        *_table_head(head),
    ]
    for c in ordered:
        row = [
            f"`{c.reading.cell_id}`{marks.get(c.reading.cell_id, '')}",
            "yes" if c.reading.beyond_paper else "no",
            f"{sum(c.converged)}/{len(c.converged)}",
            c.distance.text(3),
            *(
                _with_interval(c, f"probe.{p}", paper_label_share(c.scores.probes, p))
                for p in PAPER_PROBE_LABELS
            ),
            *(
                _with_interval(
                    c, f"probe_no_roundness.{p}", paper_label_share(c.scores.probes_no_roundness, p)
                )
                for p in PAPER_PROBE_LABELS
            ),
        ]
        lines.append("| " + " | ".join(row) + " |")
    head2 = ["reading", *(f.title for f in FINDINGS)]
    lines += [
        "",
        f"## The {len(FINDINGS)} scored findings",
        "",
        "What each column counts, and the paper's value: "
        + "; ".join(f"*{f.title}*: {f.counted} (paper {f.paper:.2f})" for f in FINDINGS)
        + ".",
        "",
        *_table_head(head2),
    ]
    for c in ordered:
        v = c.scores.values()
        cells = [_with_interval(c, f.name, v[f.name]) for f in FINDINGS]
        lines.append("| " + " | ".join([f"`{c.reading.cell_id}`", *cells]) + " |")
    tied = ", ".join(f"`{t}`" for t in choice.get("tied", []))
    lines += [
        "",
        f"Default by the rule (closest among the readings the paper's text supports, ties = overlapping "
        f"distance intervals broken by the text): `{choice.get('default')}`; tied among the text-supported "
        f"readings: {tied or 'none'}; runner-up `{choice.get('runner_up')}`; closest overall "
        f"`{choice.get('closest_overall')}`.",
        "",
    ]
    return "\n".join(lines)


def cell_cost(result: SweepResult) -> dict[str, float]:
    """Worker seconds (wall time of the tasks in the workers) per training and per cell's open-loop runs."""
    train = {c.reading.training_id: c.train_seconds for c in result.cells}
    test = [c.test_seconds for c in result.cells]
    return {
        "train_seconds_per_training": float(np.mean(list(train.values()))) if train else math.nan,
        "test_seconds_per_cell": float(np.mean(test)) if test else math.nan,
    }
