"""Tests of the course helpers of notebooks 02-05 (icubwords_lib.course) and their worked solutions."""

from __future__ import annotations

import dataclasses
import json
import shutil
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pytest
from factories import make_results

from conftest import TINY
from icubwords_lib import course
from icubwords_lib.base.errors import InputError
from icubwords_lib.course import teacher
from icubwords_lib.experiments.open_loop import word_success
from icubwords_lib.experiments.protocol import PaperReading
from icubwords_lib.experiments.reproduce_settings import ReproduceSettings, results_world
from icubwords_lib.learning.bptt import ClosedLoopSpec, forward_closed_loop
from icubwords_lib.learning.network import init_params, param_shapes, unstack_params
from icubwords_lib.learning.training import TrainingSettings, synthetic_training_set, train_replications
from icubwords_lib.runs import pipeline
from icubwords_lib.sim.objects import PROBE_OBJECTS, get_object
from icubwords_lib.sim.world import DEFAULT_SETTINGS, WorldSettings

#: The teacher's worked solutions (teacher/solutions.py; not in the student release).
solutions = teacher.solutions()


@pytest.fixture(scope="module")
def small_training():
    """Three replications trained for a few epochs on the synthetic stand-in."""
    return train_replications(synthetic_training_set(), 3, seed=0, max_epochs=30)


@pytest.fixture(scope="module")
def controllers():
    return [init_params(np.random.default_rng(i), scale=1.0) for i in range(2)]


def _course_run(folder, quick=True, **changes) -> course.CourseRun:
    """Typed results of 3 controllers, with their folder (holding a training set)."""
    np.savez(folder / "training_set.npz", training_set=synthetic_training_set())
    results = make_results(
        epochs=(900, 400, 700),
        converged=(True, True, False),
        max_abs_error=(0.05, 0.3, 0.3),
        rates={
            "ling": [1.0, 1.0, 0.9],
            "noling": [0.9, 1.0, 0.8],
            "position": [0.6, 0.9, 0.7],
            "size": [0.8, 1, 0.7],
        },
        trials=3,
        quick=quick,
        analysis_controller=1,
        probe_labels=(1, 2, 3),
        **changes,
    )
    controllers = [init_params(np.random.default_rng(i)) for i in range(3)]
    return course.CourseRun(results, controllers, None, folder)


@pytest.fixture
def run(tmp_path):
    return _course_run(tmp_path)


@pytest.fixture
def results(run):
    return run.results


# ---------------------------------------------------------------- results folder
def test_results_dir_default_and_env(monkeypatch, tmp_path):
    monkeypatch.delenv(course.RESULTS_ENV, raising=False)
    d = course.results_dir()
    assert d.name == "figures" and (d.parent / "icubwords_lib").is_dir()
    monkeypatch.setenv(course.RESULTS_ENV, str(tmp_path))
    assert course.results_dir() == tmp_path


def _snapshot(folder: Path) -> dict[str, tuple[int, int]]:
    """Every file under ``folder`` with its size and modification time (to see that nothing was written)."""
    return {str(p.relative_to(folder)): (p.stat().st_size, p.stat().st_mtime_ns) for p in folder.rglob("*")}


@pytest.fixture
def no_run(monkeypatch):
    """Any stage run fails the test: load_results must not start one."""

    def refuse(*args, **kwargs):
        raise AssertionError("load_results started a run")

    monkeypatch.setattr(pipeline, "reproduce", refuse)


@pytest.fixture
def folder(tiny_run, tmp_path, monkeypatch):
    """A copy of the tiny run as the results folder (and a committed figures/ that is not there)."""
    from icubwords_lib.course import runs

    out = tmp_path / "results"
    shutil.copytree(tiny_run[0], out)
    monkeypatch.setenv(course.RESULTS_ENV, str(out))
    monkeypatch.delenv(course.QUICK_ENV, raising=False)
    monkeypatch.setattr(runs, "committed_dir", lambda: tmp_path / "no-committed-figures")
    return out


def test_load_results_reads_a_complete_folder_and_writes_nothing(folder, no_run, capsys):
    before = _snapshot(folder)
    r = course.load_results(settings=TINY)
    assert r.folder == folder and len(r.controllers) == 2 and r.results.quick is True
    assert capsys.readouterr() == ("", "")  # no message
    assert _snapshot(folder) == before


def test_load_results_refuses_an_incomplete_folder(folder, no_run):
    from icubwords_lib.course import runs

    (folder / "battery.json").unlink()
    with pytest.raises(runs.ResultsNotReady) as err:
        course.load_results(settings=TINY)
    text = str(err.value)
    assert text.startswith(f"the results folder {str(folder)!r} is not complete: 3 of 5 stages must run")
    assert "test (battery.json is missing; about " in text and "meaning (redone after test; about " in text
    assert "cue (redone after test; about " in text
    assert "course.load_results(run=True)" in text and f"reproduce --quick --out {folder}" in text
    assert "\n" not in text and err.value._render_traceback_() == [f"ResultsNotReady: {text}"]
    (folder / ".stage-record.json").write_text('{"key": "other", "seconds": 1, "quick": true}')
    for run in (False, True):  # a stage made otherwise is never replaced by the course
        with pytest.raises(runs.ResultsNotReady) as err:
            course.load_results(run=run, settings=TINY)
        text = str(err.value)
        assert "record (it was made with other settings or by another version of the library" in text
        assert (
            "which the course does not replace" in text
            and f"reproduce --quick --force --out {folder}" in text
        )


def test_load_results_with_run_runs_the_missing_stages_with_progress(folder, capsys):
    (folder / "probes.json").unlink()
    r = course.load_results(run=True, settings=TINY)
    out = capsys.readouterr()
    assert f"running meaning, cue into {folder} (about " in out.out
    assert "[record] up to date, reused" in out.out and "[meaning] done in" in out.out
    assert (folder / "probes.json").is_file() and len(r.controllers) == 2


def test_load_results_in_a_read_only_folder(folder, no_run, monkeypatch, capsys):
    """A complete read-only folder is read; an incomplete one names the variable to set, even with run."""
    from icubwords_lib.course import runs

    monkeypatch.setattr(runs, "folder_writable", lambda path: False)
    for p in [folder, *folder.rglob("*")]:
        p.chmod(p.stat().st_mode & ~0o222)
    try:
        before = _snapshot(folder)
        assert len(course.load_results(settings=TINY).controllers) == 2
        assert capsys.readouterr() == ("", "") and _snapshot(folder) == before
        (folder / "probes.json").chmod(0o644)
        (folder / "probes.json").unlink()
        for run in (False, True):
            with pytest.raises(
                runs.ResultsNotReady, match="cannot be written: set ICUBWORDS_RESULTS to a folder"
            ):
                course.load_results(run=run, settings=TINY)
    finally:
        for p in [folder, *folder.rglob("*")]:
            p.chmod(p.stat().st_mode | 0o200)


