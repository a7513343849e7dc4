"""The authors' DogMotion layout: a dataset folder of ``trajN/`` recording folders.

Each recording folder holds ``imu_converted.csv`` (IMU, ~125 Hz), ``gps_converted.csv``
(GNSS fixes as local NED metres from the first fix, 1 Hz) and sometimes ``gps.txt`` (the raw
NMEA log). A folder with only GNSS is a GNSS-only recording (``imu is None``), not an error.

The IMU files come in five variants (DESIGN.md §2); each is recognised from the file itself:

- timestamps fractional Unix seconds (used as they are) or whole seconds (about 125 rows share
  a value; per-sample times rebuilt by :mod:`dogdr.io.timing`). Whole-second stamps are taken
  as truncated, except in the export that writes both ``gyro_*_deg`` and ``gyro_*`` columns,
  whose stamps are rounded to the nearest second; ``DdrOptions.stamp_rounding`` overrides.
- gyro columns ``gyro_x_deg..`` (explicit deg/s, preferred when present) or ``gyro_x..``
  (named as rad/s). A ``gyro_x..`` gyro whose rates stay above 20 "rad/s" is deg/s; that is
  logged as a repair. ``DdrOptions.gyro_unit`` overrides both.
- extra columns (``deltaYaw``) are ignored and listed in ``meta.extra["extra_columns"]``.

Acceleration is m/s² with gravity (z ≈ +9.8 at rest). Times in the returned recording are
seconds from the first IMU sample (or the first fix for GNSS-only folders); that instant's
Unix time is ``meta.epoch_unix_s``.

GNSS epochs: ``gps_converted.csv`` stamps each fix with the host time of its NMEA line
rounded to the nearest second (checked against traj9's ``gps.txt``); lines arrive about
every 1.04 s, so a fix can land on the previous fix's second, leaving the next one empty.
A repeated stamp followed (or preceded) by a 2 s gap is moved into the empty second; an
exact duplicate row is dropped; any other repeat drops the later fix. Each repair is logged
and kept in ``meta.repairs``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dogdr.data import ImuData, Recording, RecordingMeta, Subject, Track
from dogdr.errors import DataError, log_repair
from dogdr.io._atomic import atomic_savetxt
from dogdr.io._table import NumericTable, read_numeric_table
from dogdr.io.timing import (
    StampRounding,
    is_whole_second,
    rebuild_whole_second_times,
    worst_case_error_s,
)
from dogdr.io.units import GyroUnit, acc_unit_from_magnitude, gyro_looks_like_deg_per_s

FloatArray = NDArray[np.float64]

IMU_FILE = "imu_converted.csv"
GNSS_FILE = "gps_converted.csv"
NMEA_FILE = "gps.txt"
ACC_COLUMNS = ("acc_x", "acc_y", "acc_z")
GYRO_COLUMNS = ("gyro_x", "gyro_y", "gyro_z")
GYRO_DEG_COLUMNS = ("gyro_x_deg", "gyro_y_deg", "gyro_z_deg")
TIME_COLUMN = "timestamp"
GNSS_COLUMNS = ("timestamp", "north", "east", "down")
DOGMOTION_RATE_HZ = 125.0


@dataclass(frozen=True)
class DdrOptions:
    """How to read a DogMotion folder; every ``None`` means "from the file itself".

    Attributes:
        nominal_rate_hz: the logger's configured IMU rate in Hz (125 for DogMotion).
        gyro_unit: force the gyro unit of the ``gyro_x..`` columns ("rad/s" or "deg/s").
        stamp_rounding: force how whole-second stamps were made ("floor" or "nearest").
        subject: "dog" or "robot".
        drop_nonfinite_rows: drop IMU rows holding NaN or inf (logged) instead of
            raising DataError; the estimators then bridge the gap in time.
    """

    nominal_rate_hz: float = DOGMOTION_RATE_HZ
    gyro_unit: GyroUnit | None = None
    stamp_rounding: StampRounding | None = None
    subject: Subject = "dog"
    drop_nonfinite_rows: bool = False


@dataclass
class _ImuRead:
    anchor_unix_s: float  # the first stamp; times are kept relative to it for precision
    t_rel_s: FloatArray
    acc_mps2: FloatArray
    gyr_rps: FloatArray
    gyro_unit: GyroUnit
    gyro_unit_source: str
    repairs: list[str] = field(default_factory=list)
    extra: dict[str, Any] = field(default_factory=dict)


def is_ddr_recording(folder: Path) -> bool:
    """True when ``folder`` holds an IMU or a GNSS file of the authors' layout."""
    return folder.is_dir() and ((folder / IMU_FILE).is_file() or (folder / GNSS_FILE).is_file())


