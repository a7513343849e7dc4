"""ROS bags (ROS1 ``.bag``, ROS2 sqlite3 or MCAP) as recordings: an IMU and its ground truth.

Method
------
A bag is opened with :class:`rosbags.highlevel.AnyReader`, which reads a ROS1 ``.bag`` file,
a ROS2 bag folder (``metadata.yaml`` with sqlite3 ``.db3`` or ``.mcap`` storage) or a bare
``.mcap`` file; a mission folder of ROS1 bags split by sensor (GrandTour's release) is read
as one recording, all its bags together. Message types come from the definitions the bag
embeds; a ROS2 bag without them is decoded with the ROS2 Humble type store (ROS1 bags
always embed them). Only the connections of the two chosen topics are read (AnyReader's
``connections`` filter), each message is deserialized and its few numbers are kept:

- IMU, ``sensor_msgs/Imu``: ``linear_acceleration`` (m/s², gravity included, as REP 145
  asks) → ``acc_mps2``; ``angular_velocity`` (rad/s) → ``gyr_rps``. The orientation
  estimate and the covariances are not read.
- Ground truth, ``nav_msgs/Odometry``: ``pose.pose.position``, taken as ENU metres
  (x east, y north, z up: the world-frame convention of ROS REP 103, which the GrandTour
  ``/boxi/inertial_explorer/tc/odometry`` topic follows in its ``enu_origin`` frame) and
  turned into NED: north = y, east = x, down = −z. The frame is not moved: positions stay
  relative to the origin of the odometry's world frame. A ``header.frame_id`` that is not
  one of :data:`ENU_WORLD_FRAMES` is logged as a warning and still read as ENU.
- Ground truth, ``sensor_msgs/NavSatFix``: latitude, longitude (degrees) and altitude
  (metres above the WGS-84 ellipsoid, as the message defines it) → local NED metres through
  :func:`dogdr.geo.lla_to_ned_m` around the first fix with ``status.status >= 0``; that fix
  is ``meta.origin_lla``. Messages with ``STATUS_NO_FIX`` (−1) are dropped, counted, logged.

Conventions
-----------
- Time: each message's time is its ``header.stamp`` (``stamp="header"``, the sensor's time)
  or the time the recorder received it (``stamp="receive"``), integer nanoseconds since the
  Unix epoch. ``meta.epoch_unix_s`` is the first IMU time; ``t_s`` of both the IMU and the
  ground truth are seconds from it, computed from the integer nanoseconds (no float epoch
  round-off). A header stamp of 0 (never set by the driver) is an error that asks for
  ``stamp="receive"``.
- Order: a bag is written in receive order, so header stamps may go back in time; they are
  sorted (stable) and the repair logged. Messages that repeat the stamp of the one before
  are dropped (the first kept) and logged. Repairs go to ``meta.repairs``.
- Rate: ``nominal_rate_hz`` is 1 / median(Δt), snapped to 100, 200 or 400 Hz when within
  2 % of one of them.
- Errors: every problem raises :class:`dogdr.DataError` naming the file and the topic: a
  path that is not a bag, a missing topic (the message lists the bag's topics and types),
  an IMU topic that is not ``sensor_msgs/Imu``, a ground-truth topic of another type than
  the two above, a topic without messages, a non-finite value (with the message index in
  bag order) and any error rosbags raises on a truncated or corrupt bag.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import NDArray

from dogdr.data import ImuData, Recording, RecordingMeta, Subject, Track
from dogdr.errors import DataError, log_repair, logger
from dogdr.geo import Lla, enu_to_ned_m, lla_to_ned_m

if TYPE_CHECKING:
    from rosbags.highlevel import AnyReader

__all__ = [
    "ENU_WORLD_FRAMES",
    "IMU_MSGTYPE",
    "NAVSATFIX_MSGTYPE",
    "ODOMETRY_MSGTYPE",
    "BagOptions",
    "bag_topics",
    "enu_to_ned_m",
    "is_bag",
    "read_bag",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
Stamp = Literal["header", "receive"]
STAMPS: tuple[Stamp, ...] = ("header", "receive")

IMU_MSGTYPE = "sensor_msgs/msg/Imu"
ODOMETRY_MSGTYPE = "nav_msgs/msg/Odometry"
NAVSATFIX_MSGTYPE = "sensor_msgs/msg/NavSatFix"
GT_MSGTYPES = (ODOMETRY_MSGTYPE, NAVSATFIX_MSGTYPE)
ENU_WORLD_FRAMES = frozenset({"enu_origin", "enu", "map", "odom", "world"})
"""World frames read as ENU without a warning (compared without a leading ``/``)."""

STATUS_NO_FIX = -1
STANDARD_RATES_HZ = (100.0, 200.0, 400.0)
RATE_SNAP_TOLERANCE = 0.02
NS_PER_S = 1_000_000_000
BAG_SUFFIXES = (".bag", ".mcap")


@dataclass(frozen=True)
class BagOptions:
    """What to read from a bag.

    Attributes:
        imu_topic: the ``sensor_msgs/Imu`` topic.
        gt_topic: the ground-truth topic (``nav_msgs/Odometry`` or ``sensor_msgs/NavSatFix``),
            or None to read the IMU only.
        subject: the recording's subject.
        stamp: message time from the ``"header"`` stamp or the bag's ``"receive"`` time.
    """

    imu_topic: str = "/boxi/cpt7/imu"
    gt_topic: str | None = "/boxi/inertial_explorer/tc/odometry"
    subject: Subject = "robot"
    stamp: Stamp = "header"

    def __post_init__(self) -> None:
        if self.stamp not in STAMPS:
            raise ValueError(f"stamp must be one of {STAMPS}, got {self.stamp!r}")
        if self.imu_topic == self.gt_topic:
            raise ValueError(f"imu_topic and gt_topic are the same topic {self.imu_topic!r}")


@dataclass(frozen=True, eq=False)
class _Stream:
    """The messages of one topic in bag order: times, numbers and frame ids."""

    topic: str
    msgtype: str
    stamp_ns: IntArray
    values: FloatArray
    frame_ids: tuple[str, ...]


Extractor = Callable[[Any], tuple[float, ...]]


def _imu_values(msg: Any) -> tuple[float, ...]:
    """(f_x, f_y, f_z, ω_x, ω_y, ω_z) of a sensor_msgs/Imu."""
    acc, gyr = msg.linear_acceleration, msg.angular_velocity
    return (acc.x, acc.y, acc.z, gyr.x, gyr.y, gyr.z)


def _odometry_values(msg: Any) -> tuple[float, ...]:
    """(x, y, z) of a nav_msgs/Odometry's pose.pose.position."""
    position = msg.pose.pose.position
    return (position.x, position.y, position.z)


