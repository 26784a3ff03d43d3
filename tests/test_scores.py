"""The scores of a reading: the findings counted over many hand-made runs, their distances and
intervals, and loading a sweep file written before a score existed."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest
from factories import run_record as run

from icubwords_lib.experiments.open_loop import RunRecord
from icubwords_lib.findings.judge import FINDINGS, PAPER_SCORES
from icubwords_lib.findings.scores import (
    Scores,
    distances,
    interval_names,
    overall_distance,
    score_intervals,
    score_runs,
)
from icubwords_lib.findings.sweep import SweepResult, SweepSettings, read_sweep_cells, sweep_table

ROOT = Path(__file__).resolve().parents[1]


def test_each_rate_counts_only_its_runs():
    ling = run("1", word=0, kind="ling", success=True, first_contact=None)
    noling = run("2", word=0, kind="noling", success=False, first_contact=1)
    v = score_runs([ling, noling]).values()
    assert v["ling"] == 1.0 and v["noling"] == 0.0 and v["touch_noling"] == 1.0
    assert v["ling_noling_difference"] == 1.0
    assert score_runs([]).values()["ling"] == 0.0


def paper_like_runs(controller: int = 0) -> list[RunRecord]:
    runs = []
    for w in range(3):
        runs.append(run("1111", word=w, kind="ling", success=True, first_contact=2))
        rp = [0.87, 0.87, 0.6, 0.87] if w == 0 else None
        runs.append(run("1111", word=w, kind="noling", success=True, first_contact=2, rp=rp))
    runs += [
        run("1111222111", first_contact=6, word=0),
        run("1111112222", first_contact=6, word=1),
        run("1111113333", first_contact=7, word=2),
    ]
    for name, label in (("rolling-cylinder", "1"), ("sliding-cylinder", "2"), ("fixed-box", "3")):
        runs.append(run("11" + label, word=None, kind="probe", name=name, first_contact=1))
        runs.append(run("111", word=None, kind="probe-noround", name=name, first_contact=1))
    return [dataclasses.replace(r, controller=controller) for r in runs]


def test_a_paper_like_set_of_runs_is_at_distance_zero():
    scores = score_runs(paper_like_runs())
    assert scores.values() == pytest.approx(PAPER_SCORES)
    assert list(PAPER_SCORES) == [f.name for f in FINDINGS]
    assert overall_distance(scores) == pytest.approx(0.0)
    assert scores.probes_no_roundness["fixed-box"] == (1, 0, 0)


def test_distances_are_scaled_to_the_largest_possible():
    rates = {"ling": 0.0, "noling": 1.0, "touch_noling": 0.5, "named_before_contact": 1.0}
    scores = Scores(
        rates={**rates, "switch_after_contact": 0.0, "roundness_dip": 0.0},
        probes={"rolling-cylinder": (0, 1, 0), "sliding-cylinder": (0, 1, 0), "fixed-box": (0, 1, 0)},
        probes_no_roundness={},
    )
    d = distances(scores)
    assert d["ling"] == 1.0 and d["noling"] == 0.0 and d["ling_noling_difference"] == 1.0
    assert d["touch_noling"] == 0.5
    assert d["named_before_contact"] == 1.0  # |1 - 1/3| / (2/3)
    assert d["switch_after_contact"] == 1.0  # |0 - 2/3| / (2/3)
    assert d["probes"] == pytest.approx(2 / 3)
    assert 0 < overall_distance(scores) < 1


def test_intervals_of_identical_controllers_have_no_width():
    runs = paper_like_runs(0) + paper_like_runs(1)
    iv = score_intervals(runs)
    assert set(iv) == set(interval_names())
    assert iv["distance"].value == pytest.approx(0.0) and iv["distance"].high == pytest.approx(0.0)
    assert iv["roundness_dip"].low == iv["roundness_dip"].high == 1.0


def test_scores_json_round_trip():
    scores = score_runs(paper_like_runs())
    data = scores.to_json()
    assert set(data) >= {*PAPER_SCORES, "probes_no_roundness", "probe_agreement", "distance"}
    assert Scores.from_json(data) == scores


def test_a_score_added_after_a_file_was_written_loads_as_missing():
    data = score_runs(paper_like_runs()).to_json()
    del data["roundness_dip"]
    data["a_score_since_removed"] = 0.5
    scores = Scores.from_json(data)
    assert scores.rates["roundness_dip"] is None and scores.values()["roundness_dip"] is None
    assert "roundness_dip" not in distances(scores)
    assert overall_distance(scores) == pytest.approx(0.0)  # judged on the scores the file has
    with pytest.raises(KeyError):
        Scores.from_json({k: v for k, v in data.items() if k != "probes"})  # counts are not optional


def test_an_older_sweep_file_loads_and_renders(tmp_path):
    """A sweep.json written before a score existed (the committed one without that score) loads, and
    the report shows "-" for it."""
    doc = json.loads((ROOT / "figures" / "sweep" / "sweep.json").read_text())
    for cell in doc["cells"]:
        del cell["scores"]["switch_after_contact"]
        cell["scores"]["since_removed"] = 1.0
    (tmp_path / "sweep.json").write_text(json.dumps(doc))
    cells, choice = read_sweep_cells(tmp_path / "sweep.json")
    assert len(cells) == len(doc["cells"]) and choice == doc["choice"]
    assert all(c.scores.rates["switch_after_contact"] is None for c in cells)

    md = sweep_table(SweepResult(SweepSettings(**doc["settings"]), tuple(cells)))
    rows = [line for line in md.splitlines() if line.startswith(f"| `{cells[0].reading.cell_id}` | ")]
    findings_row = rows[-1].split(" | ")  # the table of the findings, in the order of FINDINGS
    assert findings_row[1 + [f.name for f in FINDINGS].index("switch_after_contact")] == "-"
    assert findings_row[1 + [f.name for f in FINDINGS].index("ling")] != "-"