def test_a_new_results_folder_starts_from_the_committed_one(tiny_run, tmp_path, monkeypatch, capsys):
    """$ICUBWORDS_RESULTS names a new folder: the committed stages are copied, only missing ones run."""
    from icubwords_lib.course import runs

    committed = tmp_path / "figures"
    shutil.copytree(tiny_run[0], committed)
    (committed / "base-fixation").mkdir()
    (committed / "base-fixation" / "results.json").write_text("{}")
    monkeypatch.setattr(runs, "committed_dir", lambda: committed)
    monkeypatch.delenv(course.QUICK_ENV, raising=False)
    before = _snapshot(committed)

    mine = tmp_path / "home" / "results"
    monkeypatch.setenv(course.RESULTS_ENV, str(mine))
    monkeypatch.setattr(pipeline, "reproduce", lambda *a, **k: pytest.fail("no run needed"))
    r = course.load_results(settings=TINY)
    assert r.folder == mine and (mine / "base-fixation" / "results.json").is_file()
    out = capsys.readouterr().out
    assert out.startswith(
        f"copied from the committed results {committed} into {mine}: record, train, test, meaning"
    )
    assert out.count("\n") == 1

    # a committed folder without its meaning stage: three stages copied, the last two refused, then run
    monkeypatch.undo()
    monkeypatch.setattr(runs, "committed_dir", lambda: committed)
    (committed / "probes.json").unlink()
    before = _snapshot(committed)
    other = tmp_path / "home" / "other"
    monkeypatch.setenv(course.RESULTS_ENV, str(other))
    with pytest.raises(runs.ResultsNotReady, match="2 of 5 stages must run.*meaning \\(it has not run here"):
        course.load_results(settings=TINY)
    assert (other / "battery.json").is_file() and not (other / "results.json").exists()
    assert len(course.load_results(run=True, settings=TINY).controllers) == 2
    assert "running meaning, cue into" in capsys.readouterr().out
    assert _snapshot(committed) == before  # the committed folder is only read


@pytest.mark.parametrize(("env", "flag"), [("1", " --quick"), ("", "")])
def test_the_quick_environment_variable_chooses_the_quick_settings(env, flag, tmp_path, monkeypatch, no_run):
    from icubwords_lib.course import runs

    monkeypatch.setenv(course.RESULTS_ENV, str(tmp_path / "empty"))
    monkeypatch.setenv(course.QUICK_ENV, env)
    monkeypatch.setattr(runs, "committed_dir", lambda: tmp_path / "none")
    with pytest.raises(runs.ResultsNotReady) as err:
        course.load_results()
    assert f"reproduce{flag} --out {tmp_path / 'empty'}" in str(err.value)
    assert "record (it has not run here; about " in str(err.value)
    assert ("about 31 s in all" if flag else "about 28 min in all") in str(err.value)


def test_results_world_reads_the_world_a_folder_was_made_in(tmp_path):
    assert results_world(tmp_path) == DEFAULT_SETTINGS  # nothing there yet
    base = WorldSettings(fixation="base")
    settings = ReproduceSettings().in_world(base)
    (tmp_path / "results.json").write_text(json.dumps({"settings": settings.to_json()}))
    assert results_world(tmp_path) == base  # lists from JSON become the tuples again
    (tmp_path / "results.json").write_text(json.dumps({"settings": {}}))  # results of version 0.1.0
    assert results_world(tmp_path) == DEFAULT_SETTINGS
    (tmp_path / "results.json").write_text("{not json")  # damaged: named, not taken for the default
    with pytest.raises(InputError, match="not valid JSON"):
        results_world(tmp_path)


def test_banner_training_set_and_image(run, tmp_path):
    assert "QUICK RUN" in course.results_banner(run.results)
    assert course.results_banner(run.results).startswith("3 controllers, 3 open-loop trials")
    assert "full run" in course.results_banner(make_results(quick=False))
    assert course.load_course_training_set(run).shape == (6, 30, 8)
    fig, _ = plt.subplots()
    fig.savefig(tmp_path / "fig.png")
    plt.close(fig)
    img = course.show_result_image(run, "fig.png")
    assert img.data[:4] == b"\x89PNG"


# ---------------------------------------------------------------- 02
def test_parameter_table_and_count(controllers):
    assert course.count_parameters(controllers[0]) == 278
    table = course.parameter_table(controllers[0])
    assert "(10, 8)" in table and table.splitlines()[-1].endswith("278")


def test_training_log_and_fit_tables(small_training, results):
    log = course.training_log(small_training, every=10)
    rows = log.splitlines()
    assert rows[0].split() == ["epoch", "E", "SSE", "max", "err"]
    assert [int(r.split()[0]) for r in rows[1:]] == [0, 10, 20, 30]
    fit = course.fit_table(small_training)
    assert len(fit.splitlines()) == 4
    # the column says which stop rule "yes" met: the recipe's own, not the paper's E < 0.001
    assert fit.splitlines()[0].split()[2:6] == ["max", "|err|", "<", "0.1"]
    printed = train_replications(synthetic_training_set(), 1, 0, TrainingSettings.printed(), max_epochs=5)
    assert "E < 0.001 met" in course.fit_table(printed).splitlines()[0]
    summary = course.replication_summary(results).splitlines()
    assert len(summary) == 4 and summary[1].split()[-1] == "yes" and summary[2].split()[-1] == "no"


def test_saturation_report(controllers):
    ts = synthetic_training_set()
    text = course.saturation_report(controllers[0], ts, TrainingSettings().closed_loop())
    assert text.startswith("outputs: 1392, saturated: ")
    printed = course.saturation_report(controllers[0], ts, TrainingSettings.printed().closed_loop())
    assert printed.startswith("outputs: 1392, saturated: ")


def test_check_count_weights(capsys):
    assert course.check_count_weights(solutions.ex2_1_count_weights) is True
    assert "the paper's network has 278 weights and biases" in capsys.readouterr().out
    assert (
        solutions.ex2_1_count_weights(8, 10, 8)
        == 278
        == course.count_parameters(init_params(np.random.default_rng(0)))
    )
    wrong = [
        None,
        lambda i, h, o: h * i + h + o * h + o,  # no recurrence
        lambda i, h, o: h * i + h * h + o * h,  # no biases
        lambda i, h, o: h * i + h * h + h + o * h + o + o * i,  # input -> output weights too
        lambda i, h, o: h * o + h * h + h + i * h + i,  # inputs and outputs swapped
        lambda i, h, o: sum(int(np.prod(s)) for s in param_shapes(h).values()),  # the library's shapes
    ]
    for fn in wrong:
        assert course.check_count_weights(fn) is False
    out = capsys.readouterr().out
    assert out.count("not yet") == len(wrong)
    assert "case 1 of 4 (8 inputs, 10 hidden, 8 outputs: the paper's network): got 178, wanted 278" in out
    assert (
        "case 4 of 4 (3 inputs, 2 hidden, 5 outputs: inputs and outputs of different sizes): "
        "got 25, wanted 27" in out
    )
    assert "calls the library's icubwords_lib.learning.network.param_shapes" in out


