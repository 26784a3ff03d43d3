"""Comparing a run with the committed reference run: bit-identical controllers, identical numbers."""

from __future__ import annotations

import json

import pytest

from icubwords_lib.compare import REFERENCE_RUNS, compare_runs, json_differences
from icubwords_lib.errors import InputError
from icubwords_lib.training import synthetic_training_set, train_replications
from icubwords_lib.training_files import save_controllers


@pytest.fixture(scope="module")
def two_runs(tmp_path_factory):
    result = train_replications(synthetic_training_set(), 2, seed=0, max_epochs=3)
    folders = []
    for name in ("a", "b"):
        d = tmp_path_factory.mktemp(name)
        save_controllers(d / "controllers.npz", result)
        results = {"generalization": {"ling": [1.0, 0.5]}, "timings": {"train": 1.0 if name == "a" else 2.0}}
        (d / "results.json").write_text(json.dumps(results))
        folders.append(d)
    return folders


def test_identical_runs_match_apart_from_their_timings(two_runs):
    a, b = two_runs
    c = compare_runs(a, b)
    assert c.matches and "bit-identical" in c.text()


def test_a_differing_rate_and_weight_are_named(two_runs, tmp_path):
    a, _ = two_runs
    result = train_replications(synthetic_training_set(), 2, seed=1, max_epochs=3)
    save_controllers(tmp_path / "controllers.npz", result)
    (tmp_path / "results.json").write_text(json.dumps({"generalization": {"ling": [1.0, 0.4]}}))
    c = compare_runs(tmp_path, a)
    assert not c.matches and not c.identical_controllers
    assert "generalization.ling[1]: 0.4 here, 0.5 in the reference" in c.text()


def test_json_differences():
    assert json_differences({"a": [1, 2], "b": float("nan")}, {"a": [1, 2], "b": float("nan")}) == []
    assert json_differences({"a": [1, 2]}, {"a": [1, 2, 3]}) == ["a: [1, 2] here, [1, 2, 3] in the reference"]
    assert json_differences({"a": 1}, {}) == ["a: missing in the reference"]


def test_an_unreadable_reference_is_one_line(two_runs, tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        compare_runs(two_runs[0], tmp_path)


def test_the_committed_reference_runs_exist():
    for folder in REFERENCE_RUNS.values():
        assert (folder / "results.json").is_file() and (folder / "controllers.npz").is_file()
