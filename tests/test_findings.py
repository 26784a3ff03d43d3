"""The paper's findings, on hand-made runs whose right answer is known; loading older sweep files; the
reproduction's report and the sweep judging one run alike."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest
from factories import make_results
from factories import run_record as run

from icubwords_lib.experiments.analysis import label_run_of
from icubwords_lib.experiments.open_loop import RunRecord
from icubwords_lib.experiments.results import Figure7
from icubwords_lib.findings.judge import (
    dips,
    finding_roundness_dip,
    finding_sphere_labels,
    given_paper_label,
    label_before_contact,
    named_before_contact,
    switches_after_contact,
)
from icubwords_lib.findings.scores import (
    label_counts,
    probe_agreement,
    score_runs,
)

ROOT = Path(__file__).resolve().parents[1]


def share(name: str, runs) -> float:
    """The score of finding ``name`` over ``runs``."""
    return score_runs(runs).values()[name]


def test_label_before_contact_is_the_output_before_the_touch():
    r = run("111222", first_contact=3, word=1)
    assert label_before_contact(r.labels, r.first_contact) == 1  # output 2, made before the touch at 3
    assert r.final_label == 2
    assert label_before_contact((1, 1, 1, 2), None) == 2  # never touched: before contact throughout
    assert label_before_contact((3, 1, 1, 1), 0) is None  # touched at the first reading: no output before


def test_named_before_contact_and_its_failures():
    assert named_before_contact(run("2222", first_contact=2, word=1))
    assert not named_before_contact(run("1122", first_contact=2, word=1))  # right only after contact
    assert named_before_contact(run("1112", first_contact=3, word=0))  # the label at contact is not counted
    assert not named_before_contact(run("2222", first_contact=0, word=1))  # no output before contact
    assert named_before_contact(run("3333", word=2)) and not named_before_contact(run("3331", word=2))


def test_the_paper_figure7_right_scores_as_the_paper():
    # default label 1 for all objects; the sphere is right by chance, box and cylinder switch after contact
    runs = [
        run("1111222111", first_contact=6, word=0),
        run("1111112222", first_contact=6, word=1),
        run("1111113333", first_contact=7, word=2),
    ]
    assert share("named_before_contact", runs) == pytest.approx(1 / 3)
    assert share("switch_after_contact", runs) == pytest.approx(2 / 3)


def test_a_switch_needs_a_contact_and_the_right_word_at_the_end():
    assert not switches_after_contact(run("1122", first_contact=None, word=1))  # never touched
    assert not switches_after_contact(run("1133", first_contact=2, word=1))  # switched, but wrongly
    assert not switches_after_contact(run("2222", first_contact=2, word=1))  # right all along
    assert switches_after_contact(run("1122", first_contact=2, word=1))


def test_the_roundness_dip_rule():
    before = [0.87, 0.87, 0.87, 0.87]
    assert dips(run("1" * 12, 4, rp=before + [0.80] + [0.87] * 7))  # a fall of 0.07 at contact
    assert not dips(run("1" * 12, 4, rp=before + [0.84] + [0.87] * 7))  # 0.03: too small
    assert not dips(run("1" * 12, 4, rp=[0.87] * 12))
    # the lowest point 5 cycles after contact is within the window (6 outputs from contact: 3 s) ...
    assert dips(run("1" * 12, 4, rp=before + [0.87] * 5 + [0.75] + [0.87] * 2))
    # ... 6 cycles after is not
    assert not dips(run("1" * 12, 4, rp=before + [0.87] * 6 + [0.75] + [0.87]))
    # the reference is the mean of the 3 outputs before contact, not of the start of the reach
    assert dips(run("1" * 10, 5, rp=[0.6, 0.6, 0.87, 0.87, 0.87, 0.80] + [0.87] * 4))
    assert not dips(run("1" * 10, 5, rp=[1.0, 1.0, 0.82, 0.82, 0.82, 0.80] + [0.82] * 4))
    assert not dips(run("1111", first_contact=None, rp=[0.9, 0.1, 0.1, 0.1]))  # no contact
    assert not dips(run("1111", first_contact=0, rp=[0.9, 0.1, 0.1, 0.1]))  # nothing before contact
    flat = run("1111111", first_contact=3, word=0, kind="noling", rp=[0.87] * 7)
    dip = run("1111111", first_contact=3, word=0, kind="noling", rp=[0.87, 0.87, 0.87, 0.75, 0.8, 0.8, 0.87])
    box = dataclasses.replace(dip, object_name="box", word=1)
    assert share("roundness_dip", [flat, dip, box]) == 0.5  # the box does not count


def test_probes_and_counts():
    assert given_paper_label(run("113", word=None, name="fixed-box"))
    assert not given_paper_label(run("333", word=None, name="rolling-cylinder"))
    runs = [run("1", success=True, first_contact=0), run("2"), run("2"), run("3", first_contact=0)]
    assert label_counts(runs) == (1, 2, 1)
    assert (
        probe_agreement(
            {"rolling-cylinder": (4, 0, 0), "sliding-cylinder": (0, 4, 0), "fixed-box": (0, 0, 4)}
        )
        == 1
    )
    all2 = {"rolling-cylinder": (0, 4, 0), "sliding-cylinder": (0, 4, 0), "fixed-box": (0, 4, 0)}
    assert probe_agreement(all2) == pytest.approx(1 / 3)  # everything label 2: only the sliding cylinder


# --------------------------------------------------------------------------- the two judges agree
def sphere_results(record: RunRecord):
    """A results whose analysis controller's Figure 7 sphere run (roundness in the input) is ``record``."""
    base = make_results()
    f7 = base.meaning.figure7
    fc = record.first_contact
    sphere = label_run_of(record, None if fc is None else fc * base.settings.world.cycle)
    meaning = dataclasses.replace(
        base.meaning, figure7=Figure7({**f7.with_roundness, "sphere": sphere}, f7.without_roundness)
    )
    return dataclasses.replace(base, meaning=meaning)