def test_direction_report_measures_the_direction_against_the_gradient():
    ts = synthetic_training_set()[:, :8]
    params = [init_params(np.random.default_rng(i), scale=0.5) for i in range(2)]
    loop = TrainingSettings().closed_loop()
    lines = course.direction_report(params, ts, loop).splitlines()
    assert lines[0].endswith("at the 2 trained controllers:") and len(lines) == 3
    from icubwords_lib.learning import bptt

    _, d = bptt.loss_and_training_direction(params[0], ts, loop)
    _, g = bptt.loss_and_exact_gradient(params[0], ts, loop)
    dv, gv = (np.concatenate([a[k].ravel() for k in sorted(a)]) for a in (d, g))
    assert np.linalg.norm(dv - gv) > 0.01 * np.linalg.norm(gv)  # not the gradient
    same = course.direction_report(params, ts, loop.with_feedback_gradient()).splitlines()
    assert same[1].endswith(": 0 to 0 (median 0) %") and same[2].endswith("1.00 to 1.00 (median 1.00)")


def test_figure5_is_drawn_against_the_stop_rule_used(small_training):
    from icubwords_lib.reports import plots_training

    fig = plots_training.figure5(small_training)
    left, right = fig.axes
    labels = [t.get_text() for t in left.get_legend().get_texts()]
    assert (
        "stop rule used: max |err| < 0.1" in labels and "the paper's stop rule E < 0.001 (not used)" in labels
    )
    assert right.get_ylabel() == "epochs until max |err| < 0.1"
    lines = [t.get_text() for t in right.get_legend().get_texts()]
    paper = [
        f"paper, epochs to E < 0.001: {x}" for x in ("fastest 22,695", "most by ~28,000", "slowest 42,254")
    ]
    assert lines == ["not met within 30 epochs", *paper]  # no replication met the rule in 30 epochs
    plt.close(fig)
    printed = train_replications(synthetic_training_set(), 1, 0, TrainingSettings.printed(), max_epochs=5)
    fig = plots_training.figure5(printed)
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert (
        "stop rule used: E < 0.001 (the paper's)" in labels
        and fig.axes[1].get_ylabel() == "epochs until E < 0.001"
    )
    plt.close(fig)
    assert plots_training.stop_rule_text(TrainingSettings(), long=True).startswith(
        "max |err| < 0.1: every output, at every step of every sequence, within 0.1"
    )
    assert "word-less copies" in plots_training.stop_rule_text(
        TrainingSettings(wordless_copies=True), long=True
    )


def test_check_closed_loop_input(capsys):
    ts = synthetic_training_set()
    assert course.check_closed_loop_input(solutions.ex2_3_closed_loop_input, ts) is True
    assert course.check_closed_loop_input(None, ts) is False
    assert course.check_closed_loop_input(lambda s, y: 0.9 * s + 0.1 * y, ts) is False  # weights swapped
    assert (
        course.check_closed_loop_input(lambda s, y: 0.1 * s + 0.9 * y, ts) is False
    )  # the word at every step
    assert course.check_closed_loop_input(lambda s, y: None, ts) is False
    assert course.check_closed_loop_input(lambda s, y: 1 / 0, ts) is False
    out = capsys.readouterr().out
    assert out.count("not yet") == 5 and "ZeroDivisionError" in out and "off by up to 0.1" in out


def test_check_output_delta(capsys):
    assert course.check_output_delta(solutions.ex2_4_output_delta) is True
    assert course.check_output_delta(None) is False
    assert course.check_output_delta(lambda a, b: a - b) is False
    assert course.check_output_delta(lambda a, b: "x") is False
    assert capsys.readouterr().out.count("not yet") == 3


# ---------------------------------------------------------------- 03
def test_open_loop_run_is_cached_and_word_rules(controllers):
    run = course.open_loop_run(controllers[0], "box", word_on=True)
    assert course.open_loop_run(controllers[0], "box", word_on=True) is run
    assert run.word == get_object("box").word and run.inputs[0, 6] == 0.1  # as in training
    noling = course.open_loop_run(controllers[0], "box", word_on=False)
    assert noling.word is None and np.all(noling.inputs[0, 5:] == 0)  # no word given...
    assert np.allclose(noling.inputs[1:, 5:], noling.outputs[:-1, 5:])  # ...its own word fed back
    probe = course.open_loop_run(controllers[0], "fixed-box", word_on=True)
    assert probe.word is None
    no_round = course.open_loop_run(controllers[0], "box", word_on=False, roundness_on=False)
    assert np.all(no_round.inputs[:, 4] == 0)


def test_plot_and_success_report(controllers):
    run = course.open_loop_run(controllers[0], "sphere")
    fig = course.plot_open_loop(run)
    words, arm = fig.axes
    t = run.trial.t
    drawn = {line.get_label(): line for line in words.get_lines()}
    for i in range(3):  # the three word outputs, then the roundness prediction
        np.testing.assert_array_equal(drawn[f"linguistic_output_{i + 1}"].get_ydata(), run.outputs[:, 5 + i])
    np.testing.assert_array_equal(drawn["roundness prediction"].get_ydata(), run.outputs[:, 4])
    assert words.get_title() == f"sphere: label {run.label}"
    if run.trial.first_contact is not None:  # the dashed line at the first contact
        assert list(words.get_lines()[-1].get_xdata()) == [t[run.trial.first_contact]] * 2
    shoulder_read, shoulder_out, touch = arm.get_lines()
    np.testing.assert_array_equal(shoulder_read.get_ydata(), run.inputs[:, 0])
    np.testing.assert_array_equal(shoulder_out.get_ydata(), run.outputs[:, 0])
    np.testing.assert_array_equal(touch.get_ydata(), run.inputs[:, 3])
    assert all(np.array_equal(line.get_xdata(), t) for line in (shoulder_read, shoulder_out, touch))
    plt.close(fig)
    text = course.success_report(run, 0)
    rows = text.splitlines()[1:-1]  # the header, one row per word, the verdict
    assert [r.split()[0] for r in rows] == ["word1", "word2", "word3"]
    assert [float(r.split()[2]) for r in rows] == [1.0, 0.0, 0.0]  # the desired one-hot word of the sphere
    assert text.splitlines()[-1].endswith(str(run.success(0)))
    assert word_success(run.word_outputs[-1], 0) == run.success(0)
    assert word_success([0.95, 0.05, 0.1], 0) and not word_success([0.95, 0.05, 0.11], 0)


