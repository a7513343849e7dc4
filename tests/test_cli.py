"""The dogdr command line, end to end on files written into tmp_path."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from dogdr.cli import app
from dogdr.io import load, load_one
from dogdr.summary import SUMMARY_KEYS

runner = CliRunner()


def invoke(*args: str) -> str:
    result = runner.invoke(app, list(args))
    assert result.exit_code == 0, result.output
    return result.stdout


def info_json(path: Path) -> list[dict[str, object]]:
    out = invoke("info", str(path), "--json")
    parsed: list[dict[str, object]] = json.loads(out[out.index("["):])
    return parsed


def test_simulate_then_info_json(tmp_path: Path) -> None:
    out = tmp_path / "sim"
    invoke("simulate", "--subject", "dog", "--count", "3", "--seed", "7", "--out", str(out),
           "--duration-s", "30")
    items = info_json(out)
    assert [item["name"] for item in items] == ["sim_dog_000", "sim_dog_001", "sim_dog_002"]
    for item in items:
        assert tuple(item) == SUMMARY_KEYS
        assert item["has_imu"] is True and item["gyro_unit"] == "rad/s"
        assert item["imu_rate_hz"] == pytest.approx(125.0)
        assert item["duration_s"] == pytest.approx(30.0, abs=0.01)
        assert item["stationary_start"] is True
        assert float(item["gt_length_m"]) > 5.0  # type: ignore[arg-type]


def test_simulate_is_deterministic(tmp_path: Path) -> None:
    for name in ("a", "b"):
        invoke("simulate", "--count", "1", "--seed", "3", "--duration-s", "20",
               "--out", str(tmp_path / name))
    first = (tmp_path / "a" / "sim_dog_000" / "imu.csv").read_bytes()
    assert first == (tmp_path / "b" / "sim_dog_000" / "imu.csv").read_bytes()


def test_robot_in_the_authors_layout(tmp_path: Path) -> None:
    out = tmp_path / "robot"
    invoke("simulate", "--subject", "robot", "--count", "1", "--seed", "2", "--duration-s", "20",
           "--layout", "ddr", "--out", str(out))
    folder = out / "sim_robot_000"
    assert sorted(p.name for p in folder.iterdir()) == [
        "gps.txt", "gps_converted.csv", "imu_converted.csv"
    ]
    rec = load_one(folder)
    assert rec.meta.origin_lla is not None and rec.imu is not None
    assert rec.imu.rate_hz == pytest.approx(100.0, rel=1e-3)


def test_convert_ddr_to_dogdr_and_export_gt(tmp_path: Path) -> None:
    src = tmp_path / "ddr"
    invoke("simulate", "--count", "1", "--seed", "4", "--duration-s", "20", "--layout", "ddr",
           "--out", str(src))
    out = tmp_path / "native"
    gpx = tmp_path / "gt.gpx"
    invoke("convert", str(src / "sim_dog_000"), str(out), "--gt-out", str(gpx))
    original, converted = load_one(src / "sim_dog_000"), load_one(out / "sim_dog_000")
    assert original.imu is not None and converted.imu is not None
    np.testing.assert_allclose(converted.imu.acc_mps2, original.imu.acc_mps2, rtol=1e-9)
    assert converted.meta.origin_lla == original.meta.origin_lla
    assert "<trkpt" in gpx.read_text()


def test_convert_generic_csv(tmp_path: Path) -> None:
    n = 300
    t_ms = np.arange(n) * 10.0
    rows = np.column_stack([t_ms, np.zeros((n, 2)), np.ones(n), np.zeros((n, 3))])
    csv = tmp_path / "phone.csv"
    np.savetxt(csv, rows, delimiter=",", header="ms,ax,ay,az,gx,gy,gz", comments="", fmt="%.6g")
    gt = tmp_path / "gt.csv"
    gt.write_text("t_s,north_m,east_m\n0,0,0\n1,1,0\n2,2,0\n")
    invoke("convert", str(csv), str(tmp_path / "out"), "--columns",
           "t=ms,acc=ax;ay;az,gyr=gx;gy;gz", "--acc-unit", "g", "--time-unit", "ms",
           "--gt", str(gt))
    rec = load_one(tmp_path / "out" / "phone")
    assert rec.imu is not None and rec.ground_truth is not None
    assert rec.imu.acc_mps2[0, 2] == pytest.approx(9.80665)
    assert rec.imu.rate_hz == pytest.approx(100.0)
    assert rec.ground_truth.path_length_m == pytest.approx(2.0)


def test_bad_input_is_one_clear_line_and_exit_2(tmp_path: Path) -> None:
    folder = tmp_path / "traj1"
    folder.mkdir()
    (folder / "imu_converted.csv").write_text("acc_x,acc_y\n1,oops\n")
    result = runner.invoke(app, ["info", str(folder)])
    assert result.exit_code == 2
    assert "imu_converted.csv" in result.output and "Traceback" not in result.output
    missing = runner.invoke(app, ["info", str(tmp_path / "nothing")])
    assert missing.exit_code == 2 and "no such file or folder" in missing.output


def test_dataset_folder_of_mixed_layouts(tmp_path: Path) -> None:
    invoke("simulate", "--count", "2", "--seed", "5", "--duration-s", "15", "--out",
           str(tmp_path / "ds"))
    invoke("simulate", "--count", "1", "--seed", "6", "--duration-s", "15", "--layout", "ddr",
           "--out", str(tmp_path / "ds2"))
    (tmp_path / "ds2" / "sim_dog_000").rename(tmp_path / "ds" / "traj1")
    assert [rec.name for rec in load(tmp_path / "ds")] == ["sim_dog_000", "sim_dog_001", "traj1"]


@pytest.mark.parametrize("command", ["simulate", "info", "convert"])
def test_help_names_units(command: str) -> None:
    result = runner.invoke(app, [command, "--help"])
    assert result.exit_code == 0
    if command == "simulate":
        assert "[s]" in result.output
    if command == "convert":
        assert "m/s^2" in result.output and "[Hz]" in result.output


def test_track_writes_a_track_and_a_plot(tmp_path: Path) -> None:
    invoke("simulate", "--count", "2", "--seed", "8", "--duration-s", "40", "--out",
           str(tmp_path / "ds"))
    out, png = tmp_path / "track.csv", tmp_path / "track.png"
    invoke("track", str(tmp_path / "ds" / "sim_dog_001"), "--method", "mb", "--calibration",
           str(tmp_path / "ds" / "sim_dog_000"), "--out", str(out), "--plot", str(png))
    from dogdr.io.export import read_track_csv

    track = read_track_csv(out)
    assert track.n_samples > 10 and np.isfinite(track.pos_m).all()
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    invoke("track", str(tmp_path / "ds" / "sim_dog_001"), "--method", "ins", "--out",
           str(tmp_path / "ins.tum"))
    assert len((tmp_path / "ins.tum").read_text().splitlines()) > 1000


def test_evaluate_writes_results_table_and_figures(tmp_path: Path) -> None:
    invoke("simulate", "--count", "3", "--seed", "9", "--duration-s", "40", "--out",
           str(tmp_path / "ds"))
    out = tmp_path / "eval"
    invoke("evaluate", str(tmp_path / "ds"), "--methods", "ins,mb", "--calibrate-on",
           "sim_dog_000", "--test", "sim_dog_001,sim_dog_002", "--alignment", "start",
           "--alignment", "endpoint", "--out", str(out))
    rows = json.loads((out / "results.json").read_text())
    assert len(rows) == 2 * 2 * 2  # recordings x methods x alignments
    from dogdr.evaluation import RESULT_KEYS

    assert all(tuple(row) == RESULT_KEYS for row in rows)
    assert {row["alignment"] for row in rows} == {"start", "endpoint"}
    assert all(row["prmse_m"] >= 0 and row["length_gt_m"] > 10 for row in rows)
    assert all(39.0 < row["duration_s"] <= 40.0 for row in rows)
    markdown = (out / "results.md").read_text()
    assert "| Trajectory | INS PRMSE [m] |" in markdown and "**mean**" in markdown
    assert sorted(p.name for p in out.glob("*.png")) == ["sim_dog_001.png", "sim_dog_002.png"]


def test_evaluate_unknown_recording_is_a_clear_error(tmp_path: Path) -> None:
    invoke("simulate", "--count", "1", "--seed", "9", "--duration-s", "20", "--out",
           str(tmp_path / "ds"))
    result = runner.invoke(app, ["evaluate", str(tmp_path / "ds"), "--calibrate-on", "nope",
                                 "--out", str(tmp_path / "eval")])
    assert result.exit_code == 2 and "no recording named ['nope']" in result.output


def test_track_without_calibration_uses_the_default_k(tmp_path: Path) -> None:
    invoke("simulate", "--count", "1", "--seed", "2", "--duration-s", "20", "--out",
           str(tmp_path / "ds"))
    invoke("track", str(tmp_path / "ds" / "sim_dog_000"), "--out", str(tmp_path / "t.geojson"))
    assert json.loads((tmp_path / "t.geojson").read_text())["type"] == "FeatureCollection"
