"""The meaning stage of a reproduction: Figures 7 and 8, the probes of every controller, the
meaning map and the hidden-state trajectories, into a folder (``reproduce`` and ``probe``).
"""

from __future__ import annotations

from pathlib import Path

from icubwords_lib.base.progress import progress_bar
from icubwords_lib.experiments import analysis, battery
from icubwords_lib.experiments.results import Figure7, Meaning, MeaningMap, ProbeCounts
from icubwords_lib.reports import plots_experiments
from icubwords_lib.sim.objects import PROBE_OBJECTS, TRAINING_OBJECTS
from icubwords_lib.sim.world import DEFAULT_SETTINGS as DEFAULT_WORLD
from icubwords_lib.sim.world import WorldSettings


def meaning_stage(
    controllers: list[dict],
    analysis_controller: int,
    out: Path,
    trials: int,
    test: battery.BatterySettings | None = None,
    workers: int = 1,
    show_progress: bool = True,
    quick: bool = False,
    map_grid: tuple | None = None,
    world: WorldSettings = DEFAULT_WORLD,
) -> Meaning:
    """Figures 7 and 8, probe statistics, meaning map and hidden states into ``out``; return their numbers.

    ``trials`` probe trials per probe and controller; every trial runs in the world ``world``.
    """
    test = test or battery.BatterySettings()
    params = controllers[analysis_controller]
    fb = test.noling_word_feedback  # the word input of every no-word run
    with_r = analysis.word_runs(params, TRAINING_OBJECTS, True, world, fb)
    without_r = analysis.word_runs(params, TRAINING_OBJECTS, False, world, fb)
    plots_experiments.figure7(with_r, without_r, out / "fig7_word_outputs.png", analysis_controller)
    probes = analysis.probe_runs(params, settings=world, word_feedback=fb)
    plots_experiments.figure8(probes, out / "fig8_probes.png", analysis_controller)
    total = len(PROBE_OBJECTS) * len(controllers) * trials
    with progress_bar(total, "probe trials", disable=not show_progress) as bar:
        stats = analysis.probe_statistics(
            controllers, trials, test, workers=workers, settings=world, progress=bar.update
        )
    quick_grid = ((0.0, 45.0, 90.0), (0.2, 3.0, 40.0))
    angles, masses = map_grid or (quick_grid if quick else (analysis.MAP_ANGLES_DEG, analysis.MAP_MASSES_KG))
    with progress_bar(len(angles) * len(masses), "meaning map", disable=not show_progress) as bar:
        mmap = MeaningMap.from_json(
            analysis.meaning_map(
                params, angles, masses, workers=workers, settings=world, progress=bar.update, word_feedback=fb
            )
        )
    plots_experiments.meaning_map_figure(mmap, out / "fig_meaning_map.png")
    hidden = analysis.hidden_trajectories(params, settings=world, word_feedback=fb)
    plots_experiments.hidden_figure(hidden, out / "fig_hidden_pca.png")
    return Meaning(
        analysis_controller=analysis_controller,
        figure7=Figure7(
            {n: analysis.label_run(r) for n, r in with_r.items()},
            {n: analysis.label_run(r) for n, r in without_r.items()},
        ),
        probes={n: analysis.probe_run(r) for n, r in probes.items()},
        probe_statistics={n: ProbeCounts.from_json(s) for n, s in stats.items()},
        meaning_map=mmap,
        hidden_states=analysis.hidden_states_summary(hidden),
    )
