"""dogdr info / evaluate on robot data: a zarr mission, ROS bags, a folder of missions."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from dogdr.cli import app
from dogdr.io import load
from dogdr.sim import default_config, simulate_with_truth
from dogdr.summary import SUMMARY_KEYS

zarr = pytest.importorskip("zarr")
rosbags = pytest.importorskip("rosbags")

import test_grandtour  # noqa: E402  (fixture writers of the reader tests, same folder)
import test_rosbag  # noqa: E402

runner = CliRunner()


def info_json(path: Path) -> list[dict[str, object]]:
    result = runner.invoke(app, ["info", str(path), "--json"])
    assert result.exit_code == 0, result.output
    return json.loads(result.stdout[result.stdout.index("["):])  # type: ignore[no-any-return]


@pytest.fixture(scope="module")
def missions(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder of missions: a zarr mission, a split-by-sensor bag mission, a single bag."""
    root = tmp_path_factory.mktemp("missions")
    test_grandtour.write_mission(root, "2024-11-11-12-42-47")
    sim = simulate_with_truth(default_config("robot", duration_s=20.0), seed=11)
    store = test_rosbag.ROS1
    split = root / "2024-11-14-09-00-00"
    split.mkdir()
    test_rosbag.write_ros1(split / "2024-11-14-09-00-00_cpt7_imu.bag",
                           [test_rosbag.imu_topic(sim, store)])
    test_rosbag.write_ros1(split / "2024-11-14-09-00-00_cpt7_ie_tc.bag",
                           [test_rosbag.odom_topic(sim, store)])
    test_rosbag.write_ros1(root / "single.bag",
                           [test_rosbag.imu_topic(sim, store), test_rosbag.odom_topic(sim, store)])
    return root


def test_info_json_on_a_zarr_mission_and_a_bag(missions: Path) -> None:
    for path in (missions / "2024-11-11-12-42-47", missions / "single.bag"):
        (item,) = info_json(path)
        assert tuple(item) == SUMMARY_KEYS
        assert item["has_imu"] is True and item["gyro_unit"] == "rad/s"
        assert item["imu_rate_hz"] == pytest.approx(100.0, rel=1e-3)
        assert float(item["gt_length_m"]) > 1.0  # type: ignore[arg-type]


def test_a_folder_of_missions(missions: Path) -> None:
    names = [item["name"] for item in info_json(missions)]
    assert names == ["2024-11-11-12-42-47", "2024-11-14-09-00-00", "single"]
    split, single = load(missions / "2024-11-14-09-00-00")[0], load(missions / "single.bag")[0]
    assert split.imu is not None and single.imu is not None
    assert split.imu.n_samples == single.imu.n_samples  # the split bags read as one mission
    assert split.ground_truth is not None and split.ground_truth.path_length_m == pytest.approx(
        single.ground_truth.path_length_m  # type: ignore[union-attr]
    )


def test_evaluate_with_the_grandtour_protocol(missions: Path, tmp_path: Path) -> None:
    mapping = tmp_path / "map.csv"
    mapping.write_text("paper,recording\n12,2024-11-11-12-42-47\n7,2024-11-14-09-00-00\n"
                       "16,single\n")
    out = tmp_path / "eval"
    result = runner.invoke(app, ["evaluate", str(missions), "--methods", "ins,mb",
                                 "--protocol", "grandtour", "--mapping", str(mapping),
                                 "--out", str(out)])
    assert result.exit_code == 0, result.output
    rows = json.loads((out / "results.json").read_text())
    assert sorted({row["recording"] for row in rows}) == ["2024-11-14-09-00-00", "single"]
    assert "17 (no recording mapped)" in " ".join(result.output.split())  # rich wraps lines
