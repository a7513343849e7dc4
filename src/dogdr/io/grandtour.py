"""GrandTour missions (ETH Zürich, ANYmal D + NovAtel CPT7) in their zarr layout.

A mission, as a user downloads and unpacks it::

    MISSION/
      data/                 zarr group, format 2 (``.zgroup``); format 3 (``zarr.json``) also read
        .zgroup
        cpt7_imu/           one subgroup per topic: arrays + attributes
          timestamp         (N,) float64 Unix seconds
          ang_vel           (N, 3) rad/s            lin_acc   (N, 3) m/s², gravity included
          orien, *_cov      (never read here)
        cpt7_ie_tc_odometry/
          timestamp, pose_pos (N, 3) m in ``enu_origin``, pose_orien (N, 4) x, y, z, w, ...
        navsatfix_cpt7_ie_tc/
          timestamp, lat, long (degrees), alt (metres)
        ...                 cameras, lidars: gigabytes, never touched
      metadata/<topic>.yaml ``frame_id: ...`` and ``topic: ...`` lines

Reading is lazy: the group is opened with ``zarr.open_group(..., mode="r")`` and only the
arrays named below, of the chosen IMU topic and the chosen ground-truth topic, are loaded
(shapes and lengths are checked from the arrays' metadata before any chunk is read).

Conventions and decisions:

- IMU: ``ang_vel`` (rad/s, declared) and ``lin_acc`` (m/s², specific force with gravity as
  in ROS ``sensor_msgs/Imu``: +g on the up axis at rest) are kept in the sensor frame, with
  t_s = stamp − first IMU stamp; ``meta.epoch_unix_s`` is the first IMU stamp.
- Body frame (``GrandTourOptions.body_frame``): the topic's ``transform`` attribute gives
  the sensor frame's pose in a body frame, accepted as a dict
  ``{"translation": [x, y, z], "rotation": [qx, qy, qz, qw], "base_frame": "base"}``
  (the components may also be ``{"x": .., "y": .., "z": ..[, "w": ..]}`` dicts, the base
  frame key ``base_frame_id``), as a flat list ``[x, y, z, qx, qy, qz, qw]`` or as a JSON
  string of either. Vectors are rotated, v_b = R_bs v_s; the translation (lever arm) is
  ignored: a rigid lever arm r would add ω̇ × r + ω × (ω × r) to the specific force.
- Ground truth from an odometry topic (any topic with ``pose_pos``): ``enu_origin`` is a
  local East-North-Up frame in metres (ROS REP-103), so (north, east, down) =
  (y, x, −z). Another frame_id is still read as ENU, with a warning naming it.
  ``meta.origin_lla`` stays None (the ENU origin's geodetic position is not stored).
- Ground truth from a NavSatFix topic (``lat``, ``long``, ``alt``): NED metres around the
  first fix (:func:`dogdr.geo.lla_to_ned_m`), and ``meta.origin_lla`` is that fix.
- Samples: a non-finite value, a decreasing timestamp or a repeated timestamp with
  different values raises :class:`DataError` naming the topic/array and the sample index;
  an exact duplicate sample (same stamp, same values) is dropped and logged as a repair.
- Damage: a missing topic (the error lists the available ones), a missing array, arrays of
  different lengths, wrong shapes, empty arrays, a truncated or corrupt chunk (zarr raises
  on decoding) and a missing chunk file (zarr would silently return the fill value) all
  raise :class:`DataError` naming the mission and topic/array.
- A root ``data/.zgroup`` that is not valid zarr metadata (reported for some published copies)
  is worked around by opening the topic subgroups directly, logged as a repair.
"""

from __future__ import annotations

import json
import logging
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from dogdr.data import ImuData, Recording, RecordingMeta, Track
from dogdr.errors import DataError, log_repair
from dogdr.geo import enu_to_ned_m, lla_to_ned_m

if TYPE_CHECKING:
    import zarr

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

logger = logging.getLogger("dogdr")

LAYOUT = "grandtour-zarr"
DATA_DIR = "data"
METADATA_DIR = "metadata"
V2_GROUP_FILE = ".zgroup"
V3_META_FILE = "zarr.json"
ENU_FRAME = "enu_origin"
STAMP_ARRAY = "timestamp"
IMU_ARRAYS = ("ang_vel", "lin_acc")
ODOMETRY_ARRAYS = ("pose_pos",)
NAVSATFIX_ARRAYS = ("lat", "long", "alt")
GT_TOPICS = ("cpt7_ie_tc_odometry", "navsatfix_cpt7_ie_tc", "cpt7_ie_rt_odometry")
NOMINAL_RATES_HZ = {"cpt7_imu": 100.0, "anymal_imu": 400.0}
QUAT_NORM_TOLERANCE = 1e-3


