"""The course's exercises: the new "your task" checks, the exercise table, hidden solutions, the grader."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import nbformat
import numpy as np
import pytest
from skimage.measure import find_contours

from icubwords_lib import course
from icubwords_lib.base.errors import InputError
from icubwords_lib.course import committed, exercises, grading, teacher
from icubwords_lib.experiments import open_loop
from icubwords_lib.learning import network
from icubwords_lib.learning.training import synthetic_training_set
from icubwords_lib.sim import vision
from icubwords_lib.sim.objects import TRAINING_OBJECTS
from icubwords_lib.sim.world import DEFAULT_SETTINGS

#: The teacher's worked solutions (teacher/solutions.py; not in the student release).
solutions = teacher.solutions()

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"


def notebook_path(chapter: int) -> Path:
    (path,) = NOTEBOOKS.glob(f"{chapter:02d}_*.ipynb")
    return path


@pytest.fixture(scope="module")
def training(trials):
    return [trials[name] for name in TRAINING_OBJECTS]


# ---------------------------------------------------------------- the "your task" checks


def _perimeter(contours) -> float:
    return sum(float(np.linalg.norm(np.diff(c, axis=0), axis=1).sum()) for c in contours)


def test_check_roundness_tells_right_from_wrong(capsys):
    assert course.check_roundness(solutions.ex1_3_roundness) is True
    assert course.check_roundness(vision.roundness) is False  # the library's own: refused
    assert course.check_roundness(None) is False

    def no_padding(mask):  # a shape touching the border gets an open contour
        return 4 * np.pi * mask.sum() / _perimeter(find_contours(mask.astype(float), 0.5)) ** 2

    def pixel_perimeter(mask):  # boundary pixels instead of the contour length
        inner = mask[1:-1, 1:-1] & mask[:-2, 1:-1] & mask[2:, 1:-1] & mask[1:-1, :-2] & mask[1:-1, 2:]
        return 4 * np.pi * mask.sum() / float(mask.sum() - inner.sum()) ** 2

    def without_square(mask):  # 4 pi A / P
        return 4 * np.pi * mask.sum() / _perimeter(find_contours(np.pad(mask, 1).astype(float), 0.5))

    for wrong in (no_padding, pixel_perimeter, without_square, lambda m: 1 / 0):
        assert course.check_roundness(wrong) is False
    out = capsys.readouterr().out
    assert out.count("right") == 1 and out.count("not yet") == 6 and "ZeroDivisionError" in out
    assert "use your own code: this is the library's function icubwords_lib.sim.vision.roundness" in out


def test_check_servo_step_tells_right_from_wrong(capsys):
    f = vision.focal_px()
    assert course.check_servo_step(solutions.ex1_4_servo_step) is True
    wrong = [
        lambda p, t, c: (p + 0.9 * (63.5 - c[0]) / f, t + 0.9 * (47.5 - c[1]) / f),  # no arctan
        lambda p, t, c: (p - 0.9 * np.arctan2(63.5 - c[0], f), t - 0.9 * np.arctan2(47.5 - c[1], f)),  # sign
        lambda p, t, c: (p + np.arctan2(63.5 - c[0], f), t + np.arctan2(47.5 - c[1], f)),  # no gain
        lambda p, t, c: (0.9 * np.arctan2(63.5 - c[0], f), 0.9 * np.arctan2(47.5 - c[1], f)),  # not added
        lambda p, t, c: p,  # one number
    ]
    for fn in wrong:
        assert course.check_servo_step(fn) is False
    out = capsys.readouterr().out
    assert out.count("not yet") == len(wrong) and "expected a tuple of 2" in out


def test_servo_step_is_what_the_world_uses():
    pan, tilt = vision.servo_step(0.1, -0.2, 0.5, 0.25)
    assert (pan, tilt) == pytest.approx(
        (0.1 + vision.FIXATION_GAIN * 0.5, -0.2 + vision.FIXATION_GAIN * 0.25)
    )


def test_check_network_step_tells_right_from_wrong(capsys):
    sig = network.sigmoid

    def no_recurrence(p, x, h):
        hh = sig(p["w_hx"] @ x - p["k_h"])
        return sig(p["w_yh"] @ hh - p["k_y"]), hh

    def bias_added(p, x, h):
        hh = sig(p["w_hx"] @ x + p["w_hh"] @ h + p["k_h"])
        return sig(p["w_yh"] @ hh + p["k_y"]), hh

    def misprinted_logistic(p, x, h):
        def s(u):
            with np.errstate(over="ignore", divide="ignore"):
                return 1 / (1 - np.exp(-u))

        hh = s(p["w_hx"] @ x + p["w_hh"] @ h - p["k_h"])
        return s(p["w_yh"] @ hh - p["k_y"]), hh

    def swapped(p, x, h):
        return solutions.ex2_2_network_step(p, x, h)[::-1]

    assert course.check_network_step(solutions.ex2_2_network_step) is True
    for fn in (no_recurrence, bias_added, misprinted_logistic, swapped, None, network.step):
        assert course.check_network_step(fn) is False
    out = capsys.readouterr().out
    assert out.count("not yet") == 6 and "library's function icubwords_lib.learning.network.step" in out


def test_check_hidden_gradient_uses_the_gradient_check(capsys):
    ts = synthetic_training_set()
    assert course.check_hidden_gradient(solutions.ex2_5_hidden_gradient, ts) is True
    from icubwords_lib.learning.bptt import hidden_net_input_gradient

    wrong = [
        hidden_net_input_gradient,  # the library's own: refused
        lambda du, w, dn, h: (du @ w) * h * (1 - h),  # truncated: no error from step t+1
        lambda du, w, dn, h: du @ w + dn,  # not back through Eq. 2
        lambda du, w, dn, h: (du @ w + dn) * h,  # a wrong derivative
        lambda du, w, dn, h: 1 / 0,
        None,
    ]
    for fn in wrong:
        assert course.check_hidden_gradient(fn, ts) is False
    out = capsys.readouterr().out
    assert out.count("right") == 1 and out.count("not yet") == len(wrong) and "ZeroDivisionError" in out


def test_reference_bptt_takes_the_hidden_term():
    """The default term gives the library's gradient; a different term changes it."""
    from icubwords_lib.learning import bptt

    params = network.init_params(np.random.default_rng(0), scale=0.5)
    ts = synthetic_training_set()[:, :6]
    _, g = bptt.loss_and_training_direction(params, ts)
    _, g_mine = bptt.loss_and_training_direction(params, ts, hidden_term=solutions.ex2_5_hidden_gradient)
    _, g_trunc = bptt.loss_and_training_direction(
        params, ts, hidden_term=lambda du, w, dn, h: (du @ w) * h * (1 - h)
    )
    assert all(np.array_equal(g[k], g_mine[k]) for k in g)
    assert not np.allclose(g["w_hh"], g_trunc["w_hh"])


