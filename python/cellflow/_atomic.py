"""Atomic file output: nothing already written is ever left half-written."""

import glob
import os
import tempfile
import warnings


def make_temp(path):
    """A new temporary file next to ``path``: ``(fd, name)``. The name holds
    this process's id, so that a later save can tell a temporary left by a
    killed writer (removed by clean_stale_temps) from one still being written."""
    path = os.path.abspath(os.fspath(path))
    return tempfile.mkstemp(dir=os.path.dirname(path),
                            prefix=f"{os.path.basename(path)}.{os.getpid()}.", suffix=".tmp")


def clean_stale_temps(path):
    """Remove the temporary files of earlier saves of ``path`` whose process
    is gone (killed during the save); warn about those of a live process."""
    path = os.path.abspath(os.fspath(path))
    for tmp in glob.glob(glob.escape(path) + ".*.tmp"):
        pid = tmp[len(path) + 1:].split(".", 1)[0]
        if pid.isdigit() and int(pid) != os.getpid():
            try:
                os.kill(int(pid), 0)
            except ProcessLookupError:
                try:
                    os.remove(tmp)
                except FileNotFoundError:
                    pass
                continue
            except PermissionError:  # alive, another user's
                pass
        if not pid.isdigit() or int(pid) != os.getpid():
            warnings.warn(f"{tmp}: a temporary file of another save of {path} (still being "
                          f"written, or of an older CellFlow); remove it if no save is running",
                          stacklevel=3)


def atomic_write_texts(files):
    """Write ``{path: text}``: every text goes to a temporary file in the
    target's directory (flushed and synced) and the files are renamed into
    place only when all are complete. A failure leaves the old files intact."""
    temps = []
    try:
        for path, text in files.items():
            path = os.fspath(path)
            clean_stale_temps(path)
            fd, tmp = make_temp(path)
            temps.append((tmp, path))
            with os.fdopen(fd, "w") as out:
                out.write(text)
                out.flush()
                os.fsync(out.fileno())
        for tmp, path in temps:
            os.replace(tmp, path)
    finally:
        for tmp, _ in temps:
            if os.path.exists(tmp):
                os.remove(tmp)


def atomic_write_text(path, text):
    """Write ``text`` to ``path`` atomically (see :func:`atomic_write_texts`)."""
    atomic_write_texts({path: text})
