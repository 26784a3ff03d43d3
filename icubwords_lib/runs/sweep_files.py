"""The stored files of the sweep (``record/``, ``train/``, ``cells/``;
:mod:`icubwords_lib.runs.sweep_runner`).

Each file is one stage of the sweep's cache: written atomically, then its marker beside it
(:mod:`icubwords_lib.base.stage_cache`: the key of its settings, the seconds it took), and reused when
the marker holds the key of the settings asked for.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from icubwords_lib.base.errors import InputError
from icubwords_lib.base.fileio import read_npz, save_npz
from icubwords_lib.base.stage_cache import Marker, marker_path, read_marker, same_key, text_key, write_marker
from icubwords_lib.experiments.open_loop import RunRecord
from icubwords_lib.findings.sweep import CELL_FORMAT


def stored_marker(path: Path) -> Marker | None:
    """The stage marker of the stored file ``path`` (``.stage-NAME.json`` beside it,
    :mod:`icubwords_lib.base.stage_cache`), or None.

    The files of a sweep written before the sweep wrote markers (the committed ``figures/sweep``
    and ``figures/eyes_open``) hold their key's canonical JSON text as ``sweep_key``, and the
    seconds as ``train_seconds`` or ``seconds`` (a training set: not measured, NaN): read as the
    marker they stand for.
    """
    marker = read_marker(path.parent, path.stem)
    if marker is not None or not path.is_file():
        return marker
    try:
        data = read_npz(path, "sweep")
    except InputError:
        return None
    if "sweep_key" not in data:
        return None
    seconds = data.get("train_seconds", data.get("seconds"))
    return Marker(text_key(str(data["sweep_key"])), math.nan if seconds is None else float(seconds))


def load_matching(path: Path, key: str, force: bool = False) -> tuple[dict[str, np.ndarray], float] | None:
    """The arrays of ``path`` and the seconds its marker records, if it exists, is readable and was
    made with ``key``; else None (the file is made again).

    A file made with another key (other settings or another version of the code) is not replaced
    without ``force``: InputError, one line. A damaged file is redone.
    """
    if not path.is_file():
        return None
    marker = same_key(None if force else stored_marker(path), key, repr(str(path)))
    if marker is None:
        return None
    try:
        return read_npz(path, "sweep"), marker.seconds
    except InputError:
        return None


def save_marked(path: Path, key: str, seconds: float, write: Callable[[Path], None]) -> None:
    """Write a stored file with ``write(path)`` (atomically), then its marker: ``key`` and the
    ``seconds`` the file took to make. The old marker goes first: a file being replaced is not
    trusted until its new marker is written."""
    marker_path(path.parent, path.stem).unlink(missing_ok=True)
    write(path)
    write_marker(path.parent, path.stem, Marker(key, seconds))


def save_cell_runs(path: Path, key: str, runs: Sequence[RunRecord], seconds: float) -> None:
    """Write a cell's runs (arrays, no pickles) atomically, then its marker."""
    t = len(runs[0].labels)
    arrays = dict(
        format_version=np.array(CELL_FORMAT),
        kind=np.array([r.kind for r in runs]),
        controller=np.array([r.controller for r in runs], dtype=np.int64),
        index=np.array([r.index for r in runs], dtype=np.int64),
        object_name=np.array([r.object_name for r in runs]),
        word=np.array([-1 if r.word is None else r.word for r in runs], dtype=np.int64),
        labels=np.array([r.labels for r in runs], dtype=np.int8).reshape(len(runs), t),
        first_contact=np.array([-1 if r.first_contact is None else r.first_contact for r in runs]),
        success=np.array([r.success for r in runs], dtype=bool),
        roundness_prediction=np.array([r.roundness_prediction for r in runs], dtype=np.float64),
    )
    save_marked(path, key, seconds, lambda p: save_npz(p, **arrays))


def load_cell_runs(data: dict[str, np.ndarray]) -> list[RunRecord]:
    """The runs stored by :func:`save_cell_runs` (their CPU seconds are in the marker)."""
    return [
        RunRecord(
            kind=str(data["kind"][j]),
            controller=int(data["controller"][j]),
            index=int(data["index"][j]),
            object_name=str(data["object_name"][j]),
            word=None if data["word"][j] < 0 else int(data["word"][j]),
            labels=tuple(int(v) for v in data["labels"][j]),
            first_contact=None if data["first_contact"][j] < 0 else int(data["first_contact"][j]),
            success=bool(data["success"][j]),
            roundness_prediction=tuple(float(v) for v in data["roundness_prediction"][j]),
        )
        for j in range(len(data["kind"]))
    ]
