"""Does a new run agree with the committed one? First within the expected variation, then bit for bit.

The committed ``figures/`` folder is the reference run (``figures/base-fixation/`` for the
world with base fixation). :func:`compare_runs` compares a run folder with a reference
folder in two ways, and says the first one first:

1. **Agreement within the expected variation**: every score of the run
   (:meth:`~icubwords_lib.experiments.results.Results.intervals`: success rates, touch, fits, epochs,
   probe labels) against the same score of the reference, each with its 95 % interval over
   controllers. Two scores whose intervals overlap do not differ; the runs agree when every
   score does. A run on another CPU trains other controllers (the training is chaotic; a
   one-ulp change of the training set is enough) and should still agree.
2. **Bit-identity**: the controllers' weights bit for bit (``controllers.npz``) and every
   number of ``results.json`` except the stage times (``timings``) and the derived
   ``intervals``; which numbers differ. Expected only on the same kind of machine.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from icubwords_lib.base.checkout import FIGURES
from icubwords_lib.base.errors import InputError
from icubwords_lib.base.fileio import read_json
from icubwords_lib.base.intervals import Interval
from icubwords_lib.experiments.reproduce_settings import results_settings
from icubwords_lib.experiments.results import ReproduceSettings, Results, read_results_file

#: The committed reference runs: this folder and each of its sub-folders that holds a results.json.
REFERENCE_ROOT = FIGURES


def reference_runs() -> list[Path]:
    """Every committed run folder (``figures/`` and its sub-folders with a ``results.json``)."""
    if not REFERENCE_ROOT.is_dir():
        return []
    folders = [REFERENCE_ROOT, *sorted(p for p in REFERENCE_ROOT.iterdir() if p.is_dir())]
    return [f for f in folders if (f / "results.json").is_file()]


def run_settings(folder: Path) -> ReproduceSettings | None:
    """The settings (as a full run) a run folder was made with; None when its results.json is unreadable."""
    if not (Path(folder) / "results.json").is_file():
        return None
    try:
        return results_settings(Path(folder))
    except InputError:
        return None


def reference_for(settings: ReproduceSettings) -> Path | None:
    """The committed run made with the same world and protocol as ``settings`` (whatever its number of
    controllers and trials), or None."""
    wanted = settings.protocol()
    for folder in reference_runs():
        stored = run_settings(folder)
        if stored is not None and stored.protocol() == wanted:
            return folder
    return None


#: Keys of results.json that are not compared number by number: the stage times differ between
#: identical runs.
NOT_COMPARED = ("timings",)
#: Keys, at any depth, of numbers derived from the others (the intervals: compared score by score).
DERIVED = ("intervals", "paper_label_interval")


def without_derived(value: object) -> object:
    """A JSON value without the keys of :data:`DERIVED`, at any depth."""
    if isinstance(value, dict):
        return {k: without_derived(v) for k, v in value.items() if k not in DERIVED}
    if isinstance(value, list):
        return [without_derived(v) for v in value]
    return value


#: At most this many differing numbers are listed, those under these keys first.
MAX_LISTED = 8
FIRST_LISTED = ("settings", "generalization", "training", "probe_statistics", "probes", "analysis_controller")


@dataclass(frozen=True)
class ScoreAgreement:
    """One score of two runs, each with its 95 % interval over controllers."""

    name: str
    ours: Interval
    reference: Interval

    @property
    def agrees(self) -> bool:
        """True when the two intervals overlap: the scores do not differ."""
        return self.ours.overlaps(self.reference)

    def text(self) -> str:
        """E.g. ``noling: 0.96 [0.91, 0.99] here, 0.93 [0.84, 1.00] in the reference``."""
        digits = 0 if self.name == "epochs" else 3
        return f"{self.name}: {self.ours.text(digits)} here, {self.reference.text(digits)} in the reference"


@dataclass(frozen=True)
class Comparison:
    """The outcome of :func:`compare_runs`.

    ``scores``: every score both runs have, with both intervals; ``differences``: one text per
    number of ``results.json`` that is not identical.
    """

    run: Path
    reference: Path
    identical_controllers: bool
    differences: tuple[str, ...]
    scores: tuple[ScoreAgreement, ...] = ()

    @property
    def agrees(self) -> bool:
        """True when every score's interval overlaps the reference's: agreement within the variation."""
        return all(s.agrees for s in self.scores)

    @property
    def matches(self) -> bool:
        """True for bit-identical controllers and identical results."""
        return self.identical_controllers and not self.differences

    def text(self) -> str:
        """Agreement within the expected variation first (score by score), then bit-identity."""
        apart = [s for s in self.scores if not s.agrees]
        if self.agrees:
            lines = [
                f"{self.run} agrees with the committed run in {self.reference} within the expected "
                f"variation: the 95 % intervals over controllers of all {len(self.scores)} scores overlap"
            ]
        else:
            lines = [
                f"{self.run} differs from the committed run in {self.reference} in {len(apart)} of "
                f"{len(self.scores)} scores (95 % intervals over controllers that do not overlap):"
            ]
            lines += [f"  {s.text()}" for s in apart]
        if self.matches:
            lines.append(
                "  in detail: bit-identical controllers and identical numbers (rates, epochs, labels)"
            )
            return "\n".join(lines)
        controllers = "bit-identical" if self.identical_controllers else "not bit-identical"
        lines.append(
            f"  in detail: controllers {controllers}; {len(self.differences)} numbers of results.json differ "
            "(expected on another kind of CPU: the training is chaotic), first:"
        )
        lines += [f"    {d}" for d in self.differences[:MAX_LISTED]]
        if len(self.differences) > MAX_LISTED:
            lines.append(f"    ... and {len(self.differences) - MAX_LISTED} more")
        return "\n".join(lines)


def score_agreements(ours: Results, reference: Results) -> tuple[ScoreAgreement, ...]:
    """Every score the two runs both have, with both 95 % intervals (:meth:`Results.intervals`)."""
    a, b = ours.intervals(), reference.intervals()
    return tuple(ScoreAgreement(name, a[name], b[name]) for name in a if name in b)


def json_differences(ours: object, theirs: object, path: str = "") -> list[str]:
    """Every place where two JSON values differ, as ``"path: ours here, theirs there"``."""
    if isinstance(ours, dict) and isinstance(theirs, dict):
        out = []
        for key in sorted(set(ours) | set(theirs), key=str):
            where = f"{path}.{key}" if path else str(key)
            if key not in ours or key not in theirs:
                out.append(f"{where}: {'missing here' if key not in ours else 'missing in the reference'}")
            else:
                out += json_differences(ours[key], theirs[key], where)
        return out
    if isinstance(ours, list) and isinstance(theirs, list) and len(ours) == len(theirs):
        return [
            d
            for i, (a, b) in enumerate(zip(ours, theirs, strict=True))
            for d in json_differences(a, b, f"{path}[{i}]")
        ]
    same = ours == theirs or (
        isinstance(ours, float) and isinstance(theirs, float) and math.isnan(ours) and math.isnan(theirs)
    )
    return [] if same else [f"{path}: {ours!r} here, {theirs!r} in the reference"]


def _params(folder: Path) -> dict[str, np.ndarray]:
    from icubwords_lib.learning.files import load_controllers

    return load_controllers(folder / "controllers.npz").params


def compare_runs(run: str | Path, reference: str | Path) -> Comparison:
    """Compare the run in folder ``run`` with the one in ``reference`` (see the module docstring).

    Raises :class:`InputError` naming the file if either folder lacks a readable
    ``results.json`` or ``controllers.npz``.
    """
    run, reference = Path(run), Path(reference)
    mine, theirs = _params(run), _params(reference)
    identical = mine.keys() == theirs.keys() and all(
        mine[k].shape == theirs[k].shape and np.array_equal(mine[k], theirs[k]) for k in mine
    )
    ours = read_json(run / "results.json", "results")
    ref = read_json(reference / "results.json", "results")
    if not isinstance(ours, dict) or not isinstance(ref, dict):
        raise InputError(f"results.json in {run} or {reference} is not a JSON object")
    for key in NOT_COMPARED:
        ours.pop(key, None)
        ref.pop(key, None)
    differences = json_differences(without_derived(ours), without_derived(ref))
    rank = {key: i for i, key in enumerate(FIRST_LISTED)}
    differences.sort(key=lambda d: rank.get(d.split(".")[0].split("[")[0].split(":")[0], len(rank)))
    scores = score_agreements(
        read_results_file(Results, run / "results.json", "results"),
        read_results_file(Results, reference / "results.json", "results"),
    )
    return Comparison(run, reference, identical, tuple(differences), scores)
