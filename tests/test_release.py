"""The student release (``python -m icubwords_lib release``): no worked solution, no hidden case, and
a course that works without them."""

from __future__ import annotations

import inspect
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest

from conftest import run_main
from icubwords_lib.base.errors import InputError
from icubwords_lib.course import exercises, grading, teacher
from icubwords_lib.course.release import MARKER, TEACHER_TAG, build_release, student_notebook

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def release(tmp_path_factory) -> Path:
    """The student release of this checkout, built once by the command line."""
    from icubwords_lib.cli.commands import main

    out = tmp_path_factory.mktemp("class") / "student-release"
    assert main(["release", "--out", str(out)]) == 0
    return out


def _library_text() -> str:
    return "\n".join(p.read_text() for p in sorted((ROOT / "icubwords_lib").rglob("*.py")))


def _distinctive(source: str, library: str) -> list[str]:
    """The lines of the teacher's code that the library does not have (the library ships anyway)."""
    lines = [line.strip() for line in source.splitlines()]
    return [
        line
        for line in lines
        if len(line) >= 20 and not line.startswith(("import ", "from ")) and line not in library
    ]


def _readable(path: Path) -> str | None:
    """What a reader of the file sees: a notebook's strings (sources, outputs), else the text; None
    for arrays and pictures."""
    data = path.read_bytes()
    try:
        text = data.decode()
    except UnicodeDecodeError:
        assert path.suffix in (".npz", ".png"), path  # nothing else is binary
        return None
    if path.suffix == ".ipynb":
        nb = json.loads(text)
        parts = []
        for cell in nb["cells"]:
            parts.append("".join(cell["source"]))
            parts += [json.dumps(out, ensure_ascii=False) for out in cell.get("outputs", [])]
            for out in cell.get("outputs", []):
                for value in out.get("data", {}).values():
                    parts.append("".join(value) if isinstance(value, list) else str(value))
                parts.append("".join(out.get("text", [])))
        return "\n".join(parts)
    return text


def test_the_release_holds_no_solution_and_no_hidden_case(release):
    files = [p for p in release.rglob("*") if p.is_file()]
    names = {p.relative_to(release).as_posix() for p in files}
    assert not any(n.startswith(("teacher/", "tests/", "benchmarks/", ".ci/")) for n in names)
    assert "docs/teaching.md" not in names and not any(
        n.endswith(("solutions.py", "hidden_cases.py")) for n in names
    )
    texts = {p.relative_to(release).as_posix(): _readable(p) for p in files}
    texts = {name: text for name, text in texts.items() if text is not None}
    assert len(texts) > 100 and all(
        f"notebooks/{p.name}" in texts for p in (ROOT / "notebooks").glob("*.ipynb")
    )
    library = _library_text()
    module = teacher.solutions()
    checked = 0
    for ex in exercises.EXERCISES:
        lines = _distinctive(inspect.getsource(getattr(module, ex.solution)), library)
        assert any(line.startswith(f"def {ex.solution}(") for line in lines), ex.id
        for line in lines:
            leaks = [name for name, text in texts.items() if line in text]
            assert not leaks, (ex.id, line, leaks)
            checked += 1
    hidden = _distinctive((teacher.DEFAULT_FOLDER / "hidden_cases.py").read_text(), library)
    assert len(hidden) > 50
    for line in hidden:
        leaks = [name for name, text in texts.items() if line in text]
        assert not leaks, (line, leaks)
    assert checked > 40


def test_the_student_notebooks_are_the_teachers_with_blank_answers(release):
    for path in sorted((ROOT / "notebooks").glob("*.ipynb")):
        mine = nbformat.read(path, as_version=4)
        theirs = nbformat.read(release / "notebooks" / path.name, as_version=4)
        assert theirs.metadata["icubwords"] == {**mine.metadata["icubwords"], "release": "student"}
        kept = [c for c in mine.cells if TEACHER_TAG not in (c.metadata.get("tags") or [])]
        assert theirs.cells == kept  # sources and outputs as they are
        code = "\n".join(c.source for c in theirs.cells if c.cell_type == "code")
        for ex in exercises.chapter_exercises(theirs.metadata["icubwords"]["chapter"]):
            assert f"\n{ex.answer} = None" in "\n" + code and f'course.check("{ex.id}"' in code
    assert (release / MARKER).is_file()
    for name in ("README.md", "pyproject.toml", "environment.txt", "figures/results.json"):
        assert (release / name).read_bytes() == (ROOT / name).read_bytes(), name