def natural_key(name: str) -> tuple[Any, ...]:
    """Sort key that puts traj2 before traj10."""
    return tuple(int(part) if part.isdigit() else part for part in re.split(r"(\d+)", name))


def read_ddr_dataset(folder: Path, options: DdrOptions | None = None) -> list[Recording]:
    """Every recording folder directly inside ``folder``, in natural name order."""
    folders = sorted(
        (child for child in Path(folder).iterdir() if is_ddr_recording(child)),
        key=lambda path: natural_key(path.name),
    )
    if not folders:
        raise DataError(
            f"no recording folders with {IMU_FILE} or {GNSS_FILE} inside", source=str(folder)
        )
    return [read_ddr_recording(child, options) for child in folders]


def read_ddr_recording(folder: Path, options: DdrOptions | None = None) -> Recording:
    """Read one recording folder of the authors' layout (module docstring)."""
    options = options or DdrOptions()
    folder = Path(folder)
    if not is_ddr_recording(folder):
        raise DataError(
            f"not a DogMotion recording folder: neither {IMU_FILE} nor {GNSS_FILE}",
            source=str(folder),
        )
    imu_read = _read_imu_file(folder / IMU_FILE, options) if (folder / IMU_FILE).is_file() else None
    gnss_t, gnss_pos, gnss_repairs = (
        _read_gnss_file(folder / GNSS_FILE) if (folder / GNSS_FILE).is_file() else (None, None, [])
    )
    anchor, start = _time_origin(imu_read, gnss_t)
    epoch = anchor + start
    origin, nmea_repairs = _origin_from_nmea(folder / NMEA_FILE)
    imu = None
    repairs: list[str] = []
    extra: dict[str, Any] = {"layout": "ddr"}
    if imu_read is not None:
        imu = ImuData(
            t_s=imu_read.t_rel_s - start,
            acc_mps2=imu_read.acc_mps2,
            gyr_rps=imu_read.gyr_rps,
            source=str(folder / IMU_FILE),
        )
        repairs += imu_read.repairs
        extra |= imu_read.extra
    truth = None
    if gnss_t is not None and gnss_pos is not None:
        truth = Track(
            t_s=(gnss_t - anchor) - start, pos_m=gnss_pos, source=str(folder / GNSS_FILE)
        )
    meta = RecordingMeta(
        epoch_unix_s=epoch,
        origin_lla=origin,
        gyro_unit=None if imu_read is None else imu_read.gyro_unit,
        gyro_unit_source=None if imu_read is None else imu_read.gyro_unit_source,
        source=str(folder),
        ground_truth_source=None if truth is None else "gnss",
        repairs=tuple(repairs + gnss_repairs + nmea_repairs),
        extra=extra,
    )
    return Recording(
        name=folder.name,
        imu=imu,
        ground_truth=truth,
        nominal_rate_hz=options.nominal_rate_hz,
        subject=options.subject,
        meta=meta,
    )


def _time_origin(imu_read: _ImuRead | None, gnss_t: FloatArray | None) -> tuple[float, float]:
    """(anchor, start): Unix anchor of the relative times, and t = 0 relative to it.

    Times stay relative to a file's first stamp so that 1e9-scale Unix seconds do not
    cost precision (float64 resolves 2.4e-7 s there).
    """
    if imu_read is not None:
        return imu_read.anchor_unix_s, float(imu_read.t_rel_s[0])
    assert gnss_t is not None
    return float(gnss_t[0]), 0.0


def _read_imu_file(path: Path, options: DdrOptions) -> _ImuRead:
    table = read_numeric_table(
        path, required=(*ACC_COLUMNS, TIME_COLUMN), drop_nonfinite=options.drop_nonfinite_rows
    )
    acc = np.column_stack([table.column(name) for name in ACC_COLUMNS])
    gyr_rps, unit, unit_source, repairs = _gyro_from_table(table, options)
    stamps = table.column(TIME_COLUMN)
    t_rel_s, timing = _imu_times(table, stamps - stamps[0], options)
    _check_acc_unit(acc, table.source)
    known = {*ACC_COLUMNS, *GYRO_COLUMNS, *GYRO_DEG_COLUMNS, TIME_COLUMN}
    timing["extra_columns"] = [name for name in table.columns if name not in known]
    return _ImuRead(
        anchor_unix_s=float(stamps[0]),
        t_rel_s=t_rel_s,
        acc_mps2=acc,
        gyr_rps=gyr_rps,
        gyro_unit=unit,
        gyro_unit_source=unit_source,
        repairs=[*table.repairs, *repairs],
        extra=timing,
    )


