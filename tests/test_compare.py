"""Comparing a run with the committed reference run: agreement within the intervals, then bit-identity."""

from __future__ import annotations

import json
import shutil

import pytest

from icubwords_lib.base.errors import InputError
from icubwords_lib.findings.compare import (
    compare_runs,
    json_differences,
    reference_for,
    reference_runs,
    run_settings,
)
from icubwords_lib.learning.files import save_controllers
from icubwords_lib.learning.training import synthetic_training_set, train_replications


def copy_run(src, dst, edit=None):
    """A copy of the run folder ``src`` in ``dst``; ``edit(results_json)`` changes its results.json."""
    shutil.copytree(src, dst)
    if edit is not None:
        path = dst / "results.json"
        data = json.loads(path.read_text())
        edit(data)
        path.write_text(json.dumps(data))
    return dst


@pytest.fixture(scope="module")
def two_runs(tiny_run, tmp_path_factory):
    """The tiny reproduction twice, the second with other stage times."""
    root = tmp_path_factory.mktemp("runs")
    a = copy_run(tiny_run[0], root / "a")
    b = copy_run(tiny_run[0], root / "b", lambda d: d["timings"].update(train=d["timings"]["train"] + 1.0))
    return a, b


def test_identical_runs_agree_and_match_apart_from_their_timings(two_runs):
    a, b = two_runs
    c = compare_runs(a, b)
    assert c.matches and c.agrees and len(c.scores) >= 8
    first, detail = c.text().splitlines()
    assert "agrees with the committed run" in first and f"all {len(c.scores)} scores overlap" in first
    assert "bit-identical controllers and identical numbers" in detail


def test_other_controllers_with_overlapping_scores_agree_but_are_not_bit_identical(two_runs, tmp_path):
    a, _ = two_runs
    run = copy_run(a, tmp_path / "run")
    result = train_replications(synthetic_training_set(), 2, seed=1, max_epochs=3)
    save_controllers(run / "controllers.npz", result)
    c = compare_runs(run, a)
    assert c.agrees and not c.matches and not c.identical_controllers
    assert c.text().splitlines()[0].endswith("scores overlap")
    assert "controllers not bit-identical" in c.text()


def test_a_score_whose_interval_does_not_overlap_is_named_first(two_runs, tmp_path):
    a, _ = two_runs
    ref = copy_run(a, tmp_path / "ref", lambda d: d["generalization"].update(ling=[1.0, 1.0]))
    run = copy_run(a, tmp_path / "run", lambda d: d["generalization"].update(ling=[0.0, 0.1]))
    c = compare_runs(run, ref)
    assert not c.agrees and [s.name for s in c.scores if not s.agrees][0] == "ling"
    lines = c.text().splitlines()
    assert "differs from the committed run" in lines[0] and "scores (95 % intervals" in lines[0]
    assert (
        lines[1].strip().startswith("ling: 0.050 [0.000, 0.100] here, 1.000 [1.000, 1.000] in the reference")
    )
    assert any("generalization.ling[0]: 0.0 here, 1.0 in the reference" in line for line in lines)


def test_json_differences():
    assert json_differences({"a": [1, 2], "b": float("nan")}, {"a": [1, 2], "b": float("nan")}) == []
    assert json_differences({"a": [1, 2]}, {"a": [1, 2, 3]}) == ["a: [1, 2] here, [1, 2, 3] in the reference"]
    assert json_differences({"a": 1}, {}) == ["a: missing in the reference"]


def test_an_unreadable_reference_is_one_line(two_runs, tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        compare_runs(two_runs[0], tmp_path)


def test_the_committed_reference_runs_exist_and_are_found_by_their_settings():
    folders = reference_runs()
    assert len(folders) >= 2
    for folder in folders:
        assert (folder / "results.json").is_file() and (folder / "controllers.npz").is_file()
        assert reference_for(run_settings(folder)) == folder


def test_a_run_of_any_size_is_compared_with_the_committed_run_of_its_protocol():
    from icubwords_lib.experiments.protocol import PaperReading
    from icubwords_lib.experiments.reproduce_settings import ReproduceSettings

    committed = run_settings(reference_runs()[0])
    assert committed.replications == 30  # the committed runs: 30 controllers
    assert reference_for(ReproduceSettings()) == reference_runs()[0]  # the default: 10 controllers
    quick = ReproduceSettings().reduced()
    assert quick.full() == ReproduceSettings() and reference_for(quick) == reference_runs()[0]
    big = ReproduceSettings(replications=30)
    assert big.full() == big and big.protocol() == ReproduceSettings().protocol()
    other = ReproduceSettings(reading=PaperReading(noling_word="feedback"))
    assert other.protocol() != big.protocol() and reference_for(other) is None