def _navsatfix_values(msg: Any) -> tuple[float, ...]:
    """(lat_deg, lon_deg, alt_m, status) of a sensor_msgs/NavSatFix."""
    return (msg.latitude, msg.longitude, msg.altitude, float(msg.status.status))


EXTRACTORS: dict[str, Extractor] = {
    IMU_MSGTYPE: _imu_values,
    ODOMETRY_MSGTYPE: _odometry_values,
    NAVSATFIX_MSGTYPE: _navsatfix_values,
}


def is_bag(path: Path) -> bool:
    """A ROS1 ``.bag`` file, a bare ``.mcap`` file, a ROS2 bag folder (``metadata.yaml``),
    or a mission folder of ROS1 bags split by sensor (:func:`is_bag_mission`)."""
    path = Path(path)
    if path.is_file():
        return path.suffix in BAG_SUFFIXES
    return path.is_dir() and ((path / "metadata.yaml").is_file() or is_bag_mission(path))


RECORDING_MARKERS = (
    "recording.json", "imu_converted.csv", "gps_converted.csv", "metadata.yaml",
    "data/.zgroup", "data/zarr.json",
)


def _looks_like_recording(path: Path) -> bool:
    """A sub-folder holding a recording of any layout (checked shallowly)."""
    if not path.is_dir():
        return False
    return any((path / marker).exists() for marker in RECORDING_MARKERS) or bool(
        ros1_bags_in(path)
    )


