"""The paper's neural controller: a recurrent network of logistic units (Eqs. 1-2).

Marocco et al. (2010) use "a fully connected recurrent neural network with 10 hidden
units, eight input units and eight output units". The outputs predict the next input.
This module holds the network itself: its sizes and unit names, its parameters, and
one step of activation. Training (BPTT through the closed loop) lives in
:mod:`icubwords_lib.learning.bptt` and :mod:`icubwords_lib.learning.training`.

Connectivity (a decision; the paper's Figure 2 shows input -> hidden -> output with
recurrent hidden units, and gives no further detail):

* each hidden unit receives the 8 inputs of this cycle and the 10 hidden activations
  of the previous cycle (all of them, including its own), plus a bias;
* each output unit receives the 10 hidden activations of this cycle, plus a bias;
* there are no direct input -> output weights and no output -> hidden weights (the
  outputs reach the network again only through the next cycle's input, which is the
  closed loop of Figure 2A). "Fully connected" is read as "every layer fully connected
  to the next, and the hidden layer fully connected to itself" - the Elman-type
  architecture of the Yamashita & Tani (2008) line of work the paper follows.

Equations, with ``sigma`` the logistic function (Eq. 2; the printed ``1 - e^-u`` is a
typo for ``1 + e^-u``: with a minus sign the "activation" diverges at u = 0)::

    u_h(t) = w_hx x(t) + w_hh h(t-1) - k_h        (Eq. 1 for the hidden units)
    h(t)   = sigma(u_h(t))                         (Eq. 2)
    u_y(t) = w_yh h(t) - k_y                       (Eq. 1 for the output units)
    y(t)   = sigma(u_y(t))                         (Eq. 2)

The bias ``k`` is *subtracted*, as printed in Eq. 1. ``w_ab`` is the matrix of weights
from layer ``b`` to layer ``a`` (row = receiving unit ``i``, column = sending unit
``j``, as in the paper's ``w_ij``).

The initial hidden state ``h(-1)`` is fixed at :data:`H_INIT` = 0.5 for every unit
(the logistic's midpoint, i.e. the activation of a unit with zero net input); it is
not learned.

Every function works for one controller (parameters ``w_hx`` of shape (10, 8), ...)
and for ``R`` controllers at once (parameters with a leading replication axis,
``w_hx`` of shape (R, 10, 8), and states with a matching leading axis).
"""

from __future__ import annotations

import numpy as np

from icubwords_lib.base.checks import check_int
from icubwords_lib.base.errors import InputError
from icubwords_lib.sim.units import N_INPUT as N_INPUT
from icubwords_lib.sim.units import N_SENSORS as N_SENSORS
from icubwords_lib.sim.units import N_WORDS as N_WORDS
from icubwords_lib.sim.units import ROUNDNESS_UNIT as ROUNDNESS_UNIT
from icubwords_lib.sim.units import (  # the layout of the input vector, re-exported with the network
    SENSOR_UNIT_NAMES as SENSOR_UNIT_NAMES,
)
from icubwords_lib.sim.units import SENSORY_UNITS as SENSORY_UNITS
from icubwords_lib.sim.units import UNIT_NAMES as UNIT_NAMES
from icubwords_lib.sim.units import WORD_UNIT_NAMES as WORD_UNIT_NAMES
from icubwords_lib.sim.units import WORD_UNITS as WORD_UNITS

#: Number of hidden (recurrent) units.
N_HIDDEN: int = 10
#: Number of output units: the prediction of the next input, unit by unit.
N_OUTPUT: int = N_INPUT

#: Fixed initial hidden activation h(-1) of every hidden unit (not learned).
H_INIT: float = 0.5


def param_shapes(n_hidden: int = N_HIDDEN, n_words: int = N_WORDS) -> dict[str, tuple[int, ...]]:
    """Parameter names and their shapes for one controller with ``n_hidden`` hidden units and
    ``n_words`` word units (so :data:`N_SENSORS` + ``n_words`` input and output units)."""
    n_units = N_SENSORS + n_words
    return {
        "w_hx": (n_hidden, n_units),  # input -> hidden
        "w_hh": (n_hidden, n_hidden),  # hidden(t-1) -> hidden(t), the recurrence
        "k_h": (n_hidden,),  # hidden biases (subtracted, Eq. 1)
        "w_yh": (n_units, n_hidden),  # hidden -> output
        "k_y": (n_units,),  # output biases (subtracted, Eq. 1)
    }


