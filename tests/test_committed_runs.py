"""The committed reference runs are never replaced by a command made under other settings.

Every command that writes is run against a copy of ``figures/`` in the ways that lost or mixed
data before: another reading or fixation into a full run, a quick run, a single stage into a
run folder, a sweep with other settings, and a run whose stage keys were made by an earlier
version of the code (``v0.2-narrow-eye``). Each is refused with one line (exit 2) and every
committed file stays byte for byte as it was; a plain ``reproduce`` of the committed run only
reads it.
"""

from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from conftest import run_main
from icubwords_lib.base.stage_cache import canonical_json, stage_key
from icubwords_lib.experiments.protocol import PaperReading
from icubwords_lib.findings.sweep import SweepSettings
from icubwords_lib.runs import sweep_runner
from icubwords_lib.runs.sweep_files import stored_marker

FIGURES = Path(__file__).resolve().parents[1] / "figures"


def digests(folder: Path) -> dict[str, str]:
    """Every file under ``folder`` (relative path) and the sha256 of its bytes."""
    return {
        str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


@pytest.fixture(scope="module")
def copy(tmp_path_factory):
    """A copy of the committed figures/ and the digests of its files."""
    dst = tmp_path_factory.mktemp("committed") / "figures"
    shutil.copytree(FIGURES, dst)
    return dst, digests(dst)


def commands(c: Path) -> list[list[str]]:
    """Every writing command in a way that would have replaced or mixed committed files."""
    data, ctrl = str(c / "training_set.npz"), str(c / "controllers.npz")
    return [
        ["reproduce", "--out", str(c), "--reading", "centroid-given-noise0-feedback", "--no-progress"],
        ["reproduce", "--out", str(c), "--fixation", "base", "--no-progress"],
        ["reproduce", "--out", str(c), "--quick", "--no-progress"],
        ["reproduce", "--out", str(c / "v0.2-narrow-eye"), "--no-progress"],
        ["reproduce", "--out", str(c / "base-fixation"), "--no-progress"],
        ["record", "--out", str(c), "--cycles", "5", "--no-figures"],
        ["train", "--data", data, "--out", str(c), "--max-epochs", "5", "--no-progress"],
        ["test", "--controllers", ctrl, "--out", str(c), "--trials", "1", "--no-progress"],
        [
            "probe",
            "--controllers",
            ctrl,
            "--out",
            str(c),
            "--controller",
            "0",
            "--trials",
            "1",
            "--no-progress",
        ],
        [
            "sweep",
            "--out",
            str(c / "sweep"),
            "--trials",
            "3",
            "--no-progress",
            "--cells",
            "centroid-given-noise0-zero",
        ],
        ["sweep", "--out", str(c / "sweep"), "--trials", "6", "--no-progress"],
    ]


@pytest.mark.parametrize("index", range(11))
def test_a_command_under_other_settings_is_refused_and_changes_nothing(index, copy, capsys):
    folder, before = copy
    args = commands(folder)[index]
    code, err = run_main(capsys, args)
    assert code == 2, (args, err)
    assert len(err) == 1 and ("--force" in err[0] or "full run" in err[0]), err
    assert digests(folder) == before


def test_the_refusal_names_the_folders_run_and_the_commands(copy, capsys):
    folder, before = copy
    code, err = run_main(capsys, ["reproduce", "--out", str(folder), "--reading", "desk-given-noise0-zero"])
    assert code == 2 and len(err) == 1  # the same reading, the command's default of 10 controllers
    assert "holds a run of reading desk-given-noise0-zero, 30 controllers, 100 trials" in err[0]
    assert "this command asks for reading desk-given-noise0-zero, 10 controllers, 100 trials" in err[0]
    assert digests(folder) == before


def test_reproducing_the_committed_run_only_reads_it(copy, capsys):
    folder, before = copy
    code, _ = run_main(capsys, ["reproduce", "--out", str(folder), "--no-progress"])
    assert code == 0
    assert digests(folder) == before


@pytest.mark.parametrize("name", ["sweep", "eyes_open"])
def test_a_committed_sweep_run_again_with_its_settings_computes_nothing(name, copy, monkeypatch):
    """The committed sweeps' files (written before the sweep wrote stage markers: each holds its
    key's canonical JSON) are read as finished stages; nothing is recorded, trained or run."""
    folder, before = copy
    doc = json.loads((folder / name / "sweep.json").read_text())
    readings = [PaperReading.from_json(c["reading"]) for c in doc["cells"]]

    def ran(task):
        raise AssertionError(f"the sweep computed {task!r}")

    for task in ("_record_task", "_train_task", "run_open_loop"):
        monkeypatch.setattr(sweep_runner, task, ran)
    result = sweep_runner.run_sweep(
        folder / name, readings, SweepSettings(**doc["settings"]), progress=False, log=lambda s: None
    )
    assert [c.reading for c in result.cells] == readings
    assert digests(folder) == before
    for stored in sorted((folder / name).glob("*/*.npz")):  # no marker: the file's key is read
        with np.load(stored, allow_pickle=False) as data:
            raw = str(data["sweep_key"])
        assert canonical_json(json.loads(raw)) == raw  # the text the one key function hashes
        assert stored_marker(stored).key == stage_key(json.loads(raw)), stored