def ros1_bags_in(folder: Path) -> list[Path]:
    return sorted(p for p in Path(folder).iterdir() if p.is_file() and p.suffix == ".bag")


def is_bag_mission(folder: Path, imu_topic: str = "/boxi/cpt7/imu") -> bool:
    """A folder whose ROS1 bags together make one mission (GrandTour ships one bag per
    sensor, ``<mission>_cpt7_imu.bag``, ``<mission>_cpt7_ie_tc.bag``, …).

    True when the folder holds ``.bag`` files, no sub-folder that looks like a recording,
    and the IMU topic is in at most one of the bags; a folder where several bags carry the
    IMU topic, or that holds recordings in sub-folders, is a dataset.
    """
    folder = Path(folder)
    if not folder.is_dir() or (folder / "metadata.yaml").is_file():
        return False
    bags = ros1_bags_in(folder)
    if not bags or any(_looks_like_recording(child) for child in folder.iterdir()):
        return False
    if len(bags) == 1:
        return True
    try:
        with_imu = sum(imu_topic in bag_topics(bag) for bag in bags)
    except DataError:
        return False
    return with_imu <= 1


def bag_topics(path: Path) -> dict[str, str]:
    """Every topic of the bag at ``path`` and its message type (``pkg/msg/Name``)."""
    path = Path(path)
    _require_bag(path)
    with _rosbags_errors(str(path), []), _open_bag(path) as reader:
        return _topic_types(reader)


def read_bag(path: Path, options: BagOptions | None = None) -> Recording:
    """The recording in the bag at ``path``: the IMU topic and the ground-truth topic.

    Raises:
        DataError: not a bag, a missing or mistyped topic, no messages, non-finite values,
            or a truncated or corrupt bag; the message names the file and the topic.
    """
    path = Path(path)
    options = options if options is not None else BagOptions()
    source = str(path)
    _require_bag(path)
    topics = [options.imu_topic] if options.gt_topic is None else [
        options.imu_topic, options.gt_topic
    ]
    with _rosbags_errors(source, topics), _open_bag(path) as reader:
        types = _topic_types(reader)
        _check_topic(types, options.imu_topic, "IMU", (IMU_MSGTYPE,), source)
        if options.gt_topic is not None:
            _check_topic(types, options.gt_topic, "ground-truth", GT_MSGTYPES, source)
        streams = _read_streams(reader, types, topics, options.stamp, source)
    return _recording(path, streams, options)


def _require_bag(path: Path) -> None:
    if not path.exists():
        raise DataError("no such file or folder", source=str(path))
    if not is_bag(path):
        raise DataError(
            "not a ROS bag: expected a ROS1 .bag file, an .mcap file or a ROS2 bag folder "
            "holding metadata.yaml",
            source=str(path),
        )


@contextmanager
def _rosbags_errors(source: str, topics: list[str]) -> Iterator[None]:
    """Turn any error raised while reading a bag into a DataError naming file and topics.

    rosbags raises many kinds (its reader errors, struct, sqlite3, YAML, serde and
    decompression errors) on damaged input: all of them become DataError.
    """
    try:
        yield
    except (DataError, ImportError):
        raise
    except Exception as exc:
        where = f" for topic(s) {', '.join(map(repr, topics))}" if topics else ""
        hint = "; `rosbag reindex` repairs an unindexed ROS1 bag" if source.endswith(".bag") else ""
        raise DataError(
            f"cannot read the bag{where}: {type(exc).__name__}: {exc} (the bag may be "
            f"truncated or corrupt{hint})",
            source=source,
        ) from exc


