"""The results folder the notebooks 02-05 read: reuse the reproduction, or run it only when asked.

:func:`load_results` never starts a long run unasked. A complete folder is read as it is (nothing
is written, so a read-only checkout works). An incomplete or out-of-date folder is refused with one
message (:class:`ResultsNotReady`) naming the folder, the stages to run, how long they take and the
command; ``load_results(run=True)`` runs them with progress bars.

The results folder is named in one place, ``$ICUBWORDS_RESULTS`` (default: the checkout's
``figures/``). Where the checkout cannot be written (a JupyterHub), set it to a folder you can
write: a new folder starts as a copy of the finished stages and stored runs of the committed
``figures/`` (:func:`seed_from_committed`), and only the stages missing there are ever run, there.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from IPython import display as ipython_display

from icubwords_lib.base.checkout import FIGURES
from icubwords_lib.base.errors import InputError
from icubwords_lib.base.stage_cache import marker_path
from icubwords_lib.experiments.reproduce_settings import ReproduceSettings, results_settings
from icubwords_lib.experiments.results import Results, read_results_file
from icubwords_lib.learning.files import load_controller_list, load_training_set
from icubwords_lib.learning.training import TrainingResult
from icubwords_lib.runs import pipeline, stages
from icubwords_lib.sim.world import WorldSettings

#: Environment variable naming the results folder (default: the repository's ``figures/``): the one
#: place that says where the course reads its results and, when asked to, writes missing stages.
RESULTS_ENV = "ICUBWORDS_RESULTS"


#: Environment variable that makes :func:`load_results` use the quick settings (development only).
QUICK_ENV = "ICUBWORDS_COURSE_QUICK"

#: How long each stage takes (s) when its folder has no record of it: the full run committed in
#: ``figures/`` (a 2-core machine running other jobs; README), and a quick run (measured here).
FULL_STAGE_SECONDS: dict[str, float] = {"record": 34, "train": 212, "test": 1213, "meaning": 205}
QUICK_STAGE_SECONDS: dict[str, float] = {"record": 3, "train": 2, "test": 17, "meaning": 9}


class ResultsNotReady(InputError):
    """:func:`load_results` would have to run stages and was not asked to (or cannot write there).

    The message says which folder, which stages, how long, and the command; a notebook shows only
    the message, not a traceback.
    """

    def _render_traceback_(self) -> list[str]:
        """What IPython shows for this exception: the message alone."""
        return [f"{type(self).__name__}: {self}"]


def committed_dir() -> Path:
    """The checkout's committed results, ``figures/`` beside the library."""
    return FIGURES


def results_dir() -> Path:
    """The results folder: ``$ICUBWORDS_RESULTS`` if set, else the repository's ``figures/``."""
    env = os.environ.get(RESULTS_ENV)
    if env:
        return Path(env).expanduser()

    return committed_dir()


def folder_writable(folder: Path) -> bool:
    """True when files can be made in ``folder`` (or, if it does not exist yet, in its nearest parent)."""
    path = Path(folder)
    while not path.exists() and path != path.parent:
        path = path.parent
    if not path.is_dir():
        return False
    try:
        with tempfile.NamedTemporaryFile(dir=path, prefix=".icubwords-write-test."):
            return True
    except OSError:
        return False


def _quick_from_env() -> bool:
    return os.environ.get(QUICK_ENV, "").strip().lower() in ("1", "true", "yes", "on")


@dataclass(frozen=True)
class CourseRun:
    """A results folder as the notebooks use it: the results, the controllers and the folder."""

    results: Results
    controllers: list[dict[str, np.ndarray]]  #: one parameter dict per replication
    training: TrainingResult
    folder: Path

    @property
    def world(self) -> WorldSettings:
        """The simulated world the run was made in."""
        return self.results.settings.world

    @property
    def word_feedback(self) -> bool:
        """The word input of the run's no-word runs: the net's own word fed back (else 0 every cycle)."""
        return self.results.settings.reading.noling_word == "feedback"

    @property
    def analysis_params(self) -> dict[str, np.ndarray]:
        """The analysis controller's parameters (the best in the position and size tests)."""
        return self.controllers[self.results.meaning.analysis_controller]


def _to_run(states: list[pipeline.StageState]) -> list[pipeline.StageState]:
    return [s for s in states if s.problem is not None]


