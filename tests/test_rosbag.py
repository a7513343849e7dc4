"""ROS bag reader: bags written with rosbags' own writers from a simulated robot recording."""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2 import Writer as Writer2
from rosbags.typesys import Stores, get_typestore
from rosbags.typesys.store import Typestore

from dogdr.errors import DataError
from dogdr.io.rosbag import BagOptions, bag_topics, is_bag, read_bag
from dogdr.sim import default_config, simulate_with_truth
from dogdr.sim.simulate import SimResult

NS = 1_000_000_000
IMU_TOPIC = "/boxi/cpt7/imu"
ODOM_TOPIC = "/boxi/inertial_explorer/tc/odometry"
FIX_TOPIC = "/boxi/cpt7/gnss/fix"
IMU = "sensor_msgs/msg/Imu"
ODOM = "nav_msgs/msg/Odometry"
FIX = "sensor_msgs/msg/NavSatFix"
RECEIVE_LATENCY_NS = 3_000_000
ODOM_STRIDE = 10  # 100 Hz IMU → 10 Hz odometry
ROS1 = get_typestore(Stores.ROS1_NOETIC)
ROS2 = get_typestore(Stores.ROS2_HUMBLE)


@dataclass
class Topic:
    """One topic to write: its name, type and (receive_ns, message) pairs."""

    name: str
    msgtype: str
    messages: list[tuple[int, Any]]


# ---------------------------------------------------------------- message builders


