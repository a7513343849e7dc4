"""Readers and writers, and :func:`load` which recognises what a path holds.

Recognised paths:

- a dogdr recording folder (``recording.json``), see :mod:`dogdr.io.native`;
- a DogMotion recording folder (``imu_converted.csv`` and/or ``gps_converted.csv``), see
  :mod:`dogdr.io.ddr`;
- a dataset folder: a folder whose sub-folders are recordings of either kind;
- an NMEA log (``.txt``, ``.nmea``, ``.log``): a GNSS-only recording, see :mod:`dogdr.io.nmea`.

A generic IMU CSV needs a column map and units: :func:`dogdr.io.generic.read_imu_csv`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from dogdr.data import Recording, RecordingMeta, Subject
from dogdr.errors import DataError
from dogdr.io.ddr import (
    DdrOptions,
    is_ddr_recording,
    natural_key,
    read_ddr_recording,
    write_ddr_recording,
)
from dogdr.io.native import is_native_recording, read_recording, write_recording

Layout = Literal["dogdr", "ddr"]
LAYOUTS: tuple[Layout, ...] = ("dogdr", "ddr")
NMEA_SUFFIXES = (".txt", ".nmea", ".log")

__all__ = [
    "LAYOUTS",
    "DdrOptions",
    "Layout",
    "is_recording_folder",
    "load",
    "load_one",
    "write",
]


def is_recording_folder(path: Path) -> bool:
    return is_native_recording(path) or is_ddr_recording(path)


def load(path: Path, ddr_options: DdrOptions | None = None) -> list[Recording]:
    """Every recording at ``path`` (a recording folder, a dataset folder or an NMEA log)."""
    path = Path(path)
    if not path.exists():
        raise DataError("no such file or folder", source=str(path))
    if path.is_file():
        return [_load_file(path, ddr_options)]
    if is_recording_folder(path):
        return [_load_folder(path, ddr_options)]
    children = sorted(
        (child for child in path.iterdir() if child.is_dir() and is_recording_folder(child)),
        key=lambda child: natural_key(child.name),
    )
    if not children:
        raise DataError(
            "neither a recording folder nor a dataset folder of recordings "
            "(no recording.json, imu_converted.csv or gps_converted.csv found)",
            source=str(path),
        )
    return [_load_folder(child, ddr_options) for child in children]


def load_one(path: Path, ddr_options: DdrOptions | None = None) -> Recording:
    """The single recording at ``path``; a dataset folder is an error here."""
    recordings = load(path, ddr_options)
    if len(recordings) != 1:
        raise DataError(
            f"holds {len(recordings)} recordings; pass one recording folder", source=str(path)
        )
    return recordings[0]


def _load_folder(path: Path, ddr_options: DdrOptions | None) -> Recording:
    if is_native_recording(path):
        return read_recording(path)
    return read_ddr_recording(path, ddr_options)


def _load_file(path: Path, ddr_options: DdrOptions | None) -> Recording:
    if path.suffix.lower() in NMEA_SUFFIXES:
        from dogdr.io.nmea import read_nmea_track

        subject: Subject = ddr_options.subject if ddr_options else "dog"
        track, origin, epoch = read_nmea_track(path)
        meta = RecordingMeta(
            epoch_unix_s=epoch,
            origin_lla=origin,
            source=str(path),
            ground_truth_source="gnss",
            extra={"layout": "nmea"},
        )
        return Recording(
            name=path.stem, imu=None, ground_truth=track, subject=subject, meta=meta
        )
    if path.name == "recording.json":
        return read_recording(path.parent)
    raise DataError(
        "cannot tell what this file holds: pass a recording or dataset folder, an NMEA log, "
        "or read a generic IMU CSV with a column map (dogdr convert --columns ...)",
        source=str(path),
    )


def write(recording: Recording, folder: Path, layout: Layout = "dogdr") -> Path:
    """Write one recording into ``folder`` in dogdr's format or the authors' layout."""
    if layout == "ddr":
        return write_ddr_recording(recording, folder, nmea=recording.meta.origin_lla is not None)
    return write_recording(recording, folder)
