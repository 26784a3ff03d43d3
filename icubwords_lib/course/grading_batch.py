"""Grade a class: every submitted notebook of a folder, into one table (CSV) of points per exercise.

``python -m icubwords_lib grade-all SUBMISSIONS --out grades.csv`` (:mod:`icubwords_lib.cli.grade`)
reads ``SUBMISSIONS/STUDENT/...``: one folder per student, holding that student's course notebooks at
any depth (``SUBMISSIONS/alice/01_recording.ipynb``, or nbgrader's
``submitted/alice/week1/01_recording.ipynb``). Each notebook is graded as ``grade`` grades one
(:func:`icubwords_lib.course.grading.grade_notebook`: a fresh kernel, then the checks in a clean process,
with the teacher's hidden cases when the teacher's files are here), one after the other.

The CSV has one row per student: ``student``, the points of each exercise of every chapter that
someone submitted (:data:`icubwords_lib.course.rubric.POINTS`: all of them for a right exercise,
0 otherwise), ``points``, ``out_of``, ``hidden_cases`` (``yes`` when the teacher's hidden cases
were applied) and ``notes``: every exercise that is not right with what its check said, every cell
that raised, a chapter without a notebook, a notebook that could not be graded (its exercises get
0) and a notebook that is not a course notebook (skipped). One bad submission never stops the
others; only a notebook that changed a file of the library or of the teacher's folder stops the
whole run (the grades after it could not be trusted), and then no CSV is written.
"""

from __future__ import annotations

import csv
import io
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from icubwords_lib.base.errors import InputError
from icubwords_lib.base.fileio import read_notebook, save_text
from icubwords_lib.course import teacher
from icubwords_lib.course.exercises import chapter_exercises
from icubwords_lib.course.grading import (
    DEFAULT_TIMEOUT,
    GradeReport,
    LibraryChanged,
    grade_notebook,
    notebook_chapter,
)
from icubwords_lib.course.rubric import POINTS, chapter_points

#: Folders never searched for submissions (JupyterLab's checkpoints, hidden folders).
SKIPPED_FOLDERS = (".ipynb_checkpoints",)
#: How many characters of a check's message a note keeps.
NOTE_CHARS = 160


@dataclass
class StudentGrades:
    """One row of the class table."""

    student: str
    #: the report of each graded chapter
    reports: dict[int, GradeReport] = field(default_factory=dict)
    #: what the teacher should read (one item per problem)
    notes: list[str] = field(default_factory=list)

    def points(self, exercise_id: str) -> int:
        """The points earned for one exercise: the rubric's when it is right, else 0."""
        chapter = int(exercise_id.split(".")[0])
        report = self.reports.get(chapter)
        grade = None if report is None else next(g for g in report.grades if g.exercise == exercise_id)
        return POINTS[exercise_id] if grade is not None and grade.status == "right" else 0


@dataclass(frozen=True)
class ClassGrades:
    """The grades of a folder of submissions."""

    #: the chapters someone submitted, in order (the table's exercise columns)
    chapters: tuple[int, ...]
    #: one row per student, by name
    students: tuple[StudentGrades, ...]
    #: True when the teacher's hidden cases were applied
    hidden_cases: bool

    @property
    def exercise_ids(self) -> list[str]:
        """The exercise columns of the table."""
        return [e.id for c in self.chapters for e in chapter_exercises(c)]

    def csv_text(self) -> str:
        """The table as CSV text (a header row, then one row per student)."""
        out = io.StringIO()
        writer = csv.writer(out, lineterminator="\n")
        ids = self.exercise_ids
        writer.writerow(["student", *ids, "points", "out_of", "hidden_cases", "notes"])
        out_of = chapter_points(self.chapters)
        for row in self.students:
            earned = [row.points(i) for i in ids]
            hidden = "yes" if self.hidden_cases else "no"
            writer.writerow([row.student, *earned, sum(earned), out_of, hidden, "; ".join(row.notes)])
        return out.getvalue()


def _notebooks(folder: Path) -> list[Path]:
    """The notebooks under ``folder``, at any depth, but in checkpoint and hidden folders."""
    found = []
    for path in sorted(folder.rglob("*.ipynb")):
        parts = path.relative_to(folder).parts
        if not any(p in SKIPPED_FOLDERS or p.startswith(".") for p in parts) and path.is_file():
            found.append(path)
    return found


