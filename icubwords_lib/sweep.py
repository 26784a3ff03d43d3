"""The sweep of readings: every open point of the protocol as a named setting, run the same way.

The readings are :class:`~icubwords_lib.readings.PaperReading` objects (:mod:`icubwords_lib.readings`
lists the four settings and ``docs/sweep.md`` quotes the sentence each one reads); this module
holds the sweep's settings, its cells and their scores, the rule that picks the default, and
the report; :mod:`icubwords_lib.sweep_run` runs it.

Every cell uses the same eye camera, :data:`icubwords_lib.world.WHOLE_VIEW_EYE`, which
keeps every object and probe whole in the image. A sweep has three stages, each
restartable on its own (a finished file is reused when it was made with the same
settings, and redone when it is damaged or was made otherwise):

1. ``record/<fixation>.npz``: the scripted reach for each fixation (the training set);
2. ``train/<training id>.npz``: ten controllers per (fixation, word-less training,
   noise); cells that differ only in the test protocol share them;
3. ``cells/<cell id>.npz``: the open-loop runs of one cell (:class:`~icubwords_lib.scores.RunRecord`
   fields as arrays), and its scores (:mod:`icubwords_lib.scores`).

The runs of one cell, per controller, with ``trials`` = n: n Ling runs, n NoLing runs,
n runs without word and roundness at the NoLing positions, and n // 3 runs of each probe
with and without roundness (trial i of the training-object runs uses object i mod 3, as
in the battery; positions jittered by 5 mm from seeded generators, as in the battery and
the probes). Tasks run on local worker processes, or on a Dask cluster given its
scheduler's address; every task builds its own pybullet client from explicit seeds, so
results are identical whichever runs them.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from .checks import MAX_CYCLES, MAX_EPOCHS, MIN_CYCLES, check_int, check_replications, check_seed
from .errors import InputError
from .objects import PROBE_OBJECTS
from .readings import PaperReading
from .recording import N_CYCLES
from .scores import Scores, distances, overall_distance
from .world import SENSOR_NAMES, WHOLE_VIEW_EYE

#: Format version of the cell files.
CELL_FORMAT = 1
ROUNDNESS = SENSOR_NAMES.index("roundness")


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

    def __post_init__(self) -> None:
        check_int(self.trials, "trials", 3, MAX_TRIALS, "one run of each object at least; 10 x the default")
        check_replications(self.replications)
        check_seed(self.seed)
        if self.max_epochs is not None:
            check_int(self.max_epochs, "max_epochs", 1, MAX_EPOCHS)
        check_int(self.cycles, "cycles", MIN_CYCLES, MAX_CYCLES)

    @property
    def probe_trials(self) -> int:
        """Runs of each probe per controller and roundness condition: as many as of each training object."""
        return max(1, self.trials // 3)


@dataclass(frozen=True)
class Cell:
    """One reading's result: its scores, its controllers' training, and what it cost."""

    reading: PaperReading
    scores: Scores
    epochs: tuple[int, ...]
    converged: tuple[bool, ...]
    train_seconds: float
    test_seconds: float

    def to_json(self) -> dict:
        """Plain JSON: ``reading``, ``scores`` (with ``distance``), ``training`` and ``seconds``."""
        return {
            "id": self.reading.cell_id,
            "reading": self.reading.to_json(),
            "beyond_paper": self.reading.beyond_paper,
            "scores": self.scores.to_json(),
            "distances": distances(self.scores),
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
#: Readings whose overall distances differ by less than this are a tie (docs/sweep.md).
TIE = 0.02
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
    """Cells ordered by the rule of docs/sweep.md: overall distance, ties (< :data:`TIE`) by the text."""
    cells = sorted(cells, key=lambda c: overall_distance(c.scores))
    out: list[Cell] = []
    while cells:
        best = overall_distance(cells[0].scores)
        tied = [c for c in cells if overall_distance(c.scores) - best < TIE]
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
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError(f"sweep file {str(path)!r} does not exist") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(f"sweep file {str(path)!r} is not readable JSON ({type(exc).__name__})") from None
    if not isinstance(data, dict) or not isinstance(data.get("cells"), list):
        raise InputError(f"sweep file {str(path)!r} has no list of cells")
    return data


# --------------------------------------------------------------------------- report
FINDING_TITLES: dict[str, str] = {
    "ling": "Ling",
    "noling": "NoLing",
    "ling_noling_difference": "|Ling-NoLing|",
    "touch_noling": "touch",
    "named_before_contact": "named before contact",
    "switch_after_contact": "switch after contact",
    "probes": "probes as paper",
    "roundness_dip": "roundness dip",
}


def sweep_table(result: SweepResult) -> str:
    """The markdown table of ``sweep.md``: one row per reading, the scores, the distance, the choice."""
    choice = choose_default(result.cells)
    head = [
        "reading",
        "beyond paper",
        "fit",
        *FINDING_TITLES.values(),
        "rolling cyl. (1/2/3)",
        "sliding cyl.",
        "fixed box",
        "distance",
    ]
    lines = [
        "# The sweep of readings",
        "",
        f"{len(result.cells)} readings, {result.settings.replications} controllers each, "
        f"{result.settings.trials} runs per condition per controller and {result.settings.probe_trials} per "
        f"probe; wall time {result.wall_seconds / 60:.1f} min on {result.workers}. Scores are fractions of "
        "runs (see `icubwords_lib/scores.py`); probe columns are label counts over all controllers, with "
        "roundness in the input. Distance: the mean over the eight findings of the distance from the "
        "paper's value (0 = as in the paper; rule in `docs/sweep.md`).",
        "",
        "| " + " | ".join(head) + " |",
        "|" + "---|" * len(head),
    ]
    for c in sorted(result.cells, key=lambda c: overall_distance(c.scores)):
        v = c.scores.values()
        mark = {
            choice.get("default"): " **(default)**",
            choice.get("runner_up"): " (runner-up)",
        }.get(c.reading.cell_id, "")
        row = [
            f"`{c.reading.cell_id}`{mark}",
            "yes" if c.reading.beyond_paper else "no",
            f"{sum(c.converged)}/{len(c.converged)}",
            *(f"{v[k]:.2f}" for k in FINDING_TITLES),
            *("/".join(str(n) for n in c.scores.probes[p]) for p in PROBE_OBJECTS),
            f"{overall_distance(c.scores):.3f}",
        ]
        lines.append("| " + " | ".join(row) + " |")
    lines += [
        "",
        f"Default by the rule (closest among the readings the paper's text supports): "
        f"`{choice.get('default')}`; runner-up `{choice.get('runner_up')}`; closest overall "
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
