"""Estimators: every method is ``fit(train_recordings) -> self`` and ``estimate(rec) -> Track``.

Methods register under a name (``ins``, ``mb``) so the CLI and the evaluator treat all of
them alike: :func:`create` builds one by name, :func:`names` lists them.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Sequence
from typing import Protocol, Self, runtime_checkable

from dogdr.data import ImuData, Recording, Track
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


def require_imu(recording: Recording) -> ImuData:
    """The recording's IMU samples; a DataError naming the recording when it has none."""
    if recording.imu is None:
        raise DataError("the recording has no IMU samples", source=recording.meta.source)
    return recording.imu


_REGISTRY: dict[str, Callable[[], Estimator]] = {}
_BUILTIN_MODULES = {
    "ins": "dogdr.methods.ins",
    "mb": "dogdr.methods.mb",
    "mb-authors": "dogdr.methods.mb",
    "dl1": "dogdr.methods.dl",
    "dl2": "dogdr.methods.dl",
}
"""Where the built-in methods live; imported on first use (the neural ones need torch)."""


def register(name: str, factory: Callable[[], Estimator]) -> None:
    _REGISTRY[name] = factory


def names() -> list[str]:
    return sorted(set(_REGISTRY) | set(_BUILTIN_MODULES))


def create(name: str) -> Estimator:
    """A new estimator of method ``name`` with its default settings."""
    if name not in _REGISTRY and name in _BUILTIN_MODULES:
        importlib.import_module(_BUILTIN_MODULES[name])
    if name not in _REGISTRY:
        raise DataError(f"unknown method {name!r}: one of {names()}", field="method")
    return _REGISTRY[name]()
