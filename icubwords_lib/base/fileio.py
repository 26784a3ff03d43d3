"""Files: atomic writing, and reading that turns every bad file into one line.

Writing goes to a temporary name in the same folder, then a rename, so an
interruption (Ctrl-C, kill, a full disk) never leaves a half-written artifact
under the final name. A temporary name is one only this module makes: it holds the
writer's process id, eight random characters and ``icubwords.tmp``
(``.NAME.PID.XXXXXXXX.icubwords.tmp.SUFFIX``); the next command that writes into the
folder removes the temporaries of writers that no longer run (a process killed by
SIGKILL cannot remove its own), and no other file. A write that fails (a full disk,
a read-only folder, a folder in the way) raises :class:`InputError` naming the file,
and the old file, if any, is kept.

One writer per folder: :func:`writing_into` holds a lock (:mod:`filelock`, an
``flock`` on Unix) on ``.icubwords-writer.lock`` in the folder while a command
writes there; a second command refuses with one line naming the folder and the
holder (its process id, command line and start). The lock ends with its process,
however that process ends; a writer that ends normally removes the lock file and its
record (the lock file while still holding it, so that no later writer can lock a file
that is then removed).

Arrays are saved without pickles and load with ``numpy.load(..., allow_pickle=False)``;
:func:`read_npz` and :func:`read_json` raise :class:`InputError` naming the file
for a missing, unreadable, truncated or undecodable one. JSON is read within limits
(:data:`MAX_JSON_BYTES`, :data:`MAX_JSON_DEPTH`, finite numbers only) and written
with finite numbers only (:func:`save_json`).
"""

from __future__ import annotations

import contextlib
import errno
import json
import math
import os
import re
import sys
import tempfile
import threading
import time
import zipfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
from filelock import FileLock, Timeout

from icubwords_lib.base.errors import InputError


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
        with tempfile.NamedTemporaryFile(dir=p, prefix=f".write-test.{os.getpid()}.", suffix=_TMP_MARK):
            pass
    except OSError as exc:
        raise InputError(
            f"output folder {str(p)!r} is not writable ({exc.strerror}); give a writable folder"
        ) from None
    remove_stale_temporaries(p)
    return p


#: The lock file of a folder's one writer, and the record of who holds it (both stay hidden).
LOCK_NAME = ".icubwords-writer.lock"
HOLDER_NAME = ".icubwords-writer.json"

#: The folders this process holds the lock of (resolved path -> depth), so that a command's own
#: nested calls into the same folder do not lock it out.
_held: dict[Path, int] = {}
_held_guard = threading.Lock()


def _holder_text(folder: Path) -> str:
    """Who holds the lock of ``folder``, as its record says (or "another process")."""
    try:
        record = read_json(folder / HOLDER_NAME, "writer record")
        pid, command, since = record["pid"], record["command"], record["since"]
        if not (isinstance(pid, int) and isinstance(command, str) and isinstance(since, str)):
            raise TypeError
    except (InputError, KeyError, TypeError):
        return "another process"
    if not _running(pid):  # the record of a writer killed before it could remove it
        return "another process"
    return f"process {pid} ({command[:200]}, since {since})"


def _remove_stale_lock(folder: Path) -> None:
    """Remove the lock file and record a killed writer left in ``folder``, if no one holds the lock."""
    path = folder / LOCK_NAME
    if not path.is_file():
        return
    lock = FileLock(str(path), timeout=0)
    try:
        lock.acquire()
    except (Timeout, OSError):
        return  # held (by a writer, or by this process): not stale
    try:
        with contextlib.suppress(OSError):
            os.unlink(folder / HOLDER_NAME)
        with contextlib.suppress(OSError):
            os.unlink(path)
    finally:
        lock.release()


