"""Back-propagation through time for R replications at once: the fast engine used by training.

The same equations as the readable reference :func:`icubwords_lib.learning.bptt.loss_and_training_direction`
(read that first, with the paper's Eqs. 1-4; the tests check agreement to 1e-12), in the
same closed loop (:class:`~icubwords_lib.learning.bptt.ClosedLoopSpec`), arranged for speed:
:class:`BatchedBPTT` holds preallocated buffers and fused weight matrices
(:func:`fuse_params`); :func:`batched_loss_and_training_direction` is its dict-in, dict-out front end.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from icubwords_lib.learning.bptt import (
    DEFAULT_LOOP,
    MIX_RECORDED,
    ClosedLoopSpec,
    first_input,
    loss_value,
    normalisation_factor,
    recorded_part,
)
from icubwords_lib.learning.network import H_INIT, N_HIDDEN, N_SENSORS, SENSORY_UNITS, hidden_size


def fuse_params(params: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Pack R controllers into two fused matrices acting on [activations, -1].

    ``W_h = [w_hx | w_hh | k_h]`` of shape (R, 10, 19) acts on z = [x(t), h(t-1), -1],
    so ``W_h z = w_hx x + w_hh h - k_h`` is Eq. 1; ``W_y = [w_yh | k_y]`` of shape
    (R, 8, 11) acts on [h(t), -1].
    """
    w_h = np.concatenate([params["w_hx"], params["w_hh"], params["k_h"][..., None]], axis=-1)
    w_y = np.concatenate([params["w_yh"], params["k_y"][..., None]], axis=-1)
    return np.ascontiguousarray(w_h, dtype=float), np.ascontiguousarray(w_y, dtype=float)


def split_params(w_h: np.ndarray, w_y: np.ndarray) -> dict[str, np.ndarray]:
    """Inverse of :func:`fuse_params` (copies); the hidden size and the number of input units
    are read from ``w_h``'s shape (H, U + H + 1)."""
    n_h = w_h.shape[-2]
    n_in = w_h.shape[-1] - n_h - 1
    return {
        "w_hx": w_h[..., :n_in].copy(),
        "w_hh": w_h[..., n_in : n_in + n_h].copy(),
        "k_h": w_h[..., -1].copy(),
        "w_yh": w_y[..., :n_h].copy(),
        "k_y": w_y[..., -1].copy(),
    }


@dataclass
class BatchMetrics:
    """Per-replication fit measures of one epoch, each an array of shape (R,)."""

    loss: np.ndarray  #: L = c/2 sum (y* - y)^2, the minimised quantity
    E: np.ndarray  #: Eq. 3 as interpreted, c sum delta^2, the stop criterion
    sse: np.ndarray  #: plain sum of squared errors sum (y* - y)^2
    max_abs: np.ndarray  #: max |y* - y|