def test_conditions_table():
    text = course.conditions_table("size", controller=0, n=4)
    lines = text.splitlines()
    assert len(lines) == 5 and lines[1].split()[1] == "sphere" and lines[2].split()[1] == "box"
    scales = [float(x.split()[-1]) for x in lines[1:]]
    assert all(0.8 <= s <= 1.2 for s in scales) and len(set(scales)) == 4
    assert all(x.split()[-1] == "1.000" for x in course.conditions_table("ling", 0, 3).splitlines()[1:])


def test_replication_table_and_speed(results):
    table = course.replication_table(results).splitlines()
    assert table[0].split() == ["rep", "epochs", "ling", "noling", "position", "size"]
    assert table[2].split()[:3] == ["1", "400", "100%"]
    text = course.speed_vs_success(results)
    assert "slowest to train: [0] (900 epochs); fastest: [1] (400 epochs)" in text
    assert "worst in the position test: [0] (60 %); best: [1] (90 %)" in text
    assert "a worst one is a slowest one: True; a best one is a fastest one: True" in text
    assert "Spearman rank correlation (epochs, position success): -1.00" in text


def test_open_loop_view(controllers):
    fig = course.open_loop_view(controllers, 1, "cylinder", False, True)
    assert "NoLing" in fig.axes[0].get_title()
    plt.close(fig)


def test_open_loop_widget_runs_in_the_results_world_and_word_input(controllers, displays, monkeypatch):
    """The widget's trials use the world and the no-word input of the run it is given."""
    seen = []
    real = course.ch03_open_loop.open_loop_run

    def spy(*args):
        seen.append(args)
        return real(*args)

    monkeypatch.setattr(course.ch03_open_loop, "open_loop_run", spy)
    desk = WorldSettings(fixation="desk")
    panel = course.make_open_loop_widget(controllers, desk, False)
    panel.children[2].value = False  # no word at t = 0
    assert [a[-2:] for a in seen] == [(desk, False)] * len(seen) and len(seen) >= 2
    run = real(controllers[0], "sphere", False, True, desk, False)
    assert np.all(run.inputs[:, 5:8] == 0)  # no word input at any cycle


def test_open_loop_callback_shows_one_figure_and_closes_it(controllers, displays):
    course.ch03_open_loop._open_loop_callback(controllers, DEFAULT_SETTINGS, True, 1, "cylinder", False, True)
    assert len(displays) == 1 and isinstance(displays[0], plt.Figure)
    assert displays[0].axes[0].get_title().startswith("controller 1, cylinder, NoLing")
    assert plt.get_fignums() == []


def test_open_loop_callback_closes_its_figure_when_display_fails(monkeypatch, controllers):
    def fail(*_objs, **_kwargs):
        raise RuntimeError("no display")

    monkeypatch.setattr("IPython.display.display", fail)
    plt.close("all")
    with pytest.raises(RuntimeError, match="no display"):
        course.ch03_open_loop._open_loop_callback(
            controllers, DEFAULT_SETTINGS, True, 0, "sphere", True, True
        )
    assert plt.get_fignums() == []


def test_open_loop_widget(controllers, displays):
    panel = course.make_open_loop_widget(controllers)
    assert [c.description for c in panel.children[:-1]] == [
        "controller",
        "object",
        "word at t = 0",
        "roundness input",
    ]
    assert len(displays) == 1  # the first picture, drawn once
    panel.children[0].value = 1
    panel.children[1].value = "box"
    assert len(displays) == 3 and all(isinstance(f, plt.Figure) for f in displays)  # one per change
    assert displays[-1].axes[0].get_title().startswith("controller 1, box")
    assert plt.get_fignums() == []


def test_check_success_fn(capsys):
    assert course.check_success_fn(solutions.ex3_1_is_success) is True
    assert course.check_success_fn(None) is False
    assert course.check_success_fn(lambda w, c: int(np.argmax(w)) == c) is False  # the label is not enough
    assert course.check_success_fn(lambda w, c: w[5]) is False
    out = capsys.readouterr().out
    assert out.count("not yet") == 3 and "IndexError" in out


def test_tied_with_lowest_names_the_conditions_whose_intervals_overlap():
    rates = {"ling": [1.0, 0.98, 0.99, 1.0], "a": [0.2, 0.3, 0.25, 0.2], "b": [0.22, 0.28, 0.3, 0.2]}
    assert course.ch03_open_loop.tied_with_lowest(rates, "a") == ["b"]
    assert course.ch03_open_loop.tied_with_lowest({"a": [0.1, 0.1], "b": [0.9, 0.9]}, "a") == []
    assert course.ch03_open_loop.tied_with_lowest({"a": [0.1], "b": [0.2, 0.3]}, "a") == []


def test_lowest_condition_and_its_check(results, capsys):
    rates = results.generalization.rates
    assert course.lowest_condition(rates) == ["position"]
    assert course.lowest_condition({"a": [0.5, 0.5], "b": [1.0, 0.0], "c": [0.9]}) == ["a", "b"]  # ties
    assert course.check_lowest_condition(solutions.ex3_2_lowest_condition, rates) is True
    assert course.check_lowest_condition(None, rates) is False
    assert course.check_lowest_condition(lambda r: "position", rates) is False  # hard-coded: case 2 differs
    assert course.check_lowest_condition(lambda r: min(r), rates) is False  # the first name, not the lowest
    assert course.check_lowest_condition(course.lowest_condition, rates) is False  # the library's
    out = capsys.readouterr().out.splitlines()
    assert out[0] == (
        "right: position: 73.3 % on average over 3 controllers; but its 95 % interval over controllers "
        "overlaps those of ling and noling and size, so these conditions are not told apart (the unit that "
        "varies is the controller)"
    )
    assert out[2].startswith("not yet: case 2 of 4 (rates {'ling': [1.0, 1.0], ")
    assert out[2].endswith("got 'position', wanted 'noling'; for a hint: course.show_hint(\"3.2\")")
    assert "use your own code" in out[4]


