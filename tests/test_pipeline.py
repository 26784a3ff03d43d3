"""The reproduce pipeline: stage reuse, resuming after an interruption, identical results, the report."""

from __future__ import annotations

import json

import numpy as np
import pytest

from icubwords_lib import pipeline
from icubwords_lib.pipeline import ReproduceSettings, Stages

TINY = ReproduceSettings(replications=2, trials=1, probe_trials=1, max_epochs=30, quick=True)


def strip_timings(path) -> dict:
    data = json.loads(path.read_text())
    data.pop("timings")
    return data


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    results = pipeline.reproduce(out, TINY, workers=1, show_progress=False, log=lambda s: None)
    return out, results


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
    ):
        assert (out / name).exists(), name
    r = json.loads((out / "results.json").read_text())
    assert r["quick"] is True and "QUICK" in (out / "REPRODUCTION.md").read_text()
    assert len(r["training"]["replications"]) == 2
    assert {"epochs", "converged"} <= set(r["training"]["replications"][0])
    assert all(len(r["generalization"][c]) == 2 for c in ("ling", "noling", "position", "size"))
    assert r["analysis_controller"] in (0, 1)
    for probe in ("rolling-cylinder", "sliding-cylinder", "fixed-box"):
        assert r["probes"][probe]["label"] in (1, 2, 3)
        assert probe in r["probe_statistics"]
    assert set(r["timings"]) >= {"record", "train", "test", "meaning", "total"}


def test_second_run_reuses_and_gives_identical_results(tiny_run):
    out, _ = tiny_run
    before = strip_timings(out / "results.json")
    messages = []
    pipeline.reproduce(out, TINY, workers=1, show_progress=False, log=messages.append)
    assert sum("reused" in m for m in messages) == 4
    assert strip_timings(out / "results.json") == before


def test_interrupted_run_resumes_with_the_same_results(tiny_run, tmp_path, monkeypatch):
    reference = strip_timings(tiny_run[0] / "results.json")
    real = pipeline.meaning_stage

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(pipeline, "meaning_stage", interrupted)
    with pytest.raises(KeyboardInterrupt):
        pipeline.reproduce(tmp_path, TINY, workers=1, show_progress=False, log=lambda s: None)
    assert not (tmp_path / "results.json").exists() and not (tmp_path / ".stage-meaning.json").exists()
    monkeypatch.setattr(pipeline, "meaning_stage", real)
    messages = []
    pipeline.reproduce(tmp_path, TINY, workers=1, show_progress=False, log=messages.append)
    assert any("[train] up to date" in m for m in messages) and any(
        "[meaning] running" in m for m in messages
    )
    assert strip_timings(tmp_path / "results.json") == reference


def test_stage_key_change_and_force(tmp_path):
    calls = []
    s = Stages(tmp_path, force=False, log=lambda m: None)
    out = tmp_path / "x.txt"

    def make():
        calls.append(1)
        out.write_text("x")

    assert s.run("a", {"k": 1}, ["x.txt"], make) is True
    assert s.run("a", {"k": 1}, ["x.txt"], make) is False
    assert s.run("a", {"k": 2}, ["x.txt"], make) is True
    assert Stages(tmp_path, force=True, log=lambda m: None).run("a", {"k": 2}, ["x.txt"], make) is True
    assert len(calls) == 3


def paper_like_results() -> dict:
    reps = [{"epochs": e, "converged": True, "max_abs_error": 0.05} for e in (23000, 30000, 42000)]
    probes = {"rolling-cylinder": 1, "sliding-cylinder": 2, "fixed-box": 3}
    return {
        "quick": False,
        "training": {"replications": reps},
        "generalization": {
            "ling": [1, 1, 1],
            "noling": [1, 1, 1],
            "position": [0.97, 0.93, 0.9],
            "size": [0.97, 0.95, 0.9],
        },
        "figure7": {
            "with_roundness": {
                "sphere": {
                    "label_track": [1, 1, 2, 2, 1],
                    "labels_after_contact": [2, 2, 1],
                    "start_label": 1,
                    "final_label": 1,
                    "first_contact_s": 3.0,
                    "roundness_prediction_before_contact": 0.87,
                    "roundness_prediction_min_after_contact": 0.72,
                }
            }
        },
        "probes": {k: {"label": v} for k, v in probes.items()},
        "probe_statistics": {
            k: {"rates": np.eye(3)[v - 1].tolist(), "counts": (10 * np.eye(3)[v - 1]).astype(int).tolist()}
            for k, v in probes.items()
        },
    }


def test_compare_with_paper_verdicts():
    rows = pipeline.compare_with_paper(paper_like_results())
    assert all(r["verdict"] == "reproduced" for r in rows), [r for r in rows if r["verdict"] != "reproduced"]
    bad = paper_like_results()
    bad["generalization"]["noling"] = [0.0, 0.0, 0.0]
    bad["probes"]["fixed-box"]["label"] = 1
    bad["probe_statistics"]["fixed-box"]["rates"] = [1.0, 0.0, 0.0]
    verdicts = {r["finding"]: r["verdict"] for r in pipeline.compare_with_paper(bad)}
    assert verdicts["Ling and NoLing identical for all 10 replications"] == "not reproduced"
    assert verdicts["Figure 8, fixed-box: label 3"] == "not reproduced"
    wide = paper_like_results()
    wide["generalization"]["position"] = [0.8, 0.8, 0.8]  # 20 points below NoLing: not "slightly"
    row = next(r for r in pipeline.compare_with_paper(wide) if r["finding"].startswith("position variation"))
    assert row["verdict"] == "partly"
    assert (
        row["reason"]
        == "the order is the paper's, but the gaps are 20 and 14 percentage points, more than slight"
    )


