"""Grade a course notebook from outside the student's code: run it, then check its answers elsewhere.

``python -m icubwords_lib grade NOTEBOOK.ipynb`` (:mod:`icubwords_lib.cli.grade`) executes a copy of
a student's notebook in a fresh kernel (the file itself is not changed) and keeps going past cells
that raise. Its last cell only writes, as data, the chapter's answer variables and the notebook
variables their checks read (:mod:`icubwords_lib.course.grading_transfer`: values, and functions by their
source). Then the kernel and every process it started are ended, and a new Python process that
imports the library afresh (:mod:`icubwords_lib.course.grading_clean`) rebuilds the answers and applies
every check of the chapter (:data:`icubwords_lib.course.exercises.EXERCISES`) with
:func:`grade_namespace`. So a teacher grades what the student's notebook computed, and a notebook
that replaces ``course.check``, a check function or the grader in its own kernel changes nothing.

What is not protected without a sandbox (README, "Grading runs student code"): the notebook runs
with the teacher's rights (it can change files, the library's included: a changed ``.py`` of the
library is detected and refused), and a function answer runs, when its check calls it, inside the
clean process.

:func:`solved_notebook` fills every blank answer of a notebook with the worked solution, written out
from the teacher's ``solutions.py`` (the tests grade a blank and a solved copy; a teacher can make an
answer key with it). With the teacher's files (:mod:`icubwords_lib.course.teacher`) the grader also
applies each exercise's hidden cases; the student's kernel runs with those files hidden.
"""

from __future__ import annotations

import asyncio
import contextlib
import copy
import hashlib
import io
import os
import re
import signal
import subprocess
import sys
import tempfile
import threading
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from pathlib import Path

import nbformat

from icubwords_lib.base.checkout import LIBRARY
from icubwords_lib.base.checks import DEFAULT_TIMEOUT, check_timeout
from icubwords_lib.base.errors import InputError
from icubwords_lib.base.fileio import read_json, read_notebook
from icubwords_lib.base.tables import text_table
from icubwords_lib.course import teacher
from icubwords_lib.course.committed import WIDGET_TAG
from icubwords_lib.course.exercises import EXERCISES, Exercise, chapter_exercises, worked_solution
from icubwords_lib.course.grading_transfer import ANSWERS_FILE
from icubwords_lib.course.own_work import refusal

#: Seconds the clean process may take to start and import the library before its checks' own
#: timeout begins (it is stopped from outside after ``timeout`` plus these).
CHECKS_START_SECONDS = 120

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


class LibraryChanged(InputError):
    """A file of the library or of the teacher's folder changed while a graded notebook ran."""