@contextmanager
def _open_bag(path: Path) -> Iterator[AnyReader]:
    """An open AnyReader over one bag, or over every ROS1 bag of a mission folder; ROS2
    bags without type definitions decode with ROS2 Humble types."""
    try:
        from rosbags.highlevel import AnyReader
        from rosbags.typesys import Stores, get_typestore
    except ImportError as exc:  # rosbags is imported only when a bag is read
        message = "reading ROS bags needs the rosbags package: pip install rosbags"
        raise ImportError(message) from exc

    paths = ros1_bags_in(path) if path.is_dir() and not (path / "metadata.yaml").is_file() else [
        path
    ]
    store = Stores.ROS1_NOETIC if paths[0].suffix == ".bag" else Stores.ROS2_HUMBLE
    with AnyReader(paths, default_typestore=get_typestore(store)) as reader:
        yield reader


def _topic_types(reader: AnyReader) -> dict[str, str]:
    """topic → message type; a topic whose connections disagree lists its types with '|'."""
    types: dict[str, str] = {}
    for connection in reader.connections:
        known = types.get(connection.topic)
        if known is None:
            types[connection.topic] = connection.msgtype
        elif connection.msgtype not in known.split("|"):
            types[connection.topic] = f"{known}|{connection.msgtype}"
    return dict(sorted(types.items()))


def _describe_topics(types: dict[str, str]) -> str:
    if not types:
        return "the bag holds no topics"
    return "the bag holds " + ", ".join(f"{topic} ({kind})" for topic, kind in types.items())


def _check_topic(
    types: dict[str, str], topic: str, role: str, accepted: tuple[str, ...], source: str
) -> None:
    """The topic exists and has one of the accepted message types."""
    if not types:
        raise DataError("empty bag: it holds no topics and no messages", source=source)
    if topic not in types:
        hint = " (pass gt_topic=None to read the IMU only)" if role == "ground-truth" else ""
        raise DataError(
            f"no {role} topic {topic!r}; {_describe_topics(types)}{hint}", source=source
        )
    if types[topic] not in accepted:
        kind = "unknown" if role == "IMU" else "unsupported"
        raise DataError(
            f"{role} topic {topic!r} has {kind} message type {types[topic]!r}: "
            f"expected {' or '.join(accepted)}",
            source=source,
        )


def _read_streams(
    reader: AnyReader, types: dict[str, str], topics: list[str], stamp: Stamp, source: str
) -> dict[str, _Stream]:
    """Read the chosen topics' messages (only their connections) in one pass over the bag."""
    connections = [c for c in reader.connections if c.topic in topics]
    stamps: dict[str, list[int]] = {topic: [] for topic in topics}
    rows: dict[str, list[tuple[float, ...]]] = {topic: [] for topic in topics}
    frames: dict[str, dict[str, None]] = {topic: {} for topic in topics}
    for connection, receive_ns, raw in reader.messages(connections=connections):
        topic = connection.topic
        msg: Any = reader.deserialize(raw, connection.msgtype)
        header = msg.header
        stamps[topic].append(
            header.stamp.sec * NS_PER_S + header.stamp.nanosec if stamp == "header"
            else receive_ns
        )
        rows[topic].append(EXTRACTORS[connection.msgtype](msg))
        frames[topic].setdefault(header.frame_id, None)
    for topic in topics:
        if not rows[topic]:
            raise DataError(f"topic {topic!r} has no messages", source=source)
    return {
        topic: _Stream(
            topic=topic,
            msgtype=types[topic],
            stamp_ns=np.asarray(stamps[topic], dtype=np.int64),
            values=np.asarray(rows[topic], dtype=np.float64),
            frame_ids=tuple(frames[topic]),
        )
        for topic in topics
    }


