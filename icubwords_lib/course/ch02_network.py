"""Notebook 02, the network and BPTT: parameters, training logs, fit tables, saturation."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..bptt import ClosedLoopSpec, forward_closed_loop
from ..network import PARAM_SHAPES
from ..results import Results
from ..training import Replication
from .display import call_safely, verdict


def count_parameters(params: dict[str, np.ndarray]) -> int:
    """Number of weights and biases of one controller."""
    return int(sum(np.asarray(v).size for v in params.values()))


def parameter_table(params: dict[str, np.ndarray]) -> str:
    """Name, shape and size of each parameter array of one controller, and the total."""
    lines = [f"{'parameter':<10}{'shape':>10}{'size':>6}"]
    for name, v in params.items():
        lines.append(f"{name:<10}{str(tuple(np.shape(v))):>10}{np.size(v):>6d}")
    lines.append(f"{'total':<10}{'':>10}{count_parameters(params):>6d}")
    return "\n".join(lines)


def training_log(result, every: int = 2000, replication: int = 0) -> str:
    """E, SSE and max |y* - y| of one replication every ``every`` epochs, from the recorded curves."""
    ep = np.asarray(result.curve_epochs)
    keep = (ep % every == 0) | (ep == ep[-1])
    lines = [f"{'epoch':>7}{'E':>12}{'SSE':>10}{'max err':>9}"]
    for k in np.flatnonzero(keep):
        lines.append(
            f"{int(ep[k]):>7d}{result.curve_E[k, replication]:>12.3e}"
            f"{result.curve_sse[k, replication]:>10.3f}{result.curve_max_abs[k, replication]:>9.3f}"
        )
    return "\n".join(lines)


def _fit_rows(rows: Sequence[Replication]) -> str:
    lines = [f"{'rep':>3}{'epochs':>8}{'converged':>11}{'E':>12}{'SSE':>10}{'max err':>9}{'fits':>6}"]
    for r in rows:
        lines.append(
            f"{r.index:>3d}{r.epochs:>8d}{'yes' if r.converged else 'no':>11}"
            f"{r.E:>12.3e}{r.sse:>10.3f}{r.max_abs_error:>9.3f}{'yes' if r.fits() else 'no':>6}"
        )
    return "\n".join(lines)


def fit_table(result) -> str:
    """Per-replication epochs, converged, E, SSE, max error and whether every output is within 0.1."""
    return _fit_rows(result.summary_rows())


def replication_summary(results: Results) -> str:
    """:func:`fit_table` for the replications of a results folder (from ``results.json``)."""
    return _fit_rows(results.training.replications)


def saturation_report(params: dict[str, np.ndarray], training_set: np.ndarray, loop: ClosedLoopSpec) -> str:
    """How many outputs, in the closed loop ``loop`` (the one the controller was trained in), are
    saturated (y < 0.01 or y > 0.99), and how many of those are wrong."""
    fwd = forward_closed_loop(params, training_set, loop)
    y, target = fwd["y"], fwd["target"]
    sat = (y < 0.01) | (y > 0.99)
    wrong = sat & (np.abs(target - y) > 0.5)
    delta = (target - y) * y * (1 - y)
    return (
        f"outputs: {y.size}, saturated: {int(sat.sum())}, saturated at the wrong value: {int(wrong.sum())}; "
        f"largest |delta| among those: {float(np.abs(delta[wrong]).max()) if wrong.any() else 0.0:.1e}"
    )


def check_parameter_count(answer: object) -> bool:
    """Exercise 2.1: how many weights and biases does one controller have?"""

    truth = int(sum(np.prod(s) for s in PARAM_SHAPES.values()))
    if isinstance(answer, bool) or not isinstance(answer, int | np.integer):
        return verdict(False, "", "set `answer` to a whole number")
    return verdict(
        int(answer) == truth,
        f"{truth} = 10 x 8 + 10 x 10 + 10 + 8 x 10 + 8",
        "count w_hx (10 x 8), w_hh (10 x 10), k_h (10), w_yh (8 x 10) and k_y (8)",
    )


def check_closed_loop_input(fn: object) -> bool:
    """Exercise 2.2: ``fn(s_star_next, y)`` must return the closed-loop input 0.1 s* + 0.9 y."""
    if not callable(fn):
        return verdict(False, "", "define a function next_input(s_star_next, y) returning an array")
    rng = np.random.default_rng(2)
    s, y = rng.uniform(size=(6, 8)), rng.uniform(size=(6, 8))
    ok, got = call_safely(fn, s, y)
    if not ok:
        return verdict(False, "", str(got))
    try:
        good = np.allclose(np.asarray(got, dtype=float), 0.1 * s + 0.9 * y)
    except (TypeError, ValueError):
        good = False
    return verdict(
        good,
        "x(t+1) = 0.1 s*(t+1) + 0.9 y(t): the network mostly hears its own prediction",
        "the recorded pattern gets weight 0.1 and the network's own output 0.9",
    )


def check_output_delta(fn: object) -> bool:
    """Exercise 2.3: ``fn(y_star, y)`` must return the output delta of Eq. 3, (y* - y) y (1 - y)."""
    if not callable(fn):
        return verdict(False, "", "define a function output_delta(y_star, y) returning an array")
    y_star = np.array([1.0, 0.0, 1.0, 0.5])
    y = np.array([0.9, 0.2, 1e-6, 0.5])
    ok, got = call_safely(fn, y_star, y)
    if not ok:
        return verdict(False, "", str(got))
    want = (y_star - y) * y * (1 - y)
    try:
        good = np.allclose(np.asarray(got, dtype=float), want, rtol=1e-9, atol=1e-15)
    except (TypeError, ValueError):
        good = False
    return verdict(
        good,
        f"delta for y* = 1 and a saturated y = 1e-6: {want[2]:.1e}, almost 0 although the output is wrong",
        "delta = (y* - y) y (1 - y), elementwise",
    )