def grade_namespace(namespace: Mapping[str, object], chapter: int) -> list[Grade]:
    """Apply every check of ``chapter`` to a notebook's variables; never raises for a bad answer.

    An answer variable that is missing or None is "not answered"; a check whose context variable
    is missing (the notebook stopped before defining it) "cannot check". With the teacher's files
    (:mod:`icubwords_lib.course.teacher`), an answer that reaches them is refused, and an answer that
    passes its public check must also pass the exercise's hidden cases to be "right".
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
            ok, message = _apply_checks(ex, answer, [namespace[name] for name in ex.context])
            status = "right" if ok else "not yet"
        grades.append(Grade(ex.id, ex.title, ex.task, status, message))
    return grades


def _apply_checks(ex: Exercise, answer: object, context: list[object]) -> tuple[bool, str]:
    """The public check of ``ex`` and, when it passes and the teacher's files are here, its hidden
    cases: (right?, the message in one line)."""
    reason = refusal(answer, teacher.LOADERS) if callable(answer) else None
    if reason is not None:
        return False, f"not yet: {reason} (the teacher's files)"
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        try:
            ok = bool(ex.check(answer, *context))
        except Exception as exc:  # a check must never stop the grading of the others
            print(f"the check raised {type(exc).__name__}: {exc}")
            ok = False
    message = " ".join(out.getvalue().split())
    if not ok or not teacher.has_teacher_files():
        return ok, message
    with contextlib.redirect_stdout(io.StringIO()):  # what the student's function prints
        hidden = teacher.hidden_verdict(ex.id, answer, context, worked_solution(ex.id))
    if hidden is None:
        return ok, message
    hidden_ok, said = hidden
    if hidden_ok:
        return True, f"{message} ({said})"
    return False, f"not yet: {said} (the public check passed)"


def grading_source(chapter: int, folder: str | os.PathLike[str]) -> str:
    """The code of the cell the grader appends to a notebook: it writes the chapter's answers and the
    variables their checks read into ``folder`` as data (:func:`grading_transfer.export_answers`);
    no check runs in the notebook's kernel."""
    names = sorted({n for ex in chapter_exercises(chapter) for n in (ex.answer, *ex.context)})
    return (
        "from icubwords_lib.course.grading_transfer import export_answers as _export_answers\n"
        f"_export_answers(globals(), {names!r}, {str(folder)!r})\n"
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
    #: True when the teacher's hidden cases were applied (the teacher's files were found)
    hidden_cases: bool = False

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
        if self.hidden_cases:
            lines.append("checked with the public checks and the teacher's hidden cases")
        else:
            lines.append("checked with the public checks only (no teacher's files: no hidden case)")
        return "\n".join(lines)

    def to_json(self) -> dict:
        """The report as plain JSON types."""
        return asdict(self)


def for_grading(
    nb: nbformat.NotebookNode, chapter: int, folder: str | os.PathLike[str]
) -> nbformat.NotebookNode:
    """A copy of ``nb`` ready to run for grading: widget cells (tag ``WIDGET_TAG``) emptied and the
    cell that writes the answers into ``folder`` (:func:`grading_source`) appended.

    No check reads a widget, and executing ``ipywidgets.interactive`` outside a front end can
    deadlock nbclient (jupyter/nbclient#312).
    """
    ready = copy.deepcopy(nb)
    for cell in ready.cells:
        if cell.cell_type == "code" and WIDGET_TAG in (cell.metadata.get("tags") or []):
            cell.source = "# a widget cell: not run by the grader"
    ready.cells.append(nbformat.v4.new_code_cell(grading_source(chapter, folder)))
    return ready


def end_process_tree(pid: int | None) -> None:
    """Kill (SIGKILL) process ``pid``, every process it started, however deep, and their process
    groups (never the caller's own group); wait until they are gone.

    A child started with ``start_new_session=True`` leaves its parent's process group, so the
    tree is followed as well as the group. A process that has already left the tree (a daemon
    that forked twice and whose parent has exited) is not found: see the README on sandboxing.
    """
    if pid is None:
        return
    import psutil

    try:
        root = psutil.Process(pid)
        procs = [root, *root.children(recursive=True)]
    except psutil.NoSuchProcess:
        procs = []
    groups = {pid}  # the kernel and the clean process each lead their own session
    for proc in procs:
        with contextlib.suppress(OSError):
            groups.add(os.getpgid(proc.pid))
    for group in groups - {os.getpgrp()}:
        with contextlib.suppress(OSError):
            os.killpg(group, signal.SIGKILL)
    for proc in procs:
        with contextlib.suppress(psutil.Error):
            proc.kill()
    psutil.wait_procs(procs, timeout=5)


def _grading_client_class() -> type:
    """nbclient's client, ending the kernel's whole process tree before it shuts the kernel down
    (at the end, on a timeout or when the kernel died)."""
    from nbclient import NotebookClient

    class GradingClient(NotebookClient):
        """A NotebookClient that remembers its kernel's process id and ends the kernel's tree."""

        kernel_pid: int | None = None

        async def async_start_new_kernel(self, **kwargs: object) -> None:
            await super().async_start_new_kernel(**kwargs)
            self.kernel_pid = getattr(getattr(self.km, "provisioner", None), "pid", None)

        async def _async_cleanup_kernel(self) -> None:
            end_process_tree(self.kernel_pid)
            await super()._async_cleanup_kernel()

    return GradingClient


def kernel_environment() -> dict[str, str]:
    """The environment of the graded notebook's kernel: the grader's, with the teacher's folder
    hidden (:data:`~icubwords_lib.course.teacher.TEACHER_ENV` empty), so the library in the
    student's kernel finds no worked solution and no hidden case."""
    return {**os.environ, teacher.TEACHER_ENV: ""}


def clean_environment() -> dict[str, str]:
    """The environment of the clean process: the grader's, with the teacher's folder named by its
    absolute path (the clean process runs in a temporary folder, where a relative
    ``ICUBWORDS_TEACHER`` would name nothing)."""
    folder = teacher.teacher_folder()
    return {**os.environ, teacher.TEACHER_ENV: "" if folder is None else str(folder.resolve())}


def _run_in_kernel(client: object, path: Path, timeout: int) -> None:
    """Execute the client's notebook; InputError for a cell past ``timeout`` or a dead kernel.

    nbclient runs in a second thread, so it installs no signal handlers of its own (it would shut
    the kernel down and raise DeadKernelError): Ctrl-C and SIGTERM reach the main thread, which
    ends the kernel's process tree and lets the command line exit with 130 or 143.
    """
    from nbclient.exceptions import CellTimeoutError, DeadKernelError

    failure: list[BaseException] = []

    def run() -> None:
        try:
            # the kernel process's own output (ipykernel's notices, pybullet's C-level banner) goes
            # nowhere; what the cells print comes through the notebook's outputs
            # asyncio.run: a loop of this thread's own, whose tasks left behind by a timeout are
            # cancelled at the end (nbclient's own loop would report them when the process exits)
            # the teacher's folder hidden from the kernel (kernel_environment)
            kernel = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL, "env": kernel_environment()}
            asyncio.run(client.async_execute(**kernel))
        except BaseException as exc:  # handed to the main thread
            failure.append(exc)

    thread = threading.Thread(target=run, name="icubwords-grade-kernel", daemon=True)
    thread.start()
    try:
        while thread.is_alive():
            thread.join(0.2)
    except BaseException:  # Ctrl-C, SIGTERM (cli.Terminated): the kernel and what it started end now
        end_process_tree(client.kernel_pid)
        thread.join(10)
        raise
    if not failure:
        return
    if isinstance(failure[0], CellTimeoutError):
        raise InputError(
            f"a cell of {path} ran longer than the timeout of {timeout} s; the kernel was stopped"
        )
    if isinstance(failure[0], DeadKernelError):
        raise InputError(f"the kernel running {path} died ({failure[0]})")
    raise failure[0]


