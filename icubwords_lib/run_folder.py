"""A run folder: its stage markers, whether it holds a run, and the guards against replacing one.

Every stage of :mod:`icubwords_lib.pipeline` writes its outputs into the run folder and then a
marker ``.stage-NAME.json`` holding the key of its settings and inputs (:class:`Stages`). A stage
is reused when its marker holds the same key and its outputs pass their loaders (:func:`damage`);
a damaged or missing one is redone; one made with another key (other settings, or another version
of the code) is refused without ``force``, so a committed run is never recomputed over by accident.
:func:`guard_run_files` keeps the single-stage commands from mixing their files into a run folder.
"""

from __future__ import annotations

import hashlib
import json
import time
from collections.abc import Callable
from pathlib import Path

from . import experiments
from .errors import InputError
from .fileio import read_json, save_json
from .results import Meaning, read_results_file
from .training_files import load_controller_list, load_training_set


def _key(obj: object) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True, default=str).encode()).hexdigest()[:16]


def _file_digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()[:16]


#: The first bytes of every PNG file, and the last: a picture cut short lacks its IEND chunk.
PNG_START, PNG_END = b"\x89PNG\r\n\x1a\n", b"IEND\xaeB`\x82"


def _output_checks() -> dict[str, Callable[[Path], object]]:
    """Each data file a stage writes, and the loader that must accept it before it is reused."""
    return {
        "training_set.npz": load_training_set,
        "controllers.npz": load_controller_list,
        "battery.json": experiments.load_battery_summary,
        "probes.json": lambda path: read_results_file(Meaning, path, "probes"),
    }


def damage(path: Path) -> str | None:
    """Why the stage output ``path`` cannot be trusted (missing, unreadable, cut short), or None."""
    if not path.is_file():
        return f"{path.name} is missing"
    check = _output_checks().get(path.name)
    if check is not None:
        try:
            check(path)
        except InputError as exc:
            return str(exc)
        return None
    if path.suffix == ".png":
        data = path.read_bytes()
        if not (data.startswith(PNG_START) and data.endswith(PNG_END)):
            return f"{path.name} is not a whole PNG picture"
    return None


#: Longest a stage may have taken by its marker: 10,000,000 s (16 weeks); the full run's slowest
#: stage takes minutes. A marker beyond that (``1e308``) is damaged, not a time to add up.
MAX_STAGE_SECONDS = 1e7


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


def _read_marker(marker: Path) -> dict | None:
    """A stage marker's content, or None if it is missing or damaged, its fields of the wrong type
    included (:func:`marker_problem`): then the stage is redone."""
    try:
        stored = read_json(marker, "stage marker")
    except InputError:
        return None
    return stored if marker_problem(stored) is None else None


class Stages:
    """Run-or-reuse bookkeeping for the stages in one output folder.

    A stage is reused only if its marker holds the same key and every output passes
    :func:`damage`; otherwise it is run again. Markers record whether the run is quick.
    """

    def __init__(self, out: Path, force: bool, log: Callable[[str], None], quick: bool = False):
        self.out = out
        self.force = force
        self.log = log
        self.quick = quick
        self.timings: dict[str, float] = {}

    def run(self, name: str, key: object, outputs: list[str], fn: Callable[[], None]) -> bool:
        """Run ``fn`` unless stage ``name`` is complete with the same key; return True if it ran."""
        marker = self.out / f".stage-{name}.json"
        k = _key(key)
        stored = None if self.force else _read_marker(marker)
        if stored is not None and stored.get("key") != k:
            raise InputError(
                f"stage {name!r} of {str(self.out)!r} was made with other settings, or by another version "
                "of the code (its key differs); recomputing it would replace the folder's files: give "
                "--force to recompute, or --out another folder"
            )
        if stored is not None:
            problems = [d for d in (damage(self.out / o) for o in outputs) if d]
            if not problems:
                self.log(f"[{name}] up to date, reused")
                self.timings[name] = float(stored["seconds"])  # checked by _read_marker
                return False
            self.log(f"[{name}] {problems[0]}; redoing the stage")
        marker.unlink(missing_ok=True)
        self.log(f"[{name}] running ...")
        t0 = time.perf_counter()
        fn()
        seconds = time.perf_counter() - t0
        self.timings[name] = round(seconds, 2)
        save_json(marker, {"key": k, "seconds": round(seconds, 2), "quick": self.quick})
        self.log(f"[{name}] done in {seconds:.1f} s")
        return True


def holds_run(folder: str | Path) -> bool:
    """True if ``folder`` holds a reproduction run, finished or not (a ``results.json`` or a stage marker)."""
    folder = Path(folder)
    return folder.is_dir() and ((folder / "results.json").is_file() or any(folder.glob(".stage-*.json")))


def guard_run_files(folder: str | Path, files: list[str], command: str, force: bool) -> None:
    """Refuse (InputError, one line) to let ``command`` replace ``files`` of a folder holding a run.

    A folder made by ``reproduce`` (the committed ``figures/`` and every run folder) keeps its
    files as one run; a single-stage command writing into it would mix runs. With ``force`` the
    files are replaced.
    """
    if force or not holds_run(folder):
        return
    present = [f for f in files if (Path(folder) / f).exists()]
    if present:
        raise InputError(
            f"{str(folder)!r} holds a reproduction run; '{command}' would replace its {', '.join(present)}: "
            "give --force to replace them, or --out another folder"
        )


def holds_full_run(folder: Path) -> bool:
    """True if ``folder`` holds a full (not quick) run, finished or not, that a quick run would replace."""
    results = Path(folder) / "results.json"
    markers = sorted(Path(folder).glob(".stage-*.json")) if Path(folder).is_dir() else []
    for path in (results, *markers):
        try:
            data = read_json(path, "results")
        except InputError:
            continue
        if isinstance(data, dict) and data.get("quick") is False:
            return True
    return False
