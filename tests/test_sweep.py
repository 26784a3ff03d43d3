"""The sweep of readings: restart, identical results on a Dask cluster, readings and the rule."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from conftest import TINY as TINY_RUN
from icubwords_lib.base.errors import InputError
from icubwords_lib.base.fileio import save_npz
from icubwords_lib.base.intervals import Interval
from icubwords_lib.base.stage_cache import canonical_json, marker_problem, read_marker, stage_key
from icubwords_lib.cli.commands import main
from icubwords_lib.experiments.protocol import PaperReading, grid, reading_ids
from icubwords_lib.findings.scores import Scores, overall_distance
from icubwords_lib.findings.sweep import Cell, SweepSettings, choose_default, load_sweep, rank
from icubwords_lib.runs import stages
from icubwords_lib.runs.sweep_runner import run_sweep

#: Tiny but complete: one controller, 20 epochs, 3 runs per condition of 8 cycles (contact at 6).
TINY = SweepSettings(trials=3, replications=1, max_epochs=20, cycles=8)
CELLS = [PaperReading("desk", "zero", False, 0.0), PaperReading("desk", "feedback", False, 0.0)]


def _cells(path) -> list[dict]:
    """The cells of a sweep.json without their timings."""
    cells = json.loads((path / "sweep.json").read_text())["cells"]
    for c in cells:
        c.pop("seconds")
    return cells


@pytest.fixture(scope="module")
def local_run(tmp_path_factory):
    """The module's run in one process: its folder, its result and its cells (without timings), kept
    before later tests write into the folder."""
    out = tmp_path_factory.mktemp("sweep")
    result = run_sweep(out, CELLS, TINY, workers=1, progress=False, log=lambda s: None)
    return out, result, _cells(out)


def test_grid_has_24_readings_with_shared_trainings():
    readings = grid()
    assert len(readings) == 24 and len({r.cell_id for r in readings}) == 24
    assert len({r.training_id for r in readings}) == 12
    assert sum(not r.beyond_paper for r in readings) == 6


def test_sweep_writes_the_documented_json(local_run):
    out, result, _ = local_run
    data = load_sweep(out / "sweep.json")
    assert [c["reading"] for c in data["cells"]] == [r.to_json() for r in CELLS]
    for c in data["cells"]:
        assert set(c["reading"]) == {"fixation", "noling_word", "wordless_training", "input_noise"}
        s = c["scores"]
        for k in ("ling", "noling", "touch_noling", "named_before_contact", "switch_after_contact"):
            assert 0.0 <= s[k] <= 1.0
        assert set(s["probes"]) == {"rolling-cylinder", "sliding-cylinder", "fixed-box"}
        # 1 controller x 1 run per probe (trials // 3)
        assert all(sum(v) == 1 for v in s["probes"].values())
    assert (out / "sweep.md").read_text().count(
        "| `desk-given-noise0-"
    ) == 4  # two readings in each of the two tables
    assert (out / "sweep_map.png").stat().st_size > 1000
    # the two cells share their training and their Ling runs; each stored file has its stage marker
    assert sorted(p.name for p in (out / "train").iterdir()) == [
        ".stage-desk-given-noise0.json",
        "desk-given-noise0.npz",
    ]
    assert (out / "cells" / "desk-given-noise0-ling.npz").is_file()
    assert Cell.from_json(data["cells"][0]).scores == result.cells[0].scores


def test_a_half_finished_sweep_is_finished_and_damaged_files_are_redone(local_run, tmp_path):
    out, *_ = local_run
    before = _cells(out)
    train = out / "train" / "desk-given-noise0.npz"
    train_mtime = train.stat().st_mtime_ns
    kept = out / "cells" / "desk-given-noise0-ling.npz"
    kept_mtime = kept.stat().st_mtime_ns
    (out / "cells" / "desk-given-noise0-zero.npz").unlink()  # not run yet
    (out / "cells" / "desk-given-noise0-feedback.npz").write_bytes(b"damaged")  # interrupted badly
    (out / "sweep.json").unlink()
    run_sweep(out, CELLS, TINY, workers=1, progress=False, log=lambda s: None)
    assert _cells(out) == before
    assert train.stat().st_mtime_ns == train_mtime  # reused, not retrained
    assert kept.stat().st_mtime_ns == kept_mtime
    assert not [p for p in out.rglob("*") if ".tmp" in p.name]  # no temporary file left behind


def test_other_settings_are_not_reused(local_run, tmp_path):
    out, *_ = local_run
    other = SweepSettings(trials=4, replications=1, max_epochs=20, cycles=8)
    before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    # without --force, a finished sweep made with other settings is refused and nothing changes
    with pytest.raises(InputError, match="holds a finished sweep of 2 cells made with other settings"):
        run_sweep(out, CELLS[:1], other, workers=1, progress=False, log=lambda s: None)
    (out / "sweep.json").rename(out / "sweep.json.kept")  # an unfinished sweep: its files are refused too
    with pytest.raises(InputError, match="was made with other settings.*give --force"):
        run_sweep(out, CELLS[:1], other, workers=1, progress=False, log=lambda s: None)
    (out / "sweep.json.kept").rename(out / "sweep.json")
    assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before
    result = run_sweep(out, CELLS[:1], other, workers=1, progress=False, log=lambda s: None, force=True)
    assert sum(result.cells[0].scores.probes["fixed-box"]) == 1  # 4 // 3 runs per probe
    assert json.loads((out / "sweep.json").read_text())["settings"]["trials"] == 4


def test_two_workers_give_the_same_cells(local_run, tmp_path):
    run_sweep(tmp_path, CELLS, TINY, workers=2, progress=False, log=lambda s: None)
    assert _cells(tmp_path) == local_run[2]


def test_a_dask_cluster_gives_the_same_cells(local_run, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None
    ) as cluster:
        run_sweep(
            tmp_path, CELLS, TINY, scheduler=cluster.scheduler_address, progress=False, log=lambda s: None
        )
    data = json.loads((tmp_path / "sweep.json").read_text())
    assert data["workers"].startswith("Dask scheduler tcp://")
    assert _cells(tmp_path) == local_run[2]


def _cell(fixation, word, wordless, noise, distance_scores, spread=0.05):
    """A cell with these scores whose distance interval reaches ``spread`` either side of its value."""
    ling, probes = distance_scores
    rates = {"ling": ling, "noling": ling, "touch_noling": 1.0, "named_before_contact": 1 / 3}
    s = Scores(
        rates={**rates, "switch_after_contact": 2 / 3, "roundness_dip": 1.0},
        probes={"rolling-cylinder": probes, "sliding-cylinder": (0, 1, 0), "fixed-box": (0, 0, 1)},
        probes_no_roundness={},
    )
    d = overall_distance(s)
    intervals = {"distance": Interval(d, max(0.0, d - spread), d + spread, 10)}
    return Cell(PaperReading(fixation, word, wordless, noise), s, (1,), (True,), 0.0, 0.0, intervals)


def test_the_rule_prefers_the_text_in_a_tie_and_keeps_readings_beyond_the_paper_apart():
    close = _cell("centroid", "feedback", False, 0.0, (1.0, (1, 0, 0)))
    tied = _cell("desk", "zero", False, 0.0, (0.99, (1, 0, 0)))  # distance 0.0025 larger, intervals overlap
    worse = _cell("base", "zero", False, 0.0, (0.5, (1, 0, 0)))
    beyond = _cell("desk", "zero", True, 0.0, (1.0, (1, 0, 0)))
    assert [c.reading for c in rank([close, tied, worse])][:2] == [tied.reading, close.reading]
    choice = choose_default([close, tied, worse, beyond])
    assert choice["default"] == "desk-given-noise0-zero"
    assert choice["runner_up"] == "centroid-given-noise0-feedback"
    assert choice["closest_overall"] == "desk-wordless-noise0-zero"
    assert choice["tied"] == ["desk-given-noise0-zero", "centroid-given-noise0-feedback"]  # in rank order
    far = _cell("desk", "zero", False, 0.0, (0.5, (0, 1, 0)))
    assert choose_default([close, far])["default"] == "centroid-given-noise0-feedback"


def test_a_small_difference_with_intervals_apart_is_no_tie_and_a_large_one_that_overlaps_is():
    close = _cell("centroid", "feedback", False, 0.0, (1.0, (1, 0, 0)), spread=0.0005)
    apart = _cell("desk", "zero", False, 0.0, (0.99, (1, 0, 0)), spread=0.0005)  # 0.0025 away, no overlap
    assert choose_default([close, apart])["default"] == "centroid-given-noise0-feedback"
    wide = _cell("desk", "zero", False, 0.0, (0.5, (0, 1, 0)), spread=0.6)  # far, but its interval overlaps
    assert choose_default([close, wide])["default"] == "desk-given-noise0-zero"


@pytest.mark.parametrize(
    "kwargs",
    [{"fixation": "eye"}, {"noling_word": "none"}, {"wordless_training": 1}, {"input_noise": -0.1}],
)
def test_bad_readings_are_refused(kwargs):
    with pytest.raises(InputError):
        PaperReading(**kwargs)


def test_readings_are_named_and_made_back_from_their_names():
    for cell_id in reading_ids():
        assert PaperReading.from_id(cell_id).cell_id == cell_id
    with pytest.raises(InputError, match="unknown reading"):
        PaperReading.from_id("desk-given-noise0")


@pytest.mark.parametrize(
    "argv",
    [
        ["sweep", "--out", "X", "--cells", "desk-given-noise0-nothing"],
        ["sweep", "--out", "", "--trials", "3"],
        ["sweep", "--out", "X", "--trials", "2"],
        ["sweep", "--out", "X", "--trials", "0"],
    ],
)
def test_bad_sweep_command_lines_exit_2(argv, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)  # "X": a folder that must not be made
    with pytest.raises(SystemExit) as exc:
        raise SystemExit(main(argv))
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "error" in err
    assert not (tmp_path / "X").exists()


def test_the_report_is_rewritten_from_the_stored_runs_without_running_them(local_run, tmp_path):

    from icubwords_lib.runs.sweep_runner import rewrite_sweep_report

    out, _, _ = local_run
    copy = tmp_path / "sweep"
    shutil.copytree(out, copy)
    doc = json.loads((copy / "sweep.json").read_text())
    before = [Cell.from_json(c) for c in doc["cells"]]
    doc["wall_seconds"] = 1234.5
    for cell in doc["cells"]:
        cell.pop("intervals")
    (copy / "sweep.json").write_text(json.dumps(doc))
    again = rewrite_sweep_report(copy)
    assert again.wall_seconds == 1234.5
    assert [c.scores for c in again.cells] == [c.scores for c in before]
    assert [c.intervals for c in again.cells] == [c.intervals for c in before]
    assert "distance" in json.loads((copy / "sweep.json").read_text())["cells"][0]["intervals"]
    # the scores are judged again from the runs, not read: a stored score that is not the runs' is
    # replaced, and a score missing from the file (a finding scored since) comes back
    doc["cells"][0]["scores"]["ling"] = 0.123
    del doc["cells"][0]["scores"]["roundness_dip"]
    (copy / "sweep.json").write_text(json.dumps(doc))
    assert [c.scores for c in rewrite_sweep_report(copy).cells] == [c.scores for c in before]
    # runs stored for other settings are refused, naming the file
    other = json.loads((copy / "sweep.json").read_text())
    other["settings"]["seed"] = 7
    (copy / "sweep.json").write_text(json.dumps(other))
    with pytest.raises(InputError, match="made with other settings"):
        rewrite_sweep_report(copy)


def test_a_finished_sweep_run_again_leaves_its_files_as_they_are(tmp_path):
    out = tmp_path / "sweep"
    run_sweep(out, CELLS[:1], TINY, workers=1, progress=False, log=lambda s: None)
    written = {name: (out / name).read_bytes() for name in ("sweep.json", "sweep.md", "sweep_map.png")}
    mtimes = {name: (out / name).stat().st_mtime_ns for name in written}
    again = run_sweep(out, CELLS[:1], TINY, workers=1, progress=False, log=lambda s: None)
    assert {name: (out / name).read_bytes() for name in written} == written  # nothing ran: the same bytes
    assert {name: (out / name).stat().st_mtime_ns for name in written} == mtimes  # not even rewritten
    assert again.wall_seconds == json.loads(written["sweep.json"])["wall_seconds"]


def test_the_sweep_and_reproduce_mark_their_stages_with_the_one_key_function(local_run, tiny_run):
    """A stored file of the sweep and a stage of ``reproduce`` each leave a marker
    (:mod:`icubwords_lib.base.stage_cache`) whose key is :func:`stage_key` of the stage's settings."""
    out, *_ = local_run
    world = PaperReading(fixation="desk").world()
    assert read_marker(out / "record", "desk").key == stage_key(world.to_json())
    for uid in ("desk-given-noise0", "desk-given-noise0-ling"):
        folder = out / ("train" if uid.count("-") == 2 else "cells")
        marker = json.loads((folder / f".stage-{uid}.json").read_text())
        assert marker_problem(marker) is None and set(marker) == {"key", "seconds"}
        with np.load(folder / f"{uid}.npz", allow_pickle=False) as data:
            assert "sweep_key" not in data  # the key is in the marker only
    folder, _ = tiny_run
    run = stages.Run(folder, TINY_RUN, 1, False)
    assert read_marker(folder, "record").key == stage_key(stages.record_key(run))