@contextlib.contextmanager
def writing_into(folder: str | os.PathLike[str]) -> Iterator[Path]:
    """Be the one writer of ``folder`` inside the block: create and check it
    (:func:`ensure_writable_dir`), then hold its lock; yield it as a Path.

    A second writer (another process) gets InputError with one line naming the folder and the
    holder, at once: it does not wait, since a command can run for hours. Nested blocks on the
    same folder in this process are allowed (a command's own calls). The lock ends with the block,
    or with the process however it ends (SIGKILL included): the operating system releases it. A
    folder the block made is removed again if the block fails and leaves it empty.
    """
    created = isinstance(folder, (str, os.PathLike)) and not os.path.lexists(folder)
    path = ensure_writable_dir(folder)
    key = path.resolve()
    with _held_guard:
        if _held.get(key):
            _held[key] += 1
            nested = True
        else:
            nested = False
    if nested:
        try:
            yield path
        finally:
            with _held_guard:
                _held[key] -= 1
        return
    lock = FileLock(str(path / LOCK_NAME), timeout=0)
    try:
        lock.acquire()
    except Timeout:
        raise InputError(
            f"output folder {str(path)!r} is being written by {_holder_text(path)}; "
            "wait until it ends, or give another folder"
        ) from None
    except OSError as exc:
        raise InputError(f"output folder {str(path)!r} cannot be locked ({exc.strerror or exc})") from None
    with _held_guard:
        _held[key] = 1
    holder = path / HOLDER_NAME
    failed = False
    try:
        command = " ".join(
            ["python -m icubwords_lib" if sys.argv[0].endswith("__main__.py") else sys.argv[0]] + sys.argv[1:]
        )
        since = time.strftime("%Y-%m-%d %H:%M:%S")
        with contextlib.suppress(InputError):  # only informative: the lock holds without it
            save_json(holder, {"pid": os.getpid(), "command": command, "since": since})
        try:
            yield path
        except BaseException:
            failed = True
            raise
    finally:
        with _held_guard:
            _held.pop(key, None)
        with contextlib.suppress(OSError):
            holder.unlink()
        with contextlib.suppress(OSError):  # removed while held: a racing writer finds it gone
            os.unlink(path / LOCK_NAME)
        lock.release()
        if created and failed:  # a command that failed leaves no new folder behind (if still empty)
            with contextlib.suppress(OSError):
                path.rmdir()