def test_check_drive_tells_right_from_wrong(capsys):
    params = network.init_params(np.random.default_rng(5), scale=1.0)

    def no_word_feedback(p, world, word):
        h, reading, out = network.initial_hidden(), world.reset(), []
        for k in range(30):
            x = np.zeros(8)
            x[:5] = reading.sensors
            if k == 0:
                x[5 + word] = 0.1
            y, h = network.step(p, x, h)
            out.append(y)
            if k < 29:
                reading = world.step(y[0])
        return np.array(out)

    def fresh_hidden(p, world, word):
        reading, out = world.reset(), []
        for k in range(30):
            x = np.zeros(8)
            x[:5] = reading.sensors
            if k == 0:
                x[5 + word] = 0.1
            else:
                x[5:] = out[-1][5:]
            y, _ = network.step(p, x, network.initial_hidden())
            out.append(y)
            if k < 29:
                reading = world.step(y[0])
        return np.array(out)

    assert course.check_drive(solutions.ex3_3_drive, params) is True
    for fn in (no_word_feedback, fresh_hidden, lambda p, w, word: np.zeros((30, 8)), None):
        assert course.check_drive(fn, params) is False
    out = capsys.readouterr().out
    assert out.count("right") == 1 and out.count("not yet") == 4


# ---------------------------------------------------------------- the table of exercises


