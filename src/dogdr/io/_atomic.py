"""Atomic file writes: write a temporary file beside the target, then rename it over.

A crash or a kill mid-write leaves the old file (or none), never a half-written one.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numpy.typing import NDArray


def temporary_path(path: Path) -> Path:
    """The temporary sibling that an atomic write of ``path`` goes through."""
    return path.with_name(f".{path.name}.{os.getpid()}.tmp")


def atomic_write_text(path: Path, text: str) -> None:
    tmp = temporary_path(path)
    try:
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def atomic_savetxt(
    path: Path, values: NDArray[np.float64], names: Sequence[str], fmt: Sequence[str]
) -> None:
    """A comma-separated table with a header line of ``names``, written atomically."""
    tmp = temporary_path(path)
    try:
        with tmp.open("w", encoding="utf-8") as handle:
            np.savetxt(handle, values, fmt=list(fmt), delimiter=",", header=",".join(names),
                       comments="")
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
