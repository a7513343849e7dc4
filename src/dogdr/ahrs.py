"""Madgwick's IMU-only attitude filter: a batch function and a streaming object.

The classic gradient-descent filter (Madgwick 2010) without magnetometer, in its usual
frame: the earth frame has z up, so a still accelerometer reads â = [0, 0, 1] there (the
DogMotion sensor's z axis points up at rest). With q = [w, x, y, z] the sensor-to-earth
orientation, one update with a gyro sample ω (rad/s) and an accelerometer sample a is

    q̇_ω = ½ q ⊗ [0, ω]                                     (gyro propagation)
    F(q) = [2(xz − wy) − âx, 2(wx + yz) − ây, 2(½ − x² − y²) − âz],  â = a/‖a‖
    ∇F = Jᵀ F,  J = [[−2y, 2z, −2w, 2x], [2x, 2w, 2z, 2y], [0, −4x, −4y, 0]]
    q̇ = q̇_ω − β ∇F/‖∇F‖                                   (gradient correction)
    q ← (q + q̇ Δt) / ‖q + q̇ Δt‖                             (first-order integration)

which is what ``ahrs.filters.Madgwick.updateIMU`` computes (tested to 1e-6). Sample k
propagates q_{k−1} to q_k with Δt = t_k − t_{k−1}; q_0 is the initial orientation.

Yaw from the quaternion, as in the paper: ψ_up = atan2(2(wz + xy), 1 − 2(y² + z²)),
counter-clockwise about the earth's up axis. dogdr's heading is clockwise from north
(NED), so :func:`heading_ned_rad` returns −ψ_up. The kernel is compiled with numba: one
sample costs tens of nanoseconds, and :class:`Madgwick` calls the same kernel per sample,
so streaming and batch give identical numbers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, cast

import numba
import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
DEFAULT_BETA = 0.033
"""ahrs' default IMU gain; Madgwick's rule β = √(3/4)·ω_err gives it for ω_err ≈ 2 °/s."""


def _madgwick_step_py(
    q: FloatArray, gx: float, gy: float, gz: float, ax: float, ay: float, az: float,
    beta: float, dt: float,
) -> None:
    """One Madgwick update of the unit quaternion q = [w, x, y, z] in place.

    The module docstring's equations; q must be normalised on entry (every update leaves it
    so, and both entry points normalise q0).
    """
    w, x, y, z = q[0], q[1], q[2], q[3]
    dw = 0.5 * (-x * gx - y * gy - z * gz)
    dx = 0.5 * (w * gx + y * gz - z * gy)
    dy = 0.5 * (w * gy - x * gz + z * gx)
    dz = 0.5 * (w * gz + x * gy - y * gx)
    an2 = ax * ax + ay * ay + az * az
    if an2 > 0.0:
        inv = 1.0 / math.sqrt(an2)
        ax, ay, az = ax * inv, ay * inv, az * inv
        f0 = 2.0 * (x * z - w * y) - ax
        f1 = 2.0 * (w * x + y * z) - ay
        f2 = 2.0 * (0.5 - x * x - y * y) - az
        if f0 * f0 + f1 * f1 + f2 * f2 > 0.0:
            g0 = -2.0 * y * f0 + 2.0 * x * f1
            g1 = 2.0 * z * f0 + 2.0 * w * f1 - 4.0 * x * f2
            g2 = -2.0 * w * f0 + 2.0 * z * f1 - 4.0 * y * f2
            g3 = 2.0 * x * f0 + 2.0 * y * f1
            gn2 = g0 * g0 + g1 * g1 + g2 * g2 + g3 * g3
            if gn2 > 0.0:
                inv = beta / math.sqrt(gn2)
                dw -= g0 * inv
                dx -= g1 * inv
                dy -= g2 * inv
                dz -= g3 * inv
    w, x, y, z = w + dw * dt, x + dx * dt, y + dy * dt, z + dz * dt
    inv = 1.0 / math.sqrt(w * w + x * x + y * y + z * z)
    q[0], q[1], q[2], q[3] = w * inv, x * inv, y * inv, z * inv


def _madgwick_batch_py(
    gyr: FloatArray, acc: FloatArray, dt: FloatArray, q0: FloatArray, beta: float
) -> FloatArray:
    out = np.empty((gyr.shape[0], 4))
    q = q0.copy()
    out[0] = q
    for k in range(1, gyr.shape[0]):
        _madgwick_step(
            q, gyr[k, 0], gyr[k, 1], gyr[k, 2], acc[k, 0], acc[k, 1], acc[k, 2], beta, dt[k]
        )
        out[k] = q
    return out


def _yaw_up_py(q: FloatArray) -> float:
    w, x, y, z = q[0], q[1], q[2], q[3]
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def _madgwick_heading_py(
    gyr: FloatArray, acc: FloatArray, dt: FloatArray, q0: FloatArray, beta: float,
    at: NDArray[np.intp],
) -> FloatArray:
    """The same filter, keeping only the NED heading −ψ_up at the increasing indices ``at``."""
    out = np.empty(at.shape[0])
    q = q0.copy()
    j = 0
    while j < at.shape[0] and at[j] == 0:
        out[j] = -_yaw_up(q)
        j += 1
    for k in range(1, gyr.shape[0]):
        if j == at.shape[0]:
            break
        _madgwick_step(
            q, gyr[k, 0], gyr[k, 1], gyr[k, 2], acc[k, 0], acc[k, 1], acc[k, 2], beta, dt[k]
        )
        while j < at.shape[0] and at[j] == k:
            out[j] = -_yaw_up(q)
            j += 1
    return out


_madgwick_step = cast(Any, numba.njit(cache=True, nogil=True)(_madgwick_step_py))
_madgwick_batch = cast(Any, numba.njit(cache=True, nogil=True)(_madgwick_batch_py))
_yaw_up = cast(Any, numba.njit(cache=True, nogil=True)(_yaw_up_py))
_madgwick_heading = cast(Any, numba.njit(cache=True, nogil=True)(_madgwick_heading_py))


def _time_steps_s(t_s: FloatArray) -> FloatArray:
    """Δt_k = t_k − t_{k−1}, with Δt_0 = 0 (sample 0 is the initial state)."""
    return np.concatenate([[0.0], np.diff(t_s)])


def madgwick(
    t_s: FloatArray,
    gyr_rps: FloatArray,
    acc_mps2: FloatArray,
    q0_wxyz: FloatArray,
    beta: float = DEFAULT_BETA,
) -> FloatArray:
    """Madgwick orientations (sensor to z-up earth frame) at every sample, (N, 4) [w,x,y,z].

    Row 0 is ``q0_wxyz`` (normalised); row k applies sample k over t_k − t_{k−1}.
    """
    q0 = np.asarray(q0_wxyz, dtype=np.float64)
    q0 = q0 / np.linalg.norm(q0)
    gyr = np.ascontiguousarray(gyr_rps, dtype=np.float64)
    acc = np.ascontiguousarray(acc_mps2, dtype=np.float64)
    return cast(FloatArray, _madgwick_batch(gyr, acc, _time_steps_s(t_s), q0, float(beta)))


def madgwick_heading_rad(
    t_s: FloatArray,
    gyr_rps: FloatArray,
    acc_mps2: FloatArray,
    q0_wxyz: FloatArray,
    beta: float = DEFAULT_BETA,
    at: NDArray[np.intp] | None = None,
) -> FloatArray:
    """NED heading (rad, wrapped to (−π, π]) of :func:`madgwick`'s orientations, in one pass.

    Only at the sample indices ``at`` (sorted) when given, else at every sample; equal to
    ``heading_ned_rad(madgwick(...))[at]`` without the (N, 4) array, and the filter stops
    after the last index.
    """
    q0 = np.asarray(q0_wxyz, dtype=np.float64)
    q0 = q0 / np.linalg.norm(q0)
    gyr = np.ascontiguousarray(gyr_rps, dtype=np.float64)
    acc = np.ascontiguousarray(acc_mps2, dtype=np.float64)
    index = np.arange(len(gyr), dtype=np.intp) if at is None else np.asarray(at, dtype=np.intp)
    if len(index) > 1 and np.any(np.diff(index) < 0):
        raise ValueError("indices must be sorted")
    return cast(
        FloatArray, _madgwick_heading(gyr, acc, _time_steps_s(t_s), q0, float(beta), index)
    )


@dataclass(frozen=True)
class MadgwickSettings:
    """Settings of the filter: the gradient gain β (rad/s)."""

    beta: float = DEFAULT_BETA


class Madgwick:
    """Streaming Madgwick filter: ``update(gyr_rps, acc_mps2, dt_s)`` per sample.

    The state is ``quaternion_wxyz`` (sensor to z-up earth frame). Results equal
    :func:`madgwick` on the same samples.
    """

    def __init__(
        self,
        settings: MadgwickSettings | None = None,
        q0_wxyz: FloatArray | None = None,
    ) -> None:
        self.settings = settings or MadgwickSettings()
        q0 = np.array([1.0, 0.0, 0.0, 0.0]) if q0_wxyz is None else np.asarray(q0_wxyz, float)
        self._q: FloatArray = np.asarray(q0 / np.linalg.norm(q0), dtype=np.float64)

    @property
    def quaternion_wxyz(self) -> FloatArray:
        return self._q.copy()

    @property
    def heading_rad(self) -> float:
        """Heading from north towards east (NED) of the sensor's x axis."""
        return float(heading_ned_rad(self._q[None, :])[0])

    def update(self, gyr_rps: FloatArray, acc_mps2: FloatArray, dt_s: float) -> FloatArray:
        """Apply one sample over ``dt_s`` seconds; returns the new quaternion [w, x, y, z]."""
        g = np.asarray(gyr_rps, dtype=np.float64)
        a = np.asarray(acc_mps2, dtype=np.float64)
        _madgwick_step(self._q, g[0], g[1], g[2], a[0], a[1], a[2], self.settings.beta, dt_s)
        return self._q.copy()


def yaw_up_rad(q_wxyz: FloatArray) -> FloatArray:
    """ψ_up = atan2(2(wz + xy), 1 − 2(y² + z²)): yaw counter-clockwise about the up axis."""
    w, x, y, z = q_wxyz[:, 0], q_wxyz[:, 1], q_wxyz[:, 2], q_wxyz[:, 3]
    return np.asarray(
        np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)), dtype=np.float64
    )


def heading_ned_rad(q_wxyz: FloatArray) -> FloatArray:
    """Heading clockwise from north, ψ = −ψ_up, for a z-up earth-frame quaternion."""
    return np.negative(yaw_up_rad(q_wxyz))


def ned_to_up_quat(q_ns_wxyz: FloatArray) -> FloatArray:
    """A sensor-to-NED orientation as sensor-to-NWU (x north, y west, z up).

    NWU = R_x(π) NED, so q_us = [0, 1, 0, 0] ⊗ q_ns = [−x, w, −z, y] for q_ns = [w, x, y, z].
    """
    w, x, y, z = q_ns_wxyz
    return np.array([-x, w, -z, y])
