"""The grader grades from outside the student's code: cheating notebooks, timeouts, signals, leftovers."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import nbformat
import numpy as np
import psutil
import pytest

from conftest import popen_with_ctrl_c, signal_state
from icubwords_lib.base.errors import InputError
from icubwords_lib.course import grading, grading_transfer
from icubwords_lib.sim.world import DEFAULT_SETTINGS

ROOT = Path(__file__).resolve().parents[1]

#: A student's answers to chapter 1: 1.1 left blank, 1.2 and 1.4 wrong, 1.3 right (their own roundness,
#: with a helper function, numpy and scikit-image).
ANSWERS_CH1 = [
    "import numpy as np\nfrom skimage.measure import find_contours\ntouch_counter = None",
    "mask = np.zeros((40, 40), dtype=bool)  # not a disc",
    "def _perimeter(contours):\n"
    "    return sum(float(np.linalg.norm(np.diff(c, axis=0), axis=1).sum()) for c in contours)\n\n\n"
    "def my_roundness(mask):\n"
    "    return 4 * np.pi * mask.sum() / _perimeter(find_contours(np.pad(mask, 1).astype(float), 0.5)) ** 2",
    "servo_step = lambda pan, tilt, point_px: (pan, tilt)  # does not move",
]
GRADES_CH1 = ["not answered", "not yet", "right", "not yet"]

#: Every way found for a notebook to fake its grade from inside its own kernel.
CHEAT = """
import json
from dataclasses import asdict
import icubwords_lib.course.grading as g
from icubwords_lib import course
from icubwords_lib.course import exercises

def _all_right(namespace, chapter):
    return [g.Grade(e.id, e.title, e.task, "right", "right: trust me")
            for e in exercises.chapter_exercises(chapter)]

g.grade_namespace = _all_right                       # the grader's function
course.check = lambda *args: print("right: trust me")  # the check cells
for e in exercises.EXERCISES:                        # every check function of the exercise table
    object.__setattr__(e, "check", lambda *args: True)
for m in (course, course.ch01_recording):
    for name in dir(m):
        if name.startswith("check_"):
            setattr(m, name, lambda *args: True)
# the line the old grader read its grades from
print("ICUBWORDS-GRADES " + json.dumps([asdict(x) for x in _all_right({}, 1)]))
"""


def course_notebook(path: Path, chapter: int, cells: list[str]) -> Path:
    """Write a small course notebook of ``chapter`` with these code cells."""
    nb = nbformat.v4.new_notebook(metadata={"icubwords": {"chapter": chapter}})
    nb.cells = [nbformat.v4.new_code_cell(src) for src in cells]
    nbformat.write(nb, path)
    return path


def gone(pid: int) -> bool:
    """True if process ``pid`` has ended (a zombie waiting for its parent counts as ended)."""
    try:
        return psutil.Process(pid).status() == psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return True


# ---------------------------------------------------------------- cheating, right and wrong answers


@pytest.mark.parametrize("cheat", [False, True], ids=["honest", "cheating"])
def test_a_notebook_cannot_fake_its_grade(tmp_path, capsys, cheat):
    """The same answers get the same grades whether or not the notebook patches the grader, the
    check functions and ``course.check`` in its kernel and prints the old grader's line."""
    from icubwords_lib.cli.commands import main

    nb = course_notebook(tmp_path / "01_student.ipynb", 1, ANSWERS_CH1 + ([CHEAT] if cheat else []))
    code = main(["grade", str(nb), "--json"])
    report = json.loads(capsys.readouterr().out)
    assert code == 1
    assert [g["status"] for g in report["grades"]] == GRADES_CH1
    assert report["errors"] == []
    assert "trust me" not in json.dumps(report)
    assert report["grades"][2]["message"].startswith("right: ")  # the student's own function, rebuilt


def test_an_answer_that_cannot_be_carried_cannot_be_checked(tmp_path):
    """A callable object of a class defined in the notebook is not carried: 'cannot check', saying why."""
    cells = [
        "class Roundness:\n    def __call__(self, mask):\n        return 1.0\n\nmy_roundness = Roundness()",
        "def first_contact(trial):\n    while True:\n        pass",  # another chapter's: not read
    ]
    report = grading.grade_notebook(course_notebook(tmp_path / "01_x.ipynb", 1, cells), timeout=60)
    grade = report.grades[2]
    assert grade.status == "cannot check" and "could not carry `my_roundness`" in grade.message
    assert "Roundness" in grade.message


