"""Back-propagation through time, by hand, for the closed-loop training of the paper.

Read this next to the paper's section "Training phase" and Eqs. 1-4. The network is
the one of :mod:`icubwords_lib.learning.network` (8 inputs, 10 recurrent hidden units, 8
outputs; logistic units; biases subtracted as in Eq. 1). No autograd library is used:
the backward pass is written out line by line, like Karpathy's min-char-rnn.

The training set ``s_star`` has shape (S, T, 8): S sequences (the paper: 6) of T
recorded patterns (the paper: 30), units in the order of
:data:`icubwords_lib.learning.network.UNIT_NAMES`, values in [0, 1]. The word units hold the
sequence's one-hot word at every step.

Closed-loop forward pass (Figure 2A; the decisions marked "decision" are ours, the
paper does not say)::

    x(0)   = s*(0)                                     the recorded pattern in full
    u_h(t) = w_hx x(t) + w_hh h(t-1) - k_h             Eq. 1, h(-1) = 0.5 (decision)
    h(t)   = sigma(u_h(t))                             Eq. 2 (sign corrected)
    u_y(t) = w_yh h(t) - k_y                           Eq. 1
    y(t)   = sigma(u_y(t))                             Eq. 2; target y*(t) = s*(t+1)
    x(t+1) = 0.1 s*(t+1) + 0.9 y(t)                    s = 0.1 s* + 0.9 s+  (and m)

for t = 0 .. T-2: T-1 = 29 predictions per sequence. The same mixing is used for the
sensory units (s) and the word units (m); ``m*`` is the experimenter's word at every
step (decision; ``word_after_start="zero"`` uses m* = 0 after t = 0 instead, so that
the word is "given explicitly only at the start").

The error (Eq. 3 as interpreted). Eq. 3 is printed as
``sum_S sum_t sum_i ((y* - y)(y - (1 - y)))^2``; its intent is the squared delta of a
logistic output unit, ``delta = (y* - y) y (1 - y)``. Gradient descent with Eq. 4
(``Delta w_ij = eta delta_i y_j + alpha Delta w_ij(n-1)``) and this delta is gradient
descent on the plain squared error, so (decision)::

    L = c * 1/2 * sum_{s,t,i} (y*_{i,t,s} - y_{i,t,s})^2       the minimised loss
    E = c *       sum_{s,t,i} delta_{i,t,s}^2                  Eq. 3: the stop criterion
    delta_{i,t,s} = (y*_{i,t,s} - y_{i,t,s}) y_{i,t,s} (1 - y_{i,t,s})

with ``c`` the normalisation (``normalisation="sum"``: c = 1, the sums as printed;
``"sequence"``: c = 1/S; ``"mean"``: c = 1/(S (T-1) 8)). E alone is not a measure of
fit: delta -> 0 also when an output saturates at the wrong value (y(1-y) -> 0). So
the plain sum of squared errors, its mean, and the largest |y* - y| are always
computed beside E. Which normalisation reproduces the paper is measured in
``docs/training_decisions.md``.

Alternative loss (``loss="cross_entropy"``): L = -c sum [y* ln y + (1 - y*) ln(1 - y)],
whose output delta is y* - y, without the factor y (1 - y) of Eq. 3's delta. The
squared loss has a flat spot where an output saturates at the wrong value (y (1 - y)
-> 0, so no error signal returns); measured on the real training set, this is what
keeps the sphere's two-step touch pulse from being learnt (``docs/training_decisions.md``).
E (Eq. 3, with the logistic delta) is computed the same way for both losses.

Gradients through the closed loop (decision, ``feedback_gradient=True``): x(t+1)
depends on y(t), so dL/dy(t) receives 0.9 dL/dx(t+1) as well as the direct error.
This is the exact gradient of L (:func:`loss_and_exact_gradient`, verified by
:func:`gradient_check`). ``feedback_gradient=False`` (the training recipe's) treats the
fed-back 0.9 y(t) as a constant input (the error signal then stops at each step's output,
as in teacher forcing); that is not the gradient of L and the gradient check does not
apply to it. :func:`loss_and_training_direction` returns whichever direction the loop
trains with; :func:`momentum_step` is Eq. 4, the update along it.

The closed loop is one :class:`ClosedLoopSpec` (normalisation, loss, feedback
gradient, how the word is given): training makes it with
:meth:`icubwords_lib.learning.training.TrainingSettings.closed_loop`, and every function that
runs the loop takes it, so a controller is always evaluated in the loop it was trained
in. Its defaults are the training recipe's, and so are the defaults of the small
functions that take one of its fields (:func:`loss_value`, :func:`recorded_part`,
:func:`first_input`, :func:`fit_metrics`).

The number of units is read from the training set (S, T, U): U = 8 in the paper's
layout (:data:`icubwords_lib.learning.network.N_INPUT`), 5 + k for a variant with k words.

Two implementations compute the same thing:

* :func:`loss_and_training_direction` (this module): one replication, the readable
  reference, one line per equation.
* :class:`icubwords_lib.learning.bptt_batched.BatchedBPTT`: R replications at once (parameters
  with a leading axis R), with preallocated buffers and fused weight matrices, used by
  training.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from icubwords_lib.learning.network import H_INIT, N_OUTPUT, SENSORY_UNITS, WORD_UNITS, hidden_size, sigmoid

#: Fraction of the recorded input mixed into the closed-loop input (s = 0.1 s* + 0.9 s+).
MIX_RECORDED: float = 0.1

NORMALISATIONS: tuple[str, ...] = ("sum", "sequence", "mean")
#: The minimised loss: ``"squared"`` (the paper's delta, Eq. 3) or ``"cross_entropy"``.
LOSSES: tuple[str, ...] = ("squared", "cross_entropy")
WORD_MODES: tuple[str, ...] = ("recorded", "zero")


@dataclass(frozen=True)
class ClosedLoopSpec:
    """How the closed loop runs and what it minimises; the defaults are the training recipe's.

    Made by :meth:`icubwords_lib.learning.training.TrainingSettings.closed_loop`; taken by the
    reference BPTT, :class:`~icubwords_lib.learning.bptt_batched.BatchedBPTT` and every function
    that runs the loop. Raises ValueError for a value that is not allowed.
    """

    #: the factor c of L and E: "sum" (c = 1), "sequence" (1/S) or "mean" (1/(S (T-1) 8))
    normalisation: str = "sum"
    #: BPTT through the fed-back 0.9 y(t) (the exact gradient of L; the printed recipe: True)
    feedback_gradient: bool = False
    #: m* after t = 0: "zero" (the word is given only at the start) or "recorded" (at every step)
    word_after_start: str = "zero"
    #: the minimised loss: "squared" (the paper's delta, Eq. 3) or "cross_entropy" (delta y* - y)
    loss: str = "cross_entropy"
    #: x(0) word = 0.1 m*(0), as at every later step with nothing self-generated yet
    mix_start_word: bool = True

    def __post_init__(self) -> None:
        for name, allowed in (
            ("normalisation", NORMALISATIONS),
            ("word_after_start", WORD_MODES),
            ("loss", LOSSES),
        ):
            if getattr(self, name) not in allowed:
                raise ValueError(f"{name} must be one of {allowed}, not {getattr(self, name)!r}")

    def with_feedback_gradient(self) -> ClosedLoopSpec:
        """The same loop with the exact gradient of L (what :func:`gradient_check` checks)."""
        return dataclasses.replace(self, feedback_gradient=True)


#: The closed loop of the training recipe (``TrainingSettings()``).
DEFAULT_LOOP = ClosedLoopSpec()


def normalisation_factor(normalisation: str, n_seq: int, n_steps: int, n_units: int = N_OUTPUT) -> float:
    """The factor c of L and E: 1 ("sum"), 1/S ("sequence") or 1/(S (T-1) U) ("mean") for S sequences
    of T steps with U output units (the paper: U = 8)."""
    if normalisation == "sum":
        return 1.0
    if normalisation == "sequence":
        return 1.0 / n_seq
    if normalisation == "mean":
        return 1.0 / (n_seq * (n_steps - 1) * n_units)
    raise ValueError(f"normalisation must be one of {NORMALISATIONS}, not {normalisation!r}")


def check_loss(loss: str) -> None:
    """Raise ValueError unless ``loss`` is one of :data:`LOSSES`."""
    if loss not in LOSSES:
        raise ValueError(f"loss must be one of {LOSSES}, not {loss!r}")


def loss_value(y: np.ndarray, target: np.ndarray, c: float, loss: str = DEFAULT_LOOP.loss) -> float:
    """The minimised loss: ``c/2 sum (y* - y)^2`` or ``-c sum [y* ln y + (1 - y*) ln(1 - y)]``."""
    if loss == "squared":
        return float(c * 0.5 * np.sum((target - y) ** 2))
    check_loss(loss)
    with np.errstate(divide="ignore", invalid="ignore"):  # y = 0 or 1: log 0 = -inf, 0 * -inf = nan
        terms = target * np.log(y) + (1 - target) * np.log1p(-y)
    return float(-c * np.sum(np.nan_to_num(terms, nan=0.0, neginf=-745.0)))


def recorded_part(s_star: np.ndarray, word_after_start: str = DEFAULT_LOOP.word_after_start) -> np.ndarray:
    """The recorded input s*(t) (and m*(t)) that the closed loop mixes in; shape like ``s_star``.

    ``"zero"`` (the default, :class:`ClosedLoopSpec`'s): word units set to 0 after t = 0 (the
    word only "at the beginning of the sequence"). ``"recorded"``: the training set itself (the
    word at every step).
    """
    if word_after_start == "recorded":
        return s_star
    if word_after_start == "zero":
        m = np.array(s_star, dtype=float)
        m[..., 1:, WORD_UNITS] = 0.0
        return m
    raise ValueError(f"word_after_start must be one of {WORD_MODES}, not {word_after_start!r}")


def first_input(s_star: np.ndarray, mix_start_word: bool = DEFAULT_LOOP.mix_start_word) -> np.ndarray:
    """x(0), shape (S, 8): s*(0) with the word mixed, 0.1 m*(0) (the default, :class:`ClosedLoopSpec`'s),
    or s*(0) in full (``mix_start_word=False``).

    ``mix_start_word=True`` treats the word at t = 0 like every later step,
    0.1 m*(0) + 0.9 x 0 (nothing self-generated yet); the sensors stay s*(0) in full.
    """
    x0 = np.array(s_star[:, 0], dtype=float)
    if mix_start_word:
        x0[:, WORD_UNITS] *= MIX_RECORDED
    return x0


# ----------------------------------------------------------------------------------
# One replication: the readable reference
# ----------------------------------------------------------------------------------


def forward_closed_loop(
    params: dict[str, np.ndarray],
    s_star: np.ndarray,
    spec: ClosedLoopSpec = DEFAULT_LOOP,
    *,
    input_noise: np.ndarray | None = None,
) -> dict[str, np.ndarray]:
    """Run one controller in closed loop over every sequence of the training set at once.

    Args:
        params: one controller (see :data:`icubwords_lib.learning.network.PARAM_SHAPES`).
        s_star: training set, shape (S, T, 8), values in [0, 1].
        spec: the closed loop; its ``word_after_start`` and ``mix_start_word`` are used here
            (see :func:`recorded_part` and :func:`first_input`).
        input_noise: optional (S, T, 5) array added to the five sensory inputs x(t)
            after the closed-loop mixing (``TrainingSettings.input_noise``; column T-1 unused).

    Returns:
        dict with ``x`` (S, T-1, 8) the inputs actually fed, ``h`` (S, T-1, 10) the
        hidden activations, ``y`` (S, T-1, 8) the outputs, ``target`` (S, T-1, 8) =
        s*(t+1).
    """
    s_star = np.asarray(s_star, dtype=float)
    n_seq, n_t, n_units = s_star.shape
    m_star = recorded_part(s_star, spec.word_after_start)
    w_hx, w_hh, k_h, w_yh, k_y = (params[k] for k in ("w_hx", "w_hh", "k_h", "w_yh", "k_y"))
    n_h = hidden_size(params)
    x = np.empty((n_seq, n_t - 1, n_units))
    h = np.empty((n_seq, n_t - 1, n_h))
    y = np.empty((n_seq, n_t - 1, n_units))
    h_prev = np.full((n_seq, n_h), H_INIT)
    x[:, 0] = first_input(s_star, spec.mix_start_word)  # x(0) = s*(0) (the word as the spec says)
    if input_noise is not None:
        x[:, 0, SENSORY_UNITS] += input_noise[:, 0]
    for t in range(n_t - 1):
        u_h = x[:, t] @ w_hx.T + h_prev @ w_hh.T - k_h  # Eq. 1 (hidden units)
        h[:, t] = sigmoid(u_h)  # Eq. 2
        u_y = h[:, t] @ w_yh.T - k_y  # Eq. 1 (output units)
        y[:, t] = sigmoid(u_y)  # Eq. 2
        if t + 1 < n_t - 1:
            x[:, t + 1] = (
                MIX_RECORDED * m_star[:, t + 1] + (1 - MIX_RECORDED) * y[:, t]
            )  # s = 0.1 s* + 0.9 s+
            if input_noise is not None:
                x[:, t + 1, SENSORY_UNITS] += input_noise[:, t + 1]
        h_prev = h[:, t]
    return {"x": x, "h": h, "y": y, "target": s_star[:, 1:]}


def fit_metrics(
    y: np.ndarray, target: np.ndarray, normalisation: str = DEFAULT_LOOP.normalisation
) -> dict[str, float]:
    """E (Eq. 3 as interpreted), plain squared errors and the largest |y* - y| of one controller.

    ``y`` and ``target`` have shape (S, T-1, 8). Returns ``E`` = c sum delta^2,
    ``sse`` = sum (y* - y)^2, ``mse`` = its mean over all S (T-1) 8 outputs and
    ``max_abs`` = max |y* - y| (activation units, outputs are in [0, 1]).
    """
    n_seq, n_steps = y.shape[0], y.shape[1] + 1
    c = normalisation_factor(normalisation, n_seq, n_steps, y.shape[2])
    err = target - y
    delta = err * y * (1 - y)  # Eq. 3: the delta of a logistic output unit
    return {
        "E": float(c * np.sum(delta**2)),
        "sse": float(np.sum(err**2)),
        "mse": float(np.mean(err**2)),
        "max_abs": float(np.max(np.abs(err))),
    }


def hidden_net_input_gradient(
    du_y: np.ndarray, w_yh: np.ndarray, dh_next: np.ndarray, h_t: np.ndarray
) -> np.ndarray:
    """dL/du_h(t), shape (S, H): the error reaching the hidden units at step t, back through Eq. 2.

    ``du_y`` (S, 8) is dL/du_y(t); ``w_yh`` (8, H); ``dh_next`` (S, H) is the error that
    reaches h(t) from step t+1 through u_h(t+1) (zero at the last step); ``h_t`` (S, H).
    """
    dh = du_y @ w_yh + dh_next  # dL/dh(t): through the outputs (Eq. 1) and through u_h(t+1)
    return dh * h_t * (1 - h_t)  # back through Eq. 2: sigma'(u_h) = h (1 - h)


#: The signature of :func:`hidden_net_input_gradient` (the course's exercise 2.5 writes one).
HiddenTerm = Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray], np.ndarray]


def loss_and_training_direction(
    params: dict[str, np.ndarray],
    training_set: np.ndarray,
    spec: ClosedLoopSpec = DEFAULT_LOOP,
    *,
    input_noise: np.ndarray | None = None,
    hidden_term: HiddenTerm = hidden_net_input_gradient,
) -> tuple[float, dict[str, np.ndarray]]:
    """The minimised loss L and the direction training descends, by BPTT, for one controller.

    The direction is the gradient dL/dparam when ``spec.feedback_gradient`` is True. When it is
    False (the default recipe's loop, :data:`DEFAULT_LOOP`) the fed-back 0.9 y(t) is treated as
    a constant input, so the error stops at each step's output: the direction is then *not* the
    gradient of L. :func:`loss_and_exact_gradient` gives the gradient in any loop.

    Args:
        params: one controller (see :data:`icubwords_lib.learning.network.PARAM_SHAPES`).
        training_set: s*, shape (S, T, 8), values in [0, 1].
        spec: the closed loop: the factor c of L (``normalisation``), the loss
            (``"squared"``: L = c/2 sum (y* - y)^2, whose output delta is the paper's
            (y* - y) y (1 - y); ``"cross_entropy"``: L = -c sum [y* ln y + (1 - y*) ln(1 - y)],
            whose output delta is y* - y, so a saturated wrong output still gets the full
            error signal), whether the error flows back through the fed-back 0.9 y(t)
            (``feedback_gradient``) and how the word is given.
        input_noise: optional (S, T, 5) noise on the sensory inputs (see :func:`forward_closed_loop`).
        hidden_term: the function computing dL/du_h(t) (default :func:`hidden_net_input_gradient`;
            the course swaps in a student's version and checks it with :func:`gradient_check`).

    Returns:
        L (a float) and a dict with the same keys and shapes as ``params`` holding the
        direction g (dL/dparam with the feedback gradient). Eq. 4's update is ``-eta g``
        (:func:`momentum_step`), i.e. ``eta delta y`` with ``delta = -dL/du``.
    """
    s_star = np.asarray(training_set, dtype=float)
    n_seq, n_t, n_units = s_star.shape
    c = normalisation_factor(spec.normalisation, n_seq, n_t, n_units)
    fwd = forward_closed_loop(params, s_star, spec, input_noise=input_noise)
    x, h, y, y_star = fwd["x"], fwd["h"], fwd["y"], fwd["target"]
    value = loss_value(y, y_star, c, spec.loss)

    w_hx, w_hh, w_yh = params["w_hx"], params["w_hh"], params["w_yh"]
    n_h = hidden_size(params)
    grads = {name: np.zeros_like(value, dtype=float) for name, value in params.items()}
    dx_next = np.zeros((n_seq, n_units))  # dL/dx(t+1), nothing after the last step
    dh_next = np.zeros((n_seq, n_h))  # dL/dh(t) through u_h(t+1)
    for t in reversed(range(n_t - 1)):
        dsig = y[:, t] * (1 - y[:, t])  # sigma'(u_y) = y (1 - y)
        if spec.loss == "squared":
            du_y = c * (y[:, t] - y_star[:, t]) * dsig  # = -c delta, Eq. 3's delta (y* - y) y (1 - y)
        else:
            du_y = c * (y[:, t] - y_star[:, t])  # cross-entropy: delta = y* - y
        if spec.feedback_gradient:
            du_y = du_y + (1 - MIX_RECORDED) * dx_next * dsig  # x(t+1) = 0.1 s*(t+1) + 0.9 y(t)
        grads["w_yh"] += du_y.T @ h[:, t]  # Eq. 4: Delta w_ij = -eta dL/dw_ij = eta delta_i y_j
        grads["k_y"] -= du_y.sum(axis=0)  # u = ... - k, so dL/dk = -dL/du
        du_h = hidden_term(du_y, w_yh, dh_next, h[:, t])  # dL/du_h(t), Eqs. 1-2 backwards
        h_prev = h[:, t - 1] if t > 0 else np.full((n_seq, n_h), H_INIT)
        grads["w_hx"] += du_h.T @ x[:, t]
        grads["w_hh"] += du_h.T @ h_prev
        grads["k_h"] -= du_h.sum(axis=0)
        dh_next = du_h @ w_hh  # into h(t-1)
        dx_next = du_h @ w_hx  # into x(t), hence into y(t-1)
    return value, grads


def loss_and_exact_gradient(
    params: dict[str, np.ndarray],
    training_set: np.ndarray,
    spec: ClosedLoopSpec = DEFAULT_LOOP,
    *,
    input_noise: np.ndarray | None = None,
    hidden_term: HiddenTerm = hidden_net_input_gradient,
) -> tuple[float, dict[str, np.ndarray]]:
    """The minimised loss L and its exact gradient dL/dparam for one controller, in the loop ``spec``.

    :func:`loss_and_training_direction` with ``spec.with_feedback_gradient()``: the error also
    flows back through the fed-back 0.9 y(t). Same arguments and returns; this is what
    :func:`gradient_check` checks.
    """
    return loss_and_training_direction(
        params, training_set, spec.with_feedback_gradient(), input_noise=input_noise, hidden_term=hidden_term
    )


def momentum_step(
    w: np.ndarray, dw: np.ndarray, g: np.ndarray, eta: float | np.ndarray, alpha: float | np.ndarray
) -> None:
    """Eq. 4 in place, batch mode: Delta w(n+1) = -eta g + alpha Delta w(n); w(n+1) = w(n) + Delta w(n+1).

    ``w`` (weights and biases, any shape) and ``dw`` (the previous update Delta w(n), same shape,
    zeros before the first update) are updated in place; ``g`` is the training direction
    (:func:`loss_and_training_direction`), same shape. ``eta`` (the learning rate) and ``alpha``
    (the momentum) are numbers, or arrays that broadcast against ``w`` (e.g. one value per
    replication, shape (R, 1, 1)). The operations, in this order: ``dw *= alpha; dw -= eta g;
    w += dw``.
    """
    dw *= alpha
    dw -= eta * g
    w += dw


def gradient_check(
    params: dict[str, np.ndarray],
    training_set: np.ndarray,
    spec: ClosedLoopSpec = DEFAULT_LOOP,
    eps: float = 1e-6,
    *,
    input_noise: np.ndarray | None = None,
    hidden_term: HiddenTerm = hidden_net_input_gradient,
) -> float:
    """Compare :func:`loss_and_exact_gradient` with central finite differences; return the error.

    The gradient checked is the exact one, so ``spec`` is used with ``feedback_gradient=True``.

    Every parameter is perturbed by +-eps in float64, giving
    ``g_num = (L(p + eps) - L(p - eps)) / (2 eps)``. For each parameter array the
    relative error ``||g - g_num|| / (||g|| + ||g_num||)`` is computed; the largest over
    the arrays is returned. Below 1e-6 means the hand-written BPTT is right (the values
    measured are in ``docs/training_decisions.md``). Costs 2 forward passes per parameter.

    The difference L(p + eps) - L(p - eps) is summed output by output (see the code), so
    that rounding in the large L itself does not swamp the small differences.
    """
    params = {k: np.array(v, dtype=np.float64) for k, v in params.items()}
    s_star = np.asarray(training_set, dtype=np.float64)
    spec = spec.with_feedback_gradient()
    c = normalisation_factor(spec.normalisation, *s_star.shape)
    _, grads = loss_and_exact_gradient(params, s_star, spec, input_noise=input_noise, hidden_term=hidden_term)
    worst = 0.0
    for name, p in params.items():
        numeric = np.zeros_like(p)
        for idx in np.ndindex(p.shape):
            old = p[idx]
            p[idx] = old + eps
            fwd_plus = forward_closed_loop(params, s_star, spec, input_noise=input_noise)
            p[idx] = old - eps
            fwd_minus = forward_closed_loop(params, s_star, spec, input_noise=input_noise)
            p[idx] = old
            y_plus, y_minus, y_star = fwd_plus["y"], fwd_minus["y"], fwd_plus["target"]
            # L+ - L- = c/2 sum[(y* - y+)^2 - (y* - y-)^2] = c/2 sum (y- - y+)(2 y* - y+ - y-),
            # summed output by output so that the large L itself never cancels.
            if spec.loss == "squared":
                diff = 0.5 * c * np.sum((y_minus - y_plus) * (2 * y_star - y_plus - y_minus))
            else:  # -c sum [y* ln(y+/y-) + (1 - y*) ln((1 - y+)/(1 - y-))], as log1p of small ratios
                diff = -c * np.sum(
                    y_star * np.log1p((y_plus - y_minus) / y_minus)
                    + (1 - y_star) * np.log1p((y_minus - y_plus) / (1 - y_minus))
                )
            numeric[idx] = diff / (2 * eps)
        denom = np.linalg.norm(grads[name]) + np.linalg.norm(numeric)
        rel = float(np.linalg.norm(grads[name] - numeric) / denom) if denom > 0 else 0.0
        worst = max(worst, rel)
    return worst
