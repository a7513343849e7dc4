"""Stationary calibration: gyro bias, the observable accelerometer bias, initial attitude.

The paper assumes the first 250 samples (2 s at 125 Hz) are static; dogdr's default window
is those 2 s at any rate (:class:`CalibrationSettings`). Over that window:

- gyro bias b_ω = mean(ω): a still sensor measures only its bias (Earth rate, 15 °/h,
  is neglected like in the paper);
- initial roll and pitch from the mean specific force f̄ (:func:`roll_pitch_from_gravity`);
  yaw is unobservable without a magnetometer and starts at 0;
- accelerometer bias: a still accelerometer reads R_sn (−g_n) + b_a, and with a single
  attitude only the component of b_a along gravity can be told apart from gravity itself:
  b_a = (|f̄| − g) f̄/|f̄| (:func:`observable_acc_bias_mps2`). The horizontal components are
  confounded with a tilt of the initial attitude and are left at 0 (that tilt is then
  absorbed by roll/pitch).

A start that is not still is detected by the variance test :func:`is_stationary`
(std(|f|) and the gyro's std over the window). Real logs do start moving: folder traj9's
first 2 s have |f| std 2.4 m/s², and its mean z rate (59 °/s), taken as a bias, would
spin the heading by 4000° over the walk. The fallback, logged as a warning:

1. the quietest window of the same length anywhere in the recording (smallest |f| std),
   if it passes the variance test: a MEMS gyro's bias is nearly constant over a few
   minutes, so a still moment later in the walk measures it as well;
2. otherwise a zero gyro bias: a MEMS turn-on bias (the paper's 7200 °/h = 2 °/s) is far
   smaller than the mean rate of a moving dog, so zero is the safer estimate.

Roll and pitch always come from the first window, where the attitude is needed: over 2 s
of walking the dynamic accelerations mostly average out and f̄ still points up.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from dogdr.data import ImuData
from dogdr.errors import DataError

logger = logging.getLogger("dogdr")

FloatArray = NDArray[np.float64]
STANDARD_GRAVITY_MPS2 = 9.80665
DEFAULT_WINDOW_S = 2.0
DEFAULT_ACC_STD_MAX_MPS2 = 0.3
DEFAULT_GYR_STD_MAX_RPS = 0.5
BiasSource = Literal["start", "quietest", "zero"]


@dataclass(frozen=True)
class StationaryTest:
    """Thresholds of the variance test, with units in the names.

    The thresholds sit well above a still MEMS unit's noise (a few mm/s², a few mrad/s)
    and below a walking dog's motion (|f| std of several m/s²); a dog standing on its own
    feet breathes and shifts, hence the margin.
    """

    acc_std_max_mps2: float = DEFAULT_ACC_STD_MAX_MPS2
    gyr_std_max_rps: float = DEFAULT_GYR_STD_MAX_RPS


@dataclass(frozen=True)
class CalibrationSettings:
    """The calibration window, in seconds (``window_s``) or samples (``window_samples``).

    The default, 2 s, is the paper's 250 samples at the dog's 125 Hz, and stays 2 s at the
    robot's 100 or 400 Hz (the simulator starts with 2 s of rest for both). A given
    ``window_samples`` wins over ``window_s``.
    """

    window_s: float = DEFAULT_WINDOW_S
    window_samples: int | None = None
    test: StationaryTest = StationaryTest()
    gravity_mps2: float = STANDARD_GRAVITY_MPS2

    def samples_for(self, imu: ImuData) -> int:
        if self.window_samples is not None:
            return self.window_samples
        return max(2, round(self.window_s * imu.rate_hz))


@dataclass(frozen=True)
class Calibration:
    """What the stationary calibration found.

    Attributes:
        gyr_bias_rps: gyro bias in rad/s, (3,).
        acc_bias_mps2: the observable accelerometer bias (along gravity) in m/s², (3,).
        roll_rad, pitch_rad: initial attitude (NED, ZYX Euler angles of sensor to NED).
        mean_specific_force_mps2: f̄ over the first window, sensor frame, (3,).
        start_is_stationary: whether the first window passed the variance test.
        bias_source: where the gyro bias came from: "start", "quietest" or "zero".
        bias_window: (first, last + 1) sample indices of the window the bias came from.
    """

    gyr_bias_rps: FloatArray
    acc_bias_mps2: FloatArray
    roll_rad: float
    pitch_rad: float
    mean_specific_force_mps2: FloatArray
    start_is_stationary: bool
    bias_source: BiasSource
    bias_window: tuple[int, int]

    @property
    def quat_ns_wxyz(self) -> FloatArray:
        """Initial sensor-to-NED orientation (yaw 0), scalar first."""
        return quat_from_roll_pitch(self.roll_rad, self.pitch_rad)

    def corrected(self, imu: ImuData) -> ImuData:
        """The IMU with both biases removed: ω − b_ω, f − b_a."""
        return imu.offset(self.acc_bias_mps2, self.gyr_bias_rps)


def roll_pitch_from_gravity(mean_f_mps2: FloatArray) -> tuple[float, float]:
    """Roll and pitch from a still sensor's specific force (NED, ZYX Euler).

    A still sensor reads f = R_sn [0, 0, −g], i.e. f = g [sin θ, −sin φ cos θ, −cos φ cos θ],
    so φ = atan2(−f_y, −f_z) and θ = atan2(f_x, sqrt(f_y² + f_z²)).
    """
    fx, fy, fz = (float(v) for v in mean_f_mps2)
    return float(np.arctan2(-fy, -fz)), float(np.arctan2(fx, np.hypot(fy, fz)))


def quat_from_roll_pitch(roll_rad: float, pitch_rad: float, yaw_rad: float = 0.0) -> FloatArray:
    """q_ns = R_z(ψ) R_y(θ) R_x(φ) as a scalar-first quaternion [w, x, y, z]."""
    xyzw = Rotation.from_euler("ZYX", [yaw_rad, pitch_rad, roll_rad]).as_quat()
    return np.array([xyzw[3], xyzw[0], xyzw[1], xyzw[2]])


def observable_acc_bias_mps2(mean_f_mps2: FloatArray, gravity_mps2: float) -> FloatArray:
    """b_a = (|f̄| − g) f̄/|f̄|: the part of the accelerometer bias along gravity."""
    norm = float(np.linalg.norm(mean_f_mps2))
    return np.asarray((norm - gravity_mps2) * mean_f_mps2 / norm, dtype=np.float64)


def window_is_stationary(acc_mps2: FloatArray, gyr_rps: FloatArray, test: StationaryTest) -> bool:
    """std(|f|) < acc_std_max and ||std(ω)|| < gyr_std_max over the given samples."""
    acc_std = np.std(np.linalg.norm(acc_mps2, axis=1))
    gyr_std = np.linalg.norm(np.std(gyr_rps, axis=0))
    return bool(acc_std < test.acc_std_max_mps2 and gyr_std < test.gyr_std_max_rps)


def is_stationary(
    imu: ImuData, settings: CalibrationSettings | None = None
) -> bool:
    """Whether the first calibration window of ``imu`` passes the variance test."""
    settings = settings or CalibrationSettings()
    n = min(settings.samples_for(imu), imu.n_samples)
    return window_is_stationary(imu.acc_mps2[:n], imu.gyr_rps[:n], settings.test)


def quietest_window(acc_mps2: FloatArray, n: int) -> int:
    """Start index of the n-sample window with the smallest std of |f| (cumulative sums)."""
    norm = np.linalg.norm(acc_mps2, axis=1)
    csum = np.concatenate([[0.0], np.cumsum(norm)])
    csum2 = np.concatenate([[0.0], np.cumsum(norm * norm)])
    mean = (csum[n:] - csum[:-n]) / n
    var = (csum2[n:] - csum2[:-n]) / n - mean * mean
    return int(np.argmin(var))


def calibrate(imu: ImuData, settings: CalibrationSettings | None = None) -> Calibration:
    """Stationary calibration of ``imu`` (module docstring).

    Raises DataError when the recording is shorter than the calibration window.
    """
    settings = settings or CalibrationSettings()
    n = settings.samples_for(imu)
    if imu.n_samples < n:
        raise DataError(
            f"{imu.n_samples} samples, shorter than the {n}-sample calibration window",
            source=imu.source,
            field="imu",
        )
    mean_f = imu.acc_mps2[:n].mean(axis=0)
    roll, pitch = roll_pitch_from_gravity(mean_f)
    still = window_is_stationary(imu.acc_mps2[:n], imu.gyr_rps[:n], settings.test)
    start, source = _bias_window(imu, n, still, settings.test)
    gyr_bias = imu.gyr_rps[start : start + n].mean(axis=0) if source != "zero" else np.zeros(3)
    acc_source = imu.acc_mps2[start : start + n].mean(axis=0) if source != "zero" else mean_f
    return Calibration(
        gyr_bias_rps=gyr_bias,
        acc_bias_mps2=(
            observable_acc_bias_mps2(acc_source, settings.gravity_mps2)
            if source != "zero"
            else np.zeros(3)
        ),
        roll_rad=roll,
        pitch_rad=pitch,
        mean_specific_force_mps2=mean_f,
        start_is_stationary=still,
        bias_source=source,
        bias_window=(start, start + n),
    )


def _bias_window(
    imu: ImuData, n: int, still: bool, test: StationaryTest
) -> tuple[int, BiasSource]:
    if still:
        return 0, "start"
    start = quietest_window(imu.acc_mps2, n)
    window = slice(start, start + n)
    if window_is_stationary(imu.acc_mps2[window], imu.gyr_rps[window], test):
        logger.warning(
            "%s: the first %d samples are not still; gyro bias taken from the quietest "
            "window, samples %d..%d (t = %.1f s)",
            imu.source, n, start, start + n, imu.t_s[start],
        )
        return start, "quietest"
    logger.warning(
        "%s: the first %d samples are not still and no still window exists; gyro and "
        "accelerometer biases set to zero",
        imu.source, n,
    )
    return 0, "zero"
