"""The files of a run directory that every trainer writes (ARS in train.py, the baselines in baselines.py):
atomic writes of text and JSON, and the metrics CSV cut back to a restored checkpoint.

Atomic: the text goes to a temporary file in the same directory, is flushed to disk and renamed over the
target (``os.replace``), so a reader sees the old file or the new one, never a partial one, and a kill
mid-write leaves the old file in place.
"""

from __future__ import annotations

import csv
import io
import json
import os
import tempfile
from typing import Any, BinaryIO, Callable, Mapping, Sequence


def write_atomic(path: str, write: Callable[[BinaryIO], None]) -> None:
    """Call ``write(f)`` on a temporary binary file beside ``path``, flush it to disk, rename it over
    ``path`` and sync the directory (the rename itself survives a power cut). On any error the
    temporary file is removed and ``path`` is left as it was."""
    directory = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=f".{os.path.basename(path)}.", suffix=".tmp", dir=directory)
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp's file is private (0600); the result is an ordinary file
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    dir_fd = os.open(directory, os.O_RDONLY)
    try:
        os.fsync(dir_fd)
    finally:
        os.close(dir_fd)


def write_text_atomic(path: str, text: str) -> None:
    data = text.encode()
    write_atomic(path, lambda f: f.write(data))


def write_json_atomic(path: str, value: Any) -> None:
    write_text_atomic(path, json.dumps(value, indent=2) + "\n")


def keep_rows(path: str, columns: Sequence[str], keep: Callable[[Mapping[str, str]], bool]) -> int:
    """Rewrite the CSV at ``path`` (header ``columns``) with only the rows for which ``keep(row)`` holds,
    atomically; e.g. the rows a trainer logged after the checkpoint it resumes from (a kill between a row
    and its checkpoint) are dropped so that they are logged once, when redone. Returns the rows kept; a
    missing file stays missing (0)."""
    if not os.path.exists(path):
        return 0
    with open(path, newline="") as f:
        rows = [row for row in csv.DictReader(f) if keep(row)]
    out = io.StringIO()
    writer = csv.DictWriter(out, list(columns))
    writer.writeheader()
    writer.writerows(rows)
    write_text_atomic(path, out.getvalue())
    return len(rows)
