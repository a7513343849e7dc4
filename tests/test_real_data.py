"""The real DogMotion recordings in ../shared/data/ddr_real_dog (skipped when absent).

Expected GNSS path lengths are the "GNSS file" column of that folder's README; the gyro
units are DESIGN.md §2's table (traj10/11 hold both units: the explicit deg/s columns win).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from dogdr.cli import app
from dogdr.summary import SUMMARY_KEYS

README_LENGTH_M = {
    "traj1": 76.1, "traj2": 80.4, "traj3": 41.1, "traj4": 71.9, "traj5": 110.1,
    "traj6": 95.6, "traj7": 61.9, "traj8": 79.8, "traj9": 97.0, "traj10": 118.3,
    "traj11": 119.5, "traj12": 100.8, "traj13": 103.9,
}
DESIGN_GYRO_UNIT = {
    **{f"traj{i}": "rad/s" for i in (1, 2, 3, 4, 5, 6, 7, 8)},
    **{f"traj{i}": "deg/s" for i in (9, 10, 11, 12, 13)},
}


@pytest.fixture(scope="module")
def info_json(real_dog_dir: Path) -> list[dict[str, object]]:
    result = CliRunner().invoke(app, ["info", str(real_dog_dir), "--json"])
    assert result.exit_code == 0, result.output
    start = result.stdout.index("[")
    parsed: list[dict[str, object]] = json.loads(result.stdout[start:])
    return parsed


def test_info_reads_every_folder(info_json: list[dict[str, object]], real_dog_dir: Path) -> None:
    folders = sorted(p.name for p in real_dog_dir.iterdir() if p.is_dir())
    assert sorted(str(item["name"]) for item in info_json) == folders
    for item in info_json:
        assert tuple(item) == SUMMARY_KEYS


def test_gt_lengths_match_the_readme(info_json: list[dict[str, object]]) -> None:
    for item in info_json:
        expected = README_LENGTH_M[str(item["name"])]
        assert item["gt_length_m"] == pytest.approx(expected, abs=0.5), item


def test_imu_folders_report_125_hz_and_the_design_gyro_unit(
    info_json: list[dict[str, object]], real_dog_dir: Path
) -> None:
    for item in info_json:
        name = str(item["name"])
        has_file = (real_dog_dir / name / "imu_converted.csv").is_file()
        assert item["has_imu"] is has_file
        if has_file:
            assert item["imu_rate_hz"] == pytest.approx(125.0, abs=0.5), item
            assert item["gyro_unit"] == DESIGN_GYRO_UNIT[name], item
            assert float(item["duration_s"]) > 20.0  # type: ignore[arg-type]


def test_traj9_does_not_start_still(info_json: list[dict[str, object]]) -> None:
    by_name = {item["name"]: item for item in info_json}
    assert by_name["traj9"]["stationary_start"] is False  # |f| std 2.4 m/s² over 2 s
    assert by_name["traj3"]["stationary_start"] is True


def test_traj9_nmea_log_gives_the_geodetic_origin(real_dog_dir: Path) -> None:
    from dogdr.io import load_one

    rec = load_one(real_dog_dir / "traj9")
    assert rec.meta.origin_lla is not None
    lat, lon, _ = rec.meta.origin_lla
    assert 32.8 < lat < 32.9 and 35.2 < lon < 35.3  # 3252.78458 N, 03516.18925 E
    assert any("gps.txt" in repair for repair in rec.meta.repairs)  # the stray first byte


@pytest.fixture(scope="module")
def real_results(real_dog_dir: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("real_eval")
    result = CliRunner().invoke(app, [
        "evaluate", str(real_dog_dir), "--methods", "ins,mb", "--calibrate-on", "traj3",
        "--alignment", "start", "--alignment", "endpoint", "--out", str(out),
    ])
    assert result.exit_code == 0, result.output
    return out


def test_mb_on_real_data_calibrated_on_traj3(real_results: Path, real_dog_dir: Path) -> None:
    rows = json.loads((real_results / "results.json").read_text())
    with_imu = {p.name for p in real_dog_dir.iterdir() if (p / "imu_converted.csv").is_file()}
    assert {row["recording"] for row in rows} == with_imu - {"traj3"}  # k from traj3 only
    traj9 = next(r for r in rows if r["recording"] == "traj9" and r["method"] == "mb"
                 and r["alignment"] == "start")
    assert traj9["ade_m"] < 0.25 * traj9["length_gt_m"]  # measured: 11.6 m of 96.6 m
    assert (real_results / "traj9.png").is_file()


REAL_TRAIN = [f"traj{i}" for i in (1, 2, 3, 4, 5, 7, 8, 11, 12, 13)]  # paper train + extras
REAL_TEST = ["traj6", "traj9", "traj10"]


def test_protocol_training_names_are_the_paper_training_folders_and_extras() -> None:
    from dogdr.protocol import DOGMOTION

    assert DOGMOTION.training_names(with_extras=True) == REAL_TRAIN
    assert DOGMOTION.names(DOGMOTION.test) == REAL_TEST


def test_dl1_beats_mb_on_the_real_test_folders(real_dog_dir: Path) -> None:
    """Trained on the paper's training folders (plus traj2, traj5), fast preset, seed 0."""
    import os

    import numpy as np

    from dogdr.evaluation import evaluate, pick
    from dogdr.io import load
    from dogdr.methods.dl import DlEstimator
    from dogdr.methods.mb import MbEstimator
    from dogdr.nn.train import TrainConfig

    os.environ.setdefault("DOGDR_NO_PROGRESS", "1")
    recordings = load(real_dog_dir)
    mb = MbEstimator().fit(pick(recordings, ["traj3"]))
    dl1 = DlEstimator("dl1", TrainConfig.fast()).fit(pick(recordings, REAL_TRAIN))
    results = evaluate([mb, dl1], pick(recordings, REAL_TEST), ["start"])
    mean = {
        (method, key): np.mean([getattr(r.metrics["start"], key) for r in results
                                if r.method == method])
        for method in ("mb", "dl1") for key in ("ade_m", "prmse_m")
    }
    # measured (seed 0): DL1 ADE 7.4 m, PRMSE 21.7 m; MB-DDR ADE 16.7 m, PRMSE 31.4 m
    assert mean[("dl1", "ade_m")] < mean[("mb", "ade_m")], mean
    assert mean[("dl1", "prmse_m")] < mean[("mb", "prmse_m")], mean