def test_a_stored_file_from_before_the_markers_is_reused(tmp_path):
    """A sweep file holding its key's canonical JSON (``sweep_key``, as the committed sweeps'
    files do) and no marker is a finished stage: reused, not made again."""
    out = tmp_path / "old"
    run_sweep(out, CELLS[:1], TINY, workers=1, progress=False, log=lambda s: None)
    world = PaperReading(fixation="desk").world()
    record = out / "record" / "desk.npz"
    (out / "record" / ".stage-desk.json").unlink()
    with np.load(record, allow_pickle=False) as data:
        training_set = data["training_set"]
    save_npz(record, training_set=training_set, sweep_key=np.array(canonical_json(world.to_json())))
    before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    run_sweep(out, CELLS[:1], TINY, workers=1, progress=False, log=lambda s: None)
    assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before
    # another key in such a file is refused as a marker's would be
    save_npz(record, training_set=training_set, sweep_key=np.array(canonical_json({"other": 1})))
    (out / "sweep.json").unlink()
    with pytest.raises(InputError, match="desk.npz' was made with other settings.*give --force"):
        run_sweep(out, CELLS[:1], TINY, workers=1, progress=False, log=lambda s: None)


def _hand_built_unit_tasks(reading: PaperReading, part: str, controllers, settings: SweepSettings) -> list:
    """The sweep's open-loop tasks as ``unit_tasks`` built them by hand before it used the battery's
    and the probes' task builders (the reference)."""
    from icubwords_lib.experiments.analysis import probe_offset
    from icubwords_lib.experiments.battery import trial_conditions
    from icubwords_lib.experiments.open_loop import RunTask
    from icubwords_lib.sim.objects import PROBE_OBJECTS, get_object

    test, world, tasks = reading.battery(settings.trials, settings.seed), reading.world(), []

    def add(kind: str, r: int, i: int, name: str, offset: tuple[float, float], roundness: bool) -> None:
        word = get_object(name).word if kind == "ling" else None
        tasks.append(
            RunTask(
                kind,
                r,
                i,
                controllers[r],
                name,
                word,
                offset,
                roundness_input=roundness,
                cycles=settings.cycles,
                world=world,
                word_feedback=test.noling_word_feedback,
            )
        )

    for r in range(len(controllers)):
        if part == "ling":
            for i in range(settings.trials):
                name, offset, _ = trial_conditions("ling", r, i, test, world)
                add("ling", r, i, name, offset, True)
            continue
        for i in range(settings.trials):
            name, offset, _ = trial_conditions("noling", r, i, test, world)
            add("noling", r, i, name, offset, True)
            add("noround", r, i, name, offset, False)
        for name in PROBE_OBJECTS:
            for i in range(settings.probe_trials):
                offset = probe_offset(test, name, r, i)
                add("probe", r, i, name, offset, True)
                add("probe-noround", r, i, name, offset, False)
    return tasks


