"""Hostile input and faults: one line naming the value or file, exit status 2, nothing lost or left behind.

The table of bad command lines and bad files runs ``main([...])`` in this process; only the
tests about the process itself (a kill, a signal, worker processes) start subprocesses.
"""

from __future__ import annotations

import errno
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import psutil
import pytest

from conftest import popen_with_ctrl_c
from icubwords_lib.base import fileio
from icubwords_lib.base.errors import InputError
from icubwords_lib.cli.commands import main
from icubwords_lib.learning.files import load_controllers, save_controllers
from icubwords_lib.learning.training import synthetic_training_set, train_replications
from icubwords_lib.sim import robot
from icubwords_lib.sim.objects import get_object

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> dict[str, Path]:
    """Good and bad input files, by name."""
    d = tmp_path_factory.mktemp("files")
    s = synthetic_training_set()
    np.savez(d / "ts.npz", training_set=s)
    np.save(d / "array.npy", s)
    (d / "array.npy").rename(d / "npy.npz")
    (d / "text.npz").write_text("hello\n")
    (d / "folder.npz").mkdir()
    np.savez(d / "pickled.npz", training_set=np.array([{"a": 1}], dtype=object))
    save_controllers(d / "c.npz", train_replications(s, 2, seed=0, max_epochs=2))
    with np.load(d / "c.npz", allow_pickle=False) as f:
        good = {k: f[k] for k in f.files}
    changes = {
        "settings_list": {"settings_json": np.array("[1, 2]")},
        "settings_number": {"settings_json": np.array(5)},
        "seed_text": {"seed": np.array("zero")},
        "seed_array": {"seed": np.array([1, 2])},
        "epochs_nan": {"epochs": np.array([np.nan, 3.0])},
        "converged_text": {"converged": np.array(["yes", "no"])},
        "epochs_negative": {"epochs": np.array([-5, 3])},
    }
    for name, change in changes.items():
        np.savez(d / f"{name}.npz", **{**good, **change})
    batteries = {
        "empty": {},
        "list": [1, 2, 3],
        "controller_only": {"analysis_controller": 42},
        "string_rates": {
            "conditions": {c: {"rates": ["a", "b"]} for c in ("ling", "noling", "position", "size")}
        },
        "twelve": {"conditions": {c: {"rates": [0.5] * 12} for c in ("ling", "noling", "position", "size")}},
        "good": GOOD_BATTERY,
    }
    for name, content in batteries.items():
        (d / f"b_{name}.json").write_text(json.dumps(content))
    (d / "b_bytes.json").write_bytes(b"\xff\xfe")
    full_run = (ROOT / "figures" / "results.json").read_bytes()  # the committed full run's
    for name, content in (("full", full_run), ("undecodable", b"\xff\xfe"), ("abc", b"x")):
        (d / name).mkdir()
        (d / name / "results.json").write_bytes(content)
    (d / "abc" / "results.json").write_text(json.dumps({"settings": {"world": {"cycle": "abc"}}}))
    (d / "b_garbage.json").write_text("{not json")
    return {p.stem: p for p in d.iterdir()} | {"dir": d}


def _battery_condition(rates: list[float]) -> dict:
    """One condition of a battery summary with every key its readers use."""
    by_object = {name: rates for name in ("sphere", "box", "cylinder")}
    return {"rates": rates, "touched": rates, "by_object": by_object, "touched_by_object": by_object}


#: A battery summary of two controllers with every key its readers use (as ``test`` writes it).
GOOD_BATTERY = {
    "settings": {"trials": 3, "seed": 0},
    "conditions": {c: _battery_condition([0.5, 1.0]) for c in ("ling", "noling", "position", "size")},
}


