"""MB-DDR: step detection, Weinberg step length and an AHRS heading (DESIGN.md §1).

1. Specific-force magnitude |f_k| of the bias-corrected accelerometer, smoothed by a
   centred moving average of W samples (:func:`moving_average`).
2. Steps are peaks of the smoothed magnitude (:func:`detect_steps`, scipy's find_peaks):
   either higher than ``threshold_sigma`` standard deviations of the mean-removed magnitude
   (the paper's 1.5 σ, the default) or than a fixed height (the authors' code: 10.5 m/s²),
   and at least ``min_step_period_s`` apart.
3. Step length by Weinberg: s_i = k (f_max − f_min)^(1/4) over the step's interval, from
   the midpoint with the previous peak to the midpoint with the next (the first and last
   steps reach the ends of the recording), on the smoothed magnitude.
4. Heading ψ_i at the step's peak from a heading source (:mod:`dogdr.heading`), and
   x_i = x_{i−1} + s_i cos ψ_i (north), y_i = y_{i−1} + s_i sin ψ_i (east).

``fit`` calibrates k on recordings with ground truth by least squares on path length:
k = Σ_r L_r D_r / Σ_r D_r², D_r = Σ_i (f_max − f_min)_i^(1/4), L_r the ground-truth length
(the paper calibrates on its trajectory 2, folder traj3).

Presets: :meth:`MbSettings.paper` (the default) and :meth:`MbSettings.authors` (the
authors' public code: window 10, fixed height 10.5 m/s², 5 samples apart, k = 0.25, z-gyro
heading).
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Self

import numpy as np
from numpy.typing import NDArray
from scipy.signal import find_peaks

from dogdr.ahrs import DEFAULT_BETA
from dogdr.calib import Calibration, CalibrationSettings, calibrate
from dogdr.data import ImuData, Recording, Track
from dogdr.errors import DataError
from dogdr.heading import HeadingSource, heading_at
from dogdr.methods import register, require_imu
from dogdr.quality import warn_if_saturated

logger = logging.getLogger("dogdr")
FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]


@dataclass(frozen=True)
class MbSettings:
    """Settings of MB-DDR, units in the names.

    Attributes:
        smoothing_window_samples: moving-average length W in samples.
        threshold_sigma: peak height in standard deviations of the mean-removed smoothed
            magnitude; used when ``fixed_height_mps2`` is None.
        fixed_height_mps2: absolute peak height on the smoothed magnitude, m/s².
        min_step_period_s: the least time between two steps, s.
        weinberg_k: Weinberg gain k, m / (m/s²)^(1/4); ``fit`` replaces it.
        heading: heading source: "madgwick", "gyro_z" or "imufusion".
        madgwick_beta: Madgwick gain β, rad/s.
        calibration: the stationary calibration window and test.
    """

    smoothing_window_samples: int = 10
    threshold_sigma: float = 1.5
    fixed_height_mps2: float | None = None
    min_step_period_s: float = 0.12
    weinberg_k: float = 0.25
    heading: HeadingSource = "madgwick"
    madgwick_beta: float = DEFAULT_BETA
    calibration: CalibrationSettings = field(default_factory=CalibrationSettings)

    @classmethod
    def paper(cls) -> MbSettings:
        """The paper's method: 1.5 σ threshold, Madgwick heading (the default)."""
        return cls()

    @classmethod
    def authors(cls) -> MbSettings:
        """The authors' public code: W = 10, height 10.5 m/s², 5 samples, k = 0.25, z gyro."""
        return cls(
            smoothing_window_samples=10,
            fixed_height_mps2=10.5,
            min_step_period_s=5 / 125,
            weinberg_k=0.25,
            heading="gyro_z",
        )


@dataclass(frozen=True)
class Steps:
    """Detected steps: peak sample indices, interval bounds and Weinberg's D_i."""

    peaks: IntArray
    starts: IntArray
    stops: IntArray
    weinberg_d: FloatArray  # (f_max − f_min)^(1/4) per step


def specific_force_magnitude(acc_mps2: FloatArray) -> FloatArray:
    """|f_k| = sqrt(f_x² + f_y² + f_z²), m/s²."""
    return np.asarray(np.sqrt(np.einsum("ij,ij->i", acc_mps2, acc_mps2)), dtype=np.float64)


def moving_average(signal: FloatArray, window: int) -> FloatArray:
    """Centred moving average m_k = (1/W) Σ_{j=k−⌊W/2⌋}^{k+⌈W/2⌉−1} f_j (zero padding)."""
    kernel = np.full(window, 1.0 / window)
    return np.convolve(signal, kernel, mode="same")


def peak_indices(smoothed: FloatArray, settings: MbSettings, rate_hz: float) -> IntArray:
    """Peaks above the height threshold, at least ``min_step_period_s`` apart."""
    distance = max(1, round(settings.min_step_period_s * rate_hz))
    if settings.fixed_height_mps2 is not None:
        peaks, _ = find_peaks(smoothed, height=settings.fixed_height_mps2, distance=distance)
    else:
        centred = smoothed - smoothed.mean()
        height = settings.threshold_sigma * centred.std()
        peaks, _ = find_peaks(centred, height=height, distance=distance)
    return np.asarray(peaks, dtype=np.intp)


