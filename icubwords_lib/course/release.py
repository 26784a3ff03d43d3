"""The student release: the course as students get it, made from the teacher's copy by one command.

``python -m icubwords_lib release --out DIR`` (:mod:`icubwords_lib.cli.release`) writes into ``DIR``
what a student needs to install and follow the course, and nothing of the teacher's:

* ``notebooks/``: the student version of each course notebook (:func:`student_notebook`): the
  cells tagged :data:`TEACHER_TAG` removed, every exercise's blank answer and check cell present;
* ``icubwords_lib/`` (the library, which holds no solution), ``figures/`` (the committed results
  the notebooks read), ``docs/`` without :data:`LEFT_OUT` (the teacher's guide), and
  ``README.md``, ``pyproject.toml``, ``environment.txt`` (``pip install -r environment.txt``
  installs the release's own library);
* never the teacher's folder (the worked solutions and the hidden cases,
  :mod:`icubwords_lib.course.teacher`), the tests (they use the solutions) or the benchmarks.

Before the release is moved into place, every file written is searched for the teacher's files:
each line of ``solutions.py`` and ``hidden_cases.py`` that is not also in the library
(:func:`teacher_fingerprints`: the library ships anyway, and a solution shares a few plain lines
with it, such as ``return out``). A release that would hold one is refused, naming the file and the
line, and nothing is written. The release is built in a temporary folder beside ``DIR`` and renamed
onto it; ``--force`` replaces an earlier release (a folder with the :data:`MARKER` file) and no other
folder.
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from icubwords_lib.base.checkout import CHECKOUT, LIBRARY
from icubwords_lib.base.errors import InputError
from icubwords_lib.base.fileio import LOCK_NAME, read_notebook, save_notebook, save_text
from icubwords_lib.course import teacher
from icubwords_lib.course.exercises import chapter_exercises

#: The project's checkout that a release is made from by default: the folder above the library.
PROJECT = CHECKOUT
#: Files of the project copied as they are.
COPIED_FILES: tuple[str, ...] = ("README.md", "pyproject.toml", "environment.txt")
#: Folders of the project copied as they are (less :data:`LEFT_OUT` and caches).
COPIED_FOLDERS: tuple[str, ...] = ("icubwords_lib", "figures", "docs")
#: The folder of the course notebooks: each is written in its student version.
NOTEBOOKS = "notebooks"
#: Files of the copied folders that are the teacher's only.
LEFT_OUT: tuple[str, ...] = ("docs/teaching.md",)
#: Names never copied: caches, checkpoints and writer locks.
SKIPPED_NAMES: frozenset[str] = frozenset({"__pycache__", ".ipynb_checkpoints", LOCK_NAME})
#: A notebook cell with this tag is the teacher's only (notes, a worked answer): the release drops it.
TEACHER_TAG = "teacher"
#: The file that marks a folder as a student release (``--force`` replaces only such a folder).
MARKER = ".icubwords-student-release"
#: Lines of the teacher's files shorter than this are too plain to tell a leak (``return out``).
MIN_FINGERPRINT = 20


@dataclass(frozen=True)
class Release:
    """What :func:`build_release` wrote."""

    #: the release's folder
    out: Path
    #: the student notebooks, by file name
    notebooks: tuple[str, ...]
    #: how many files were written in all
    files: int
    #: how many lines of the teacher's files every file was searched for
    fingerprints: int

    def summary(self) -> str:
        """One paragraph for the command line."""
        return (
            f"student release written to {self.out}: {len(self.notebooks)} notebooks "
            f"({', '.join(self.notebooks)}), {self.files} files in all (the library, figures/, "
            f"docs/ without {', '.join(LEFT_OUT)}); searched for {self.fingerprints} lines of the "
            "teacher's solutions and hidden cases: none found"
        )


def _library_text(library: Path) -> str:
    """The text of every ``.py`` file of the library, one after the other."""
    paths = sorted(p for p in library.rglob("*.py") if not SKIPPED_NAMES.intersection(p.parts))
    return "\n".join(p.read_text() for p in paths)


def teacher_fingerprints(library: Path = LIBRARY) -> list[tuple[str, str]]:
    """(file, line): each stripped line of the teacher's ``solutions.py`` and ``hidden_cases.py`` of at
    least :data:`MIN_FINGERPRINT` characters, not an import, that no ``.py`` file of ``library``
    contains. A release holding one holds the teacher's code. TeacherFilesMissing without the
    teacher's files."""
    solutions = Path(teacher.solutions().__file__)
    hidden = teacher.hidden_cases_module()
    files = [solutions] + ([] if hidden is None else [Path(hidden.__file__)])
    known = _library_text(library)
    found: list[tuple[str, str]] = []
    for path in files:
        for line in path.read_text().splitlines():
            line = line.strip()
            plain = len(line) < MIN_FINGERPRINT or line.startswith(("import ", "from "))
            if not plain and line not in known and (path.name, line) not in found:
                found.append((path.name, line))
    return found


