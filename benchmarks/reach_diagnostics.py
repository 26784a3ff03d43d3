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
   stop rule "every output within X" (slow: about 90 s for X = 0.05).

    python benchmarks/reach_diagnostics.py [--results figures] [--speeds 0.45 1 3] [--tolerance 0.05]

The numbers are quoted in ``docs/meaning.md``.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np

from icubwords_lib.bptt import forward_closed_loop
from icubwords_lib.cli_experiments import load_controller_list
from icubwords_lib.experiments import open_loop_trial
from icubwords_lib.network import initial_hidden, step, unstack_params
from icubwords_lib.objects import TRAINING_OBJECTS, get_object
from icubwords_lib.training import TrainingSettings, load_training_set, train_replications
from icubwords_lib.world import DEFAULT_SETTINGS, WorldSettings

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


def replay_errors(controllers: list[dict], training_set: np.ndarray, settings: TrainingSettings):
    """Largest |shoulder prediction - recorded| per controller: training mode, and fed the recording."""
    closed, replay = [], []
    for params in controllers:
        fwd = forward_closed_loop(
            params,
            training_set,
            word_after_start=settings.word_after_start,
            mix_start_word=settings.mix_start_word,
        )
        closed.append(float(np.abs(fwd["y"][..., SHOULDER] - fwd["target"][..., SHOULDER]).max()))
        worst = 0.0
        for seq in training_set[:3]:  # the three sequences with roundness
            h, y = initial_hidden(), None
            for t in range(len(seq) - 1):
                x = seq[t].copy()
                # The word as in training: 0.1 m* at t = 0, then the network's own word output.
                x[5:] = 0.1 * seq[0, 5:] if t == 0 else y[5:]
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
    args = parser.parse_args()
    world = WorldSettings(fixation=args.fixation)
    controllers, training = load_controller_list(args.results / "controllers.npz")
    training_set = load_training_set(args.results / "training_set.npz")

    print(f"1. open-loop reach, {args.fixation} fixation (object-condition touched label final-shoulder):")
    n, hit, ok = reach_table(controllers, world, verbose=True)
    print(f"   speed limit {world.shoulder_speed} rad/s: touched {hit}/{n}, word outputs right {ok}/{n}")

    print("2. the arm's speed limit raised:")
    for speed in args.speeds:
        n, hit, ok = reach_table(controllers, dataclasses.replace(world, shoulder_speed=speed), verbose=False)
        print(f"   speed limit {speed} rad/s: touched {hit}/{n}, word outputs right {ok}/{n}")

    closed, replay = replay_errors(controllers, training_set, training.settings)
    print("3. largest shoulder error per controller (scaled units):")
    print("   training mode (closed loop): " + " ".join(f"{v:.2f}" for v in closed))
    print("   fed the recorded sensors:    " + " ".join(f"{v:.2f}" for v in replay))

    if args.tolerance is not None:
        t0 = time.perf_counter()
        settings = dataclasses.replace(training.settings, fit_tolerance=args.tolerance)
        result = train_replications(training_set, len(controllers), training.seed, settings)
        retrained = [unstack_params(result.params, r) for r in range(len(controllers))]
        n, hit, ok = reach_table(retrained, world, verbose=False)
        print(
            f"4. retrained with fit tolerance {args.tolerance} ({time.perf_counter() - t0:.0f} s): "
            f"{int(result.converged.sum())}/{len(controllers)} converged within {settings.max_epochs} epochs "
            f"(epochs {', '.join(map(str, result.epochs))}); touched {hit}/{n}, word outputs right {ok}/{n}"
        )


if __name__ == "__main__":
    main()