def find_submissions(folder: str | os.PathLike[str]) -> dict[str, list[Path]]:
    """The notebooks of each student folder of ``folder``, by student name (sorted). InputError for a
    folder that does not exist, holds a notebook outside a student's folder, or holds none."""
    folder = Path(folder)
    if not folder.is_dir():
        raise InputError(f"submissions folder {str(folder)!r} does not exist or is not a folder")
    loose = [p.name for p in folder.glob("*.ipynb")]
    if loose:
        raise InputError(
            f"{folder / loose[0]} is not in a student's folder: give a folder with one folder per "
            "student, SUBMISSIONS/STUDENT/NOTEBOOK.ipynb"
        )
    students = {
        p.name: _notebooks(p)
        for p in sorted(folder.iterdir())
        if p.is_dir() and p.name not in SKIPPED_FOLDERS and not p.name.startswith(".")
    }
    students = {name: notebooks for name, notebooks in students.items() if notebooks}
    if not students:
        raise InputError(f"{folder} holds no student's notebook (SUBMISSIONS/STUDENT/NOTEBOOK.ipynb)")
    return students


def _by_chapter(student: StudentGrades, notebooks: list[Path], folder: Path) -> dict[int, Path]:
    """The student's notebook of each chapter; other notebooks and doubles go to the notes."""
    chapters: dict[int, list[Path]] = {}
    for path in notebooks:
        rel = path.relative_to(folder).as_posix()
        try:
            chapter = notebook_chapter(read_notebook(path), path)
        except InputError as exc:
            student.notes.append(f"{rel}: skipped ({exc})")
            continue
        chapters.setdefault(chapter, []).append(path)
    chosen = {}
    for chapter, paths in sorted(chapters.items()):
        if len(paths) > 1:
            names = ", ".join(p.relative_to(folder).as_posix() for p in paths)
            student.notes.append(f"chapter {chapter}: {len(paths)} notebooks ({names}), graded none")
        else:
            chosen[chapter] = paths[0]
    return chosen


def _note(report: GradeReport, rel: str) -> list[str]:
    """The notes of one graded notebook: each exercise not right, each cell that raised."""
    notes = []
    for g in report.grades:
        if g.status != "right":
            said = g.message if g.message.startswith(f"{g.status}: ") else f"{g.status}: {g.message}"
            notes.append(f"{g.exercise} {said[:NOTE_CHARS]}")
    notes += [f"{rel} cell {e.cell} raised {e.error[:NOTE_CHARS]}" for e in report.errors]
    return notes


def grade_folder(
    folder: str | os.PathLike[str],
    timeout: int = DEFAULT_TIMEOUT,
    progress: Callable[[str], None] | None = None,
) -> ClassGrades:
    """Grade every student's notebooks under ``folder`` (see the module's docstring); ``progress`` gets
    one line per notebook. LibraryChanged (an InputError) stops it: no grade after that is trusted."""
    folder = Path(folder)
    submissions = find_submissions(folder)
    rows, todo = [], []
    for name, notebooks in submissions.items():
        row = StudentGrades(name)
        rows.append(row)
        todo += [(row, chapter, path) for chapter, path in _by_chapter(row, notebooks, folder).items()]
    for k, (row, chapter, path) in enumerate(todo, 1):
        rel = path.relative_to(folder).as_posix()
        try:
            report = grade_notebook(path, timeout=timeout)
        except LibraryChanged:
            raise
        except InputError as exc:
            row.notes.append(f"{rel}: cannot grade ({exc}); its exercises get 0")
            said = "cannot grade"
        else:
            row.reports[chapter] = report
            row.notes += _note(report, rel)
            right = sum(g.status == "right" for g in report.grades)
            said = f"{right} of {len(report.grades)} right"
        if progress is not None:
            got = sum(row.points(e.id) for e in chapter_exercises(chapter))
            progress(f"[{k}/{len(todo)}] {rel}: {said}, {got} of {chapter_points([chapter])} points")
    chapters = tuple(sorted({chapter for _, chapter, _ in todo}))
    if not chapters:
        first = next((n for r in rows for n in r.notes), "")
        raise InputError(f"{folder} holds no course notebook to grade ({first})")
    for row in rows:
        had = {ch for r, ch, _ in todo if r is row}
        noted = {c for c in chapters for n in row.notes if n.startswith(f"chapter {c}: ")}
        row.notes += [f"chapter {c}: no notebook" for c in chapters if c not in had | noted]
    return ClassGrades(chapters, tuple(rows), teacher.has_teacher_files())


def write_grades(path: str | os.PathLike[str], grades: ClassGrades) -> Path:
    """Write the class table to ``path`` (written to a temporary name, then renamed)."""
    return save_text(path, grades.csv_text())