def _header(store: Typestore, seq: int, stamp_ns: int, frame_id: str) -> Any:
    header, time = store.types["std_msgs/msg/Header"], store.types["builtin_interfaces/msg/Time"]
    stamp = time(sec=stamp_ns // NS, nanosec=stamp_ns % NS)
    if store is ROS1:  # ROS1 headers carry a sequence number
        return header(seq=seq, stamp=stamp, frame_id=frame_id)
    return header(stamp=stamp, frame_id=frame_id)


def _vector3(store: Typestore, xyz: np.ndarray) -> Any:
    return store.types["geometry_msgs/msg/Vector3"](x=xyz[0], y=xyz[1], z=xyz[2])


def _imu_msg(store: Typestore, seq: int, stamp_ns: int, acc: np.ndarray, gyr: np.ndarray) -> Any:
    quaternion = store.types["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0)
    return store.types[IMU](
        header=_header(store, seq, stamp_ns, "cpt7_imu"),
        orientation=quaternion,
        orientation_covariance=np.zeros(9),
        angular_velocity=_vector3(store, gyr),
        angular_velocity_covariance=np.zeros(9),
        linear_acceleration=_vector3(store, acc),
        linear_acceleration_covariance=np.zeros(9),
    )


def _odom_msg(store: Typestore, seq: int, stamp_ns: int, enu: np.ndarray, frame: str) -> Any:
    types = store.types
    pose = types["geometry_msgs/msg/Pose"](
        position=types["geometry_msgs/msg/Point"](x=enu[0], y=enu[1], z=enu[2]),
        orientation=types["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
    )
    zero = _vector3(store, np.zeros(3))
    twist = types["geometry_msgs/msg/Twist"](linear=zero, angular=zero)
    return types[ODOM](
        header=_header(store, seq, stamp_ns, frame),
        child_frame_id="cpt7_imu",
        pose=types["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=np.zeros(36)),
        twist=types["geometry_msgs/msg/TwistWithCovariance"](twist=twist, covariance=np.zeros(36)),
    )


def _fix_msg(store: Typestore, seq: int, stamp_ns: int, lla: np.ndarray, status: int) -> Any:
    return store.types[FIX](
        header=_header(store, seq, stamp_ns, "cpt7_antenna"),
        status=store.types["sensor_msgs/msg/NavSatStatus"](status=status, service=1),
        latitude=lla[0],
        longitude=lla[1],
        altitude=lla[2],
        position_covariance=np.zeros(9),
        position_covariance_type=0,
    )


# ---------------------------------------------------------------- topics from the simulation


def _stamps_ns(sim: SimResult, t_s: np.ndarray) -> list[int]:
    epoch = sim.recording.meta.epoch_unix_s
    assert epoch is not None
    return [round(epoch * NS) + round(t * NS) for t in t_s]


def imu_topic(sim: SimResult, store: Typestore) -> Topic:
    imu = sim.recording.imu
    assert imu is not None
    stamps = _stamps_ns(sim, imu.t_s)
    messages = [
        (stamp + RECEIVE_LATENCY_NS, _imu_msg(store, k, stamp, imu.acc_mps2[k], imu.gyr_rps[k]))
        for k, stamp in enumerate(stamps)
    ]
    return Topic(IMU_TOPIC, IMU, messages)


def odom_topic(sim: SimResult, store: Typestore, frame: str = "enu_origin") -> Topic:
    """Truth positions NED → ENU (x = east, y = north, z = −down), every 10th IMU sample."""
    t_s = sim.truth.t_s[::ODOM_STRIDE]
    ned = sim.truth.pos_ned_m[::ODOM_STRIDE]
    enu = np.column_stack([ned[:, 1], ned[:, 0], -ned[:, 2]])
    messages = [
        (stamp + RECEIVE_LATENCY_NS, _odom_msg(store, k, stamp, enu[k], frame))
        for k, stamp in enumerate(_stamps_ns(sim, t_s))
    ]
    return Topic(ODOM_TOPIC, ODOM, messages)


def fix_topic(sim: SimResult, store: Typestore, no_fix_at: tuple[int, ...] = ()) -> Topic:
    """The simulated fixes; a STATUS_NO_FIX message (NaN position) before each index given."""
    messages: list[tuple[int, Any]] = []
    nan = np.full(3, np.nan)
    for k, stamp in enumerate(_stamps_ns(sim, sim.truth.gnss_t_s)):
        if k in no_fix_at:
            messages.append((stamp - 1000, _fix_msg(store, k, stamp - 50_000_000, nan, -1)))
        messages.append((stamp + RECEIVE_LATENCY_NS, _fix_msg(store, k, stamp, sim.gnss_lla[k], 0)))
    return Topic(FIX_TOPIC, FIX, messages)


# ---------------------------------------------------------------- writers


def write_ros1(path: Path, topics: list[Topic]) -> Path:
    with Writer1(path) as writer:
        _write_all(writer, topics, ROS1, ROS1.serialize_ros1)
    return path


def write_ros2(path: Path, topics: list[Topic], storage: StoragePlugin) -> Path:
    with Writer2(path, version=9, storage_plugin=storage) as writer:
        _write_all(writer, topics, ROS2, ROS2.serialize_cdr)
    return path


def _write_all(
    writer: Any, topics: list[Topic], store: Typestore, serialize: Callable[[Any, str], Any]
) -> None:
    """Write every message in receive order, as a recorder does."""
    queue = []
    for topic in topics:
        connection = writer.add_connection(topic.name, topic.msgtype, typestore=store)
        queue += [(t_ns, connection, msg, topic.msgtype) for t_ns, msg in topic.messages]
    queue.sort(key=lambda item: item[0])
    for t_ns, connection, msg, msgtype in queue:
        writer.write(connection, t_ns, serialize(msg, msgtype))


# ---------------------------------------------------------------- fixtures


@pytest.fixture(scope="module")
def sim() -> SimResult:
    return simulate_with_truth(default_config("robot", duration_s=20.0), seed=11)


@pytest.fixture(scope="module")
def ros1_bag(sim: SimResult, tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("ros1")
    return write_ros1(folder / "mission.bag", [imu_topic(sim, ROS1), odom_topic(sim, ROS1)])


def _assert_imu_equal(sim: SimResult, recording: Any) -> None:
    expected = sim.recording.imu
    assert expected is not None and recording.imu is not None
    np.testing.assert_allclose(recording.imu.t_s, expected.t_s, rtol=0, atol=1e-9)
    np.testing.assert_allclose(recording.imu.acc_mps2, expected.acc_mps2, rtol=1e-15, atol=0)
    np.testing.assert_allclose(recording.imu.gyr_rps, expected.gyr_rps, rtol=1e-15, atol=0)
    assert recording.meta.epoch_unix_s == pytest.approx(sim.recording.meta.epoch_unix_s, abs=1e-6)


def _assert_odometry_ned(sim: SimResult, recording: Any) -> None:
    truth = recording.ground_truth
    assert truth is not None and truth.has_down
    np.testing.assert_allclose(truth.t_s, sim.truth.t_s[::ODOM_STRIDE], rtol=0, atol=1e-9)
    np.testing.assert_allclose(truth.pos_m, sim.truth.pos_ned_m[::ODOM_STRIDE], atol=1e-12)


# ---------------------------------------------------------------- round trips


def test_ros1_odometry_round_trip(sim: SimResult, ros1_bag: Path) -> None:
    recording = read_bag(ros1_bag)
    _assert_imu_equal(sim, recording)
    _assert_odometry_ned(sim, recording)
    assert recording.name == "mission"
    assert recording.subject == "robot"
    assert recording.nominal_rate_hz == 100.0
    meta = recording.meta
    assert (meta.gyro_unit, meta.gyro_unit_source) == ("rad/s", "declared")
    assert meta.ground_truth_source == "gnss"
    assert meta.origin_lla is None
    assert meta.repairs == ()
    assert meta.source == str(ros1_bag)
    assert meta.extra == {
        "layout": "rosbag",
        "imu_topic": IMU_TOPIC,
        "gt_topic": ODOM_TOPIC,
        "gt_frame_id": "enu_origin",
        "stamp": "header",
    }


def test_ros1_navsatfix_round_trip(
    sim: SimResult, tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    bag = write_ros1(
        tmp_path / "fix.bag",
        [imu_topic(sim, ROS1), fix_topic(sim, ROS1, no_fix_at=(0, 5, 77))],
    )
    with caplog.at_level(logging.WARNING, logger="dogdr"):
        recording = read_bag(bag, BagOptions(gt_topic=FIX_TOPIC))
    _assert_imu_equal(sim, recording)
    truth, gnss = recording.ground_truth, sim.recording.gnss
    assert truth is not None and gnss is not None
    np.testing.assert_allclose(truth.t_s, sim.truth.gnss_t_s, rtol=0, atol=1e-9)
    # Around the first fix instead of the simulator's origin: a shift, up to the curvature
    # of the local frame over ~10 m (measured 2e-8 m).
    np.testing.assert_allclose(truth.pos_m, gnss.pos_m - gnss.pos_m[0], atol=1e-6)
    assert recording.meta.origin_lla == tuple(sim.gnss_lla[0])
    assert recording.meta.extra["gt_frame_id"] == "cpt7_antenna"
    assert any("3 fix(es) with STATUS_NO_FIX dropped" in r for r in recording.meta.repairs)
    assert "STATUS_NO_FIX" in caplog.text


def test_imu_only(sim: SimResult, ros1_bag: Path) -> None:
    recording = read_bag(ros1_bag, BagOptions(gt_topic=None, subject="dog"))
    _assert_imu_equal(sim, recording)
    assert recording.ground_truth is None
    assert recording.meta.ground_truth_source is None
    assert recording.meta.extra["gt_frame_id"] is None
    assert recording.subject == "dog"


@pytest.mark.parametrize("storage", [StoragePlugin.SQLITE3, StoragePlugin.MCAP],
                         ids=["sqlite3", "mcap"])
def test_ros2_round_trip(sim: SimResult, tmp_path: Path, storage: StoragePlugin) -> None:
    folder = write_ros2(tmp_path / "ros2_bag", [imu_topic(sim, ROS2), odom_topic(sim, ROS2)],
                        storage)
    assert is_bag(folder)
    recording = read_bag(folder)
    assert recording.name == "ros2_bag"
    _assert_imu_equal(sim, recording)
    _assert_odometry_ned(sim, recording)
    if storage is StoragePlugin.MCAP:  # the bare .mcap file reads the same
        mcap = next(folder.glob("*.mcap"))
        assert is_bag(mcap)
        from_file = read_bag(mcap)
        assert from_file.name == mcap.stem
        _assert_odometry_ned(sim, from_file)


def test_ros2_navsatfix(sim: SimResult, tmp_path: Path) -> None:
    folder = write_ros2(tmp_path / "fix2", [imu_topic(sim, ROS2), fix_topic(sim, ROS2)],
                        StoragePlugin.SQLITE3)
    recording = read_bag(folder, BagOptions(gt_topic=FIX_TOPIC))
    assert recording.ground_truth is not None
    np.testing.assert_allclose(recording.ground_truth.pos_m[0], 0.0, atol=1e-9)
    assert recording.meta.origin_lla == tuple(sim.gnss_lla[0])
    assert recording.meta.repairs == ()


def test_bag_topics_and_is_bag(ros1_bag: Path, tmp_path: Path) -> None:
    assert bag_topics(ros1_bag) == {IMU_TOPIC: IMU, ODOM_TOPIC: ODOM}
    assert is_bag(ros1_bag)
    (tmp_path / "notes.txt").write_text("hello")
    assert not is_bag(tmp_path / "notes.txt")
    assert not is_bag(tmp_path)
    assert not is_bag(tmp_path / "missing.bag")


# ---------------------------------------------------------------- stamps


def _imu_arrays(n: int) -> tuple[list[int], np.ndarray]:
    rng = np.random.default_rng(4)
    stamps = [1_700_000_000 * NS + k * 10_000_000 for k in range(n)]
    return stamps, rng.normal(size=(n, 6))


def _imu_bag(path: Path, stamps: list[int], values: np.ndarray, receive: list[int]) -> Path:
    messages = [
        (receive[k], _imu_msg(ROS1, k, stamp, values[k, :3], values[k, 3:]))
        for k, stamp in enumerate(stamps)
    ]
    return write_ros1(path, [Topic(IMU_TOPIC, IMU, messages)])


def test_unordered_and_repeated_stamps_are_repaired(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    stamps, values = _imu_arrays(50)
    shuffled = list(stamps)
    shuffled[10], shuffled[11] = shuffled[11], shuffled[10]
    shuffled[30], shuffled[33] = shuffled[33], shuffled[30]
    order = [stamps.index(s) for s in shuffled]
    written = [*shuffled, shuffled[20]]  # message 50 repeats the stamp of message 20
    rows = np.vstack([values[order], values[order[20]] + 1.0])
    receive = [stamps[0] + 5_000_000 * (k + 1) for k in range(len(written))]  # in bag order
    bag = _imu_bag(tmp_path / "shuffled.bag", written, rows, receive)
    with caplog.at_level(logging.WARNING, logger="dogdr"):
        recording = read_bag(bag, BagOptions(gt_topic=None))
    assert recording.imu is not None
    expected_t = (np.asarray(stamps) - stamps[0]) / NS
    np.testing.assert_allclose(recording.imu.t_s, expected_t, atol=1e-12)
    np.testing.assert_array_equal(recording.imu.acc_mps2, values[:, :3])  # the first kept
    np.testing.assert_array_equal(recording.imu.gyr_rps, values[:, 3:])
    repairs = " ".join(recording.meta.repairs)
    # Steps back: 11→10, 33→31, 32→30 and the repeat of 20 after 49.
    assert "4 message stamp(s) go back in time" in repairs
    assert "1 message(s) repeat the stamp" in repairs
    assert "sorted by stamp" in caplog.text


def test_receive_stamps_and_unset_header_stamps(tmp_path: Path) -> None:
    stamps, values = _imu_arrays(40)
    receive = [s + 1_234_567 for s in stamps]
    bag = _imu_bag(tmp_path / "unset.bag", [0] * 40, values, receive)
    with pytest.raises(DataError, match=r"header stamp is 0.*stamp='receive'"):
        read_bag(bag, BagOptions(gt_topic=None))
    recording = read_bag(bag, BagOptions(gt_topic=None, stamp="receive"))
    assert recording.meta.epoch_unix_s == pytest.approx(receive[0] / NS, abs=1e-6)
    assert recording.imu is not None
    np.testing.assert_allclose(recording.imu.t_s, np.arange(40) * 0.01, atol=1e-12)
    assert recording.meta.extra["stamp"] == "receive"


@pytest.mark.parametrize(("period_ns", "expected_hz"), [(10_100_000, 100.0), (2_500_000, 400.0),
                                                        (6_666_667, None)])
def test_nominal_rate(tmp_path: Path, period_ns: int, expected_hz: float | None) -> None:
    stamps = [NS + k * period_ns for k in range(30)]
    bag = _imu_bag(tmp_path / "rate.bag", stamps, np.ones((30, 6)), stamps)
    rate_hz = read_bag(bag, BagOptions(gt_topic=None)).nominal_rate_hz
    assert rate_hz == pytest.approx(expected_hz if expected_hz else NS / period_ns)


def test_unusual_odometry_frame_warns(
    sim: SimResult, tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    bag = write_ros1(
        tmp_path / "frame.bag", [imu_topic(sim, ROS1), odom_topic(sim, ROS1, frame="base_link")]
    )
    with caplog.at_level(logging.WARNING, logger="dogdr"):
        recording = read_bag(bag)
    assert "'base_link' is not a usual ENU world frame" in caplog.text
    _assert_odometry_ned(sim, recording)
    assert recording.meta.extra["gt_frame_id"] == "base_link"


# ---------------------------------------------------------------- malformed input


def test_missing_imu_topic_lists_the_topics(ros1_bag: Path) -> None:
    with pytest.raises(DataError, match=r"no IMU topic '/anymal/imu'") as info:
        read_bag(ros1_bag, BagOptions(imu_topic="/anymal/imu"))
    assert str(ros1_bag) in str(info.value)
    assert f"{IMU_TOPIC} ({IMU})" in str(info.value)
    assert f"{ODOM_TOPIC} ({ODOM})" in str(info.value)


def test_missing_gt_topic(ros1_bag: Path) -> None:
    with pytest.raises(DataError, match=r"no ground-truth topic '/gps'.*gt_topic=None"):
        read_bag(ros1_bag, BagOptions(gt_topic="/gps"))


def test_imu_topic_of_another_type(ros1_bag: Path) -> None:
    with pytest.raises(DataError, match=r"IMU topic '/boxi/.*/odometry' has unknown message type"):
        read_bag(ros1_bag, BagOptions(imu_topic=ODOM_TOPIC, gt_topic=None))


def test_gt_topic_of_unsupported_type(sim: SimResult, tmp_path: Path) -> None:
    imu = imu_topic(sim, ROS1)
    other = Topic("/anymal/imu", IMU, imu.messages[:20])
    bag = write_ros1(tmp_path / "two_imus.bag", [imu, other])
    with pytest.raises(DataError, match=r"'/anymal/imu' has unsupported message type") as info:
        read_bag(bag, BagOptions(gt_topic="/anymal/imu"))
    assert str(bag) in str(info.value)


def test_empty_bag(tmp_path: Path) -> None:
    bag = write_ros1(tmp_path / "empty.bag", [])
    with pytest.raises(DataError, match="empty bag") as info:
        read_bag(bag)
    assert str(bag) in str(info.value)


def test_topic_without_messages(sim: SimResult, tmp_path: Path) -> None:
    bag = write_ros1(tmp_path / "silent.bag", [imu_topic(sim, ROS1), Topic(ODOM_TOPIC, ODOM, [])])
    with pytest.raises(DataError, match=rf"topic '{ODOM_TOPIC}' has no messages"):
        read_bag(bag)


def test_non_finite_value_names_topic_and_message(tmp_path: Path) -> None:
    stamps, values = _imu_arrays(30)
    values[7, 4] = np.nan
    bag = _imu_bag(tmp_path / "nan.bag", stamps, values, stamps)
    with pytest.raises(DataError, match=rf"topic '{IMU_TOPIC}': non-finite .* in message 7"):
        read_bag(bag, BagOptions(gt_topic=None))


def _truncate(path: Path) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


def test_truncated_ros1_bag(ros1_bag: Path, tmp_path: Path) -> None:
    bag = tmp_path / "cut.bag"
    bag.write_bytes(ros1_bag.read_bytes())
    _truncate(bag)
    with pytest.raises(DataError, match="truncated or corrupt") as info:
        read_bag(bag)
    assert str(bag) in str(info.value) and IMU_TOPIC in str(info.value)
    with pytest.raises(DataError, match="truncated or corrupt"):
        bag_topics(bag)


@pytest.mark.parametrize(("storage", "suffix"), [(StoragePlugin.SQLITE3, ".db3"),
                                                 (StoragePlugin.MCAP, ".mcap")],
                         ids=["sqlite3", "mcap"])
def test_truncated_ros2_bag(
    sim: SimResult, tmp_path: Path, storage: StoragePlugin, suffix: str
) -> None:
    folder = write_ros2(tmp_path / "cut2", [imu_topic(sim, ROS2)], storage)
    _truncate(next(folder.glob(f"*{suffix}")))
    with pytest.raises(DataError, match="truncated or corrupt") as info:
        read_bag(folder, BagOptions(gt_topic=None))
    assert str(folder) in str(info.value)


def test_garbage_files(tmp_path: Path) -> None:
    junk = tmp_path / "junk.bag"
    junk.write_bytes(b"not a bag at all\n" * 20)
    with pytest.raises(DataError, match="cannot read the bag"):
        read_bag(junk)
    folder = tmp_path / "broken_ros2"
    folder.mkdir()
    (folder / "metadata.yaml").write_text("rosbag2_bagfile_information: [unclosed\n")
    with pytest.raises(DataError, match="cannot read the bag") as info:
        read_bag(folder)
    assert str(folder) in str(info.value)


def test_paths_that_are_not_bags(tmp_path: Path) -> None:
    text = tmp_path / "imu.csv"
    text.write_text("t,ax\n0,1\n")
    with pytest.raises(DataError, match="not a ROS bag"):
        read_bag(text)
    with pytest.raises(DataError, match="not a ROS bag"):
        read_bag(tmp_path)
    with pytest.raises(DataError, match="no such file"):
        read_bag(tmp_path / "absent.bag")
    with pytest.raises(DataError, match="not a ROS bag"):
        bag_topics(text)
