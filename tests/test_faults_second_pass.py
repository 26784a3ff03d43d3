"""Hostile input, second pass: one writer per folder, files checked for shape, contradictory choices
refused, environment variables and library calls that used to give tracebacks or abort the process.

Command lines run ``main([...])`` in this process (``tests/test_faults.py``'s ``one_line_exit_2``);
only the tests about another process (a lock holder, an environment variable read at import, a
process abort) start subprocesses.
"""

from __future__ import annotations

import copy
import json
import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from test_faults import GOOD_BATTERY, one_line_exit_2

from conftest import popen_with_ctrl_c
from icubwords_lib.base import fileio
from icubwords_lib.base.errors import InputError
from icubwords_lib.base.stage_cache import marker_problem, stage_key
from icubwords_lib.experiments import open_loop
from icubwords_lib.experiments.protocol import reading_ids
from icubwords_lib.experiments.reproduce_settings import results_settings
from icubwords_lib.learning.files import save_controllers
from icubwords_lib.learning.training import synthetic_training_set, train_replications
from icubwords_lib.runs import pipeline
from icubwords_lib.runs.run_folder import Stages

ROOT = Path(__file__).resolve().parents[1]
CELL = reading_ids()[0]
NOTEBOOK_00 = next((ROOT / "notebooks").glob("00_*.ipynb"))


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> dict[str, Path]:
    """Input files with the right syntax and the wrong shape, by name."""
    d = tmp_path_factory.mktemp("shapes")
    s = synthetic_training_set()
    np.savez(d / "ts.npz", training_set=s)
    save_controllers(d / "c.npz", train_replications(s, 2, seed=0, max_epochs=2))
    with np.load(d / "c.npz", allow_pickle=False) as f:
        good = {k: f[k] for k in f.files}
    deep = "[" * 100_000 + "]" * 100_000
    np.savez(d / "settings_deep.npz", **{**good, "settings_json": np.array(deep)})
    np.savez(d / "settings_nan.npz", **{**good, "settings_json": np.array('{"learning_rate": NaN}')})

    def battery(change) -> dict:
        b = copy.deepcopy(GOOD_BATTERY)
        change(b)
        return b

    batteries = {
        "no_by_object": battery(lambda b: b["conditions"]["ling"].pop("by_object")),
        "no_touched": battery(lambda b: b["conditions"]["size"].pop("touched")),
        "touched_text": battery(lambda b: b["conditions"]["noling"].update(touched=["a", "b"])),
        "short_by_object": battery(lambda b: b["conditions"]["ling"]["by_object"].update(box=[0.5])),
        "other_object": battery(lambda b: b["conditions"]["ling"]["by_object"].update(cone=[0.5, 0.5])),
        "no_settings": battery(lambda b: b.pop("settings")),
        "settings_list": battery(lambda b: b.update(settings=[1])),
        "settings_bad": battery(lambda b: b.update(settings={"trials": -3})),
        "extra_condition": battery(lambda b: b["conditions"].update(fly=b["conditions"]["ling"])),
    }
    for name, content in batteries.items():
        (d / f"b_{name}.json").write_text(json.dumps(content))
    (d / "b_good.json").write_text(json.dumps(GOOD_BATTERY))
    (d / "b_deep.json").write_text(deep)
    (d / "b_nan.json").write_text(json.dumps(GOOD_BATTERY).replace("0.5", "NaN", 1))
    (d / "b_inf.json").write_text(json.dumps(GOOD_BATTERY).replace("0.5", "1e400", 1))
    shutil.copy(NOTEBOOK_00, d / "student.ipynb")
    return {p.stem: p for p in d.iterdir()} | {"dir": d}


