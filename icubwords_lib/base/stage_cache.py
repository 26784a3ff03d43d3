"""The stage cache of ``reproduce`` and of the sweep: the key of a stage's inputs and its marker.

A stage (one of :data:`icubwords_lib.runs.stages.STAGES`, or one stored file of the sweep,
:mod:`icubwords_lib.runs.sweep_runner`) writes its outputs into a folder and then its marker
``.stage-NAME.json`` beside them (:func:`write_marker`): a :class:`Marker`, the key of the
stage's settings and inputs (:func:`stage_key`), the seconds it took and, for ``reproduce``,
whether the run was quick. An interrupted stage leaves no marker, so it is redone; a marker with
the same key means the stage is finished (:func:`finished`); one with another key (other settings,
or another version of the code) is refused without ``force``, so a finished run is never
recomputed over by accident.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from icubwords_lib.base.errors import InputError
from icubwords_lib.base.fileio import read_json, read_npz, save_json

#: Hex digits of a stage key and of a file digest (64 bits: no two settings of a project collide).
KEY_DIGITS = 16
#: Longest a stage may have taken by its marker: 10,000,000 s (16 weeks); the full run's slowest
#: stage takes minutes. A marker beyond that (``1e308``) is damaged, not a time to add up.
MAX_STAGE_SECONDS = 1e7


def canonical_json(obj: object) -> str:
    """``obj`` as JSON text with sorted keys (a value JSON cannot hold written as its ``str``)."""
    return json.dumps(obj, sort_keys=True, default=str)


def text_key(text: str) -> str:
    """The key of a canonical JSON text: its sha256, :data:`KEY_DIGITS` hex digits."""
    return hashlib.sha256(text.encode()).hexdigest()[:KEY_DIGITS]


def stage_key(obj: object) -> str:
    """The key of a stage's settings and inputs ``obj`` (plain JSON values): equal objects, equal keys."""
    return text_key(canonical_json(obj))


def arrays_digest(path: Path) -> str:
    """The sha256 of the arrays an ``.npz`` file holds (each one's name, dtype, shape and values, in
    name order), :data:`KEY_DIGITS` hex digits: an input of a later stage's key. It depends on what
    the file holds, not on how it is stored (compressed or not, the order of its members)."""
    arrays = read_npz(Path(path), "stage input")
    h = hashlib.sha256()
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(canonical_json([name, a.dtype.str, list(a.shape)]).encode())
        h.update(a.tobytes())
    return h.hexdigest()[:KEY_DIGITS]


@dataclass(frozen=True)
class Marker:
    """What a finished stage left: the key of its inputs, its seconds, and (``reproduce``) quick."""

    key: str
    seconds: float
    #: True for a quick run of ``reproduce``, False for a full one, None where there is no such kind
    quick: bool | None = None

    def to_json(self) -> dict:
        """Plain JSON: ``key``, ``seconds`` and, unless None, ``quick``."""
        data: dict = {"key": self.key, "seconds": self.seconds}
        if self.quick is not None:
            data["quick"] = self.quick
        return data


def marker_problem(stored: object) -> str | None:
    """What is wrong with a stage marker's content, or None: an object with ``key`` a text,
    ``seconds`` a number in [0, :data:`MAX_STAGE_SECONDS`] and ``quick`` (if there) true or false."""
    if not isinstance(stored, dict):
        return "it is not an object"
    if not isinstance(stored.get("key"), str):
        return "its key is not a text"
    seconds = stored.get("seconds")
    if isinstance(seconds, bool) or not isinstance(seconds, (int, float)):
        return f"its seconds {seconds!r} is not a number"
    if not 0 <= seconds <= MAX_STAGE_SECONDS:
        return f"its seconds {seconds!r} is not in [0, {MAX_STAGE_SECONDS:g}]"
    if "quick" in stored and not isinstance(stored["quick"], bool):
        return f"its quick {stored['quick']!r} is not true or false"
    return None


#: The file name of a stage's marker, ``{}`` its stage's name (:func:`marker_path`).
MARKER_NAME = ".stage-{}.json"
#: The glob pattern of every stage marker in a folder.
MARKER_GLOB = MARKER_NAME.format("*")


def marker_path(folder: Path, name: str) -> Path:
    """Where the marker of stage ``name`` lives: ``folder/.stage-NAME.json`` (:data:`MARKER_NAME`)."""
    return Path(folder) / MARKER_NAME.format(name)


def read_marker(folder: Path, name: str) -> Marker | None:
    """The marker of stage ``name`` in ``folder``, or None if it is missing or damaged, its fields of
    the wrong type included (:func:`marker_problem`): then the stage is redone."""
    try:
        stored = read_json(marker_path(folder, name), "stage marker")
    except InputError:
        return None
    if marker_problem(stored) is not None:
        return None
    return Marker(stored["key"], float(stored["seconds"]), stored.get("quick"))


def write_marker(folder: Path, name: str, marker: Marker) -> None:
    """Write the marker of stage ``name`` (atomically), once its outputs are written."""
    save_json(marker_path(folder, name), marker.to_json())


def same_key(stored: Marker | None, key: str, what: str) -> Marker | None:
    """``stored`` when it was made with ``key`` (None stays None: the stage runs).

    A marker with another key raises :class:`InputError` (one line naming ``what``, e.g.
    ``stage 'train' of 'figures'``): running the stage would replace outputs made otherwise.
    """
    if stored is not None and stored.key != key:
        raise InputError(
            f"{what} was made with other settings, or by another version of the code (its key differs); "
            "recomputing it would replace its files: give --force to recompute, or --out another folder"
        )
    return stored


def finished(folder: Path, name: str, key: str, force: bool, what: str) -> Marker | None:
    """The marker of stage ``name`` in ``folder`` when it was made with ``key``; None when there is
    none to trust (missing, damaged, or ``force``: the stage runs); InputError for another key
    (:func:`same_key`)."""
    return same_key(None if force else read_marker(folder, name), key, what)
