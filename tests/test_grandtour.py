"""GrandTour zarr missions: round trip from a simulated robot, lazy loading, damage.

Each fixture mission is written with the zarr library (format 2) in the GrandTour layout
from ``simulate_with_truth(default_config("robot", duration_s=30.0), seed=...)``.
"""

from __future__ import annotations

import logging
import os
import shutil
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import zarr

from dogdr.errors import DataError
from dogdr.io.grandtour import (
    GrandTourOptions,
    is_zarr_mission,
    list_topics,
    parse_transform,
    read_yaml_scalars,
    read_zarr_mission,
)
from dogdr.sim import SimResult, default_config, simulate_with_truth

SEED = 11
GT_STRIDE = 5  # odometry at 20 Hz from the 100 Hz truth
IMU_CHUNK = 1000
QZ90_XYZW = [0.0, 0.0, np.sqrt(0.5), np.sqrt(0.5)]  # 90° about z
TRANSFORM = {"translation": [0.1, -0.2, 0.3], "rotation": QZ90_XYZW, "base_frame": "base"}
TOPICS = (
    "adis_imu",
    "anymal_imu",
    "cpt7_ie_rt_odometry",
    "cpt7_ie_tc_odometry",
    "cpt7_imu",
    "hesai_points",
    "navsatfix_cpt7_ie_tc",
)
RT_OFFSET_ENU_M = np.array([0.01, 0.02, 0.03])


@cache
def sim() -> SimResult:
    return simulate_with_truth(default_config("robot", duration_s=30.0), seed=SEED)


def _epoch_s() -> float:
    epoch = sim().recording.meta.epoch_unix_s
    assert epoch is not None
    return float(epoch)


def _xyzw(quat_wxyz: np.ndarray) -> np.ndarray:
    return np.roll(quat_wxyz, -1, axis=-1)


def _ned_to_enu(pos_ned: np.ndarray) -> np.ndarray:
    return np.column_stack([pos_ned[:, 1], pos_ned[:, 0], -pos_ned[:, 2]])


def _write_topic(
    data: zarr.Group, name: str, arrays: dict[str, np.ndarray], attrs: dict[str, Any]
) -> None:
    group = data.create_group(name)
    group.attrs.update(attrs)
    for key, values in arrays.items():
        chunks = (IMU_CHUNK, *values.shape[1:])
        group.create_array(key, data=values, chunks=chunks)


def _attrs(topic: str, frame_id: str, transform: Any = None) -> dict[str, Any]:
    return {
        "description": f"{topic} (test fixture)",
        "frame_id": frame_id,
        "topic": f"/gt_box/{topic}",
        "transform": transform if transform is not None else {},
    }


def _imu_arrays(stamps_s: np.ndarray) -> dict[str, np.ndarray]:
    rec = sim().recording
    assert rec.imu is not None
    n = rec.imu.n_samples
    cov = np.tile(np.eye(3).ravel() * 1e-6, (n, 1))
    return {
        "timestamp": stamps_s,
        "ang_vel": rec.imu.gyr_rps,
        "lin_acc": rec.imu.acc_mps2,
        "orien": _xyzw(sim().truth.quat_ns_wxyz),
        "ang_vel_cov": cov,
        "lin_acc_cov": cov,
        "orien_cov": cov,
    }


def _odometry_arrays(offset_enu_m: np.ndarray) -> dict[str, np.ndarray]:
    truth = sim().truth
    pick = slice(None, None, GT_STRIDE)
    n = len(truth.t_s[pick])
    return {
        "timestamp": _epoch_s() + truth.t_s[pick],
        "pose_pos": _ned_to_enu(truth.pos_ned_m[pick]) + offset_enu_m,
        "pose_orien": _xyzw(truth.quat_ns_wxyz[pick]),
        "twist_lin": _ned_to_enu(truth.vel_ned_mps[pick]),
        "twist_ang": np.zeros((n, 3)) + 1e-3,
        "pose_cov": np.full((n, 36), 1e-4),
    }


