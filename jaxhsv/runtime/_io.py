"""Atomic file writing shared by every module that writes files (docs/contract.md §12:
nothing half-written stays on disk)."""

import contextlib
import os
import tempfile


def make_readable(path):
    """Give a temporary file the permissions a normal ``open(..., "w")`` would (0666 & ~umask):
    ``tempfile.mkstemp`` creates files readable by the owner only."""
    mask = os.umask(0)
    os.umask(mask)
    os.chmod(path, 0o666 & ~mask)


def atomic_write_text(path, text: str):
    """Write ``text`` to ``path`` atomically (temp file in the same folder, fsync, rename)."""
    path = os.fspath(path)
    d = os.path.dirname(os.path.abspath(path))
    os.makedirs(d, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=d, prefix=".tmp-", suffix=os.path.basename(path))
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        make_readable(tmp)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


@contextlib.contextmanager
def atomic_path(path, suffix=""):
    """Yield a temporary path beside ``path``; on normal exit it is fsynced, given normal
    permissions and renamed onto ``path``; on any error it is removed (nothing half-written
    stays). The caller writes the file at the yielded path (any writer: zip, savemat, savefig).
    """
    path = os.fspath(path)
    d = os.path.dirname(os.path.abspath(path))
    os.makedirs(d, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=d, prefix=".tmp-", suffix=suffix)
    os.close(fd)
    try:
        yield tmp
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        make_readable(tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