BAD = [
    # files of the right syntax and the wrong shape
    ("probe --controllers {c} --out {tmp} --battery {b_no_by_object}", "conditions.ling.by_object must be"),
    ("probe --controllers {c} --out {tmp} --battery {b_no_touched}", "conditions.size.touched must be"),
    ("probe --controllers {c} --out {tmp} --battery {b_touched_text}", "conditions.noling.touched must be"),
    (
        "probe --controllers {c} --out {tmp} --battery {b_short_by_object}",
        "by_object.box must be a list of 2",
    ),
    ("probe --controllers {c} --out {tmp} --battery {b_other_object}", "sphere, box, cylinder"),
    ("probe --controllers {c} --out {tmp} --battery {b_no_settings}", "settings must be an object"),
    ("probe --controllers {c} --out {tmp} --battery {b_settings_list}", "settings must be an object"),
    ("probe --controllers {c} --out {tmp} --battery {b_settings_bad}", "not a battery's settings"),
    (
        "probe --controllers {c} --out {tmp} --battery {b_extra_condition}",
        "conditions.fly is not a condition",
    ),
    ("probe --controllers {c} --out {tmp} --battery {b_deep}", "nests 100,000 levels deep; at most 32"),
    ("probe --controllers {c} --out {tmp} --battery {b_nan}", "NaN is not a finite number"),
    ("probe --controllers {c} --out {tmp} --battery {b_inf}", "1e400 is beyond the largest float"),
    ("test --controllers {settings_deep} --out {tmp}", "nests 100,000 levels deep"),
    ("test --controllers {settings_nan} --out {tmp}", "NaN is not a finite number"),
    # empty or contradictory choices
    ("sweep --out {tmp} --cells ", "names no cell"),
    ("sweep --out {tmp} --cells ,", "names no cell"),
    (f"sweep --out {{tmp}} --cells {CELL},", "has an empty item"),
    (f"sweep --out {{tmp}} --cells {CELL},{CELL}", f"names {CELL!r} more than once"),
    ("sweep --out {tmp} --cells nothing", "unknown cell 'nothing'"),
    ("sweep --out {tmp} --scheduler ", "is not a Dask scheduler address"),
    ("sweep --out {tmp} --scheduler localhost", "is not a Dask scheduler address"),
    ("sweep --out {tmp} --scheduler tcp://127.0.0.1:1 --workers 2", "give one of them"),
    ("sweep --out {tmp} --workers 1000", "from 1 to 64"),
    (f"reproduce --out {{tmp}} --reading {CELL} --fixation base", "not allowed with argument --reading"),
    ("train --data {ts} --out {tmp} --input-noise 1e300", "give a number in [0, 1]"),
    ("train --data {ts} --out {tmp} --input-noise 1.01", "sd 1 hides their range"),
    ("train --data {ts} --out {tmp} --threshold 0.01", "ignored by the default recipe"),
    ("grade {student} --timeout 2.5", "'2.5' is not an integer"),
    ("grade {student} --timeout 100000", "from 1 to 86,400"),
    ("grade {student} --write-solved {student}", "is the notebook itself"),
    ("grade {student} --write-solved {dir}/../{dir_name}/student.ipynb", "is the notebook itself"),
    ("grade {student} --write-solved {tmp}/key.ipynb --json", "--json is for grading"),
    ("grade {student} --write-solved {tmp}/key.ipynb --timeout 60", "--timeout is for grading"),
    ("probe --controllers {c} --out {tmp}", "say which controller"),
]


@pytest.fixture
def nothing_runs(monkeypatch):
    """The long computations a refused command line would start fail at once instead (a choice that
    is not refused fails the test in a second, not after an hour of sweep)."""

    def ran(*args, **kwargs):
        raise AssertionError("the command ran instead of refusing")

    for target in (
        "icubwords_lib.runs.sweep_runner.run_sweep",
        "icubwords_lib.cli.reproduce.reproduce",
        "icubwords_lib.cli.train.train_replications",
        "icubwords_lib.course.grading.grade_notebook",
        "icubwords_lib.course.grading.solved_notebook",
        "icubwords_lib.cli.experiments.meaning_stage",
        "icubwords_lib.experiments.battery.run_battery",
    ):
        monkeypatch.setattr(target, ran)


