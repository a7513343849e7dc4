"""Bad input in comma-separated files: each case gives a DataError naming file and line,
or a logged, documented repair."""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import pytest

from dogdr import DataError
from dogdr.io._table import read_numeric_table
from dogdr.io.ddr import read_ddr_recording

HEADER = "acc_x,acc_y,acc_z,gyro_x,gyro_y,gyro_z,timestamp"


def good_lines(n: int = 300) -> list[str]:
    t0 = 1756821804.25
    return [f"0.1,-0.2,9.81,0.01,0.02,-0.03,{t0 + i / 125:.6f}" for i in range(n)]


def write_imu(tmp_path: Path, lines: list[str], header: str = HEADER) -> Path:
    folder = tmp_path / "traj1"
    folder.mkdir(exist_ok=True)
    (folder / "imu_converted.csv").write_text("\n".join([header, *lines]) + "\n")
    return folder


def test_empty_file(tmp_path: Path) -> None:
    folder = tmp_path / "traj1"
    folder.mkdir()
    (folder / "imu_converted.csv").write_text("")
    with pytest.raises(DataError, match="empty file") as info:
        read_ddr_recording(folder)
    assert "imu_converted.csv" in str(info.value)


def test_header_only(tmp_path: Path) -> None:
    folder = write_imu(tmp_path, [])
    with pytest.raises(DataError, match="header only") as info:
        read_ddr_recording(folder)
    assert info.value.line == 2


def test_truncated_last_line_is_dropped_and_logged(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    lines = good_lines()
    folder = write_imu(tmp_path, [*lines, "0.1,-0.2,9.8"])
    with caplog.at_level(logging.WARNING, logger="dogdr"):
        rec = read_ddr_recording(folder)
    assert rec.imu is not None and rec.imu.n_samples == len(lines)
    assert "line 302" in caplog.text and "truncated last line" in caplog.text
    assert any("truncated" in repair for repair in rec.meta.repairs)


def test_truncated_line_in_the_middle_is_an_error(tmp_path: Path) -> None:
    lines = good_lines()
    lines[10] = "0.1,-0.2"
    with pytest.raises(DataError, match="2 fields, the header has 7") as info:
        read_ddr_recording(write_imu(tmp_path, lines))
    assert info.value.line == 12


def test_extra_field(tmp_path: Path) -> None:
    lines = good_lines()
    lines[5] += ",7"
    with pytest.raises(DataError) as info:
        read_ddr_recording(write_imu(tmp_path, lines))
    assert info.value.line == 7


def test_non_numeric_cell_names_line_and_field(tmp_path: Path) -> None:
    lines = good_lines()
    lines[41] = lines[41].replace("0.02", "0.0x2")
    with pytest.raises(DataError, match=r"non-numeric value '0\.0x2'") as info:
        read_ddr_recording(write_imu(tmp_path, lines))
    assert (info.value.line, info.value.field) == (43, "gyro_y")


@pytest.mark.parametrize("bad", ["nan", "inf", "-inf", "NaN"])
def test_nan_or_inf_names_line_and_field(tmp_path: Path, bad: str) -> None:
    lines = good_lines()
    lines[99] = lines[99].replace("9.81", bad)
    with pytest.raises(DataError, match="non-finite") as info:
        read_ddr_recording(write_imu(tmp_path, lines))
    assert (info.value.line, info.value.field) == (101, "acc_z")


def test_empty_cell_is_an_error_with_line(tmp_path: Path) -> None:
    lines = good_lines()
    lines[3] = lines[3].replace("-0.2", "")
    with pytest.raises(DataError) as info:
        read_ddr_recording(write_imu(tmp_path, lines))
    assert (info.value.line, info.value.field) == (5, "acc_y")


def test_blank_lines_do_not_shift_line_numbers(tmp_path: Path) -> None:
    lines = good_lines()
    lines[20] = lines[20].replace("0.01", "oops")
    lines.insert(5, "")
    with pytest.raises(DataError) as info:
        read_ddr_recording(write_imu(tmp_path, lines))
    assert info.value.line == 23


def test_first_line_not_a_header(tmp_path: Path) -> None:
    lines = good_lines()
    with pytest.raises(DataError, match="not a header") as info:
        read_ddr_recording(write_imu(tmp_path, lines[1:], header=lines[0]))
    assert info.value.line == 1


def test_binary_garbage(tmp_path: Path) -> None:
    path = tmp_path / "x.csv"
    path.write_bytes(b"a,b\n1,2\n\xff\xfe\x00\n")
    with pytest.raises(DataError, match="not UTF-8") as info:
        read_numeric_table(path)
    assert info.value.line == 3


def test_missing_file() -> None:
    with pytest.raises(DataError, match="file not found"):
        read_numeric_table(Path("/nonexistent/imu.csv"))


def test_fast_path_and_slow_path_agree(tmp_path: Path) -> None:
    lines = good_lines(50)
    path = tmp_path / "a.csv"
    path.write_text("\n".join([HEADER, *lines]) + "\n")
    fast = read_numeric_table(path)
    path.write_text("\n".join([HEADER, *lines, "1,2"]) + "\n")  # forces the slow path
    slow = read_numeric_table(path)
    np.testing.assert_array_equal(fast.values, slow.values)