# ---------------------------------------------------------------- 04
def test_analysis_params_tracks_and_reports(run, controllers):
    assert run.analysis_params is run.controllers[1]
    runs = {"sphere": course.open_loop_run(controllers[0], "sphere", word_on=False)}
    assert runs["sphere"].label_track == solutions.ex4_2_labels_over_time(runs["sphere"])
    assert len(runs["sphere"].label_track) == 30
    assert course.label_tracks_text(runs).startswith("sphere ")
    text = course.hidden_report(run.results)
    assert "72 %" not in text and "70 %" in text and "1.200" in text
    grid = course.meaning_map_text(run.results.meaning.meaning_map).splitlines()
    assert grid[0] == "labels:" and len(grid) == 8
    assert grid[2].split() == ["40", "|", "3", "3"] and grid[3].split() == ["0.2", "|", "1", "2"]
    assert grid[4] == "moved (cm):" and grid[6].split() == ["40", "|", "0.0", "0.0"]
    assert grid[7].split() == ["0.2", "|", "0.0", "3.1"]


def test_static_cues_touch_and_variant_comparison(tmp_path):
    touch = {
        "touched": {"ling": [1.0, 1.0, 1.0], "noling": [1.0, 0.5, 0.0]},
        "touched_by_object": {
            c: {n: v for n in ("sphere", "box", "cylinder")}
            for c, v in {"ling": [1.0, 1.0, 1.0], "noling": [1.0, 0.5, 0.0]}.items()
        },
    }
    default = _course_run(
        tmp_path, fixation="centroid", tilts=(0.43, 0.36, 0.61), probe_rates=([0.1, 0.9, 0.0],) * 3, **touch
    )
    cues = course.static_cues_text(default.results).splitlines()
    assert "centroid fixation" in cues[0] and cues[3].split() == ["cylinder", "0.610", "0.410"]
    assert cues[-1].endswith("0.250")
    rows = course.touch_table(default.results).splitlines()
    assert rows[0].split()[:2] == ["condition", "all"] and rows[0].endswith("controller 1")
    assert rows[2].split()[:2] == ["noling", "50%"] and rows[2].endswith("sphere 50% box 50% cylinder 50%")
    # No variant folder yet: the text says how to make it.
    assert course.load_variant(default) is None
    assert "--fixation base" in course.fixation_comparison_text(default, None)
    variant = make_results(
        fixation="base",
        tilts=(0.49, 0.46, 0.48),
        touched={"ling": [1.0] * 3, "noling": [0.0] * 3},
        probe_labels=(2, 2, 2),
        probe_rates=([0.1, 0.9, 0.0],) * 3,
    )
    folder = tmp_path / course.VARIANT_DIR
    folder.mkdir()
    (folder / "results.json").write_text(json.dumps(variant.to_json()))
    loaded = course.load_variant(default)
    assert loaded == variant
    rows = {
        line[:30].strip(): line[30:].split()
        for line in course.fixation_comparison_text(default, loaded).splitlines()
    }
    assert rows["fixation"] == ["centroid", "base"]
    assert rows["tilt spread at t = 0"] == ["0.250", "0.030"]
    # the share over controllers with its 95 % interval (3 controllers touching 100 %, 50 %, 0 %)
    assert rows["NoLing: hand touched"] == ["50", "%", "[0,", "100]", "0", "%", "[0,", "0]"]
    assert rows["Fig. 7, no roundness, box"] == ["2" * 30, "2" * 30]
    assert rows["Fig. 8, fixed box (paper 3)"] == (
        "3 (all: the paper's label in 0 % [0, 0]) 2 (all: the paper's label in 0 % [0, 0])".split()
    )
    assert rows["no-word runs: word input"] == ["zero", "zero"]  # the default reading's
    three = course.runs_comparison_text([default.results, loaded, default.results]).splitlines()
    assert three[0].split()[1:] == ["centroid", "base", "centroid"]


def test_sweep_text(tmp_path):
    run = _course_run(tmp_path)
    assert "python -m icubwords_lib sweep --out" in course.sweep_text(run)
    from icubwords_lib.findings.judge import RATES
    from icubwords_lib.findings.scores import Scores
    from icubwords_lib.findings.sweep import Cell, SweepResult, SweepSettings

    def cell(reading_id, ling, probes):
        s = Scores(
            dict(zip([f.name for f in RATES], (ling, ling, 1.0, 1 / 3, 2 / 3, 1.0), strict=True)), probes, {}
        )
        return Cell(PaperReading.from_id(reading_id), s, (1,), (True,), 0.0, 0.0)

    right = {"rolling-cylinder": (1, 0, 0), "sliding-cylinder": (0, 1, 0), "fixed-box": (0, 0, 1)}
    wrong = {"rolling-cylinder": (0, 1, 0), "sliding-cylinder": (0, 1, 0), "fixed-box": (0, 1, 0)}
    cells = (cell("desk-given-noise0-zero", 1.0, wrong), cell("desk-wordless-noise0-zero", 1.0, right))
    (tmp_path / "sweep").mkdir()
    (tmp_path / "sweep" / "sweep.json").write_text(json.dumps(SweepResult(SweepSettings(), cells).to_json()))
    lines = course.sweep_text(run).splitlines()
    assert lines[1].startswith("desk-wordless-noise0-zero *") and lines[1].split()[-1] == "0.000"
    assert lines[2].startswith("desk-given-noise0-zero ") and lines[2].split()[-3] == "0.33"  # probes
    assert lines[-1].startswith("default by the rule fixed before the sweep: desk-given-noise0-zero;")
    short = course.sweep_text(run, short=True).splitlines()  # the default and the closest, in words
    assert short[1].startswith("desk-wordless-noise0-zero *")
    assert short[2] == "  (eye on where it stands, no word input, + word-less copies)"
    assert short[4] == "  (eye on where it stands, no word input, the paper's sequences)"
    words = course.reading_in_words(PaperReading("centroid", "feedback", True, 0.1, "roundnoise0.2"))
    assert (
        words == "eye on its centre, its own word fed back, + word-less copies, + noise 0.1, + roundnoise0.2"
    )
    # a sweep.json that is not what 'sweep' writes: one line naming the file, no traceback
    doc = json.loads((tmp_path / "sweep" / "sweep.json").read_text())
    del doc["cells"][0]["scores"]
    (tmp_path / "sweep" / "sweep.json").write_text(json.dumps(doc))
    text = course.sweep_text(run)
    assert text.startswith("sweep file ") and "lacks 'scores'" in text and "\n" not in text


def test_map_run_and_view(controllers):
    run = course.map_run(controllers[0], 90.0, 0.2)
    assert run.trial.object_name == "cylinder-90deg-0.2kg" and run.word is None
    desk = WorldSettings(fixation="desk")
    other = course.map_run(controllers[0], 90.0, 0.2, world=desk, word_feedback=False)
    assert other is not run and not np.array_equal(other.inputs[:, 1:3], run.inputs[:, 1:3])
    assert np.all(other.inputs[:, 5:8] == 0)  # word input 0 at every cycle
    fig = course.map_view(controllers[0], 90.0, 0.2)
    assert fig._suptitle.get_text().startswith("label ")
    plt.close(fig)