@pytest.mark.parametrize(
    "rp, fc",
    [
        ([0.87] * 4 + [0.80] + [0.87] * 7, 4),  # a dip at contact
        ([0.87] * 4 + [0.87] * 5 + [0.75, 0.87, 0.87], 4),  # late in the window: the old sweep said no
        ([0.6, 0.6, 0.87, 0.87, 0.87, 0.81, 0.87, 0.87, 0.87, 0.87], 5),  # the old sweep: no, from all before
        ([1.0, 1.0, 0.82, 0.82, 0.82, 0.80, 0.82, 0.82, 0.82, 0.82], 5),  # the old sweep: yes
        ([0.87] * 10, 5),
        ([0.87] * 10, None),
    ],
)
def test_the_report_and_the_sweep_judge_the_roundness_dip_alike(rp, fc):
    record = run("1" * len(rp), fc, word=0, kind="noling", rp=rp)
    reproduced = finding_roundness_dip(sphere_results(record)).verdict == "reproduced"
    assert reproduced == dips(record) == (share("roundness_dip", [record]) == 1.0)


def test_the_report_and_the_sweep_mean_one_thing_by_named_before_contact():
    def results_with(tracks, contacts):
        base = make_results()
        cycle = base.settings.world.cycle
        runs = {
            n: label_run_of(run(t, c, word=i), None if c is None else c * cycle)
            for i, (n, t, c) in enumerate(zip(("sphere", "box", "cylinder"), tracks, contacts, strict=True))
        }
        f7 = Figure7(base.meaning.figure7.with_roundness, runs)
        unswitched = label_run_of(run("1" * 6, None, word=0), None)
        f7 = Figure7({**f7.with_roundness, "sphere": unswitched}, runs)
        return dataclasses.replace(base, meaning=dataclasses.replace(base.meaning, figure7=f7))

    # each object named before contact, but not from t = 0 (the report's former meaning): named
    tracks, contacts = ("211111", "122222", "133333"), (3, 3, 3)
    records = [run(t, c, word=i) for i, (t, c) in enumerate(zip(tracks, contacts, strict=True))]
    assert share("named_before_contact", records) == 1.0
    assert (
        "names each training object before any contact"
        in finding_sphere_labels(results_with(tracks, contacts)).reason
    )
    # right from t = 0 until contact, wrong only at the end: still named before contact
    tracks = ("111112", "222221", "333331")
    assert share("named_before_contact", [run(t, 3, word=i) for i, t in enumerate(tracks)]) == 1.0
    assert "before any contact" in finding_sphere_labels(results_with(tracks, contacts)).reason
    # the box is named only after contact: not every object is named before contact
    tracks = ("111111", "111222", "333333")
    assert share("named_before_contact", [run(t, 3, word=i) for i, t in enumerate(tracks)]) < 1.0
    assert "before any contact" not in finding_sphere_labels(results_with(tracks, contacts)).reason