def _estimate(states: list[pipeline.StageState], quick: bool) -> float:
    """Seconds the stages to run should take: their last time in the folder, else the typical time."""
    typical = QUICK_STAGE_SECONDS if quick else FULL_STAGE_SECONDS
    return float(sum(s.seconds if s.seconds is not None else typical.get(s.name, 0.0) for s in states))


def _duration(seconds: float) -> str:
    return f"{seconds:.0f} s" if seconds < 90 else f"{seconds / 60:.0f} min"


def _results_readable(folder: Path) -> bool:
    try:
        read_results_file(Results, folder / "results.json", "results")
    except InputError:
        return False
    return True


def refusal_text(folder: Path, states: list[pipeline.StageState], quick: bool, writable: bool) -> str:
    """The message of :class:`ResultsNotReady`: the folder, each stage to run and why, how long, how."""
    todo = _to_run(states)
    parts = [f"{s.name} ({s.problem}; about {_duration(_estimate([s], quick))})" for s in todo]
    head = (
        f"the results folder {str(folder)!r} is not complete: {len(todo)} of {len(states)} stages "
        f"must run, about {_duration(_estimate(todo, quick))} in all on a 2-core machine: {'; '.join(parts)}."
    )
    if not todo:  # every stage is finished, only results.json is missing or unreadable
        head = f"the results folder {str(folder)!r} has every stage but no readable results.json."
    quick_flag = " --quick" if quick else ""
    if any(st.replaces for st in todo):
        return head + (
            " It holds a run made otherwise, which the course does not replace: set "
            f"{RESULTS_ENV} to a new folder (it starts from the committed figures/), or in a terminal: "
            f"python -m icubwords_lib reproduce{quick_flag} --force --out {folder}"
        )
    if writable:
        how = (
            f" To run them here with progress: course.load_results(run=True), or in a terminal: "
            f"python -m icubwords_lib reproduce{quick_flag} --out {folder}"
        )
    else:
        how = (
            f" The folder cannot be written: set {RESULTS_ENV} to a folder you can write before starting "
            f"Jupyter (e.g. export {RESULTS_ENV}=~/icubwords-results); the finished stages of the committed "
            "figures/ are copied there, and only the missing ones run there: course.load_results(run=True)"
        )
    return head + how


def seed_from_committed(folder: Path, settings: ReproduceSettings, log=print) -> list[str]:
    """Copy into ``folder`` the stages of the committed ``figures/`` that are finished for ``settings``
    and that ``folder`` lacks (outputs and markers), and, when all of them were finished there, its
    ``results.json``, ``REPRODUCTION.md`` and stored runs (sub-folders) that ``folder`` has not.

    Nothing is computed and nothing in ``figures/`` is written (it may be read-only). Returns what
    was copied; does nothing when ``folder`` is ``figures/`` itself or has results of its own.
    """
    source = committed_dir()
    folder = Path(folder)
    if not source.is_dir() or folder.resolve() == source.resolve() or (folder / "results.json").exists():
        return []
    theirs = pipeline.stage_states(source, settings)
    ours = {s.name: s for s in pipeline.stage_states(folder, settings)}
    folder.mkdir(parents=True, exist_ok=True)
    copied: list[str] = []
    for state, stage in zip(theirs, stages.STAGES, strict=True):
        if state.problem is not None:
            break
        if ours[stage.name].problem is None:
            continue
        for name in (*stage.outputs, marker_path(source, stage.name).name):
            shutil.copy2(source / name, folder / name)
        copied.append(stage.name)
    if all(s.problem is None for s in theirs):
        for name in ("results.json", "REPRODUCTION.md"):
            if (source / name).is_file() and not (folder / name).exists():
                shutil.copy2(source / name, folder / name)
                copied.append(name)
        for sub in sorted(p for p in source.iterdir() if p.is_dir()):
            if not (folder / sub.name).exists():
                shutil.copytree(sub, folder / sub.name, ignore=shutil.ignore_patterns(".icubwords-writer*"))
                copied.append(f"{sub.name}/")
    if copied:
        log(f"copied from the committed results {source} into {folder}: {', '.join(copied)}")
    return copied


def _read_run(out: Path) -> CourseRun:
    results = read_results_file(Results, out / "results.json", "results")
    controllers, training = load_controller_list(out / "controllers.npz")
    return CourseRun(results, controllers, training, out)