def test_the_sweep_tasks_of_every_committed_cell_are_those_it_built_by_hand():
    import dataclasses

    from icubwords_lib.learning.network import init_params
    from icubwords_lib.runs.sweep_runner import cell_units, unit_tasks

    data = load_sweep(Path(__file__).resolve().parents[1] / "figures" / "sweep" / "sweep.json")
    for settings in (SweepSettings(**data["settings"]), TINY):
        controllers = [init_params(np.random.default_rng(r)) for r in range(settings.replications)]
        for cell in data["cells"]:
            reading = PaperReading.from_json(cell["reading"])
            for _, part in cell_units(reading):
                ours, reference = (
                    unit_tasks(reading, part, controllers, settings),
                    _hand_built_unit_tasks(reading, part, controllers, settings),
                )
                assert len(ours) == len(reference) > 0
                for a, b in zip(ours, reference, strict=True):
                    for f in dataclasses.fields(a):
                        x, y = getattr(a, f.name), getattr(b, f.name)
                        if f.name == "params":
                            assert x.keys() == y.keys() and all(np.array_equal(x[k], y[k]) for k in x)
                        else:
                            assert type(x) is type(y) and x == y, (reading.cell_id, part, f.name)


def test_a_stage_input_is_keyed_by_its_arrays_not_by_how_they_are_stored(tmp_path):
    """``arrays_digest``: the same arrays give the same key stored plain, compressed or in another
    order; one changed value, dtype or name gives another."""
    from icubwords_lib.base.stage_cache import arrays_digest

    arrays = {"w": np.linspace(0.0, 1.0, 12).reshape(3, 4), "n": np.arange(5), "s": np.array("x")}
    np.savez(tmp_path / "plain.npz", **arrays)
    np.savez_compressed(tmp_path / "packed.npz", **dict(reversed(arrays.items())))
    assert (tmp_path / "plain.npz").read_bytes() != (tmp_path / "packed.npz").read_bytes()
    assert arrays_digest(tmp_path / "plain.npz") == arrays_digest(tmp_path / "packed.npz")
    for changed in (
        {**arrays, "w": np.nextafter(arrays["w"], 2.0)},  # every value one ulp up
        {**arrays, "n": arrays["n"].astype(np.int32)},
        {"v": arrays["w"], "n": arrays["n"], "s": arrays["s"]},
    ):
        np.savez(tmp_path / "other.npz", **changed)
        assert arrays_digest(tmp_path / "other.npz") != arrays_digest(tmp_path / "plain.npz")
