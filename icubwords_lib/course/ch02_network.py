"""Notebook 02, the network and BPTT: parameters, training logs, fit tables, saturation."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from IPython import display as ipython_display

from icubwords_lib.course.display import (
    call_safely,
    check_cases,
    claim,
    first_difference,
    matches,
    not_yet,
    own_work,
    plt,
    text_table,
    verdict,
)
from icubwords_lib.experiments.results import Results
from icubwords_lib.learning.bptt import (
    ClosedLoopSpec,
    forward_closed_loop,
    gradient_check,
    hidden_net_input_gradient,
    loss_and_exact_gradient,
    loss_and_training_direction,
    recorded_part,
)
from icubwords_lib.learning.network import (
    N_HIDDEN,
    N_INPUT,
    N_OUTPUT,
    UNIT_NAMES,
    init_params,
    param_shapes,
    run_given_inputs,
    step,
)
from icubwords_lib.learning.training import Replication, TrainingResult, TrainingSettings, train_replications
from icubwords_lib.reports.plots_training import stop_rule_text

#: Epochs of notebook 02's live training (seconds of training; a full run trains tens of thousands).
LIVE_EPOCHS = 15_000
#: Replications and epoch cap of notebook 02's run of the recipe as printed.
PRINTED_REPLICATIONS = 8
PRINTED_EPOCHS = 12_000


def count_parameters(params: dict[str, np.ndarray]) -> int:
    """Number of weights and biases of one controller."""
    return int(sum(np.asarray(v).size for v in params.values()))


def parameter_table(params: dict[str, np.ndarray]) -> str:
    """Name, shape and size of each parameter array of one controller, and the total."""
    rows = [[name, str(tuple(np.shape(v))), int(np.size(v))] for name, v in params.items()]
    rows.append(["total", "", count_parameters(params)])
    return text_table([("parameter", "<10"), ("shape", ">10"), ("size", ">6d")], rows)


def training_log(result: TrainingResult, every: int = 2000, replication: int = 0) -> str:
    """E, SSE and max |y* - y| of one replication every ``every`` epochs, from the recorded curves."""
    ep = np.asarray(result.curve_epochs)
    keep = (ep % every == 0) | (ep == ep[-1])
    r = replication
    rows = [
        [int(ep[k]), result.curve_E[k, r], result.curve_sse[k, r], result.curve_max_abs[k, r]]
        for k in np.flatnonzero(keep)
    ]
    return text_table([("epoch", ">7d"), ("E", ">12.3e"), ("SSE", ">10.3f"), ("max err", ">9.3f")], rows)


def _fit_rows(rows: Sequence[Replication], settings: TrainingSettings) -> str:
    rule = stop_rule_text(settings)
    columns = [
        ("rep", ">3d"),
        ("epochs", ">8d"),
        (f"{rule} met", f">{len(rule) + 6}"),
        ("E", ">12.3e"),
        ("SSE", ">10.3f"),
        ("max err", ">9.3f"),
        ("fits", ">6"),
    ]
    yes_no = {True: "yes", False: "no"}
    cells = [
        [r.index, r.epochs, yes_no[bool(r.converged)], r.E, r.sse, r.max_abs_error, yes_no[r.fits()]]
        for r in rows
    ]
    return text_table(columns, cells)


def fit_table(result: TrainingResult) -> str:
    """Per replication: epochs, whether the recipe's stop rule was met (the column says which rule:
    ``max |err| < 0.1 met`` or ``E < 0.001 met``), E, SSE, max error, and whether every output is
    within 0.1 (the values of the controller training ended with)."""
    return _fit_rows(result.summary_rows(), result.settings)


def replication_summary(results: Results) -> str:
    """:func:`fit_table` for the replications of a results folder (from ``results.json``)."""
    return _fit_rows(results.training.replications, results.training.settings)


def saturation_report(params: dict[str, np.ndarray], training_set: np.ndarray, loop: ClosedLoopSpec) -> str:
    """How many outputs, in the closed loop ``loop`` (the one the controller was trained in), are
    saturated (y < 0.01 or y > 0.99), and how many of those are wrong. (A controller of the printed
    recipe can drive the logistic's ``exp`` to overflow, to inf, which gives the right activation, 0;
    NumPy's warning about it is not shown.)"""
    with np.errstate(over="ignore"):
        fwd = forward_closed_loop(params, training_set, loop)
    y, target = fwd["y"], fwd["target"]
    sat = (y < 0.01) | (y > 0.99)
    wrong = sat & (np.abs(target - y) > 0.5)
    delta = (target - y) * y * (1 - y)
    return (
        f"outputs: {y.size}, saturated: {int(sat.sum())}, saturated at the wrong value: {int(wrong.sum())}; "
        f"largest |delta| among those: {float(np.abs(delta[wrong]).max()) if wrong.any() else 0.0:.1e}"
    )


#: The networks exercise 2.1 is checked on: (n_input, n_hidden, n_output, what it is).
WEIGHT_COUNT_CASES: tuple[tuple[int, int, int, str], ...] = (
    (N_INPUT, N_HIDDEN, N_OUTPUT, "the paper's network"),
    (N_INPUT, 4, N_OUTPUT, "as in notebook 05"),
    (N_INPUT, 20, N_OUTPUT, "as in notebook 05"),
    (3, 2, 5, "inputs and outputs of different sizes"),
)


def weight_count(n_input: int, n_hidden: int, n_output: int) -> int:
    """Weights and biases of a network of this module's kind with these sizes: hidden units fed by
    the inputs and by every hidden unit of the cycle before, outputs fed by the hidden units, one
    bias per hidden and output unit (:func:`icubwords_lib.learning.network.param_shapes`)."""
    shapes = param_shapes(n_hidden, n_words=0)  # the shapes for N_SENSORS inputs and outputs
    shapes["w_hx"] = (n_hidden, n_input)
    shapes["w_yh"], shapes["k_y"] = (n_output, n_hidden), (n_output,)
    return int(sum(np.prod(shape, dtype=np.int64) for shape in shapes.values()))


def _flat(arrays: dict[str, np.ndarray]) -> np.ndarray:
    return np.concatenate([np.ravel(arrays[name]) for name in sorted(arrays)])


def direction_report(
    controllers: Sequence[dict[str, np.ndarray]], training_set: np.ndarray, loop: ClosedLoopSpec
) -> str:
    """How far the direction training descends
    (:func:`~icubwords_lib.learning.bptt.loss_and_training_direction`
    in ``loop``) is from the exact gradient of L
    (:func:`~icubwords_lib.learning.bptt.loss_and_exact_gradient`,
    the one the gradient check verifies), at each of ``controllers``: the range and median over them
    of the relative difference |d - g| / |g| (in %) and of the cosine of the angle between d and g,
    all 278 parameters as one vector. Identical (0 %, cosine 1) when ``loop.feedback_gradient``."""
    rel, cos = [], []
    for params in controllers:
        _, d = loss_and_training_direction(params, training_set, loop)
        _, g = loss_and_exact_gradient(params, training_set, loop)
        dv, gv = _flat(d), _flat(g)
        rel.append(100.0 * float(np.linalg.norm(dv - gv) / np.linalg.norm(gv)))
        cos.append(float(dv @ gv / (np.linalg.norm(dv) * np.linalg.norm(gv))))

    def spread(values: list[float], fmt: str) -> str:
        lo, mid, hi = np.min(values), np.median(values), np.max(values)
        return f"{lo:{fmt}} to {hi:{fmt}} (median {mid:{fmt}})"

    return "\n".join(
        [
            f"the training direction against the exact gradient of L, at the {len(controllers)} trained "
            "controllers:",
            f"  relative difference |d - g| / |g|: {spread(rel, '.0f')} %",
            f"  cosine of the angle between them:  {spread(cos, '.2f')}",
        ]
    )


def check_count_weights(fn: object) -> bool:
    """Exercise 2.1 (your task): ``fn(n_input, n_hidden, n_output)`` must return the number of weights
    and biases of the network with those sizes (Eqs. 1-2), for the networks of
    :data:`WEIGHT_COUNT_CASES`; the verdict gives the paper's 278. Counting from the library's
    parameter shapes or parameters (``network.param_shapes``, ``network.init_params``,
    ``course.count_parameters``) is not the student's own work."""
    cases = [case[:3] for case in WEIGHT_COUNT_CASES]
    return check_cases(
        fn,
        cases,
        weight_count,
        exercise="2.1",
        blank="define a function count_weights(n_input, n_hidden, n_output) returning a whole number",
        library=(param_shapes, init_params, count_parameters, parameter_table),
        case_names=[f"{i} inputs, {h} hidden, {o} outputs: {name}" for i, h, o, name in WEIGHT_COUNT_CASES],
        right=f"the paper's network has {weight_count(N_INPUT, N_HIDDEN, N_OUTPUT)} weights and biases; "
        f"with 4 hidden units {weight_count(N_INPUT, 4, N_OUTPUT)}, "
        f"with 20 {weight_count(N_INPUT, 20, N_OUTPUT)}",
    )


def check_network_step(fn: object) -> bool:
    """Exercise 2.2 (your task): ``fn(params, x, h_prev)`` must return (y, h) of one network step
    (Eqs. 1-2) for one controller, as :func:`icubwords_lib.learning.network.step` does (the student's own
    code: ``network.step`` itself, or a function calling it, is refused)."""
    rng = np.random.default_rng(3)
    cases = []
    for _ in range(3):
        params = init_params(rng, scale=1.0)  # large weights, so that every term matters
        cases.append((params, rng.uniform(size=N_INPUT), rng.uniform(size=N_HIDDEN)))
    return check_cases(
        fn,
        cases,
        step,
        atol=1e-12,
        exercise="2.2",
        blank="define a function my_step(params, x, h_prev) returning (y, h)",
        library=(step, run_given_inputs),
        case_names=["random weights of size about 1, x and h_prev in [0, 1]"] * len(cases),
        results=("y", "h"),
        right="your step gives the same y and h as network.step (to 1e-12)",
    )


def check_closed_loop_input(fn: object, training_set: np.ndarray) -> bool:
    """Exercise 2.3 (your task): ``fn(s_star_next, y)`` must return the closed-loop input x(t+1) of the
    training loop from the recorded pattern s*(t+1) (S, 8) and the output y(t) (S, 8), for every t:
    compared with the inputs :func:`icubwords_lib.learning.bptt.forward_closed_loop` feeds."""
    params = init_params(np.random.default_rng(4), scale=1.0)
    fwd = forward_closed_loop(params, training_set, TrainingSettings().closed_loop())
    steps = fwd["x"].shape[1]
    cases = [(np.array(training_set[:, t + 1]), np.array(fwd["y"][:, t])) for t in range(steps - 1)]
    fed = [fwd["x"][:, t + 1] for t in range(steps - 1)]  # what the training loop feeds at t + 1
    return check_cases(
        fn,
        cases,
        fed,
        atol=1e-12,
        exercise="2.3",
        blank="define a function next_input(s_star_next, y) returning an array",
        library=(forward_closed_loop, recorded_part),
        case_names=[
            f"t = {t}: s*(t+1) = training_set[:, {t + 1}], y = the outputs at t" for t in range(steps - 1)
        ],
        where=lambda idx: f"sequence {idx[0]}, unit {UNIT_NAMES[idx[1]]}" if len(idx) == 2 else f"at {idx}",
        right=f"the same inputs as forward_closed_loop at all {steps - 1} steps after t = 0: "
        "the network mostly hears its own prediction",
    )


def check_hidden_gradient(fn: object, training_set: np.ndarray) -> bool:
    """Exercise 2.5 (your task): ``fn(du_y, w_yh, dh_next, h_t)`` must return dL/du_h(t) (S, H); it is
    put into the reference BPTT and the gradient check must then pass (relative error below 1e-6).

    ``bptt.hidden_net_input_gradient`` itself, or a function calling it, is refused. A failed
    gradient check also names the first input where the term differs from the library's."""
    if not callable(fn):
        return verdict(False, "", "define a function hidden_gradient(du_y, w_yh, dh_next, h_t)")
    if not own_work(
        fn, (hidden_net_input_gradient, loss_and_training_direction, loss_and_exact_gradient, gradient_check)
    ):
        return False
    params = init_params(np.random.default_rng(1), scale=0.5)
    seq = np.asarray(training_set, dtype=float)[:2, :8]  # two short sequences keep the check fast
    try:
        error = gradient_check(params, seq, TrainingSettings().closed_loop(), hidden_term=fn)
    except Exception as exc:  # a student's function may fail in any way: report, never raise
        return not_yet("2.5", f"the BPTT with your function raised {type(exc).__name__}: {exc}")
    if not np.isfinite(error):
        error = np.inf
    if error < 1e-6:
        return verdict(
            True, f"gradient check with your term: largest relative error {error:.1e} (below 1e-6)", ""
        )
    return not_yet(
        "2.5",
        f"gradient check with your term: largest relative error {error:.1e}, not below 1e-6; "
        + _hidden_term_difference(fn),
    )


def _hidden_term_difference(fn: object) -> str:
    """Where ``fn`` differs from the library's term on one random input (S = 2, H = 10), in words."""
    rng = np.random.default_rng(2)
    case = (
        rng.normal(size=(2, 8)),
        rng.normal(size=(8, 10)),
        rng.normal(size=(2, 10)),
        rng.uniform(size=(2, 10)),
    )
    ok, got = call_safely(fn, *case)
    if not ok:
        return f"on random inputs {got}"
    want = hidden_net_input_gradient(*case)
    if matches(got, want):
        return "on random inputs (S = 2 sequences, H = 10) your term equals the library's"
    names = "du_y (2, 8), w_yh (8, 10), dh_next (2, 10), h_t (2, 10)"
    return f"on random inputs {names}, dL/du_h {first_difference(got, want)}"


def check_output_delta(fn: object) -> bool:
    """Exercise 2.4: ``fn(y_star, y)`` must return the output delta of Eq. 3, (y* - y) y (1 - y)."""
    if not callable(fn):
        return verdict(False, "", "define a function output_delta(y_star, y) returning an array")
    y_star = np.array([1.0, 0.0, 1.0, 0.5])
    y = np.array([0.9, 0.2, 1e-6, 0.5])
    ok, got = call_safely(fn, y_star, y)
    if not ok:
        return not_yet("2.4", f"for y* = {list(y_star)} and y = {list(y)}: {got}")
    want = (y_star - y) * y * (1 - y)
    try:
        good = np.allclose(np.asarray(got, dtype=float), want, rtol=1e-9, atol=1e-15)
    except (TypeError, ValueError):
        good = False
    if not good:

        def where(idx: tuple[int, ...]) -> str:
            return f"for y* = {y_star[idx[0]]:g} and y = {y[idx[0]]:g}" if len(idx) == 1 else f"at {idx}"

        return not_yet("2.4", first_difference(got, want, 1e-15, where))
    return verdict(
        True,
        f"delta for y* = 1 and a saturated y = 1e-6: {want[2]:.1e}, almost 0 although the output is wrong",
        "",
    )


def train_live(
    training_set: np.ndarray,
    settings: TrainingSettings,
    max_epochs: int = LIVE_EPOCHS,
    seed: int = 0,
    redraw_every: int = 1000,
) -> TrainingResult:
    """Train one replication and draw its error curve while it trains (redrawn every ``redraw_every``
    epochs in the notebook's output); return the :class:`TrainingResult`.

    While it trains the curve is E (Eq. 3) against the epoch, log scale (what the training reports
    as it goes). At the end the picture adds what the recipe's stop rule really looks at
    (:func:`~icubwords_lib.reports.plots_training.stop_rule_text`): with the default rule the largest
    |y* - y| of any output and the rule's tolerance (0.1), and the title says whether the rule was
    met. The paper's E < 0.001 is drawn only when the recipe stops on it. The training is the same
    as ``train_replications(training_set, 1, seed, settings, max_epochs=...)``.
    """
    rule = stop_rule_text(settings)
    fig, ax = plt.subplots(figsize=(6, 3.4))
    (line,) = ax.semilogy([], [], color="k", label="E (Eq. 3)")
    floor = settings.threshold if settings.stop == "E" else settings.fit_tolerance
    if settings.stop == "E":
        ax.axhline(settings.threshold, color="tab:red", lw=1, label=f"stop rule: {rule} (the paper's)")
    ax.set_xlim(0, max_epochs)
    ax.set_xlabel("epoch")
    ax.set_ylabel("E")
    ax.legend(fontsize=8)
    epochs: list[int] = []
    errors: list[float] = []
    handle = ipython_display.display(fig, display_id=True)

    def redraw(epoch: int, e: np.ndarray, _done: np.ndarray) -> None:
        epochs.append(int(epoch))
        errors.append(float(e[0]))
        if len(epochs) == 1 or epoch % redraw_every == 0 or _done.all():
            line.set_data(epochs, errors)
            ax.set_ylim(min(min(errors), floor) / 2, max(errors) * 2)
            ax.set_title(f"training live: epoch {epoch:,}, E = {errors[-1]:.2e}", fontsize=9)
            if handle is not None:
                handle.update(fig)

    result = train_replications(
        training_set,
        1,
        seed=seed,
        settings=settings,
        max_epochs=max_epochs,
        progress=redraw,
        progress_every=100,
    )
    ep = np.asarray(result.curve_epochs)
    line.set_data(ep, result.curve_E[:, 0])
    ax.plot(
        ep, result.curve_max_abs[:, 0], color="tab:blue", label="largest |y* - y| (the stop rule's measure)"
    )
    if settings.stop == "fit":
        ax.axhline(settings.fit_tolerance, color="tab:blue", ls="--", lw=1, label=f"stop rule: {rule}")
    ax.set_ylim(
        min(float(np.nanmin(result.curve_E[:, 0])), floor) / 2,
        2 * max(1.0, errors[0] if errors else 1.0),
    )
    ax.set_ylabel("E, largest error")
    met = "met" if bool(result.converged[0]) else "not met"
    ax.set_title(f"after {int(ep[-1]):,} epochs (log scale): stop rule {rule} {met}", fontsize=9)
    ax.legend(fontsize=7)
    if handle is not None:
        handle.update(fig)
    plt.close(fig)
    return result


def live_training_claims(result: TrainingResult, replication: int = 0) -> str:
    """What notebook 02's live training shows on every machine, one line per statement.

    The training is chaotic in its weights: moving the training set by one ulp (what another
    CPU's recording does) changes the log of :func:`training_log` from epoch 3,000 on, and the
    end (measured on the desk-fixation training set of 0.3.0 over six one-ulp moves and the set
    itself, ``benchmarks/notebook_claims.py``: SSE 1.34 to 1.82, largest error 0.27 to 0.36, E
    0.043 to 0.066). The start is the same everywhere, and each statement below holds in all
    seven with a margin of at least a factor 2.7, or 0.34 in an error (``docs/training_decisions.md``,
    "What the notebooks show"); so does "the stop rule is not met": the largest error at the end,
    0.27 to 0.36, is at least 2.7 times its 0.1. ``tests/test_ulp.py`` re-runs the notebook on a
    moved set.
    """
    r = replication
    ep = np.asarray(result.curve_epochs)
    e, sse, worst = result.curve_E[:, r], result.curve_sse[:, r], result.curve_max_abs[:, r]
    return "\n".join(
        [
            f"start (epoch 0): SSE {sse[0]:.1f}, largest error {worst[0]:.2f}: the same on every machine",
            f"end (epoch {int(ep[-1]):,}), on every machine:",
            claim("SSE below 5 (it started at over 200)", bool(sse[-1] < 5.0)),
            claim("largest error below 0.7", bool(worst[-1] < 0.7)),
            claim(
                "E between 0.001 and 0.2: far below the start, yet far above the paper's E < 0.001",
                bool(1e-3 < e[-1] < 0.2),
            ),
            claim(
                f"the stop rule ({stop_rule_text(result.settings)}) not met yet: capped, it keeps its "
                "lowest-SSE weights",
                not bool(result.converged[r]),
            ),
        ]
    )


def train_printed(training_set: np.ndarray) -> TrainingResult:
    """Notebook 02's run of the recipe as printed: :data:`PRINTED_REPLICATIONS` replications, seed 0,
    capped at :data:`PRINTED_EPOCHS` epochs (:meth:`TrainingSettings.printed`).

    The printed recipe drives some net inputs so far that the logistic's ``exp`` overflows (to
    inf, which gives the right activation, 0); NumPy's warning about it is not shown in the cell."""
    with np.errstate(over="ignore"):
        return train_replications(
            training_set,
            PRINTED_REPLICATIONS,
            seed=0,
            settings=TrainingSettings.printed(),
            max_epochs=PRINTED_EPOCHS,
        )


def printed_recipe_claims(result: TrainingResult) -> str:
    """What the recipe as printed does on every machine, one line per statement.

    Which replications meet E < 0.001, and when, changes with a one-ulp move of the training
    set (measured over six moves, ``benchmarks/notebook_claims.py``: 3 to 7 of the 8
    replications stopped, each with an output wrong by more than 0.99; none fits). The
    statements below held in all of them.
    """
    rows = result.summary_rows()
    stopped = [r for r in rows if r.converged]
    return "\n".join(
        [
            claim("at least one replication met the paper's stop rule E < 0.001", bool(stopped)),
            claim(
                "every one that met it has an output wrong by more than 0.9: saturated at the wrong value",
                bool(stopped) and all(r.max_abs_error > 0.9 for r in stopped),
            ),
            claim(
                "no replication fits (every output within 0.1 of its target)", not any(r.fits() for r in rows)
            ),
        ]
    )
