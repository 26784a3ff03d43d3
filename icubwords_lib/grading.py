"""Grade a course notebook from its own variables: run it, then apply every check of its chapter.

``python -m icubwords_lib grade NOTEBOOK.ipynb`` (:mod:`icubwords_lib.cli_grade`) executes a copy of
a student's notebook in a fresh kernel (the file itself is not changed), keeps going past cells that
raise, and then runs one more cell in the same kernel that calls :func:`grade_namespace` on the
notebook's globals: for every exercise of the chapter (:data:`icubwords_lib.course.exercises.EXERCISES`)
the student's answer variable and the notebook variables its check reads. So a teacher grades what
the student's notebook computed, as MIT's manipulation course grades notebook locals.

:func:`solved_notebook` fills every blank answer of a notebook with the worked solution (the tests
grade a blank and a solved copy; a teacher can make an answer key with it).
"""

from __future__ import annotations

import contextlib
import copy
import io
import json
import os
import re
import subprocess
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from pathlib import Path

import nbformat

from .course.committed import WIDGET_TAG
from .course.exercises import EXERCISES, chapter_exercises
from .errors import InputError
from .fileio import read_notebook
from .tables import text_table

#: The prefix of the one output line through which the grading cell reports (JSON follows it).
MARKER = "ICUBWORDS-GRADES "

#: What a grade can say.
STATUSES: tuple[str, ...] = ("right", "not yet", "not answered", "cannot check")

CHAPTERS: tuple[int, ...] = tuple(sorted({e.chapter for e in EXERCISES}))


@dataclass(frozen=True)
class Grade:
    """The verdict on one exercise of a notebook."""

    #: the exercise id, e.g. "2.3"
    exercise: str
    #: what it asks, in a few words
    title: str
    #: True for a "your task" exercise
    task: bool
    #: one of :data:`STATUSES`
    status: str
    #: what the check printed (its "right: ..." or "not yet: ..." line), or why it could not run
    message: str


def grade_namespace(namespace: Mapping[str, object], chapter: int) -> list[Grade]:
    """Apply every check of ``chapter`` to a notebook's variables; never raises for a bad answer.

    An answer variable that is missing or None is "not answered"; a check whose context variable
    is missing (the notebook stopped before defining it) "cannot check".
    """
    grades = []
    for ex in chapter_exercises(chapter):
        answer = namespace.get(ex.answer)
        missing = [name for name in ex.context if name not in namespace]
        if answer is None:
            status, message = "not answered", f"`{ex.answer}` is not set"
        elif missing:
            status, message = "cannot check", f"the notebook did not define {', '.join(missing)}"
        else:
            out = io.StringIO()
            with contextlib.redirect_stdout(out):
                try:
                    ok = bool(ex.check(answer, *(namespace[name] for name in ex.context)))
                except Exception as exc:  # a check must never stop the grading of the others
                    print(f"the check raised {type(exc).__name__}: {exc}")
                    ok = False
            status, message = ("right" if ok else "not yet"), " ".join(out.getvalue().split())
        grades.append(Grade(ex.id, ex.title, ex.task, status, message))
    return grades


def grading_source(chapter: int) -> str:
    """The code of the cell the grader appends to a notebook: prints :data:`MARKER` and the grades."""
    return (
        "import json as _json\n"
        "from dataclasses import asdict as _asdict\n"
        "from icubwords_lib.grading import MARKER as _MARKER, grade_namespace as _grade\n"
        f"print(_MARKER + _json.dumps([_asdict(g) for g in _grade(globals(), {int(chapter)})]))\n"
    )


def notebook_chapter(nb: nbformat.NotebookNode, path: Path) -> int:
    """The chapter of a notebook: its metadata ``icubwords.chapter``, else the number its name starts with."""
    chapter = nb.metadata.get("icubwords", {}).get("chapter")
    if chapter is None:
        match = re.match(r"(\d+)_", path.name)
        chapter = int(match.group(1)) if match else None
    if chapter not in CHAPTERS:
        raise InputError(
            f"{path} is not a course notebook (chapter {chapter!r}); allowed chapters: "
            f"{', '.join(map(str, CHAPTERS))} (metadata icubwords.chapter or a name like 02_...)"
        )
    return int(chapter)


@dataclass(frozen=True)
class CellError:
    """A cell of the graded notebook that raised."""

    #: index of the cell in the notebook (0 = the first cell)
    cell: int
    #: the exception's name and message
    error: str


