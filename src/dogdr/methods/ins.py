"""Strapdown INS baseline (the paper's, Earth rate neglected), in NED.

    ṗ = v,   v̇ = T_ns f_s + g_n,   Ṫ_ns = T_ns Ω(ω_s),   g_n = [0, 0, g]

Initialised by the stationary calibration (:mod:`dogdr.calib`): biases removed, roll and
pitch from gravity, yaw 0, at rest. Discretised per sample k with Δt = t_k − t_{k−1}:

    q̇ = ½ q ⊗ [0, ω]: one RK4 step from q_{k−1} to q_k with ω_{k−1}, ω_{k−½}, ω_k,
        ω_{k−½} = (−ω_{k−2} + 9 ω_{k−1} + 9 ω_k − ω_{k+1}) / 16   (cubic interpolation)
    v_k = v_{k−1} + (½ (T_{k−1} f_{k−1} + T_k f_k) + g_n) Δt       (trapezoid)
    p_k = p_{k−1} + ½ (v_{k−1} + v_k) Δt

The attitude step is fourth order because a dog's gait swings the rates by several rad/s
at a few Hz: at 125 Hz a first-order (rotation-vector) update leaves ~0.2° of attitude
error per minute on noise-free simulated data, and 0.2° of tilt alone integrates to ~60 m.
RK4 with the interpolated mid-interval rate brings it to ~0.001°.

A MEMS IMU makes this drift by kilometres within a minute (the paper's point); with
noise-free data it follows the truth closely. Compiled with numba.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Self, cast

import numba
import numpy as np
from numpy.typing import NDArray

from dogdr.calib import CalibrationSettings, calibrate
from dogdr.data import ImuData, Recording, Track
from dogdr.methods import register, require_imu
from dogdr.quality import warn_if_saturated

FloatArray = NDArray[np.float64]
STANDARD_GRAVITY_MPS2 = 9.80665


def _rotate_py(q: FloatArray, v0: float, v1: float, v2: float, out: FloatArray) -> None:
    """out = R(q) v for a unit quaternion q = [w, x, y, z]."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    out[0] = (1 - 2 * (y * y + z * z)) * v0 + 2 * (x * y - w * z) * v1 + 2 * (x * z + w * y) * v2
    out[1] = 2 * (x * y + w * z) * v0 + (1 - 2 * (x * x + z * z)) * v1 + 2 * (y * z - w * x) * v2
    out[2] = 2 * (x * z - w * y) * v0 + 2 * (y * z + w * x) * v1 + (1 - 2 * (x * x + y * y)) * v2