def _check_stream(stream: _Stream, stamp: Stamp, source: str, rows: IntArray) -> None:
    """Finite values in the messages ``rows`` and, for header stamps, stamps that were set."""
    bad = ~np.isfinite(stream.values[rows]).all(axis=1)
    if bad.any():
        first = int(rows[np.argmax(bad)])
        raise DataError(
            f"topic {stream.topic!r}: non-finite value {stream.values[first].tolist()} "
            f"in message {first} (bag order, from 0)",
            source=source,
        )
    unset = stream.stamp_ns[rows] == 0
    if stamp == "header" and unset.any():
        first = int(rows[np.argmax(unset)])
        raise DataError(
            f"topic {stream.topic!r}: header stamp is 0 (never set) in message {first}; "
            "read this bag with stamp='receive'",
            source=source,
        )


def _all_rows(stream: _Stream) -> IntArray:
    return np.arange(len(stream.values), dtype=np.int64)


def _ordered(stamp_ns: IntArray, topic: str, source: str) -> tuple[IntArray, list[str]]:
    """Indices that sort the stamps (stable) without exact repeats, and the repairs made."""
    repairs: list[str] = []
    n_back = int(np.count_nonzero(np.diff(stamp_ns) < 0))
    order = np.argsort(stamp_ns, kind="stable")
    if n_back:
        repairs.append(log_repair(
            source,
            f"topic {topic!r}: {n_back} message stamp(s) go back in time (a bag is written "
            "in receive order): messages sorted by stamp",
        ))
    repeat = np.concatenate([[False], np.diff(stamp_ns[order]) == 0])
    n_repeat = int(np.count_nonzero(repeat))
    if n_repeat:
        repairs.append(log_repair(
            source,
            f"topic {topic!r}: {n_repeat} message(s) repeat the stamp of the one before: "
            "dropped, the first kept",
        ))
    return np.asarray(order[~repeat], dtype=np.int64), repairs


def _seconds_from(stamp_ns: IntArray, epoch_ns: int) -> FloatArray:
    """t_s = (stamp_ns − epoch_ns) / 10⁹, the difference taken in integers."""
    return np.asarray((stamp_ns - epoch_ns) / NS_PER_S, dtype=np.float64)


def _nominal_rate_hz(imu: ImuData) -> float | None:
    """f = the IMU's rate (1 / median Δt), snapped to 100, 200 or 400 Hz when
    |f − f_std| ≤ 2 % · f_std.

    None for fewer than two samples.
    """
    if imu.n_samples < 2:
        return None
    rate_hz = imu.rate_hz
    for standard_hz in STANDARD_RATES_HZ:
        if abs(rate_hz - standard_hz) <= RATE_SNAP_TOLERANCE * standard_hz:
            return standard_hz
    return rate_hz


@dataclass(frozen=True, eq=False)
class _Truth:
    track: Track
    origin_lla: Lla | None
    frame_id: str
    repairs: list[str]


def _imu(stream: _Stream, stamp: Stamp, source: str) -> tuple[ImuData, int, list[str]]:
    """The IMU samples, the epoch (first stamp, ns) and the repairs made."""
    _check_stream(stream, stamp, source, _all_rows(stream))
    keep, repairs = _ordered(stream.stamp_ns, stream.topic, source)
    stamp_ns, values = stream.stamp_ns[keep], stream.values[keep]
    epoch_ns = int(stamp_ns[0])
    imu = ImuData(
        t_s=_seconds_from(stamp_ns, epoch_ns),
        acc_mps2=values[:, 0:3],
        gyr_rps=values[:, 3:6],
        source=f"{source}:{stream.topic}",
    )
    return imu, epoch_ns, repairs