def test_every_exercise_solution_passes_its_check(notebook_context, capsys):
    """Each solution passes its own check, given context like a notebook's (results are faked)."""
    context = notebook_context
    for ex in exercises.EXERCISES:
        ns = dict(context)
        ns[ex.solution] = getattr(solutions, ex.solution)
        exec(ex.use, ns)  # noqa: S102 - the documented use line
        assert ex.check(ns[ex.answer], *(ns[name] for name in ex.context)) is True, ex.id
    assert capsys.readouterr().out.count("not yet") == 0


def test_exercise_table_is_consistent():
    ids = [e.id for e in exercises.EXERCISES]
    assert len(ids) == len(set(ids))
    assert sum(e.task for e in exercises.EXERCISES) >= 10
    for chapter in range(6):
        assert any(e.task for e in exercises.chapter_exercises(chapter)), chapter
    assert exercises.exercise("2.5").answer == "hidden_gradient"
    with pytest.raises(InputError, match="does not exist; allowed: 0.1"):
        exercises.exercise("9.9")


@pytest.mark.parametrize("chapter", range(6))
def test_notebook_has_its_exercises_and_hides_the_solutions(chapter):
    nb = nbformat.read(notebook_path(chapter), as_version=4)
    assert nb.metadata["icubwords"]["chapter"] == chapter
    text = "\n".join(c.source for c in nb.cells)
    code = "\n".join(c.source for c in nb.cells if c.cell_type == "code")
    for ex in exercises.chapter_exercises(chapter):
        assert f"**Exercise {ex.id}" in text, ex.id
        assert re.search(rf"^{re.escape(ex.answer)} = None\b", code, re.MULTILINE), ex.id
        args = ", ".join((ex.answer, *ex.context))
        assert f'course.check("{ex.id}", {args})' in code, ex.id
    # no solution in the notebook: none imported, none printed, no cell tagged as one
    assert "solutions" not in code and "inspect.getsource(solutions" not in code
    for cell in nb.cells:
        assert "solution" not in (cell.metadata.get("tags") or [])
        for out in cell.get("outputs", []):
            assert "def ex" not in json.dumps(out), (chapter, cell.source[:60])
    # every notebook has a picture among its committed outputs
    assert any("image/png" in out.get("data", {}) for c in nb.cells for out in c.get("outputs", []))
    # a widget cell's committed output is the picture of its default view, not the widget's view (an
    # unrun widget, or one without saved state, would show as the text VBox(children=...))
    for cell in nb.cells:
        if committed.is_widget_cell(cell):
            assert committed.WIDGET_TAG in cell.metadata.get("tags", []), cell.source[:60]
            (out,) = cell.outputs
            assert "image/png" in out["data"], cell.source[:60]
            assert "application/vnd.jupyter.widget-view+json" not in out["data"], cell.source[:60]
    assert "widgets" not in nb.metadata
    # and the notebook is in its committed form as a whole (no execution timestamps either)
    assert committed.committed_form(nb) == nb


def test_check_prints_the_verdict_and_returns_nothing(capsys):
    assert course.check("1.3", solutions.ex1_3_roundness) is None
    assert course.check("1.3", None) is None
    out = capsys.readouterr().out
    assert out.startswith("right: ") and "not yet: define a function my_roundness" in out
    with pytest.raises(InputError):
        course.check("1.9", None)


def test_show_solution_only_shows(capsys):
    from IPython.core.interactiveshell import InteractiveShell

    text = course.solution_text("2.5")
    assert "def ex2_5_hidden_gradient" in text and "hidden_gradient = ex2_5_hidden_gradient" in text
    shell = InteractiveShell.instance()
    shell.user_ns["hidden_gradient"] = marker = object()
    shell.run_cell('from icubwords_lib import course\ncourse.show_solution("2.5")')
    assert shell.user_ns["hidden_gradient"] is marker  # nothing of the student's changed
    assert "def ex2_5_hidden_gradient" in capsys.readouterr().out
    with pytest.raises(InputError):
        course.show_solution("2.9")


# ---------------------------------------------------------------- the grader


