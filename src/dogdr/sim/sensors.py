"""Inertial sensor errors: turn-on bias, bias random walk, white noise, clipping, quantisation.

For each axis, sampled at f_s = 1/Δt:

    y_k = Q(clip(x_k + b_k + σ w_k)),   b_k = b_0 + K sqrt(Δt) Σ_{i≤k} w'_i,

with w, w' ~ N(0, 1) independent, b_0 ~ N(0, B²) the turn-on bias, σ = N sqrt(f_s) the
per-sample white-noise deviation from the density N (Allan / Kalibr convention: N is the
Allan deviation at τ = 1 s and the one-sided PSD of the white part is 2 N²), K the bias
random walk density. clip is ± the full scale, Q rounds to the quantisation step; both
are optional. (b_0 holds at k = 0: the random walk starts from the turn-on bias.)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from dogdr.sim.config import SensorErrors

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class AxisErrors:
    """One sensor's error parameters (same units as its signal)."""

    bias_sigma: float
    noise_density: float
    bias_rw: float
    full_scale: float | None
    quantum: float | None


def gyro_errors(errors: SensorErrors) -> AxisErrors:
    """The gyroscope's parameters in rad/s units."""
    return AxisErrors(
        errors.gyr_bias_rps,
        errors.gyr_noise_density_rps_rthz,
        errors.gyr_bias_rw_rps_rts,
        errors.gyr_range_rps,
        errors.gyr_quantum_rps,
    )


def accel_errors(errors: SensorErrors) -> AxisErrors:
    """The accelerometer's parameters in m/s² units."""
    return AxisErrors(
        errors.acc_bias_mps2,
        errors.acc_noise_density_mps2_rthz,
        errors.acc_bias_rw_mps2_rts,
        errors.acc_range_mps2,
        errors.acc_quantum_mps2,
    )


def white_sigma(noise_density: float, rate_hz: float) -> float:
    """Per-sample standard deviation σ = N sqrt(f_s) of white noise with density N."""
    return noise_density * float(np.sqrt(rate_hz))


def bias_series(
    n: int, dt_s: float, bias_sigma: float, bias_rw: float, rng: np.random.Generator
) -> FloatArray:
    """b_k = b_0 + K sqrt(Δt) Σ_{1≤i≤k} w_i per axis, shape (n, 3)."""
    b0 = rng.normal(0.0, 1.0, size=3) * bias_sigma
    steps = rng.standard_normal((n, 3)) * (bias_rw * float(np.sqrt(dt_s)))
    steps[0] = 0.0
    return np.asarray(b0 + np.cumsum(steps, axis=0), dtype=np.float64)


def measure(
    clean: FloatArray, rate_hz: float, params: AxisErrors, rng: np.random.Generator
) -> tuple[FloatArray, FloatArray]:
    """Noisy readings of ``clean`` (n, 3) and the bias series used, both (n, 3)."""
    n = len(clean)
    bias = bias_series(n, 1.0 / rate_hz, params.bias_sigma, params.bias_rw, rng)
    noise = rng.standard_normal((n, 3)) * white_sigma(params.noise_density, rate_hz)
    reading = clean + bias + noise
    if params.full_scale is not None:
        reading = np.clip(reading, -params.full_scale, params.full_scale)
    if params.quantum is not None:
        reading = np.round(reading / params.quantum) * params.quantum
    return np.asarray(reading, dtype=np.float64), bias
