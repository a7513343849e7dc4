"""The DogMotion reader: the five IMU file variants, GNSS repairs and bad input.

Every fixture writes real files into tmp_path in the layout of the authors' dataset.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import pytest

from dogdr import DataError
from dogdr.io import load
from dogdr.io.ddr import DdrOptions, read_ddr_dataset, read_ddr_recording

EPOCH = 1756821804.0
RATE = 125.0
GYRO_RPS = np.array([0.3, -0.2, 0.5])


def imu_rows(n: int, start_s: float = EPOCH + 0.37) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    t = start_s + np.arange(n) / RATE
    acc = np.tile([0.1, -0.2, 9.81], (n, 1)) + 0.01 * np.sin(np.arange(n))[:, None]
    gyr = np.tile(GYRO_RPS, (n, 1)) * np.cos(np.arange(n) / 50)[:, None]
    return t, acc, gyr


def write_csv(path: Path, header: list[str], rows: np.ndarray, fmt: str = "%.9f") -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savetxt(path, rows, fmt=fmt, delimiter=",", header=",".join(header), comments="")
    return path


def write_gnss(folder: Path, t0: float = EPOCH, n: int = 8) -> Path:
    t = t0 + np.arange(n, dtype=float)
    pos = np.column_stack([np.arange(n) * 1.5, np.arange(n) * 0.5, np.zeros(n)])
    return write_csv(folder / "gps_converted.csv", ["timestamp", "north", "east", "down"],
                     np.column_stack([t, pos]))


STD = ["acc_x", "acc_y", "acc_z", "gyro_x", "gyro_y", "gyro_z", "timestamp"]


def test_fractional_rad_variant(tmp_path: Path) -> None:
    t, acc, gyr = imu_rows(800)
    write_csv(tmp_path / "traj1" / "imu_converted.csv", STD, np.column_stack([acc, gyr, t]))
    write_gnss(tmp_path / "traj1")
    rec = read_ddr_recording(tmp_path / "traj1")
    assert rec.imu is not None and rec.ground_truth is not None
    assert rec.meta.gyro_unit == "rad/s"
    assert rec.meta.epoch_unix_s == pytest.approx(t[0])
    np.testing.assert_allclose(rec.imu.t_s, t - t[0], atol=1e-6)
    np.testing.assert_allclose(rec.imu.gyr_rps, gyr, atol=1e-9)
    assert rec.imu.rate_hz == pytest.approx(RATE, rel=1e-4)
    assert rec.ground_truth.t_s[0] == pytest.approx(EPOCH - t[0])
    assert rec.ground_truth.path_length_m == pytest.approx(7 * np.hypot(1.5, 0.5))


def test_whole_second_variant_rebuilds_times(tmp_path: Path) -> None:
    t, acc, gyr = imu_rows(1000)
    write_csv(tmp_path / "traj2" / "imu_converted.csv", STD,
              np.column_stack([acc, gyr, np.floor(t)]))
    rec = read_ddr_recording(tmp_path / "traj2")
    assert rec.imu is not None
    assert rec.meta.extra["timestamps"] == "whole_seconds"
    assert rec.meta.extra["stamp_rounding"] == "floor"
    error = (rec.imu.t_s + rec.meta.epoch_unix_s) - t  # type: ignore[operator]
    assert np.max(np.abs(error)) <= rec.meta.extra["timing_worst_case_error_s"] + 1e-6
    assert rec.ground_truth is None


def test_delta_yaw_column_is_ignored_and_listed(tmp_path: Path) -> None:
    t, acc, gyr = imu_rows(600)
    rows = np.column_stack([acc, gyr, np.floor(t), np.full(len(t), -0.01)])
    write_csv(tmp_path / "traj4" / "imu_converted.csv", [*STD, "deltaYaw"], rows)
    rec = read_ddr_recording(tmp_path / "traj4")
    assert rec.meta.extra["extra_columns"] == ["deltaYaw"]
    assert rec.imu is not None
    np.testing.assert_allclose(rec.imu.gyr_rps, gyr, atol=1e-9)


def test_deg_under_rad_names_is_detected_with_a_warning(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    t, acc, gyr = imu_rows(800)
    gyr_deg = np.rad2deg(gyr) * 60  # a dog turning: up to ~1700 deg/s peaks, 30 rad/s
    write_csv(tmp_path / "traj9" / "imu_converted.csv", STD, np.column_stack([acc, gyr_deg, t]))
    with caplog.at_level(logging.WARNING, logger="dogdr"):
        rec = read_ddr_recording(tmp_path / "traj9")
    assert rec.meta.gyro_unit == "deg/s" and rec.meta.gyro_unit_source == "detected"
    assert "hold deg/s" in caplog.text and "imu_converted.csv" in caplog.text
    assert rec.imu is not None
    np.testing.assert_allclose(rec.imu.gyr_rps, np.deg2rad(gyr_deg), rtol=1e-8)
    forced = read_ddr_recording(tmp_path / "traj9", DdrOptions(gyro_unit="rad/s"))
    assert forced.meta.gyro_unit_source == "declared"
    assert forced.imu is not None
    np.testing.assert_allclose(forced.imu.gyr_rps, gyr_deg, rtol=1e-8)


def test_both_units_prefers_the_deg_columns_and_rounds_stamps(tmp_path: Path) -> None:
    t, acc, gyr = imu_rows(900)
    header = ["acc_x", "acc_y", "acc_z", "gyro_x_deg", "gyro_y_deg", "gyro_z_deg", "timestamp",
              "gyro_x", "gyro_y", "gyro_z"]
    rows = np.column_stack([acc, np.rad2deg(gyr), np.round(t), gyr])
    write_csv(tmp_path / "traj10" / "imu_converted.csv", header, rows)
    rec = read_ddr_recording(tmp_path / "traj10")
    assert rec.meta.gyro_unit == "deg/s" and rec.meta.gyro_unit_source == "column"
    assert rec.meta.extra["stamp_rounding"] == "nearest"
    assert rec.imu is not None
    error = (rec.imu.t_s + rec.meta.epoch_unix_s) - t  # type: ignore[operator]
    assert np.max(np.abs(error)) <= 0.004 + 1e-6
    np.testing.assert_allclose(rec.imu.gyr_rps, gyr, rtol=1e-7)


def test_gnss_only_folder_is_a_recording_without_imu(tmp_path: Path) -> None:
    write_gnss(tmp_path / "traj11")
    rec = read_ddr_recording(tmp_path / "traj11")
    assert rec.imu is None and not rec.has_imu
    assert rec.duration_s == pytest.approx(7.0)


def test_repeated_gnss_stamp_before_a_gap_is_moved_into_it(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    folder = tmp_path / "traj6"
    t = EPOCH + np.array([0, 1, 2, 2, 4, 5], dtype=float)
    pos = np.column_stack([np.arange(6.0), np.zeros(6), np.zeros(6)])
    write_csv(folder / "gps_converted.csv", ["timestamp", "north", "east", "down"],
              np.column_stack([t, pos]))
    with caplog.at_level(logging.WARNING, logger="dogdr"):
        rec = read_ddr_recording(folder)
    assert rec.ground_truth is not None
    np.testing.assert_allclose(rec.ground_truth.t_s, [0, 1, 2, 3, 4, 5])
    assert "line 5" in caplog.text and "empty second" in caplog.text
    assert len(rec.meta.repairs) == 1


def test_exact_duplicate_gnss_row_is_dropped(tmp_path: Path) -> None:
    folder = tmp_path / "traj7"
    t = EPOCH + np.array([0, 1, 1, 2], dtype=float)
    pos = np.array([[0, 0, 0], [1, 0, 0], [1, 0, 0], [2, 0, 0]], dtype=float)
    write_csv(folder / "gps_converted.csv", ["timestamp", "north", "east", "down"],
              np.column_stack([t, pos]))
    rec = read_ddr_recording(folder)
    assert rec.ground_truth is not None and rec.ground_truth.n_samples == 3


def test_imu_and_gnss_not_overlapping_is_an_error(tmp_path: Path) -> None:
    t, acc, gyr = imu_rows(500)
    folder = tmp_path / "traj3"
    write_csv(folder / "imu_converted.csv", STD, np.column_stack([acc, gyr, t]))
    write_gnss(folder, t0=EPOCH + 3600.0)
    with pytest.raises(DataError, match="do not overlap in time"):
        read_ddr_recording(folder)


def test_timestamps_going_backwards_name_the_line(tmp_path: Path) -> None:
    t, acc, gyr = imu_rows(300)
    t[120] = t[100]
    write_csv(tmp_path / "traj5" / "imu_converted.csv", STD, np.column_stack([acc, gyr, t]))
    with pytest.raises(DataError) as info:
        read_ddr_recording(tmp_path / "traj5")
    assert info.value.line == 122 and info.value.field == "timestamp"
    assert "imu_converted.csv" in str(info.value) and "backwards" in str(info.value)


def test_whole_second_stamps_going_backwards(tmp_path: Path) -> None:
    t, acc, gyr = imu_rows(500)
    stamps = np.floor(t)
    stamps[300:] -= 2.0
    write_csv(tmp_path / "traj8" / "imu_converted.csv", STD, np.column_stack([acc, gyr, stamps]))
    with pytest.raises(DataError, match="backwards") as info:
        read_ddr_recording(tmp_path / "traj8")
    assert info.value.line == 302


def test_missing_gyro_columns(tmp_path: Path) -> None:
    t, acc, _ = imu_rows(100)
    write_csv(tmp_path / "trajX" / "imu_converted.csv", ["acc_x", "acc_y", "acc_z", "timestamp"],
              np.column_stack([acc, t]))
    with pytest.raises(DataError, match="no gyro columns"):
        read_ddr_recording(tmp_path / "trajX")


def test_dataset_is_read_in_natural_order(tmp_path: Path) -> None:
    for name in ("traj10", "traj2", "traj1"):
        write_gnss(tmp_path / name)
    (tmp_path / "notes").mkdir()
    names = [rec.name for rec in read_ddr_dataset(tmp_path)]
    assert names == ["traj1", "traj2", "traj10"]
    assert [rec.name for rec in load(tmp_path)] == names


def test_not_a_recording_folder(tmp_path: Path) -> None:
    with pytest.raises(DataError, match="not a DogMotion recording folder"):
        read_ddr_recording(tmp_path)
    with pytest.raises(DataError, match="neither a recording nor a dataset folder"):
        load(tmp_path)