def library_digest() -> dict[str, str]:
    """The SHA-256 of every ``.py`` file of the library's package and of the teacher's folder, by path
    (to see if a notebook changed one: a changed hidden case or check would change the grades)."""
    root = LIBRARY
    files = {str(p.relative_to(root)): p for p in sorted(root.rglob("*.py"))}
    folder = teacher.teacher_folder()
    if folder is not None and folder.is_dir():
        files |= {f"{folder.name}/{p.relative_to(folder)}": p for p in sorted(folder.rglob("*.py"))}
    return {name: hashlib.sha256(p.read_bytes()).hexdigest() for name, p in files.items()}


def _changed(before: Mapping[str, str], after: Mapping[str, str]) -> list[str]:
    return sorted(name for name in set(before) | set(after) if before.get(name) != after.get(name))


def _check_in_clean_process(answers: Path, chapter: int, path: Path, timeout: int) -> tuple[Grade, ...]:
    """Apply the chapter's checks to the answers in ``answers`` in a new Python process that imports
    the library afresh (:mod:`icubwords_lib.course.grading_clean`); the grades it wrote."""
    with tempfile.TemporaryDirectory(prefix="icubwords-checks-") as where:
        out = Path(where, "grades.json")
        module = "icubwords_lib.course.grading_clean"
        cmd = [sys.executable, "-P", "-m", module, str(answers), str(chapter), str(timeout), str(out)]
        proc = subprocess.Popen(
            cmd,
            cwd=where,
            env=clean_environment(),
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            start_new_session=True,
            text=True,
        )
        too_long = InputError(
            f"the checks of {path} ran longer than the timeout of {timeout} s (a function of the "
            "notebook that does not return?); they were stopped"
        )
        try:
            _, err = proc.communicate(timeout=timeout + CHECKS_START_SECONDS)
        except subprocess.TimeoutExpired:
            raise too_long from None
        finally:
            end_process_tree(proc.pid)
            proc.wait()
        if proc.returncode == -signal.SIGALRM:
            raise too_long
        if proc.returncode != 0:
            last = (err.strip().splitlines() or [f"exit status {proc.returncode}"])[-1]
            raise InputError(f"checking the answers of {path} failed: {last}")
        return _read_grades(out, chapter, path)


def _read_grades(out: Path, chapter: int, path: Path) -> tuple[Grade, ...]:
    """The grades the clean process wrote, checked field by field."""
    data = read_json(out, "grades")
    ids = [ex.id for ex in chapter_exercises(chapter)]
    fields = {f for f in Grade.__dataclass_fields__}
    if not (
        isinstance(data, list) and [g.get("exercise") if isinstance(g, dict) else None for g in data] == ids
    ):
        raise InputError(f"the checks of {path} gave no grade for every exercise of chapter {chapter}")
    for g in data:
        if set(g) != fields or g["status"] not in STATUSES:
            raise InputError(f"the checks of {path} gave a malformed grade for exercise {g.get('exercise')}")
    return tuple(Grade(**g) for g in data)