def test_the_release_is_a_course_without_the_teachers_files(release, tmp_path):
    """The release's own library, in a fresh process: it imports, has no solution, says so."""
    code = (
        "import icubwords_lib, json\n"
        "from icubwords_lib import course\n"
        "from icubwords_lib.course import teacher\n"
        "course.show_solution('3.3')\n"
        "course.show_hint('3.3', 2)\n"
        "course.check('1.3', lambda mask: 0.5)\n"
        "try:\n"
        "    teacher.solutions()\n"
        "except teacher.TeacherFilesMissing as exc:\n"
        "    print('missing:', exc)\n"
        "print(json.dumps([icubwords_lib.__file__, teacher.has_teacher_files()]))\n"
    )
    env = {k: v for k, v in os.environ.items() if k != teacher.TEACHER_ENV}
    env["PYTHONPATH"] = str(release)
    proc = subprocess.run(
        [sys.executable, "-P", "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300
    )
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.strip().splitlines()
    where, has = json.loads(lines[-1])
    assert Path(where).is_relative_to(release) and has is False
    out = proc.stdout
    assert "The worked solution to Exercise 3.3" in out and "is with your teacher" in out
    assert "Ask your teacher" in out and "not yet: case 1 of 4 (the disc" in out
    assert "missing: the worked solutions and hidden cases are with the teacher" in out
    assert "def ex3_3_drive" not in out


def test_a_teachers_cell_is_dropped_and_a_solved_notebook_is_refused():
    nb = nbformat.read(next((ROOT / "notebooks").glob("03_*.ipynb")), as_version=4)
    nb.cells.insert(
        2, nbformat.v4.new_markdown_cell("Note for the teacher", metadata={"tags": [TEACHER_TAG]})
    )
    student = student_notebook(nb, "03_x.ipynb")
    assert "Note for the teacher" not in json.dumps(student) and len(student.cells) == len(nb.cells) - 1
    with pytest.raises(InputError, match="exercise 3.1 has no blank answer `is_success = None`") as info:
        student_notebook(grading.solved_notebook(nb, 3), "03_x.ipynb")
    assert "\n" not in str(info.value)


def _small_source(tmp_path: Path, cell: str) -> Path:
    """A small teacher's copy: this library, one notebook of chapter 0 with ``cell`` added."""
    source = tmp_path / "course"
    shutil.copytree(
        ROOT / "icubwords_lib", source / "icubwords_lib", ignore=shutil.ignore_patterns("__pycache__")
    )
    for name in ("README.md", "pyproject.toml", "environment.txt"):
        shutil.copy(ROOT / name, source / name)
    (source / "figures").mkdir()
    (source / "figures" / "results.json").write_text("{}")
    (source / "docs").mkdir()
    (source / "docs" / "teaching.md").write_text("the teacher's guide")
    nb = nbformat.read(next((ROOT / "notebooks").glob("00_*.ipynb")), as_version=4)
    nb.cells.append(nbformat.v4.new_code_cell(cell))
    (source / "notebooks").mkdir()
    nbformat.write(nb, source / "notebooks" / "00_question.ipynb")
    return source


def test_a_release_that_would_hold_a_solution_is_refused(tmp_path):
    shown = exercises.solution_text("0.2")  # a teacher ran show_solution and kept its output
    source = _small_source(tmp_path, "course.show_solution('0.2')")
    nb = nbformat.read(source / "notebooks" / "00_question.ipynb", as_version=4)
    nb.cells[-1].outputs = [nbformat.v4.new_output("stream", name="stdout", text=shown)]
    nbformat.write(nb, source / "notebooks" / "00_question.ipynb")
    out = tmp_path / "release"
    with pytest.raises(
        InputError, match="the release would hold a line of the teacher's solutions.py"
    ) as info:
        build_release(out, source=source)
    assert "notebooks/00_question.ipynb; nothing was written" in str(info.value)
    assert not out.exists() and [p.name for p in tmp_path.iterdir()] == ["course"]
    # without the leak, the small copy is released, and its teacher's guide is left out
    nb.cells[-1].outputs = []
    nbformat.write(nb, source / "notebooks" / "00_question.ipynb")
    made = build_release(out, source=source)
    assert made.notebooks == ("00_question.ipynb",) and not (out / "docs" / "teaching.md").exists()


def test_bad_release_folders_are_one_line(release, tmp_path, capsys):
    other = tmp_path / "other"
    other.mkdir()
    (other / "mine.txt").write_text("mine")
    for args, fragment in [
        (["--out", str(release)], "holds a student release already; give --force"),
        (["--out", str(other)], "not empty and not a student release"),
        (["--out", str(ROOT / "notebooks" / "release")], "overlaps the teacher's copy"),
        (["--out", str(tmp_path / "r"), "--source", str(tmp_path)], "has no folder notebooks/"),
        (["--out", str(other / "mine.txt")], "is a file; give a folder"),
    ]:
        status, err = run_main(capsys, ["release", *args])
        assert status == 2 and len(err) == 1 and fragment in err[0], (args, err)
    assert [p.name for p in other.iterdir()] == ["mine.txt"] and not (ROOT / "notebooks" / "release").exists()
    before = (release / MARKER).stat().st_mtime_ns
    status, err = run_main(capsys, ["release", "--out", str(release), "--force"])
    assert status == 0 and (release / MARKER).stat().st_mtime_ns != before
    assert not [p for p in release.parent.iterdir() if p.name.startswith(".")]
