"""Estimators: every method is ``fit(train_recordings) -> self`` and ``estimate(rec) -> Track``.

Methods register under a name (``ins``, ``mb``) so the CLI and the evaluator treat all of
them alike: :func:`create` builds one by name, :func:`names` lists them.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Protocol, Self, runtime_checkable

from dogdr.data import Recording, Track
from dogdr.errors import DataError


@runtime_checkable
class Estimator(Protocol):
    """A dead-reckoning method. ``estimate`` never sees the recording's ground truth."""

    name: str

    def fit(self, train: Sequence[Recording]) -> Self:
        """Calibrate or train on recordings with ground truth; returns self."""
        ...

    def estimate(self, recording: Recording) -> Track:
        """The trajectory in local NED metres from the IMU alone, starting at (0, 0)."""
        ...


_REGISTRY: dict[str, Callable[[], Estimator]] = {}


def register(name: str, factory: Callable[[], Estimator]) -> None:
    _REGISTRY[name] = factory


def names() -> list[str]:
    _load_builtin()
    return sorted(_REGISTRY)


def create(name: str) -> Estimator:
    """A new estimator of method ``name`` with its default settings."""
    _load_builtin()
    if name not in _REGISTRY:
        raise DataError(f"unknown method {name!r}: one of {sorted(_REGISTRY)}", field="method")
    return _REGISTRY[name]()


def _load_builtin() -> None:
    from dogdr.methods import ins, mb  # noqa: F401  (importing registers them)