@dataclass(frozen=True)
class GradeReport:
    """The grades of one notebook and the cells that raised while it ran."""

    notebook: str
    chapter: int
    grades: tuple[Grade, ...]
    errors: tuple[CellError, ...]

    @property
    def all_right(self) -> bool:
        """True when every exercise of the chapter is right."""
        return all(g.status == "right" for g in self.grades)

    def text(self) -> str:
        """A table of the grades, the cells that raised, and a total line."""
        rows = [
            [g.exercise, "your task" if g.task else "question", g.status, g.title, g.message[:90]]
            for g in self.grades
        ]
        lines = [f"{self.notebook} (chapter {self.chapter})", ""]
        columns = [
            ("exercise", "<10"),
            ("kind", "<11"),
            ("result", "<14"),
            ("asks for", "<66"),
            ("check says", "<"),
        ]
        lines.append(text_table(columns, rows))
        for e in self.errors:
            lines.append(f"cell {e.cell} raised {e.error}")
        n_right = sum(g.status == "right" for g in self.grades)
        lines.append(f"{n_right} of {len(self.grades)} exercises right")
        return "\n".join(lines)

    def to_json(self) -> dict:
        """The report as plain JSON types."""
        return asdict(self)


def for_grading(nb: nbformat.NotebookNode, chapter: int) -> nbformat.NotebookNode:
    """A copy of ``nb`` ready to run for grading: widget cells (tag ``WIDGET_TAG``) emptied and the
    grading cell (:func:`grading_source`) appended.

    No check reads a widget, and executing ``ipywidgets.interactive`` outside a front end can
    deadlock nbclient (jupyter/nbclient#312).
    """
    ready = copy.deepcopy(nb)
    for cell in ready.cells:
        if cell.cell_type == "code" and WIDGET_TAG in (cell.metadata.get("tags") or []):
            cell.source = "# a widget cell: not run by the grader"
    ready.cells.append(nbformat.v4.new_code_cell(grading_source(chapter)))
    return ready


def grade_notebook(path: str | os.PathLike[str], timeout: float = 600.0) -> GradeReport:
    """Run a copy of the notebook at ``path`` in a fresh kernel (in the notebook's folder) and grade it.

    Widget cells are not run (:func:`for_grading`).

    ``timeout``: seconds allowed per cell. The file on disk is not changed. Raises InputError for a
    file that is not a course notebook or a cell that runs longer than ``timeout``.
    """
    from nbclient import NotebookClient
    from nbclient.exceptions import CellTimeoutError, DeadKernelError

    path = Path(path)
    nb = read_notebook(path)
    chapter = notebook_chapter(nb, path)
    nb = for_grading(nb, chapter)
    client = NotebookClient(
        nb,
        timeout=timeout,
        kernel_name="python3",
        allow_errors=True,
        resources={"metadata": {"path": str(path.resolve().parent)}},
    )
    try:
        # the kernel process's own output (ipykernel's notices, pybullet's C-level banner) goes
        # nowhere; what the cells print comes through the notebook's outputs
        client.execute(stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    except CellTimeoutError:
        raise InputError(f"a cell of {path} ran longer than the timeout of {timeout:g} s") from None
    except DeadKernelError as exc:
        raise InputError(f"the kernel running {path} died ({exc})") from None
    errors = tuple(
        CellError(i, f"{out.get('ename', '')}: {out.get('evalue', '')}")
        for i, cell in enumerate(nb.cells[:-1])
        if cell.cell_type == "code"
        for out in cell.get("outputs", [])
        if out.get("output_type") == "error"
    )
    grades = _grades_from_outputs(nb.cells[-1].get("outputs", []), path)
    return GradeReport(str(path), chapter, grades, errors)


def _grades_from_outputs(outputs: list, path: Path) -> tuple[Grade, ...]:
    """The grades the grading cell printed; InputError if it printed none (its error otherwise)."""
    for out in outputs:
        if out.get("output_type") == "stream":
            for line in out.get("text", "").splitlines():
                if line.startswith(MARKER):
                    return tuple(Grade(**g) for g in json.loads(line[len(MARKER) :]))
        if out.get("output_type") == "error":
            raise InputError(f"grading {path} failed: {out.get('ename')}: {out.get('evalue')}")
    raise InputError(f"grading {path} printed no grades")


def solved_notebook(nb: nbformat.NotebookNode, chapter: int) -> nbformat.NotebookNode:
    """A copy of ``nb`` in which every blank answer (``ANSWER = None ...``) is set from the worked
    solution (:attr:`Exercise.use`); InputError if an exercise of the chapter has no blank answer."""
    solved = copy.deepcopy(nb)
    for ex in chapter_exercises(chapter):
        blank = re.compile(rf"^{re.escape(ex.answer)} = None\b.*$", re.MULTILINE)
        for cell in solved.cells:
            if cell.cell_type == "code" and blank.search(cell.source):
                line = f"from icubwords_lib import solutions\n{ex.use}"
                cell.source = blank.sub(lambda _m, line=line: line, cell.source, count=1)
                break
        else:
            raise InputError(f"exercise {ex.id} has no blank answer `{ex.answer} = None` in the notebook")
    return solved
