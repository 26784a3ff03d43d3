"""Tests of the ``train`` command: a short run, and one-line errors with exit status 2."""

from pathlib import Path

import numpy as np
import pytest

from conftest import run_main
from icubwords_lib.cli import commands
from icubwords_lib.learning.files import load_controllers
from icubwords_lib.learning.training import synthetic_training_set

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def data_file(tmp_path):
    path = tmp_path / "ts.npz"
    np.savez(path, training_set=synthetic_training_set())
    return path


def _one_line_error(capsys, argv):
    code = commands.main(argv)
    err = capsys.readouterr().err
    assert code == 2
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


def test_train_short_run(tmp_path, data_file, capsys):
    out = tmp_path / "out"
    code = commands.main(
        [
            "train",
            "--data",
            str(data_file),
            "--out",
            str(out),
            "--replications",
            "2",
            "--max-epochs",
            "30",
            "--no-progress",
        ]
    )
    assert code == 0
    printed = capsys.readouterr().out
    assert "epochs" in printed and len(printed.splitlines()) >= 3
    res = load_controllers(out / "controllers.npz")
    assert res.n_replications == 2 and np.all(res.epochs <= 30)
    assert (out / "fig5_training.png").stat().st_size > 1000


def test_train_another_network_size(tmp_path, data_file, capsys):
    out = tmp_path / "h4"
    args = ["train", "--data", str(data_file), "--out", str(out), "--replications", "1", "--max-epochs", "5"]
    assert commands.main([*args, "--hidden", "4", "--no-progress"]) == 0
    res = load_controllers(out / "controllers.npz")
    assert res.settings.n_hidden == 4 and res.params["w_hx"].shape == (1, 4, 8)
    assert commands.main([*args, "--input-noise", "0.1", "--no-progress"]) == 0
    assert load_controllers(out / "controllers.npz").settings.input_noise == 0.1
    with pytest.raises(SystemExit) as exc:
        commands.main([*args, "--input-noise", "-1"])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "-1.0 is not allowed; give a number in [0, 1]" in err[0]


def test_bad_arguments(tmp_path, data_file, capsys):
    out = str(tmp_path / "o")
    with pytest.raises(SystemExit) as exc:
        commands.main(["train", "--data", str(data_file), "--out", out, "--replications", "0"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "replications" in err
    with pytest.raises(SystemExit) as exc:
        commands.main(["train", "--data", str(data_file), "--out", out, "--seed", "x"])
    assert exc.value.code == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
    with pytest.raises(SystemExit) as exc:
        commands.main(["train", "--out", out])
    assert exc.value.code == 2
    capsys.readouterr()
    with pytest.raises(SystemExit) as exc:
        commands.main(["train", "--data", str(data_file), "--out", out, "--hidden", "0"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "--hidden" in err


def test_bad_data_files(tmp_path, capsys):
    out = str(tmp_path / "o")
    s = synthetic_training_set()
    cases = {
        "shape.npz": {"training_set": s[:, :, :5]},
        "range.npz": {"training_set": s * 2},
        "nan.npz": {"training_set": np.where(s == 1, np.nan, s)},
        "key.npz": {"x": s},
    }
    for name, arrays in cases.items():
        np.savez(tmp_path / name, **arrays)
        line = _one_line_error(capsys, ["train", "--data", str(tmp_path / name), "--out", out])
        assert "error" in line
    (tmp_path / "junk.npz").write_bytes(b"not a zip file")
    _one_line_error(capsys, ["train", "--data", str(tmp_path / "junk.npz"), "--out", out])
    _one_line_error(capsys, ["train", "--data", str(tmp_path / "none.npz"), "--out", out])


def test_bad_data_values_one_line(tmp_path, capsys):
    np.savez(tmp_path / "bad.npz", training_set=np.full((6, 30, 8), 3.0))
    code, lines = run_main(
        capsys, ["train", "--data", str(tmp_path / "bad.npz"), "--out", str(tmp_path / "o")]
    )
    assert code == 2 and len(lines) == 1 and "bad.npz" in lines[0], lines


def test_train_printed_recipe(tmp_path, data_file, capsys):
    out = tmp_path / "printed"
    argv = ["train", "--data", str(data_file), "--out", str(out), "--recipe", "printed"]
    assert commands.main([*argv, "--replications", "1", "--max-epochs", "3", "--no-progress"]) == 0
    res = load_controllers(out / "controllers.npz")
    assert res.settings.learning_rate == 0.2 and res.settings.loss == "squared" and res.settings.stop == "E"
    with pytest.raises(SystemExit) as exc:
        commands.main([*argv[:-1], "typo"])
    assert exc.value.code == 2
    assert "recipe" in capsys.readouterr().err
