"""Atomic file output: nothing already written is ever left half-written."""

import fcntl
import glob
import os
import tempfile
import warnings


def make_temp(path):
    """A new temporary file next to ``path``: ``(fd, name)``, locked
    (``flock``) for as long as ``fd`` is open. The lock tells a later save a
    temporary left by a killed writer (the kernel released its lock) from one
    still being written, also across containers and hosts that share the
    folder; :func:`clean_stale_temps` removes the first kind."""
    path = os.path.abspath(os.fspath(path))
    fd, tmp = tempfile.mkstemp(dir=os.path.dirname(path), prefix=os.path.basename(path) + ".",
                               suffix=".tmp")
    fcntl.flock(fd, fcntl.LOCK_EX)
    return fd, tmp


def clean_stale_temps(path):
    """Remove the temporary files of earlier saves of ``path`` that no live
    writer holds (left by a save that was killed); warn about the others."""
    path = os.path.abspath(os.fspath(path))
    for tmp in glob.glob(glob.escape(path) + ".*.tmp"):
        try:
            fd = os.open(tmp, os.O_RDWR)
        except FileNotFoundError:  # renamed into place or removed meanwhile
            continue
        except OSError as e:
            warnings.warn(f"{tmp}: a temporary file of another save of {path} that cannot be "
                          f"checked ({e.strerror}); remove it if no save is running", stacklevel=3)
            continue
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            warnings.warn(f"{tmp}: another process is writing {path} right now", stacklevel=3)
        else:
            os.remove(tmp)  # nobody holds it: a killed writer's
        finally:
            os.close(fd)


def write_all(fd, data):
    """Write ``data`` (bytes-like) to ``fd`` completely, then fsync."""
    view = memoryview(data).cast("B")
    while view:
        view = view[os.write(fd, view[: 1 << 20]):]
    os.fsync(fd)


def atomic_write_texts(files):
    """Write ``{path: text}``: every text goes to a temporary file in the
    target's directory (synced, and locked while it is written) and the files
    are renamed into place only when all are complete. A failure leaves the
    old files intact. Under MPI, rank 0 writes (collective, see
    :mod:`cellflow.mpi`)."""
    from . import mpi
    mpi.on_root(_write_texts, files)


def _write_texts(files):
    temps = []
    try:
        for path, text in files.items():
            path = os.fspath(path)
            clean_stale_temps(path)
            fd, tmp = make_temp(path)
            temps.append((fd, tmp, path))
            write_all(fd, text.encode())
        for _, tmp, path in temps:
            os.replace(tmp, path)
    finally:
        for fd, tmp, _ in temps:
            os.close(fd)
            if os.path.exists(tmp):
                os.remove(tmp)


def atomic_write_text(path, text):
    """Write ``text`` to ``path`` atomically (see :func:`atomic_write_texts`)."""
    atomic_write_texts({path: text})