def test_grade_namespace(training):
    blank = {"trials": training, "touch_counter": None, "mask": None}
    grades = grading.grade_namespace(blank, 1)
    assert [g.exercise for g in grades] == ["1.1", "1.2", "1.3", "1.4"]
    assert {g.status for g in grades} == {"not answered"}
    solved = {
        "trials": training,
        "touch_counter": solutions.ex1_1_touch_counter,
        "mask": solutions.ex1_2_disc_mask(),
        "my_roundness": solutions.ex1_3_roundness,
        "servo_step": solutions.ex1_4_servo_step,
    }
    assert [g.status for g in grading.grade_namespace(solved, 1)] == ["right"] * 4
    wrong = dict(solved, touch_counter=lambda t: 1 / 0, my_roundness=lambda m: 0.5)
    wrong.pop("trials")
    statuses = [g.status for g in grading.grade_namespace(wrong, 1)]
    assert statuses == ["cannot check", "right", "not yet", "right"]
    msg = grading.grade_namespace(dict(solved, my_roundness=lambda m: 0.5), 1)[2].message
    assert msg.startswith("not yet:") and "\n" not in msg


def test_solved_notebook_fills_every_blank():
    nb = nbformat.read(notebook_path(3), as_version=4)
    solved = grading.solved_notebook(nb, 3)
    code = "\n".join(c.source for c in solved.cells if c.cell_type == "code")
    for ex in exercises.chapter_exercises(3):
        assert ex.use in code and f"\n{ex.answer} = None" not in "\n" + code
    assert "drive = None" in "\n".join(c.source for c in nb.cells)  # the original is unchanged
    nb.cells = [c for c in nb.cells if "drive = None" not in c.source]
    with pytest.raises(InputError, match="exercise 3.3 has no blank answer"):
        grading.solved_notebook(nb, 3)


def test_grade_command_on_a_blank_and_a_solved_notebook(tmp_path, capsys):
    """The grader runs notebook 00 in a kernel: blank, every exercise unanswered; solved, all right."""
    from conftest import run_main
    from icubwords_lib.cli.commands import main

    blank = tmp_path / "student.ipynb"
    shutil.copy(notebook_path(0), blank)
    code = main(["grade", str(blank)])
    out = capsys.readouterr().out
    assert code == 1 and "0 of 2 exercises right" in out and out.count("not answered") == 2
    assert nbformat.read(blank, as_version=4) == nbformat.read(notebook_path(0), as_version=4)

    key = tmp_path / "key.ipynb"
    assert main(["grade", str(blank), "--write-solved", str(key)]) == 0
    assert "answer key written" in capsys.readouterr().out
    # the key, with a student's cell that raises: it is reported, and the rest still runs and is graded
    nb = nbformat.read(key, as_version=4)
    nb.cells.insert(3, nbformat.v4.new_code_cell("1 / 0"))
    nbformat.write(nb, key)
    code = main(["grade", str(key), "--json"])
    report = json.loads(capsys.readouterr().out)
    assert code == 0 and [g["status"] for g in report["grades"]] == ["right", "right"]
    assert report["chapter"] == 0 and [e["cell"] for e in report["errors"]] == [3]
    assert report["errors"][0]["error"].startswith("ZeroDivisionError")

    not_nb = tmp_path / "01_notes.ipynb"
    not_nb.write_text("not json")
    for args in (
        ["grade", str(tmp_path / "missing.ipynb")],
        ["grade", str(not_nb)],
        ["grade", str(blank), "--timeout", "0"],
    ):
        status, err = run_main(capsys, args)
        assert status == 2 and len(err) == 1, (args, err)
    other = tmp_path / "lecture.ipynb"
    nbformat.write(nbformat.v4.new_notebook(), other)
    status, err = run_main(capsys, ["grade", str(other)])
    assert status == 2 and "not a course notebook" in err[0]