def searchable_text(path: Path) -> str | None:
    """The text of a file as a reader sees it: a notebook's cell sources and outputs (its JSON
    strings, unescaped), another file's text; None for a file that is not text (a picture, arrays)."""
    import json

    try:
        text = path.read_text()
    except UnicodeDecodeError:
        return None
    if path.suffix != ".ipynb":
        return text
    strings: list[str] = []
    todo: list[object] = [json.loads(text)]
    while todo:
        item = todo.pop()
        if isinstance(item, str):
            strings.append(item)
        elif isinstance(item, list):
            todo.extend(item)
        elif isinstance(item, dict):
            todo.extend(item.values())
    return "\n".join(strings)


def student_notebook(nb: object, name: str) -> object:
    """The student version of a course notebook: the cells tagged :data:`TEACHER_TAG` removed, the
    metadata ``icubwords.release`` set to ``"student"``. InputError when an exercise of the notebook's
    chapter has no blank answer (``ANSWER = None``) or no check cell left: a solved or broken
    teacher's copy is not released."""
    import copy

    from icubwords_lib.course.grading import notebook_chapter

    out = copy.deepcopy(nb)
    chapter = notebook_chapter(out, Path(name))
    out.cells = [c for c in out.cells if TEACHER_TAG not in (c.metadata.get("tags") or [])]
    code = "\n".join(c.source for c in out.cells if c.cell_type == "code")
    for ex in chapter_exercises(chapter):
        if not re.search(rf"^{re.escape(ex.answer)} = None\b", code, re.MULTILINE):
            raise InputError(
                f"{name}: exercise {ex.id} has no blank answer `{ex.answer} = None` (a solved copy?); "
                "a student release needs the blank"
            )
        if f'course.check("{ex.id}"' not in code:
            raise InputError(f'{name}: exercise {ex.id} has no check cell `course.check("{ex.id}", ...)`')
    out.metadata.setdefault("icubwords", {})["release"] = "student"
    return out


def _copied(source: Path) -> Iterator[tuple[Path, str]]:
    """(file, its path in the release) for every file copied as it is."""
    for name in COPIED_FILES:
        path = source / name
        if not path.is_file():
            raise InputError(f"{source} has no {name}: give the project's checkout (--source)")
        yield path, name
    for folder in COPIED_FOLDERS:
        root = source / folder
        if not root.is_dir():
            raise InputError(f"{source} has no folder {folder}/: give the project's checkout (--source)")
        for path in sorted(root.rglob("*")):
            rel = path.relative_to(source).as_posix()
            if path.is_file() and rel not in LEFT_OUT and not SKIPPED_NAMES.intersection(path.parts):
                if path.suffix != ".pyc":
                    yield path, rel


def _leak(path: Path, fingerprints: list[tuple[str, str]]) -> str | None:
    """The first line of the teacher's files that ``path`` holds, as one line of text, or None."""
    text = searchable_text(path)
    for file, line in fingerprints if text is not None else ():
        if line in text:
            return f"a line of the teacher's {file}: {line[:80]!r}"
    return None


