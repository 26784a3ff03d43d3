"""Diagnostics: does the trained network's arm reach the object in the open loop, and why not?

Prints, for the controllers of a finished reproduction (default ``figures/``):

1. per controller, for sphere, box and cylinder with (Ling) and without (NoLing) the
   word, at the objects' standard places: T if the hand touched the object, the label
   at the end and the final shoulder reading (scaled; the recorded reach ends at 0.00
   for sphere and box, 0.23 for the cylinder);
2. the same totals with the arm's speed limit raised (``--speeds``): is the arm too
   slow to follow the network's shoulder targets?
3. the network's largest shoulder error on the training sequences in its training mode
   (closed loop, 0.9 of each input self-generated) and when it is fed the recorded
   sensors in full (the open loop, in a world that repeated the recording exactly);
4. with ``--tolerance X``: the same touch totals for 10 controllers retrained with the
   stop rule "every output within X" (slow: about 70 s for X = 0.05);
5. with ``--noise SD ...``: for each SD, 10 controllers retrained with Gaussian noise of
   that sd on the sensory inputs (``TrainingSettings.input_noise``; about 80 s each): the
   touch totals, and what the words then mean: how many of the 30 runs without word and
   roundness end with the right label and how many of those had it already at t = 0,
   before any contact, and the labels the 10 controllers give the three probes.

    python benchmarks/reach_diagnostics.py [--results figures] [--speeds 1 3] [--tolerance 0.05]
                                           [--noise 0.05 0.1]

The numbers are quoted in ``docs/meaning.md``.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np

from icubwords_lib.experiments.analysis import probe_runs, word_runs
from icubwords_lib.experiments.open_loop import open_loop_trial
from icubwords_lib.learning.bptt import forward_closed_loop
from icubwords_lib.learning.files import load_controller_list, load_training_set
from icubwords_lib.learning.network import WORD_UNITS, initial_hidden, step, unstack_params
from icubwords_lib.learning.training import TrainingSettings, train_replications
from icubwords_lib.sim.objects import PROBE_OBJECTS, TRAINING_OBJECTS, get_object
from icubwords_lib.sim.world import DEFAULT_SETTINGS, WorldSettings

SHOULDER = 0


def reach_table(controllers: list[dict], world: WorldSettings, verbose: bool) -> tuple[int, int, int]:
    """Run Ling and NoLing for every controller and training object; return (trials, touched, right)."""
    n = touched = right = 0
    for r, params in enumerate(controllers):
        cells = []
        for name in TRAINING_OBJECTS:
            word = get_object(name).word
            for given in (word, None):
                run = open_loop_trial(params, name, word=given, settings=world)
                hit = run.trial.first_contact is not None
                n, touched, right = n + 1, touched + hit, right + run.success(word)
                tag = "L" if given is not None else "N"
                final = run.trial.sensors[-1, SHOULDER]
                cells.append(f"{name[:3]}-{tag} {'T' if hit else '.'} {run.label} {final:.2f}")
        if verbose:
            print(f"  {r:2d}  " + "  ".join(cells))
    return n, touched, right


def meaning_summary(controllers: list[dict], world: WorldSettings) -> str:
    """Without word and roundness: right at the end, right from t = 0; and the probes' labels."""
    right = from_start = 0
    for params in controllers:
        for name, run in word_runs(params, TRAINING_OBJECTS, roundness_input=False, settings=world).items():
            labels = np.argmax(run.word_outputs, axis=1)
            word = get_object(name).word
            right += int(labels[-1] == word)
            from_start += int(labels[-1] == word and np.all(labels == word))
    counts = {name: [0, 0, 0] for name in PROBE_OBJECTS}
    for params in controllers:
        for name, run in probe_runs(params, settings=world).items():
            counts[name][run.label - 1] += 1
    n = 3 * len(controllers)
    probes = "; ".join(f"{name} labels 1/2/3: {'/'.join(map(str, c))}" for name, c in counts.items())
    return (
        f"without word and roundness {right}/{n} runs end with the right label, {from_start} of them "
        f"with that label from t = 0; probes (paper: rolling 1, sliding 2, fixed box 3): {probes}"
    )