def test_for_grading_empties_widget_cells_and_appends_the_grader():
    nb = nbformat.read(notebook_path(1), as_version=4)
    ready = grading.for_grading(nb, 1, "/tmp/answers")
    widget_cells = [c for c in nb.cells if committed.WIDGET_TAG in (c.metadata.get("tags") or [])]
    assert len(widget_cells) == 1 and "make_explorer" in widget_cells[0].source
    assert "make_explorer" not in "\n".join(c.source for c in ready.cells)
    assert len(ready.cells) == len(nb.cells) + 1
    assert "export_answers" in ready.cells[-1].source and "/tmp/answers" in ready.cells[-1].source
    assert "make_explorer" in "\n".join(c.source for c in nb.cells)  # the original is unchanged


def test_committed_form_keeps_the_picture_of_an_executed_widget_cell(tmp_path, capsys):
    """A just-executed widget cell (widget view, picture, state, timestamps) is put in committed form."""
    widget = course.make_open_loop_widget([network.init_params(np.random.default_rng(0))])
    data = widget._repr_mimebundle_()
    nb = nbformat.v4.new_notebook(metadata={"widgets": {"state": {}}})
    cell = nbformat.v4.new_code_cell("widget = course.make_open_loop_widget(controllers)\ndisplay(widget)")
    cell.metadata["execution"] = {"iopub.status.idle": "2026-12-16T10:00:00Z"}
    cell.outputs = [nbformat.v4.new_output("display_data", data=data)]
    nb.cells = [nbformat.v4.new_code_cell("x = 1"), cell]
    path = tmp_path / "03_x.ipynb"
    nbformat.write(nb, path)
    assert committed.main([str(path)]) == 0
    done = nbformat.read(path, as_version=4)
    (out,) = done.cells[1].outputs
    assert set(out["data"]) == {"image/png", "text/plain"}
    assert done.cells[1].metadata == {"tags": [committed.WIDGET_TAG]} and "widgets" not in done.metadata
    assert committed.committed_form(done) == done  # already in committed form: unchanged
    done.cells[1].outputs = []  # a widget cell not executed: refused, one line, status 2
    nbformat.write(done, path)
    assert committed.main([str(path)]) == 2
    assert "widget cell 1" in capsys.readouterr().err


# ---------------------------------------------------------------- the student's own work, staged hints


@pytest.fixture(scope="module")
def notebook_context(training):
    """Notebook variables the checks read, as in the notebooks (the results are faked)."""
    from factories import make_cue_runs, make_results

    from icubwords_lib.experiments import analysis

    params = network.init_params(np.random.default_rng(0), scale=1.0)
    return {
        "trials": training,
        "training_set": synthetic_training_set(),
        "results": make_results(probe_labels=(1, 2, 3)),
        "params": params,
        "world": DEFAULT_SETTINGS,
        "with_roundness": analysis.word_runs(params, roundness_input=True),
        "rates": {"ling": [1.0, 0.9, 1.0], "noling": [0.4, 0.3, 0.5], "position": [0.2, 0.6, 0.3]},
        "cue_runs": make_cue_runs(),
    }


def _run_check(exercise_id: str, answer: object, context: dict) -> tuple[bool, str]:
    ex = exercises.exercise(exercise_id)
    return ex.check(answer, *(context[name] for name in ex.context))