@pytest.mark.parametrize("line, fragment", BAD)
def test_bad_shapes_and_choices(line, fragment, files, tmp_path, capsys, nothing_runs):
    names = {k: str(v) for k, v in files.items()} | {
        "tmp": str(tmp_path / "out"),
        "dir_name": files["dir"].name,
    }
    student = files["student"].read_bytes()
    argv = line.format(**names).split(" ")
    assert fragment in one_line_exit_2(argv, capsys)
    assert not (tmp_path / "out").exists()  # nothing written, not even the folder
    assert files["student"].read_bytes() == student


# ------------------------------------------------------------------ one writer per folder
HOLD = """
import sys, time
from icubwords_lib.base.fileio import writing_into
with writing_into(sys.argv[1]):
    print("holding", flush=True)
    time.sleep(120)
"""


def _hold(folder: Path) -> subprocess.Popen:
    """A process that holds ``folder``'s writer lock (for two minutes, or until killed)."""
    proc = subprocess.Popen(
        [sys.executable, "-c", HOLD, str(folder)], cwd=ROOT, stdout=subprocess.PIPE, text=True
    )
    assert proc.stdout.readline().strip() == "holding"
    return proc


@pytest.mark.parametrize(
    "argv",
    [
        ["record", "--out", "{out}", "--cycles", "2", "--no-figures"],
        ["train", "--data", "{ts}", "--out", "{out}", "--max-epochs", "2", "--no-progress"],
        ["test", "--controllers", "{c}", "--out", "{out}", "--trials", "1", "--no-progress"],
        ["probe", "--controllers", "{c}", "--out", "{out}", "--controller", "0", "--no-progress"],
        ["reproduce", "--out", "{out}", "--quick", "--no-progress"],
        ["sweep", "--out", "{out}", "--cells", CELL, "--no-progress"],
        ["grade", "{student}", "--write-solved", "{out}/key.ipynb"],
    ],
    ids=lambda argv: argv[0],
)
def test_a_second_writer_of_a_folder_refuses(argv, files, tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "mine.txt").write_text("the first writer's")
    holder = _hold(out)
    try:
        names = {k: str(v) for k, v in files.items()} | {"out": str(out)}
        line = one_line_exit_2([a.format(**names) for a in argv], capsys)
    finally:
        holder.kill()
        holder.communicate()
    assert f"output folder {str(out)!r} is being written by process {holder.pid}" in line
    assert "-c" in line  # the holder's command line
    assert sorted(p.name for p in out.iterdir() if not p.name.startswith(".")) == ["mine.txt"]


def test_the_lock_ends_with_its_writer_and_leaves_nothing(tmp_path):
    out = tmp_path / "out"
    holder = _hold(out)
    assert sorted(p.name for p in out.iterdir()) == [fileio.HOLDER_NAME, fileio.LOCK_NAME]
    holder.send_signal(signal.SIGKILL)  # it cannot clean up: the next writer does
    holder.communicate()
    with fileio.writing_into(out) as folder:
        with fileio.writing_into(out):  # a command's own nested calls
            assert folder == out and json.loads((out / fileio.HOLDER_NAME).read_text())["pid"] == os.getpid()
    assert list(out.iterdir()) == []
    holder = _hold(out)  # and once it ended normally, nothing is left either
    holder.send_signal(signal.SIGTERM)
    holder.communicate()
    fileio.ensure_writable_dir(out)
    assert list(out.iterdir()) == []


def test_two_writers_at_once_in_this_process_refuse(tmp_path):
    """A second lock on the same folder from another lock object (as another process would take it)."""
    from filelock import FileLock

    other = FileLock(str(tmp_path / fileio.LOCK_NAME), timeout=0)
    other.acquire()
    try:
        with pytest.raises(InputError, match="is being written by another process"):
            with fileio.writing_into(tmp_path):
                pass
    finally:
        other.release()
    with fileio.writing_into(tmp_path):
        pass


