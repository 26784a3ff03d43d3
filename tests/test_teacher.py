"""The teacher's files (teacher/): worked solutions and hidden cases outside the library; a student's copy."""

from __future__ import annotations

import numpy as np
import pytest
from factories import make_cue_runs

from icubwords_lib import course
from icubwords_lib.base.errors import InputError
from icubwords_lib.base.fileio import read_notebook
from icubwords_lib.course import exercises, grading, teacher
from icubwords_lib.experiments import analysis
from icubwords_lib.experiments.open_loop import open_loop_trial, word_success
from icubwords_lib.learning import bptt, network
from icubwords_lib.learning.training import synthetic_training_set
from icubwords_lib.sim import vision
from icubwords_lib.sim.objects import TRAINING_OBJECTS
from icubwords_lib.sim.world import DEFAULT_SETTINGS

solutions = teacher.solutions()


@pytest.fixture(scope="module")
def context(trials):
    """Notebook variables the checks read, as in the notebooks."""
    params = network.init_params(np.random.default_rng(0), scale=1.0)
    return {
        "trials": [trials[name] for name in TRAINING_OBJECTS],
        "training_set": synthetic_training_set(),
        "params": params,
        "world": DEFAULT_SETTINGS,
        "with_roundness": analysis.word_runs(params, roundness_input=True),
        "rates": {"ling": [1.0, 0.9, 1.0], "noling": [0.4, 0.3, 0.5], "position": [0.2, 0.6, 0.3]},
        "cue_runs": make_cue_runs(),
    }


@pytest.fixture
def student_copy(monkeypatch):
    """This process as a student's copy: no teacher's folder."""
    monkeypatch.setenv(teacher.TEACHER_ENV, "")


def _drive_by_the_library(params, world, word):
    """The library's control loop with the drive signature (World instances are reset by both)."""
    return open_loop_trial(params, world.spec, word=word, settings=world.settings).outputs


#: The library's own function for each exercise with hidden cases: the worked solution, the reference
#: of the hidden cases, must agree with it on every case (so a student matching the library is right).
LIBRARY = {
    "0.1": lambda trial: float(trial.displacement[-1]),
    "0.2": lambda trial: trial.first_contact_s,
    "1.1": course.touch_cycles,
    "1.3": vision.roundness,
    "1.4": lambda pan, tilt, point: vision.servo_step(pan, tilt, *vision.angular_error(point)),
    "2.1": course.ch02_network.weight_count,
    "2.2": network.step,
    "2.5": bptt.hidden_net_input_gradient,
    "3.1": word_success,
    "3.2": lambda rates: course.lowest_condition(rates)[0],
    "3.3": _drive_by_the_library,
    "4.1": course.label_shares,
    "4.2": lambda run: run.label_track,
    "4.3": course.named_before_contact_count,
    "5.1": course.zero_unit,
    "5.2": course.relabel,
}


def test_the_solutions_live_outside_the_library():
    import icubwords_lib

    assert not (teacher.DEFAULT_FOLDER.parent / "icubwords_lib" / "solutions.py").exists()
    assert teacher.DEFAULT_FOLDER.name == "teacher" and (teacher.DEFAULT_FOLDER / "solutions.py").is_file()
    assert not hasattr(icubwords_lib, "solutions")
    assert teacher.has_teacher_files()
    for ex in exercises.EXERCISES:
        assert callable(getattr(solutions, ex.solution)), ex.id
        assert exercises.worked_solution(ex.id) is getattr(solutions, ex.solution)


def test_every_hidden_case_agrees_with_the_solution_and_the_library(context):
    module = teacher.hidden_cases_module()
    assert set(module.HIDDEN_CASES) == {e.id for e in exercises.EXERCISES if e.task}
    for ex in exercises.EXERCISES:
        if ex.id not in module.HIDDEN_CASES:
            continue
        args = [context[name] for name in ex.context]
        reference = exercises.worked_solution(ex.id)
        assert teacher.hidden_verdict(ex.id, reference, args, reference)[0] is True, ex.id
        if ex.id in LIBRARY:
            ok, message = teacher.hidden_verdict(ex.id, LIBRARY[ex.id], args, reference)
            assert ok, (ex.id, message)
        assert len(module.HIDDEN_CASES[ex.id](*args)) >= 2, ex.id


