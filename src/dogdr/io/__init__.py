"""Readers and writers, and :func:`load` which recognises what a path holds.

Recognised paths:

- a dogdr recording folder (``recording.json``), see :mod:`dogdr.io.native`;
- a DogMotion recording folder (``imu_converted.csv`` and/or ``gps_converted.csv``), see
  :mod:`dogdr.io.ddr`;
- a GrandTour zarr mission (``data/`` zarr group), see :mod:`dogdr.io.grandtour`;
- a ROS bag (ROS1 ``.bag``, ``.mcap``, a ROS2 bag folder, or a mission folder of ROS1 bags
  split by sensor), see :mod:`dogdr.io.rosbag`;
- a dataset folder: a folder whose entries are recordings of any of these kinds;
- an NMEA log (``.txt``, ``.nmea``, ``.log``): a GNSS-only recording, see :mod:`dogdr.io.nmea`.

A generic IMU CSV needs a column map and units: :func:`dogdr.io.generic.read_imu_csv`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from dogdr.data import Recording, RecordingMeta
from dogdr.errors import DataError
from dogdr.io.ddr import (
    DdrOptions,
    is_ddr_recording,
    natural_key,
    read_ddr_recording,
    write_ddr_recording,
)
from dogdr.io.grandtour import GrandTourOptions, is_zarr_mission, read_zarr_mission
from dogdr.io.native import is_native_recording, read_recording, write_recording
from dogdr.io.rosbag import BagOptions, is_bag, read_bag

Layout = Literal["dogdr", "ddr"]
LAYOUTS: tuple[Layout, ...] = ("dogdr", "ddr")
NMEA_SUFFIXES = (".txt", ".nmea", ".log")

__all__ = [
    "LAYOUTS",
    "DdrOptions",
    "Layout",
    "ReadOptions",
    "is_recording_folder",
    "load",
    "load_one",
    "write",
]


@dataclass(frozen=True)
class ReadOptions:
    """Reading options for every format; ``None`` topics keep each format's default.

    Attributes:
        ddr: DogMotion options (gyro unit, stamp rounding, NaN rows).
        imu_topic, gt_topic: topic names for GrandTour zarr missions (``cpt7_imu``,
            ``cpt7_ie_tc_odometry`` by default) or ROS bags (``/boxi/cpt7/imu``,
            ``/boxi/inertial_explorer/tc/odometry``).
        body_frame: express a zarr mission's IMU in the body frame of its transform.
    """

    ddr: DdrOptions = field(default_factory=DdrOptions)
    imu_topic: str | None = None
    gt_topic: str | None = None
    body_frame: bool = False

    def grandtour(self) -> GrandTourOptions:
        defaults = GrandTourOptions()
        return GrandTourOptions(
            imu_topic=self.imu_topic or defaults.imu_topic,
            gt_topic=self.gt_topic or defaults.gt_topic,
            body_frame=self.body_frame,
        )

    def bag(self) -> BagOptions:
        defaults = BagOptions()
        return BagOptions(
            imu_topic=self.imu_topic or defaults.imu_topic,
            gt_topic=self.gt_topic or defaults.gt_topic,
        )


def _read_options(options: ReadOptions | DdrOptions | None) -> ReadOptions:
    if isinstance(options, DdrOptions):
        return ReadOptions(ddr=options)
    return options or ReadOptions()


def is_recording_folder(path: Path) -> bool:
    return (
        is_native_recording(path)
        or is_ddr_recording(path)
        or is_zarr_mission(path)
        or (Path(path).is_dir() and is_bag(path))
    )


def _is_recording_entry(path: Path) -> bool:
    return is_recording_folder(path) if path.is_dir() else is_bag(path)


def load(path: Path, options: ReadOptions | DdrOptions | None = None) -> list[Recording]:
    """Every recording at ``path`` (a recording, a dataset folder, a bag or an NMEA log)."""
    path = Path(path)
    chosen = _read_options(options)
    if not path.exists():
        raise DataError("no such file or folder", source=str(path))
    if path.is_file():
        return [_load_file(path, chosen)]
    if is_recording_folder(path):
        return [_load_folder(path, chosen)]
    children = sorted(
        (child for child in path.iterdir() if _is_recording_entry(child)),
        key=lambda child: natural_key(child.name),
    )
    if not children:
        raise DataError(
            "neither a recording nor a dataset folder of recordings (no recording.json, "
            "imu_converted.csv, gps_converted.csv, zarr mission or ROS bag found)",
            source=str(path),
        )
    return [
        _load_folder(child, chosen) if child.is_dir() else _load_file(child, chosen)
        for child in children
    ]


def load_one(path: Path, options: ReadOptions | DdrOptions | None = None) -> Recording:
    """The single recording at ``path``; a dataset folder is an error here."""
    recordings = load(path, options)
    if len(recordings) != 1:
        raise DataError(
            f"holds {len(recordings)} recordings; pass one recording folder", source=str(path)
        )
    return recordings[0]


def _load_folder(path: Path, options: ReadOptions) -> Recording:
    if is_native_recording(path):
        return read_recording(path)
    if is_zarr_mission(path):
        return read_zarr_mission(path, options.grandtour())
    if is_ddr_recording(path):
        return read_ddr_recording(path, options.ddr)
    return read_bag(path, options.bag())


def _load_file(path: Path, options: ReadOptions) -> Recording:
    if is_bag(path):
        return read_bag(path, options.bag())
    if path.suffix.lower() in NMEA_SUFFIXES:
        from dogdr.io.nmea import read_nmea_track

        track, origin, epoch = read_nmea_track(path)
        meta = RecordingMeta(
            epoch_unix_s=epoch,
            origin_lla=origin,
            source=str(path),
            ground_truth_source="gnss",
            extra={"layout": "nmea"},
        )
        return Recording(
            name=path.stem, imu=None, ground_truth=track, subject=options.ddr.subject, meta=meta
        )
    if path.name == "recording.json":
        return read_recording(path.parent)
    raise DataError(
        "cannot tell what this file holds: pass a recording or dataset folder, a ROS bag, an "
        "NMEA log, or read a generic IMU CSV with a column map (dogdr convert --columns ...)",
        source=str(path),
    )


def write(recording: Recording, folder: Path, layout: Layout = "dogdr") -> Path:
    """Write one recording into ``folder`` in dogdr's format or the authors' layout."""
    if layout == "ddr":
        return write_ddr_recording(recording, folder, nmea=recording.meta.origin_lla is not None)
    return write_recording(recording, folder)
