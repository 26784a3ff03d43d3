"""The reproduce pipeline: stage reuse, resuming after an interruption, identical results, the report."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import psutil
import pytest
from factories import make_results

from conftest import TINY
from icubwords_lib.base.errors import InputError
from icubwords_lib.experiments import analysis
from icubwords_lib.experiments.reproduce_settings import results_world
from icubwords_lib.experiments.results import Meaning, Results
from icubwords_lib.findings import judge
from icubwords_lib.reports import report
from icubwords_lib.reports.plots_experiments import figure6
from icubwords_lib.runs import pipeline, stages
from icubwords_lib.runs.run_folder import Stages, holds_full_run
from icubwords_lib.sim.objects import PROBE_OBJECTS
from icubwords_lib.sim.world import DEFAULT_SETTINGS


def strip_timings(path) -> dict:
    data = json.loads(path.read_text())
    data.pop("timings")
    return data


def test_pipeline_writes_everything(tiny_run):
    out, results = tiny_run
    for name in (
        "training_set.npz",
        "controllers.npz",
        "battery.json",
        "probes.json",
        "results.json",
        "REPRODUCTION.md",
        "fig3_reach_strip.png",
        "fig4_sensors.png",
        "fig5_training.png",
        "fig6_generalization.png",
        "fig7_word_outputs.png",
        "fig8_probes.png",
        "fig_meaning_map.png",
        "fig_hidden_pca.png",
        "cue_conflict.json",
        "fig_cue_conflict.png",
        "fig7_roundness.png",
    ):
        assert (out / name).exists(), name
    r = Results.from_json(json.loads((out / "results.json").read_text()))
    assert r == results  # the file holds what reproduce returned
    assert r.quick is True and "QUICK" in (out / "REPRODUCTION.md").read_text()
    assert [rep.index for rep in r.training.replications] == [0, 1]
    assert all(len(r.generalization.rates[c]) == 2 for c in ("ling", "noling", "position", "size"))
    assert r.meaning.analysis_controller in (0, 1)
    assert Meaning.from_json(json.loads((out / "probes.json").read_text())) == r.meaning
    for probe in ("rolling-cylinder", "sliding-cylinder", "fixed-box"):
        assert r.meaning.probes[probe].label in (1, 2, 3)
        assert sum(r.meaning.probe_statistics[probe].counts) == 2  # 1 trial x 2 controllers
    assert set(r.timings) >= {"record", "train", "test", "meaning", "cue", "total"}
    cue = r.cue_conflict  # the quick run's cue-conflict test: the probes, roundness and touch
    assert cue is not None and len(cue.decides) == 2
    assert {f"label.{p}.{k}" for p in PROBE_OBJECTS for k in ("clean", "zero", "twin")} <= set(cue.scores)
    assert "## What the network listens to" in (out / "REPRODUCTION.md").read_text()


def test_second_run_reuses_and_gives_identical_results(tiny_run):
    out, _ = tiny_run
    before = strip_timings(out / "results.json")
    written = [(out / name).stat().st_mtime_ns for name in ("results.json", "REPRODUCTION.md")]
    messages = []
    pipeline.reproduce(out, TINY, workers=1, show_progress=False, log=messages.append)
    assert sum("reused" in m for m in messages) == len(stages.STAGES) == 5
    assert strip_timings(out / "results.json") == before
    # the report was up to date: not even rewritten (the notebooks do this over the committed figures/)
    assert [(out / name).stat().st_mtime_ns for name in ("results.json", "REPRODUCTION.md")] == written


def _copy_without_meaning(tiny_run, folder: Path) -> Path:
    """A copy of the tiny run as if it had stopped before its meaning stage."""
    shutil.copytree(tiny_run[0], folder)
    for name in ("results.json", "REPRODUCTION.md", "probes.json", ".stage-meaning.json"):
        (folder / name).unlink()
    for name in (*stages.STAGE_OUTPUTS["cue"], ".stage-cue.json"):  # the stage after it
        (folder / name).unlink()
    return folder


KILLABLE_RUN = """
import sys
from icubwords_lib.runs import pipeline
from icubwords_lib.experiments.reproduce_settings import ReproduceSettings
tiny = ReproduceSettings(replications=2, trials=1, probe_trials=1, max_epochs=30, quick=True)
pipeline.reproduce(sys.argv[1], tiny, workers=2, show_progress=False)
"""


def test_an_interrupted_or_killed_stage_is_redone_with_the_same_results_and_leaves_nothing(
    tiny_run, tmp_path, monkeypatch
):
    """A copy of the tiny run without its meaning stage: Ctrl-C in that stage (in this process) leaves the
    folder as it was; a run killed in it (a subprocess) leaves no worker; the next run redoes only that
    stage, gives the same results and leaves no temporary file."""
    reference = strip_timings(tiny_run[0] / "results.json")
    out = _copy_without_meaning(tiny_run, tmp_path / "run")
    before = sorted(p.name for p in out.iterdir())

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(stages, "meaning_stage", interrupted)
    with pytest.raises(KeyboardInterrupt):
        pipeline.reproduce(out, TINY, workers=1, show_progress=False, log=lambda s: None)
    monkeypatch.undo()
    assert sorted(p.name for p in out.iterdir()) == before  # no marker, no results.json
    proc = subprocess.Popen(
        [sys.executable, "-c", KILLABLE_RUN, str(out)],
        env=dict(os.environ, MPLBACKEND="Agg"),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    parent = psutil.Process(proc.pid)
    deadline = time.monotonic() + 120
    while len(parent.children()) < 2:  # kill it once the meaning stage's workers run
        assert proc.poll() is None and time.monotonic() < deadline
        time.sleep(0.02)
    workers = parent.children()
    proc.kill()
    proc.wait()
    deadline = time.monotonic() + 10
    while not all(_ended(w) for w in workers):  # the workers end with their parent
        assert time.monotonic() < deadline, "worker processes outlived their killed parent"
        time.sleep(0.05)
    assert not (out / ".stage-meaning.json").exists() and not (out / "results.json").exists()
    messages = []
    pipeline.reproduce(out, TINY, workers=1, show_progress=False, log=messages.append)
    assert [m for m in messages if "up to date" in m] == [
        f"[{s}] up to date, reused" for s in ("record", "train", "test")
    ]  # the meaning stage and the cue stage after it run again
    assert "[meaning] running ..." in messages
    assert strip_timings(out / "results.json") == reference
    left = [p.name for p in out.iterdir() if p.name.startswith(".") and not p.name.startswith(".stage-")]
    assert left == []  # no temporary file left behind


def _ended(proc: psutil.Process) -> bool:
    try:
        return proc.status() == psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return True


@pytest.mark.parametrize(
    "name, damage, redone",
    [
        ("battery.json", b"{}", "test"),
        ("fig6_generalization.png", b"\x89PNG\r\n\x1a\n cut short", "test"),
        (".stage-test.json", b"\xff\xfe", "test"),
        ("controllers.npz", b"PK\x03\x04 cut short", "train"),
    ],
)
def test_a_stage_with_damaged_outputs_is_redone(name, damage, redone, tiny_run, tmp_path):
    reference = strip_timings(tiny_run[0] / "results.json")
    out = tmp_path / "run"
    shutil.copytree(tiny_run[0], out)
    (out / name).write_bytes(damage)
    messages = []
    pipeline.reproduce(out, TINY, workers=1, show_progress=False, log=messages.append)
    assert f"[{redone}] running ..." in messages
    assert "[meaning] up to date, reused" in messages  # the redone stage gave the same outputs
    assert strip_timings(out / "results.json") == reference


def test_a_quick_run_never_replaces_a_full_one(tiny_run, tmp_path):
    full = tmp_path / "full"
    full.mkdir()
    (full / "results.json").write_text(json.dumps({"quick": False}))
    (full / "controllers.npz").write_bytes(b"a full run's controllers")
    with pytest.raises(InputError, match="holds a full run"):
        pipeline.reproduce(full, TINY, workers=1, show_progress=False, log=lambda s: None)
    assert (full / "controllers.npz").read_bytes() == b"a full run's controllers"
    started = tmp_path / "started"  # a full run killed before its report: its markers say so
    started.mkdir()
    (started / ".stage-record.json").write_text(json.dumps({"key": "x", "seconds": 1, "quick": False}))
    assert holds_full_run(started) and not holds_full_run(tiny_run[0])
    assert holds_full_run(Path(__file__).resolve().parents[1] / "figures")


@pytest.mark.parametrize(
    "content, fragment",
    [
        (b"\xff\xfe", "not UTF-8"),
        (b"{not json", "not valid JSON"),
        (b"[1, 2]", "no object 'settings'"),
        (json.dumps({"settings": {"world": {"cycle": "abc"}}}).encode(), "cycle 'abc' is not a number"),
    ],
)
def test_a_damaged_results_json_names_itself(content, fragment, tmp_path):
    (tmp_path / "results.json").write_bytes(content)
    with pytest.raises(InputError, match=fragment):
        results_world(tmp_path)
    assert results_world(tmp_path, if_damaged=DEFAULT_SETTINGS) == DEFAULT_SETTINGS


def test_stage_key_change_and_force(tmp_path):
    calls = []
    s = Stages(tmp_path, force=False, log=lambda m: None)
    out = tmp_path / "x.txt"

    def make():
        calls.append(1)
        out.write_text("x")

    assert s.run("a", {"k": 1}, ["x.txt"], make) is True
    assert s.run("a", {"k": 1}, ["x.txt"], make) is False
    # a stage made with other settings is never replaced without --force: nothing is lost
    with pytest.raises(InputError, match="stage 'a' of .* was made with other settings.*give --force"):
        s.run("a", {"k": 2}, ["x.txt"], make)
    assert out.read_text() == "x" and len(calls) == 1
    assert Stages(tmp_path, force=True, log=lambda m: None).run("a", {"k": 2}, ["x.txt"], make) is True
    assert s.run("a", {"k": 2}, ["x.txt"], make) is False
    assert len(calls) == 2


def test_compare_with_paper_verdicts():
    rows = judge.compare_with_paper(make_results())
    assert all(r.verdict == "reproduced" for r in rows), [r for r in rows if r.verdict != "reproduced"]
    paper_rates = make_results().generalization.rates
    bad = make_results(
        rates={**paper_rates, "noling": [0.0, 0.0, 0.0]},
        probe_labels=(1, 2, 1),
        probe_rates=([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]),
    )
    verdicts = {r.finding: r.verdict for r in judge.compare_with_paper(bad)}
    assert verdicts["Ling and NoLing identical for all 10 replications"] == "not reproduced"
    assert verdicts["Figure 8, fixed-box: label 3"] == "not reproduced"
    # 20 points below NoLing: not "slightly"
    wide = make_results(rates={**paper_rates, "position": [0.8, 0.8, 0.8]})
    row = judge.finding_position_size(wide)
    assert row.verdict == "partly"
    assert (
        row.reason
        == "the order is the paper's, but the gaps are 20 and 14 percentage points, more than slight"
    )


def test_compare_with_paper_reports_the_reach_and_when_probes_are_named():
    res = make_results(
        analysis_controller=1,
        touched={"ling": [1.0, 1.0, 1.0], "noling": [1.0, 0.5, 0.0]},
        touched_by_object={
            "ling": {n: [1.0] * 3 for n in ("sphere", "box", "cylinder")},
            "noling": {"sphere": [1.0, 0.0, 0.0], "box": [1.0, 1.0, 0.0], "cylinder": [1.0, 0.5, 0.0]},
        },
        probe_labels=(1, 2, 2),
        probe_rates=([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 1.0, 0.0]),
        probe_tracks={"fixed-box": ([2] * 30, 3.0)},
    )
    reach = judge.finding_reach(res)
    assert reach.verdict == "partly"
    assert "50 % [0, 100] of NoLing trials (sphere 33 %, box 67 %, cylinder 50 %)" in reach.ours
    assert "analysis controller 1: sphere 0 %, box 100 %, cylinder 50 %" in reach.ours
    probe = judge.finding_probe(res, "fixed-box")
    assert probe.verdict == "not reproduced"
    assert probe.reason.startswith("label 2 from t = 0.0 s, before the first contact at 3.0 s")
    late = res.meaning.probes["fixed-box"].__class__(3, (0.0, 0.0, 1.0), (1,) * 10 + (3,) * 20, 3.0)
    assert judge.probe_reason(late, 0.5) == "label 3 from t = 5.0 s, after the first contact at 3.0 s"
    # the time of a cycle is the world's, not a fixed half second
    assert judge.probe_reason(late, 0.25).startswith("label 3 from t = 2.5 s")
    never = late.__class__(2, (0.0, 1.0, 0.0), (2,) * 30, None)
    assert "never touches" in judge.probe_reason(never, 0.5)


def test_compare_with_paper_caveats_a_match_when_every_probe_gets_one_label():
    paper_rates = make_results().generalization.rates
    res = make_results(
        probe_labels=(2, 2, 2),
        probe_rates=([0.0, 1.0, 0.0],) * 3,
        rates={**paper_rates, "noling": [1, 0.5, 1]},
        by_object={"noling": {"sphere": [1, 0.0, 1], "box": [1, 1, 1], "cylinder": [1, 1, 1]}},
    )
    rows = {r.finding: r for r in judge.compare_with_paper(res)}
    sliding = rows["Figure 8, sliding-cylinder: label 2"]
    assert sliding.verdict == "partly"
    assert sliding.reason == "every probe gets label 2, so this match says nothing about meaning"
    ling = rows["Ling and NoLing identical for all 10 replications"]
    assert ling.reason == (
        "without the word at t = 0, 1 controller fails in some trials "
        "(NoLing success: sphere 67 %, box 100 %, cylinder 100 %)"
    )


def test_the_report_of_the_committed_run_is_the_committed_report():
    """The typed results of figures/ give back its results.json and its REPRODUCTION.md."""
    figures = Path(__file__).resolve().parents[1] / "figures"
    for folder in (figures, figures / "base-fixation"):
        data = json.loads((folder / "results.json").read_text())
        results = Results.from_json(data)
        assert json.loads(json.dumps(results.to_json())) == data
        assert Results.from_json(results.to_json()) == results
        text = report.reproduction_report(results, pipeline.sweep_of(folder))
        committed = (folder / "REPRODUCTION.md").read_text()
        table = committed.split("## Stage times")[0]
        assert text.split("## Stage times")[0] == table


def test_static_cues_are_the_first_readings_of_the_recorded_sequences():
    ts = np.zeros((6, 30, 8))
    ts[:3, 0, 2] = [0.4, 0.3, 0.6]  # neck tilt at t = 0
    ts[:3, 0, 4] = [0.87, 0.73, 0.41]  # roundness
    ts[:3, 5, 2] = 1.0  # later readings do not count
    cues = analysis.static_cues(ts)
    assert cues.neck_tilt == {"sphere": 0.4, "box": 0.3, "cylinder": 0.6}
    assert cues.roundness == {"sphere": 0.87, "box": 0.73, "cylinder": 0.41}
    assert cues.tilt_spread == pytest.approx(0.3)


def test_spearman():
    assert analysis.spearman(np.array([1, 2, 3]), np.array([10, 20, 30])) == pytest.approx(1.0)
    assert analysis.spearman(np.array([1, 2, 3]), np.array([3, 2, 1])) == pytest.approx(-1.0)
    assert analysis.spearman([1, 1, 2], [1, 2, 3]) == pytest.approx(np.sqrt(0.75))  # average ranks of ties
    assert np.isnan(analysis.spearman([1, 1, 1], [1, 2, 3]))


def test_figure6_draws_the_touch_bars_beside_the_success_bars(tmp_path):
    rates = {"ling": [1.0, 0.8], "noling": [0.9, 0.7]}
    plain = figure6(rates)
    assert len(plain.axes[0].patches) == 2
    both = figure6(rates, tmp_path / "f6.png", touched={"ling": [0.5, 0.5], "noling": [0.0, 1.0]})
    heights = [round(b.get_height(), 6) for b in both.axes[0].patches]
    assert heights == [90.0, 80.0, 50.0, 50.0]  # success means, then touch means (%)
    assert (tmp_path / "f6.png").stat().st_size > 0
    plt.close("all")