# (command line with {name} placeholders for the files above, a fragment of the one line)
BAD = [
    # counts out of range, with their bound
    ("simulate --object sphere --cycles 1000000000", "from 2 to 1,000"),
    ("simulate --object sphere --cycles 1", "from 2 to 1,000"),
    ("record --out {tmp} --cycles 1", "from 2 to 1,000"),
    ("train --data {ts} --out {tmp} --hidden 100000", "from 1 to 200"),
    ("train --data {ts} --out {tmp} --replications 1000", "from 1 to 100"),
    ("train --data {ts} --out {tmp} --max-epochs 1000000000", "from 0 to 1,000,000"),
    ("train --data {ts} --out {tmp} --seed 99999999999", "from 0 to 4,294,967,295"),
    ("test --controllers {c} --out {tmp} --trials 1000000", "from 1 to 10,000"),
    ("test --controllers {c} --out {tmp} --workers 1000", "from 1 to 64"),
    ("probe --controllers {c} --out {tmp} --trials 0 --controller 0", "from 1 to 10,000"),
    # empty names: not the current folder
    ("record --out ", "is not a file or folder name"),
    ("train --data {ts} --out ", "is not a file or folder name"),
    ("train --data  --out {tmp}", "is not a file or folder name"),
    ("test --controllers {c} --out ", "is not a file or folder name"),
    # files that are not what they should be
    ("train --data {npy} --out {tmp}", "is not an .npz file"),
    ("train --data {text} --out {tmp}", "is not an .npz file"),
    ("train --data /dev/zero --out {tmp}", "is not a regular file"),
    ("train --data {folder} --out {tmp}", "is a folder"),
    ("train --data {pickled} --out {tmp}", "Python object array"),
    ("test --controllers {ts} --out {tmp}", "lacks"),
    ("test --controllers {settings_list} --out {tmp}", "settings are unreadable"),
    ("test --controllers {settings_number} --out {tmp}", "settings are unreadable"),
    ("test --controllers {seed_text} --out {tmp}", "seed must be one whole number"),
    ("test --controllers {seed_array} --out {tmp}", "seed must be one whole number"),
    ("test --controllers {epochs_nan} --out {tmp}", "epochs has dtype float64"),
    ("test --controllers {converged_text} --out {tmp}", "converged has dtype"),
    ("test --controllers {epochs_negative} --out {tmp}", "epochs must be whole numbers from 0"),
    ("probe --controllers {c} --out {tmp} --battery {b_empty}", "is not a battery summary"),
    ("probe --controllers {c} --out {tmp} --battery {b_list}", "is not a battery summary"),
    ("probe --controllers {c} --out {tmp} --battery {b_controller_only}", "is not a battery summary"),
    ("probe --controllers {c} --out {tmp} --battery {b_string_rates}", "success rates in [0, 1]"),
    ("probe --controllers {c} --out {tmp} --battery {b_twelve}", "holds rates for [12] controllers"),
    ("probe --controllers {c} --out {tmp} --battery {b_bytes}", "not UTF-8"),
    ("probe --controllers {c} --out {tmp} --battery {b_garbage}", "is not valid JSON"),
    ("probe --controllers {c} --out {tmp} --battery {dir}/none.json", "does not exist"),
    # reproduce: nothing lost, damaged results named
    ("reproduce --quick --out {full}", "holds a full run, and a quick run would replace it"),
    ("reproduce --out ", "is not a file or folder name"),
    ("reproduce --out {undecodable}", "not UTF-8"),
    ("reproduce --out {abc}", "cycle 'abc' is not a number"),
    ("reproduce --workers 0", "from 1 to 64"),
]


def one_line_exit_2(argv: list[str], capsys) -> str:
    """Run the command line in this process; assert exit 2 and one error line on stderr; return it.

    Progress lines ("recording ...") may come before it; no traceback may.
    """
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse
        code = exc.code
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if "error:" in ln]
    assert code == 2 and len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


@pytest.mark.parametrize("line, fragment", BAD)
def test_bad_command_lines_and_files(line, fragment, files, tmp_path, capsys):
    names = {k: str(v) for k, v in files.items()} | {"tmp": str(tmp_path / "out")}
    argv = line.format(**names).split(" ")
    assert fragment in one_line_exit_2(argv, capsys)
    assert not any(p.name.startswith(".") for p in tmp_path.rglob("*"))  # no temporary left


def test_a_good_battery_file_is_accepted(files):
    from icubwords_lib.experiments.battery import load_battery_summary

    assert load_battery_summary(files["b_good"], 2)["conditions"]["ling"]["rates"] == [0.5, 1.0]