def _library_answers() -> list[tuple[str, str, object]]:
    """(exercise, how, answer): every library function that answers an exercise, and wrappers of it."""
    import functools

    from icubwords_lib.experiments.open_loop import word_success
    from icubwords_lib.learning import bptt
    from icubwords_lib.learning.bptt import hidden_net_input_gradient as hidden_term  # an alias

    def wrapped_roundness(mask):
        helper = vision.roundness
        return float(helper(mask))

    def imports_inside(trial):
        from icubwords_lib.course import touch_cycles

        return touch_cycles(trial)

    def drive_by_library(params, world, word):
        return open_loop.open_loop_trial(params, ("sphere", "box")[word], word=word).outputs

    def drive_by_policy(params, world, word):
        policy = open_loop.NetworkPolicy(params, word)
        return policy

    def mean_by_method(rates):
        from icubwords_lib.experiments.results import Generalization

        means = {c: Generalization.mean(None, c) for c in rates}
        return min(means, key=means.get)

    def by_run_records(runs):
        from icubwords_lib.experiments.open_loop import RunRecord
        from icubwords_lib.findings.judge import label_before_contact

        records = [RunRecord("x", 0, 0, r.object_name, 0, r.cycle_labels, None, True, ()) for r in runs]
        return sum(label_before_contact(rec.labels, rec.first_contact) == 1 for rec in records)

    def by_score(runs):
        from icubwords_lib.findings import judge

        return sum(judge.named_before_contact(rec) for rec in map(course.ch04_findings._run_record, runs))

    return [
        ("0.1", "property", lambda trial: trial.displacement[-1]),
        ("0.1", "summary", lambda trial: course.summarise(trial)["moved_m"]),
        ("0.2", "property", lambda trial: trial.first_contact_s),
        ("0.2", "summary", lambda trial: course.summarise(trial)["first_contact_s"]),
        ("1.1", "identity", course.touch_cycles),
        ("1.1", "import inside", imports_inside),
        ("1.1", "property", lambda trial: trial.contact_cycles),
        ("1.3", "identity", vision.roundness),
        ("1.3", "wrapper", wrapped_roundness),
        ("1.3", "partial", functools.partial(vision.roundness)),
        ("1.3", "the measures", lambda mask: vision.measure(mask).roundness),
        ("1.4", "wrapper", lambda p, t, c: vision.servo_step(p, t, *vision.angular_error(c))),
        ("1.4", "identity", vision.servo_step),
        ("2.1", "shapes", lambda i, h, o: sum(int(np.prod(s)) for s in network.param_shapes(h).values())),
        ("2.1", "parameters", lambda i, h, o: course.count_parameters(network.init_params(None))),
        ("2.2", "identity", network.step),
        ("2.2", "wrapper", lambda params, x, h_prev: network.step(params, x, h_prev)),
        ("2.3", "identity", bptt.recorded_part),
        ("2.5", "identity", bptt.hidden_net_input_gradient),
        ("2.5", "alias wrapper", lambda du, w, dn, h: hidden_term(du, w, dn, h)),
        ("3.1", "identity", word_success),
        ("3.1", "wrapper", lambda words, correct: bool(word_success(words, correct))),
        ("3.2", "identity", course.lowest_condition),
        ("3.2", "wrapper", lambda rates: course.lowest_condition(rates)[0]),
        ("3.2", "mean method", mean_by_method),
        ("3.3", "wrapper", drive_by_library),
        ("3.3", "policy", drive_by_policy),
        ("4.1", "identity", course.label_shares),
        ("4.1", "wrapper", lambda labels: course.label_shares(labels)),
        ("4.2", "property", lambda run: run.label_track),
        ("4.3", "identity", course.named_before_contact_count),
        ("4.3", "property", by_run_records),
        ("4.3", "score", by_score),
        ("5.1", "identity", course.zero_unit),
        ("5.1", "lru_cache", functools.lru_cache(course.zero_unit)),
        ("5.2", "identity", course.relabel),
        ("5.2", "wrapper", lambda ts, words: course.relabel(ts, words)),
    ]


@pytest.mark.parametrize(("exercise_id", "how", "answer"), _library_answers())
def test_a_library_answer_is_refused(exercise_id, how, answer, notebook_context, capsys):
    """The library's function, or a function calling it, is not the student's own work: one line why."""
    assert _run_check(exercise_id, answer, notebook_context) is False, (exercise_id, how)
    out = capsys.readouterr().out
    assert out.startswith("not yet: use your own code: ") and out.count("\n") == 1, out
    assert "icubwords_lib." in out and ("this is the library's" in out or "the library's" in out)


def test_every_task_exercise_refuses_some_library_answer():
    covered = {ex for ex, _, _ in _library_answers()}
    tasks = {e.id for e in exercises.EXERCISES if e.task and e.id != "2.4"}  # 2.4: no library function
    assert tasks <= covered, tasks - covered


