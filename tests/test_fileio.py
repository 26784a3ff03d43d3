"""Atomic writes: an interrupted write leaves nothing under the final name."""

from __future__ import annotations

import numpy as np
import pytest

from icubwords_lib.base.errors import InputError
from icubwords_lib.base.fileio import atomic_path, ensure_writable_dir, save_json, save_npz


def test_interrupted_write_leaves_no_file(tmp_path):
    final = tmp_path / "a.txt"
    with pytest.raises(KeyboardInterrupt):
        with atomic_path(final) as tmp:
            tmp.write_text("half")
            raise KeyboardInterrupt
    assert not final.exists() and list(tmp_path.iterdir()) == []


def test_interrupted_overwrite_keeps_the_old_file(tmp_path):
    final = save_json(tmp_path / "r.json", {"a": 1})
    with pytest.raises(RuntimeError):
        with atomic_path(final) as tmp:
            tmp.write_text("{broken")
            raise RuntimeError("killed")
    assert final.read_text().strip().startswith("{")
    assert '"a": 1' in final.read_text()


def test_npz_roundtrip_without_pickle(tmp_path):
    path = save_npz(tmp_path / "x.npz", a=np.arange(3.0), names=np.array(["u", "v"]))
    with np.load(path, allow_pickle=False) as f:
        assert f["a"].tolist() == [0, 1, 2] and f["names"].tolist() == ["u", "v"]
    with pytest.raises(TypeError, match="pickle"):
        save_npz(tmp_path / "y.npz", bad=np.array([{}], dtype=object))


def test_unwritable_folder(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(InputError, match="cannot be created|not a folder"):
        ensure_writable_dir(blocker / "sub")


def test_written_files_get_normal_permissions(tmp_path):
    import os
    import stat

    path = save_json(tmp_path / "p.json", {})
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~umask


def test_keep_same_leaves_an_identical_file_untouched(tmp_path):
    path = save_json(tmp_path / "r.json", {"a": 1})
    first = path.stat()
    save_json(path, {"a": 1}, keep_same=True)
    assert path.stat().st_ino == first.st_ino and path.stat().st_mtime_ns == first.st_mtime_ns
    save_json(path, {"a": 2}, keep_same=True)  # different: written, atomically (a new file)
    assert '"a": 2' in path.read_text() and path.stat().st_ino != first.st_ino
    save_json(path, {"a": 2})  # without keep_same: always written
    assert list(tmp_path.iterdir()) == [path]
