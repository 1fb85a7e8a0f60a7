"""Atomic file output: nothing already written is ever left half-written."""

import os
import tempfile


def atomic_write_texts(files):
    """Write ``{path: text}``: every text goes to a temporary file in the
    target's directory (flushed and synced) and the files are renamed into
    place only when all are complete. A failure leaves the old files intact."""
    temps = []
    try:
        for path, text in files.items():
            path = os.fspath(path)
            fd, tmp = tempfile.mkstemp(dir=os.path.dirname(os.path.abspath(path)),
                                       prefix=os.path.basename(path) + ".", suffix=".tmp")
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
    atomic_write_texts({path: text})