#: Parameter names and their shapes for one controller of the paper's size (10 hidden units).
PARAM_SHAPES: dict[str, tuple[int, ...]] = param_shapes()


#: Most hidden units: 20 times the paper's 10. Memory and time grow with the square of the
#: hidden size (the recurrent weights), times the replications trained together.
MAX_HIDDEN: int = 200


def check_hidden(n_hidden: object) -> int:
    """Return ``n_hidden`` if it is a whole number in [1, :data:`MAX_HIDDEN`], else raise InputError."""
    return check_int(
        n_hidden, "number of hidden units", 1, MAX_HIDDEN, "20 times the paper's 10; cost grows as its square"
    )


def check_params(params: object, name: str = "controller") -> dict[str, np.ndarray]:
    """Return ``params`` if it is one controller's parameters: a dict with every array of
    :func:`param_shapes` (for its number of hidden units, read from ``w_hh``, and of words, read
    from ``k_y``), finite numbers of those shapes; else InputError naming ``name`` and the first
    thing wrong."""
    if not isinstance(params, dict):
        raise InputError(
            f"{name} must be a dict of parameter arrays ({', '.join(PARAM_SHAPES)}), "
            f"not {type(params).__name__}"
        )
    missing = [k for k in PARAM_SHAPES if k not in params]
    if missing:
        raise InputError(f"{name} lacks the parameter array(s) {', '.join(missing)}")
    w_hh = np.asarray(params["w_hh"])
    n_hidden = w_hh.shape[-1] if w_hh.ndim == 2 else 0
    if not 1 <= n_hidden <= MAX_HIDDEN:
        raise InputError(f"{name}: w_hh has shape {w_hh.shape}; expected (H, H), H from 1 to {MAX_HIDDEN}")
    k_y = np.asarray(params["k_y"])
    n_words = k_y.shape[0] - N_SENSORS if k_y.ndim == 1 and k_y.shape[0] > N_SENSORS else N_WORDS
    for k, shape in param_shapes(n_hidden, n_words).items():
        a = np.asarray(params[k])
        if a.shape != shape or a.dtype.kind not in "iuf":
            raise InputError(f"{name}: {k} has shape {a.shape} ({a.dtype}); expected {shape} numbers")
        if not np.all(np.isfinite(a)):
            raise InputError(f"{name}: {k} contains NaN or infinite values")
    return params


def hidden_size(params: dict[str, np.ndarray]) -> int:
    """The number of hidden units of one controller or of R stacked controllers."""
    return int(params["w_hh"].shape[-1])


def word_count(params: dict[str, np.ndarray]) -> int:
    """The number of word units of one controller or of R stacked controllers (:data:`N_WORDS`
    for the paper's layout): its output units, read from ``k_y``, after the sensory ones."""
    return int(params["k_y"].shape[-1]) - N_SENSORS


def check_words(n_words: object) -> int:
    """Return ``n_words`` if it is a whole number of word units, 1 or more, else raise InputError."""
    return check_int(n_words, "number of words", 1, None)


def init_params(
    rng: np.random.Generator, scale: float = 0.01, n_hidden: int = N_HIDDEN, n_words: int = N_WORDS
) -> dict[str, np.ndarray]:
    """Draw one controller's parameters uniformly in [-scale, scale] (paper: 0.01).

    Weights and biases alike are drawn, in the order of :func:`param_shapes`, from
    ``rng``. Returns a dict name -> float64 array of the shape in
    ``param_shapes(n_hidden, n_words)``.
    """
    shapes = param_shapes(check_hidden(n_hidden), check_words(n_words))
    return {name: rng.uniform(-scale, scale, size=shape) for name, shape in shapes.items()}