def _odometry_truth(stream: _Stream, stamp: Stamp, epoch_ns: int, source: str) -> _Truth:
    """Odometry positions, ENU world frame → NED (frame origin kept)."""
    _check_stream(stream, stamp, source, _all_rows(stream))
    frame_id = _single_frame(stream, source)
    if frame_id.lstrip("/").lower() not in ENU_WORLD_FRAMES:
        logger.warning(
            "%s: topic %r: odometry frame_id %r is not a usual ENU world frame (%s); its "
            "positions are read as ENU (x east, y north, z up) all the same",
            source, stream.topic, frame_id, ", ".join(sorted(ENU_WORLD_FRAMES)),
        )
    keep, repairs = _ordered(stream.stamp_ns, stream.topic, source)
    track = Track(
        t_s=_seconds_from(stream.stamp_ns[keep], epoch_ns),
        pos_m=enu_to_ned_m(stream.values[keep]),
        source=f"{source}:{stream.topic}",
    )
    return _Truth(track, None, frame_id, repairs)


def _single_frame(stream: _Stream, source: str) -> str:
    if len({frame.lstrip("/") for frame in stream.frame_ids}) > 1:
        raise DataError(
            f"topic {stream.topic!r}: positions in several frames {list(stream.frame_ids)} "
            "cannot form one track",
            source=source,
        )
    return stream.frame_ids[0]


def _navsatfix_truth(stream: _Stream, stamp: Stamp, epoch_ns: int, source: str) -> _Truth:
    """GNSS fixes with status ≥ 0 → NED metres around the first of them."""
    has_fix = stream.values[:, 3] > STATUS_NO_FIX
    fixed = np.flatnonzero(has_fix).astype(np.int64)
    repairs: list[str] = []
    n_no_fix = len(stream.values) - len(fixed)
    if len(fixed) == 0:
        raise DataError(
            f"topic {stream.topic!r}: none of its {n_no_fix} fixes has a position "
            "(all STATUS_NO_FIX)",
            source=source,
        )
    if n_no_fix:
        repairs.append(log_repair(
            source, f"topic {stream.topic!r}: {n_no_fix} fix(es) with STATUS_NO_FIX dropped"
        ))
    _check_stream(stream, stamp, source, fixed)
    keep, order_repairs = _ordered(stream.stamp_ns[fixed], stream.topic, source)
    rows = fixed[keep]
    lla = stream.values[rows, :3]
    origin: Lla = (float(lla[0, 0]), float(lla[0, 1]), float(lla[0, 2]))
    track = Track(
        t_s=_seconds_from(stream.stamp_ns[rows], epoch_ns),
        pos_m=lla_to_ned_m(lla[:, 0], lla[:, 1], lla[:, 2], origin),
        source=f"{source}:{stream.topic}",
    )
    return _Truth(track, origin, stream.frame_ids[0], repairs + order_repairs)


def _recording(path: Path, streams: dict[str, _Stream], options: BagOptions) -> Recording:
    source = str(path)
    imu, epoch_ns, repairs = _imu(streams[options.imu_topic], options.stamp, source)
    truth: _Truth | None = None
    if options.gt_topic is not None:
        gt = streams[options.gt_topic]
        build = _odometry_truth if gt.msgtype == ODOMETRY_MSGTYPE else _navsatfix_truth
        truth = build(gt, options.stamp, epoch_ns, source)
        repairs += truth.repairs
    meta = RecordingMeta(
        epoch_unix_s=epoch_ns / NS_PER_S,
        origin_lla=None if truth is None else truth.origin_lla,
        gyro_unit="rad/s",
        gyro_unit_source="declared",
        source=source,
        ground_truth_source=None if truth is None else "gnss",
        repairs=tuple(repairs),
        extra={
            "layout": "rosbag",
            "imu_topic": options.imu_topic,
            "gt_topic": options.gt_topic,
            "gt_frame_id": None if truth is None else truth.frame_id,
            "stamp": options.stamp,
        },
    )
    return Recording(
        name=path.stem if path.is_file() else path.name,
        imu=imu,
        ground_truth=None if truth is None else truth.track,
        nominal_rate_hz=_nominal_rate_hz(imu),
        subject=options.subject,
        meta=meta,
    )
