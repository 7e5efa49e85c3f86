"""Files that are never half-written: the atomic writer of every output, text and CSV.

Every file simcore and its studies write goes through :func:`atomic_output`:
a reader sees the old file or the complete new one, never a half-written one.
"""

from __future__ import annotations

import contextlib
import csv
import os
import tempfile


class OutputError(OSError):
    """A file could not be written; ``path`` kept its previous content (or stays absent).

    ``str(e)``: "cannot write PATH: reason (the previous file, if any, is unchanged)".
    """

    def __init__(self, path, cause):
        self.path = path
        reason = cause.strerror or str(cause) if isinstance(cause, OSError) else str(cause)
        super().__init__(getattr(cause, "errno", None),
                         f"cannot write {path}: {reason} (the previous file, if any, is unchanged)")

    def __str__(self):
        return self.strerror


@contextlib.contextmanager
def atomic_output(path: str):
    """Yield a temporary path beside ``path`` (same suffix) to write to; on success
    it is flushed to disk and renamed onto ``path``.

    The one guarantee of every file simcore and its studies write: a reader
    sees the old file or the complete new one, never a half-written one (also
    after a crash: the data is fsync'ed before the rename); the file gets the
    permissions of a newly created one (umask applied); on failure the
    temporary file is removed and ``path`` is untouched. An OSError while
    writing (a full disk) comes out as :class:`OutputError`, naming ``path``.
    """
    folder, base = os.path.split(os.path.abspath(path))
    root, ext = os.path.splitext(base)
    fd, tmp = tempfile.mkstemp(prefix=f".{root}.", suffix=f".tmp{ext}", dir=folder)
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    try:
        try:
            yield tmp
            with open(tmp, "rb+") as fh:
                os.fsync(fh.fileno())
            os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes the file private; the result is not
            os.replace(tmp, path)
        except OutputError:
            raise
        except OSError as e:  # a full disk, a quota, an I/O error: say which file was not written
            raise OutputError(path, e) from e
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def write_text(path: str, text: str) -> None:
    """Write ``text`` to ``path`` through :func:`atomic_output`."""
    with atomic_output(path) as tmp:
        with open(tmp, "w") as fh:
            fh.write(text)


def write_csv(path: str, rows, fieldnames=None) -> None:
    """Write dicts ``rows`` as CSV (header: ``fieldnames``, default the first row's
    keys) through :func:`atomic_output`, creating the folder."""
    rows = list(rows)
    if fieldnames is None:
        if not rows:
            raise ValueError(f"{path}: no rows to write and no field names")
        fieldnames = list(rows[0])
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    with atomic_output(path) as tmp:
        with open(tmp, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(fieldnames))
            w.writeheader()
            w.writerows(rows)


def read_csv(path: str) -> list:
    """The rows of a CSV file as dicts of strings."""
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))