def test_map_callback_shows_one_figure_and_closes_it(controllers, displays):
    course.ch04_meaning._map_callback(controllers[0], DEFAULT_SETTINGS, True, 90.0, 0.2)
    assert len(displays) == 1 and isinstance(displays[0], plt.Figure)
    assert displays[0].axes[0].get_title().startswith("lying cylinder, axis 90 deg, 0.2 kg")
    assert plt.get_fignums() == []


def test_map_callback_closes_its_figure_when_display_fails(monkeypatch, controllers):
    def fail(*_objs, **_kwargs):
        raise RuntimeError("no display")

    monkeypatch.setattr("IPython.display.display", fail)
    plt.close("all")
    with pytest.raises(RuntimeError, match="no display"):
        course.ch04_meaning._map_callback(controllers[0], DEFAULT_SETTINGS, True, 0.0, 0.2)
    assert plt.get_fignums() == []


def test_map_widget(controllers, displays):
    desk = WorldSettings(fixation="desk")
    panel = course.make_map_widget(controllers[0], desk, False)
    assert [c.description for c in panel.children[:-1]] == ["angle (deg)", "mass (kg)"]
    assert len(displays) == 1  # the first picture, drawn once
    panel.children[0].value = 90.0
    panel.children[1].value = 3.0
    assert len(displays) == 3 and all(isinstance(f, plt.Figure) for f in displays)  # one per change
    assert displays[-1].axes[0].get_title().startswith("lying cylinder, axis 90 deg, 3 kg")
    assert plt.get_fignums() == []


def test_label_shares_and_their_check(capsys):
    from factories import make_cue_runs

    assert course.label_shares([1, 1, 2, 3]) == (0.5, 0.25, 0.25)
    assert course.label_shares(np.array([3])) == (0.0, 0.0, 1.0)
    for bad in ([], [0, 1], [4]):
        with pytest.raises(InputError, match="labels must be 1, 2 or 3"):
            course.label_shares(bad)
    cue = make_cue_runs()
    fixed = course.clean_labels(cue, "fixed-box")
    assert fixed == [r.label for r in cue.clean if r.object_name == "fixed-box"] and len(fixed) == 4
    assert course.check_label_shares(solutions.ex4_1_label_shares, cue) is True
    shares = course.label_shares(fixed)
    assert course.check_label_shares(lambda labels: shares, cue) is False  # hard-coded: case 2 differs
    assert course.check_label_shares(lambda labels: np.bincount(labels, minlength=3)[:3], cue) is False
    assert course.check_label_shares(course.label_shares, cue) is False
    assert course.check_label_shares(solutions.ex4_1_label_shares, None) is False
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("right: with roundness in the input the fixed box gets label 1, 2, 3 from ")
    assert out[1].startswith("not yet: case 2 of 4 (labels [1, 1, 2, 3]): the share of label 1: got 0.25")
    assert out[2].startswith("not yet: case 1 of 4 (the fixed box's labels over 4 controllers): the share")
    assert "use your own code" in out[3] and "cue_runs is None" in out[4]


def test_named_before_contact_count_and_its_check(capsys):
    from factories import make_cue_runs

    from icubwords_lib.experiments.cue_conflict import CueConflictRun

    def run(name, labels, touch):
        return CueConflictRun(name, 0, 0, None, None, None, labels[-1], (0.0, 0.0, 1.0), labels, (), touch)

    hand_made = [
        run("sphere", (1, 1, 2, 2), (0, 0, 1, 1)),  # label 1 at cycle 1, before the touch at 2: named
        run("box", (1, 1, 2, 2), (0, 0, 1, 1)),  # label 1 before contact, the box's is 2: not named
        run("box", (2, 1, 1, 1), (1, 1, 0, 0)),  # touched at cycle 0: no output before it: not named
        run("cylinder", (1, 1, 1, 3), (0, 0, 0, 0)),  # never touched: its last label, 3: named
        run("fixed-box", (3, 3, 1, 1), (0, 1, 0, 0)),  # the probe's paper label 3, before cycle 1: named
    ]
    assert course.named_before_contact_count(hand_made) == 3
    assert course.named_before_contact_count(hand_made[2:3]) == 0  # the one meaning (findings)
    assert course.named_before_contact_count(hand_made[1:2]) == 0
    cue = make_cue_runs()
    train = course.training_object_runs(cue)

    def last_hint(runs):  # exercise 4.3's last hint, word for word, must pass the check
        from icubwords_lib.experiments.cue_conflict import expected_label

        count = 0
        for run in runs:
            touched = [k for k, t in enumerate(run.touch) if t == 1]
            if touched and touched[0] == 0:
                continue
            label = run.cycle_labels[touched[0] - 1] if touched else run.cycle_labels[-1]
            count += label == expected_label(run.object_name)
        return count

    assert course.check_named_before_contact(last_hint, cue) is True
    capsys.readouterr()
    assert len(train) == 12 and {r.object_name for r in train} == {"sphere", "box", "cylinder"}
    assert course.check_named_before_contact(solutions.ex4_3_count_named_before_contact, cue) is True
    want = course.named_before_contact_count(train)

    def final_label(runs):  # the label at the end, not before contact
        from icubwords_lib.experiments.cue_conflict import expected_label

        return sum(r.cycle_labels[-1] == expected_label(r.object_name) for r in runs)

    assert course.check_named_before_contact(lambda runs: want, cue) is False
    assert course.check_named_before_contact(final_label, cue) is False
    assert course.check_named_before_contact(course.named_before_contact_count, cue) is False
    assert course.check_named_before_contact(None, cue) is False
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith(f"right: {want} of the 12 runs of the training objects are named before")
    assert out[1].startswith("not yet: case 2 of 3 (the probes' 12 runs): got ")
    assert out[2].startswith("not yet: case ") and "wanted" in out[2]
    assert "use your own code" in out[3] and "define a function count_named_before_contact" in out[4]


def test_cue_conflict_runs_are_read_from_the_run_folder(run):
    from factories import make_cue_runs

    assert course.cue_conflict_runs(run) is None
    cue = make_cue_runs(n_controllers=2)
    (run.folder / "cue_conflict.json").write_text(json.dumps({"scores": {}, "result": cue.to_json()}))
    assert course.cue_conflict_runs(run) == cue
    (run.folder / "cue_conflict.json").write_text(json.dumps({"scores": {}}))
    with pytest.raises(InputError, match="holds no cue-conflict runs"):
        course.cue_conflict_runs(run)


