"""Training the paper's ten controllers: batch BPTT with momentum, all replications at once.

The recipe of Marocco et al. (2010), "Training phase": BPTT in batch mode (one update
per epoch, after all sequences), learning rate 0.2, momentum 0.3 (Eq. 4), initial
weights uniform in [-0.01, 0.01], closed-loop input s = 0.1 s* + 0.9 s+, stop when
E < 0.001, 10 replications with different initial weights.

Eq. 4 as implemented, for every weight and bias w (biases are weights from a unit
held at -1, Eq. 1)::

    Delta w(n+1) = -eta dL/dw + alpha Delta w(n)      (= eta delta_i y_j + alpha Delta w(n))
    w(n+1)       = w(n) + Delta w(n+1)

with Delta w(0) = 0 (:func:`icubwords_lib.learning.bptt.momentum_step`; dL/dw is the loop's training
direction, :func:`icubwords_lib.learning.bptt.loss_and_training_direction`). "Epochs to threshold" is
the number n of updates after which the weights meet the stop rule: E < threshold (the
paper's) or every output within ``fit_tolerance`` of its target (the default), evaluated on
the weights before each update; a replication whose initial weights already met it would have 0 epochs.

The R replications are trained together: one :class:`~icubwords_lib.learning.bptt_batched.BatchedBPTT`
pass computes all of them per epoch. A replication that meets the stop rule is
frozen (its weights, epochs and errors recorded) and removed from the batch; the
others go on, up to ``max_epochs``. Replication i's initial weights come from
``numpy.random.default_rng([seed, i])``, so they do not depend on how many
replications are trained, and the result for replication i is bit-identical whether
it is trained alone or with nine others.

The decisions where the paper is silent or garbled (E's normalisation, gradients
through the feedback, the word after t = 0, h(-1)) are listed and measured in
``docs/training_decisions.md``; the defaults of :class:`TrainingSettings` are the
decisions taken there; how they differ from the recipe as printed
(:meth:`TrainingSettings.printed`) is said once, in the docstring of
:class:`TrainingSettings`. With ``clip_norm > 0`` each replication's gradient is rescaled
before Eq. 4 to norm at most ``clip_norm``::

    g <- g min(1, clip_norm / ||g||)        (||g|| over all 278 weights and biases)
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from icubwords_lib.base.checks import (
    check_replications,
    check_seed,
)
from icubwords_lib.learning.bptt import momentum_step
from icubwords_lib.learning.bptt_batched import BatchedBPTT, fuse_params, split_params
from icubwords_lib.learning.network import (
    N_HIDDEN,
    N_SENSORS,
    N_WORDS,
    ROUNDNESS_UNIT,
    SENSORY_UNITS,
    init_params,
    stack_params,
    unstack_params,
)
from icubwords_lib.learning.recipe import (  # noqa: F401 - re-exported: training.TrainingSettings, ... (learning.recipe)
    KEEP,
    LR_FLOOR,
    LR_IMPROVEMENT,
    NOISE_STREAM,
    PAPER_EPOCHS_FASTEST,
    PAPER_EPOCHS_MOST,
    PAPER_EPOCHS_SLOWEST,
    POST_02_DEFAULTS,
    RECIPES,
    STOP_RULES,
    TrainingSettings,
    recipe,
)
from icubwords_lib.learning.stop_rules import checked_outputs, with_wordless_copies
from icubwords_lib.sim.objects import PAPER_ROUNDNESS, TRAINING_OBJECTS
from icubwords_lib.sim.units import check_training_set


@dataclass(frozen=True)
class Replication:
    """How one replication's training ended (E, SSE and MSE as in :mod:`icubwords_lib.learning.bptt`)."""

    index: int  #: replication id (its seed word)
    epochs: int  #: updates until the stop rule was met, or the cap
    converged: bool  #: the stop rule was met
    E: float  #: final E (Eq. 3 as interpreted)
    sse: float  #: final plain sum of squared output errors
    mse: float  #: final mean squared output error
    max_abs_error: float  #: final largest |y* - y| over every output (activation units)

    def fits(self, tolerance: float = 0.1) -> bool:
        """Every output within ``tolerance`` of its target."""
        return self.max_abs_error <= tolerance

    def to_json(self) -> dict:
        """Plain JSON."""
        return asdict(self)

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> Replication:
        """Inverse of :meth:`to_json`."""
        return cls(
            index=int(data["index"]),
            epochs=int(data["epochs"]),
            converged=bool(data["converged"]),
            E=float(data["E"]),
            sse=float(data["sse"]),
            mse=float(data["mse"]),
            max_abs_error=float(data["max_abs_error"]),
        )


