"""One protocol: a reproduction holds its reading, builds its training and battery from it, and every
value of a reading is checked once, by one check with one message."""

from __future__ import annotations

import dataclasses
import json

import pytest

from conftest import run_main
from icubwords_lib.base.errors import InputError
from icubwords_lib.cli import reproduce
from icubwords_lib.experiments import protocol
from icubwords_lib.experiments.protocol import (
    DEFAULT_READING,
    PaperReading,
    eyes_open_readings,
    grid,
    reading_ids,
)
from icubwords_lib.experiments.reproduce_settings import ReproduceSettings, results_settings
from icubwords_lib.findings.compare import reference_runs
from icubwords_lib.learning.training import TrainingSettings
from icubwords_lib.sim import vision
from icubwords_lib.sim.world import WorldSettings

VARIANT = "desk-wordless-noise0.1-nolook-feedback"


def test_a_reproduction_holds_its_reading_and_copies_none_of_its_fields():
    reading = PaperReading.from_id("centroid-wordless-noise0.1-feedback")
    s = ReproduceSettings.of_reading(reading, replications=3, trials=7, seed=5, max_epochs=40)
    assert s.reading is reading and s.world == reading.world()
    own = {f.name for f in dataclasses.fields(ReproduceSettings)}
    assert own.isdisjoint(f.name for f in dataclasses.fields(PaperReading))  # no field copied
    assert s.training == reading.training(40) and s.battery == reading.battery(7, 5)
    # a change of the reading is a change of the run: nothing can keep the old value
    other = dataclasses.replace(s, reading=dataclasses.replace(reading, input_noise=0.0, noling_word="zero"))
    assert other.training.input_noise == 0.0 and other.battery.noling_word_feedback is False
    assert other.protocol() != s.protocol() and other.full().reading == other.reading


@pytest.mark.parametrize("cell_id", reading_ids())
def test_every_reading_builds_the_same_training_and_battery_in_the_sweep_and_in_reproduce(cell_id):
    reading = PaperReading.from_id(cell_id)
    s = ReproduceSettings.of_reading(reading)
    assert s.training == reading.training() == reading.training(None, "default")
    assert s.battery == reading.battery(s.trials, s.seed)
    back = ReproduceSettings.from_json(json.loads(json.dumps(s.to_json())))
    assert back == s and back.describe() == f"reading {cell_id}, 10 controllers, 100 trials"


def test_a_variant_reading_can_be_reproduced():
    """``reproduce --reading`` takes the eyes-open variants: the recipe is the variant's, the JSON and
    the stage key say so, and the folder's results.json gives it back."""
    s = ReproduceSettings.of_reading(PaperReading.from_id(VARIANT))
    base = ReproduceSettings.of_reading(protocol.EYES_OPEN_BASE)
    assert s.training.wordless_roundness is False and base.training.wordless_roundness is True
    assert s.to_json()["variant"] == "nolook" and "variant" not in base.to_json()
    assert s.training.key() != base.training.key()  # the train stage's key (run_stages.train_key)
    assert s.describe() == f"reading {VARIANT}, 10 controllers, 100 trials"


def test_the_command_line_takes_a_variant_reading(tmp_path, capsys, monkeypatch):
    asked = []

    def stop(out, settings, **kwargs):
        asked.append(settings)
        raise InputError("stopped before running")

    monkeypatch.setattr(reproduce, "reproduce", stop)
    code, err = run_main(capsys, ["reproduce", "--out", str(tmp_path / "v"), "--reading", VARIANT, "--quick"])
    assert code == 2 and err[-1].endswith("stopped before running")
    assert asked[0].reading == PaperReading.from_id(VARIANT) and asked[0].quick
    (tmp_path / "v").mkdir()  # a folder of that run names its reading again
    (tmp_path / "v" / "results.json").write_text(json.dumps({"settings": asked[0].to_json()}))
    assert results_settings(tmp_path / "v").reading.variant == "nolook"