def test_closest_weaknesses_text(run):
    from factories import make_cue_runs

    from icubwords_lib.course.ch04_findings import label_changes

    assert label_changes((1, 2, 2, 1, 3)) == 3 and label_changes((2,)) == 0
    cue = make_cue_runs(n_controllers=3)
    lines = course.closest_weaknesses_text(run, cue).splitlines()
    assert lines[0] == (
        "training: 2 of 3 controllers meet the stop rule (every output within 0.1); "
        f"1 ran to the cap of {run.results.training.settings.max_epochs:,} epochs"
    )
    assert lines[1].startswith("word given (Ling): success ") and lines[1].endswith("(the paper: 100 %)")
    assert lines[2] == (
        "analysis controller 1, roundness in the input: rolling-cylinder label 1, sliding-cylinder label 2, "
        "fixed-box label 3: the paper's label for 3 of 3 probes"
    )
    fixed = course.clean_labels(cue, "fixed-box").count(3)
    assert lines[3].startswith("all 3 controllers, roundness in the input: the paper's label for ")
    assert lines[3].endswith(f"fixed-box {fixed} of 3")
    sphere = label_changes(run.results.meaning.figure7.with_roundness["sphere"].label_track)
    assert lines[4].startswith("Figure 7 (controller 1, no word), with roundness, label changes in 15 s: ")
    assert lines[4].endswith(f"sphere {sphere}") and sphere == 2
    assert len(course.closest_weaknesses_text(run, None).splitlines()) == len(lines) - 1


def test_arm_stopped_figure_from_real_trials(trials):
    from icubwords_lib.reports import plots_experiments
    from icubwords_lib.sim.recording import run_trial

    fixed = run_trial("fixed-box", frames=True, frame_size=(64, 48), frame_cycles={20})
    shown = [trials["rolling-cylinder"], fixed]
    assert fixed.sensors[-1, 0] > 0.2 and trials["rolling-cylinder"].sensors[-1, 0] < 0.05  # stopped short
    fig = plots_experiments.arm_stopped_figure(shown, fixed="fixed-box")
    left, right = fig.axes
    assert left.get_ylabel() == "shoulder (read, 0-1)" and len(left.get_legend().get_texts()) == 2
    assert f"shoulder {fixed.sensors[-1, 0]:.2f}" in left.get_title()
    assert right.get_title().startswith(f"fixed-box at t = {fixed.t[20]:.1f} s")
    assert right.images[0].get_array().shape == (48, 64, 3)
    plt.close(fig)
    with pytest.raises(InputError, match="no trial of 'fixed-box'"):
        plots_experiments.arm_stopped_figure(shown[:1])
    with pytest.raises(InputError, match="has no pictures"):
        plots_experiments.arm_stopped_figure([trials["fixed-box"]])


def test_word_output_plots_say_what_their_y_axis_is(controllers):
    fig = course.plot_open_loop(course.open_loop_run(controllers[0], "box", word_on=False))
    assert fig.axes[0].get_ylabel() == "output (activation)"
    assert fig.axes[1].get_ylabel() == "shoulder, touch (0-1)"
    plt.close(fig)


def test_check_label_track(controllers, capsys):
    runs = {n: course.open_loop_run(controllers[1], n, word_on=False) for n in ("sphere", "box")}
    assert course.check_label_track(solutions.ex4_2_labels_over_time, runs) is True
    assert course.check_label_track(None, runs) is False
    assert course.check_label_track(lambda r: [1] * 3, runs) is False
    assert course.check_label_track(lambda r: 5, runs) is False
    assert course.check_label_track(lambda r: r.nothing, runs) is False
    assert capsys.readouterr().out.count("not yet") == 4


# ---------------------------------------------------------------- 05
def test_zero_unit_and_relabel():
    ts = synthetic_training_set()
    z = course.zero_unit(ts, "touch")
    assert np.all(z[..., 3] == 0) and np.array_equal(z[..., :3], ts[..., :3]) and ts[..., 3].max() == 1
    r = course.relabel(ts, (0, 0, 2))
    assert np.array_equal(r[:, 0, 5:], np.eye(3)[[0, 0, 2, 0, 0, 2]])
    assert np.array_equal(r[..., :5], ts[..., :5])
    assert np.array_equal(course.relabel(ts, (0, 1, 2)), ts)


def test_train_variant_and_unit_errors():
    ts = synthetic_training_set()
    result = course.train_variant(ts, replications=2, max_epochs=20)
    assert result.n_replications == 2 and result.epochs.max() <= 20
    lines = course.unit_errors(result, ts).splitlines()
    assert len(lines) == 3 and lines[0].split()[1:3] == ["shoulder", "neck_pan"]
    # in the closed loop the controllers were trained in: the largest unit error is training's max |err|
    other = ClosedLoopSpec(word_after_start="recorded", mix_start_word=False)
    for r, line in enumerate(lines[1:]):
        params = unstack_params(result.params, r)
        fwd = forward_closed_loop(params, ts, result.settings.closed_loop())
        err = np.abs(fwd["target"] - fwd["y"]).max(axis=(0, 1))
        assert err.max() == result.max_abs[r] and line.split()[1:] == [f"{e:.3f}" for e in err]
        fwd_other = forward_closed_loop(params, ts, other)
        assert abs(np.abs(fwd_other["target"] - fwd_other["y"]).max() - result.max_abs[r]) > 1e-6
    small = course.train_variant(ts, replications=1, max_epochs=5, n_hidden=3)
    assert small.params["w_hh"].shape == (1, 3, 3) and small.settings.n_hidden == 3
    assert small.settings.max_epochs == 5 and result.settings.n_hidden == 10


def test_try_object(controllers):
    import dataclasses

    spec = dataclasses.replace(get_object("box"), name="turned-box", size=(0.07, 0.12, 0.07))
    text = course.try_object(controllers[0], spec)
    assert text.startswith("turned-box: first contact") and "-> label" in text


def test_check_zero_unit(capsys):
    ts = synthetic_training_set()
    assert course.check_zero_unit(solutions.ex5_1_without_unit, ts) is True
    assert course.check_zero_unit(None, ts) is False

    def in_place(a, unit):
        a[..., 3] = 0
        return a

    assert course.check_zero_unit(in_place, ts) is False
    assert ts[..., 3].max() == 1  # restored
    assert course.check_zero_unit(lambda a, u: a, ts) is False
    assert capsys.readouterr().out.count("not yet") == 3


def test_check_relabel(capsys):
    ts = synthetic_training_set()
    assert course.check_relabel(solutions.ex5_2_with_words, ts) is True
    assert course.check_relabel(None, ts) is False
    assert course.check_relabel(lambda a, w: a, ts) is False
    assert course.check_relabel(lambda a, w: 1 / 0, ts) is False
    assert capsys.readouterr().out.count("not yet") == 3


