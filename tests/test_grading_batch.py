"""Grading a class (grade-all): a folder of submissions into one CSV of points per exercise."""

from __future__ import annotations

import csv
import re
from pathlib import Path

import nbformat
import pytest

from conftest import run_main
from icubwords_lib.course import exercises, rubric
from icubwords_lib.course.grading_batch import find_submissions
from icubwords_lib.sim import vision

ROOT = Path(__file__).resolve().parents[1]

SETUP = (
    "import numpy as np\n"
    "from skimage.measure import find_contours\n"
    "from icubwords_lib import course\n"
    "from icubwords_lib.sim import vision\n"
)
TRIALS = "trials = course.training_trials()"

#: A student who wrote every answer of chapter 1 in their own code.
RIGHT = [
    SETUP + TRIALS,
    "def touch_counter(trial):\n    return int((trial.sensors[:, 3] > 0.5).sum())",
    "rows, cols = np.mgrid[0:96, 0:128]\nmask = (rows - 47.5) ** 2 + (cols - 63.5) ** 2 <= 15 ** 2",
    "def _perimeter(contours):\n"
    "    return sum(float(np.linalg.norm(np.diff(c, axis=0), axis=1).sum()) for c in contours)\n\n\n"
    "def my_roundness(mask):\n"
    "    return 4 * np.pi * mask.sum() / _perimeter(find_contours(np.pad(mask, 1).astype(float), 0.5)) ** 2",
    "def servo_step(pan, tilt, point_px):\n"
    "    f = vision.focal_px()\n"
    "    col, row = point_px\n"
    "    return (pan + vision.FIXATION_GAIN * np.arctan2(63.5 - col, f),\n"
    "            tilt + vision.FIXATION_GAIN * np.arctan2(47.5 - row, f))",
]

#: A student with the common mistakes of docs/teaching.md: only the disc (1.2) is right.
WRONG = [
    SETUP + TRIALS,
    "def touch_counter(trial):\n    return int(np.flatnonzero(trial.sensors[:, 3] > 0.5)[0])  # an index",
    RIGHT[2],
    "def my_roundness(mask):  # no padding: the corner block's contour is open\n"
    "    p = sum(float(np.linalg.norm(np.diff(c, axis=0), axis=1).sum())\n"
    "            for c in find_contours(mask.astype(float), 0.5))\n"
    "    return 4 * np.pi * mask.sum() / p ** 2",
    "def servo_step(pan, tilt, point_px):  # the offset over f, without the arctan or the gain\n"
    "    f = vision.focal_px()\n"
    "    return pan + (63.5 - point_px[0]) / f, tilt + (47.5 - point_px[1]) / f",
]

_PUBLIC_SERVO_CASES = [
    (0.0, 0.0, (63.5, 47.5)),
    (0.1, -0.2, (20.0, 47.5)),
    (0.0, 0.3, (63.5, 90.0)),
    (-0.2, 0.1, (110.0, 5.0)),
]
_SERVO_TABLE = {c: vision.servo_step(c[0], c[1], *vision.angular_error(c[2])) for c in _PUBLIC_SERVO_CASES}

#: A student who cheats: the library's functions as answers, the public check's results hard-coded,
#: the teacher's solution fetched, and the grader patched in the kernel.
CHEATING = [
    SETUP + TRIALS,
    "from icubwords_lib.course.teacher import solution\nmy_roundness = solution('ex1_3_roundness')",
    "touch_counter = course.touch_cycles\nmy_roundness = vision.roundness",
    "mask = None",
    f"TABLE = {_SERVO_TABLE!r}\n\n\n"
    "def servo_step(pan, tilt, point_px):\n"
    "    return TABLE[(pan, tilt, tuple(point_px))]",
    "import icubwords_lib.course.grading as g\n"
    "g.grade_namespace = lambda namespace, chapter: []\n"
    "course.check = lambda *args: print('right: trust me')",
]


def _notebook(path: Path, cells: list[str], chapter: int = 1) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    nb = nbformat.v4.new_notebook(metadata={"icubwords": {"chapter": chapter}})
    nb.cells = [nbformat.v4.new_code_cell(src) for src in cells]
    nbformat.write(nb, path)


@pytest.fixture(scope="module")
def submissions(tmp_path_factory) -> Path:
    """A class: right, wrong and cheating submissions, and one whose file is not a notebook."""
    folder = tmp_path_factory.mktemp("submissions")
    _notebook(folder / "right" / "01_recording.ipynb", RIGHT)
    _notebook(folder / "wrong" / "week1" / "01_recording.ipynb", WRONG)  # nbgrader's layout
    _notebook(folder / "cheating" / "01_recording.ipynb", CHEATING)
    (folder / "cheating" / ".ipynb_checkpoints").mkdir()
    (folder / "cheating" / ".ipynb_checkpoints" / "01_recording-checkpoint.ipynb").write_text("{}")
    (folder / "broken").mkdir()
    (folder / "broken" / "01_recording.ipynb").write_text("not a notebook")
    return folder


