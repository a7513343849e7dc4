"""Any comma-separated IMU log, read through a column map and declared units.

The user names the columns (:class:`ColumnMap`) and declares their units (:class:`CsvUnits`):
acceleration in g or m/s², angular rate in deg/s or rad/s, time in s, ms, us, ns, or a
sample index at a given rate. The data are converted to SI. When the data contradict the
declaration, a warning says so and the declaration is kept: |f| near 1 declared as m/s²
(looks like g), |f| near 9.8 declared as g, or a "rad/s" gyro with rates above 20.

Times are shifted to start at zero; when the time column holds Unix time (in any of the
units) its first value is kept as ``meta.epoch_unix_s``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dogdr.data import ImuData, Recording, RecordingMeta, Subject, Track
from dogdr.errors import DataError, log_repair
from dogdr.io._table import NumericTable, read_numeric_table
from dogdr.io.units import (
    AccUnit,
    GyroUnit,
    TimeUnit,
    acc_to_mps2,
    acc_unit_from_magnitude,
    gyro_looks_like_deg_per_s,
    gyro_to_rps,
    time_to_s,
)

UNIX_TIME_RANGE_S = (1e8, 1e10)
"""Seconds values in this range are taken as Unix time (1973 to 2286)."""


@dataclass(frozen=True)
class ColumnMap:
    """Which CSV column holds what (header names)."""

    t: str
    acc: tuple[str, str, str]
    gyr: tuple[str, str, str]

    @classmethod
    def parse(cls, text: str) -> ColumnMap:
        """From ``"t=time,acc=ax;ay;az,gyr=gx;gy;gz"`` (the CLI's --columns syntax)."""
        fields: dict[str, str] = {}
        for item in text.split(","):
            key, sep, value = item.partition("=")
            if not sep or not value.strip():
                raise DataError(f"expected key=value, got {item!r}", field="columns")
            fields[key.strip()] = value.strip()
        missing = {"t", "acc", "gyr"} - fields.keys()
        if missing:
            raise DataError(f"missing {sorted(missing)} in {text!r}", field="columns")
        return cls(
            t=fields["t"], acc=_three(fields["acc"], "acc"), gyr=_three(fields["gyr"], "gyr")
        )


def _three(text: str, name: str) -> tuple[str, str, str]:
    parts = [part.strip() for part in text.split(";")]
    if len(parts) != 3 or not all(parts):
        raise DataError(f"{name} needs three column names separated by ';'", field="columns")
    return parts[0], parts[1], parts[2]


@dataclass(frozen=True)
class CsvUnits:
    """Declared units of the mapped columns.

    Attributes:
        acc: "m/s^2" or "g".
        gyr: "rad/s" or "deg/s".
        time: "s", "ms", "us", "ns", or "index" (a sample counter; needs ``rate_hz``).
        rate_hz: the sample rate in Hz, for a sample-index time column.
    """

    acc: AccUnit = "m/s^2"
    gyr: GyroUnit = "rad/s"
    time: TimeUnit = "s"
    rate_hz: float | None = None


def read_imu_csv(
    path: Path,
    columns: ColumnMap,
    units: CsvUnits | None = None,
    *,
    name: str | None = None,
    subject: Subject = "dog",
    nominal_rate_hz: float | None = None,
    ground_truth: Track | None = None,
) -> Recording:
    """Read an IMU CSV through ``columns`` and ``units`` into a Recording (module docstring).

    ``ground_truth`` (times on the same clock, shifted by the same epoch, e.g. read with
    :func:`dogdr.io.export.read_track_csv`) is attached as is.
    """
    units = units or CsvUnits()
    path = Path(path)
    table = read_numeric_table(path, required=(columns.t, *columns.acc, *columns.gyr))
    raw_t = table.check_increasing(columns.t)
    t_s = _times_s(table, raw_t, units)
    acc_raw = np.column_stack([table.column(name) for name in columns.acc])
    gyr_raw = np.column_stack([table.column(name) for name in columns.gyr])
    warnings = _contradictions(table, acc_raw, gyr_raw, units)
    epoch = float(t_s[0]) if _is_unix_time(t_s[0]) else None
    imu = ImuData(
        t_s=t_s - t_s[0],
        acc_mps2=acc_to_mps2(acc_raw, units.acc),
        gyr_rps=gyro_to_rps(gyr_raw, units.gyr),
        source=str(path),
    )
    meta = RecordingMeta(
        epoch_unix_s=epoch,
        gyro_unit=units.gyr,
        gyro_unit_source="declared",
        source=str(path),
        ground_truth_source=None if ground_truth is None else "gnss",
        repairs=(*table.repairs, *warnings),
        extra={"layout": "csv", "declared_units": units.__dict__},
    )
    return Recording(
        name=name or path.stem,
        imu=imu,
        ground_truth=ground_truth,
        nominal_rate_hz=nominal_rate_hz or units.rate_hz,
        subject=subject,
        meta=meta,
    )


def _times_s(table: NumericTable, raw_t: np.ndarray, units: CsvUnits) -> np.ndarray:
    try:
        return time_to_s(raw_t, units.time, units.rate_hz)
    except ValueError as exc:
        raise DataError(str(exc), source=table.source, field="rate_hz") from exc


def _is_unix_time(t0_s: float) -> bool:
    return UNIX_TIME_RANGE_S[0] <= t0_s <= UNIX_TIME_RANGE_S[1]


def _contradictions(
    table: NumericTable, acc_raw: np.ndarray, gyr_raw: np.ndarray, units: CsvUnits
) -> list[str]:
    """Warnings (logged, kept in meta.repairs) where the data disagree with the units."""
    found: list[str] = []
    looks = acc_unit_from_magnitude(acc_raw)
    if looks is not None and looks != units.acc:
        median = float(np.median(np.linalg.norm(acc_raw, axis=1)))
        found.append(
            log_repair(
                table.source,
                f"accelerometer declared in {units.acc} but the median |f| is {median:.2f}, "
                f"which looks like {looks}; values are used as declared",
            )
        )
    if units.gyr == "rad/s" and gyro_looks_like_deg_per_s(gyr_raw):
        found.append(
            log_repair(
                table.source,
                "gyro declared in rad/s but rates stay above 20, which looks like deg/s; "
                "values are used as declared",
            )
        )
    return found
