"""Windows of calibrated IMU samples and their labels from the ground truth.

Input: the recording's IMU after the stationary calibration (:mod:`dogdr.calib`: biases
removed), six channels (f_x, f_y, f_z in m/s², ω_x, ω_y, ω_z in rad/s) in the sensor frame,
cut into windows of L samples (default 1 s: 125 samples at 125 Hz). Training windows
overlap (stride S, default L/5); inference windows tile the recording (stride L).

Labels, from the ground-truth positions linearly interpolated to IMU time, for the window
[t_a, t_b] (first sample time, and first sample time plus L/rate):

- speed v = ‖p(t_b) − p(t_a)‖ / (t_b − t_a): the label sits on the window itself, as the
  displacement across it, so integrating true labels window by window reproduces the
  interpolated ground truth at the window boundaries (the authors' labels, differenced GNSS
  taken at the window end, lag it by half a window);
- course χ = atan2(Δp_east, Δp_north) of that displacement (NED);
- DL1's direction, relative to the AHRS heading: the absolute course of a 1 s body-frame
  window is not observable (DESIGN.md §1), so the network learns the direction of motion
  relative to the Madgwick heading of the sensor averaged over the window, ψ̄_m (the
  average removes the body's yaw sway at gait frequency), r = χ − ψ̄_m − e(t), as the unit
  vector [cos r, sin r]. e(t) is the slowly varying error of ψ̄_m against the ground-truth
  course on that training recording (its initial offset and its drift), a circular moving
  mean of χ − ψ̄_m over ``heading_error_window_s``; at test time the absolute direction is
  ψ̄_m + r̂ and no ground truth enters;
- DL2's heading increment Δψ = χ_k − χ_{k−1}, wrapped: the change of course from the
  window L samples earlier to this one. Its input is the window centred on the boundary
  between the two (from the middle of the earlier one to the middle of this one), which
  holds the rotation between them. In DL2's default "residual" mode the network learns
  Δψ − (ψ̄_m,k − ψ̄_m,k−1), the part the Madgwick heading misses (:mod:`dogdr.methods.dl`).

Windows whose ground-truth speed is below ``min_speed_mps`` (0.1 m/s) carry no defined
direction: they are left out of training the direction network, and a heading increment
needs both windows moving; they are never left out of evaluation. The speed network
keeps them, because 0 m/s is a speed it must learn to say. Windows that reach outside the
ground truth's time span have no labels.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dogdr.data import ImuData, Track

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]
N_CHANNELS = 6


@dataclass(frozen=True)
class WindowConfig:
    """How windows are cut and labelled.

    Attributes:
        window_samples: L, samples per window; None means 1 s at the data's rate (125 at
            the dog's 125 Hz, 100 at the robot's 100 Hz), fixed by :meth:`resolved`.
        train_stride_samples: S, the step between training windows (overlap L − S); None
            means L / 5.
        min_speed_mps: below this ground-truth speed a window has no direction label.
        heading_error_window_s: span of the circular moving mean e(t), seconds.
    """

    window_samples: int | None = None
    train_stride_samples: int | None = None
    min_speed_mps: float = 0.1
    heading_error_window_s: float = 20.0

    def resolved(self, rate_hz: float) -> WindowConfig:
        """The same settings with L and S fixed for data at ``rate_hz``."""
        window = self.window_samples or max(2, round(rate_hz))
        stride = self.train_stride_samples or max(1, window // 5)
        return replace(self, window_samples=window, train_stride_samples=stride)

    @property
    def length(self) -> int:
        """L; the config must be :meth:`resolved`."""
        if self.window_samples is None:
            raise ValueError("window length not resolved for a rate yet")
        return self.window_samples

    @property
    def stride(self) -> int:
        """S; the config must be :meth:`resolved`."""
        if self.train_stride_samples is None:
            raise ValueError("window stride not resolved for a rate yet")
        return self.train_stride_samples

    def to_json(self) -> dict[str, float | None]:
        return {
            "window_samples": self.window_samples,
            "train_stride_samples": self.train_stride_samples,
            "min_speed_mps": self.min_speed_mps,
            "heading_error_window_s": self.heading_error_window_s,
        }

    @classmethod
    def from_json(cls, obj: dict[str, Any]) -> WindowConfig:
        window, stride = obj.get("window_samples"), obj.get("train_stride_samples")
        return cls(
            window_samples=None if window is None else int(window),
            train_stride_samples=None if stride is None else int(stride),
            min_speed_mps=float(obj["min_speed_mps"]),
            heading_error_window_s=float(obj["heading_error_window_s"]),
        )


@dataclass(frozen=True)
class Windows:
    """Windows of one recording: inputs, times, and (when ground truth exists) labels.

    Attributes:
        x: (n, 6, L) float32 inputs, sensor frame, not normalised.
        x_boundary: (n, 6, L) inputs centred on each window's start (from the middle of the
            previous window to the middle of this one): what DL2's heading network sees.
        starts: first sample index of each window, (n,).
        t_start_s, t_end_s: window span in seconds, (n,).
        ahrs_heading_rad: mean Madgwick heading ψ̄_m over each window, (n,).
        ahrs_dpsi_rad: ψ̄_m of this window minus ψ̄_m of the window L samples earlier, (n,).
        has_previous: a full window precedes this one (s ≥ L), (n,).
        speed_mps, course_rad, direction_rel, dpsi_rad: labels (NaN where undefined).
        moving: ground-truth speed ≥ min_speed (direction label defined), (n,).
        turning: moving, and so is the window before (heading-increment label defined), (n,).
        labelled: the window lies inside the ground truth's time span, (n,).
    """

    x: NDArray[np.float32]
    x_boundary: NDArray[np.float32]
    starts: IntArray
    t_start_s: FloatArray
    t_end_s: FloatArray
    ahrs_heading_rad: FloatArray
    ahrs_dpsi_rad: FloatArray
    has_previous: NDArray[np.bool_]
    speed_mps: FloatArray
    course_rad: FloatArray
    direction_rel: FloatArray
    dpsi_rad: FloatArray
    moving: NDArray[np.bool_]
    turning: NDArray[np.bool_]
    labelled: NDArray[np.bool_]

    @property
    def n(self) -> int:
        return int(self.x.shape[0])


def window_starts(n_samples: int, window: int, stride: int) -> IntArray:
    """First sample index of every full window: 0, S, 2S, … while k·S + L ≤ N."""
    if n_samples < window:
        return np.zeros(0, dtype=np.intp)
    return np.arange(0, n_samples - window + 1, stride, dtype=np.intp)


def imu_channels(imu: ImuData) -> NDArray[np.float32]:
    """The six channels (N, 6): f_x, f_y, f_z [m/s²], ω_x, ω_y, ω_z [rad/s]."""
    return np.hstack([imu.acc_mps2, imu.gyr_rps]).astype(np.float32)


def cut_windows(
    channels: NDArray[np.float32], starts: IntArray, window: int
) -> NDArray[np.float32]:
    """(n, 6, L) windows starting at ``starts`` (a strided view, copied)."""
    view = np.lib.stride_tricks.sliding_window_view(channels, window, axis=0)
    return np.ascontiguousarray(view[starts])


def window_times(imu: ImuData, starts: IntArray, window: int) -> tuple[FloatArray, FloatArray]:
    """t_a = t[s], t_b = t[s] + L / rate for each window start s."""
    t_a = imu.t_s[starts]
    return t_a, t_a + window / imu.rate_hz


def wrap_rad(angle: FloatArray) -> FloatArray:
    """Angles wrapped to [−π, π)."""
    return np.asarray((angle + np.pi) % (2.0 * np.pi) - np.pi)


def interpolate_positions(truth: Track, t_s: FloatArray) -> FloatArray:
    """Ground-truth (north, east) linearly interpolated to ``t_s``, (n, 2)."""
    ne = truth.north_east_m
    north = np.interp(t_s, truth.t_s, ne[:, 0])
    return np.column_stack([north, np.interp(t_s, truth.t_s, ne[:, 1])])


def circular_moving_mean(angle: FloatArray, t_s: FloatArray, span_s: float) -> FloatArray:
    """Direction of the mean unit vector of ``angle`` over t ± span/2 (cumulative sums)."""
    c, s = np.cos(angle), np.sin(angle)
    cum_c = np.concatenate([[0.0], np.cumsum(c)])
    cum_s = np.concatenate([[0.0], np.cumsum(s)])
    lo = np.searchsorted(t_s, t_s - span_s / 2, side="left")
    hi = np.searchsorted(t_s, t_s + span_s / 2, side="right")
    return np.asarray(np.arctan2(cum_s[hi] - cum_s[lo], cum_c[hi] - cum_c[lo]), np.float64)


def mean_over_windows(values: FloatArray, starts: IntArray, window: int) -> FloatArray:
    """Mean of ``values`` over samples [s, s + L) for each start s (cumulative sums)."""
    csum = np.concatenate([[0.0], np.cumsum(values)])
    return np.asarray((csum[starts + window] - csum[starts]) / window, dtype=np.float64)


def make_windows(
    imu: ImuData,
    ahrs_heading_rad: FloatArray,
    truth: Track | None,
    config: WindowConfig,
    stride: int,
) -> Windows:
    """Windows of the calibrated ``imu`` with labels from ``truth`` (module docstring).

    ``ahrs_heading_rad`` is the unwrapped Madgwick heading at every sample.
    """
    window = config.length
    starts = window_starts(imu.n_samples, window, stride)
    t_a, t_b = window_times(imu, starts, window)
    psi_m = mean_over_windows(ahrs_heading_rad, starts, window)
    previous = np.maximum(starts - window, 0)
    dpsi_m = psi_m - mean_over_windows(ahrs_heading_rad, previous, window)
    has_previous = starts >= window
    channels = imu_channels(imu)
    n = len(starts)
    labels: dict[str, FloatArray] = {
        "speed": np.full(n, np.nan),
        "course": np.full(n, np.nan),
        "rel": np.full((n, 2), np.nan),
        "dpsi": np.full(n, np.nan),
    }
    moving = np.zeros(n, dtype=bool)
    turning = np.zeros(n, dtype=bool)
    labelled = np.zeros(n, dtype=bool)
    if truth is not None and n:
        slack = 1e-6  # seconds: float round-off of t_b = t_a + L / rate
        labelled = (t_a >= truth.t_s[0] - slack) & (t_b <= truth.t_s[-1] + slack)
        labels, moving, moving_before = _labels(truth, t_a, t_b, psi_m, config)
        moving &= labelled
        before_inside = t_a - (t_b - t_a) >= truth.t_s[0] - slack
        turning = moving & moving_before & has_previous & before_inside
    return Windows(
        x=cut_windows(channels, starts, window),
        x_boundary=cut_windows(channels, np.maximum(starts - window // 2, 0), window),
        starts=starts,
        t_start_s=t_a,
        t_end_s=t_b,
        ahrs_heading_rad=psi_m,
        ahrs_dpsi_rad=np.where(has_previous, dpsi_m, 0.0),
        has_previous=has_previous,
        speed_mps=np.where(labelled, labels["speed"], np.nan),
        course_rad=np.where(labelled, labels["course"], np.nan),
        direction_rel=np.where(moving[:, None], labels["rel"], np.nan),
        dpsi_rad=np.where(turning, labels["dpsi"], np.nan),
        moving=moving,
        turning=turning,
        labelled=labelled,
    )


def displacement_course(
    truth: Track, t_a: FloatArray, t_b: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Speed ‖p(t_b) − p(t_a)‖ / (t_b − t_a) and course χ of that displacement."""
    displacement = interpolate_positions(truth, t_b) - interpolate_positions(truth, t_a)
    speed = np.hypot(displacement[:, 0], displacement[:, 1]) / (t_b - t_a)
    return speed, np.arctan2(displacement[:, 1], displacement[:, 0])