def load_results(
    quick: bool | None = None, run: bool = False, settings: ReproduceSettings | None = None
) -> CourseRun:
    """The results in :func:`results_dir`; stages are run only with ``run=True``.

    * complete (every stage finished for the settings, a readable ``results.json``): read as it is,
      nothing is printed or written (a read-only folder works);
    * a new folder named by ``$ICUBWORDS_RESULTS``: first filled from the committed ``figures/``
      (:func:`seed_from_committed`, one line says what was copied);
    * stages missing or out of date: :class:`ResultsNotReady`, one message with the folder, the
      stages, their time and the command, unless ``run=True``: then they run there with progress
      (tqdm bars and one line per stage); a folder that cannot be written, or that holds a stage made
      with other settings (it would be replaced), is refused even then.

    ``quick``: None reads ``$ICUBWORDS_COURSE_QUICK`` (default: the full settings); True uses
    :meth:`ReproduceSettings.reduced`. ``settings``: the run's settings (default: the folder's own,
    from its ``results.json``, else the committed run's, else the default run).
    """
    if quick is None:
        quick = _quick_from_env()
    out = results_dir()
    if settings is None:
        known = out if (out / "results.json").exists() else committed_dir()
        full = results_settings(known if (known / "results.json").exists() else out)
        settings = full.reduced() if quick else full
    quick = bool(settings.quick)
    states = pipeline.stage_states(out, settings)
    if any(s.problem for s in states) and folder_writable(out):
        if seed_from_committed(out, settings):
            states = pipeline.stage_states(out, settings)
    if not any(s.problem for s in states) and _results_readable(out):
        return _read_run(out)
    writable = folder_writable(out)
    todo = _to_run(states)
    if (not run and todo) or any(s.replaces for s in todo):
        raise ResultsNotReady(refusal_text(out, states, quick, writable))
    if not writable:
        raise ResultsNotReady(refusal_text(out, states, quick, writable))
    if todo:
        names = ", ".join(s.name for s in todo)
        print(f"running {names} into {out} (about {_duration(_estimate(todo, quick))}) ...", flush=True)
    else:
        print(f"writing {out / 'results.json'} from the finished stages", flush=True)
    pipeline.reproduce(
        out, settings, workers=None, show_progress=True, log=lambda msg: print(msg, flush=True)
    )
    return _read_run(out)


def results_banner(results: Results) -> str:
    """One line saying which run the results come from (QUICK RUN: not the reproduction)."""
    n = len(results.training.replications)
    trials = results.generalization.test_settings.trials
    head = f"{n} controllers, {trials} open-loop trials per condition and controller"
    return f"{head}. {results.note}" if results.quick else f"{head} (full run)."


def load_course_training_set(run: CourseRun) -> np.ndarray:
    """The (6, 30, 8) training set the run's controllers were trained on."""
    return load_training_set(run.folder / "training_set.npz")


def show_result_image(run: CourseRun, name: str, width: int = 800):
    """An IPython Image of a figure file of the results folder (e.g. ``"fig5_training.png"``)."""

    return ipython_display.Image(filename=str(run.folder / name), width=width)


#: Sub-folder of the results folder holding the run with the object's base fixated (docs/meaning.md).
VARIANT_DIR = "base-fixation"


def load_variant(run: CourseRun, name: str = VARIANT_DIR) -> Results | None:
    """The results of a variant run stored in ``<results folder>/<name>``, or None if absent."""
    path = run.folder / name / "results.json"
    if not path.is_file():
        return None
    return read_results_file(Results, path, "results")


#: Sub-folder of the results folder holding the run with the narrow eye and centroid fixation
#: (:data:`~icubwords_lib.sim.world.NARROW_EYE`; ``docs/meaning.md``).
V02_DIR = "v0.2-narrow-eye"


def load_stored_run(run: CourseRun, name: str) -> CourseRun | None:
    """A finished run stored in ``<results folder>/<name>`` (results and controllers), or None if absent.

    Nothing is computed: the folder must hold a whole run (``results.json`` and ``controllers.npz``).
    """
    folder = run.folder / name
    if not (folder / "results.json").is_file() or not (folder / "controllers.npz").is_file():
        return None
    results = read_results_file(Results, folder / "results.json", "results")
    controllers, training = load_controller_list(folder / "controllers.npz")
    return CourseRun(results, controllers, training, folder)
