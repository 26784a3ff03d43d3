"""A controller's open-loop battery runs, started as soon as that controller is trained.

The vectorised trainer (:func:`icubwords_lib.learning.training.train_replications`) stops each
replication at its own epoch: in the default recipe most are done by epoch 30,000 while the
slowest trains alone to 70,000 or more, on one core. :class:`EarlyRuns` holds a pool of worker
processes for the training and the battery together: the trainer's ``on_done`` callback hands it
each finished controller, whose battery trials start at once on the other cores, and
:func:`icubwords_lib.experiments.battery.run_battery` then takes the finished trials and runs only the
rest. A trial is a pure function of (condition, controller index, trial index, parameters,
battery settings, world), so the outcomes are identical to those of a battery run after the
training; trials started for parameters that are not the final ones are not used (the
parameters are compared bit for bit).
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Executor, Future, as_completed

import numpy as np

from icubwords_lib.base.checks import check_workers
from icubwords_lib.base.workers import process_pool
from icubwords_lib.experiments.battery import CONDITIONS, BatterySettings, battery_tasks
from icubwords_lib.experiments.open_loop import RunRecord, run_open_loop
from icubwords_lib.sim.settings import WorldSettings


class EarlyRuns:
    """Battery trials submitted per controller while the others still train.

    ``submit(r, params)`` (the trainer's ``on_done``) queues every trial of controller ``r``;
    :meth:`take` returns them when they are for the same parameters. ``pool`` is the executor the
    trials run in (also used for the trials that remain, :func:`run_battery`'s ``early``).
    """

    def __init__(
        self,
        pool: Executor,
        test: BatterySettings,
        world: WorldSettings,
        conditions: Sequence[str] = CONDITIONS,
    ) -> None:
        test.validate()
        self.pool = pool
        self.test = test
        self.world = world
        self.conditions = tuple(conditions)
        self._runs: dict[int, tuple[dict[str, np.ndarray], list[Future]]] = {}

    def submit(self, r: int, params: dict[str, np.ndarray]) -> None:
        """Start every battery trial of controller ``r`` with parameters ``params``."""
        kept = {name: np.array(a) for name, a in params.items()}
        tasks = battery_tasks({r: kept}, self.test, self.conditions, self.world)
        self._runs[r] = (kept, [self.pool.submit(run_open_loop, t) for t in tasks])

    @property
    def started(self) -> int:
        """How many controllers' trials were started."""
        return len(self._runs)

    def take(self, r: int, params: dict[str, np.ndarray]) -> list[Future] | None:
        """The futures of controller ``r``'s trials, in :func:`battery_tasks` order, if they were
        started for exactly ``params`` (bit for bit), else None."""
        got = self._runs.get(r)
        if got is None:
            return None
        kept, futures = got
        same = kept.keys() == params.keys() and all(
            np.array_equal(kept[k], np.asarray(params[k])) for k in kept
        )
        return futures if same else None

    def outcomes(
        self, controllers: Sequence[dict[str, np.ndarray]], progress: Callable[[int], None] | None = None
    ) -> list[RunRecord]:
        """Every battery outcome of ``controllers`` in :func:`battery_tasks` order (condition, then
        controller, then trial): the trials started here for exactly these parameters are taken, the
        others run in the pool now. ``progress(1)`` is called as each trial ends."""
        per_controller = []  # each controller's futures, condition by condition, trial by trial
        for r, params in enumerate(controllers):
            got = self.take(r, params)
            if got is None:
                tasks = battery_tasks({r: params}, self.test, self.conditions, self.world)
                got = [self.pool.submit(run_open_loop, t) for t in tasks]
            per_controller.append(got)
        if progress is not None:
            for _ in as_completed([f for got in per_controller for f in got]):
                progress(1)
        n = self.test.trials
        return [
            got[j * n + i].result()
            for j in range(len(self.conditions))
            for got in per_controller
            for i in range(n)
        ]

    def matches(self, test: BatterySettings, world: WorldSettings, conditions: Sequence[str]) -> bool:
        """Whether trials of these settings are the ones started here."""
        return test == self.test and world == self.world and tuple(conditions) == self.conditions


@contextlib.contextmanager
def early_runs(
    workers: int,
    test: BatterySettings,
    world: WorldSettings,
    conditions: Sequence[str] = CONDITIONS,
) -> Iterator[EarlyRuns | None]:
    """An :class:`EarlyRuns` on a pool of ``workers`` processes for the ``with`` block; None for one
    worker (the trials then run after the training, in this process)."""
    if check_workers(workers) == 1:
        yield None
        return
    with process_pool(workers) as pool:
        yield EarlyRuns(pool, test, world, conditions)


__all__ = ["EarlyRuns", "early_runs"]