def test_a_hard_coded_answer_passes_the_public_check_and_fails_a_hidden_case(capsys):
    masks = course.ch01_recording._test_masks()
    table = {m.tobytes(): vision.roundness(m) for m in masks}

    def my_roundness(mask):  # knows the public check's four shapes, and nothing else
        return table[np.asarray(mask, dtype=bool).tobytes()]

    assert course.check_roundness(my_roundness) is True  # the public check is fooled
    (grade,) = [g for g in grading.grade_namespace({"my_roundness": my_roundness}, 1) if g.exercise == "1.3"]
    assert grade.status == "not yet"
    assert grade.message.startswith("not yet: hidden case 1 of 5 (an ellipse): ")
    assert "KeyError" in grade.message and grade.message.endswith("(the public check passed)")
    right = grading.grade_namespace({"my_roundness": solutions.ex1_3_roundness}, 1)[2]
    assert right.status == "right" and right.message.endswith("(hidden cases: 5 of 5 right)")
    capsys.readouterr()


def test_an_answer_that_reaches_the_teachers_files_is_refused():
    def my_roundness(mask):
        return teacher.solution("ex1_3_roundness")(mask)

    grade = grading.grade_namespace({"my_roundness": my_roundness}, 1)[2]
    assert grade.status == "not yet" and "use your own code" in grade.message
    assert "icubwords_lib.course.teacher.solution" in grade.message


def test_a_students_copy_has_no_solution_and_says_so(student_copy, capsys):
    assert teacher.teacher_folder() is None and not teacher.has_teacher_files()
    with pytest.raises(teacher.TeacherFilesMissing, match="with the teacher") as info:
        teacher.solutions()
    assert "\n" not in str(info.value) and isinstance(info.value, InputError)
    assert teacher.hidden_cases_module() is None
    course.show_solution("2.3")
    out = capsys.readouterr().out
    assert out.startswith("The worked solution to Exercise 2.3") and "is with your teacher" in out
    assert "def " not in out
    assert "Ask your teacher" in exercises.hint_text("2.3", 2)
    # the grader applies the public checks only
    grade = grading.grade_namespace({"my_roundness": vision.roundness}, 1)[2]
    assert grade.status == "not yet" and "use your own code" in grade.message
    with pytest.raises(teacher.TeacherFilesMissing):
        grading.solved_notebook(read_notebook(exercises_notebook(1)), 1)


def exercises_notebook(chapter: int):
    from pathlib import Path

    (path,) = (Path(__file__).resolve().parents[1] / "notebooks").glob(f"{chapter:02d}_*.ipynb")
    return path


def test_another_teachers_folder_by_the_environment(tmp_path, monkeypatch):
    monkeypatch.setenv(teacher.TEACHER_ENV, str(tmp_path))
    assert teacher.teacher_folder() == tmp_path and not teacher.has_teacher_files()
    (tmp_path / "solutions.py").write_text("def ex1_3_roundness(mask):\n    return 1.0\n")
    with pytest.raises(InputError, match="has solutions.py but no hidden_cases.py"):
        teacher.hidden_cases_module()
    (tmp_path / "hidden_cases.py").write_text("raise RuntimeError('a typo')\n")
    with pytest.raises(InputError, match="hidden_cases.py fails to import: RuntimeError: a typo"):
        teacher.hidden_cases_module()
    assert teacher.solution("ex1_3_roundness")(None) == 1.0
    with pytest.raises(InputError, match="has no function ex9_9"):
        teacher.solution("ex9_9")


def test_the_grader_hides_the_teachers_files_from_the_kernel_only(tmp_path, monkeypatch):
    monkeypatch.chdir(teacher.DEFAULT_FOLDER.parent)
    monkeypatch.setenv(teacher.TEACHER_ENV, "teacher")  # relative: the clean process runs elsewhere
    assert grading.kernel_environment()[teacher.TEACHER_ENV] == ""
    assert grading.clean_environment()[teacher.TEACHER_ENV] == str(teacher.DEFAULT_FOLDER)
    assert "teacher/solutions.py" in grading.library_digest()  # a notebook may not change it
    monkeypatch.setenv(teacher.TEACHER_ENV, "")
    assert grading.clean_environment()[teacher.TEACHER_ENV] == ""