def _gyro_from_table(
    table: NumericTable, options: DdrOptions
) -> tuple[FloatArray, GyroUnit, str, list[str]]:
    """Explicit deg columns first, then the rad-named columns with magnitude detection."""
    if all(table.has(name) for name in GYRO_DEG_COLUMNS) and options.gyro_unit is None:
        deg = np.column_stack([table.column(name) for name in GYRO_DEG_COLUMNS])
        repairs = _check_twin_gyro_columns(table, deg)
        return np.deg2rad(deg), "deg/s", "column", repairs
    if not all(table.has(name) for name in GYRO_COLUMNS):
        raise DataError(
            f"no gyro columns: expected {list(GYRO_COLUMNS)} or {list(GYRO_DEG_COLUMNS)} "
            f"(header has {list(table.columns)})",
            source=table.source,
            line=1,
        )
    gyr = np.column_stack([table.column(name) for name in GYRO_COLUMNS])
    if options.gyro_unit is not None:
        return _to_rps(gyr, options.gyro_unit), options.gyro_unit, "declared", []
    if gyro_looks_like_deg_per_s(gyr):
        repair = log_repair(
            table.source,
            "columns gyro_x..z are named as rad/s but hold deg/s (rates above 20 'rad/s'); "
            "converted from deg/s. Override with gyro_unit='rad/s' (CLI: --gyro-unit rad/s).",
        )
        return np.deg2rad(gyr), "deg/s", "detected", [repair]
    return gyr, "rad/s", "column", []


def _to_rps(gyr: FloatArray, unit: GyroUnit) -> FloatArray:
    return np.deg2rad(gyr) if unit == "deg/s" else gyr


def _check_twin_gyro_columns(table: NumericTable, deg: FloatArray) -> list[str]:
    """When a file has both deg and rad columns, say so if they disagree (deg ones are used)."""
    if not all(table.has(name) for name in GYRO_COLUMNS):
        return []
    rad = np.column_stack([table.column(name) for name in GYRO_COLUMNS])
    mismatch = np.abs(np.deg2rad(deg) - rad) > 1e-3 + 1e-3 * np.abs(rad)
    if not mismatch.any():
        return []
    row = int(np.argwhere(mismatch)[0][0])
    return [
        log_repair(
            table.source,
            f"line {table.line_of_row(row)}: gyro_*_deg and gyro_* columns disagree "
            f"on {int(mismatch.any(axis=1).sum())} rows; the explicit deg/s columns are used",
        )
    ]


def _imu_times(
    table: NumericTable, stamps: FloatArray, options: DdrOptions
) -> tuple[FloatArray, dict[str, Any]]:
    whole = is_whole_second(stamps)
    table.check_increasing(TIME_COLUMN, strict=not whole)
    if not whole:
        return stamps, {"timestamps": "fractional"}
    rounding = options.stamp_rounding or _layout_rounding(table)
    times = rebuild_whole_second_times(stamps, options.nominal_rate_hz, rounding)
    return times, {
        "timestamps": "whole_seconds",
        "stamp_rounding": rounding,
        "timing_worst_case_error_s": worst_case_error_s(stamps, options.nominal_rate_hz),
    }


def _layout_rounding(table: NumericTable) -> StampRounding:
    """The export with both deg and rad gyro columns rounds to the nearest second."""
    both = all(table.has(name) for name in (*GYRO_DEG_COLUMNS, *GYRO_COLUMNS))
    return "nearest" if both else "floor"


def _check_acc_unit(acc: FloatArray, source: str) -> None:
    if acc_unit_from_magnitude(acc) == "g":
        log_repair(
            source,
            "accelerometer columns are expected in m/s² but |f| is about 1: the file looks "
            "like it holds g; values are used as m/s² as declared",
        )


