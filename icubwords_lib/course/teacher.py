"""The teacher's files: the worked solutions and the hidden cases, kept outside the installed library.

The library the students install holds no answer. The worked solutions (``solutions.py``) and the
hidden cases the grader adds to each "your task" check (``hidden_cases.py``) live in the teacher's
folder, by default ``teacher/`` beside the library in the project's checkout; the environment
variable :data:`TEACHER_ENV` (``ICUBWORDS_TEACHER``) names another folder, and set to the empty text
it means "none". The student release (``python -m icubwords_lib release``) never contains that
folder, so in a student's copy :func:`solutions` raises :class:`TeacherFilesMissing`,
``course.show_solution`` says the solution is with the teacher, and the grader applies the public
checks only.

A hidden case is a :class:`HiddenCase`: a name and a way to call an answer on fresh inputs. The
grader (:func:`hidden_verdict`) calls the student's function and the worked solution on each and
compares the results, so an answer that hard-codes what the public check prints fails there.
"""

from __future__ import annotations

import copy
import importlib.util
import os
import sys
import types
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from icubwords_lib.base.checkout import CHECKOUT
from icubwords_lib.base.errors import InputError

#: The environment variable that names the teacher's folder ("" means: no teacher's folder).
TEACHER_ENV = "ICUBWORDS_TEACHER"
#: The teacher's folder of the project's checkout: ``teacher/`` beside the ``icubwords_lib`` package.
DEFAULT_FOLDER = CHECKOUT / "teacher"
#: The files of the teacher's folder.
SOLUTIONS_FILE, HIDDEN_FILE = "solutions.py", "hidden_cases.py"
#: The names the two files are imported under (not importable otherwise: they are not in a package).
MODULE_NAMES = {SOLUTIONS_FILE: "icubwords_teacher_solutions", HIDDEN_FILE: "icubwords_teacher_hidden_cases"}


class TeacherFilesMissing(InputError):
    """The teacher's files are not in this copy of the course (a student's copy)."""


def teacher_folder() -> Path | None:
    """The teacher's folder named by :data:`TEACHER_ENV`, else :data:`DEFAULT_FOLDER`; None when the
    variable is set to the empty text. The folder need not exist (see :func:`has_teacher_files`)."""
    value = os.environ.get(TEACHER_ENV)
    if value is None:
        return DEFAULT_FOLDER
    return Path(value).expanduser() if value.strip() else None


def has_teacher_files() -> bool:
    """True when the teacher's folder holds the worked solutions."""
    folder = teacher_folder()
    return folder is not None and (folder / SOLUTIONS_FILE).is_file()


def _load(file: str) -> types.ModuleType:
    """The module ``file`` of the teacher's folder, imported once per folder; TeacherFilesMissing."""
    folder = teacher_folder()
    path = None if folder is None else (folder / file).resolve()
    if path is None or not path.is_file():
        where = f"{TEACHER_ENV} is empty" if folder is None else f"no {folder / file}"
        raise TeacherFilesMissing(
            f"the worked solutions and hidden cases are with the teacher: this copy of the course has "
            f"none ({where})"
        )
    name = MODULE_NAMES[file]
    loaded = sys.modules.get(name)
    if loaded is not None and getattr(loaded, "__file__", None) == str(path):
        return loaded
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise InputError(f"the teacher's file {path} cannot be imported")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # inspect.getsource and dataclasses find the module by this name
    try:
        spec.loader.exec_module(module)
    except Exception as exc:  # a teacher's file with an error: one line naming it
        del sys.modules[name]
        raise InputError(f"the teacher's file {path} fails to import: {type(exc).__name__}: {exc}") from None
    return module


def solutions() -> types.ModuleType:
    """The worked solutions (``solutions.py`` of the teacher's folder); TeacherFilesMissing without it."""
    return _load(SOLUTIONS_FILE)