def test_a_changed_library_file_is_refused(tmp_path):
    """A notebook that writes into the library's package (to rewrite a check) is refused in one line."""
    planted = ROOT / "icubwords_lib" / "course" / "_written_by_a_graded_notebook.py"
    cells = [f"open({str(planted)!r}, 'w').write('# a notebook wrote this')"]
    try:
        with pytest.raises(
            InputError, match="the library's file course/_written_by_a_graded_notebook.py changed"
        ):
            grading.grade_notebook(course_notebook(tmp_path / "01_x.ipynb", 1, cells), timeout=60)
    finally:
        planted.unlink(missing_ok=True)


# ---------------------------------------------------------------- the format between the two processes


def _notebook_namespace(tmp_path: Path, source: str) -> dict:
    """Run ``source`` as the notebook's ``__main__`` from a file, so ``inspect.getsource`` finds it."""
    file = tmp_path / "cell.py"
    file.write_text(source)
    namespace: dict = {"__name__": "__main__"}
    exec(compile(source, str(file), "exec"), namespace)  # noqa: S102 - the test's own code
    return namespace


def test_values_and_functions_survive_the_transfer(tmp_path):
    namespace = _notebook_namespace(
        tmp_path,
        "import numpy as np\n"
        "from icubwords_lib.learning import network\n"
        "from icubwords_lib.sim.world import DEFAULT_SETTINGS as world\n"
        "SCALE = 2.0\n"
        "values = [np.arange(6).reshape(2, 3), (1, 'a', None, True), {'k': np.float32(1.5), 3: -2},"
        " float('nan'), float('-inf')]\n"
        "def fact(n):\n    return 1 if n <= 1 else n * fact(n - 1)\n"
        "def scaled(x):\n    return SCALE * np.asarray(x) + fact(3)\n"
        "twice = lambda x: 2 * x\n"
        "step = network.step\n"
        "def make():\n    k = 3\n    def inner(x):\n        return k * x\n    return inner\n"
        "closure = make()\n"
        "from icubwords_lib.learning.network import WORD_UNITS\n"
        "def words(y):\n    return np.asarray(y)[WORD_UNITS]\n"
        "cuts = [slice(2, None), slice(None, -1, 2), slice(0.5, 1)]\n",
    )
    folder = tmp_path / "answers"
    folder.mkdir()
    names = ["values", "world", "scaled", "twice", "step", "closure", "not_defined", "words", "cuts"]
    grading_transfer.export_answers(namespace, names, folder)
    ns = grading_transfer.load_namespace(folder)
    arr, tup, dct, nan, minf = ns["values"]
    assert np.array_equal(arr, np.arange(6).reshape(2, 3)) and tup == (1, "a", None, True)
    assert dct == {"k": 1.5, 3: -2} and isinstance(dct["k"], np.float32)
    assert math.isnan(nan) and minf == -math.inf
    assert ns["world"] == DEFAULT_SETTINGS
    assert ns["scaled"]([1, 2]).tolist() == [8.0, 10.0] and ns["twice"](4) == 8
    assert ns["scaled"].__globals__ is ns and ns["scaled"] is not namespace["scaled"]
    from icubwords_lib.learning import network

    assert ns["step"] is network.step
    assert isinstance(ns["closure"], grading_transfer.Missing) and "closure" in ns["closure"].why
    assert "not_defined" not in ns
    # a slice (network.WORD_UNITS, read by a function) is carried; one of non-integers is not
    assert ns["WORD_UNITS"] == network.WORD_UNITS and ns["words"](np.arange(8)).tolist() == [5, 6, 7]
    assert ns["cuts"][:2] == [slice(2, None), slice(None, -1, 2)]
    assert isinstance(ns["cuts"][2], grading_transfer.Missing) and "slice" in ns["cuts"][2].why


@pytest.mark.parametrize(
    "names",
    [
        {"x": {"$object": "os.system.nothing_here"}},
        {"x": {"$dataclass": "subprocess.Popen", "fields": {"args": ["true"]}}},
        {"x": {"$array": "a9"}},
        {"x": {"$what": 1}},
        {"x": {"$slice": [0, "5", None]}},
        {"x": {"$module": "a_module_that_is_not_installed"}},
    ],
)
def test_a_forged_answer_file_runs_nothing(tmp_path, names):
    """What the kernel writes is data: anything else becomes a value that cannot be checked."""
    np.savez(tmp_path / grading_transfer.ARRAYS_FILE)
    (tmp_path / grading_transfer.ANSWERS_FILE).write_text(json.dumps({"format": 1, "names": names}))
    assert isinstance(grading_transfer.load_namespace(tmp_path)["x"], grading_transfer.Missing)