class BatchedBPTT:
    """Closed-loop forward and backward pass for R replications, with reusable buffers.

    The same equations as :func:`~icubwords_lib.learning.bptt.loss_and_training_direction` (the tests
    check agreement to 1e-12), arranged for speed. At 10 replications the cost is the number of NumPy
    calls, not arithmetic, so: each call handles all R replications and all S sequences
    of one time step; activations are stored unit-major, replication by replication,
    ``Z[r, unit, t, s]``, so that every per-step product is a stack of R small BLAS
    products ``W @ Z[:, :, t]`` written straight into the buffer, and the weight
    gradients are one BLAS product per replication over all (T-1) S columns (a
    reshape of the buffers, no copy); biases, the closed-loop mixing and sums are folded
    into the matrices. Per time step: 4 NumPy calls forward, 2 backward (4 with the
    feedback gradient).

    Forward, in t-activations tau = tanh(u/2), using sigma(u) = (1 + tanh(u/2)) / 2
    (Eq. 2) and the closed-loop input x(t) = 0.1 m*(t) + 0.9 y(t-1) = 0.45 tau_y(t-1) + o(t)
    with o(t) = 0.45 + 0.1 m*(t) (o(0) = s*(0) and tau_y(-1) = 0, so x(0) = s*(0))::

        column s of Z[:, :, t]:  z~(t) = [tau_y(t-1); tau_h(t-1); 1; o(t)]      (27 rows)
        u_h(t)/2 = [0.225 w_hx, 0.25 w_hh, (0.5 w_hh 1 - k_h)/2, 0.5 w_hx] z~(t)   Eq. 1
        tau_h(t) = tanh(u_h(t)/2)                              -> rows 8:18 of Z[:, :, t+1]
        u_y(t)/2 = [0.25 w_yh, (0.5 w_yh 1 - k_y)/2] [tau_h(t); 1]                  Eq. 1
        tau_y(t) = tanh(u_y(t)/2)                              -> rows 0:8 of Z[:, :, t+1]

    Backward, with ``D[:, :, t+1]`` (R, 26, S) holding [dL/du_y(t); dL/du_h(t+1); e(t)],
    e(t) = c (y(t) - y*(t)) / 0.9 (squared loss)::

        dL/dx(t+1) + e(t) = [w_hx^T, I] [dL/du_h(t+1); e(t)]          (one matmul)
        dL/du_y(t) = 0.9 y (1 - y) (dL/dx(t+1) + e(t))   = y(1-y) (c (y - y*) + 0.9 dL/dx(t+1))
        dL/dh(t)   = [w_yh^T, w_hh^T] [dL/du_y(t); dL/du_h(t+1)]      (one matmul)
        dL/du_h(t) = h (1 - h) dL/dh(t)                          -> D[:, :, t]

    Without the feedback gradient dL/du_y(t) is known before the sweep (c (y - y*) y (1 - y),
    or c (y - y*) for the cross-entropy) and only the last two lines run per step.
    Results for replication r do not depend on R (tests check bit equality). Shapes in
    the comments are for the paper's H = 10 hidden units (``n_hidden`` sets H) and 8 input and
    output units (the training set's last axis sets their number, 5 + the number of words).
    """

    def __init__(
        self,
        training_set: np.ndarray,
        n_rep: int,
        spec: ClosedLoopSpec = DEFAULT_LOOP,
        *,
        n_hidden: int = N_HIDDEN,
    ) -> None:
        self.spec = spec
        self.loss = spec.loss
        s_star = np.asarray(training_set, dtype=float)
        if s_star.ndim != 3 or s_star.shape[2] <= N_SENSORS or s_star.shape[1] < 2 or s_star.shape[0] < 1:
            raise ValueError(
                f"training set must have shape (S>=1, T>=2, {N_SENSORS} + words), not {s_star.shape}"
            )
        n_in, n_h = s_star.shape[2], int(n_hidden)
        n_out = n_in
        self.n_in, self.n_h = n_in, n_h
        # row blocks of Z[:, :, t]: tau_y(t-1), tau_h(t-1), the constant 1, o(t)
        self._TY = slice(0, n_in)
        self._TH = slice(n_in, n_in + n_h)
        self._ONE = n_in + n_h
        self._O = slice(n_in + n_h + 1, 2 * n_in + n_h + 1)
        # row blocks of D[:, :, t]: dL/du_y(t-1), dL/du_h(t), e(t-1)
        self._DY = slice(0, n_out)
        self._DH = slice(n_out, n_out + n_h)
        self._E = slice(n_out + n_h, 2 * n_out + n_h)
        n_seq, n_t, _ = s_star.shape
        self.n_rep, self.n_seq, self.n_t = n_rep, n_seq, n_t
        self.c = normalisation_factor(spec.normalisation, n_seq, n_t, n_out)
        self.feedback_gradient = spec.feedback_gradient
        self.target = np.ascontiguousarray(s_star[:, 1:].transpose(2, 1, 0))[None]  # y*(t), (1, 8, T-1, S)
        m_star = recorded_part(s_star, spec.word_after_start).transpose(2, 1, 0)  # (8, T, S)
        o = 0.5 * (1.0 - MIX_RECORDED) + MIX_RECORDED * m_star  # x(t) = 0.45 tau_y(t-1) + o(t)
        o[:, 0] = first_input(s_star, spec.mix_start_word).T  # x(0) = s*(0) (the word as the spec says)

        self.z = np.zeros((n_rep, 2 * n_in + n_h + 1, n_t, n_seq))
        self.z[:, self._ONE] = 1.0
        self.z[:, self._O] = o[None]
        self._o_sensory = np.ascontiguousarray(o[SENSORY_UNITS])  # (5, T, S), the noise-free part
        self.z[:, self._TY, 0] = 0.0  # tau_y(-1) = 0
        self.z[:, self._TH, 0] = 2.0 * H_INIT - 1.0  # tau_h(-1), h(-1) = (1 + tau_h(-1)) / 2
        self.d = np.zeros((n_rep, 2 * n_out + n_h, n_t, n_seq))  # d[:, _DH, T-1] stays 0
        self._u_h = np.empty((n_rep, n_h, n_seq))
        self._u_y = np.empty((n_rep, n_out, n_seq))
        self._dx = np.empty((n_rep, n_out, n_seq))
        self._dh = np.empty((n_rep, n_h, n_seq))
        # epoch-sized work arrays, allocated once (fresh ~100 kB arrays each epoch cost page faults)
        self._y = np.empty((n_rep, n_out, n_t - 1, n_seq))
        self._err = np.empty_like(self._y)
        self._dsig_y = np.empty_like(self._y)
        self._delta = np.empty_like(self._y)
        self._h = np.empty((n_rep, n_h, n_t - 1, n_seq))
        self._dsig_h = np.empty_like(self._h)
        self._eye = np.broadcast_to(np.eye(n_out), (n_rep, n_out, n_out))
        self.cols = (n_t - 1) * n_seq
        # Views of the buffers for every time step, made once: indexing inside the loops
        # would cost as much as the arithmetic.
        z, d = self.z, self.d
        th1 = slice(self._TH.start, self._ONE + 1)
        self._fwd_views = [
            (z[:, :, t], z[:, self._TH, t + 1], z[:, th1, t + 1], z[:, self._TY, t + 1])
            for t in range(n_t - 1)
        ]
        self._bwd_views = [
            (
                d[:, self._DH.start :, t + 1],
                d[:, self._DY, t + 1],
                d[:, : self._DH.stop, t + 1],
                d[:, self._DH, t],
                self._dsig_y[:, :, t],
                self._dsig_h[:, :, t],
            )
            for t in reversed(range(n_t - 1))
        ]

    @property
    def last_error(self) -> np.ndarray:
        """y - y* of the last :meth:`run`, shape (R, 8, T-1, S) (a view of a reused buffer)."""
        return self._err

    @property
    def noise_shape(self) -> tuple[int, int, int]:
        """Shape (5, T, S) of one replication's sensory input noise (see :meth:`set_input_noise`)."""
        return self._o_sensory.shape

    def set_input_noise(self, noise: np.ndarray | None) -> None:
        """Add ``noise`` (R, 5, T, S) to the five sensory inputs x(t) of the next passes (None: none).

        x(t) = 0.45 tau_y(t-1) + o(t), so the noise is added to o(t); it is the same as
        :func:`forward_closed_loop`'s ``input_noise`` transposed to (S, T, 5).
        """
        rows = slice(self._O.start + SENSORY_UNITS.start, self._O.start + SENSORY_UNITS.stop)
        if noise is None:
            self.z[:, rows] = self._o_sensory[None]
        else:
            np.add(self._o_sensory[None], noise, out=self.z[:, rows])

    def forward(self, w_h: np.ndarray, w_y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Closed-loop forward pass; returns y (R, 8, T-1, S) and h (R, 10, T-1, S)."""
        u_h, u_y = self._u_h, self._u_y
        n_in = self.n_in
        w_hx, w_hh, k_h = w_h[:, :, :n_in], w_h[:, :, n_in:-1], w_h[:, :, -1]
        w_yh, k_y = w_y[:, :, : self.n_h], w_y[:, :, -1]
        c_x = 0.25 * (1.0 - MIX_RECORDED)  # (u/2) of 0.45 tau_y
        bias_h = 0.25 * w_hh.sum(axis=2) - 0.5 * k_h  # (u/2) of w_hh (0.5 + ...) - k_h
        a = np.concatenate([c_x * w_hx, 0.25 * w_hh, bias_h[..., None], 0.5 * w_hx], axis=2)  # (R, 10, 27)
        bias_y = 0.25 * w_yh.sum(axis=2) - 0.5 * k_y
        b = np.concatenate([0.25 * w_yh, bias_y[..., None]], axis=2)  # (R, 8, 11)
        matmul, tanh = np.matmul, np.tanh
        # z_t = z~(t); tau_h = tau_h(t); th_one = [tau_h(t); 1]; tau_y = tau_y(t): views into Z
        for z_t, tau_h, th_one, tau_y in self._fwd_views:
            matmul(a, z_t, u_h)  # Eq. 1: u_h(t)/2 = (w_hx x(t) + w_hh h(t-1) - k_h) / 2
            tanh(u_h, tau_h)  # Eq. 2: h(t) = (1 + tanh(u_h(t)/2)) / 2
            matmul(b, th_one, u_y)  # Eq. 1: u_y(t)/2 = (w_yh h(t) - k_y) / 2
            tanh(u_y, tau_y)  # Eq. 2: y(t) = (1 + tau_y(t)) / 2; x(t+1) = 0.45 tau_y(t) + o(t+1)
        y = np.multiply(self.z[:, self._TY, 1:], 0.5, out=self._y)
        y += 0.5
        h = np.multiply(self.z[:, self._TH, 1:], 0.5, out=self._h)
        h += 0.5
        return y, h

    def run(
        self, w_h: np.ndarray, w_y: np.ndarray, *, with_loss: bool = True
    ) -> tuple[BatchMetrics, np.ndarray, np.ndarray]:
        """Forward and backward pass. Returns (metrics, dL/dW_h (R,10,19), dL/dW_y (R,8,11)).

        ``with_loss=False`` skips the cross-entropy value (``metrics.loss`` is then NaN;
        training needs only the gradient, E, SSE and max |err|).
        """
        y, h = self.forward(w_h, w_y)
        d, c, n_rep = self.d, self.c, self.n_rep
        ty, th, one, o_sl = self._TY, self._TH, self._ONE, self._O

        err = np.subtract(y, self.target, out=self._err)  # y - y*, (R, 8, T-1, S)
        dsig_y = np.subtract(1.0, y, out=self._dsig_y)
        dsig_y *= y  # sigma'(u_y) = y (1 - y)
        dsig_h = np.subtract(1.0, h, out=self._dsig_h)
        dsig_h *= h  # sigma'(u_h) = h (1 - h)
        delta = np.multiply(err, dsig_y, out=self._delta)  # minus the delta of Eq. 3
        # per-replication sums over each replication's contiguous block: independent of R
        err_r, delta_r = err.reshape(n_rep, -1), delta.reshape(n_rep, -1)
        sse = np.einsum("ij,ij->i", err_r, err_r)
        max_abs = np.maximum(err_r.max(axis=1), -err_r.min(axis=1))
        if self.loss == "squared":
            loss_r = 0.5 * c * sse
        elif not with_loss:
            loss_r = np.full(n_rep, np.nan)
        else:
            target = self.target[0]
            loss_r = np.array([loss_value(y[r], target, c, self.loss) for r in range(n_rep)])
        metrics = BatchMetrics(
            loss=loss_r, E=c * np.einsum("ij,ij->i", delta_r, delta_r), sse=sse, max_abs=max_abs
        )

        # [w_yh^T, w_hh^T] (R, 10, 18) acting on [dL/du_y(t); dL/du_h(t+1)]
        n_in = self.n_in
        w_cat = np.concatenate([w_y[:, :, : self.n_h], w_h[:, :, n_in:-1]], axis=1).transpose(0, 2, 1)
        w_cat = np.ascontiguousarray(w_cat)
        dh, matmul, multiply = self._dh, np.matmul, np.multiply
        if self.feedback_gradient:
            ce = self.loss == "cross_entropy"
            if ce:  # the direct error is added after the multiplication by y (1 - y)
                d[:, self._E, 1:] = 0.0
                ce_err = np.multiply(err, c)
            else:
                np.multiply(err, c / (1.0 - MIX_RECORDED), out=d[:, self._E, 1:])  # e(t) = c (y - y*) / 0.9
            dsig_y *= 1.0 - MIX_RECORDED  # dx(t+1)/du_y(t) = 0.9 y (1 - y), in place
            w_x_eye = np.ascontiguousarray(
                np.concatenate([w_h[:, :, :n_in], self._eye], axis=1).transpose(0, 2, 1)
            )  # [w_hx^T, I], (R, 8, 18)
            dx = self._dx
            # duh_e = [dL/du_h(t+1); e(t)]; du_y = dL/du_y(t); duy_duh = [dL/du_y(t); dL/du_h(t+1)];
            # du_h = dL/du_h(t); fb_t = 0.9 y(t) (1 - y(t)); dsig_h_t = h(t) (1 - h(t)); t = T-2 .. 0
            for i, (duh_e, du_y, duy_duh, du_h, fb_t, dsig_h_t) in enumerate(self._bwd_views):
                matmul(w_x_eye, duh_e, dx)  # dL/dx(t+1) + e(t)
                multiply(dx, fb_t, du_y)  # dL/du_y(t) = y (1 - y) (c (y - y*) + 0.9 dL/dx(t+1))
                if ce:  # cross-entropy: dL/du_y(t) = c (y - y*) + 0.9 y (1 - y) dL/dx(t+1)
                    du_y += ce_err[:, :, self.n_t - 2 - i]
                matmul(w_cat, duy_duh, dh)  # dL/dh(t) = w_yh^T dL/du_y(t) + w_hh^T dL/du_h(t+1)
                multiply(dh, dsig_h_t, du_h)  # dL/du_h(t) = h (1 - h) dL/dh(t)
        else:  # the fed-back 0.9 y(t) is treated as a constant input: no error flows through it
            # dL/du_y(t) = c (y - y*) y (1 - y), or c (y - y*) for the cross-entropy
            np.multiply(delta if self.loss == "squared" else err, c, out=d[:, self._DY, 1:])
            for _, _, duy_duh, du_h, _, dsig_h_t in self._bwd_views:
                matmul(w_cat, duy_duh, dh)  # dL/dh(t)
                multiply(dh, dsig_h_t, du_h)  # dL/du_h(t)

        # Weight gradients, summed over steps and sequences in one matmul each
        # (Eq. 4: Delta w_ij = -eta dL/dw_ij = eta sum_{s,t} delta_i y_j), first against the
        # rows of Z, then mapped back: x = 0.45 tau_y + o, h = 0.5 tau_h + 0.5, bias -1.
        cols = self.cols
        z = self.z
        du_h_all = d[:, self._DH, :-1].reshape(n_rep, self.n_h, cols)  # dL/du_h(t), t = 0 .. T-2
        du_y_all = d[:, self._DY, 1:].reshape(n_rep, n_in, cols)  # dL/du_y(t)
        gz = du_h_all @ z[:, :, :-1].reshape(n_rep, -1, cols).transpose(0, 2, 1)  # against z~(t), (R, 10, 27)
        gy = du_y_all @ z[:, th.start : one + 1, 1:].reshape(n_rep, -1, cols).transpose(0, 2, 1)  # (R, 8, 11)
        g_h = np.empty((n_rep, self.n_h, n_in + self.n_h + 1))
        g_h[:, :, :n_in] = 0.5 * (1.0 - MIX_RECORDED) * gz[:, :, ty] + gz[:, :, o_sl]  # w_hx
        g_h[:, :, n_in:-1] = 0.5 * (gz[:, :, th] + gz[:, :, one, None])  # w_hh
        g_h[:, :, -1] = -gz[:, :, one]  # k_h
        g_y = np.empty((n_rep, n_in, self.n_h + 1))
        g_y[:, :, :-1] = 0.5 * (gy[:, :, :-1] + gy[:, :, -1:])  # w_yh
        g_y[:, :, -1] = -gy[:, :, -1]  # k_y
        return metrics, g_h, g_y


def batched_loss_and_training_direction(
    params: dict[str, np.ndarray],
    training_set: np.ndarray,
    spec: ClosedLoopSpec = DEFAULT_LOOP,
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """:func:`~icubwords_lib.learning.bptt.loss_and_training_direction` for R controllers at once, in the loop
    ``spec`` (the exact gradient only with ``spec.feedback_gradient``).

    ``params`` has a leading replication axis (``w_hx`` of shape (R, 10, 8), ...).
    Returns the losses, shape (R,), and the training directions, same keys and shapes as
    ``params``.
    """
    w_h, w_y = fuse_params(params)
    engine = BatchedBPTT(training_set, w_h.shape[0], spec, n_hidden=hidden_size(params))
    metrics, g_h, g_y = engine.run(w_h, w_y)
    return metrics.loss, split_params(g_h, g_y)