def solution(name: str) -> Callable[..., object]:
    """The worked solution function ``name`` (e.g. ``"ex2_2_network_step"``); TeacherFilesMissing."""
    fn = getattr(solutions(), name, None)
    if not callable(fn):
        raise InputError(f"the teacher's {SOLUTIONS_FILE} has no function {name}")
    return fn


def hidden_cases_module() -> types.ModuleType | None:
    """The hidden cases (``hidden_cases.py`` of the teacher's folder), or None without the teacher's
    files."""
    if not has_teacher_files():
        return None
    folder = teacher_folder()
    assert folder is not None
    if not (folder / HIDDEN_FILE).is_file():
        raise InputError(f"the teacher's folder {folder} has {SOLUTIONS_FILE} but no {HIDDEN_FILE}")
    return _load(HIDDEN_FILE)


#: The library's functions that reach the teacher's files: an answer that calls one is refused.
LOADERS: tuple[Callable[..., object], ...] = (solutions, solution, hidden_cases_module, _load)


@dataclass(frozen=True)
class HiddenCase:
    """One hidden case of an exercise: ``call(fn)`` calls ``fn`` on the case's inputs (fresh each time)
    and returns what it gives."""

    #: what the case is, in a few words (shown to the teacher when it fails)
    name: str
    #: calls a function with the case's inputs
    call: Callable[[Callable[..., object]], object]

    @classmethod
    def of(cls, name: str, *args: object) -> HiddenCase:
        """The case that calls ``fn(*args)``, each call on its own deep copy of ``args`` (an answer that
        changes its inputs changes nothing for the next call)."""
        return cls(name, lambda fn: fn(*copy.deepcopy(args)))


def same(got: object, want: object, atol: float = 1e-9) -> bool:
    """True when a result ``got`` equals the worked solution's ``want``: None is None, a bool the same
    bool, a text the same text, a number is not a bool, numbers, arrays and tuples of them alike
    within ``atol`` (:func:`~.display.matches`); never raises."""
    from icubwords_lib.course.display import matches

    if want is None:
        return got is None
    if isinstance(want, str):
        return isinstance(got, str) and got == want
    if isinstance(want, bool | np.bool_) or isinstance(got, bool | np.bool_):
        return isinstance(got, bool | np.bool_) and isinstance(want, bool | np.bool_) and got == want
    return matches(got, want, atol)


def hidden_verdict(
    exercise_id: str, answer: object, context: Sequence[object], reference: Callable[..., object]
) -> tuple[bool, str] | None:
    """Apply the teacher's hidden cases of an exercise to ``answer``: (True, "hidden cases: n of n
    right") or (False, "hidden case i of n (name): what differs"); None when the exercise has no
    hidden case or this copy has no teacher's files. ``reference`` is the worked solution. Never
    raises for a bad answer (a case that fails to build is the teacher's error: InputError)."""
    from icubwords_lib.course.display import call_safely, first_difference

    module = hidden_cases_module()
    make = None if module is None else module.HIDDEN_CASES.get(exercise_id)
    if make is None:
        return None
    try:
        cases = list(make(*context))
    except Exception as exc:  # the teacher's hidden cases must build from the notebook's context
        raise InputError(
            f"the teacher's hidden cases of exercise {exercise_id} fail to build: {type(exc).__name__}: {exc}"
        ) from None
    for i, case in enumerate(cases):
        label = f"hidden case {i + 1} of {len(cases)} ({case.name})"
        try:
            want = case.call(reference)
        except Exception as exc:  # the teacher's solution must pass the teacher's own cases
            raise InputError(
                f"the worked solution of exercise {exercise_id} fails on its {label}: "
                f"{type(exc).__name__}: {exc}"
            ) from None
        ok, got = call_safely(case.call, answer)
        if not ok:
            return False, f"{label}: {got}"
        if not same(got, want):
            return False, f"{label}: {first_difference(got, want)}"
    return True, f"hidden cases: {len(cases)} of {len(cases)} right"