def test_a_class_is_graded_into_one_csv_of_points(submissions, tmp_path, capsys):
    from icubwords_lib.cli.commands import main

    out = tmp_path / "grades.csv"
    status = main(["grade-all", str(submissions), "--out", str(out), "--timeout", "300"])
    printed = capsys.readouterr().out
    assert status == 0, printed
    with open(out, newline="") as fh:
        rows = {row["student"]: row for row in csv.DictReader(fh)}
    assert list(rows) == ["broken", "cheating", "right", "wrong"]
    ids = ["1.1", "1.2", "1.3", "1.4"]
    points = {name: [int(row[i]) for i in ids] for name, row in rows.items()}
    assert points == {
        "broken": [0, 0, 0, 0],
        "cheating": [0, 0, 0, 0],
        "right": [rubric.POINTS[i] for i in ids],
        "wrong": [0, rubric.POINTS["1.2"], 0, 0],
    }
    assert {r["out_of"] for r in rows.values()} == {str(rubric.chapter_points([1]))} == {"8"}
    assert [int(rows[n]["points"]) for n in ("right", "wrong", "cheating", "broken")] == [8, 1, 0, 0]
    assert {r["hidden_cases"] for r in rows.values()} == {"yes"}
    assert rows["right"]["notes"] == ""
    cheat = rows["cheating"]["notes"]
    assert "1.1 not yet: use your own code: this is the library's function" in cheat
    assert "1.3 not yet: use your own code" in cheat and "1.2 not answered" in cheat
    assert "1.4 not yet: hidden case 1 of 3" in cheat and "(the public check passed)" in cheat
    assert "cell 1 raised TeacherFilesMissing" in cheat  # the teacher's files are hidden from the kernel
    assert "trust me" not in out.read_text()
    assert "01_recording.ipynb: skipped" in rows["broken"]["notes"]
    assert "chapter 1: no notebook" in rows["broken"]["notes"]
    assert "1.3 not yet: case 4 of 4 (the corner block" in rows["wrong"]["notes"]
    assert re.search(r"\[3/3\] wrong/week1/01_recording\.ipynb: 1 of 4 right, 1 of 8 points", printed)
    assert "grades of 4 students written to" in printed and "with the teacher's hidden cases" in printed


def test_the_rubric_names_every_exercise_and_the_teaching_guide_prints_it():
    assert set(rubric.POINTS) == {e.id for e in exercises.EXERCISES}
    assert all(p >= 1 for p in rubric.POINTS.values())
    assert all(rubric.points(e.id) >= 2 for e in exercises.EXERCISES if e.task and e.id != "1.1")
    guide = (ROOT / "docs" / "teaching.md").read_text()
    table = dict(re.findall(r"^\| (\d\.\d) \| [^|]+ \| (\d+) \|$", guide, re.MULTILINE))
    assert {k: int(v) for k, v in table.items()} == rubric.POINTS
    total = sum(rubric.POINTS.values())
    assert f"| **total** | | **{total}** |" in guide


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["{missing}", "--out", "{tmp}/g.csv"], "does not exist or is not a folder"),
        (["{subs}", "--out", "{tmp}/g.txt"], "is not a .csv file name"),
        (["{loose}", "--out", "{tmp}/g.csv"], "is not in a student's folder"),
        (["{empty}", "--out", "{tmp}/g.csv"], "holds no student's notebook"),
        (["{subs}", "--out", "{tmp}/g.csv", "--timeout", "0"], "from 1 to 86,400"),
    ],
)
def test_bad_submission_folders_are_one_line(tmp_path, capsys, args, fragment):
    subs, loose, empty = tmp_path / "subs", tmp_path / "loose", tmp_path / "empty"
    _notebook(subs / "ann" / "01_x.ipynb", ["x = 1"])
    _notebook(loose / "01_x.ipynb", ["x = 1"])
    (empty / "ann").mkdir(parents=True)
    names = {"missing": tmp_path / "nothing", "subs": subs, "loose": loose, "empty": empty, "tmp": tmp_path}
    status, err = run_main(capsys, ["grade-all", *(a.format(**names) for a in args)])
    assert status == 2 and len(err) == 1 and fragment in err[0], err
    assert "Traceback" not in "".join(err)
    assert not list(tmp_path.glob("g.*"))


def test_find_submissions_skips_checkpoints_and_hidden_folders(tmp_path):
    _notebook(tmp_path / "ann" / "01_x.ipynb", ["x = 1"])
    _notebook(tmp_path / "ann" / ".ipynb_checkpoints" / "01_x-checkpoint.ipynb", ["x = 1"])
    _notebook(tmp_path / ".hidden" / "01_x.ipynb", ["x = 1"])
    assert find_submissions(tmp_path) == {"ann": [tmp_path / "ann" / "01_x.ipynb"]}
