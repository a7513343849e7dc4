"""The data model: IMU samples, position tracks and recordings.

Conventions (DESIGN.md §4): SI units inside (s, m, m/s², rad/s); navigation frame NED
(north, east, down) in metres around a local origin; time in float64 seconds from the
recording's start, the absolute epoch kept in :class:`RecordingMeta`.

Objects validate themselves when built: shapes, finite values and strictly increasing
time. A violation raises :class:`dogdr.DataError` naming the source and the field (and
the sample index as ``line`` is not known at this level; readers map rows to file lines
before they build these objects).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dogdr.errors import DataError

FloatArray = NDArray[np.float64]
Subject = Literal["dog", "robot"]
SUBJECTS: tuple[Subject, ...] = ("dog", "robot")


def _as_float_array(values: ArrayLike, *, name: str, source: str) -> FloatArray:
    try:
        array = np.ascontiguousarray(values, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise DataError(f"not numeric: {exc}", source=source, field=name) from exc
    return array


def _check_finite(array: FloatArray, *, name: str, source: str) -> None:
    bad = ~np.isfinite(array)
    if bad.any():
        index = int(np.argwhere(bad)[0][0])
        raise DataError(
            f"non-finite value {array.reshape(len(array), -1)[index].tolist()} "
            f"at sample {index}",
            source=source,
            field=name,
        )


def _check_time(t_s: FloatArray, *, name: str, source: str) -> None:
    if t_s.ndim != 1:
        raise DataError(f"time must be 1-D, got shape {t_s.shape}", source=source, field=name)
    if len(t_s) == 0:
        raise DataError("no samples", source=source, field=name)
    _check_finite(t_s, name=name, source=source)
    steps = np.diff(t_s)
    if (steps <= 0).any():
        index = int(np.argmax(steps <= 0)) + 1
        raise DataError(
            f"time not strictly increasing at sample {index}: "
            f"{float(t_s[index - 1])!r} then {float(t_s[index])!r}",
            source=source,
            field=name,
        )


def _check_columns(
    array: FloatArray, n_rows: int, widths: tuple[int, ...], *, name: str, source: str
) -> None:
    if array.ndim != 2 or array.shape[0] != n_rows or array.shape[1] not in widths:
        expected = " or ".join(f"({n_rows}, {w})" for w in widths)
        raise DataError(
            f"shape {array.shape}, expected {expected}", source=source, field=name
        )
    _check_finite(array, name=name, source=source)


@dataclass(frozen=True, eq=False)
class ImuData:
    """Body-frame inertial samples.

    Attributes:
        t_s: sample times in seconds, shape (N,), strictly increasing.
        acc_mps2: specific force in m/s², shape (N, 3), sensor frame.
        gyr_rps: angular rate in rad/s, shape (N, 3), sensor frame.
        mag_ut: optional magnetic field in µT, shape (N, 3).
        source: where the samples came from (a file path or a description), used in errors.
    """

    t_s: FloatArray
    acc_mps2: FloatArray
    gyr_rps: FloatArray
    mag_ut: FloatArray | None = None
    source: str = "<memory>"

    def __post_init__(self) -> None:
        src = self.source
        t_s = _as_float_array(self.t_s, name="t_s", source=src)
        _check_time(t_s, name="t_s", source=src)
        n = len(t_s)
        object.__setattr__(self, "t_s", t_s)
        for name in ("acc_mps2", "gyr_rps", "mag_ut"):
            value = getattr(self, name)
            if value is None:
                continue
            array = _as_float_array(value, name=name, source=src)
            _check_columns(array, n, (3,), name=name, source=src)
            object.__setattr__(self, name, array)

    @property
    def n_samples(self) -> int:
        return len(self.t_s)

    @property
    def duration_s(self) -> float:
        return float(self.t_s[-1] - self.t_s[0])

    @cached_property
    def rate_hz(self) -> float:
        """Sample rate estimated as 1 / median sample interval (NaN-free; 0 for one sample)."""
        if self.n_samples < 2:
            return 0.0
        return float(1.0 / np.median(np.diff(self.t_s)))

    @property
    def jitter_s(self) -> float:
        """Standard deviation of the sample interval in seconds."""
        if self.n_samples < 3:
            return 0.0
        return float(np.std(np.diff(self.t_s)))

    def offset(self, acc_bias_mps2: FloatArray, gyr_bias_rps: FloatArray) -> ImuData:
        """A new ImuData with f − b_a and ω − b_ω (finite biases keep it valid: no re-check)."""
        if not (np.isfinite(acc_bias_mps2).all() and np.isfinite(gyr_bias_rps).all()):
            raise DataError("non-finite bias", source=self.source, field="bias")
        corrected = object.__new__(ImuData)
        for name, value in (
            ("t_s", self.t_s),
            ("acc_mps2", self.acc_mps2 - acc_bias_mps2),
            ("gyr_rps", self.gyr_rps - gyr_bias_rps),
            ("mag_ut", self.mag_ut),
            ("source", self.source),
        ):
            object.__setattr__(corrected, name, value)
        return corrected

    def select(self, index: slice | NDArray[np.bool_] | NDArray[np.int64]) -> ImuData:
        """A new ImuData holding the samples picked by ``index``."""
        return ImuData(
            t_s=self.t_s[index],
            acc_mps2=self.acc_mps2[index],
            gyr_rps=self.gyr_rps[index],
            mag_ut=None if self.mag_ut is None else self.mag_ut[index],
            source=self.source,
        )


@dataclass(frozen=True, eq=False)
class Track:
    """Positions over time in local NED metres.

    Attributes:
        t_s: times in seconds, shape (N,), strictly increasing.
        pos_m: positions, shape (N, 2) as (north, east) or (N, 3) as (north, east, down).
        source: where the track came from, used in errors.
    """

    t_s: FloatArray
    pos_m: FloatArray
    source: str = "<memory>"

    def __post_init__(self) -> None:
        src = self.source
        t_s = _as_float_array(self.t_s, name="t_s", source=src)
        _check_time(t_s, name="t_s", source=src)
        pos = _as_float_array(self.pos_m, name="pos_m", source=src)
        _check_columns(pos, len(t_s), (2, 3), name="pos_m", source=src)
        object.__setattr__(self, "t_s", t_s)
        object.__setattr__(self, "pos_m", pos)

    @property
    def n_samples(self) -> int:
        return len(self.t_s)

    @property
    def has_down(self) -> bool:
        return bool(self.pos_m.shape[1] == 3)

    @property
    def north_east_m(self) -> FloatArray:
        """Horizontal positions (north, east) in metres, shape (N, 2)."""
        return self.pos_m[:, :2]

    @property
    def duration_s(self) -> float:
        return float(self.t_s[-1] - self.t_s[0])

    @property
    def path_length_m(self) -> float:
        """Horizontal path length: sum of the 2-D distances between successive positions."""
        return horizontal_path_length_m(self.north_east_m)


def horizontal_path_length_m(north_east_m: FloatArray) -> float:
    """l = Σ_k ||p_k − p_{k−1}|| over horizontal positions (N, 2) in metres."""
    if len(north_east_m) < 2:
        return 0.0
    return float(np.linalg.norm(np.diff(north_east_m, axis=0), axis=1).sum())


@dataclass(frozen=True)
class RecordingMeta:
    """What is known about a recording besides its samples.

    Attributes:
        epoch_unix_s: Unix time in seconds of ``t_s == 0``, when known.
        origin_lla: geodetic origin of the local NED frame (lat_deg, lon_deg, alt_m).
        gyro_unit: the gyroscope unit of the source file, "rad/s" or "deg/s".
        gyro_unit_source: how that unit was found: "column", "detected" or "declared".
        source: the path (or description) the recording was read from.
        ground_truth_source: "gnss" (a receiver's fixes) or "exact" (simulator truth).
        repairs: the logged repairs made while reading, one sentence each.
        extra: anything else a reader or simulator wants to keep (JSON-serialisable).
    """

    epoch_unix_s: float | None = None
    origin_lla: tuple[float, float, float] | None = None
    gyro_unit: str | None = None
    gyro_unit_source: str | None = None
    source: str = "<memory>"
    ground_truth_source: str | None = None
    repairs: tuple[str, ...] = ()
    extra: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        return {
            "epoch_unix_s": self.epoch_unix_s,
            "origin_lla": None if self.origin_lla is None else list(self.origin_lla),
            "gyro_unit": self.gyro_unit,
            "gyro_unit_source": self.gyro_unit_source,
            "source": self.source,
            "ground_truth_source": self.ground_truth_source,
            "repairs": list(self.repairs),
            "extra": self.extra,
        }

    @classmethod
    def from_json(cls, obj: dict[str, Any]) -> RecordingMeta:
        origin = obj.get("origin_lla")
        return cls(
            epoch_unix_s=obj.get("epoch_unix_s"),
            origin_lla=None if origin is None else (
                float(origin[0]), float(origin[1]), float(origin[2])
            ),
            gyro_unit=obj.get("gyro_unit"),
            gyro_unit_source=obj.get("gyro_unit_source"),
            source=str(obj.get("source", "<memory>")),
            ground_truth_source=obj.get("ground_truth_source"),
            repairs=tuple(obj.get("repairs", ())),
            extra=dict(obj.get("extra", {})),
        )


@dataclass(frozen=True, eq=False)
class Recording:
    """One recording: IMU samples, ground truth and what is known about them.

    Attributes:
        name: the recording's name (a folder name for the authors' layout).
        imu: the IMU samples, or None for a folder that holds only GNSS.
        ground_truth: the reference track (GNSS fixes for real data, exact truth from
            the simulator), or None.
        nominal_rate_hz: the IMU rate the logger was set to (125 Hz for DogMotion).
        subject: "dog" or "robot".
        gnss: the GNSS receiver's fixes when they differ from ``ground_truth``
            (the simulator's noisy fixes); None otherwise.
        meta: epoch, geodetic origin, units found, repairs made.
    """

    name: str
    imu: ImuData | None
    ground_truth: Track | None
    nominal_rate_hz: float | None = None
    subject: Subject = "dog"
    gnss: Track | None = None
    meta: RecordingMeta = field(default_factory=RecordingMeta)

    def __post_init__(self) -> None:
        src = self.meta.source
        if not self.name:
            raise DataError("recording name is empty", source=src, field="name")
        if self.subject not in SUBJECTS:
            raise DataError(
                f"subject {self.subject!r} is not one of {SUBJECTS}", source=src, field="subject"
            )
        if self.nominal_rate_hz is not None and not (
            np.isfinite(self.nominal_rate_hz) and self.nominal_rate_hz > 0
        ):
            raise DataError(
                f"nominal rate {self.nominal_rate_hz!r} Hz is not a positive number",
                source=src,
                field="nominal_rate_hz",
            )
        if self.imu is not None and self.ground_truth is not None:
            _check_overlap(self.imu, self.ground_truth)

    @property
    def has_imu(self) -> bool:
        return self.imu is not None

    @property
    def duration_s(self) -> float:
        """IMU duration when there is an IMU, else the ground truth's duration."""
        if self.imu is not None:
            return self.imu.duration_s
        if self.ground_truth is not None:
            return self.ground_truth.duration_s
        return 0.0


def _check_overlap(imu: ImuData, truth: Track) -> None:
    start = max(imu.t_s[0], truth.t_s[0])
    stop = min(imu.t_s[-1], truth.t_s[-1])
    if stop <= start:
        raise DataError(
            f"IMU ({imu.source}, t = {imu.t_s[0]:.3f}..{imu.t_s[-1]:.3f} s) and ground "
            f"truth ({truth.source}, t = {truth.t_s[0]:.3f}..{truth.t_s[-1]:.3f} s) do not "
            "overlap in time",
            source=imu.source,
            field="t_s",
        )