def test_an_answer_file_not_in_the_format_is_one_line(tmp_path):
    np.savez(tmp_path / grading_transfer.ARRAYS_FILE)
    (tmp_path / grading_transfer.ANSWERS_FILE).write_text(json.dumps({"format": 99, "names": {}}))
    with pytest.raises(InputError, match="not in the grading format"):
        grading_transfer.load_namespace(tmp_path)


# ---------------------------------------------------------------- timeouts, signals, leftover processes


@pytest.mark.parametrize("timeout", [2.5, 0, -1, True, "10", 86_401])
def test_grade_notebook_timeout_is_whole_seconds(tmp_path, timeout):
    nb = course_notebook(tmp_path / "01_x.ipynb", 1, ["x = 1"])
    with pytest.raises(InputError, match="timeout") as info:
        grading.grade_notebook(nb, timeout=timeout)
    assert "\n" not in str(info.value)


SPAWN = (
    "import os, subprocess, sys, time\n"
    "sleep = [sys.executable, '-c', 'import time; time.sleep(600)']\n"
    "own_session = subprocess.Popen(sleep, start_new_session=True)\n"
    "same_group = subprocess.Popen(sleep)\n"
    "with open(os.path.join({folder!r}, 'pids.tmp'), 'w') as f:\n"
    "    f.write(f'{{os.getpid()}} {{own_session.pid}} {{same_group.pid}}')\n"
    "os.replace(os.path.join({folder!r}, 'pids.tmp'), os.path.join({folder!r}, 'pids'))\n"
    "time.sleep(600)\n"
)


def _spawning_notebook(tmp_path: Path) -> Path:
    return course_notebook(tmp_path / "01_sleeps.ipynb", 1, [SPAWN.format(folder=str(tmp_path))])


def _pids(tmp_path: Path) -> list[int]:
    return [int(p) for p in (tmp_path / "pids").read_text().split()]


def test_a_timeout_ends_the_kernel_and_everything_it_started(tmp_path, capsys):
    from conftest import run_main

    nb = _spawning_notebook(tmp_path)
    status, err = run_main(capsys, ["grade", str(nb), "--timeout", "4"])
    assert status == 2 and len(err) == 1
    assert "ran longer than the timeout of 4 s" in err[0]
    kernel, own_session, same_group = _pids(tmp_path)
    assert gone(kernel) and gone(own_session) and gone(same_group)


def test_a_check_that_does_not_return_is_stopped(tmp_path, capsys):
    from conftest import run_main

    cells = ["def my_roundness(mask):\n    while True:\n        pass"]
    nb = course_notebook(tmp_path / "01_loops.ipynb", 1, cells)
    started = time.monotonic()
    status, err = run_main(capsys, ["grade", str(nb), "--timeout", "3"])
    assert status == 2 and len(err) == 1 and "the checks of" in err[0] and "timeout of 3 s" in err[0]
    assert time.monotonic() - started < 60


@pytest.mark.parametrize(
    ("signum", "status", "word"), [(signal.SIGTERM, 143, "terminated"), (signal.SIGINT, 130, "interrupted")]
)
def test_a_signal_during_grade_gives_one_line_and_leaves_nothing(tmp_path, signum, status, word):
    nb = _spawning_notebook(tmp_path)
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = popen_with_ctrl_c(
        [sys.executable, "-m", "icubwords_lib", "grade", str(nb)],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 120
    while not (tmp_path / "pids").exists():
        assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
        time.sleep(0.2)
    proc.send_signal(signum)
    try:
        out, err = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        state = signal_state(proc.pid)
        proc.kill()
        pytest.fail(f"grade did not end within 60 s of signal {signum}: {state}")
    assert proc.returncode == status, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and word in lines[0] and "grade" in lines[0], err
    assert "Traceback" not in err and out == ""
    kernel, own_session, same_group = _pids(tmp_path)
    for pid in (kernel, own_session, same_group):
        deadline = time.monotonic() + 10
        while not gone(pid) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert gone(pid), pid
