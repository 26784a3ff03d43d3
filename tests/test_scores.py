"""The scores of the paper's findings, on hand-made runs whose right answer is known."""

from __future__ import annotations

import pytest

from icubwords_lib.scores import (
    PAPER_SCORES,
    RunRecord,
    Scores,
    dips,
    distances,
    label_counts,
    named_before_contact,
    overall_distance,
    probe_agreement,
    roundness_dip,
    score_runs,
    success_rate,
    switch_after_contact,
    touch_rate,
)


def run(labels, first_contact=None, word=0, kind="noround", name=None, success=False, rp=None):
    names = ("sphere", "box", "cylinder")
    labels = tuple(int(c) for c in labels)
    return RunRecord(
        kind=kind,
        controller=0,
        index=0,
        object_name=name or (names[word] if word is not None else "rolling-cylinder"),
        word=word,
        labels=labels,
        first_contact=first_contact,
        success=success,
        roundness_prediction=tuple(rp if rp is not None else [0.8] * len(labels)),
    )


def test_label_before_contact_is_the_output_before_the_touch():
    r = run("111222", first_contact=3, word=1)
    assert r.label_before_contact == 1  # output 2, made after reading 2, before the touch at reading 3
    assert r.final_label == 2
    assert run("1112", first_contact=None).label_before_contact == 2  # never touched: the whole run
    assert run("3111", first_contact=0).label_before_contact == 3


def test_the_paper_figure7_right_scores_as_the_paper():
    # default label 1 for all objects; the sphere is right by chance, box and cylinder switch after contact
    runs = [
        run("1111222111", first_contact=6, word=0),
        run("1111112222", first_contact=6, word=1),
        run("1111113333", first_contact=7, word=2),
    ]
    assert named_before_contact(runs) == pytest.approx(1 / 3)
    assert switch_after_contact(runs) == pytest.approx(2 / 3)


def test_named_from_the_start_scores_no_switch():
    runs = [run("1111", first_contact=2, word=0), run("2222", first_contact=2, word=1)]
    assert named_before_contact(runs) == 1.0
    assert switch_after_contact(runs) == 0.0


def test_a_switch_needs_a_contact_and_the_right_word_at_the_end():
    assert switch_after_contact([run("1122", first_contact=None, word=1)]) == 0.0  # never touched
    assert switch_after_contact([run("1133", first_contact=2, word=1)]) == 0.0  # switched, but wrongly
    assert switch_after_contact([run("1122", first_contact=2, word=1)]) == 1.0


def test_rates_and_counts():
    runs = [run("1", success=True, first_contact=0), run("2"), run("2"), run("3", first_contact=0)]
    assert success_rate(runs) == 0.25
    assert touch_rate(runs) == 0.5
    assert label_counts(runs) == (1, 2, 1)
    assert success_rate([]) == 0.0


def test_probe_agreement_uses_the_paper_labels():
    assert (
        probe_agreement(
            {"rolling-cylinder": (4, 0, 0), "sliding-cylinder": (0, 4, 0), "fixed-box": (0, 0, 4)}
        )
        == 1
    )
    # everything label 2: only the sliding cylinder agrees
    all2 = {"rolling-cylinder": (0, 4, 0), "sliding-cylinder": (0, 4, 0), "fixed-box": (0, 4, 0)}
    assert probe_agreement(all2) == pytest.approx(1 / 3)


def test_roundness_dip():
    flat = run("1111111", first_contact=3, word=0, rp=[0.87] * 7)
    dip = run("1111111", first_contact=3, word=0, rp=[0.87, 0.87, 0.87, 0.86, 0.75, 0.8, 0.87])
    late = run("1111111", first_contact=1, word=0, rp=[0.87, 0.87, 0.87, 0.87, 0.87, 0.7, 0.87])
    assert not dips(flat)
    assert dips(dip)
    assert not dips(late)  # 4 cycles after contact at 1 -> cycles 1..4 only
    assert not dips(run("1111", first_contact=None, word=0, rp=[0.9, 0.1, 0.1, 0.1]))  # no contact
    box = run("2222222", first_contact=3, word=1, rp=dip.roundness_prediction)
    assert roundness_dip([flat, dip, box]) == 0.5  # the box does not count


def paper_like_runs() -> list[RunRecord]:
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
    return runs


def test_a_paper_like_set_of_runs_is_at_distance_zero():
    scores = score_runs(paper_like_runs())
    assert scores.values() == pytest.approx(PAPER_SCORES)
    assert overall_distance(scores) == pytest.approx(0.0)
    assert scores.probes_no_roundness["fixed-box"] == (1, 0, 0)


def test_distances_are_scaled_to_the_largest_possible():
    scores = Scores(
        ling=0.0,
        noling=1.0,
        touch_noling=0.5,
        named_before_contact=1.0,
        switch_after_contact=0.0,
        probes={"rolling-cylinder": (0, 1, 0), "sliding-cylinder": (0, 1, 0), "fixed-box": (0, 1, 0)},
        probes_no_roundness={},
        roundness_dip=0.0,
    )
    d = distances(scores)
    assert d["ling"] == 1.0 and d["noling"] == 0.0 and d["ling_noling_difference"] == 1.0
    assert d["touch_noling"] == 0.5
    assert d["named_before_contact"] == 1.0  # |1 - 1/3| / (2/3)
    assert d["switch_after_contact"] == 1.0  # |0 - 2/3| / (2/3)
    assert d["probes"] == pytest.approx(2 / 3)
    assert 0 < overall_distance(scores) < 1


def test_scores_json_round_trip():
    scores = score_runs(paper_like_runs())
    data = scores.to_json()
    assert set(data) >= {
        "ling",
        "noling",
        "touch_noling",
        "named_before_contact",
        "switch_after_contact",
        "probes",
    }
    assert Scores.from_json(data) == scores
