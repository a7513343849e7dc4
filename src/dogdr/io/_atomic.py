"""Atomic file writes: write a temporary file beside the target, then rename it over.

A crash or a kill mid-write leaves the old file (or none), never a half-written one.
"""

from __future__ import annotations

import io
import os
import tempfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

_NEW_FILE_MODE = 0o644


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write ``text`` (UTF-8, ``\n`` line ends) to ``path`` atomically."""
    atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder + os.replace.

    The data are flushed to disk before the rename. A new file gets mode 0644; an existing
    file keeps its mode.
    """
    target = Path(path)
    mode = target.stat().st_mode & 0o777 if target.exists() else _NEW_FILE_MODE
    descriptor, temporary = tempfile.mkstemp(
        dir=target.parent, prefix=f".{target.name}.", suffix=".tmp"
    )
    try:
        with os.fdopen(descriptor, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.chmod(temporary, mode)
        os.replace(temporary, target)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def atomic_savetxt(
    path: Path, values: NDArray[np.float64], names: Sequence[str], fmt: Sequence[str]
) -> None:
    """A comma-separated table with a header line of ``names``, written atomically."""
    buffer = io.StringIO()
    np.savetxt(buffer, values, fmt=list(fmt), delimiter=",", header=",".join(names), comments="")
    atomic_write_text(path, buffer.getvalue())
