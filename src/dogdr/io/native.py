"""dogdr's own recording format: one folder per recording, plain CSV plus a JSON manifest.

```
NAME/
  recording.json      manifest: format, version, name, subject, nominal_rate_hz, meta, files
  imu.csv             t_s,acc_x_mps2,acc_y_mps2,acc_z_mps2,gyr_x_rps,gyr_y_rps,gyr_z_rps
                      [,mag_x_ut,mag_y_ut,mag_z_ut]
  ground_truth.csv    t_s,north_m,east_m[,down_m]      (optional)
  gnss.csv            t_s,north_m,east_m[,down_m]      (optional: receiver fixes, when they
                                                        differ from the ground truth)
```
Units are SI and fixed by the column names; times are seconds from the recording start
(Unix time of t_s = 0 in ``meta.epoch_unix_s``). The CSV files are written first and the
manifest last, each atomically (temporary file + rename), so a folder with a manifest is
always complete. A dataset is a folder of such recording folders.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dogdr.data import SUBJECTS, ImuData, Recording, RecordingMeta, Subject, Track
from dogdr.errors import DataError
from dogdr.io._atomic import atomic_savetxt, atomic_write_text
from dogdr.io._manifest import read_manifest_json
from dogdr.io._table import read_numeric_table

FloatArray = NDArray[np.float64]

MANIFEST = "recording.json"
FORMAT_NAME = "dogdr-recording"
FORMAT_VERSION = 1
IMU_COLUMNS = (
    "t_s",
    "acc_x_mps2",
    "acc_y_mps2",
    "acc_z_mps2",
    "gyr_x_rps",
    "gyr_y_rps",
    "gyr_z_rps",
)
MAG_COLUMNS = ("mag_x_ut", "mag_y_ut", "mag_z_ut")
TRACK_COLUMNS = ("t_s", "north_m", "east_m", "down_m")
FILES = {"imu": "imu.csv", "ground_truth": "ground_truth.csv", "gnss": "gnss.csv"}


def is_native_recording(folder: Path) -> bool:
    return (Path(folder) / MANIFEST).is_file()


def write_recording(recording: Recording, folder: Path) -> Path:
    """Write ``recording`` into ``folder`` (created) in dogdr's format; returns the folder."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    files: dict[str, str] = {}
    if recording.imu is not None:
        _write_imu(recording.imu, folder / FILES["imu"])
        files["imu"] = FILES["imu"]
    for key, track in (("ground_truth", recording.ground_truth), ("gnss", recording.gnss)):
        if track is not None:
            _write_track(track, folder / FILES[key])
            files[key] = FILES[key]
    manifest = {
        "format": FORMAT_NAME,
        "version": FORMAT_VERSION,
        "name": recording.name,
        "subject": recording.subject,
        "nominal_rate_hz": recording.nominal_rate_hz,
        "files": files,
        "meta": recording.meta.to_json(),
    }
    atomic_write_text(folder / MANIFEST, json.dumps(manifest, indent=2) + "\n")
    return folder


def read_recording(folder: Path) -> Recording:
    """Read a recording folder written by :func:`write_recording`."""
    folder = Path(folder)
    manifest = _read_manifest(folder / MANIFEST)
    files: dict[str, str] = manifest.get("files", {})
    imu = _read_imu(folder / files["imu"]) if "imu" in files else None
    truth = _read_track(folder / files["ground_truth"]) if "ground_truth" in files else None
    gnss = _read_track(folder / files["gnss"]) if "gnss" in files else None
    meta = RecordingMeta.from_json(manifest.get("meta", {}))
    meta = RecordingMeta(**{**meta.__dict__, "source": str(folder)})
    return Recording(
        name=str(manifest["name"]),
        imu=imu,
        ground_truth=truth,
        nominal_rate_hz=manifest.get("nominal_rate_hz"),
        subject=_subject(manifest, folder),
        gnss=gnss,
        meta=meta,
    )


def _subject(manifest: dict[str, Any], folder: Path) -> Subject:
    subject = manifest.get("subject", "dog")
    if subject not in SUBJECTS:
        raise DataError(
            f"subject {subject!r} is not one of {SUBJECTS}",
            source=str(folder / MANIFEST),
            field="subject",
        )
    return subject  # type: ignore[no-any-return]


def _read_manifest(path: Path) -> dict[str, Any]:
    manifest = read_manifest_json(path, FORMAT_NAME, FORMAT_VERSION, "recording")
    if "name" not in manifest:
        raise DataError("missing the recording name", source=str(path), field="name")
    return manifest


def _write_imu(imu: ImuData, path: Path) -> None:
    columns = [imu.t_s[:, None], imu.acc_mps2, imu.gyr_rps]
    names = list(IMU_COLUMNS)
    if imu.mag_ut is not None:
        columns.append(imu.mag_ut)
        names += MAG_COLUMNS
    values = np.hstack(columns)
    atomic_savetxt(path, values, names, ["%.9f"] + ["%.10g"] * (len(names) - 1))


def _write_track(track: Track, path: Path) -> None:
    names = list(TRACK_COLUMNS[: 1 + track.pos_m.shape[1]])
    values = np.column_stack([track.t_s, track.pos_m])
    atomic_savetxt(path, values, names, ["%.9f"] + ["%.10g"] * track.pos_m.shape[1])


def _read_imu(path: Path) -> ImuData:
    table = read_numeric_table(path, required=IMU_COLUMNS)
    mag = None
    if all(table.has(name) for name in MAG_COLUMNS):
        mag = np.column_stack([table.column(name) for name in MAG_COLUMNS])
    return ImuData(
        t_s=table.check_increasing("t_s"),
        acc_mps2=np.column_stack([table.column(name) for name in IMU_COLUMNS[1:4]]),
        gyr_rps=np.column_stack([table.column(name) for name in IMU_COLUMNS[4:7]]),
        mag_ut=mag,
        source=str(path),
    )


def _read_track(path: Path) -> Track:
    table = read_numeric_table(path, required=TRACK_COLUMNS[:3])
    names = [name for name in TRACK_COLUMNS[1:] if table.has(name)]
    return Track(
        t_s=table.check_increasing("t_s"),
        pos_m=np.column_stack([table.column(name) for name in names]),
        source=str(path),
    )
