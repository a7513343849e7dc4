"""Units of input files: conversion to SI and checks of a declared unit against the data.

- A MEMS gyroscope's full scale is about ±2000 °/s ≈ 35 rad/s, so rates that stay above
  20 "rad/s" can only be deg/s (:func:`gyro_looks_like_deg_per_s`).
- An accelerometer at rest reads |f| ≈ g: about 9.8 in m/s², about 1 in g
  (:func:`acc_unit_from_magnitude`).
"""

from __future__ import annotations

from typing import Literal, get_args

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
GyroUnit = Literal["rad/s", "deg/s"]
AccUnit = Literal["m/s^2", "g"]
TimeUnit = Literal["s", "ms", "us", "ns", "index"]
GYRO_UNITS: tuple[str, ...] = get_args(GyroUnit)
ACC_UNITS: tuple[str, ...] = get_args(AccUnit)
TIME_UNITS: tuple[str, ...] = get_args(TimeUnit)

STANDARD_GRAVITY_MPS2 = 9.80665
DEG_PER_S_THRESHOLD = 20.0
"""|ω| above this many "rad/s" on a sustained share of samples means the values are deg/s."""
DEG_PER_S_SHARE = 0.005
"""The share of samples above the threshold that counts as sustained (0.5 %)."""

_SECONDS_PER_TIME_UNIT = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9}


def gyro_looks_like_deg_per_s(gyr: FloatArray) -> bool:
    """True when |ω| > 20 on at least 0.5 % of samples, or anywhere above 40 (> full scale)."""
    norm = np.linalg.norm(gyr, axis=1)
    if len(norm) == 0:
        return False
    sustained = np.mean(norm > DEG_PER_S_THRESHOLD) >= DEG_PER_S_SHARE
    return bool(sustained or norm.max() > 2 * DEG_PER_S_THRESHOLD)


def gyro_to_rps(gyr: FloatArray, unit: GyroUnit) -> FloatArray:
    """ω [rad/s] = ω [deg/s] · π/180, or unchanged for rad/s."""
    return np.deg2rad(gyr) if unit == "deg/s" else np.asarray(gyr, dtype=np.float64)


def acc_to_mps2(acc: FloatArray, unit: AccUnit) -> FloatArray:
    """f [m/s²] = f [g] · 9.80665, or unchanged for m/s²."""
    return acc * STANDARD_GRAVITY_MPS2 if unit == "g" else np.asarray(acc, dtype=np.float64)


def acc_unit_from_magnitude(acc: FloatArray) -> AccUnit | None:
    """The unit the median |f| points to: ≈1 → g, ≈9.8 → m/s², anything else → None."""
    median = float(np.median(np.linalg.norm(acc, axis=1)))
    if 0.5 <= median <= 2.0:
        return "g"
    if 5.0 <= median <= 20.0:
        return "m/s^2"
    return None


def time_to_s(values: FloatArray, unit: TimeUnit, rate_hz: float | None = None) -> FloatArray:
    """Time column to seconds: scaled for s/ms/us/ns; index / rate_hz for a sample index."""
    if unit == "index":
        if rate_hz is None or not rate_hz > 0:
            raise ValueError("a sample-index time column needs a positive rate_hz")
        return np.asarray(values, dtype=np.float64) / rate_hz
    return np.asarray(values, dtype=np.float64) * _SECONDS_PER_TIME_UNIT[unit]