# ------------------------------------------------------------------ JSON within limits
@pytest.mark.parametrize(
    "text, fragment",
    [
        ("[" * 50_000 + "]" * 50_000, "nests 50,000 levels deep; at most 32"),
        ('{"a": ' * 33 + "1" + "}" * 33, "nests 33 levels deep"),
        ('{"seconds": NaN}', "NaN is not a finite number"),
        ('{"seconds": -Infinity}', "-Infinity is not a finite number"),
        ('{"seconds": 1e400}', "1e400 is beyond the largest float"),
        ("{not json", "is not valid JSON"),
    ],
)
def test_json_beyond_the_limits_is_one_line(text, fragment, tmp_path):
    path = tmp_path / "x.json"
    path.write_text(text)
    with pytest.raises(InputError, match=fragment.replace("[", r"\[")):
        fileio.read_json(path, "test")


def test_json_within_the_limits_is_read(tmp_path):
    nested = '{"a": ' * 31 + '"[[[{{"' + "}" * 31  # brackets in strings do not count
    assert fileio.json_depth(nested) == 31
    assert fileio.parse_json(nested, "x")["a"]["a"]["a"] is not None
    assert fileio.parse_json('{"s": 1e308, "t": "NaN"}', "x") == {"s": 1e308, "t": "NaN"}
    for path in ROOT.glob("figures/**/*.json"):  # every committed file
        fileio.read_json(path, "committed")


def test_a_json_file_larger_than_the_limit_is_refused(tmp_path, monkeypatch):
    monkeypatch.setattr(fileio, "MAX_JSON_BYTES", 1000)
    path = tmp_path / "big.json"
    path.write_text(json.dumps(list(range(1000))))
    with pytest.raises(InputError, match="is larger than"):
        fileio.read_json(path, "test")


@pytest.mark.parametrize("value", [float("nan"), float("inf"), -float("inf")])
def test_non_finite_numbers_are_never_written(value, tmp_path):
    path = tmp_path / "results.json"
    path.write_text("the old file")
    with pytest.raises(InputError, match=r"timings\.total .* is not a finite number"):
        fileio.save_json(path, {"timings": {"total": value, "train": 1.0}})
    assert path.read_text() == "the old file" and [p.name for p in tmp_path.iterdir()] == ["results.json"]


# ------------------------------------------------------------------ stage markers
@pytest.mark.parametrize(
    "marker",
    [
        {"key": "K", "seconds": "abc"},
        {"key": "K", "seconds": 1e308},
        {"key": "K", "seconds": -1.0},
        {"key": "K", "seconds": True},
        {"key": "K"},
        {"key": "K", "seconds": 1.0, "quick": "no"},
        {"key": 5, "seconds": 1.0},
        ["K", 1.0],
    ],
)
def test_a_marker_with_fields_of_the_wrong_type_is_redone(marker, tmp_path):
    ran = []
    stages = Stages(tmp_path, force=False, log=lambda s: None)
    k = stage_key({"stage": 1})
    (tmp_path / ".stage-x.json").write_text(json.dumps(_with_key(marker, k)))
    assert stages.run("x", {"stage": 1}, [], lambda: ran.append(1)) is True and ran == [1]
    assert stages.timings["x"] < 60  # the time measured now, not the marker's
    stored = json.loads((tmp_path / ".stage-x.json").read_text())
    assert stored["key"] == k and isinstance(stored["seconds"], float)


def test_a_sound_marker_is_reused(tmp_path):
    stages = Stages(tmp_path, force=False, log=lambda s: None)
    k = stage_key({"stage": 1})
    (tmp_path / ".stage-x.json").write_text(json.dumps({"key": k, "seconds": 12.5, "quick": False}))
    assert stages.run("x", {"stage": 1}, [], lambda: pytest.fail("redone")) is False
    assert stages.timings["x"] == 12.5
    for path in ROOT.glob("figures/**/.stage-*.json"):  # every committed marker is sound
        assert marker_problem(json.loads(path.read_text())) is None, path


def _with_key(marker: object, k: str) -> object:
    return {**marker, "key": k} if isinstance(marker, dict) and marker.get("key") == "K" else marker