@dataclass(frozen=True)
class GrandTourOptions:
    """What to read from a GrandTour mission.

    Attributes:
        imu_topic: the IMU topic (``cpt7_imu`` 100 Hz, ``anymal_imu`` 400 Hz, ``adis_imu``,
            ``alphasense_imu``, ``stim320_imu``).
        gt_topic: the ground-truth topic: an odometry topic (``cpt7_ie_tc_odometry``,
            ``cpt7_ie_rt_odometry``) or a NavSatFix topic (``navsatfix_cpt7_ie_tc``).
        body_frame: rotate the IMU vectors into the base frame of the topic's ``transform``.
        subject: the recording's subject.
    """

    imu_topic: str = "cpt7_imu"
    gt_topic: str = "cpt7_ie_tc_odometry"
    body_frame: bool = False
    subject: Literal["dog", "robot"] = "robot"


@dataclass(frozen=True, eq=False)
class SensorTransform:
    """A sensor frame's pose in a base frame.

    Attributes:
        translation_m: the sensor origin in the base frame, metres, (3,).
        quat_bs_wxyz: sensor-to-base rotation, scalar first, unit norm, (4,).
        base_frame: the base frame's name, when given.
    """

    translation_m: FloatArray
    quat_bs_wxyz: FloatArray
    base_frame: str | None = None


# ---------------------------------------------------------------------------- discovery


def is_zarr_mission(path: Path) -> bool:
    """True for a folder whose ``data/`` holds zarr group metadata (format 2 or 3)."""
    data = Path(path) / DATA_DIR
    return (data / V2_GROUP_FILE).is_file() or (data / V3_META_FILE).is_file()


def list_topics(path: Path) -> list[str]:
    """The topic subgroups of a mission, sorted (read from the folder, no array is opened)."""
    data = Path(path) / DATA_DIR
    if not data.is_dir():
        return []
    return sorted(child.name for child in data.iterdir() if _is_group_folder(child))


