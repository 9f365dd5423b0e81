"""Atomic file writes: a reader sees the old file or the complete new one, never half of it.

The text goes to a temporary file in the same directory (same file system, so the rename is
atomic), is flushed to disk, and replaces the target with :func:`os.replace`. If anything fails
on the way, the temporary file is removed and the target is untouched.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_atomic(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically.

    Args:
        path: the target; its directory must exist.
        text: the complete contents.

    Returns:
        the target path.

    Raises:
        OSError: when the temporary file cannot be written or renamed (the target is then unchanged).
    """
    target = Path(path)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    try:
        # mkstemp makes the file private (0600); a report is meant to be read like any other file
        os.chmod(tmp, 0o666 & ~_umask())
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    except BaseException:
        # BaseException too: a KeyboardInterrupt midway must not leave the temporary behind.
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    return target
