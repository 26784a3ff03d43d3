"""The results folder the notebooks 02-05 read: run or reuse the reproduction, and load it."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from IPython import display as ipython_display

from .. import pipeline
from ..results import Results, read_results_file
from ..training import TrainingResult
from ..training_files import load_controller_list, load_training_set
from ..world import WorldSettings

#: Environment variable naming the results folder (default: the repository's ``figures/``).
RESULTS_ENV = "ICUBWORDS_RESULTS"


#: Environment variable that makes :func:`load_results` use the quick settings (development only).
QUICK_ENV = "ICUBWORDS_COURSE_QUICK"


def results_dir() -> Path:
    """The results folder: ``$ICUBWORDS_RESULTS`` if set, else the repository's ``figures/``."""
    env = os.environ.get(RESULTS_ENV)
    if env:
        return Path(env)

    return Path(__file__).resolve().parents[2] / "figures"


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
        return self.results.settings.noling_word == "feedback"

    @property
    def analysis_params(self) -> dict[str, np.ndarray]:
        """The analysis controller's parameters (the best in the position and size tests)."""
        return self.controllers[self.results.meaning.analysis_controller]


def load_results(quick: bool | None = None) -> CourseRun:
    """Run or reuse the reproduction in :func:`results_dir` and return it.

    ``quick``: None reads ``$ICUBWORDS_COURSE_QUICK`` (default: the full settings); True uses
    :meth:`ReproduceSettings.quick_settings`. Every finished stage is reused, so this only
    computes what is missing.
    """
    if quick is None:
        quick = _quick_from_env()
    out = results_dir()
    full = pipeline.results_settings(out)
    settings = full.reduced() if quick else full
    pipeline.reproduce(out, settings, workers=None, show_progress=False, log=lambda _msg: None)
    results = read_results_file(Results, out / "results.json", "results")
    controllers, training = load_controller_list(out / "controllers.npz")
    return CourseRun(results, controllers, training, out)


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


#: Sub-folder of the results folder holding version 0.2's default run (the narrow eye).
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