def _is_group_folder(folder: Path) -> bool:
    if not folder.is_dir():
        return False
    if (folder / V2_GROUP_FILE).is_file():
        return True
    meta = folder / V3_META_FILE
    if not meta.is_file():
        return False
    try:
        node = json.loads(meta.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return isinstance(node, dict) and node.get("node_type") == "group"


# ---------------------------------------------------------------------------- reading


def read_zarr_mission(path: Path, options: GrandTourOptions | None = None) -> Recording:
    """Read the IMU and ground truth of the GrandTour mission folder ``path``."""
    opts = options if options is not None else GrandTourOptions()
    mission = _Mission.open(Path(path))
    imu_group = mission.topic(opts.imu_topic)
    gt_group = mission.topic(opts.gt_topic)
    imu = mission.samples(imu_group, opts.imu_topic, IMU_ARRAYS)
    gt_kind = mission.gt_kind(gt_group, opts.gt_topic)
    gt = mission.samples(gt_group, opts.gt_topic, _GT_ARRAYS[gt_kind])
    extra: dict[str, Any] = {
        "layout": LAYOUT,
        "imu_topic": opts.imu_topic,
        "gt_topic": opts.gt_topic,
        "imu_frame_id": mission.frame_id(imu_group, opts.imu_topic),
        "gt_frame_id": mission.frame_id(gt_group, opts.gt_topic),
        "body_frame": opts.body_frame,
    }
    acc_mps2, gyr_rps = imu.columns["lin_acc"], imu.columns["ang_vel"]
    if opts.body_frame:
        transform = mission.transform(imu_group, opts.imu_topic)
        acc_mps2 = rotate_to_base(acc_mps2, transform)
        gyr_rps = rotate_to_base(gyr_rps, transform)
        extra["imu_base_frame_id"] = transform.base_frame
    epoch_unix_s = float(imu.stamps_s[0])
    imu_data = ImuData(
        t_s=imu.stamps_s - epoch_unix_s,
        acc_mps2=acc_mps2,
        gyr_rps=gyr_rps,
        source=f"{mission.source}:{opts.imu_topic}",
    )
    pos_ned_m, origin_lla = _ground_truth_ned(gt, gt_kind, extra["gt_frame_id"], mission,
                                              opts.gt_topic)
    track = Track(gt.stamps_s - epoch_unix_s, pos_ned_m, source=f"{mission.source}:{opts.gt_topic}")
    meta = _meta(mission, epoch_unix_s, origin_lla, (imu, gt), extra)
    return Recording(
        name=mission.name,
        imu=imu_data,
        ground_truth=track,
        nominal_rate_hz=_nominal_rate_hz(opts.imu_topic, imu_data),
        subject=opts.subject,
        meta=meta,
    )


def _meta(
    mission: _Mission,
    epoch_unix_s: float,
    origin_lla: tuple[float, float, float] | None,
    topics: tuple[_TopicSamples, ...],
    extra: dict[str, Any],
) -> RecordingMeta:
    repairs = mission.repairs + tuple(text for topic in topics for text in topic.repairs)
    return RecordingMeta(
        epoch_unix_s=epoch_unix_s,
        origin_lla=origin_lla,
        gyro_unit="rad/s",
        gyro_unit_source="declared",
        source=mission.source,
        ground_truth_source="gnss",
        repairs=repairs,
        extra=extra,
    )


def _nominal_rate_hz(topic: str, imu: ImuData) -> float | None:
    """The declared rate of a known topic, else 1 / median sample interval."""
    if topic in NOMINAL_RATES_HZ:
        return NOMINAL_RATES_HZ[topic]
    return imu.rate_hz if imu.rate_hz > 0 else None


GtKind = Literal["odometry", "navsatfix"]
_GT_ARRAYS: dict[GtKind, tuple[str, ...]] = {
    "odometry": ODOMETRY_ARRAYS,
    "navsatfix": NAVSATFIX_ARRAYS,
}


def _ground_truth_ned(
    gt: _TopicSamples, kind: GtKind, frame_id: str, mission: _Mission, topic: str
) -> tuple[FloatArray, tuple[float, float, float] | None]:
    if kind == "odometry":
        if frame_id != ENU_FRAME:
            logger.warning(
                "%s: %s has frame_id %r, not %r; reading its positions as local ENU metres",
                mission.source, topic, frame_id, ENU_FRAME,
            )
        return enu_to_ned_m(gt.columns["pose_pos"]), None
    lat, lon, alt = (gt.columns[name][:, 0] for name in NAVSATFIX_ARRAYS)
    origin = (float(lat[0]), float(lon[0]), float(alt[0]))
    return lla_to_ned_m(lat, lon, alt, origin), origin


def rotate_to_base(vec_s: FloatArray, transform: SensorTransform) -> FloatArray:
    """v_b = R_bs v_s for each row of ``vec_s`` (N, 3); the lever arm is not applied."""
    quat_xyzw = np.roll(transform.quat_bs_wxyz, -1)
    return np.asarray(Rotation.from_quat(quat_xyzw).apply(vec_s), dtype=np.float64)


# ---------------------------------------------------------------------------- transforms


def parse_transform(value: Any, *, source: str, field: str) -> SensorTransform:
    """A :class:`SensorTransform` from a ``transform`` attribute (see the module docstring)."""
    if isinstance(value, str):
        try:
            value = json.loads(value)
        except ValueError as exc:
            raise DataError(f"transform is not JSON: {exc}", source=source, field=field) from exc
    if isinstance(value, dict):
        if "translation" not in value or "rotation" not in value:
            raise DataError(
                f"transform needs 'translation' and 'rotation', got keys {sorted(value)}",
                source=source,
                field=field,
            )
        translation = _vector(value["translation"], "xyz", source=source, field=field)
        quat_xyzw = _vector(value["rotation"], "xyzw", source=source, field=field)
        base = value.get("base_frame", value.get("base_frame_id"))
        base_frame = None if base is None else str(base)
    elif isinstance(value, list | tuple):
        flat = _numbers(value, 7, source=source, field=field)
        translation, quat_xyzw, base_frame = flat[:3], flat[3:], None
    else:
        raise DataError(
            f"transform must be a dict, a list of 7 numbers or JSON, got {type(value).__name__}",
            source=source,
            field=field,
        )
    return SensorTransform(
        translation_m=translation,
        quat_bs_wxyz=_unit_quat_wxyz(quat_xyzw, source=source, field=field),
        base_frame=base_frame,
    )


def _vector(value: Any, axes: str, *, source: str, field: str) -> FloatArray:
    if isinstance(value, dict):
        missing = [axis for axis in axes if axis not in value]
        if missing:
            raise DataError(
                f"transform component lacks {missing}", source=source, field=field
            )
        value = [value[axis] for axis in axes]
    return _numbers(value, len(axes), source=source, field=field)


def _numbers(value: Any, count: int, *, source: str, field: str) -> FloatArray:
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise DataError(f"transform is not numeric: {exc}", source=source, field=field) from exc
    if array.shape != (count,) or not np.isfinite(array).all():
        raise DataError(
            f"transform component must be {count} finite numbers, got {value!r}",
            source=source,
            field=field,
        )
    return array


def _unit_quat_wxyz(quat_xyzw: FloatArray, *, source: str, field: str) -> FloatArray:
    """x, y, z, w → w, x, y, z divided by its norm, which must be 1 within 1e-3."""
    norm = float(np.linalg.norm(quat_xyzw))
    if abs(norm - 1.0) > QUAT_NORM_TOLERANCE:
        raise DataError(
            f"transform rotation {quat_xyzw.tolist()} is not a unit quaternion (norm {norm:.6g})",
            source=source,
            field=field,
        )
    return np.roll(quat_xyzw / norm, 1)


# ---------------------------------------------------------------------------- the mission


@dataclass(frozen=True, eq=False)
class _TopicSamples:
    """One topic's stamps (N,) in Unix seconds and its arrays as (N, k) columns."""

    stamps_s: FloatArray
    columns: dict[str, FloatArray]
    repairs: tuple[str, ...]


@dataclass(frozen=True, eq=False)
class _Mission:
    path: Path
    root: zarr.Group | None
    repairs: tuple[str, ...]

    @property
    def source(self) -> str:
        return str(self.path)

    @property
    def name(self) -> str:
        return self.path.resolve().name

    @property
    def data_dir(self) -> Path:
        return self.path / DATA_DIR

    @classmethod
    def open(cls, path: Path) -> _Mission:
        import zarr  # imported on first use: ``import dogdr.io`` works without zarr

        if not path.is_dir():
            raise DataError("no such mission folder", source=str(path))
        if not is_zarr_mission(path):
            raise DataError(
                f"not a GrandTour zarr mission: no {DATA_DIR}/{V2_GROUP_FILE} "
                f"(zarr format 2) or {DATA_DIR}/{V3_META_FILE} (format 3)",
                source=str(path),
            )
        try:
            root = zarr.open_group(str(path / DATA_DIR), mode="r")
        except Exception as exc:  # unreadable root metadata: open topics one by one
            repair = log_repair(
                str(path),
                f"{DATA_DIR}/ root group metadata unreadable ({type(exc).__name__}: {exc}); "
                "opened the topic subgroups directly",
            )
            return cls(path, None, (repair,))
        return cls(path, root, ())

    def topic(self, name: str) -> zarr.Group:
        """The topic's group; a DataError listing the available topics when it is absent."""
        import zarr

        available = list_topics(self.path)
        if name not in available:
            hint = ""
            if (self.data_dir / f"{name}.tar").is_file():
                hint = f" ({DATA_DIR}/{name}.tar is there: extract it first)"
            raise DataError(
                f"no topic {name!r}{hint}; available topics: {', '.join(available) or 'none'}",
                source=self.source,
                field=name,
            )
        try:
            node = (
                self.root[name]
                if self.root is not None
                else zarr.open_group(str(self.data_dir / name), mode="r")
            )
        except Exception as exc:
            raise DataError(
                f"cannot open topic group: {type(exc).__name__}: {exc}",
                source=self.source,
                field=name,
            ) from exc
        if not isinstance(node, zarr.Group):
            raise DataError("not a zarr group", source=self.source, field=name)
        return node

    def frame_id(self, group: zarr.Group, topic: str) -> str:
        """The group's ``frame_id`` attribute, else the one in ``metadata/<topic>.yaml``."""
        frame = group.attrs.get("frame_id")
        if isinstance(frame, str) and frame:
            return frame
        yaml = read_yaml_scalars(self.path / METADATA_DIR / f"{topic}.yaml")
        return yaml.get("frame_id", "")

    def transform(self, group: zarr.Group, topic: str) -> SensorTransform:
        field = f"{topic}/transform"
        value = group.attrs.get("transform")
        if value is None or value == {} or value == []:
            raise DataError(
                "body_frame=True but the topic has no 'transform' attribute; "
                "read it with body_frame=False (sensor frame)",
                source=self.source,
                field=field,
            )
        return parse_transform(value, source=self.source, field=field)

    def gt_kind(self, group: zarr.Group, topic: str) -> GtKind:
        if all(_has_array(group, name) for name in ODOMETRY_ARRAYS):
            return "odometry"
        if all(_has_array(group, name) for name in NAVSATFIX_ARRAYS):
            return "navsatfix"
        raise DataError(
            f"neither an odometry topic (arrays {list(ODOMETRY_ARRAYS)}) nor a NavSatFix "
            f"topic (arrays {list(NAVSATFIX_ARRAYS)}); it has {_member_names(group)}",
            source=self.source,
            field=topic,
        )

    def samples(self, group: zarr.Group, topic: str, names: tuple[str, ...]) -> _TopicSamples:
        """Load ``timestamp`` and ``names`` of one topic, checked and in time order."""
        stamp_node = self._array(group, topic, STAMP_ARRAY)
        n = _check_shape(stamp_node, 1, source=self.source, field=f"{topic}/{STAMP_ARRAY}")
        widths = {name: _expected_width(name) for name in names}
        nodes = {name: self._array(group, topic, name) for name in names}
        for name, node in nodes.items():
            rows = _check_shape(node, widths[name], source=self.source, field=f"{topic}/{name}")
            if rows != n:
                raise DataError(
                    f"{rows} samples but {STAMP_ARRAY} has {n}",
                    source=self.source,
                    field=f"{topic}/{name}",
                )
        stamps = self._load(stamp_node, topic, STAMP_ARRAY).reshape(n)
        columns = {
            name: self._load(node, topic, name).reshape(n, widths[name])
            for name, node in nodes.items()
        }
        return _ordered(stamps, columns, topic, self.source)

    def _array(self, group: zarr.Group, topic: str, name: str) -> zarr.Array[Any]:
        import zarr

        field = f"{topic}/{name}"
        try:
            node = group[name]
        except KeyError:
            raise DataError(
                f"no array {name!r} in topic {topic!r} (it has {_member_names(group)})",
                source=self.source,
                field=field,
            ) from None
        except Exception as exc:
            raise DataError(
                f"cannot open array: {type(exc).__name__}: {exc}", source=self.source, field=field
            ) from exc
        if not isinstance(node, zarr.Array):
            raise DataError("not a zarr array", source=self.source, field=field)
        return node

    def _load(self, node: zarr.Array[Any], topic: str, name: str) -> FloatArray:
        """All of one array as float64; damaged chunk files become a DataError."""
        field = f"{topic}/{name}"
        if not np.issubdtype(node.dtype, np.number):
            raise DataError(f"dtype {node.dtype} is not numeric", source=self.source, field=field)
        _check_blosc_chunk_sizes(self.data_dir / topic / name, source=self.source, field=field)
        try:
            initialized = node.nchunks_initialized
            values = np.asarray(node[...], dtype=np.float64)
        except Exception as exc:
            raise DataError(
                f"cannot read the array (truncated or corrupt chunk file?): "
                f"{type(exc).__name__}: {exc}",
                source=self.source,
                field=field,
            ) from exc
        if initialized < node.nchunks:
            raise DataError(
                f"{node.nchunks - initialized} of {node.nchunks} chunk files are missing "
                "(incomplete download or extraction?); zarr would return the fill value",
                source=self.source,
                field=field,
            )
        _check_finite(values.reshape(len(values), -1), source=self.source, field=field)
        return values


BLOSC_HEADER_BYTES = 16


def _check_blosc_chunk_sizes(array_dir: Path, *, source: str, field: str) -> None:
    """A Blosc chunk (zarr format 2) states its compressed size (bytes 12-15 of its header):
    a chunk file shorter or longer than that is damaged. Checked before decoding because
    Blosc decodes from the header's size, so a truncated file can otherwise decode into
    garbage instead of failing.
    """
    meta_file = array_dir / ".zarray"
    if not meta_file.is_file():
        return  # zarr format 3 or a store without files: the codecs check themselves
    try:
        compressor = json.loads(meta_file.read_text(encoding="utf-8")).get("compressor") or {}
    except (OSError, json.JSONDecodeError):
        return  # zarr reports a broken .zarray when it opens the array
    if compressor.get("id") != "blosc":
        return
    for chunk in array_dir.iterdir():
        if chunk.name.startswith(".") or not chunk.is_file():
            continue
        size = chunk.stat().st_size
        with chunk.open("rb") as handle:
            header = handle.read(BLOSC_HEADER_BYTES)
        stated = int.from_bytes(header[12:16], "little") if len(header) == 16 else -1
        if stated != size:
            raise DataError(
                f"truncated or corrupt chunk file {chunk.name!r}: {size} bytes, its Blosc "
                f"header says {stated}",
                source=source,
                field=field,
            )


def _expected_width(name: str) -> int:
    return 1 if name in NAVSATFIX_ARRAYS else 3


def _check_shape(node: zarr.Array[Any], width: int, *, source: str, field: str) -> int:
    """Rows N of an (N,) or (N, 1) array (width 1) or of an (N, width) array; N must be > 0."""
    shape = tuple(int(size) for size in node.shape)
    if width == 1:
        ok = len(shape) == 1 or (len(shape) == 2 and shape[1] == 1)
        expected = "(N,) or (N, 1)"
    else:
        ok = len(shape) == 2 and shape[1] == width
        expected = f"(N, {width})"
    if not ok:
        raise DataError(f"shape {shape}, expected {expected}", source=source, field=field)
    if shape[0] == 0:
        raise DataError("empty array (no samples)", source=source, field=field)
    return shape[0]


def _has_array(group: zarr.Group, name: str) -> bool:
    """Whether ``group`` has a member ``name`` (its metadata is opened, no chunk is read)."""
    try:
        group[name]
    except KeyError:
        return False
    except Exception:
        return True  # present but damaged: reading it reports the damage
    return True


def _member_names(group: zarr.Group) -> list[str]:
    try:
        return sorted(group.keys())
    except Exception:
        return []


def _check_finite(values: FloatArray, *, source: str, field: str) -> None:
    bad = ~np.isfinite(values).all(axis=1)
    if bad.any():
        index = int(np.argmax(bad))
        raise DataError(
            f"non-finite value {values[index].tolist()} at sample {index}",
            source=source,
            field=field,
        )


def _ordered(
    stamps_s: FloatArray, columns: dict[str, FloatArray], topic: str, source: str
) -> _TopicSamples:
    """Reject decreasing stamps and conflicting repeats; drop exact duplicate samples."""
    field = f"{topic}/{STAMP_ARRAY}"
    steps = np.diff(stamps_s)
    if (steps < 0).any():
        index = int(np.argmax(steps < 0)) + 1
        raise DataError(
            f"timestamps not increasing at sample {index}: "
            f"{float(stamps_s[index - 1])!r} then {float(stamps_s[index])!r}",
            source=source,
            field=field,
        )
    repeat = np.concatenate([[False], steps == 0])
    if not repeat.any():
        return _TopicSamples(stamps_s, columns, ())
    same = _same_as_previous(columns, repeat)
    conflict = repeat & ~same
    if conflict.any():
        index = int(np.argmax(conflict))
        differ = [name for name, col in columns.items() if (col[index] != col[index - 1]).any()]
        raise DataError(
            f"timestamp {float(stamps_s[index])!r} repeated at sample {index} with different "
            f"values in {differ}",
            source=source,
            field=field,
        )
    keep = ~repeat
    repair = log_repair(
        source,
        f"{topic}: dropped {int(repeat.sum())} exact duplicate samples "
        f"(first at sample {int(np.argmax(repeat))})",
    )
    return _TopicSamples(
        stamps_s[keep], {name: col[keep] for name, col in columns.items()}, (repair,)
    )


def _same_as_previous(columns: dict[str, FloatArray], candidates: BoolArray) -> BoolArray:
    """Rows k equal to row k − 1 in every column (row 0 never), for the candidate rows."""
    same = candidates.copy()
    for col in columns.values():
        equal = np.concatenate([[False], (col[1:] == col[:-1]).all(axis=1)])
        same &= equal
    return same


def read_yaml_scalars(path: Path) -> dict[str, str]:
    """``key: value`` lines of a small YAML file (no nesting, quotes stripped); {} if absent."""
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError):
        return {}
    pairs: dict[str, str] = {}
    for line in text.splitlines():
        key, sep, value = line.partition(":")
        if sep and key.strip() and not key.startswith((" ", "\t", "#", "-")):
            pairs[key.strip()] = value.split(" #")[0].strip().strip("'\"")
    return pairs