def _navsatfix_arrays() -> dict[str, np.ndarray]:
    lla = sim().gnss_lla
    return {
        "timestamp": _epoch_s() + sim().truth.gnss_t_s,
        "lat": lla[:, 0],
        "long": lla[:, 1],
        "alt": lla[:, 2:3],  # (N, 1): both (N,) and (N, 1) are accepted
        "cov": np.full((len(lla), 9), 1e-4),
    }


def _write_huge_topic(data: zarr.Group, folder: Path) -> None:
    """A topic no reader may touch: a 12 GB array (no chunk written) and a corrupt chunk."""
    group = data.create_group("hesai_points")
    group.attrs.update(_attrs("hesai_points", "hesai_lidar"))
    group.create_array("points", shape=(10**9, 3), dtype="float32", chunks=(10**6, 3))
    group.create_array("timestamp", data=np.arange(10.0), chunks=(5,))
    _corrupt(folder / "hesai_points" / "timestamp" / "0")


def _corrupt(chunk: Path) -> None:
    chunk.write_bytes(b"\x00garbage, not a compressed chunk")


def _write_metadata(mission: Path, frames: dict[str, str]) -> None:
    meta = mission / "metadata"
    meta.mkdir()
    for topic, frame in frames.items():
        (meta / f"{topic}.yaml").write_text(
            f"frame_id: {frame}\ntopic: /gt_box/{topic}  # comment\n", encoding="utf-8"
        )


def write_mission(root: Path, name: str = "2024-11-11-12-42-47_test") -> Path:
    rec = sim().recording
    assert rec.imu is not None
    mission = root / name
    data = zarr.open_group(str(mission / "data"), mode="w", zarr_format=2)
    stamps = _epoch_s() + rec.imu.t_s
    frames = {
        "cpt7_imu": "cpt7_imu",
        "anymal_imu": "imu_link",
        "adis_imu": "adis16475",
        "cpt7_ie_tc_odometry": "enu_origin",
        "cpt7_ie_rt_odometry": "enu_origin",
        "navsatfix_cpt7_ie_tc": "cpt7_gnss",
    }
    _write_topic(data, "cpt7_imu", _imu_arrays(stamps), _attrs("cpt7_imu", "cpt7_imu", TRANSFORM))
    quarter = _epoch_s() + rec.imu.t_s / 4.0  # the same samples at 400 Hz
    _write_topic(data, "anymal_imu", _imu_arrays(quarter), _attrs("anymal_imu", "imu_link"))
    _write_topic(data, "adis_imu", _imu_arrays(stamps), _attrs("adis_imu", "adis16475"))
    odo = _attrs("cpt7_ie_tc_odometry", "enu_origin")
    _write_topic(data, "cpt7_ie_tc_odometry", _odometry_arrays(np.zeros(3)), odo)
    odo_rt = _attrs("cpt7_ie_rt_odometry", "enu_origin")
    _write_topic(data, "cpt7_ie_rt_odometry", _odometry_arrays(RT_OFFSET_ENU_M), odo_rt)
    nav = _attrs("navsatfix_cpt7_ie_tc", "cpt7_gnss")
    _write_topic(data, "navsatfix_cpt7_ie_tc", _navsatfix_arrays(), nav)
    _write_huge_topic(data, mission / "data")
    _write_metadata(mission, frames)
    return mission