def test_evaluate_with_the_dogmotion_protocol(real_dog_dir: Path, tmp_path: Path) -> None:
    out = tmp_path / "protocol"
    result = CliRunner().invoke(app, [
        "evaluate", str(real_dog_dir), "--methods", "mb", "--protocol", "dogmotion",
        "--out", str(out),
    ])
    assert result.exit_code == 0, result.output
    rows = json.loads((out / "results.json").read_text())
    assert [row["recording"] for row in rows] == ["traj6", "traj9", "traj10"]


def test_reproduce_quick_on_the_real_dog_data(real_dog_dir: Path, tmp_path: Path) -> None:
    import os

    os.environ.setdefault("DOGDR_NO_PROGRESS", "1")
    out = tmp_path / "reproduce"
    result = CliRunner().invoke(app, ["reproduce", "--dataset", "dogmotion", "--data",
                                      str(real_dog_dir), "--quick", "--out", str(out)])
    assert result.exit_code == 0, result.output
    markdown = (out / "results.md").read_text()
    for row in ("| traj6 (4) |", "| traj9 (7) |", "| traj10 (8) |", "| the paper (endpoint) |"):
        assert row in markdown
    assert "missing from the dataset (skipped): 11" in markdown  # paper trajectory 11
    record = json.loads((out / "run.json").read_text())
    assert record["splits"][0]["calibration"] == ["traj3"]
    assert "traj6" not in record["splits"][0]["train"]