def step_intervals(peaks: IntArray, n_samples: int) -> tuple[IntArray, IntArray]:
    """[start_i, stop_i): from the midpoint with the previous peak to that with the next."""
    mids = (peaks[:-1] + peaks[1:]) // 2
    starts = np.concatenate([[0], mids]).astype(np.intp)
    stops = np.concatenate([mids, [n_samples]]).astype(np.intp)
    return starts, stops


def weinberg_d(smoothed: FloatArray, starts: IntArray, stops: IntArray) -> FloatArray:
    """D_i = (f_max − f_min)^(1/4) over each step interval (Weinberg's acceleration term)."""
    f_max = np.maximum.reduceat(smoothed, starts)
    f_min = np.minimum.reduceat(smoothed, starts)
    return np.asarray(np.power(np.maximum(f_max - f_min, 0.0), 0.25))


def weinberg_length_m(d: FloatArray, k: float) -> FloatArray:
    """s_i = k D_i = k (f_max − f_min)^(1/4), metres."""
    return k * d


def detect_steps(imu: ImuData, settings: MbSettings) -> Steps:
    """Steps of the bias-corrected ``imu`` (module docstring, parts 1 to 3)."""
    smoothed = moving_average(
        specific_force_magnitude(imu.acc_mps2), settings.smoothing_window_samples
    )
    peaks = peak_indices(smoothed, settings, imu.rate_hz)
    if len(peaks) == 0:
        return Steps(peaks, peaks, peaks, np.zeros(0))
    starts, stops = step_intervals(peaks, imu.n_samples)
    return Steps(peaks, starts, stops, weinberg_d(smoothed, starts, stops))


def integrate_steps(step_m: FloatArray, heading_rad: FloatArray) -> FloatArray:
    """p_i = p_{i−1} + s_i [cos ψ_i, sin ψ_i] from p_0 = (0, 0); returns (n + 1, 2)."""
    steps = np.column_stack([step_m * np.cos(heading_rad), step_m * np.sin(heading_rad)])
    return np.vstack([np.zeros((1, 2)), np.cumsum(steps, axis=0)])


def step_track(imu: ImuData, steps: Steps, step_m: FloatArray, psi_rad: FloatArray) -> Track:
    """Positions at the first sample, at each step's peak (heading ``psi_rad`` per step),
    and held to the last sample."""
    positions = integrate_steps(step_m, psi_rad)
    times = np.concatenate([[imu.t_s[0]], imu.t_s[steps.peaks]])
    if len(steps.peaks) and steps.peaks[0] == 0:  # a peak on sample 0 cannot move yet
        times, positions = times[1:], positions[1:]
    if times[-1] < imu.t_s[-1]:
        times = np.append(times, imu.t_s[-1])
        positions = np.vstack([positions, positions[-1:]])
    return Track(t_s=times, pos_m=positions, source=f"mb({imu.source})")


class MbEstimator:
    """MB-DDR as an estimator: ``fit`` calibrates k, ``estimate`` gives the step track."""

    def __init__(self, settings: MbSettings | None = None, name: str = "mb") -> None:
        self.settings = settings or MbSettings()
        self.name = name

    def _prepare(self, imu: ImuData) -> tuple[ImuData, Calibration, Steps]:
        warn_if_saturated(imu)
        calibration = calibrate(imu, self.settings.calibration)
        corrected = calibration.corrected(imu)
        return corrected, calibration, detect_steps(corrected, self.settings)

    def fit(self, train: Sequence[Recording]) -> Self:
        """k = Σ L_r D_r / Σ D_r² over recordings with ground truth (least squares on length).

        With no recordings, k stays as set (the preset's value).
        """
        if not train:
            return self
        lengths, sums = [], []
        for recording in train:
            if recording.ground_truth is None:
                raise DataError(
                    "calibrating k needs ground truth", source=recording.meta.source
                )
            imu = require_imu(recording)
            _, _, steps = self._prepare(imu)
            lengths.append(_truth_length_in_imu_span(recording))
            sums.append(float(steps.weinberg_d.sum()))
        d = np.asarray(sums)
        if not len(d) or not np.any(d > 0):
            raise DataError("no steps detected in the calibration recordings", field="train")
        k = float(np.dot(lengths, d) / np.dot(d, d))
        self.settings = replace(self.settings, weinberg_k=k)
        return self

    def estimate(self, recording: Recording) -> Track:
        imu = require_imu(recording)
        corrected, calibration, steps = self._prepare(imu)
        if len(steps.peaks) == 0:
            logger.warning(
                "%s: no steps detected; the estimate stays at the start", imu.source
            )
        psi = heading_at(
            corrected, calibration, self.settings.heading, steps.peaks, self.settings.madgwick_beta
        )
        step_m = weinberg_length_m(steps.weinberg_d, self.settings.weinberg_k)
        return step_track(imu, steps, step_m, psi)


def _truth_length_in_imu_span(recording: Recording) -> float:
    """Ground-truth path length over the epochs inside the IMU's time span."""
    truth, imu = recording.ground_truth, recording.imu
    assert truth is not None and imu is not None
    inside = (truth.t_s >= imu.t_s[0]) & (truth.t_s <= imu.t_s[-1])
    return Track(t_s=truth.t_s[inside], pos_m=truth.pos_m[inside]).path_length_m


register("mb", MbEstimator)
register("mb-authors", lambda: MbEstimator(MbSettings.authors(), name="mb-authors"))
