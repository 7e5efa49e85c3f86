"""Glue shared by the workflow scripts: the rule's log file and atomic writes."""

from __future__ import annotations

import contextlib
import logging
import os
import sys
import tempfile


def setup_log(snakemake) -> logging.Logger:
    """Send logging, warnings and any uncaught exception to the rule's log file."""
    path = snakemake.log[0] if snakemake.log else None
    logging.basicConfig(
        filename=path, level=logging.INFO, force=True,
        format="%(asctime)s %(levelname)s %(message)s",
    )
    logging.captureWarnings(True)
    log = logging.getLogger(snakemake.rule)

    def excepthook(kind, value, tb):
        log.error("failed", exc_info=(kind, value, tb))
        sys.__excepthook__(kind, value, tb)

    sys.excepthook = excepthook
    return log


@contextlib.contextmanager
def atomic_output(path: str):
    """Yield a temporary path beside ``path`` with the same suffix; on success it
    is renamed onto ``path``, so a reader sees the old file, or the new one
    complete, never a half-written one. On failure the temporary file is removed."""
    folder, base = os.path.split(os.path.abspath(path))
    root, ext = os.path.splitext(base)
    fd, tmp = tempfile.mkstemp(prefix=f".{root}.", suffix=f".tmp{ext}", dir=folder)
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    try:
        yield tmp
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes the file private; the result is not
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def write_text(path: str, text: str) -> None:
    with atomic_output(path) as tmp:
        with open(tmp, "w") as fh:
            fh.write(text)
