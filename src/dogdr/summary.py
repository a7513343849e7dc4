"""One-line summaries of recordings, as ``dogdr info`` prints them."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

from dogdr.calib import is_stationary
from dogdr.data import Recording

SUMMARY_KEYS = (
    "name",
    "duration_s",
    "imu_rate_hz",
    "has_imu",
    "gyro_unit",
    "gt_length_m",
    "stationary_start",
)


@dataclass(frozen=True)
class RecordingSummary:
    """What ``dogdr info --json`` reports per recording (None where there is no IMU or GT).

    Attributes:
        name: the recording's name.
        duration_s: IMU duration in seconds (GNSS duration for a GNSS-only recording).
        imu_rate_hz: estimated IMU sample rate in Hz (1 / median sample interval).
        has_imu: whether the recording holds IMU samples.
        gyro_unit: the gyro unit of the source, as read or detected: "rad/s" or "deg/s".
        gt_length_m: horizontal path length of the ground truth in metres.
        stationary_start: whether the first 2 s pass the stationary variance test.
    """

    name: str
    duration_s: float
    imu_rate_hz: float | None
    has_imu: bool
    gyro_unit: str | None
    gt_length_m: float | None
    stationary_start: bool | None

    def to_json(self) -> dict[str, Any]:
        return asdict(self)


def summarise(recording: Recording) -> RecordingSummary:
    imu = recording.imu
    truth = recording.ground_truth
    return RecordingSummary(
        name=recording.name,
        duration_s=round(recording.duration_s, 3),
        imu_rate_hz=None if imu is None else round(imu.rate_hz, 3),
        has_imu=imu is not None,
        gyro_unit=recording.meta.gyro_unit if imu is not None else None,
        gt_length_m=None if truth is None else round(truth.path_length_m, 3),
        stationary_start=None if imu is None else is_stationary(imu),
    )