def test_gui_without_a_display(monkeypatch, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    line = one_line_exit_2(["simulate", "--object", "sphere", "--gui", "--cycles", "2"], capsys)
    assert "needs a display" in line


def test_urdf_cache_under_a_regular_file(tmp_path, monkeypatch, capsys):
    (tmp_path / "file").write_text("x")
    monkeypatch.setenv("ICUBWORDS_CACHE", str(tmp_path / "file" / "cache"))
    robot.reduced_urdf.cache_clear()
    try:
        line = one_line_exit_2(["simulate", "--object", "sphere", "--cycles", "2"], capsys)
    finally:
        robot.reduced_urdf.cache_clear()
    assert "URDF cache folder" in line and "ICUBWORDS_CACHE" in line


def test_a_damaged_cached_urdf_is_rewritten(tmp_path, monkeypatch):
    monkeypatch.setenv("ICUBWORDS_CACHE", str(tmp_path))
    robot.reduced_urdf.cache_clear()
    try:
        path = robot.reduced_urdf().path
        good = path.read_text()
        path.write_text(good[: len(good) // 2])  # truncated by someone else
        robot.reduced_urdf.cache_clear()
        assert robot.reduced_urdf().path.read_text() == good
    finally:
        robot.reduced_urdf.cache_clear()


def test_a_folder_in_the_way_of_an_output(tmp_path, capsys):
    (tmp_path / "training_set.npz").mkdir()
    line = one_line_exit_2(["record", "--out", str(tmp_path), "--cycles", "2", "--no-figures"], capsys)
    assert "training_set.npz" in line and "a folder of that name is in the way" in line


@pytest.mark.parametrize("code, says", [(errno.ENOSPC, "the disk is full"), (errno.EROFS, "read-only")])
def test_a_full_disk_or_read_only_folder_keeps_the_old_file(code, says, tmp_path, monkeypatch, capsys):
    target = tmp_path / "training_set.npz"
    target.write_bytes(b"the old file")

    def refuse(src, dst):
        raise OSError(code, os.strerror(code))

    monkeypatch.setattr(fileio.os, "replace", refuse)
    line = one_line_exit_2(["record", "--out", str(tmp_path), "--cycles", "2", "--no-figures"], capsys)
    assert says in line and "training_set.npz" in line
    assert target.read_bytes() == b"the old file"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["training_set.npz"]  # no temporary left


def test_stale_temporaries_are_removed_and_live_ones_kept(tmp_path):
    dead = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True
    )
    stale = tmp_path / f".battery.{int(dead.stdout)}.abcd1234.icubwords.tmp.json"
    live = tmp_path / f".battery.{os.getpid()}.abcd1234.icubwords.tmp.json"
    # a user's files, some named like the temporaries of other programs: never removed
    users = [
        tmp_path / n for n in (".notes.txt", ".notes.99999999.abc.tmp.txt", f".b.{int(dead.stdout)}.x.tmp")
    ]
    for p in (stale, live, *users):
        p.write_text("x")
    with fileio.atomic_path(tmp_path / "battery.json") as tmp:  # the names the project makes match
        assert fileio._TEMPORARY.match(tmp.name) and tmp.suffix == ".json"
    fileio.ensure_writable_dir(tmp_path)
    assert not stale.exists() and live.exists() and all(p.exists() for p in users)


@pytest.mark.parametrize(
    "make",
    [
        lambda: __import__("icubwords_lib.sim.world", fromlist=["World"]).World([]),
        lambda: __import__("icubwords_lib.sim.world", fromlist=["World"]).World(settings=None),
        lambda: load_controllers(None),
        lambda: __import__("icubwords_lib.sim.objects", fromlist=["x"]).get_object(3),
    ],
)
def test_library_calls_with_wrong_types(make):
    with pytest.raises(InputError):
        make()


@pytest.mark.parametrize(
    "field, value, fragment",
    [
        ("gravity", float("inf"), "gravity inf"),
        ("object_radius", 5.0, "object_radius 5.0"),
        ("object_angle_deg", 89.0, "off the desk"),
        ("cycle", 0.0, "cycle 0.0"),
        ("cycle", float("nan"), "cycle nan"),
        ("cycle", 0.505, "whole multiple of time_step"),
        ("time_step", -1.0, "time_step -1.0"),
        ("solver_iterations", 1e9, "solver_iterations"),
        ("shoulder_speed", 0.0, "shoulder_speed"),
        ("desk_size", (1.0,), "desk_size"),
    ],
)
def test_world_settings_check_themselves(field, value, fragment):
    from icubwords_lib.sim.world import WorldSettings

    with pytest.raises(InputError, match=fragment.replace("(", r"\(")):
        WorldSettings(**{field: value})


@pytest.mark.parametrize(
    "make, fragment",
    [
        (lambda t: t.TrainingSettings(max_epochs=10**9), "max epochs"),
        (lambda t: t.TrainingSettings(learning_rate=float("nan")), "learning rate"),
        (lambda t: t.TrainingSettings(feedback_gradient="yes"), "feedback_gradient"),
        (lambda t: t.TrainingSettings(n_hidden=10**5), "hidden units"),
    ],
)
def test_training_settings_check_themselves(make, fragment):
    from icubwords_lib.learning import training

    with pytest.raises(InputError, match=fragment):
        make(training)


@pytest.mark.parametrize(
    "kw, fragment",
    [
        ({"trials": 10**6}, "trial count"),
        ({"cycles": 1}, "cycle count"),
        ({"jitter": 0.1, "position_range": 0.1}, "position_range"),
        ({"size_range": 0.9}, "size_range"),
        ({"seed": -1}, "seed"),
    ],
)
def test_battery_settings_check_themselves(kw, fragment):
    from icubwords_lib.experiments.battery import BatterySettings

    with pytest.raises(InputError, match=fragment):
        BatterySettings(**kw)


def test_object_specs_check_themselves():
    import dataclasses

    from icubwords_lib.sim.objects import SPHERE

    for change in ({"shape": "cone"}, {"size": (0.1, 0.2)}, {"mass": 0.0}, {"restitution": 2.0}):
        with pytest.raises(InputError):
            dataclasses.replace(SPHERE, **change)


def test_step_rejects_a_target_outside_its_range():
    from icubwords_lib.sim.world import World

    with World("sphere") as w:
        w.reset()
        for bad in (2.0, -0.1, float("nan")):
            with pytest.raises(InputError, match="shoulder target"):
                w.step(bad)
        w.step(1.0)  # the ends of the range are allowed


# ------------------------------------------------------------------ the process itself
def _children(pid: int) -> list[psutil.Process]:
    try:
        return psutil.Process(pid).children(recursive=True)
    except psutil.NoSuchProcess:
        return []


def _gone(proc: psutil.Process) -> bool:
    try:
        return proc.status() == psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return True


def _start_battery(files, out: Path) -> subprocess.Popen:
    """A ``test`` run with 2 workers in a subprocess; returns once both workers run.

    The subprocess gets Ctrl-C's default action, as when started from a terminal: a shell without job
    control starts its background jobs (and so a pytest run in one) with SIGINT ignored, and an ignored
    signal stays ignored in child processes; a caught one is reset to the default.
    """
    args = ["test", "--controllers", str(files["c"]), "--out", str(out), "--trials", "30", "--workers", "2"]
    proc = popen_with_ctrl_c(
        [sys.executable, "-m", "icubwords_lib", *args, "--no-progress"],
        cwd=ROOT,
        env=dict(os.environ, MPLBACKEND="Agg"),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 60
    while len(_children(proc.pid)) < 2:
        assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
        time.sleep(0.02)
    return proc


@pytest.fixture
def start_battery(files):
    """:func:`_start_battery` with this module's files; a run that a failed test left behind is killed."""
    started = []

    def start(out: Path) -> subprocess.Popen:
        started.append(_start_battery(files, out))
        return started[-1]

    yield start
    for proc in started:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()


@pytest.mark.parametrize("sig, code", [(signal.SIGKILL, -9), (signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_workers_end_with_their_parent_and_nothing_is_left(sig, code, start_battery, tmp_path):
    out = tmp_path / "out"
    proc = start_battery(out)
    workers = _children(proc.pid)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == code, err
    if sig != signal.SIGKILL:
        lines = err.strip().splitlines()
        assert len(lines) == 1 and "finished files are kept" in lines[0], err
    deadline = time.monotonic() + 10
    while not all(_gone(w) for w in workers):
        assert time.monotonic() < deadline, [w.pid for w in workers if not _gone(w)]
        time.sleep(0.05)
    assert not (out / "battery.json").exists()
    # the next command in that folder leaves no temporary behind, whatever the kill left
    fileio.ensure_writable_dir(out)
    assert not [p.name for p in out.iterdir() if p.name.startswith(".")]


def test_a_diverged_training_writes_nothing(files, tmp_path, monkeypatch, capsys):
    from icubwords_lib.learning import training

    real = training.train_replications

    def diverging(*args, **kwargs):
        result = real(*args, **kwargs)
        result.params["w_hh"][:] = np.nan
        return result

    monkeypatch.setattr("icubwords_lib.cli.train.train_replications", diverging)
    argv = ["train", "--data", str(files["ts"]), "--out", str(tmp_path), "--max-epochs", "2", "--no-progress"]
    assert "training diverged" in one_line_exit_2(argv, capsys)
    assert list(tmp_path.iterdir()) == []


def test_a_training_set_longer_than_the_bound_is_refused(tmp_path, capsys):
    np.savez(tmp_path / "long.npz", training_set=np.zeros((6, 1001, 8)))
    argv = ["train", "--data", str(tmp_path / "long.npz"), "--out", str(tmp_path / "o")]
    assert "steps 2 to 1,000" in one_line_exit_2(argv, capsys)


#: A stand-in for a 300-cycle simulation (150 simulated seconds): a trial of the same shape and about
#: the same JSON size, so that the test is about the process's output into a closed pipe, not the physics
#: (``test_simulate_json_shape_and_silence`` runs the real simulation in a subprocess).
CANNED_TRIAL = """
import numpy as np
from icubwords_lib.sim.recording import Trial

def canned_trial(obj, cycles=30, **_):
    row = np.linspace(0.1234567890123, 0.9876543210987, 5)
    return Trial(
        obj.name, (0.0, 0.0), 1.0, 0.5 * np.arange(cycles), np.tile(row, (cycles, 1)),
        np.tile(row[:3], (cycles, 1)), np.tile(row[:4], (cycles, 1)), np.zeros((cycles, 3)),
        np.zeros((cycles, 3)), np.tile(row[0], cycles),
    )
"""
PIPED_SIMULATE = f"""
import sys
{CANNED_TRIAL}
from icubwords_lib.cli import world as cli_world
from icubwords_lib.cli.commands import main
cli_world.run_trial = canned_trial
sys.exit(main(sys.argv[1:]))
"""


def test_a_closed_pipe_ends_quietly():
    canned = {}
    exec(CANNED_TRIAL, canned)
    trial = canned["canned_trial"](get_object("sphere"), 300)
    assert len(json.dumps(trial.to_json())) > 80_000  # more than a pipe holds (64 kB)
    proc = subprocess.run(
        [
            "/bin/bash",
            "-c",
            '"$0" -c "$1" simulate --object sphere --cycles 300 --json | head -c 11',
            sys.executable,
            PIPED_SIMULATE,
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.stdout == '{"object": ' and proc.stderr == ""  # 90 kB of JSON into a closed pipe


def test_reproduce_says_what_it_compares_with(tmp_path):
    from icubwords_lib.cli.reproduce import DEFAULT_OUT, comparison_with_reference
    from icubwords_lib.experiments.results import ReproduceSettings
    from icubwords_lib.findings.compare import reference_runs, run_settings

    assert "figures" not in str(DEFAULT_OUT[False]) and DEFAULT_OUT[False] != DEFAULT_OUT[True]
    assert "not compared" in comparison_with_reference(tmp_path, ReproduceSettings().reduced())
    reference = reference_runs()[-1]
    assert "reference run itself" in comparison_with_reference(reference, run_settings(reference))
    assert "does not exist" in one_line_of(
        lambda: comparison_with_reference(tmp_path, run_settings(reference))
    )


def one_line_of(fn) -> str:
    with pytest.raises(InputError) as exc:
        fn()
    return str(exc.value)


def test_a_read_only_urdf_cache_says_what_to_do(tmp_path, monkeypatch):
    def refuse(src, dst):
        raise OSError(errno.EROFS, os.strerror(errno.EROFS))

    monkeypatch.setenv("ICUBWORDS_CACHE", str(tmp_path))
    monkeypatch.setattr(fileio.os, "replace", refuse)
    robot.reduced_urdf.cache_clear()
    try:
        with pytest.raises(InputError, match="read-only.*point ICUBWORDS_CACHE at a writable folder"):
            robot.reduced_urdf()
    finally:
        robot.reduced_urdf.cache_clear()
    assert list(tmp_path.iterdir()) == []


def test_a_killed_worker_gives_one_line(start_battery, tmp_path):
    out = tmp_path / "out"
    proc = start_battery(out)
    _children(proc.pid)[0].kill()  # as the out-of-memory killer would
    _, err = proc.communicate(timeout=60)
    lines = err.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1 and "a worker process ended" in lines[0], err
    assert not (out / "battery.json").exists()