@dataclass
class TrainingResult:
    """R trained controllers with their history.

    Per-replication arrays have shape (R,); curves have shape (K, R) with K recorded
    epochs ``curve_epochs`` (every ``settings.record_every`` epochs, plus the last one).
    After a replication stops, its curve holds its final values.
    """

    params: dict[str, np.ndarray]  #: stacked parameters, ``w_hx`` of shape (R, 10, 8), ...
    epochs: np.ndarray  #: updates until the stop rule was met (or max_epochs if not converged), int
    converged: np.ndarray  #: the stop rule (E < threshold, or max |err| < fit_tolerance) met, bool
    E: np.ndarray  #: final E (Eq. 3 as interpreted, normalised as in settings)
    sse: np.ndarray  #: final plain sum of squared errors over S (T-1) 8 outputs
    mse: np.ndarray  #: final mean squared error (sse / (S (T-1) 8))
    max_abs: np.ndarray  #: final largest |y* - y| (activation units)
    curve_epochs: np.ndarray  #: (K,) epochs at which the curves were recorded
    curve_E: np.ndarray  #: (K, R)
    curve_sse: np.ndarray  #: (K, R)
    curve_max_abs: np.ndarray  #: (K, R)
    settings: TrainingSettings = field(default_factory=TrainingSettings)
    seed: int = 0
    replication_ids: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))

    @property
    def n_replications(self) -> int:
        """Number of replications R."""
        return int(self.epochs.shape[0])

    def controller_list(self) -> list[dict[str, np.ndarray]]:
        """One parameter dict per replication (unstacked), in replication order."""
        return [unstack_params(self.params, r) for r in range(self.n_replications)]

    def summary_rows(self) -> list[Replication]:
        """How each replication's training ended, one :class:`Replication` per replication."""
        return [
            Replication(
                index=int(self.replication_ids[r]),
                epochs=int(self.epochs[r]),
                converged=bool(self.converged[r]),
                E=float(self.E[r]),
                sse=float(self.sse[r]),
                mse=float(self.mse[r]),
                max_abs_error=float(self.max_abs[r]),
            )
            for r in range(self.n_replications)
        ]


#: progress(epoch, E of every replication (R,), done mask (R,)) - called every few hundred epochs.
ProgressCallback = Callable[[int, np.ndarray, np.ndarray], None]

#: ``on_done(r, params)``: replication ``r`` has stopped; ``params`` are its final parameters
#: (a dict of arrays, :data:`~icubwords_lib.learning.network.PARAM_SHAPES`), exactly those of the result.
DoneCallback = Callable[[int, dict[str, np.ndarray]], None]


def initial_params(
    n_replications: int, seed: int, init_scale: float = 0.01, n_hidden: int = N_HIDDEN, n_words: int = N_WORDS
) -> dict[str, np.ndarray]:
    """Stacked initial parameters (H = ``n_hidden``, ``n_words`` word units); replication i from
    ``default_rng([seed, i])``."""
    return stack_params(
        [
            init_params(
                np.random.default_rng([seed, i]), scale=init_scale, n_hidden=n_hidden, n_words=n_words
            )
            for i in range(n_replications)
        ]
    )


