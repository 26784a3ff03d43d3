"""Atomic file writing: write to a temporary name in the same folder, then rename.

An interruption (Ctrl-C, kill, a full disk) therefore never leaves a half-written
artifact under the final name. Arrays are saved without pickles and must load
with ``numpy.load(..., allow_pickle=False)``.
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from .errors import InputError


def ensure_writable_dir(path: str | os.PathLike[str]) -> Path:
    """Create ``path`` (and parents) if needed and check that files can be written there.

    Raises :class:`InputError` naming the folder when it cannot be created or written.
    """
    p = Path(path)
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(
            f"output folder {str(p)!r} cannot be created ({exc.strerror}); give a writable folder"
        ) from None
    if not p.is_dir():
        raise InputError(f"output folder {str(p)!r} is not a folder; give a writable folder")
    try:
        with tempfile.NamedTemporaryFile(dir=p, prefix=".write-test-"):
            pass
    except OSError as exc:
        raise InputError(
            f"output folder {str(p)!r} is not writable ({exc.strerror}); give a writable folder"
        ) from None
    return p


@contextlib.contextmanager
def atomic_path(final: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path beside ``final``; on success rename it onto ``final``.

    On any exception the temporary file is removed and ``final`` is left untouched.
    The temporary name keeps ``final``'s suffix so that libraries which append
    suffixes (``numpy.savez``, ``matplotlib``) do not change it.
    """
    final = Path(final)
    fd, tmp = tempfile.mkstemp(dir=final.parent, prefix=f".{final.stem}.", suffix=f".tmp{final.suffix}")
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        # mkstemp makes the file private (0600); give it the usual permissions of a new file.
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp_path, 0o666 & ~umask)
        os.replace(tmp_path, final)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp_path.unlink()
        raise


def save_npz(final: str | os.PathLike[str], **arrays: Any) -> Path:
    """Save arrays (no object arrays) to ``final`` (.npz) atomically; return the path."""
    final = Path(final)
    for name, value in arrays.items():
        if np.asarray(value).dtype == object:
            raise TypeError(f"array {name!r} has dtype object; it would need pickle to load")
    with atomic_path(final) as tmp:
        with open(tmp, "wb") as fh:
            np.savez(fh, **arrays)
    return final


def save_json(final: str | os.PathLike[str], obj: Any) -> Path:
    """Write ``obj`` as indented JSON (sorted keys, trailing newline) to ``final`` atomically."""
    final = Path(final)
    with atomic_path(final) as tmp:
        tmp.write_text(json.dumps(obj, indent=2, sort_keys=True) + "\n")
    return final


def save_text(final: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` to ``final`` atomically."""
    final = Path(final)
    with atomic_path(final) as tmp:
        tmp.write_text(text)
    return final