def test_load_stored_run_reads_a_committed_run_without_computing(tmp_path):
    root = course.CourseRun(None, [], None, Path(__file__).resolve().parents[1] / "figures")
    v02 = course.load_stored_run(root, course.V02_DIR)
    assert len(v02.controllers) == 10 and v02.world.eye_width == 64 and v02.word_feedback
    assert v02.folder.name == course.V02_DIR
    assert course.load_stored_run(course.CourseRun(None, [], None, tmp_path), "nothing") is None


def test_touching_controller_picks_one_whose_hand_touches(tmp_path):
    """Figure 7's controller touches every training object in its six runs, when one does."""
    from icubwords_lib.experiments import analysis

    run = _course_run(tmp_path)
    chosen = course.touching_controller(run)

    def touches_all(r: int) -> bool:
        return all(
            t.trial.first_contact is not None
            for rin in (True, False)
            for t in analysis.word_runs(run.controllers[r], roundness_input=rin).values()
        )

    if any(touches_all(r) for r in range(3)):
        assert touches_all(chosen)
    text = course.touching_text(run.results, chosen)
    assert text.startswith(f"controller {chosen}:") and text.count("%") == 3


def test_widgets_carry_a_picture_of_their_default_view(controllers, displays):
    """Where a widget cannot be drawn (a static copy, an unrun committed cell), its PNG is shown."""
    import base64

    panel = course.make_open_loop_widget(controllers)
    bundle = panel._repr_mimebundle_()
    assert "application/vnd.jupyter.widget-view+json" in bundle
    png = base64.b64decode(bundle["image/png"])
    assert png.startswith(b"\x89PNG") and len(png) > 5000
    assert plt.get_fignums() == []  # drawing the picture left no figure open


def test_eyes_open_text_marks_the_readings_that_meet_the_target(tmp_path):
    run = _course_run(tmp_path)
    assert "docs/eyes_open.md" in course.eyes_open_text(run)
    from icubwords_lib.base.intervals import Interval
    from icubwords_lib.experiments.protocol import eyes_open_readings
    from icubwords_lib.findings.judge import RATES
    from icubwords_lib.findings.scores import Scores
    from icubwords_lib.findings.sweep import Cell, SweepResult, SweepSettings

    def cell(reading, low):
        rates = dict(zip([f.name for f in RATES], (1.0, 1.0, 1.0, 1 / 3, 2 / 3, 1.0), strict=True))
        s = Scores(rates, {p: (0, 0, 1) for p in PROBE_OBJECTS}, {})
        iv = {f"probe.{p}": Interval(0.5, low, 0.7, 20) for p in PROBE_OBJECTS}
        iv |= {f"probe_no_roundness.{p}": Interval(0.9, 0.8, 1.0, 20) for p in PROBE_OBJECTS}
        return Cell(reading, s, (1,), (True,), 0.0, 0.0, intervals=iv)

    base, nolook = eyes_open_readings()[:2]
    cells = (cell(base, 0.2), cell(nolook, 0.34))
    (tmp_path / "eyes_open").mkdir()
    (tmp_path / "eyes_open" / "sweep.json").write_text(
        json.dumps(SweepResult(SweepSettings(), cells).to_json())
    )
    lines = course.eyes_open_text(run).splitlines()
    assert lines[1].split()[0] == "(base)" and lines[1].split()[-1] == "no"  # 0.20 is not above 1/3
    assert lines[2].split()[0] == "nolook" and lines[2].split()[-1] == "yes"
    assert "0.50 [0.34, 0.70]" in lines[2] and lines[2].split()[-2] == "0.90"


def test_look_and_behaviour_and_verdict_texts_read_the_run(tiny_run):
    from icubwords_lib.experiments.results import Results

    results = Results.from_json(json.loads((tiny_run[0] / "results.json").read_text()))
    text = course.look_and_behaviour_text(results).splitlines()
    assert [line.split()[0] for line in text[1:4]] == list(PROBE_OBJECTS)
    assert [line.split()[1] for line in text[1:4]] == ["1", "2", "3"]  # the paper's labels
    assert text[-1].startswith("above chance with roundness:")
    verdicts = course.verdict_text(results).splitlines()
    assert len(verdicts) % 2 == 0 and "the paper:" in verdicts[0] and "this run:" in verdicts[1]
    no_cue = dataclasses.replace(results, cue_conflict=None)
    assert "no cue-conflict stage" in course.look_and_behaviour_text(no_cue)


def test_cue_swap_run_is_the_cue_conflict_stage_run(controllers):
    """The widget's run of an object with a swapped roundness is the stage's run: the same labels."""
    from icubwords_lib.experiments.cue_conflict import CueConflictSettings, run_cue_conflict

    settings = CueConflictSettings(objects=("fixed-box",), units=("roundness",))
    stage = run_cue_conflict(controllers[:1], settings)
    clean = course.cue_swap_run(controllers[0], "fixed-box", 0)
    assert tuple(clean.label_track) == stage.clean_run("fixed-box", 0).cycle_labels
    for swap in ("twin", "zero"):
        run = course.cue_swap_run(controllers[0], "fixed-box", 0, swap)
        assert run.label == stage.label("fixed-box", "roundness", swap, 0), swap
    zero = course.cue_swap_run(controllers[0], "fixed-box", 0, "zero")
    assert np.all(zero.inputs[:, 4] == 0) and np.any(clean.inputs[:, 4] > 0)
    assert course.cue_swap_run(controllers[0], "fixed-box", 0, "zero") is zero  # cached
    with pytest.raises(InputError, match="swap 'touch' is not allowed"):
        course.cue_swap_run(controllers[0], "fixed-box", 0, "touch")


def test_cue_conflict_widget(controllers, displays):
    panel = course.make_cue_conflict_widget(controllers, DEFAULT_SETTINGS, True, controller=1)
    assert [c.description for c in panel.children[:-1]] == ["controller", "object", "roundness reads"]
    assert panel.children[0].value == 1 and list(panel.children[2].options) == list(course.CUE_SWAPS)
    assert len(displays) == 1  # the first picture, drawn once
    panel.children[2].value = "the twin's look"
    assert len(displays) == 2 and isinstance(displays[-1], plt.Figure)
    title = displays[-1].axes[0].get_title()
    assert title.startswith("controller 1, fixed-box, roundness reads the twin's look (cylinder's)")
    assert displays[-1]._suptitle.get_text().endswith("the paper's label: 3")
    assert plt.get_fignums() == []
    with pytest.raises(InputError, match="swap 'x' is not allowed"):
        course.cue_swap_view(controllers, 0, "fixed-box", "x")