def train_replications(
    training_set: np.ndarray,
    n_replications: int = 10,
    seed: int = 0,
    settings: TrainingSettings | None = None,
    *,
    progress: ProgressCallback | None = None,
    progress_every: int = 500,
    on_done: DoneCallback | None = None,
    **overrides: object,
) -> TrainingResult:
    """Train R controllers together, each until it meets the stop rule (or max_epochs).

    Args:
        training_set: s*, shape (S, T, 8), values in [0, 1] (the paper: (6, 30, 8)); a variant
            with k words has 5 + k units (the controllers then have as many inputs and outputs).
        n_replications: R >= 1.
        seed: >= 0; replication i starts from ``default_rng([seed, i])``.
        settings: the recipe; keyword ``overrides`` replace single fields
            (e.g. ``max_epochs=5000``).
        progress: optional callback, see :data:`ProgressCallback`.
        progress_every: call ``progress`` every this many epochs.
        on_done: optional callback ``on_done(r, params)``, called once per replication as soon as
            it stops, with its final parameters (those of the returned result, so that its
            open-loop runs can start while the others train;
            :class:`icubwords_lib.experiments.early_runs.EarlyRuns`).

    Returns:
        A :class:`TrainingResult`.
    """
    settings = settings or TrainingSettings()
    if overrides:
        settings = TrainingSettings(**{**asdict(settings), **overrides})
    settings.validate()
    s_star = np.asarray(training_set, dtype=float)
    check_training_set(s_star, n_words=None)
    check_replications(n_replications)
    check_seed(seed)
    n_given = s_star.shape[0]
    if settings.wordless_copies:
        s_star = with_wordless_copies(s_star, roundness=settings.wordless_roundness)
    # the outputs the "fit" rule checks (None: all of them; stop_rules.checked_outputs)
    checked = (
        checked_outputs(
            s_star, n_given, settings.wordless_stop, settings.fit_tolerance, settings.mix_start_word
        )
        if settings.wordless_copies
        else None
    )
    n_rep, max_epochs, every = int(n_replications), int(settings.max_epochs), int(settings.record_every)
    lr, mom, thr = settings.learning_rate, settings.momentum, settings.threshold
    clip = float(settings.clip_norm)
    n_out = s_star.shape[0] * (s_star.shape[1] - 1) * s_star.shape[2]

    n_words = s_star.shape[2] - N_SENSORS
    w_h_all, w_y_all = fuse_params(
        initial_params(n_rep, seed, settings.init_scale, settings.n_hidden, n_words)
    )
    epochs = np.full(n_rep, max_epochs, dtype=np.int64)
    converged = np.zeros(n_rep, dtype=bool)
    final = {k: np.full(n_rep, np.nan) for k in ("E", "sse", "max_abs")}
    n_rec = max_epochs // every + 2
    curve_epochs = np.zeros(n_rec, dtype=np.int64)
    curves = {k: np.full((n_rec, n_rep), np.nan) for k in ("E", "sse", "max_abs")}
    last_E = np.full(n_rep, np.nan)
    # keep="best": each replication's best iterate by the stop rule's own measure, and its metrics
    keep_best = settings.keep in ("best", "best-sse")
    best = {
        k: np.full(n_rep, np.inf if k == "measure" else np.nan) for k in ("measure", "E", "sse", "max_abs")
    }
    best_h, best_y = w_h_all.copy(), w_y_all.copy()
    # the plateau schedule: a learning rate per replication, lowered when its best stops improving
    schedule = settings.lr_patience > 0
    lr_now = np.full(n_rep, lr)
    plateau_best = np.full(n_rep, np.inf)
    since = np.zeros(n_rep, dtype=np.int64)

    def make_engine(n: int) -> BatchedBPTT:
        return BatchedBPTT(s_star, n, settings.closed_loop(), n_hidden=settings.n_hidden)

    active = np.arange(n_rep)  # replications still training, in order
    w_h, w_y = w_h_all.copy(), w_y_all.copy()
    v_h, v_y = np.zeros_like(w_h), np.zeros_like(w_y)  # Delta w(n) of Eq. 4
    engine = make_engine(n_rep)
    # Input noise: replication i draws from its own stream, so results do not depend on R.
    noise_rngs = (
        [np.random.default_rng([seed, i, NOISE_STREAM]) for i in range(n_rep)]
        if settings.input_noise > 0 or settings.roundness_noise > 0
        else None
    )
    # the sd of each sensory unit's noise, (5, 1, 1); roundness_noise replaces input_noise there
    noise_sd = np.full((engine.noise_shape[0], 1, 1), settings.input_noise)
    if settings.roundness_noise > 0:
        noise_sd[ROUNDNESS_UNIT - SENSORY_UNITS.start] = settings.roundness_noise
    k = 0
    for epoch in range(max_epochs + 1):
        if noise_rngs is not None:
            if settings.roundness_noise > 0:
                draws = [noise_sd * noise_rngs[i].standard_normal(engine.noise_shape) for i in active]
            else:  # one sd for the five units (the draws of every run before roundness_noise)
                draws = [noise_rngs[i].normal(0.0, settings.input_noise, engine.noise_shape) for i in active]
            engine.set_input_noise(np.stack(draws))
        m, g_h, g_y = engine.run(w_h, w_y, with_loss=False)
        if checked is not None:  # max |err| over the checked outputs only (see stop_mask)
            m.max_abs = np.abs(engine.last_error[:, checked]).max(axis=1)
        last_E[active] = m.E
        measure = m.E if settings.stop == "E" else m.max_abs  # the stop rule's own measure
        if settings.keep == "best-sse":  # rank the iterates by their SSE over the checked outputs
            err = (
                engine.last_error.reshape(active.size, -1)
                if checked is None
                else engine.last_error[:, checked]
            )
            kept_by = np.einsum("ij,ij->i", err, err)
        else:
            kept_by = measure
        if keep_best:
            better = kept_by < best["measure"][active]
            if better.any():
                idx = active[better]
                best["measure"][idx], best["E"][idx], best["sse"][idx], best["max_abs"][idx] = (
                    kept_by[better],
                    m.E[better],
                    m.sse[better],
                    m.max_abs[better],
                )
                best_h[idx], best_y[idx] = w_h[better], w_y[better]
        if schedule:
            # the schedule watches the measure the kept iterate is ranked by
            improved = kept_by < plateau_best[active] * (1.0 - LR_IMPROVEMENT)
            plateau_best[active] = np.where(improved, kept_by, plateau_best[active])
            since[active] = np.where(improved, 0, since[active] + 1)
            lower = since[active] >= settings.lr_patience
            if lower.any():
                idx = active[lower]
                lr_now[idx] = np.maximum(lr_now[idx] * settings.lr_factor, lr * LR_FLOOR)
                since[idx] = 0
        record = epoch % every == 0 or epoch == max_epochs
        if record:
            curve_epochs[k] = epoch
            curves["E"][k, active] = m.E
            curves["sse"][k, active] = m.sse
            curves["max_abs"][k, active] = m.max_abs
            k += 1
        reached = m.E < thr if settings.stop == "E" else m.max_abs < settings.fit_tolerance
        done = reached.copy()
        if epoch == max_epochs:
            done[:] = True
        if done.any():  # freeze: keep the weights that met the stop rule, drop them from the batch
            idx = active[done]
            w_h_all[idx], w_y_all[idx] = w_h[done], w_y[done]
            epochs[idx] = epoch
            converged[idx] = reached[done]
            final["E"][idx], final["sse"][idx], final["max_abs"][idx] = (
                m.E[done],
                m.sse[done],
                m.max_abs[done],
            )
            if keep_best:  # a replication that never met the rule ends with its best iterate
                use = idx[~reached[done] & (best["measure"][idx] < kept_by[done])]
                w_h_all[use], w_y_all[use] = best_h[use], best_y[use]
                final["E"][use], final["sse"][use], final["max_abs"][use] = (
                    best["E"][use],
                    best["sse"][use],
                    best["max_abs"][use],
                )
            if on_done is not None:  # the replications' final weights, now fixed
                done_params = split_params(w_h_all[idx], w_y_all[idx])
                for j, r in enumerate(idx):
                    on_done(int(r), {name: np.array(a[j]) for name, a in done_params.items()})
            if not record:  # make the curves end exactly at the stop epoch
                curves["E"][k, idx], curves["sse"][k, idx], curves["max_abs"][k, idx] = (
                    m.E[done],
                    m.sse[done],
                    m.max_abs[done],
                )
            keep = ~done
            active = active[keep]
            if active.size == 0:
                if not record:
                    curve_epochs[k] = epoch
                    k += 1
                break
            w_h, w_y, v_h, v_y = w_h[keep], w_y[keep], v_h[keep], v_y[keep]
            g_h, g_y = g_h[keep], g_y[keep]
            engine = make_engine(active.size)
        if progress is not None and epoch % progress_every == 0:
            progress(epoch, last_E.copy(), ~np.isin(np.arange(n_rep), active))
        if clip > 0:  # gradient norm clipping (Pascanu et al. 2013): g <- g min(1, clip / ||g||)
            norm = np.sqrt(np.einsum("rij,rij->r", g_h, g_h) + np.einsum("rij,rij->r", g_y, g_y))
            scale = np.minimum(1.0, clip / np.maximum(norm, 1e-300))[:, None, None]
            g_h *= scale
            g_y *= scale
        # Eq. 4: Delta w(n+1) = -eta dL/dw + alpha Delta w(n); batch mode, one update per epoch
        eta = lr_now[active][:, None, None] if schedule else lr  # (R, 1, 1) with the plateau schedule
        momentum_step(w_h, v_h, g_h, eta, mom)
        momentum_step(w_y, v_y, g_y, eta, mom)
    if progress is not None:
        progress(int(epochs.max()), last_E.copy(), np.ones(n_rep, dtype=bool))

    # trim the curves and hold each replication's final value after it stopped
    curve_epochs = curve_epochs[:k]
    for name in curves:
        c = curves[name][:k]
        for r in range(n_rep):
            after = curve_epochs >= epochs[r]
            c[after, r] = final[name][r]
        curves[name] = c
    return TrainingResult(
        params=split_params(w_h_all, w_y_all),
        epochs=epochs,
        converged=converged,
        E=final["E"],
        sse=final["sse"],
        mse=final["sse"] / n_out,
        max_abs=final["max_abs"],
        curve_epochs=curve_epochs,
        curve_E=curves["E"],
        curve_sse=curves["sse"],
        curve_max_abs=curves["max_abs"],
        settings=settings,
        seed=int(seed),
        replication_ids=np.arange(n_rep, dtype=np.int64),
    )