def _quat_rate_py(q: FloatArray, wx: float, wy: float, wz: float, out: FloatArray) -> None:
    """out = q̇ = ½ q ⊗ [0, ω]."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    out[0] = 0.5 * (-x * wx - y * wy - z * wz)
    out[1] = 0.5 * (w * wx + y * wz - z * wy)
    out[2] = 0.5 * (w * wy - x * wz + z * wx)
    out[3] = 0.5 * (w * wz + x * wy - y * wx)


def _rk4_attitude_py(
    q: FloatArray, w0: FloatArray, wm: FloatArray, w1: FloatArray, dt: float,
    k1: FloatArray, k2: FloatArray, k3: FloatArray, k4: FloatArray, tmp: FloatArray,
) -> None:
    """q ← normalise(RK4 step of q̇ = ½ q ⊗ [0, ω] with ω(0) = w0, ω(½) = wm, ω(1) = w1)."""
    _quat_rate(q, w0[0], w0[1], w0[2], k1)
    tmp[:] = q + 0.5 * dt * k1
    _quat_rate(tmp, wm[0], wm[1], wm[2], k2)
    tmp[:] = q + 0.5 * dt * k2
    _quat_rate(tmp, wm[0], wm[1], wm[2], k3)
    tmp[:] = q + dt * k3
    _quat_rate(tmp, w1[0], w1[1], w1[2], k4)
    q += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    q /= math.sqrt(q[0] ** 2 + q[1] ** 2 + q[2] ** 2 + q[3] ** 2)


def _strapdown_py(
    t: FloatArray, gyr: FloatArray, gyr_mid: FloatArray, acc: FloatArray, q0: FloatArray,
    g: float,
) -> FloatArray:
    n = t.shape[0]
    pos = np.zeros((n, 3))
    q = q0.copy()
    vel = np.zeros(3)
    f_prev = np.empty(3)
    f_now = np.empty(3)
    k1, k2, k3, k4, tmp = np.empty(4), np.empty(4), np.empty(4), np.empty(4), np.empty(4)
    _rotate(q, acc[0, 0], acc[0, 1], acc[0, 2], f_prev)
    for k in range(1, n):
        dt = t[k] - t[k - 1]
        _rk4_attitude(q, gyr[k - 1], gyr_mid[k - 1], gyr[k], dt, k1, k2, k3, k4, tmp)
        _rotate(q, acc[k, 0], acc[k, 1], acc[k, 2], f_now)
        for i in range(3):
            v_new = vel[i] + (0.5 * (f_prev[i] + f_now[i]) + (g if i == 2 else 0.0)) * dt
            pos[k, i] = pos[k - 1, i] + 0.5 * (vel[i] + v_new) * dt
            vel[i] = v_new
            f_prev[i] = f_now[i]
    return pos


def mid_interval_rates(gyr_rps: FloatArray) -> FloatArray:
    """ω_{k−½} = (−ω_{k−2} + 9 ω_{k−1} + 9 ω_k − ω_{k+1}) / 16 for each interval, (N − 1, 3).

    Cubic interpolation through four neighbours, the ends repeated at the edges.
    """
    padded = np.vstack([gyr_rps[:1], gyr_rps, gyr_rps[-1:]])
    return np.asarray(
        (-padded[:-3] + 9.0 * padded[1:-2] + 9.0 * padded[2:-1] - padded[3:]) / 16.0
    )


_rotate = cast(Any, numba.njit(cache=True, nogil=True)(_rotate_py))
_quat_rate = cast(Any, numba.njit(cache=True, nogil=True)(_quat_rate_py))
_rk4_attitude = cast(Any, numba.njit(cache=True, nogil=True)(_rk4_attitude_py))
_strapdown = cast(Any, numba.njit(cache=True, nogil=True)(_strapdown_py))


def strapdown_positions_m(
    t_s: FloatArray,
    gyr_rps: FloatArray,
    acc_mps2: FloatArray,
    q0_ns_wxyz: FloatArray,
    gravity_mps2: float = STANDARD_GRAVITY_MPS2,
) -> FloatArray:
    """NED positions (N, 3) from rest at the origin, by the module docstring's equations."""
    gyr = np.ascontiguousarray(gyr_rps, dtype=np.float64)
    return cast(
        FloatArray,
        _strapdown(
            np.ascontiguousarray(t_s, dtype=np.float64),
            gyr,
            np.ascontiguousarray(mid_interval_rates(gyr)),
            np.ascontiguousarray(acc_mps2, dtype=np.float64),
            np.asarray(q0_ns_wxyz, dtype=np.float64) / np.linalg.norm(q0_ns_wxyz),
            float(gravity_mps2),
        ),
    )


@dataclass(frozen=True)
class InsSettings:
    """Settings of the strapdown baseline: the calibration and the gravity magnitude (m/s²)."""

    calibration: CalibrationSettings = field(default_factory=CalibrationSettings)
    gravity_mps2: float = STANDARD_GRAVITY_MPS2


class InsEstimator:
    """Strapdown INS as an estimator; ``fit`` has nothing to learn."""

    def __init__(self, settings: InsSettings | None = None) -> None:
        self.settings = settings or InsSettings()
        self.name = "ins"

    def fit(self, train: Sequence[Recording]) -> Self:
        return self

    def estimate(self, recording: Recording) -> Track:
        return ins_track(require_imu(recording), self.settings)


def ins_track(imu: ImuData, settings: InsSettings) -> Track:
    warn_if_saturated(imu)
    calibration = calibrate(imu, settings.calibration)
    corrected = calibration.corrected(imu)
    pos = strapdown_positions_m(
        corrected.t_s,
        corrected.gyr_rps,
        corrected.acc_mps2,
        calibration.quat_ns_wxyz,
        settings.gravity_mps2,
    )
    return Track(t_s=imu.t_s, pos_m=pos, source=f"ins({imu.source})")


register("ins", InsEstimator)