def test_what_library_use_detects():
    """Identity, wrappers of every kind, helpers; not a student's own function of the same name."""
    import functools
    import types

    from icubwords_lib.course.own_work import library_use, refusal

    lib = (vision.roundness,)

    def helper(mask):
        return vision.roundness(mask)

    def local_import(mask):
        import icubwords_lib.sim.vision as v

        return v.roundness(mask)

    def by_getattr(mask):
        return getattr(vision, "roundness")(mask)  # noqa: B009 - the case detected

    class Callable:
        def __call__(self, mask):
            return helper(mask)

    def roundness(mask):  # the student's own function, with the library's name
        return solutions.ex1_3_roundness(mask)

    def uses_own_roundness(mask):
        return roundness(mask)

    found = {
        "identity": vision.roundness,
        "copied code": types.FunctionType(vision.roundness.__code__, vision.roundness.__globals__),
        "vectorize": np.vectorize(vision.roundness),
        "bound default": lambda mask, r=vision.roundness: r(mask),
        "helper": lambda mask: helper(mask),
        "local import": local_import,
        "getattr": by_getattr,
        "vars": lambda mask: vars(vision)["roundness"](mask),
        "__dict__": lambda mask: vision.__dict__["roundness"](mask),
        "globals": lambda mask: globals()["vision"].roundness(mask),
        "callable object": Callable(),
        "wraps": functools.wraps(vision.roundness)(lambda mask: 0.0),
    }
    for how, fn in found.items():
        assert library_use(fn, lib) is not None, how
    assert library_use(vision.roundness, lib)[0] == "is"
    assert library_use(helper, lib) == ("calls", vision.roundness)

    def own_with_a_key(mask):  # a string equal to the library's name, but no attribute read by name
        return {"roundness": solutions.ex1_3_roundness(mask)}["roundness"]

    for fn in (
        solutions.ex1_3_roundness,
        roundness,
        uses_own_roundness,
        own_with_a_key,
        np.mean,
        None,
        3,
        "x",
    ):
        assert library_use(fn, lib) is None and refusal(fn, lib) is None, fn
    # the control loop may use network.step: only the library's own loop is refused
    assert course.check_drive.__module__ and library_use(solutions.ex3_3_drive, (network.step,))[0] == "calls"
    from icubwords_lib.course.ch03_open_loop import DRIVE_LIBRARY

    assert library_use(solutions.ex3_3_drive, DRIVE_LIBRARY) is None


def test_the_worked_solutions_are_not_refused(notebook_context, capsys):
    for ex in exercises.EXERCISES:
        ns = dict(notebook_context)
        ns[ex.solution] = getattr(solutions, ex.solution)
        exec(ex.use, ns)  # noqa: S102 - the documented use line
        assert _run_check(ex.id, ns[ex.answer], ns) is True, ex.id
    assert "use your own code" not in capsys.readouterr().out


def _wrong_answers() -> dict[str, object]:
    """A wrong answer to every exercise (each check must say what differs and point to the hints)."""
    return {
        "0.1": lambda trial: float(np.linalg.norm(trial.object_xyz[-1] - trial.object_xyz[0])),
        "0.2": lambda trial: 3.0,
        "1.1": lambda trial: 0,
        "1.2": np.zeros((96, 128), bool),
        "1.3": lambda mask: 0.5,
        "1.4": lambda pan, tilt, point: (pan, tilt),
        "2.1": lambda n_input, n_hidden, n_output: (
            n_hidden * n_input + n_hidden + n_output * n_hidden + n_output
        ),
        "2.2": lambda params, x, h: (np.zeros(8), np.zeros(10)),
        "2.3": lambda s, y: 0.9 * s + 0.1 * y,
        "2.4": lambda y_star, y: y_star - y,
        "2.5": lambda du, w, dn, h: (du @ w) * h * (1 - h),
        "3.1": lambda words, correct: True,
        "3.2": lambda rates: "ling",
        "3.3": lambda params, world, word: np.zeros((30, 8)),
        "4.1": lambda labels: (1.0, 0.0, 0.0),
        "4.2": lambda run: [0] * 30,
        "4.3": lambda runs: 0,
        "5.1": lambda ts, unit: np.array(ts),
        "5.2": lambda ts, words: np.array(ts),
    }