def _read_gnss_file(path: Path) -> tuple[FloatArray, FloatArray, list[str]]:
    table = read_numeric_table(path, required=GNSS_COLUMNS)
    t = table.check_increasing("timestamp", strict=False)
    pos = np.column_stack([table.column(name) for name in GNSS_COLUMNS[1:]])
    t, pos, repairs = _repair_repeated_epochs(table, t, pos)
    return t, pos, repairs


def _repair_repeated_epochs(
    table: NumericTable, t: FloatArray, pos: FloatArray
) -> tuple[FloatArray, FloatArray, list[str]]:
    """Re-time, or drop, fixes whose stamp repeats the previous one (module docstring)."""
    t = t.copy()
    keep = np.ones(len(t), dtype=bool)
    repairs: list[str] = []
    for row in np.flatnonzero(np.diff(t) == 0) + 1:
        line = table.line_of_row(int(row))
        if np.array_equal(pos[row], pos[row - 1]):
            keep[row] = False
            action = "dropped an exact duplicate fix"
        elif row + 1 < len(t) and t[row + 1] - t[row] == 2.0:
            t[row] += 1.0
            action = f"moved the fix to the empty second {t[row]:.0f}"
        elif row >= 2 and keep[row - 1] and t[row - 1] - t[row - 2] == 2.0:
            t[row - 1] -= 1.0
            action = f"moved the previous fix to the empty second {t[row - 1]:.0f}"
        else:
            keep[row] = False
            action = "dropped the later of two fixes with the same stamp"
        repairs.append(log_repair(table.source, f"line {line}: repeated GNSS stamp; {action}"))
    return t[keep], pos[keep], repairs


def _origin_from_nmea(path: Path) -> tuple[tuple[float, float, float] | None, list[str]]:
    """The first valid fix of ``gps.txt`` as the geodetic origin, when the file is there."""
    if not path.is_file():
        return None, []
    from dogdr.io.nmea import read_nmea

    try:
        fixes = read_nmea(path)
    except DataError as exc:
        return None, [log_repair(str(path), f"ignored the NMEA log: {exc}")]
    origin = (float(fixes.lat_deg[0]), float(fixes.lon_deg[0]), float(fixes.alt_m[0]))
    return origin, list(fixes.repairs)


# --- writing -----------------------------------------------------------------------------


def write_ddr_recording(recording: Recording, folder: Path, *, nmea: bool = False) -> Path:
    """Write ``recording`` in the authors' layout (rad/s gyro, fractional Unix stamps).

    GNSS comes from ``recording.gnss`` when present, else from the ground truth. ``nmea``
    also writes ``gps.txt`` (needs ``meta.origin_lla``). Every file is written atomically.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    epoch = recording.meta.epoch_unix_s or 0.0
    if recording.imu is not None:
        _write_imu_csv(recording.imu, folder / IMU_FILE, epoch)
    fixes = recording.gnss or recording.ground_truth
    if fixes is not None:
        _write_gnss_csv(fixes, folder / GNSS_FILE, epoch)
        if nmea:
            _write_nmea_log(recording, fixes, folder / NMEA_FILE, epoch)
    return folder


def _write_imu_csv(imu: ImuData, path: Path, epoch_unix_s: float) -> None:
    columns = np.column_stack([imu.acc_mps2, imu.gyr_rps, imu.t_s + epoch_unix_s])
    names = (*ACC_COLUMNS, *GYRO_COLUMNS, TIME_COLUMN)
    atomic_savetxt(path, columns, names, ["%.10g"] * 6 + ["%.6f"])


def _write_gnss_csv(track: Track, path: Path, epoch_unix_s: float) -> None:
    down = track.pos_m[:, 2] if track.has_down else np.zeros(track.n_samples)
    columns = np.column_stack([track.t_s + epoch_unix_s, track.north_east_m, down])
    atomic_savetxt(path, columns, GNSS_COLUMNS, ["%.6f"] + ["%.9g"] * 3)


def _write_nmea_log(recording: Recording, fixes: Track, path: Path, epoch_unix_s: float) -> None:
    from dogdr.geo import ned_to_lla
    from dogdr.io.nmea import write_nmea

    if recording.meta.origin_lla is None:
        raise DataError(
            "writing gps.txt needs a geodetic origin (meta.origin_lla)",
            source=recording.meta.source,
            field="origin_lla",
        )
    lla = ned_to_lla(fixes.pos_m, recording.meta.origin_lla)
    write_nmea(path, fixes.t_s + epoch_unix_s, lla[:, 0], lla[:, 1], lla[:, 2])
