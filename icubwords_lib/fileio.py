"""Files: atomic writing, and reading that turns every bad file into one line.

Writing goes to a temporary name in the same folder, then a rename, so an
interruption (Ctrl-C, kill, a full disk) never leaves a half-written artifact
under the final name. A temporary name holds the writer's process id
(``.NAME.PID.XXXXXXXX.tmp.SUFFIX``): the next command that writes into the folder
removes the temporaries of writers that no longer run (a process killed by SIGKILL
cannot remove its own). A write that fails (a full disk, a read-only folder, a
folder in the way) raises :class:`InputError` naming the file, and the old file,
if any, is kept.

Arrays are saved without pickles and load with ``numpy.load(..., allow_pickle=False)``;
:func:`read_npz` and :func:`read_json` raise :class:`InputError` naming the file
for a missing, unreadable, truncated or undecodable one.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import re
import tempfile
import zipfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from .errors import InputError


def ensure_writable_dir(path: str | os.PathLike[str]) -> Path:
    """Create ``path`` (and parents) if needed and check that files can be written there.

    Raises :class:`InputError` naming the folder when it cannot be created or written.
    """
    if not isinstance(path, (str, os.PathLike)) or not str(path).strip():
        raise InputError(f"output folder {path!r} is not a folder name; give a path (. for here)")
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
        with tempfile.NamedTemporaryFile(dir=p, prefix=f".write-test.{os.getpid()}.", suffix=".tmp"):
            pass
    except OSError as exc:
        raise InputError(
            f"output folder {str(p)!r} is not writable ({exc.strerror}); give a writable folder"
        ) from None
    remove_stale_temporaries(p)
    return p


#: A temporary name written by this module: ``.NAME.PID.RANDOM.tmp[.SUFFIX]``.
_TEMPORARY = re.compile(r"^\..*\.(\d+)\.[^.]+\.tmp(\.[^.]*)?$")


def _running(pid: int) -> bool:
    """True if a process with this id exists (on this machine)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # it exists, but belongs to someone else
        return True
    return True


def remove_stale_temporaries(folder: str | os.PathLike[str]) -> list[Path]:
    """Remove the temporaries in ``folder`` left by writers that no longer run; return them.

    Only names made by :func:`atomic_path` and :func:`ensure_writable_dir` are touched,
    and only when the process id in the name is not running.
    """
    removed = []
    with contextlib.suppress(OSError):
        for entry in os.scandir(folder):
            m = _TEMPORARY.match(entry.name)
            if m and entry.is_file(follow_symlinks=False) and not _running(int(m.group(1))):
                with contextlib.suppress(OSError):
                    os.unlink(entry.path)
                    removed.append(Path(entry.path))
    return removed


def _write_error(final: Path, exc: OSError) -> InputError:
    """The one-line error for a failed write of ``final``."""
    hint = {
        errno.ENOSPC: "the disk is full",
        errno.EDQUOT: "the disk quota is exceeded",
        errno.EROFS: "the file system is read-only",
        errno.EACCES: "permission denied",
        errno.EPERM: "permission denied",
        errno.EISDIR: "a folder of that name is in the way",
    }.get(exc.errno, exc.strerror or type(exc).__name__)
    return InputError(f"cannot write {str(final)!r}: {hint}; nothing was written under that name")