def test_one_list_of_fixation_modes():
    assert not hasattr(protocol, "FIXATIONS")
    assert protocol.grid.__defaults__[0] is vision.FIXATION_MODES
    assert {r.fixation for r in grid()} == set(vision.FIXATION_MODES)
    assert [r.fixation for r in eyes_open_readings()] == [DEFAULT_READING.fixation] * 4


def test_a_world_that_does_not_fixate_as_the_reading_is_refused():
    base = WorldSettings(fixation="base")
    with pytest.raises(InputError, match="the world's fixation 'base' is not the reading's 'desk'"):
        ReproduceSettings(world=base)
    s = ReproduceSettings().in_world(base)
    assert s.reading == dataclasses.replace(DEFAULT_READING, fixation="base") and s.world is base


def _results_settings(**protocol: object) -> dict:
    return {**ReproduceSettings().to_json(), **protocol}


BAD = [
    # (the bad value, every way of making it, the one message)
    (
        "input noise",
        [
            lambda: PaperReading(input_noise=2.0),
            lambda: TrainingSettings(input_noise=2.0),
            lambda: ReproduceSettings.from_json(_results_settings(input_noise=2.0)),
        ],
        "input noise sd 2.0 is not allowed; give a number in [0, 1]",
    ),
    (
        "word input",
        [
            lambda: PaperReading(noling_word="none"),
            lambda: ReproduceSettings.from_json(_results_settings(noling_word="none")),
        ],
        "noling_word 'none' is not allowed; allowed: feedback, zero",
    ),
    (
        "fixation",
        [
            lambda: PaperReading(fixation="eye"),
            lambda: WorldSettings(fixation="eye"),
            lambda: ReproduceSettings.from_json(
                {**_results_settings(), "world": {**WorldSettings().to_json(), "fixation": "eye"}}
            ),
        ],
        "fixation 'eye' is not allowed; allowed: centroid, base, desk",
    ),
    (
        "word-less copies",
        [
            lambda: PaperReading(wordless_training=1),
            lambda: ReproduceSettings.from_json(_results_settings(wordless_training=1)),
        ],
        "wordless_training must be true or false, not int 1",
    ),
]


@pytest.mark.parametrize("what, makers, message", BAD, ids=[b[0] for b in BAD])
def test_each_bad_value_is_refused_with_one_message(what, makers, message):
    for make in makers:
        with pytest.raises(InputError) as exc:
            make()
        assert str(exc.value).startswith(message), (what, str(exc.value))


@pytest.mark.parametrize(
    "argv, message",
    [
        (["train", "--input-noise", "2"], "input noise sd 2.0 is not allowed; give a number in [0, 1]"),
        (["reproduce", "--reading", "desk-given-noise0.5-zero"], "invalid choice: 'desk-given-noise0.5"),
        (["reproduce", "--fixation", "eye"], "invalid choice: 'eye'"),
    ],
)
def test_a_bad_value_on_the_command_line_exits_2_with_one_line(argv, message, tmp_path, capsys):
    code, err = run_main(capsys, [*argv, "--out", str(tmp_path / "x")])
    assert code == 2 and len(err) == 1 and message in err[0], err


@pytest.mark.parametrize("folder", reference_runs(), ids=lambda p: p.name)
def test_the_stored_settings_of_the_committed_runs_read_back_as_they_were_written(folder):
    stored = json.loads((folder / "results.json").read_text())["settings"]
    s = ReproduceSettings.from_json(stored)
    assert json.loads(json.dumps(s.to_json())) == stored
    assert s.world.fixation == s.reading.fixation == stored["world"]["fixation"]
    assert (s.reading.noling_word, s.reading.input_noise) == (stored["noling_word"], stored["input_noise"])


def test_settings_stored_before_the_reading_fields_read_as_the_default_reading():
    assert ReproduceSettings.from_json({"replications": 3}) == ReproduceSettings(replications=3)