@pytest.mark.parametrize("exercise_id", [e.id for e in exercises.EXERCISES])
def test_a_wrong_answer_gets_the_first_stage_only(exercise_id, notebook_context, capsys):
    """Which case differs, one line, and where the hint is; never the formula (the last hint)."""
    ex = exercises.exercise(exercise_id)
    assert _run_check(exercise_id, _wrong_answers()[exercise_id], notebook_context) is False
    out = capsys.readouterr().out
    assert out.startswith("not yet: ") and out.count("\n") == 1, out
    assert out.rstrip().endswith(f'for a hint: course.show_hint("{exercise_id}")'), out
    assert len(ex.hints) >= 2
    formula = ex.hints[-1]
    assert formula not in out and formula[:40] not in out, out


@pytest.mark.parametrize(
    ("exercise_id", "answer", "fragments"),
    [
        ("1.3", lambda mask: 0.5, ("case 1 of 4 (the disc", "got 0.5, wanted 0.898")),
        (
            "1.4",
            lambda pan, tilt, point: (pan, tilt),
            ("case 2 of 4 (pan 0.1, tilt -0.2, point (20, 47.5)): the pan: got 0.1, wanted 0.6089",),
        ),
        (
            "2.2",
            lambda p, x, h: (np.zeros(8), np.zeros(10)),
            ("case 1 of 3", "): y at [0]: got 0, wanted 0.5726", "wanted"),
        ),
        ("2.3", lambda s, y: 0.9 * s + 0.1 * y, ("case 1 of", "sequence 0, unit shoulder", "got")),
        ("2.5", lambda du, w, dn, h: (du @ w) * h * (1 - h), ("not below 1e-6", "dL/du_h at [0, ", "wanted")),
        (
            "3.1",
            lambda words, correct: True,
            ("(0.95, 0.05, 0.0) and correct_word 1", "got True, wanted False"),
        ),
        (
            "3.3",
            lambda p, w, word: np.zeros((30, 8)),
            ("for the sphere", "first at cycle 0, output shoulder"),
        ),
        ("0.2", lambda trial: 3.0, ("for the cylinder: got 3, wanted 3.5",)),
        (
            "0.1",
            lambda trial: float(np.linalg.norm(trial.object_xyz[-1] - trial.object_xyz[0])),
            ("case 4 of 5 (the object lifted 5 cm, not moved on the desk): got 0.05, wanted 0",),
        ),
        (
            "2.1",
            lambda i, h, o: h * i + h + o * h + o,
            ("case 1 of 4 (8 inputs, 10 hidden, 8 outputs: the paper's network): got 178, wanted 278",),
        ),
        ("2.4", lambda y_star, y: y_star - y, ("for y* = 1 and y = 0.9: got 0.1, wanted 0.009",)),
        (
            "3.2",
            lambda rates: "ling",
            ("case 1 of 4 (the notebook's rates): got 'ling', wanted 'position'",),
        ),
        (
            "4.1",
            lambda labels: (1.0, 0.0, 0.0),
            ("case 1 of 4 (the fixed box's labels", "the share of label"),
        ),
        ("4.3", lambda runs: 0, ("case 1 of 3 (the training objects' 12 runs): got 0, wanted",)),
    ],
)
def test_the_first_stage_names_the_case_and_both_values(
    exercise_id, answer, fragments, notebook_context, capsys
):
    _run_check(exercise_id, answer, notebook_context)
    out = capsys.readouterr().out
    for fragment in fragments:
        assert fragment in out, (fragment, out)


def test_show_hint_gives_the_stages_in_order(capsys):
    course.show_hint("2.2")
    first = capsys.readouterr().out
    assert first.startswith("Hint 1 of 2 for Exercise 2.2") and "1 / (1 + exp(-u))" not in first
    assert 'course.show_hint("2.2", 2)' in first
    course.show_hint("2.2", 2)
    second = capsys.readouterr().out
    assert "u_h = w_hx x + w_hh h_prev - k_h" in second and 'course.show_solution("2.2")' in second
    assert course.hint_text("2.2", 9) == course.hint_text("2.2", 2)  # past the last: the last
    for bad in (0, -1, 1.5, True, "1"):
        with pytest.raises(InputError, match="hint level"):
            course.hint_text("2.2", bad)
    with pytest.raises(InputError, match="does not exist"):
        course.show_hint("9.9")
