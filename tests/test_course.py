"""Tests of the course helpers (icubwords_lib.course) and the worked solutions (icubwords_lib.solutions)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pytest

from icubwords_lib import course
from icubwords_lib.course import teacher
from icubwords_lib.reports import plots_world
from icubwords_lib.sim import vision
from icubwords_lib.sim.objects import TRAINING_OBJECTS

#: The teacher's worked solutions (teacher/solutions.py; not in the student release).
solutions = teacher.solutions()


@pytest.fixture(scope="module")
def training(trials):
    return [trials[name] for name in TRAINING_OBJECTS]


@pytest.fixture(scope="module")
def short_frames_trial():
    """A short trial with pictures (through the explorer's cached function)."""
    return course.explore_trial("box", 0.0, 0.0, 1.0, cycles=8)


def test_training_trials_short():
    trials = course.training_trials(cycles=3)
    assert [t.object_name for t in trials] == list(TRAINING_OBJECTS)
    assert all(t.sensors.shape == (3, 5) and not t.frames for t in trials)


def test_displacement_and_touch(training):
    sphere, box, cylinder = training
    for t in training:
        d = t.displacement
        assert d.shape == t.t.shape and d[0] == 0.0
    assert sphere.displacement[-1] > box.displacement[-1] > 0.1
    assert cylinder.displacement[-1] < 0.01
    assert course.touch_cycles(box) == int(box.sensors[:, 3].sum())


def test_summarise_and_table(training, trials):
    s = course.summarise(training[0])
    assert set(s) == {"object", "first_contact_s", "touch_readings", "moved_m", "final_shoulder"}
    assert s["object"] == "sphere" and s["first_contact_s"] == pytest.approx(3.0)
    table = course.summary_table(training)
    assert len(table.splitlines()) == 4 and "cylinder" in table and "roundness" not in table
    # with the look: the roundness at t = 0, so that "which object does it look like" has an answer
    looks = course.summary_table(training, with_roundness=True).splitlines()
    assert looks[0].endswith("roundness at t = 0")
    assert [float(row.split()[-1]) for row in looks[1:]] == [round(t.sensors[0, 4], 3) for t in training]
    # a long name keeps the columns aligned
    probes = course.summary_table([trials["sphere"], trials["rolling-cylinder"]]).splitlines()
    assert len({len(row) for row in probes}) == 1


def test_summarise_never_touched(trials):
    t = course.training_trials(cycles=2)[0]  # the hand is still far from the sphere
    assert course.summarise(t)["first_contact_s"] is None
    assert "never" in course.summary_table([t])


def test_displacement_plot_draws_each_object_and_its_touches(training):
    fig = course.plot_displacement(training)
    (ax,) = fig.axes
    lines = ax.get_lines()
    assert len(lines) == 2 * len(training)  # per trial: the displacement, then its touch cycles
    for trial, line, dots in zip(training, lines[::2], lines[1::2], strict=True):
        touched = trial.sensors[:, 3] > 0.5
        assert line.get_label() == trial.object_name
        np.testing.assert_array_equal(line.get_xdata(), trial.t)
        np.testing.assert_array_equal(line.get_ydata(), trial.displacement)
        np.testing.assert_array_equal(dots.get_xdata(), trial.t[touched])
        np.testing.assert_array_equal(dots.get_ydata(), trial.displacement[touched])
        assert dots.get_color() == line.get_color() and touched.any()
    assert [t.get_text() for t in ax.get_legend().get_texts()] == list(TRAINING_OBJECTS)
    plt.close(fig)


def test_reach_plot_is_the_scripted_target():
    from icubwords_lib.sim.recording import scripted_targets

    fig = course.plot_reach(10)
    (line,) = fig.axes[0].get_lines()
    assert line.get_drawstyle() == "steps-post"  # a target holds for the whole cycle after its reading
    np.testing.assert_array_equal(line.get_xdata(), 0.5 * np.arange(10))
    np.testing.assert_array_equal(line.get_ydata(), scripted_targets(10))
    plt.close(fig)


def test_fixation_plot_is_the_distance_from_the_centre():
    t = np.arange(3.0)
    fig = course.plot_fixation({"box": (t, np.array([[3.0, 4.0], [0.0, 0.0], [-6.0, 8.0]]))})
    (line,) = fig.axes[0].get_lines()
    assert line.get_label() == "box"
    np.testing.assert_array_equal(line.get_xdata(), t)
    np.testing.assert_array_equal(line.get_ydata(), [5.0, 0.0, 10.0])  # px, the offset's length
    plt.close(fig)


def test_eye_at_start_and_plot():
    frame = course.eye_at_start("sphere")
    size = (vision.IMAGE_HEIGHT, vision.IMAGE_WIDTH)
    assert frame.rgb.shape == (*size, 3) and frame.mask.shape == size
    assert frame.roundness == pytest.approx(0.892, abs=0.01)  # the sphere at t = 0 (paper 0.87)
    fig = course.plot_eye(frame, "sphere")
    image, mask = fig.axes
    np.testing.assert_array_equal(image.images[0].get_array(), frame.rgb)
    np.testing.assert_array_equal(mask.images[0].get_array(), frame.mask)
    assert image.get_title() == f"sphere eye image ({vision.IMAGE_WIDTH} x {vision.IMAGE_HEIGHT})"
    assert mask.get_title() == f"mask, roundness {frame.roundness:.3f}"
    plt.close(fig)


def test_fixation_trace_centres_the_object():
    t, off = course.fixation_trace("box", cycles=6)
    assert t.shape == (6,) and off.shape == (6, 2)
    assert np.all(np.isfinite(off)) and np.all(np.abs(off[1:]) < 1.0)


def test_roundness_report(training):
    text = course.roundness_report(training)
    assert "0.87" in text and "0.71" in text and "0.43" in text


def test_explore_trial_is_cached_and_has_frames(short_frames_trial):
    assert len(short_frames_trial.frames) == 8
    viewer, eye = short_frames_trial.frames[0]
    assert viewer.shape == (course.FRAME_SIZE[1], course.FRAME_SIZE[0], 3) and eye.shape == (
        vision.IMAGE_HEIGHT,
        vision.IMAGE_WIDTH,
        3,
    )
    assert course.explore_trial("box", 0.0, 0.0, 1.0, cycles=8) is short_frames_trial


def _shown_cycle(fig: plt.Figure, trial) -> int:
    """The cycle a :func:`course.show_cycle` picture shows, read from its title; checks that the viewer
    and eye frames, the eye's title and the marker on the sensor traces are of that cycle too."""
    viewer, eye, traces = fig.axes
    shown = [
        k for k in range(len(trial.t)) if viewer.get_title() == f"{trial.object_name}  t = {trial.t[k]:.1f} s"
    ]
    assert len(shown) == 1
    k = shown[0]
    np.testing.assert_array_equal(viewer.images[0].get_array(), trial.frames[k][0])
    np.testing.assert_array_equal(eye.images[0].get_array(), trial.frames[k][1])
    assert eye.get_title() == f"left eye  roundness {trial.sensors[k, 4]:.2f}"
    assert list(traces.get_lines()[-1].get_xdata()) == [trial.t[k]] * 2  # the cycle's time on the traces
    return k


def test_show_cycle_clamps_and_needs_frames(short_frames_trial, training):
    last = len(short_frames_trial.frames) - 1
    for k, want in ((0, 0), (3, 3), (99, last), (-5, 0)):
        fig = course.show_cycle(short_frames_trial, k)
        assert _shown_cycle(fig, short_frames_trial) == want
        plt.close(fig)
    with pytest.raises(ValueError, match="no frames"):
        course.show_cycle(training[0], 0)


def test_explorer_view_shows_the_cycle_of_the_trial_for_its_settings(monkeypatch, short_frames_trial):
    asked = []

    def explore(*args, **kwargs):
        asked.append((args, kwargs))
        return short_frames_trial

    monkeypatch.setattr(course.ch01_recording, "explore_trial", explore)
    fig = course.explorer_view("box", 0, 0.01, 1, 2)  # the widgets may give ints
    assert asked == [(("box", 0.0, 0.01, 1.0), {})] and all(type(v) is float for v in asked[0][0][1:])
    assert _shown_cycle(fig, short_frames_trial) == 2
    plt.close(fig)


def test_explorer_callback_shows_one_figure_and_closes_it(monkeypatch, short_frames_trial, displays):
    monkeypatch.setattr(course.ch01_recording, "explore_trial", lambda *a, **k: short_frames_trial)
    course.ch01_recording._explorer_callback("box", 0.0, 0.0, 1.0, 3)
    assert len(displays) == 1 and isinstance(displays[0], plt.Figure)
    assert displays[0].axes[0].get_title().startswith("box")
    assert plt.get_fignums() == []


def test_explorer_callback_closes_its_figure_when_display_fails(monkeypatch, short_frames_trial):
    monkeypatch.setattr(course.ch01_recording, "explore_trial", lambda *a, **k: short_frames_trial)

    def fail(*_objs, **_kwargs):
        raise RuntimeError("no display")

    monkeypatch.setattr("IPython.display.display", fail)
    plt.close("all")
    with pytest.raises(RuntimeError, match="no display"):
        course.ch01_recording._explorer_callback("box", 0.0, 0.0, 1.0, 3)
    assert plt.get_fignums() == []


def test_make_explorer_builds_widgets(monkeypatch, short_frames_trial, displays):
    monkeypatch.setattr(course.ch01_recording, "explore_trial", lambda *a, **k: short_frames_trial)
    panel = course.make_explorer()
    play, inter = panel.children
    descriptions = [c.description for c in inter.children[:-1]]
    assert descriptions == ["object", "dx (m)", "dy (m)", "scale", "cycle"]
    assert play.max == 29
    assert len(displays) == 1  # the first picture, drawn once
    inter.children[0].value = "cylinder"
    inter.children[4].value = 5
    assert len(displays) == 3 and all(isinstance(f, plt.Figure) for f in displays)  # one per change
    assert len({id(f) for f in displays}) == 3
    assert plt.get_fignums() == []


# ---------------------------------------------------------------- checks vs solutions and blanks
def test_check_distance_moved(training, capsys):
    assert solutions.ex0_1_distance_moved(training[0]) == pytest.approx(training[0].displacement[-1])
    assert course.check_distance_moved(solutions.ex0_1_distance_moved, training) is True
    right = capsys.readouterr().out
    assert right.startswith("right: sphere 0.633 m, box 0.256 m, cylinder 0.000 m: the sphere ends farthest")
    wrong = [
        None,
        lambda t: float(np.linalg.norm(t.object_xyz[-1] - t.object_xyz[0])),  # the lift counts
        lambda t: float(np.linalg.norm(np.diff(t.object_xyz[:, :2], axis=0), axis=1).sum()),  # the path
        lambda t: float(np.linalg.norm(t.object_xyz[-1, :2])),  # from the origin, not from the start
        lambda t: t.displacement[-1],  # the library's
    ]
    for fn in wrong:
        assert course.check_distance_moved(fn, training) is False
    out = capsys.readouterr().out
    assert out.count("not yet") == len(wrong)
    assert "case 4 of 5 (the object lifted 5 cm, not moved on the desk): got 0.05, wanted 0" in out
    assert out.count(": case ") == 3  # each wrong computation is shown the case it gets wrong
    assert "reads the library's icubwords_lib.sim.recording.Trial.displacement" in out
    assert course.farthest_object(training) == "sphere"
    cases = course.distance_cases(training)
    assert [t.displacement[-1] for t in cases[3:]] == [0.0, pytest.approx(0.0, abs=1e-12)]
    assert cases[4].displacement.max() == pytest.approx(0.3)


def test_check_first_contact(training, capsys):
    box = training[1]
    assert solutions.ex0_2_first_contact(box) == pytest.approx(3.0) == box.first_contact_s
    assert course.check_first_contact(solutions.ex0_2_first_contact, training) is True
    assert course.check_first_contact(None, training) is False
    assert course.check_first_contact(lambda t: 3.0, training) is False  # a constant
    # the index instead of the time
    assert (
        course.check_first_contact(lambda t: int(np.flatnonzero(t.sensors[:, 3] > 0.5)[0]), training) is False
    )
    # right times, but it fails on a trial without any touch (IndexError)
    assert (
        course.check_first_contact(lambda t: float(t.t[np.flatnonzero(t.sensors[:, 3])[0]]), training)
        is False
    )
    # returns 0.0 instead of None without contact
    assert (
        course.check_first_contact(
            lambda t: float(t.t[np.argmax(t.sensors[:, 3] > 0.5)]) if t.sensors[:, 3].any() else 0.0, training
        )
        is False
    )
    out = capsys.readouterr().out
    assert out.count("not yet") == 5 and out.count("right") == 1
    assert "with its touch removed (no contact)" in out and "IndexError" in out
    assert course.training_trials(cycles=2)[0].first_contact_s is None


def test_check_touch_counter(training, capsys):
    assert course.check_touch_counter(solutions.ex1_1_touch_counter, training) is True
    assert course.check_touch_counter(None, training) is False
    assert course.check_touch_counter(lambda t: None, training) is False
    assert course.check_touch_counter(lambda t: 1 / 0, training) is False
    assert course.check_touch_counter(lambda t: len(t.t), training) is False
    out = capsys.readouterr().out
    assert out.count("not yet") == 4 and "ZeroDivisionError" in out


def test_check_disc_mask(capsys):
    mask = solutions.ex1_2_disc_mask()
    assert mask.shape == (vision.IMAGE_HEIGHT, vision.IMAGE_WIDTH) and mask.dtype == bool
    assert course.check_disc_mask(mask) is True
    assert course.check_disc_mask(None) is False
    assert course.check_disc_mask(np.zeros((10, 10), bool)) is False
    assert course.check_disc_mask(np.ones((vision.IMAGE_HEIGHT, vision.IMAGE_WIDTH), bool)) is False
    square = np.zeros((vision.IMAGE_HEIGHT, vision.IMAGE_WIDTH), bool)
    square[10:38, 18:46] = True  # area 784 ~ pi 15^2 = 707 (+11 %): wrong area
    assert course.check_disc_mask(square) is False
    thin = np.zeros((vision.IMAGE_HEIGHT, vision.IMAGE_WIDTH), bool)
    thin[:48, 20:35] = True  # 720 px but a long strip: roundness too low
    assert course.check_disc_mask(thin) is False
    assert capsys.readouterr().out.count("not yet") == 5


def test_train_live_shows_the_stop_rule_it_uses(displays):
    from icubwords_lib.learning.training import TrainingSettings, synthetic_training_set, train_replications

    settings = TrainingSettings()
    live = course.train_live(synthetic_training_set(), settings, max_epochs=300, redraw_every=100)
    alone = train_replications(synthetic_training_set(), 1, 0, settings, max_epochs=300)
    assert np.array_equal(live.params["w_hh"], alone.params["w_hh"])  # drawing does not change the training
    fig = displays[0]
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert labels == ["E (Eq. 3)", "largest |y* - y| (the stop rule's measure)", "stop rule: max |err| < 0.1"]
    assert not any("0.001" in label for label in labels)  # the paper's E rule is not the one used
    assert fig.axes[0].get_title().endswith("stop rule max |err| < 0.1 not met")
    shown = fig.axes[0].lines[-2].get_ydata()  # the largest error, drawn from the recorded curve
    assert np.allclose(shown, live.curve_max_abs[:, 0])
    # the printed recipe stops on E: then E's line is the stop rule
    printed = course.train_live(synthetic_training_set()[:, :4], TrainingSettings.printed(), max_epochs=20)
    labels = [t.get_text() for t in displays[-1].axes[0].get_legend().get_texts()]
    assert "stop rule: E < 0.001 (the paper's)" in labels and printed.n_replications == 1


def _inside(box, outer) -> bool:
    return box.x0 >= outer.x0 and box.x1 <= outer.x1 and box.y0 >= outer.y0 and box.y1 <= outer.y1


def _overlaps(a, b) -> bool:
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


def test_figure4_and_the_frame_put_their_legend_off_the_traces(training, short_frames_trial):
    """The sensor legend is one row under the panels, inside the figure, overlapping no panel."""
    for fig in (plots_world.figure4(training), plots_world.trial_frame(short_frames_trial, 3)):
        fig.canvas.draw()
        (legend,) = fig.legends
        labels = [t.get_text() for t in legend.get_texts()]
        assert labels == ["shoulder", "neck_pan", "neck_tilt", "touch", "roundness", "first contact"]
        box = legend.get_window_extent()
        assert _inside(box, fig.bbox)
        assert not any(_overlaps(box, ax.get_window_extent()) for ax in fig.axes)
        assert all(ax.get_legend() is None for ax in fig.axes)
        plt.close(fig)
