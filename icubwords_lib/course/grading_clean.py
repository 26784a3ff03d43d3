"""The clean process of the grader: rebuild a notebook's answers and apply its chapter's checks.

``python -P -m icubwords_lib.course.grading_clean ANSWERS_DIR CHAPTER TIMEOUT GRADES_JSON`` is started by
:func:`icubwords_lib.course.grading.grade_notebook` after the student's kernel has ended. It imports the
library afresh (nothing the notebook did to its own kernel is here), reads the answers the kernel
wrote (:func:`icubwords_lib.course.grading_transfer.load_namespace`: data only, no pickles), applies
:func:`icubwords_lib.course.grading.grade_namespace` and writes the grades as JSON to ``GRADES_JSON``.
Once the library is imported the checks get ``TIMEOUT`` whole seconds (``signal.alarm``: SIGALRM
ends the process; the grader also stops it from outside, a little later). Exit status 0, or 2 with
one line on stderr for a folder that is not in the grading format.
"""

from __future__ import annotations

import json
import signal
import sys
from collections.abc import Sequence
from dataclasses import asdict
from pathlib import Path

from icubwords_lib.base.errors import InputError


def carried_problem(namespace: dict[str, object], names: Sequence[str]) -> str | None:
    """Why one of ``names`` could not be carried out of the notebook, or None if all were."""
    from icubwords_lib.course.grading_transfer import Missing

    for name in names:
        value = namespace.get(name)
        if isinstance(value, Missing):
            return f"the grader could not carry `{name}` out of the notebook: {value.why}"
    return None


def grades_of(folder: str, chapter: int, timeout: int | None = None) -> list[dict]:
    """The grades of the answers in ``folder`` as plain dicts (the fields of ``Grade``); with
    ``timeout``, SIGALRM ends the process that many seconds after the library is imported."""
    from icubwords_lib.course.exercises import chapter_exercises
    from icubwords_lib.course.grading import Grade, grade_namespace
    from icubwords_lib.course.grading_transfer import load_namespace

    if timeout is not None:
        signal.alarm(timeout)
    namespace = load_namespace(folder)
    grades = []
    for ex, grade in zip(chapter_exercises(chapter), grade_namespace(namespace, chapter), strict=True):
        problem = carried_problem(namespace, (ex.answer, *ex.context))
        if problem is not None and grade.status != "not answered":
            grade = Grade(ex.id, ex.title, ex.task, "cannot check", problem)
        grades.append(asdict(grade))
    return grades


def main(argv: Sequence[str] | None = None) -> int:
    """Grade the answers of one notebook; see the module's docstring."""
    args = list(sys.argv[1:] if argv is None else argv)
    if len(args) != 4 or not (args[1].isdigit() and args[2].isdigit()):
        print(
            "usage: python -m icubwords_lib.course.grading_clean ANSWERS_DIR CHAPTER TIMEOUT GRADES_JSON",
            file=sys.stderr,
        )
        return 2
    folder, chapter, timeout, out = args[0], int(args[1]), int(args[2]), Path(args[3])
    try:
        grades = grades_of(folder, chapter, timeout)
    except InputError as exc:
        print(f"grading: error: {exc}", file=sys.stderr)
        return 2
    out.write_text(json.dumps(grades))
    return 0


if __name__ == "__main__":
    sys.exit(main())
