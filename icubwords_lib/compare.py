"""Does a new run match the committed one? Bit-identical controllers and identical numbers.

The committed ``figures/`` folder is the reference run (``figures/base-fixation/`` for the
world with base fixation). :func:`compare_runs` compares a run folder with a reference
folder: the controllers' weights bit for bit (``controllers.npz``) and every number of
``results.json`` except the stage times (``timings``), and says which differ.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import InputError
from .fileio import read_json

#: The folder of this project (the parent of the package).
PROJECT = Path(__file__).resolve().parents[1]
#: The committed reference run for each fixation mode of the world.
REFERENCE_RUNS: dict[str, Path] = {
    "centroid": PROJECT / "figures",
    "base": PROJECT / "figures" / "base-fixation",
}
#: Keys of results.json that are not results (they differ between identical runs).
NOT_COMPARED = ("timings",)
#: At most this many differing numbers are listed, those under these keys first.
MAX_LISTED = 8
FIRST_LISTED = ("settings", "generalization", "training", "probe_statistics", "probes", "analysis_controller")


@dataclass(frozen=True)
class Comparison:
    """The outcome of :func:`compare_runs`: ``differences`` holds one text per differing value."""

    run: Path
    reference: Path
    identical_controllers: bool
    differences: tuple[str, ...]

    @property
    def matches(self) -> bool:
        """True for bit-identical controllers and identical results."""
        return self.identical_controllers and not self.differences

    def text(self) -> str:
        """One line (when it matches) or a few, naming what differs."""
        if self.matches:
            return (
                f"{self.run} matches the committed run in {self.reference}: bit-identical controllers "
                "and identical results (rates, epochs, labels)"
            )
        lines = [f"{self.run} differs from the committed run in {self.reference}:"]
        if not self.identical_controllers:
            lines.append("  controllers: the weights are not bit-identical")
        lines += [f"  {d}" for d in self.differences[:MAX_LISTED]]
        if len(self.differences) > MAX_LISTED:
            lines.append(f"  ... and {len(self.differences) - MAX_LISTED} more")
        return "\n".join(lines)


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
    from .training_files import load_controllers  # noqa: PLC0415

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
    differences = json_differences(ours, ref)
    rank = {key: i for i, key in enumerate(FIRST_LISTED)}
    differences.sort(key=lambda d: rank.get(d.split(".")[0].split("[")[0].split(":")[0], len(rank)))
    return Comparison(run, reference, identical, tuple(differences))