@contextlib.contextmanager
def atomic_path(final: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path beside ``final``; on success rename it onto ``final``.

    On any exception the temporary file is removed and ``final`` is left untouched.
    The temporary name keeps ``final``'s suffix so that libraries which append
    suffixes (``numpy.savez``, ``matplotlib``) do not change it.
    """
    final = Path(final)
    if final.is_dir():
        raise _write_error(final, IsADirectoryError(errno.EISDIR, "Is a directory"))
    try:
        fd, tmp = tempfile.mkstemp(
            dir=final.parent, prefix=f".{final.stem}.{os.getpid()}.", suffix=f".tmp{final.suffix}"
        )
    except OSError as exc:
        raise _write_error(final, exc) from None
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        try:
            yield tmp_path
            # mkstemp makes the file private (0600); give it the usual permissions of a new file.
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp_path, 0o666 & ~umask)
            os.replace(tmp_path, final)
        except OSError as exc:
            raise _write_error(final, exc) from None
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


def save_json(final: str | os.PathLike[str], obj: Any, *, keep_same: bool = False) -> Path:
    """Write ``obj`` as indented JSON (sorted keys, trailing newline) to ``final`` atomically.

    ``keep_same``: leave ``final`` untouched if it already holds exactly that text.
    """
    return save_text(final, json.dumps(obj, indent=2, sort_keys=True) + "\n", keep_same=keep_same)


def save_text(final: str | os.PathLike[str], text: str, *, keep_same: bool = False) -> Path:
    """Write ``text`` to ``final`` atomically.

    ``keep_same``: leave ``final`` untouched (not even rewritten) if it already holds exactly
    ``text``, so that rerunning over a finished folder, such as the committed ``figures/``,
    changes nothing in it.
    """
    final = Path(final)
    if keep_same and final.is_file():
        try:
            if final.read_bytes() == text.encode():
                return final
        except OSError:
            pass  # unreadable: write it
    with atomic_path(final) as tmp:
        tmp.write_text(text)
    return final


def _check_readable(path: object, what: str) -> Path:
    """``path`` as a Path if it names an existing regular file, else InputError naming it."""
    if not isinstance(path, (str, os.PathLike)) or not str(path).strip():
        raise InputError(f"{what} file {path!r} is not a file name; give the path of a file")
    p = Path(path)
    if not p.exists():
        raise InputError(f"{what} file {str(p)!r} does not exist")
    if p.is_dir():
        raise InputError(f"{what} file {str(p)!r} is a folder, not a file")
    if not p.is_file():
        raise InputError(f"{what} file {str(p)!r} is not a regular file (a device or a pipe?)")
    return p


def read_npz(path: str | os.PathLike[str], what: str) -> dict[str, np.ndarray]:
    """Read every array of an .npz eagerly (no pickles); InputError naming the file if it cannot be."""
    p = _check_readable(path, what)
    try:
        is_zip = zipfile.is_zipfile(p)
        with open(p, "rb") as fh:
            zip_start = fh.read(4) == b"PK\x03\x04"
    except OSError as exc:
        raise InputError(f"{what} file {str(p)!r} cannot be read ({exc.strerror})") from None
    if not is_zip and zip_start:
        raise InputError(f"{what} file {str(p)!r} is not a readable .npz (truncated or corrupt zip archive)")
    if not is_zip:
        raise InputError(
            f"{what} file {str(p)!r} is not an .npz file (a zip archive of arrays, as numpy.savez writes)"
        )
    try:
        with np.load(p, allow_pickle=False) as data:
            return {k: data[k] for k in data.files}
    except ValueError as exc:
        if "allow_pickle" in str(exc):
            raise InputError(
                f"{what} file {str(p)!r} holds a Python object array; only plain arrays are read"
            ) from None
        raise InputError(f"{what} file {str(p)!r} is not a readable .npz (corrupt? {exc})") from None
    except (zipfile.BadZipFile, EOFError, OSError, KeyError) as exc:
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise InputError(
            f"{what} file {str(p)!r} is not a readable .npz (truncated or corrupt? {reason})"
        ) from None


def read_json(path: str | os.PathLike[str], what: str) -> Any:
    """Parse a JSON file (UTF-8); InputError naming the file if it is missing, unreadable or not JSON."""
    p = _check_readable(path, what)
    try:
        return json.loads(p.read_bytes().decode("utf-8"))
    except OSError as exc:
        raise InputError(f"{what} file {str(p)!r} cannot be read ({exc.strerror})") from None
    except UnicodeDecodeError:
        raise InputError(f"{what} file {str(p)!r} is not text (not UTF-8); it is not a JSON file") from None
    except ValueError as exc:
        raise InputError(f"{what} file {str(p)!r} is not valid JSON ({exc})") from None


def read_notebook(path: str | os.PathLike[str]) -> Any:
    """Read a notebook file (an ``nbformat.NotebookNode``, version 4); InputError with one line if it
    is missing or not a notebook. (nbformat is imported here, not with the module: only the course's
    tools read notebooks.)"""
    import nbformat

    path = Path(path)
    if not path.is_file():
        raise InputError(f"notebook {str(path)!r} does not exist or is not a file")
    try:
        return nbformat.read(path, as_version=4)
    except Exception as exc:  # nbformat raises several types for a file that is not a notebook
        raise InputError(f"{path} is not a Jupyter notebook ({type(exc).__name__})") from None


def save_notebook(final: str | os.PathLike[str], nb: Any) -> Path:
    """Write a notebook (an ``nbformat.NotebookNode``, as JupyterLab writes it) to ``final`` atomically."""
    import nbformat

    return save_text(final, nbformat.writes(nb) + "\n")