#: What ends the name of every temporary this module makes (before the final name's suffix).
_TMP_MARK = ".icubwords.tmp"
#: A temporary name written by this module: ``.NAME.PID.RANDOM.icubwords.tmp[.SUFFIX]``, with RANDOM
#: the eight characters of :func:`tempfile.mkstemp` (a user's ``.notes.99.abc.tmp.txt`` is not one).
_TEMPORARY = re.compile(r"^\..+\.(\d+)\.[a-z0-9_]{8}\.icubwords\.tmp(\.[^.]*)?$")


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
    and only when the process id in the name is not running; and the lock file and record of
    :func:`writing_into` when no one holds the lock (a writer killed by SIGKILL leaves them).
    """
    removed = []
    _remove_stale_lock(Path(folder))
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
            dir=final.parent, prefix=f".{final.stem}.{os.getpid()}.", suffix=f"{_TMP_MARK}{final.suffix}"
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
    """Save arrays (no object arrays) to ``final`` (.npz) atomically; return the path.

    Compressed: the committed default run's ``controllers.npz`` (30 controllers' training curves)
    would take 2.7 MB instead of 7.4. A later stage keys on the arrays, not the file's bytes
    (:func:`~icubwords_lib.base.stage_cache.arrays_digest`)."""
    final = Path(final)
    for name, value in arrays.items():
        if np.asarray(value).dtype == object:
            raise TypeError(f"array {name!r} has dtype object; it would need pickle to load")
    with atomic_path(final) as tmp:
        with open(tmp, "wb") as fh:
            np.savez_compressed(fh, **arrays)
    return final


def save_json(final: str | os.PathLike[str], obj: Any, *, keep_same: bool = False) -> Path:
    """Write ``obj`` as indented JSON (sorted keys, trailing newline) to ``final`` atomically.

    ``keep_same``: leave ``final`` untouched if it already holds exactly that text. A NaN or
    infinite number anywhere in ``obj`` is not JSON: InputError naming the file and the key,
    and nothing is written.
    """
    final = Path(final)
    bad = _non_finite_key(obj)
    if bad is not None:
        raise InputError(
            f"cannot write {str(final)!r}: {bad} is not a finite number (JSON has no NaN or infinity); "
            "nothing was written"
        )
    text = json.dumps(obj, indent=2, sort_keys=True, allow_nan=False) + "\n"
    return save_text(final, text, keep_same=keep_same)


def _non_finite_key(obj: Any, where: str = "the value") -> str | None:
    """The key path of the first NaN or infinite float in ``obj`` (dicts, lists, tuples), or None."""
    stack = [(obj, where)]
    while stack:
        value, at = stack.pop()
        if isinstance(value, float) and not math.isfinite(value):
            return f"{at} ({value})"
        if isinstance(value, dict):
            stack.extend((v, f"{at}.{k}" if at != where else str(k)) for k, v in value.items())
        elif isinstance(value, (list, tuple)):
            stack.extend((v, f"{at}[{i}]") for i, v in enumerate(value))
    return None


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


#: Largest JSON file read: 16 MB. The largest the project writes, a sweep's ``sweep.json``, is
#: about 50 kB; a results file about 25 kB.
MAX_JSON_BYTES = 16 * 2**20
#: Deepest nesting of JSON arrays and objects read: 32. The committed files nest at most 6 deep;
#: Python's parser would raise RecursionError near a thousand.
MAX_JSON_DEPTH = 32

#: A JSON string literal (escapes included), to take out of the text before counting brackets.
_JSON_STRING = re.compile(r'"[^"\\]*(?:\\.[^"\\]*)*"', re.DOTALL)


def json_depth(text: str) -> int:
    """How deeply the arrays and objects of the JSON ``text`` nest (0: a number or a string).

    Counted without parsing (brackets outside string literals), so that no nesting can exhaust
    the parser's stack.
    """
    brackets = np.frombuffer(_JSON_STRING.sub('""', text).encode(), dtype=np.uint8)
    step = np.isin(brackets, (ord("["), ord("{"))).astype(np.int64)
    step -= np.isin(brackets, (ord("]"), ord("}")))
    return int(np.cumsum(step).max(initial=0))


def _refuse_constant(name: str) -> float:
    raise ValueError(f"{name} is not a finite number")


def _finite_float(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise ValueError(f"{text} is beyond the largest float")
    return value


def parse_json(text: str, where: str) -> Any:
    """Parse JSON ``text`` within the limits of this module; InputError ``"{where} ..."`` otherwise.

    Refused: more than :data:`MAX_JSON_BYTES` bytes, nesting deeper than :data:`MAX_JSON_DEPTH`,
    ``NaN``, ``Infinity`` and numbers beyond the float range (``1e400``), and text that is not JSON.
    """
    if not isinstance(text, str):
        raise InputError(f"{where} is not text but {type(text).__name__}")
    if len(text) > MAX_JSON_BYTES:
        raise InputError(
            f"{where} is larger than {MAX_JSON_BYTES // 2**20} MB; the project's JSON files are under 1 MB"
        )
    depth = json_depth(text)
    if depth > MAX_JSON_DEPTH:
        raise InputError(
            f"{where} nests {depth:,} levels deep; at most {MAX_JSON_DEPTH} are read "
            "(the project's files nest at most 6)"
        )
    try:
        return json.loads(text, parse_constant=_refuse_constant, parse_float=_finite_float)
    except RecursionError:  # not reached within the depth limit; kept as a guard
        raise InputError(f"{where} nests too deeply") from None
    except ValueError as exc:
        raise InputError(f"{where} is not valid JSON ({exc})") from None


def read_json(path: str | os.PathLike[str], what: str) -> Any:
    """Parse a JSON file (UTF-8); InputError naming the file if it is missing, unreadable, not JSON,
    or beyond the limits of :func:`parse_json` (size, depth, non-finite numbers)."""
    p = _check_readable(path, what)
    where = f"{what} file {str(p)!r}"
    try:
        size = p.stat().st_size
        if size > MAX_JSON_BYTES:
            raise InputError(
                f"{where} is larger than {MAX_JSON_BYTES // 2**20} MB ({size:,} bytes); "
                "the project's JSON files are under 1 MB"
            )
        with open(p, "rb") as fh:
            data = fh.read(MAX_JSON_BYTES + 1)
    except OSError as exc:
        raise InputError(f"{where} cannot be read ({exc.strerror})") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise InputError(f"{where} is not text (not UTF-8); it is not a JSON file") from None
    return parse_json(text, where)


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
