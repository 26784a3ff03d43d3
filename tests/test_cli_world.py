"""Commands record and simulate: outputs, JSON shape, bad input, and no pybullet noise."""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import run_main
from icubwords_lib import __version__
from icubwords_lib.cli.commands import PROG, build_parser, main
from icubwords_lib.learning.network import UNIT_NAMES
from icubwords_lib.sim.objects import TRAINING_OBJECTS
from icubwords_lib.sim.recording import REACH_END, REACH_SPEED
from icubwords_lib.sim.world import DEFAULT_SETTINGS


def test_simulate_json_shape_and_silence():
    """The one end-to-end run of ``python -m icubwords_lib``: pybullet writes to the file descriptors."""
    env = dict(os.environ, MPLBACKEND="Agg")
    args = ["simulate", "--object", "box", "--offset", "0.02", "-0.01", "--json"]
    res = subprocess.run(
        [sys.executable, "-m", "icubwords_lib", *args], capture_output=True, text=True, env=env, timeout=300
    )
    assert res.returncode == 0, res.stderr
    data = json.loads(res.stdout)  # exactly one JSON object, nothing else on stdout
    assert len(data["cycles"]) == 30
    first = data["cycles"][0]
    assert len(first["sensors"]) == 5 and len(first["object_xyz"]) == 3 and len(first["object_quat"]) == 4
    for noise in ("pybullet build time", "b3Warning", "merge", "argv[0]"):
        assert noise not in res.stdout and noise not in res.stderr


def test_simulate_table(capsys):
    assert main(["simulate", "--object", "cylinder", "--cycles", "3"]) == 0
    out = capsys.readouterr().out
    assert "object cylinder" in out and len(out.strip().splitlines()) == 2 + 3


def test_simulate_with_the_analytic_eye_gives_the_same_readings_as_tinyrenderers(capsys):
    """``--eye-renderer analytic``: the box's silhouette is TinyRenderer's on every cycle."""
    tables = []
    for renderer in ("tinyrenderer", "analytic"):
        assert main(["simulate", "--object", "box", "--cycles", "4", "--eye-renderer", renderer]) == 0
        tables.append(capsys.readouterr().out)
    assert tables[0] == tables[1] and len(tables[0].strip().splitlines()) == 2 + 4


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["simulate", "--object", "ball"], "unknown object 'ball'"),
        (["simulate", "--object", "box", "--offset", "0.4", "0"], "off the desk"),
        (["simulate", "--object", "box", "--scale", "-2"], "positive finite"),
        (["simulate", "--object", "box", "--scale", "nan"], "finite"),
        (["simulate", "--object", "box", "--cycles", "0"], "whole number from 2 to 1,000"),
        (["simulate", "--object", "box", "--eye-renderer", "opengl"], "invalid choice: 'opengl'"),
        (["record", "--out", "/proc/icubwords-cannot-write"], "cannot be created"),
    ],
)
def test_bad_input_one_line_exit_2(args, fragment, capsys):
    code, lines = run_main(capsys, args)
    assert code == 2
    assert len(lines) == 1 and fragment in lines[0], lines


def test_record_writes_training_set_atomically(tmp_path):
    assert main(["record", "--out", str(tmp_path), "--no-figures"]) == 0
    with np.load(tmp_path / "training_set.npz", allow_pickle=False) as f:
        ts = f["training_set"]
        assert ts.shape == (6, 30, 8) and ts.dtype == np.float64
        assert tuple(f["unit_names"]) == UNIT_NAMES  # the network's units, in the network's order
        # what made the set: this version of the library, its objects, its world and its reach
        assert str(f["version"]) == __version__
        assert tuple(f["objects"]) == TRAINING_OBJECTS
        assert json.loads(str(f["settings_json"])) == json.loads(json.dumps(DEFAULT_SETTINGS.to_json()))
        assert json.loads(str(f["reach_json"])) == {"reach_speed": REACH_SPEED, "reach_end": REACH_END}
    assert np.all(ts[3:, :, 4] == 0) and np.all(ts[:3, :, 4] > 0.3)
    assert np.array_equal(ts[:3, :, :4], ts[3:, :, :4])
    assert np.array_equal(ts[:, 0, 5:], np.tile(np.eye(3), (2, 1)))
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temporary left behind


def _registered_commands() -> list[str]:
    """The commands the parser knows, in --help's order."""
    (sub,) = [a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction)]
    return list(sub.choices)


def _readme_commands() -> list[str]:
    """The commands of the README's command table (its rows start with | `command ...`)."""
    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text(encoding="utf-8")
    table = readme.split("## The command line", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"^\| `([a-z][a-z-]*)[ `]", table, flags=re.MULTILINE)


def test_every_command_is_documented_and_has_help(capsys):
    """Every registered command is a row of the README's table (and every row is a command), is listed
    by the top-level --help, and prints its own usage line."""
    commands = _registered_commands()
    assert {"record", "simulate", "train", "test", "probe", "reproduce", "sweep", "grade"} <= set(commands)
    assert sorted(_readme_commands()) == sorted(commands)
    with pytest.raises(SystemExit) as exc_info:
        main(["--help"])
    top = capsys.readouterr().out
    assert exc_info.value.code == 0 and all(f"    {cmd} " in top or f"    {cmd}\n" in top for cmd in commands)
    for cmd in commands:
        with pytest.raises(SystemExit) as exc_info:
            main([cmd, "--help"])
        out = capsys.readouterr().out
        assert exc_info.value.code == 0 and out.startswith(f"usage: {PROG} {cmd}"), (cmd, out[:80])
