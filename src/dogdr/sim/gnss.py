"""GNSS fixes: true trunk positions at the fix times plus white and Gauss–Markov noise.

Per axis, at fix interval Δt:

    e_k = x_k + σ_w w_k,   x_k = φ x_{k−1} + σ_gm sqrt(1 − φ²) w'_k,   φ = exp(−Δt/τ),

with x_0 ~ N(0, σ_gm²) so the correlated part is stationary (standard deviation σ_gm,
autocorrelation φ^{|lag|}). The down axis uses both σ scaled by the vertical factor.
The antenna is taken at the IMU (no lever arm).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray
from scipy.signal import lfilter

from dogdr.data import Recording
from dogdr.geo import ned_to_lla
from dogdr.sim.config import GnssParams

FloatArray = NDArray[np.float64]


def gauss_markov(
    n: int, dt_s: float, sigma: float, tau_s: float, rng: np.random.Generator
) -> FloatArray:
    """A stationary first-order Gauss–Markov sequence, x_k = φ x_{k−1} + σ sqrt(1−φ²) w_k."""
    phi = math.exp(-dt_s / tau_s)
    drive = rng.standard_normal(n) * (sigma * math.sqrt(1.0 - phi * phi))
    drive[0] = rng.standard_normal() * sigma
    return np.asarray(lfilter([1.0], [1.0, -phi], drive), dtype=np.float64)


def gnss_noise_m(
    n: int, dt_s: float, params: GnssParams, rng: np.random.Generator
) -> FloatArray:
    """Position errors (north, east, down) in metres, shape (n, 3)."""
    scale = np.array([1.0, 1.0, params.vertical_factor])
    columns = [
        gauss_markov(n, dt_s, params.gm_sigma_m * s, params.gm_tau_s, rng)
        + rng.standard_normal(n) * (params.white_sigma_m * s)
        for s in scale
    ]
    return np.column_stack(columns)


def fix_times_s(duration_s: float, rate_hz: float) -> FloatArray:
    """Fix times k / rate for 0 ≤ k / rate < duration_s."""
    count = math.floor(duration_s * rate_hz - 1e-9) + 1
    return np.arange(count, dtype=np.float64) / rate_hz


def gnss_lla(recording: Recording) -> FloatArray:
    """The recording's GNSS fixes as (lat_deg, lon_deg, alt_m), shape (N, 3).

    Raises ValueError when the recording has no GNSS track or no geodetic origin.
    """
    if recording.gnss is None or recording.meta.origin_lla is None:
        raise ValueError(f"recording {recording.name!r} has no GNSS fixes or no origin_lla")
    return ned_to_lla(recording.gnss.pos_m, recording.meta.origin_lla)