def _check_out(out: Path, source: Path) -> None:
    """Refuse an output folder that is the checkout, holds it, or lies in a folder the release copies."""
    out_r, source_r = out.resolve(), source.resolve()
    inside = [source_r / name for name in (*COPIED_FOLDERS, NOTEBOOKS)]
    if out_r == source_r or source_r.is_relative_to(out_r) or any(out_r.is_relative_to(p) for p in inside):
        raise InputError(
            f"--out {str(out)!r} overlaps the teacher's copy {source_r} (or a folder the release copies); "
            "give a folder outside it, e.g. ../student-release"
        )
    folder = teacher.teacher_folder()
    if folder is not None and out_r.is_relative_to(folder.resolve()):
        raise InputError(f"--out {str(out)!r} is inside the teacher's folder {folder}; give another folder")


def _replaceable(out: Path, force: bool) -> bool:
    """True when ``out`` exists and may be replaced; InputError when it may not."""
    if not out.exists():
        return False
    if not out.is_dir():
        raise InputError(f"--out {str(out)!r} is a file; give a folder")
    if not any(out.iterdir()):
        return True
    if not (out / MARKER).is_file():
        raise InputError(
            f"--out {str(out)!r} is a folder that is not empty and not a student release; give another"
        )
    if not force:
        raise InputError(f"--out {str(out)!r} holds a student release already; give --force to replace it")
    return True


def build_release(
    out: str | os.PathLike[str], source: str | os.PathLike[str] = PROJECT, force: bool = False
) -> Release:
    """Write the student release of the teacher's copy ``source`` into ``out`` (see the module's
    docstring); InputError, with nothing written, for a bad folder, a notebook that is not releasable
    or a release that would hold a line of the teacher's files."""
    out, source = Path(out), Path(source)
    if not (source / NOTEBOOKS).is_dir():
        raise InputError(f"{source} has no folder {NOTEBOOKS}/: give the project's checkout (--source)")
    _check_out(out, source)
    replace = _replaceable(out, force)
    fingerprints = teacher_fingerprints(source / "icubwords_lib")
    notebooks = sorted(p for p in (source / NOTEBOOKS).glob("*.ipynb") if re.match(r"\d+_", p.name))
    if not notebooks:
        raise InputError(f"{source / NOTEBOOKS} holds no course notebook (NN_name.ipynb)")
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.tmp-"))
    try:
        count = 0
        for path, rel in _copied(source):
            target = tmp / rel
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(path, target)
            count += 1
        (tmp / NOTEBOOKS).mkdir()
        for path in notebooks:
            save_notebook(tmp / NOTEBOOKS / path.name, student_notebook(read_notebook(path), path.name))
            count += 1
        save_text(
            tmp / MARKER, "a student release of the icubwords course (python -m icubwords_lib release)\n"
        )
        for path in sorted(tmp.rglob("*")):
            problem = path.is_file() and _leak(path, fingerprints)
            if problem:
                raise InputError(
                    f"the release would hold {problem} in {path.relative_to(tmp)}; nothing was written"
                )
        _move_into_place(tmp, out, replace)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return Release(out, tuple(p.name for p in notebooks), count, len(fingerprints))


def _move_into_place(tmp: Path, out: Path, replace: bool) -> None:
    """Rename the finished release ``tmp`` onto ``out`` (an earlier release is moved aside first and
    removed once the new one is in place)."""
    os.chmod(tmp, 0o777 & ~_umask())  # mkdtemp makes the folder private
    if not replace:
        os.rename(tmp, out)
        return
    old = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.old-"))
    os.rename(out, old / out.name)
    try:
        os.rename(tmp, out)
    except BaseException:
        os.rename(old / out.name, out)
        raise
    finally:
        with contextlib.suppress(OSError):
            shutil.rmtree(old)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
