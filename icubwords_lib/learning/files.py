"""What training writes and reads: ``controllers.npz`` and the training set (``training_set.npz``).

Files are written atomically (:func:`icubwords_lib.base.fileio.save_npz`) and load with
``allow_pickle=False`` (:func:`icubwords_lib.base.fileio.read_npz`); a file that cannot be used gets
one :class:`InputError` line naming it and what is wrong.
"""

from __future__ import annotations

import json
import os
from dataclasses import asdict

import numpy as np

from icubwords_lib.base.checks import MAX_EPOCHS, check_seed
from icubwords_lib.base.errors import InputError
from icubwords_lib.base.fileio import parse_json, read_npz, save_npz
from icubwords_lib.learning.network import param_shapes, unstack_params
from icubwords_lib.learning.training import TrainingResult, TrainingSettings
from icubwords_lib.sim.units import check_training_set

#: Format version written into controller files.
CONTROLLERS_FORMAT = 1

_PER_REP = ("epochs", "converged", "E", "sse", "mse", "max_abs", "replication_ids")
_CURVES = ("curve_E", "curve_sse", "curve_max_abs")
#: The dtype kinds a controllers file must hold: (names, numpy kinds, what to say).
_KINDS = (
    (("epochs", "replication_ids", "curve_epochs"), "iu", "whole numbers"),
    (("converged",), "b", "true/false values"),
    (("E", "sse", "mse", "max_abs", *_CURVES), "f", "floats"),
)


def save_controllers(path: str | os.PathLike[str], result: TrainingResult) -> None:
    """Save trained controllers, settings, seed, epochs and errors to ``path`` (.npz, atomic).

    The file loads with ``numpy.load(path, allow_pickle=False)``; settings are stored as
    a JSON string.
    """
    arrays: dict[str, np.ndarray] = {
        f"param_{k}": np.asarray(v, dtype=np.float64) for k, v in result.params.items()
    }
    for name in _PER_REP:
        arrays[name] = np.asarray(getattr(result, name))
    arrays["curve_epochs"] = np.asarray(result.curve_epochs, dtype=np.int64)
    for name in _CURVES:
        arrays[name] = np.asarray(getattr(result, name), dtype=np.float64)
    arrays["seed"] = np.asarray(result.seed, dtype=np.int64)
    arrays["settings_json"] = np.asarray(json.dumps(asdict(result.settings), sort_keys=True))
    arrays["format_version"] = np.asarray(CONTROLLERS_FORMAT, dtype=np.int64)
    save_npz(path, **arrays)