def test_compare_with_paper_reports_the_reach_and_when_probes_are_named():
    res = paper_like_results()
    res["analysis_controller"] = 1
    res["generalization"]["touched"] = {"noling": [1.0, 0.5, 0.0]}
    res["generalization"]["touched_by_object"] = {
        "noling": {"sphere": [1.0, 0.0, 0.0], "box": [1.0, 1.0, 0.0], "cylinder": [1.0, 0.5, 0.0]}
    }
    res["probes"]["fixed-box"] = {"label": 2, "label_track": [2] * 30, "first_contact_s": 3.0}
    res["probe_statistics"]["fixed-box"]["rates"] = [0.0, 1.0, 0.0]
    rows = {r["finding"]: r for r in pipeline.compare_with_paper(res)}
    reach = rows["Figure 7 (no word input): the arm reaches and touches the object (at about 3 s)"]
    assert reach["verdict"] == "partly"
    assert "50 % of NoLing trials (sphere 33 %, box 67 %, cylinder 50 %)" in reach["ours"]
    assert "analysis controller 1: sphere 0 %, box 100 %, cylinder 50 %" in reach["ours"]
    probe = rows["Figure 8, fixed-box: label 3"]
    assert probe["verdict"] == "not reproduced"
    assert probe["reason"].startswith("label 2 from t = 0.0 s, before the first contact at 3.0 s")
    late = pipeline._probe_reason({"label_track": [1] * 10 + [3] * 20, "first_contact_s": 3.0})
    assert late == "label 3 from t = 5.0 s, after the first contact at 3.0 s"
    assert "never touches" in pipeline._probe_reason({"label_track": [2] * 30, "first_contact_s": None})


def test_compare_with_paper_caveats_a_match_when_every_probe_gets_one_label():
    res = paper_like_results()
    for name in res["probes"]:
        res["probes"][name]["label"] = 2
        res["probe_statistics"][name]["rates"] = [0.0, 1.0, 0.0]
    res["generalization"]["noling"] = [1, 0.5, 1]
    res["generalization"]["by_object"] = {
        "noling": {"sphere": [1, 0.0, 1], "box": [1, 1, 1], "cylinder": [1, 1, 1]}
    }
    rows = {r["finding"]: r for r in pipeline.compare_with_paper(res)}
    sliding = rows["Figure 8, sliding-cylinder: label 2"]
    assert sliding["verdict"] == "partly"
    assert sliding["reason"] == "every probe gets label 2, so this match says nothing about meaning"
    ling = rows["Ling and NoLing identical for all 10 replications"]
    assert ling["reason"] == (
        "without the word at t = 0, 1 controller fails in some trials "
        "(NoLing success: sphere 67 %, box 100 %, cylinder 100 %)"
    )


def test_static_cues_are_the_first_readings_of_the_recorded_sequences():
    ts = np.zeros((6, 30, 8))
    ts[:3, 0, 2] = [0.4, 0.3, 0.6]  # neck tilt at t = 0
    ts[:3, 0, 4] = [0.87, 0.73, 0.41]  # roundness
    ts[:3, 5, 2] = 1.0  # later readings do not count
    cues = pipeline.static_cues(ts)
    assert cues["neck_tilt"] == {"sphere": 0.4, "box": 0.3, "cylinder": 0.6}
    assert cues["roundness"] == {"sphere": 0.87, "box": 0.73, "cylinder": 0.41}
    assert cues["tilt_spread"] == pytest.approx(0.3)


def test_spearman():
    assert pipeline._spearman(np.array([1, 2, 3]), np.array([10, 20, 30])) == pytest.approx(1.0)
    assert pipeline._spearman(np.array([1, 2, 3]), np.array([3, 2, 1])) == pytest.approx(-1.0)


def test_figure6_draws_the_touch_bars_beside_the_success_bars(tmp_path):
    import matplotlib.pyplot as plt  # noqa: PLC0415

    from icubwords_lib.plots_experiments import figure6  # noqa: PLC0415

    rates = {"ling": [1.0, 0.8], "noling": [0.9, 0.7]}
    plain = figure6(rates)
    assert len(plain.axes[0].patches) == 2
    both = figure6(rates, tmp_path / "f6.png", touched={"ling": [0.5, 0.5], "noling": [0.0, 1.0]})
    heights = [round(b.get_height(), 6) for b in both.axes[0].patches]
    assert heights == [90.0, 80.0, 50.0, 50.0]  # success means, then touch means (%)
    assert (tmp_path / "f6.png").stat().st_size > 0
    plt.close("all")
