"""Generic IMU CSV: column map, declared units, contradictions warned."""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import pytest

from dogdr import DataError
from dogdr.io.generic import ColumnMap, CsvUnits, read_imu_csv

COLUMNS = ColumnMap.parse("t=time,acc=ax;ay;az,gyr=gx;gy;gz")


def write(path: Path, t: np.ndarray, acc: np.ndarray, gyr: np.ndarray) -> Path:
    rows = np.column_stack([t, acc, gyr])
    header = "time,ax,ay,az,gx,gy,gz"
    np.savetxt(path, rows, fmt=["%.3f"] + ["%.10g"] * 6, delimiter=",", header=header,
               comments="")
    return path


def signals(n: int = 400) -> tuple[np.ndarray, np.ndarray]:
    k = np.arange(n)
    acc = np.column_stack([0.1 * np.sin(k / 9), 0.05 * np.cos(k / 7), np.full(n, 1.0)])
    gyr = np.column_stack([np.sin(k / 20), np.cos(k / 30), 0.5 * np.sin(k / 11)]) * 30.0
    return acc, gyr  # acc in g, gyr in deg/s


def test_units_are_converted_to_si(tmp_path: Path) -> None:
    acc_g, gyr_dps = signals()
    t_ms = 1.7e12 + np.arange(len(acc_g)) * 10.0
    path = write(tmp_path / "log.csv", t_ms, acc_g, gyr_dps)
    rec = read_imu_csv(path, COLUMNS, CsvUnits(acc="g", gyr="deg/s", time="ms"))
    assert rec.imu is not None
    np.testing.assert_allclose(rec.imu.acc_mps2, acc_g * 9.80665, rtol=1e-9)
    np.testing.assert_allclose(rec.imu.gyr_rps, np.deg2rad(gyr_dps), rtol=1e-9)
    assert rec.imu.rate_hz == pytest.approx(100.0)
    assert rec.meta.epoch_unix_s == pytest.approx(1.7e9)
    assert rec.name == "log"


def test_sample_index_time_needs_a_rate(tmp_path: Path) -> None:
    acc_g, gyr_dps = signals()
    path = write(tmp_path / "log.csv", np.arange(len(acc_g), dtype=float), acc_g, gyr_dps)
    rec = read_imu_csv(path, COLUMNS, CsvUnits(acc="g", gyr="deg/s", time="index", rate_hz=400))
    assert rec.imu is not None and rec.imu.rate_hz == pytest.approx(400.0)
    assert rec.meta.epoch_unix_s is None
    with pytest.raises(DataError, match="rate_hz"):
        read_imu_csv(path, COLUMNS, CsvUnits(acc="g", gyr="deg/s", time="index"))


def test_g_declared_as_mps2_is_warned(tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    acc_g, gyr_dps = signals()
    path = write(tmp_path / "log.csv", np.arange(len(acc_g)) / 100.0, acc_g, np.deg2rad(gyr_dps))
    with caplog.at_level(logging.WARNING, logger="dogdr"):
        rec = read_imu_csv(path, COLUMNS, CsvUnits(acc="m/s^2"))
    assert "looks like g" in caplog.text and "log.csv" in caplog.text
    assert rec.imu is not None
    np.testing.assert_allclose(rec.imu.acc_mps2, acc_g, rtol=1e-9)  # kept as declared


def test_deg_declared_as_rad_is_warned(tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    acc_g, gyr_dps = signals()
    path = write(tmp_path / "log.csv", np.arange(len(acc_g)) / 100.0, acc_g * 9.8, gyr_dps)
    with caplog.at_level(logging.WARNING, logger="dogdr"):
        read_imu_csv(path, COLUMNS, CsvUnits())
    assert "looks like deg/s" in caplog.text


def test_missing_column_names_it(tmp_path: Path) -> None:
    acc_g, gyr_dps = signals()
    path = write(tmp_path / "log.csv", np.arange(len(acc_g)) / 100.0, acc_g, gyr_dps)
    columns = ColumnMap(t="time", acc=("ax", "ay", "AZ"), gyr=("gx", "gy", "gz"))
    with pytest.raises(DataError, match="missing column") as info:
        read_imu_csv(path, columns)
    assert info.value.line == 1


@pytest.mark.parametrize("text", ["t=time", "t=time,acc=a;b,gyr=x;y;z", "t=time,acc,gyr=x;y;z"])
def test_bad_column_map(text: str) -> None:
    with pytest.raises(DataError):
        ColumnMap.parse(text)
