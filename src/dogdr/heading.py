"""Heading sources for step-based dead reckoning, all in NED (clockwise from north).

- ``madgwick`` (default): :func:`dogdr.ahrs.madgwick` started from the calibrated roll and
  pitch; the heading of the sensor's x axis from the quaternion.
- ``gyro_z``: what the authors' code does, integrating the z gyro alone:
  ψ_k = ψ_{k−1} − s ω_z,k Δt_k with s = sign(f̄_z) (+1 for the DogMotion sensor, whose z axis
  points up: a left turn is a positive z rate and a decreasing NED heading).
- ``imufusion``: the AHRS of the ``imufusion`` package (optional extra
  ``pip install 'dogdr[imufusion]'``), NWU convention, no magnetometer, its recommended
  gain 0.5 and 10° acceleration rejection, started from the calibrated attitude with its
  start-up ramp skipped (the ramp would otherwise re-level it from the first samples).

Every source starts at ψ = 0 at the first sample (the evaluator aligns the start heading,
DESIGN.md §4) and works on bias-corrected samples (:class:`dogdr.calib.Calibration`).
"""

from __future__ import annotations

from typing import Literal, get_args

import numpy as np
from numpy.typing import NDArray

from dogdr.ahrs import DEFAULT_BETA, heading_ned_rad, madgwick_heading_rad, ned_to_up_quat
from dogdr.calib import Calibration
from dogdr.data import ImuData
from dogdr.errors import DataError

FloatArray = NDArray[np.float64]
HeadingSource = Literal["madgwick", "gyro_z", "imufusion"]
HEADING_SOURCES: tuple[str, ...] = get_args(HeadingSource)
IMUFUSION_GAIN = 0.5
"""imufusion's default gain."""
IMUFUSION_GYRO_RANGE_DPS = 2000.0
IMUFUSION_ACC_REJECTION_DEG = 10.0
"""imufusion's recommended settings (its README): ±2000 °/s, 10° acceleration rejection."""


def heading_madgwick(
    imu: ImuData, calibration: Calibration, beta: float = DEFAULT_BETA
) -> FloatArray:
    """NED heading at every sample from Madgwick's filter (rad, unwrapped, starts at 0)."""
    q0 = ned_to_up_quat(calibration.quat_ns_wxyz)
    psi = madgwick_heading_rad(imu.t_s, imu.gyr_rps, imu.acc_mps2, q0, beta)
    return _from_zero(np.unwrap(psi))


def heading_gyro_z(imu: ImuData, calibration: Calibration) -> FloatArray:
    """ψ_k = −s Σ_{j≤k} ω_z,j Δt_j with s = sign(f̄_z): the authors' z-gyro integration."""
    sign = 1.0 if calibration.mean_specific_force_mps2[2] >= 0 else -1.0
    dt = np.concatenate([[0.0], np.diff(imu.t_s)])
    return -sign * np.cumsum(imu.gyr_rps[:, 2] * dt)


def heading_imufusion(
    imu: ImuData, calibration: Calibration, gain: float = IMUFUSION_GAIN
) -> FloatArray:
    """NED heading from imufusion's AHRS (NWU, IMU only), one ``update`` per sample."""
    try:
        import imufusion
    except ImportError as exc:
        raise DataError(
            "the imufusion heading source needs the optional package: "
            "pip install 'dogdr[imufusion]'",
            field="heading",
        ) from exc
    ahrs = imufusion.Ahrs()
    settings = imufusion.AhrsSettings()
    settings.convention = imufusion.CONVENTION_NWU
    settings.gain = gain
    settings.gyroscope_range = IMUFUSION_GYRO_RANGE_DPS
    settings.acceleration_rejection = IMUFUSION_ACC_REJECTION_DEG
    settings.sample_rate = round(imu.rate_hz)
    ahrs.set_settings(settings)
    ahrs.set_quaternion(ned_to_up_quat(calibration.quat_ns_wxyz))
    ahrs.skip_startup()  # the calibrated attitude replaces imufusion's start-up ramp
    gyr_dps = np.rad2deg(imu.gyr_rps)
    acc_g = imu.acc_mps2 / np.linalg.norm(calibration.mean_specific_force_mps2)
    dt = np.concatenate([[1.0 / imu.rate_hz], np.diff(imu.t_s)])
    quats = np.empty((imu.n_samples, 4))
    for k in range(imu.n_samples):
        ahrs.set_sample_period(float(dt[k]))
        ahrs.update_no_magnetometer(gyr_dps[k], acc_g[k])
        quats[k] = ahrs.get_quaternion()
    return _from_zero(np.unwrap(heading_ned_rad(quats)))


def heading(
    imu: ImuData, calibration: Calibration, source: HeadingSource, beta: float = DEFAULT_BETA
) -> FloatArray:
    """NED heading at every sample of the bias-corrected ``imu`` from ``source``."""
    if source == "madgwick":
        return heading_madgwick(imu, calibration, beta)
    if source == "gyro_z":
        return heading_gyro_z(imu, calibration)
    if source == "imufusion":
        return heading_imufusion(imu, calibration)
    raise DataError(f"unknown heading source {source!r}: one of {HEADING_SOURCES}", field="heading")


def heading_at(
    imu: ImuData,
    calibration: Calibration,
    source: HeadingSource,
    at: NDArray[np.intp],
    beta: float = DEFAULT_BETA,
) -> FloatArray:
    """The heading of :func:`heading` at the sorted sample indices ``at`` only (rad).

    Madgwick's filter then runs to the last index and evaluates the heading there alone
    (the step-based methods need it only at the steps); angles may differ from
    :func:`heading` by multiples of 2π.
    """
    if source != "madgwick":
        return heading(imu, calibration, source, beta)[at]
    q0 = ned_to_up_quat(calibration.quat_ns_wxyz)
    points = np.concatenate([[0], at]).astype(np.intp)
    psi = madgwick_heading_rad(imu.t_s, imu.gyr_rps, imu.acc_mps2, q0, beta, points)
    return np.asarray(psi[1:] - psi[0])


def _from_zero(psi_rad: FloatArray) -> FloatArray:
    return np.asarray(psi_rad - psi_rad[0])