def stack_params(params_list: list[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    """Stack R controllers' parameters along a new leading replication axis."""
    return {name: np.stack([p[name] for p in params_list]) for name in PARAM_SHAPES}


def unstack_params(params: dict[str, np.ndarray], r: int) -> dict[str, np.ndarray]:
    """Return a copy of replication ``r``'s parameters from a stacked dict."""
    return {name: np.array(params[name][r]) for name in PARAM_SHAPES}


def sigmoid(u: np.ndarray) -> np.ndarray:
    """The logistic function 1 / (1 + e^-u) (Eq. 2, sign corrected), elementwise."""
    return 1.0 / (1.0 + np.exp(-u))


def initial_hidden(n_batch: tuple[int, ...] | int = (), n_hidden: int = N_HIDDEN) -> np.ndarray:
    """The hidden state before the first step, h(-1) = :data:`H_INIT`; shape (*n_batch, n_hidden)."""
    if isinstance(n_batch, int):
        n_batch = (n_batch,)
    return np.full((*n_batch, n_hidden), H_INIT)


def _matvec(w: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Weights times activations: w (i, j) with v (..., j), or w (R, i, j) with v (R, ..., j)."""
    if w.ndim == 2:
        return v @ w.T
    return np.einsum("rij,r...j->r...i", w, v)


def step(params: dict[str, np.ndarray], x_t: np.ndarray, h_prev: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One sensorimotor cycle (Eqs. 1-2): input ``x_t`` and previous hidden state -> (y_t, h_t).

    Args:
        params: one controller (``w_hx`` of shape (10, 8), ...) or R controllers
            (``w_hx`` of shape (R, 10, 8), ...).
        x_t: input activations in [0, 1], in the order of :data:`UNIT_NAMES`;
            shape (8,) or (..., 8) for one controller, (R, 8) or (R, ..., 8) for R.
        h_prev: hidden activations of the previous cycle, shape like ``x_t`` with 10
            in the last axis (use :func:`initial_hidden` for the first cycle).

    Returns:
        ``y_t``: output activations (the predicted next input), shape like ``x_t``;
        ``h_t``: the new hidden activations, shape like ``h_prev``.
    """
    x_t = np.asarray(x_t, dtype=float)
    h_prev = np.asarray(h_prev, dtype=float)
    batched = params["w_hx"].ndim == 3
    k_h, k_y = params["k_h"], params["k_y"]
    if batched:  # biases (R, n) broadcast over any batch axes between R and the unit axis
        k_h = k_h.reshape(k_h.shape[0], *([1] * (x_t.ndim - 2)), k_h.shape[1])
        k_y = k_y.reshape(k_y.shape[0], *([1] * (x_t.ndim - 2)), k_y.shape[1])
    u_h = _matvec(params["w_hx"], x_t) + _matvec(params["w_hh"], h_prev) - k_h  # Eq. 1 (hidden)
    h_t = sigmoid(u_h)  # Eq. 2
    u_y = _matvec(params["w_yh"], h_t) - k_y  # Eq. 1 (output)
    y_t = sigmoid(u_y)  # Eq. 2
    return y_t, h_t


def run_given_inputs(params: dict[str, np.ndarray], inputs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Feed a given input sequence (open loop) through one or R controllers.

    ``inputs`` has shape (T, ..., 8) for one controller or (R, T, ..., 8) for R; returns
    the outputs ``y`` (same shape) and hidden activations (same shape with H units),
    starting from :func:`initial_hidden`.
    """
    inputs = np.asarray(inputs, dtype=float)
    batched = params["w_hx"].ndim == 3
    t_axis = 1 if batched else 0
    n_t = inputs.shape[t_axis]
    x0 = np.take(inputs, 0, axis=t_axis)
    h = initial_hidden(x0.shape[:-1], hidden_size(params))
    ys, hs = [], []
    for t in range(n_t):
        y, h = step(params, np.take(inputs, t, axis=t_axis), h)
        ys.append(y)
        hs.append(h)
    return np.stack(ys, axis=t_axis), np.stack(hs, axis=t_axis)