def _labels(
    truth: Track, t_a: FloatArray, t_b: FloatArray, psi_m: FloatArray, config: WindowConfig
) -> tuple[dict[str, FloatArray], NDArray[np.bool_], NDArray[np.bool_]]:
    speed, course = displacement_course(truth, t_a, t_b)
    speed_before, course_before = displacement_course(truth, t_a - (t_b - t_a), t_a)
    moving = speed >= config.min_speed_mps
    error = np.zeros_like(course)
    if moving.any():
        t_mid = 0.5 * (t_a + t_b)
        raw = wrap_rad(course - psi_m)
        error[moving] = circular_moving_mean(
            raw[moving], t_mid[moving], config.heading_error_window_s
        )
    rel = wrap_rad(course - psi_m - error)
    return (
        {
            "speed": speed,
            "course": course,
            "rel": np.column_stack([np.cos(rel), np.sin(rel)]),
            "dpsi": wrap_rad(course - course_before),
        },
        moving,
        speed_before >= config.min_speed_mps,
    )


@dataclass(frozen=True)
class Normalisation:
    """Per-channel z-score statistics from the training windows (saved with the model)."""

    mean: NDArray[np.float32]
    std: NDArray[np.float32]

    @classmethod
    def fit(cls, x: NDArray[np.float32]) -> Normalisation:
        """mean and std over all training windows and samples, per channel (std ≥ 1e-6)."""
        mean = x.mean(axis=(0, 2)).astype(np.float32)
        std = np.maximum(x.std(axis=(0, 2)), 1e-6).astype(np.float32)
        return cls(mean=mean, std=std)

    def apply(self, x: NDArray[np.float32]) -> NDArray[np.float32]:
        """(x − mean) / std per channel."""
        return np.asarray((x - self.mean[None, :, None]) / self.std[None, :, None], np.float32)

    def to_json(self) -> dict[str, list[float]]:
        return {"mean": self.mean.tolist(), "std": self.std.tolist()}

    @classmethod
    def from_json(cls, obj: dict[str, list[float]]) -> Normalisation:
        mean = np.asarray(obj["mean"], dtype=np.float32)
        std = np.asarray(obj["std"], dtype=np.float32)
        if mean.shape != (N_CHANNELS,) or std.shape != (N_CHANNELS,) or np.any(std <= 0):
            raise ValueError("normalisation needs 6 means and 6 positive standard deviations")
        return cls(mean=mean, std=std)