def grade_notebook(path: str | os.PathLike[str], timeout: int = DEFAULT_TIMEOUT) -> GradeReport:
    """Run a copy of the notebook at ``path`` in a fresh kernel (in the notebook's folder), then grade
    its answers in a clean Python process.

    The kernel runs every cell (widget cells excepted, :func:`for_grading`) and a last one that writes
    the answers as data (:mod:`icubwords_lib.course.grading_transfer`); then the kernel and every process it
    started are ended, and a new process that imports the library afresh applies the checks
    (:mod:`icubwords_lib.course.grading_clean`). So nothing the notebook does to its own kernel (replacing
    ``course.check``, a check function, the exercise table, ``print``) changes a grade.

    ``timeout``: whole seconds allowed per cell, and for all the checks together (1 to one day). The
    file on disk is not changed. Raises InputError for a file that is not a course notebook, a bad
    ``timeout``, a cell or the checks running longer than ``timeout``, or a library file changed
    while the notebook ran.
    """

    timeout = check_timeout(timeout)
    path = Path(path)
    nb = read_notebook(path)
    chapter = notebook_chapter(nb, path)
    with tempfile.TemporaryDirectory(prefix="icubwords-answers-") as answers:
        ready = for_grading(nb, chapter, answers)
        client = _grading_client_class()(
            ready,
            timeout=timeout,
            kernel_name="python3",
            allow_errors=True,
            resources={"metadata": {"path": str(path.resolve().parent)}},
        )
        before = library_digest()
        _run_in_kernel(client, path, timeout)
        changed = _changed(before, library_digest())
        if changed:
            raise LibraryChanged(
                f"the library's file {changed[0]} changed while {path} ran: the notebook may have "
                "rewritten a check; grade it in a sandbox (README, 'Grading runs student code')"
            )
        for out in ready.cells[-1].get("outputs", []):
            if out.get("output_type") == "error":
                raise InputError(f"grading {path} failed: {out.get('ename')}: {out.get('evalue')}")
        if not Path(answers, ANSWERS_FILE).is_file():
            raise InputError(f"{path} wrote no answers for the grader (its last cell did not run)")
        grades = _check_in_clean_process(Path(answers), chapter, path, timeout)
    errors = tuple(
        CellError(i, f"{out.get('ename', '')}: {out.get('evalue', '')}")
        for i, cell in enumerate(ready.cells[:-1])
        if cell.cell_type == "code"
        for out in cell.get("outputs", [])
        if out.get("output_type") == "error"
    )
    return GradeReport(str(path), chapter, grades, errors, teacher.has_teacher_files())


def solution_block(ex: Exercise) -> str:
    """The code that answers ``ex`` with the worked solution, written out: the imports of the teacher's
    ``solutions.py`` (but ``from __future__``), the solution function's source, then :attr:`Exercise.use`.
    Self-contained, so an answer key runs and is graded without the teacher's files."""
    import ast
    import inspect

    module = teacher.solutions()
    tree = ast.parse(inspect.getsource(module))
    imports = [
        ast.get_source_segment(inspect.getsource(module), node)
        for node in tree.body
        if isinstance(node, ast.Import | ast.ImportFrom) and getattr(node, "module", None) != "__future__"
    ]
    source = inspect.getsource(worked_solution(ex.id))
    return "\n".join(["# the worked solution (the teacher's solutions.py)", *imports, "", "", source, ex.use])


def solved_notebook(nb: nbformat.NotebookNode, chapter: int) -> nbformat.NotebookNode:
    """A copy of ``nb`` in which every blank answer (``ANSWER = None ...``) is replaced by the worked
    solution written out (:func:`solution_block`); InputError if an exercise of the chapter has no
    blank answer, TeacherFilesMissing without the teacher's files."""
    solved = copy.deepcopy(nb)
    for ex in chapter_exercises(chapter):
        blank = re.compile(rf"^{re.escape(ex.answer)} = None\b.*$", re.MULTILINE)
        for cell in solved.cells:
            if cell.cell_type == "code" and blank.search(cell.source):
                block = solution_block(ex)
                cell.source = blank.sub(lambda _m, block=block: block, cell.source, count=1)
                break
        else:
            raise InputError(f"exercise {ex.id} has no blank answer `{ex.answer} = None` in the notebook")
    return solved