def synthetic_training_set(n_steps: int = 30) -> np.ndarray:
    """A stand-in training set of the paper's layout, (6, n_steps, 8), for tests and development.

    Sequences 0-2: sphere, box, cylinder with roundness 0.87, 0.71, 0.43; 3-5: the same
    with roundness 0. The shoulder ramps up until contact; touch is a short pulse
    (sphere, rolls away), a long one (box, slides) or stays on (cylinder, blocks the
    arm, which stops); the neck follows the object. Not a recording: shapes and value
    ranges only.
    """
    t = np.arange(n_steps, dtype=float)
    roundness = tuple(PAPER_ROUNDNESS[name] for name in TRAINING_OBJECTS)  # one object per word
    n_obj = len(roundness)
    out = np.zeros((2 * n_obj, n_steps, N_SENSORS + n_obj))
    for k in range(n_obj):
        contact = n_steps // 3 + k - 1
        shoulder = np.clip(0.2 + 0.6 * t / n_steps, 0, 1)
        touch = np.zeros(n_steps)
        if k == 0:
            touch[contact : contact + 2] = 1
        elif k == 1:
            touch[contact : contact + n_steps // 4] = 1
        else:
            touch[contact:] = 1
            shoulder = np.where(t < contact, shoulder, shoulder[contact])
        moved = np.clip(t - contact, 0, None) / n_steps
        pan = 0.5 + (0.4, 0.2, 0.0)[k] * moved
        tilt = 0.4 + (0.3, 0.1, 0.0)[k] * moved
        for j, rnd in ((k, roundness[k]), (k + n_obj, 0.0)):
            out[j, :, 0], out[j, :, 1], out[j, :, 2], out[j, :, 3] = shoulder, pan, tilt, touch
            out[j, :, 4] = rnd
            out[j, :, N_SENSORS + k] = 1.0  # the object's one-hot word
    return out