@pytest.fixture(scope="module")
def template(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_mission(tmp_path_factory.mktemp("grandtour"))


@pytest.fixture
def mission(template: Path, tmp_path: Path) -> Path:
    """A fresh copy of the module's mission, free to damage."""
    return Path(shutil.copytree(template, tmp_path / template.name))


def _group(mission: Path, topic: str) -> zarr.Group:
    group = zarr.open_group(str(mission / "data"), mode="a")[topic]
    assert isinstance(group, zarr.Group)
    return group


def _replace(mission: Path, topic: str, name: str, values: np.ndarray) -> None:
    chunks = (max(len(values), 1), *values.shape[1:])
    _group(mission, topic).create_array(name, data=values, chunks=chunks, overwrite=True)


def _array(mission: Path, topic: str, name: str) -> np.ndarray:
    node = _group(mission, topic)[name]
    assert isinstance(node, zarr.Array)
    return np.asarray(node[...])


def _raises(mission: Path, field: str, *phrases: str, **options: Any) -> DataError:
    with pytest.raises(DataError) as info:
        read_zarr_mission(mission, GrandTourOptions(**options))
    error = info.value
    assert error.source == str(mission)
    assert error.field == field
    for phrase in phrases:
        assert phrase in str(error)
    return error


# ---------------------------------------------------------------------------- round trip


def test_reads_the_simulated_imu_and_tc_odometry_in_ned(mission: Path) -> None:
    rec = read_zarr_mission(mission)
    expected = sim().recording
    assert rec.imu is not None and expected.imu is not None and rec.ground_truth is not None
    assert rec.name == mission.name
    np.testing.assert_allclose(rec.imu.t_s, expected.imu.t_s, atol=1e-6)
    np.testing.assert_allclose(rec.imu.acc_mps2, expected.imu.acc_mps2, rtol=0, atol=1e-12)
    np.testing.assert_allclose(rec.imu.gyr_rps, expected.imu.gyr_rps, rtol=0, atol=1e-12)
    truth = sim().truth
    np.testing.assert_allclose(rec.ground_truth.t_s, truth.t_s[::GT_STRIDE], atol=1e-6)
    np.testing.assert_allclose(rec.ground_truth.pos_m, truth.pos_ned_m[::GT_STRIDE], atol=1e-9)
    assert rec.nominal_rate_hz == 100.0
    assert rec.imu.rate_hz == pytest.approx(100.0, rel=1e-6)
    assert rec.subject == "robot"


def test_meta_names_layout_topics_and_frames(mission: Path) -> None:
    meta = read_zarr_mission(mission).meta
    assert meta.epoch_unix_s == pytest.approx(_epoch_s(), abs=1e-6)
    assert meta.origin_lla is None
    assert (meta.gyro_unit, meta.gyro_unit_source) == ("rad/s", "declared")
    assert meta.ground_truth_source == "gnss"
    assert meta.source == str(mission)
    assert meta.repairs == ()
    assert meta.extra == {
        "layout": "grandtour-zarr",
        "imu_topic": "cpt7_imu",
        "gt_topic": "cpt7_ie_tc_odometry",
        "imu_frame_id": "cpt7_imu",
        "gt_frame_id": "enu_origin",
        "body_frame": False,
    }


def test_rt_odometry_maps_enu_axes_to_ned(mission: Path) -> None:
    rec = read_zarr_mission(mission, GrandTourOptions(gt_topic="cpt7_ie_rt_odometry"))
    assert rec.ground_truth is not None
    east, north, up = RT_OFFSET_ENU_M
    expected = sim().truth.pos_ned_m[::GT_STRIDE] + np.array([north, east, -up])
    np.testing.assert_allclose(rec.ground_truth.pos_m, expected, atol=1e-9)


def test_navsatfix_ground_truth_is_ned_around_the_first_fix(mission: Path) -> None:
    rec = read_zarr_mission(mission, GrandTourOptions(gt_topic="navsatfix_cpt7_ie_tc"))
    gnss = sim().recording.gnss
    assert rec.ground_truth is not None and gnss is not None
    np.testing.assert_allclose(rec.ground_truth.t_s, gnss.t_s, atol=1e-6)
    expected = gnss.pos_m - gnss.pos_m[0]
    error_m = np.abs(rec.ground_truth.pos_m - expected).max()
    assert error_m < 1e-3
    assert rec.meta.origin_lla == tuple(float(v) for v in sim().gnss_lla[0])
    assert rec.meta.extra["gt_frame_id"] == "cpt7_gnss"


def test_nominal_rate_is_declared_for_anymal_and_estimated_otherwise(mission: Path) -> None:
    anymal = read_zarr_mission(mission, GrandTourOptions(imu_topic="anymal_imu"))
    adis = read_zarr_mission(mission, GrandTourOptions(imu_topic="adis_imu"))
    assert anymal.nominal_rate_hz == 400.0
    assert anymal.imu is not None and anymal.imu.rate_hz == pytest.approx(400.0, rel=1e-4)
    assert adis.nominal_rate_hz == pytest.approx(100.0, rel=1e-6)
    assert adis.meta.extra["imu_frame_id"] == "adis16475"


# ---------------------------------------------------------------------------- body frame


@pytest.mark.parametrize(
    "transform",
    [
        TRANSFORM,
        [0.1, -0.2, 0.3, *QZ90_XYZW],
        {
            "translation": {"x": 0.1, "y": -0.2, "z": 0.3},
            "rotation": dict(zip("xyzw", QZ90_XYZW, strict=True)),
            "base_frame_id": "base",
        },
    ],
    ids=["dict", "flat-list", "ros-dicts"],
)
def test_body_frame_rotates_imu_vectors(mission: Path, transform: Any) -> None:
    _group(mission, "cpt7_imu").attrs["transform"] = transform
    rec = read_zarr_mission(mission, GrandTourOptions(body_frame=True))
    sensor = sim().recording.imu
    assert rec.imu is not None and sensor is not None
    for got, raw in ((rec.imu.acc_mps2, sensor.acc_mps2), (rec.imu.gyr_rps, sensor.gyr_rps)):
        # 90° about z: sensor x is body y, sensor y is body −x.
        expected = np.column_stack([-raw[:, 1], raw[:, 0], raw[:, 2]])
        np.testing.assert_allclose(got, expected, atol=1e-12)
    assert rec.meta.extra["body_frame"] is True
    base = None if isinstance(transform, list) else "base"
    assert rec.meta.extra["imu_base_frame_id"] == base


def test_body_frame_without_transform_is_an_error(mission: Path) -> None:
    _raises(mission, "anymal_imu/transform", "no 'transform'", imu_topic="anymal_imu",
            body_frame=True)


@pytest.mark.parametrize(
    ("value", "phrase"),
    [
        ({"translation": [0, 0, 0], "rotation": [0, 0, 0, 2]}, "unit quaternion"),
        ({"translation": [0, 0, 0]}, "'rotation'"),
        ([1, 2, 3], "7 finite numbers"),
        ({"translation": {"x": 0, "y": 0}, "rotation": [0, 0, 0, 1]}, "lacks ['z']"),
        ("{not json", "not JSON"),
        (3.0, "must be a dict"),
    ],
)
def test_malformed_transform_is_an_error(value: Any, phrase: str) -> None:
    with pytest.raises(DataError, match="transform") as info:
        parse_transform(value, source="m", field="imu/transform")
    assert phrase in str(info.value)
    assert info.value.field == "imu/transform"


def test_transform_accepts_a_json_string() -> None:
    parsed = parse_transform('[1, 2, 3, 0, 0, 0, 1]', source="m", field="t")
    np.testing.assert_allclose(parsed.translation_m, [1, 2, 3])
    np.testing.assert_allclose(parsed.quat_bs_wxyz, [1, 0, 0, 0])


# ---------------------------------------------------------------------------- laziness


def test_only_the_chosen_topics_arrays_are_read(mission: Path) -> None:
    data = mission / "data"
    _corrupt(data / "cpt7_imu" / "orien_cov" / "0.0")
    _corrupt(data / "cpt7_imu" / "orien" / "1.0")
    _corrupt(data / "cpt7_ie_tc_odometry" / "pose_cov" / "0.0")
    _corrupt(data / "cpt7_ie_tc_odometry" / "pose_orien" / "0.0")
    _corrupt(data / "anymal_imu" / "ang_vel" / "0.0")
    rec = read_zarr_mission(mission)  # the 12 GB and corrupt hesai_points are not touched
    assert rec.imu is not None and rec.imu.n_samples == 3000
    with pytest.raises(DataError, match="corrupt"):
        read_zarr_mission(mission, GrandTourOptions(imu_topic="anymal_imu"))


# ---------------------------------------------------------------------------- discovery


def test_is_zarr_mission_and_list_topics(mission: Path, tmp_path: Path) -> None:
    assert is_zarr_mission(mission)
    assert list_topics(mission) == list(TOPICS)
    assert not is_zarr_mission(tmp_path)
    assert not is_zarr_mission(tmp_path / "absent")
    assert list_topics(tmp_path / "absent") == []
    v3 = tmp_path / "v3mission"
    zarr.open_group(str(v3 / "data"), mode="w", zarr_format=3).create_group("cpt7_imu")
    assert is_zarr_mission(v3)
    assert list_topics(v3) == ["cpt7_imu"]


def test_yaml_metadata_gives_frame_id_when_the_attribute_is_missing(mission: Path) -> None:
    group = _group(mission, "cpt7_imu")
    attrs = dict(group.attrs)
    del attrs["frame_id"]
    group.attrs.put(attrs)
    assert read_zarr_mission(mission).meta.extra["imu_frame_id"] == "cpt7_imu"
    scalars = read_yaml_scalars(mission / "metadata" / "cpt7_imu.yaml")
    assert scalars == {"frame_id": "cpt7_imu", "topic": "/gt_box/cpt7_imu"}


def test_odometry_in_another_frame_is_read_as_enu_with_a_warning(
    mission: Path, caplog: pytest.LogCaptureFixture
) -> None:
    _group(mission, "cpt7_ie_tc_odometry").attrs["frame_id"] = "odom"
    with caplog.at_level(logging.WARNING, logger="dogdr"):
        rec = read_zarr_mission(mission)
    assert any("'odom'" in message for message in caplog.messages)
    assert rec.meta.extra["gt_frame_id"] == "odom"


def test_broken_root_metadata_is_worked_around(mission: Path) -> None:
    (mission / "data" / ".zgroup").write_bytes(b'{\n a   "zarr_format": 3\n')
    rec = read_zarr_mission(mission)
    assert rec.imu is not None and rec.imu.n_samples == 3000
    assert len(rec.meta.repairs) == 1 and "opened the topic subgroups" in rec.meta.repairs[0]


# ---------------------------------------------------------------------------- damage


def test_not_a_mission(mission: Path, tmp_path: Path) -> None:
    os.remove(mission / "data" / ".zgroup")
    with pytest.raises(DataError, match="not a GrandTour zarr mission"):
        read_zarr_mission(mission)
    with pytest.raises(DataError, match="no such mission folder"):
        read_zarr_mission(tmp_path / "absent")


def test_missing_topic_lists_the_available_ones(mission: Path) -> None:
    listed = ", ".join(TOPICS)
    _raises(mission, "stim320_imu", "no topic 'stim320_imu'", listed, imu_topic="stim320_imu")
    (mission / "data" / "stim320_imu.tar").write_bytes(b"")
    _raises(mission, "stim320_imu", "extract it first", imu_topic="stim320_imu")
    os.remove(mission / "data" / "cpt7_imu" / ".zgroup")  # no longer a zarr group
    _raises(mission, "cpt7_imu", "no topic 'cpt7_imu'", "anymal_imu")


def test_gt_topic_without_positions_is_an_error(mission: Path) -> None:
    _raises(mission, "adis_imu", "neither an odometry topic", gt_topic="adis_imu")


def test_missing_array(mission: Path) -> None:
    del _group(mission, "cpt7_imu")["lin_acc"]
    _raises(mission, "cpt7_imu/lin_acc", "no array 'lin_acc'", "ang_vel")


def test_arrays_of_different_lengths(mission: Path) -> None:
    _replace(mission, "cpt7_imu", "lin_acc", _array(mission, "cpt7_imu", "lin_acc")[:-1])
    _raises(mission, "cpt7_imu/lin_acc", "2999 samples but timestamp has 3000")


@pytest.mark.parametrize(
    ("topic", "name", "shape", "phrase"),
    [
        ("cpt7_imu", "ang_vel", (3000, 4), "expected (N, 3)"),
        ("cpt7_imu", "timestamp", (3000, 2), "expected (N,) or (N, 1)"),
        ("cpt7_ie_tc_odometry", "pose_pos", (600,), "expected (N, 3)"),
        ("navsatfix_cpt7_ie_tc", "lat", (301, 3), "expected (N,) or (N, 1)"),
    ],
)
def test_wrong_shapes(
    mission: Path, topic: str, name: str, shape: tuple[int, ...], phrase: str
) -> None:
    _replace(mission, topic, name, np.ones(shape))
    gt = topic if topic != "cpt7_imu" else "cpt7_ie_tc_odometry"
    _raises(mission, f"{topic}/{name}", phrase, gt_topic=gt)


def test_empty_arrays(mission: Path) -> None:
    for name in ("timestamp", "ang_vel", "lin_acc"):
        width = () if name == "timestamp" else (3,)
        _replace(mission, "cpt7_imu", name, np.zeros((0, *width)))
    _raises(mission, "cpt7_imu/timestamp", "empty")


def test_non_numeric_array(mission: Path) -> None:
    _replace(mission, "cpt7_imu", "ang_vel", np.ones((3000, 3), dtype=bool))
    _raises(mission, "cpt7_imu/ang_vel", "not numeric")


def test_truncated_chunk_file(mission: Path) -> None:
    chunk = mission / "data" / "cpt7_imu" / "ang_vel" / "1.0"
    chunk.write_bytes(chunk.read_bytes()[: chunk.stat().st_size // 2])
    _raises(mission, "cpt7_imu/ang_vel", "truncated or corrupt chunk")


def test_missing_chunk_file(mission: Path) -> None:
    os.remove(mission / "data" / "cpt7_ie_tc_odometry" / "pose_pos" / "0.0")
    _raises(mission, "cpt7_ie_tc_odometry/pose_pos", "1 of 1 chunk files are missing")


@pytest.mark.parametrize("name", ["timestamp", "lin_acc"])
def test_non_finite_sample_names_its_index(mission: Path, name: str) -> None:
    values = _array(mission, "cpt7_imu", name)
    values[1234] = np.nan
    _replace(mission, "cpt7_imu", name, values)
    _raises(mission, f"cpt7_imu/{name}", "non-finite", "at sample 1234")


def test_non_finite_ground_truth(mission: Path) -> None:
    values = _array(mission, "navsatfix_cpt7_ie_tc", "long")
    values[7] = np.inf
    _replace(mission, "navsatfix_cpt7_ie_tc", "long", values)
    _raises(mission, "navsatfix_cpt7_ie_tc/long", "at sample 7", gt_topic="navsatfix_cpt7_ie_tc")


def test_unsorted_timestamps(mission: Path) -> None:
    stamps = _array(mission, "cpt7_ie_tc_odometry", "timestamp")
    stamps[[40, 41]] = stamps[[41, 40]]
    _replace(mission, "cpt7_ie_tc_odometry", "timestamp", stamps)
    _raises(mission, "cpt7_ie_tc_odometry/timestamp", "not increasing at sample 41")


def _duplicate_imu_row(mission: Path, index: int, change: str | None) -> None:
    for name in ("timestamp", "ang_vel", "lin_acc"):
        values = _array(mission, "cpt7_imu", name)
        values = np.insert(values, index, values[index], axis=0)
        if name == change:
            values[index + 1] += 1e-3
        _replace(mission, "cpt7_imu", name, values)


def test_exact_duplicate_samples_are_dropped_and_logged(
    mission: Path, caplog: pytest.LogCaptureFixture
) -> None:
    _duplicate_imu_row(mission, 500, change=None)
    with caplog.at_level(logging.WARNING, logger="dogdr"):
        rec = read_zarr_mission(mission)
    expected = sim().recording.imu
    assert rec.imu is not None and expected is not None
    np.testing.assert_allclose(rec.imu.gyr_rps, expected.gyr_rps, atol=1e-12)
    assert len(rec.meta.repairs) == 1 and "1 exact duplicate" in rec.meta.repairs[0]
    assert rec.meta.repairs[0] in caplog.messages


def test_repeated_timestamp_with_different_values_is_an_error(mission: Path) -> None:
    _duplicate_imu_row(mission, 500, change="lin_acc")
    _raises(mission, "cpt7_imu/timestamp", "repeated at sample 501", "['lin_acc']")