def replay_errors(controllers: list[dict], training_set: np.ndarray, settings: TrainingSettings):
    """Largest |shoulder prediction - recorded| per controller: training mode, and fed the recording."""
    closed, replay = [], []
    for params in controllers:
        fwd = forward_closed_loop(params, training_set, settings.closed_loop())
        closed.append(float(np.abs(fwd["y"][..., SHOULDER] - fwd["target"][..., SHOULDER]).max()))
        worst = 0.0
        for seq in training_set[:3]:  # the three sequences with roundness
            h, y = initial_hidden(), None
            for t in range(len(seq) - 1):
                x = seq[t].copy()
                # The word as in training: 0.1 m* at t = 0, then the network's own word output.
                x[WORD_UNITS] = 0.1 * seq[0, WORD_UNITS] if t == 0 else y[WORD_UNITS]
                y, h = step(params, x, h)
                worst = max(worst, abs(float(y[SHOULDER]) - float(seq[t + 1, SHOULDER])))
        replay.append(worst)
    return closed, replay


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--results", type=Path, default=Path("figures"), help="a reproduction's folder")
    parser.add_argument("--fixation", default=DEFAULT_SETTINGS.fixation, choices=("centroid", "base"))
    parser.add_argument("--speeds", type=float, nargs="*", default=[1.0, 3.0], help="arm speed limits, rad/s")
    parser.add_argument("--tolerance", type=float, default=None, help="also retrain with this fit tolerance")
    parser.add_argument(
        "--noise", type=float, nargs="*", default=[], help="also retrain with these input noises"
    )
    args = parser.parse_args()
    world = WorldSettings(fixation=args.fixation)
    controllers, training = load_controller_list(args.results / "controllers.npz")
    training_set = load_training_set(args.results / "training_set.npz")

    print(f"1. open-loop reach, {args.fixation} fixation (object-condition touched label final-shoulder):")
    n, hit, ok = reach_table(controllers, world, verbose=True)
    touched_default = hit
    print(f"   speed limit {world.shoulder_speed} rad/s: touched {hit}/{n}, word outputs right {ok}/{n}")

    print("2. the arm's speed limit raised:")
    for speed in args.speeds:
        n, hit, ok = reach_table(controllers, dataclasses.replace(world, shoulder_speed=speed), verbose=False)
        print(f"   speed limit {speed} rad/s: touched {hit}/{n}, word outputs right {ok}/{n}")

    closed, replay = replay_errors(controllers, training_set, training.settings)
    print("3. largest shoulder error per controller (scaled units):")
    print("   training mode (closed loop): " + " ".join(f"{v:.2f}" for v in closed))
    print("   fed the recorded sensors:    " + " ".join(f"{v:.2f}" for v in replay))

    def retrain(**change: object) -> tuple[object, list[dict], float]:
        """The controllers retrained with the run's recipe changed by ``change``; and the seconds."""
        t0 = time.perf_counter()
        settings = dataclasses.replace(training.settings, **change)
        result = train_replications(training_set, len(controllers), training.seed, settings)
        params = [unstack_params(result.params, r) for r in range(len(controllers))]
        return result, params, time.perf_counter() - t0

    if args.tolerance is not None:
        result, retrained, seconds = retrain(fit_tolerance=args.tolerance)
        n, hit, ok = reach_table(retrained, world, verbose=False)
        print(
            f"4. retrained with fit tolerance {args.tolerance} ({seconds:.0f} s): "
            f"{int(result.converged.sum())}/{len(controllers)} converged within "
            f"{result.settings.max_epochs} epochs (epochs {', '.join(map(str, result.epochs))}); "
            f"touched {hit}/{n}, word outputs right {ok}/{n}"
        )

    if args.noise:
        print(f"5. retrained with noise on the sensory inputs (noise 0: the controllers of {args.results}):")
        print(f"   sd 0: touched {touched_default}/{n}; " + meaning_summary(controllers, world))
    for sd in args.noise:
        result, noisy, seconds = retrain(input_noise=sd)
        n, hit, ok = reach_table(noisy, world, verbose=False)
        print(
            f"   sd {sd} ({seconds:.0f} s; {int(result.converged.sum())}/{len(noisy)} fit, "
            f"epochs {min(result.epochs)}-{max(result.epochs)}): touched {hit}/{n}, "
            f"word outputs right {ok}/{n}; " + meaning_summary(noisy, world)
        )


if __name__ == "__main__":
    main()
