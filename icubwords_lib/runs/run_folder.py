"""A run folder: its stage markers, whether it holds a run, and the guards against replacing one.

Every stage of :mod:`icubwords_lib.runs.pipeline` writes its outputs into the run folder and then its
marker (:mod:`icubwords_lib.base.stage_cache`; :class:`Stages`). A stage is reused when its marker
holds the same key and its outputs pass their loaders (:func:`damage`); a damaged or missing one
is redone; one made with another key (other settings, or another version of the code) is refused
without ``force``, so a committed run is never recomputed over by accident.
:func:`guard_run_files` keeps the single-stage commands from mixing their files into a run folder.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

from icubwords_lib.base.errors import InputError
from icubwords_lib.base.fileio import read_json
from icubwords_lib.base.stage_cache import MARKER_GLOB, Marker, finished, marker_path, stage_key, write_marker
from icubwords_lib.experiments import battery
from icubwords_lib.experiments.results import Meaning, read_results_file
from icubwords_lib.learning.files import load_controller_list, load_training_set

#: The first bytes of every PNG file, and the last: a picture cut short lacks its IEND chunk.
PNG_START, PNG_END = b"\x89PNG\r\n\x1a\n", b"IEND\xaeB`\x82"


def _output_checks() -> dict[str, Callable[[Path], object]]:
    """Each data file a stage writes, and the loader that must accept it before it is reused."""
    return {
        "training_set.npz": load_training_set,
        "controllers.npz": load_controller_list,
        "battery.json": battery.load_battery_summary,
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
        k = stage_key(key)
        stored = finished(self.out, name, k, self.force, f"stage {name!r} of {str(self.out)!r}")
        if stored is not None:
            problems = [d for d in (damage(self.out / o) for o in outputs) if d]
            if not problems:
                self.log(f"[{name}] up to date, reused")
                self.timings[name] = stored.seconds
                return False
            self.log(f"[{name}] {problems[0]}; redoing the stage")
        marker_path(self.out, name).unlink(missing_ok=True)
        self.log(f"[{name}] running ...")
        t0 = time.perf_counter()
        fn()
        seconds = time.perf_counter() - t0
        self.timings[name] = round(seconds, 2)
        write_marker(self.out, name, Marker(k, round(seconds, 2), self.quick))
        self.log(f"[{name}] done in {seconds:.1f} s")
        return True


def holds_run(folder: str | Path) -> bool:
    """True if ``folder`` holds a reproduction run, finished or not (a ``results.json`` or a stage marker)."""
    folder = Path(folder)
    return folder.is_dir() and ((folder / "results.json").is_file() or any(folder.glob(MARKER_GLOB)))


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
    markers = sorted(Path(folder).glob(MARKER_GLOB)) if Path(folder).is_dir() else []
    for path in (results, *markers):
        try:
            data = read_json(path, "results")
        except InputError:
            continue
        if isinstance(data, dict) and data.get("quick") is False:
            return True
    return False