# ------------------------------------------------------------------ environment variables
@pytest.mark.parametrize(
    "env, fragment",
    [
        ({"MPLBACKEND": "garbage"}, "MPLBACKEND='garbage' cannot be used (not a matplotlib backend)"),
        ({"MPLBACKEND": "module://no_such_backend"}, "(no such module)"),
        ({"ICUBWORDS_CACHE": "/dev/null"}, "URDF cache folder '/dev/null' cannot be created"),
        ({"ICUBWORDS_CACHE": "x" * 5000}, "cannot be created (File name too long)"),
    ],
)
def test_environment_variables_give_one_line(env, fragment, tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "icubwords_lib", "simulate", "--object", "sphere", "--cycles", "2"],
        cwd=tmp_path,
        env={**os.environ, "PYTHONPATH": str(ROOT), **env},
        capture_output=True,
        text=True,
        timeout=120,
    )
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1 and fragment in lines[0], proc.stderr


# ------------------------------------------------------------------ library calls
ABORTS = """
from icubwords_lib.base.errors import InputError
from icubwords_lib.experiments.open_loop import open_loop_trial
from icubwords_lib.learning.network import init_params
from icubwords_lib.sim.recording import run_trial
import numpy as np
P = init_params(np.random.default_rng(0))
for call in (
    lambda: run_trial("sphere", cycles=2, frames=True, frame_size=(100000, 100000)),
    lambda: open_loop_trial(P, "sphere", cycles=2, frames=True, frame_size=(-1, -1)),
    lambda: run_trial("sphere", cycles=2, frames=True, frame_size=(0, 0)),
):
    try:
        call()
    except InputError as exc:
        print(exc)
"""


def test_picture_sizes_that_aborted_the_process_are_refused():
    proc = subprocess.run(
        [sys.executable, "-c", ABORTS], cwd=ROOT, capture_output=True, text=True, timeout=120
    )
    lines = proc.stdout.strip().splitlines()
    assert proc.returncode == 0 and len(lines) == 3, (proc.returncode, proc.stdout, proc.stderr)
    assert all("frame_size" in ln and "from 16 to 2,048" in ln for ln in lines)


def _params():
    from icubwords_lib.learning.network import init_params

    return init_params(np.random.default_rng(0))


def _calls():
    """(call, fragment of its one line): each gave another exception, a wrong answer or an abort."""
    from icubwords_lib.experiments import analysis, battery
    from icubwords_lib.sim import recording, vision, world

    P = _params()
    quick = battery.BatterySettings(trials=1, cycles=2)
    return [
        (lambda: pipeline.reproduce("unused", settings="quick"), "settings must be a ReproduceSettings"),
        (lambda: results_settings(None), "results folder None is not a folder name"),
        (lambda: battery.run_battery(None), "controllers must be a non-empty list"),
        (lambda: battery.run_battery([], quick), "controllers must be a non-empty list"),
        (lambda: battery.run_battery([{}], quick), "controller 0 lacks"),
        (lambda: battery.run_battery([{**P, "w_hh": P["w_hh"][:2]}], quick), "w_hh has shape"),
        (lambda: battery.run_battery([{**P, "k_y": P["k_y"] * np.nan}], quick), "k_y contains NaN"),
        (lambda: battery.run_battery([P], quick, conditions="ling"), "conditions 'ling' is not allowed"),
        (lambda: open_loop.open_loop_trial(P, "sphere", word=5, cycles=2), "word 5 is not allowed"),
        (lambda: open_loop.open_loop_trial(P, "sphere", word="a", cycles=2), "word 'a' is not allowed"),
        (lambda: open_loop.open_loop_trial(P, "sphere", word=True, cycles=2), "word True is not allowed"),
        (lambda: open_loop.open_loop_trial(None, "sphere", cycles=2), "controller must be a dict"),
        (lambda: open_loop.open_loop_trial(P, "box", word=0, start_word=2.0), "start_word 2.0"),
        (lambda: open_loop.open_loop_trial(P, "box", roundness_input="no"), "roundness_input must be"),
        (lambda: analysis.probe_runs(None), "controller must be a dict"),
        (lambda: analysis.best_in_generalisation(None), "rates must map each of position, size, noling"),
        (lambda: analysis.best_in_generalisation({"position": [], "size": [], "noling": []}), "non-empty"),
        (lambda: world.World("sphere", scale="1"), "scale '1' is not a number"),
        (lambda: world.World("sphere", scale=True), "scale True is not a number"),
        (lambda: world.World("sphere", gui="no"), "gui must be True or False"),
        (lambda: recording.run_trial("sphere", cycles=2, policy=5), "policy 5 is not allowed"),
        (lambda: recording.run_trial("sphere", frames=True, frame_cycles=5), "frame_cycles 5"),
        (lambda: recording.run_trial("sphere", frames=True, frame_size="ab"), "frame_size 'ab'"),
        (lambda: recording.run_trial("sphere", frames=True, frame_size=(320.0, 240)), "frame_size (320.0"),
        (lambda: recording.run_trial("sphere", frames=True, frame_size=(4096, 64)), "from 16 to 2,048"),
        (lambda: recording.save_training_set("x.npz", np.full((6, 30, 8), np.nan)), "NaN or infinite"),
        (lambda: recording.save_training_set("x.npz", np.zeros((2, 2))), "has shape (2, 2)"),
        (lambda: recording.save_training_set("x.npz", [["a"]]), "not an array of numbers"),
        (lambda: vision.roundness(None), "mask must be a 2-d array of booleans"),
        (lambda: vision.roundness(np.ones(5, bool)), "not array of shape (5,)"),
        (lambda: vision.roundness(np.full((4, 4), 7)), "mask must be a 2-d array of booleans"),
        (lambda: vision.centroid(None), "mask must be a 2-d array"),
        (lambda: vision.base_point("mask"), "mask must be a 2-d array"),
    ]