def load_controllers(path: str | os.PathLike[str]) -> TrainingResult:
    """Load controllers saved by :func:`save_controllers`, checking everything at once.

    Raises :class:`InputError` (one line) for a missing, truncated or corrupt file,
    missing keys, wrong shapes or dtypes, and NaN or infinite values.
    """
    data = read_npz(path, "controllers")
    where = f"controllers file {str(path)!r}"
    needed = (
        [f"param_{k}" for k in param_shapes()]
        + list(_PER_REP)
        + ["curve_epochs", *_CURVES, "seed", "settings_json"]
    )
    missing = [k for k in needed if k not in data]
    if missing:
        raise InputError(f"{where} lacks {', '.join(missing)}; is it a file written by 'train'?")
    n_rep = data["epochs"].shape[0] if data["epochs"].ndim == 1 else -1
    if n_rep < 1:
        raise InputError(f"{where}: 'epochs' must be a 1-d array with one entry per replication")
    settings_json = data["settings_json"]
    try:
        if settings_json.ndim != 0 or settings_json.dtype.kind != "U":
            raise ValueError("settings_json is not a text")
        raw = parse_json(str(settings_json), "settings_json")
        if not isinstance(raw, dict):
            raise ValueError(f"settings_json holds {type(raw).__name__}, not an object")
        settings = TrainingSettings.from_json(raw)
    except (ValueError, TypeError) as exc:  # InputError is a ValueError
        raise InputError(f"{where}: settings are unreadable ({exc})") from None
    seed = data["seed"]
    if seed.ndim != 0 or seed.dtype.kind not in "iu":
        raise InputError(f"{where}: seed must be one whole number, not {seed.dtype} of shape {seed.shape}")
    check_seed(int(seed), f"{where}: seed")
    for names, kinds, what in _KINDS:
        for name in names:
            if data[name].dtype.kind not in kinds:
                raise InputError(f"{where}: {name} has dtype {data[name].dtype}, expected {what}")
    if np.any(data["epochs"] < 0) or np.any(data["epochs"] > MAX_EPOCHS):
        raise InputError(f"{where}: epochs must be whole numbers from 0 to {MAX_EPOCHS:,}")
    params = {}
    for k, shape in param_shapes(settings.n_hidden).items():
        a = data[f"param_{k}"]
        if a.shape != (n_rep, *shape) or a.dtype.kind != "f":
            raise InputError(
                f"{where}: {k} has shape {a.shape} ({a.dtype}), expected {(n_rep, *shape)} floats"
            )
        if not np.all(np.isfinite(a)):
            raise InputError(f"{where}: {k} contains NaN or infinite values")
        params[k] = a.astype(np.float64)
    for name in _PER_REP:
        if data[name].shape != (n_rep,):
            raise InputError(f"{where}: {name} has shape {data[name].shape}, expected ({n_rep},)")
    for name in ("E", "sse", "mse", "max_abs"):
        if not np.all(np.isfinite(data[name])):
            raise InputError(f"{where}: {name} contains NaN or infinite values")
    n_k = data["curve_epochs"].shape[0] if data["curve_epochs"].ndim == 1 else -1
    for name in _CURVES:
        if data[name].shape != (n_k, n_rep):
            raise InputError(f"{where}: {name} has shape {data[name].shape}, expected ({n_k}, {n_rep})")
    return TrainingResult(
        params=params,
        epochs=data["epochs"].astype(np.int64),
        converged=data["converged"].astype(bool),
        E=data["E"].astype(float),
        sse=data["sse"].astype(float),
        mse=data["mse"].astype(float),
        max_abs=data["max_abs"].astype(float),
        curve_epochs=data["curve_epochs"].astype(np.int64),
        curve_E=data["curve_E"].astype(float),
        curve_sse=data["curve_sse"].astype(float),
        curve_max_abs=data["curve_max_abs"].astype(float),
        settings=settings,
        seed=int(seed),
        replication_ids=data["replication_ids"].astype(np.int64),
    )


def load_controller_list(path: str | os.PathLike[str]) -> tuple[list[dict[str, np.ndarray]], TrainingResult]:
    """Load a controllers file: one parameter dict per controller (``w_hx`` (H, 8), ...), and the result."""
    result = load_controllers(path)
    return [unstack_params(result.params, r) for r in range(result.n_replications)], result


def load_training_set(path: str | os.PathLike[str]) -> np.ndarray:
    """Load and check a training set .npz (key ``"training_set"``); return float64 (S, T, 8)."""
    data = read_npz(path, "training-set")
    where = f"training set in {str(path)!r}"
    if "training_set" not in data:
        raise InputError(
            f"{str(path)!r} has no array 'training_set' (it has: {', '.join(sorted(data)) or 'none'})"
        )
    a = data["training_set"]
    if a.dtype.kind not in "fiub":
        raise InputError(f"{where} has dtype {a.dtype}; expected numbers")
    a = a.astype(np.float64)
    check_training_set(a, where)
    return a


def moved_one_ulp(training_set: np.ndarray, direction: int = 1) -> np.ndarray:
    """A copy of a training set with every analogue value (0 < a < 1) moved by one ulp.

    The training set a reach records on another CPU differs from ours by about this much
    (2.2e-16; ``../shared/GUIDE.md`` section 6), so what survives this change survives
    another machine's rounding. Touch (0/1), the word units and values at exactly 0 or 1
    are left alone.

    Args:
        training_set: shape (S, T, 8), values in [0, 1].
        direction: +1 (towards +inf, ``np.nextafter(a, np.inf)``) or -1 (towards -inf).

    Returns:
        A new float64 array of the same shape.
    """
    if direction not in (1, -1):
        raise InputError(f"direction {direction!r} is not allowed: use +1 or -1")
    a = np.array(training_set, dtype=np.float64)
    inside = (a > 0) & (a < 1)
    a[inside] = np.nextafter(a[inside], np.inf if direction > 0 else -np.inf)
    return a