@pytest.mark.parametrize("index", range(len(_calls())))
def test_library_calls_with_wrong_arguments(index, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # where a call would write (it must not)
    call, fragment = _calls()[index]
    with pytest.raises(InputError) as exc:
        call()
    assert fragment in str(exc.value) and "\n" not in str(exc.value)
    assert list(tmp_path.iterdir()) == []


def test_right_arguments_still_work():
    from icubwords_lib.experiments import analysis
    from icubwords_lib.sim import vision, world
    from icubwords_lib.sim.world import World

    with World("sphere", visuals=True) as w:
        w.reset()
        assert w.viewer_image(16, 2048).shape == (2048, 16, 3)
        assert w.eye_picture(64, 48).shape == (48, 64, 3)
    mask = np.zeros((20, 20), int)
    mask[5:15, 5:15] = 1
    assert 0.7 < vision.roundness(mask) < 0.9 and vision.centroid(mask) == (9.5, 9.5)
    run = open_loop.open_loop_trial(_params(), "sphere", word=np.int64(2), cycles=2, start_word=1)
    assert run.inputs.shape == (2, 8) and run.inputs[0, 7] == 1.0
    assert world.World("sphere", scale=np.float32(1.2)).spec.name == "sphere"
    assert analysis.best_in_generalisation({"position": [0.5, 1], "size": [1, 1], "noling": [0, 0]}) == 1


def test_ctrl_c_while_the_library_is_still_importing_is_one_line(tmp_path):
    """SIGINT before the command has started (numpy and pybullet still importing): 130 and one line."""
    import signal
    import subprocess
    import sys
    import time

    proc = popen_with_ctrl_c(
        [
            sys.executable,
            "-m",
            "icubwords_lib",
            "test",
            "--controllers",
            "missing.npz",
            "--out",
            str(tmp_path / "o"),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    time.sleep(0.3)  # python -m icubwords_lib takes about 1 s to import numpy, pybullet and the commands
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    lines = err.strip().splitlines()
    assert proc.returncode == 130 and len(lines) == 1 and "interrupted" in lines[0], (proc.returncode, err)


@pytest.mark.parametrize(
    "angles, masses, fragment",
    [
        ([], [1.0], "angles_deg"),
        ([0.0], [], "masses_kg"),
        ([0.0], [-1.0], "masses_kg"),
        ("ab", [1.0], "angles_deg"),
    ],
)
def test_an_empty_or_bad_meaning_map_grid_is_one_line(angles, masses, fragment):
    from icubwords_lib.experiments import analysis

    with pytest.raises(InputError, match=fragment):
        analysis.meaning_map({}, angles, masses)
