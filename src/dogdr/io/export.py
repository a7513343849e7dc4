"""Track export and import: CSV, TUM (evo), GeoJSON and GPX.

Conventions
-----------
- A :class:`dogdr.data.Track` holds local NED positions (north, east[, down]) in metres
  and times ``t_s`` in seconds from the recording start; the absolute epoch
  (``epoch_unix_s``) and the geodetic origin of the NED frame (``origin_lla`` = latitude
  and longitude in degrees, WGS-84 ellipsoidal height in metres) live in the recording's
  metadata and are passed here explicitly.
- CSV: header ``t_s,north_m,east_m[,down_m]``, one sample a line, floats printed with the
  shortest text that reads back to the same float (so a round trip is exact).
- TUM (as evo reads it): ``timestamp tx ty tz qx qy qz qw`` separated by spaces, one pose a
  line, a ``#`` comment header; x = north, y = east, z = down (0 for a 2-D track). The
  orientation is identity unless a heading ψ is given, then it is the yaw about the NED
  z (down) axis, body to NED: q = [cos(ψ/2), 0, 0, sin(ψ/2)] scalar-first, written in TUM's
  x, y, z, w order. The timestamp is ``epoch_unix_s + t_s`` when an epoch is given.
- GeoJSON (RFC 7946): a FeatureCollection with one LineString Feature (a Point for a
  one-sample track); coordinates [lon, lat, alt] with alt the ellipsoidal height, or
  [lon, lat] for a 2-D track (no height known). Properties: source, t_s, origin_lla and,
  with an epoch, epoch_unix_s and coordTimes (ISO-8601 UTC, the togeojson convention).
- GPX 1.1: one trk/trkseg, trkpt with lat/lon attributes (9 decimals ≈ 0.1 mm), <ele>
  (3-D tracks only) and <time> (ISO-8601 UTC, millisecond resolution).
- Positions go to latitude/longitude through :func:`dogdr.geo.ned_to_lla` (pymap3d).
- Writes are atomic: the text goes to a temporary file in the target's folder, which then
  replaces the target (``os.replace``), so a failed write never leaves a half file.
- Readers raise :class:`dogdr.errors.DataError` naming the file, line and column of the
  first bad cell (not a finite number, wrong column count, time not increasing).
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from dogdr.data import Track
from dogdr.errors import DataError
from dogdr.geo import Lla, ned_to_lla
from dogdr.io._atomic import atomic_write_text
from dogdr.io._table import TableFormat, read_numeric_table

__all__ = [
    "read_track_csv",
    "read_tum",
    "write_geojson",
    "write_gpx",
    "write_track",
    "write_track_csv",
    "write_tum",
]

FloatArray = NDArray[np.float64]
GPX_NAMESPACE = "http://www.topografix.com/GPX/1/1"
CSV_COLUMNS = ("t_s", "north_m", "east_m", "down_m")
TUM_COLUMNS = ("timestamp", "tx", "ty", "tz", "qx", "qy", "qz", "qw")
TUM_HEADER = "# " + " ".join(TUM_COLUMNS)
TUM_LAYOUT = TableFormat(delimiter=None, names=TUM_COLUMNS, comment="#")


def _table_text(columns: dict[str, FloatArray], *, sep: str, header: bool) -> str:
    frame = pd.DataFrame(columns)
    return str(frame.to_csv(sep=sep, header=header, index=False, lineterminator="\n"))


def _csv_columns(track: Track) -> dict[str, FloatArray]:
    width = track.pos_m.shape[1]
    values = [track.t_s, *track.pos_m.T]
    return dict(zip(CSV_COLUMNS[: width + 1], values, strict=True))


def write_track_csv(track: Track, path: str | Path) -> None:
    """Write ``t_s,north_m,east_m[,down_m]`` CSV (exact float round trip)."""
    atomic_write_text(path, _table_text(_csv_columns(track), sep=",", header=True))


def read_track_csv(path: str | Path) -> Track:
    """Read a track CSV written by :func:`write_track_csv` (header + 3 or 4 columns)."""
    table = read_numeric_table(Path(path), required=CSV_COLUMNS[:3])
    names = [name for name in CSV_COLUMNS[1:] if table.has(name)]
    return Track(
        t_s=table.check_increasing("t_s"),
        pos_m=np.column_stack([table.column(name) for name in names]),
        source=table.source,
    )


def _yaw_quaternion_xyzw(heading_rad: FloatArray) -> FloatArray:
    """Yaw ψ about NED z, body to NED: q = [cos(ψ/2), 0, 0, sin(ψ/2)], returned as x, y, z, w."""
    half = 0.5 * heading_rad
    zeros = np.zeros_like(half)
    return np.column_stack([zeros, zeros, np.sin(half), np.cos(half)])


def _heading_array(heading_rad: NDArray[Any] | None, n: int, source: str) -> FloatArray:
    if heading_rad is None:
        return np.zeros(n)
    heading = np.asarray(heading_rad, dtype=np.float64)
    if heading.shape != (n,) or not np.isfinite(heading).all():
        raise DataError(
            f"heading shape {heading.shape} (finite values, shape ({n},) expected)",
            source=source,
            field="heading_rad",
        )
    return heading


def write_tum(
    track: Track,
    path: str | Path,
    *,
    epoch_unix_s: float | None = None,
    heading_rad: NDArray[Any] | None = None,
) -> None:
    """Write a TUM trajectory ``timestamp tx ty tz qx qy qz qw`` (x north, y east, z down)."""
    n = track.n_samples
    quaternion = _yaw_quaternion_xyzw(_heading_array(heading_rad, n, track.source))
    down = track.pos_m[:, 2] if track.has_down else np.zeros(n)
    stamp = track.t_s if epoch_unix_s is None else float(epoch_unix_s) + track.t_s
    values = [stamp, track.pos_m[:, 0], track.pos_m[:, 1], down, *quaternion.T]
    body = _table_text(dict(zip(TUM_COLUMNS, values, strict=True)), sep=" ", header=False)
    atomic_write_text(path, f"{TUM_HEADER}\n{body}")


def read_tum(path: str | Path, *, epoch_unix_s: float | None = None) -> Track:
    """Read a TUM trajectory as a 3-D track (north, east, down); orientations are ignored.

    ``t_s`` is the file's timestamp, minus ``epoch_unix_s`` when given. Whitespace-separated,
    ``#`` lines are comments.
    """
    table = read_numeric_table(Path(path), layout=TUM_LAYOUT)
    stamp = table.check_increasing("timestamp")
    t_s = stamp if epoch_unix_s is None else stamp - float(epoch_unix_s)
    return Track(t_s=t_s, pos_m=table.values[:, 1:4], source=table.source)


def _require_origin(origin_lla: Lla | None, source: str, what: str) -> Lla:
    if origin_lla is None:
        raise DataError(
            f"{what} needs a geodetic origin (origin_lla = lat_deg, lon_deg, alt_m) to turn "
            "local NED metres into latitude/longitude",
            source=source,
            field="origin_lla",
        )
    return (float(origin_lla[0]), float(origin_lla[1]), float(origin_lla[2]))


def _iso_utc(t_unix_s: FloatArray) -> list[str]:
    """Unix seconds → ISO-8601 UTC strings 'YYYY-MM-DDTHH:MM:SS.sssZ' (rounded to 1 ms)."""
    t_ms = np.rint(t_unix_s * 1000.0).astype(np.int64).astype("datetime64[ms]")
    return [str(s) for s in np.datetime_as_string(t_ms, unit="ms", timezone="UTC")]


def _geojson_geometry(lla: FloatArray, has_down: bool) -> dict[str, Any]:
    width = 3 if has_down else 2
    coordinates = lla[:, [1, 0, 2][:width]].tolist()
    if len(coordinates) == 1:
        return {"type": "Point", "coordinates": coordinates[0]}
    return {"type": "LineString", "coordinates": coordinates}


def write_geojson(
    track: Track,
    path: str | Path,
    *,
    origin_lla: Lla | None,
    epoch_unix_s: float | None = None,
) -> None:
    """Write the track as a GeoJSON FeatureCollection with one LineString Feature."""
    origin = _require_origin(origin_lla, track.source, "GeoJSON export")
    lla = ned_to_lla(track.pos_m, origin)
    properties: dict[str, Any] = {
        "source": track.source,
        "t_s": track.t_s.tolist(),
        "origin_lla": list(origin),
        "epoch_unix_s": epoch_unix_s,
    }
    if epoch_unix_s is not None:
        properties["coordTimes"] = _iso_utc(float(epoch_unix_s) + track.t_s)
    feature = {
        "type": "Feature",
        "geometry": _geojson_geometry(lla, track.has_down),
        "properties": properties,
    }
    collection = {"type": "FeatureCollection", "features": [feature]}
    atomic_write_text(path, json.dumps(collection, allow_nan=False) + "\n")


def _gpx_tree(lla: FloatArray, times: list[str], has_down: bool, name: str) -> ET.Element:
    ET.register_namespace("", GPX_NAMESPACE)
    ns = f"{{{GPX_NAMESPACE}}}"
    root = ET.Element(f"{ns}gpx", {"version": "1.1", "creator": "dogdr"})
    track = ET.SubElement(root, f"{ns}trk")
    ET.SubElement(track, f"{ns}name").text = name
    segment = ET.SubElement(track, f"{ns}trkseg")
    for (lat, lon, alt), time in zip(lla.tolist(), times, strict=True):
        point = ET.SubElement(segment, f"{ns}trkpt", {"lat": f"{lat:.9f}", "lon": f"{lon:.9f}"})
        if has_down:
            ET.SubElement(point, f"{ns}ele").text = f"{alt:.3f}"
        ET.SubElement(point, f"{ns}time").text = time
    return root


def write_gpx(
    track: Track,
    path: str | Path,
    *,
    origin_lla: Lla | None,
    epoch_unix_s: float | None,
) -> None:
    """Write the track as GPX 1.1 (one trk/trkseg; trkpt lat/lon, <ele> if 3-D, <time>)."""
    origin = _require_origin(origin_lla, track.source, "GPX export")
    if epoch_unix_s is None:
        raise DataError(
            "GPX export needs the absolute epoch (epoch_unix_s) for the <time> of each point",
            source=track.source,
            field="epoch_unix_s",
        )
    lla = ned_to_lla(track.pos_m, origin)
    times = _iso_utc(float(epoch_unix_s) + track.t_s)
    root = _gpx_tree(lla, times, track.has_down, track.source)
    ET.indent(root)
    text = ET.tostring(root, encoding="unicode", xml_declaration=True)
    atomic_write_text(path, text + "\n")


def write_track(
    track: Track,
    path: str | Path,
    *,
    origin_lla: Lla | None = None,
    epoch_unix_s: float | None = None,
) -> None:
    """Write ``track`` in the format named by the suffix: .csv, .tum/.txt, .geojson/.json, .gpx.

    The TUM timestamp gets ``epoch_unix_s`` added when given; GeoJSON needs ``origin_lla``,
    GPX needs both.
    """
    writers: dict[str, Callable[[], None]] = {
        ".csv": lambda: write_track_csv(track, path),
        ".tum": lambda: write_tum(track, path, epoch_unix_s=epoch_unix_s),
        ".txt": lambda: write_tum(track, path, epoch_unix_s=epoch_unix_s),
        ".geojson": lambda: write_geojson(
            track, path, origin_lla=origin_lla, epoch_unix_s=epoch_unix_s
        ),
        ".json": lambda: write_geojson(
            track, path, origin_lla=origin_lla, epoch_unix_s=epoch_unix_s
        ),
        ".gpx": lambda: write_gpx(track, path, origin_lla=origin_lla, epoch_unix_s=epoch_unix_s),
    }
    suffix = Path(path).suffix.lower()
    if suffix not in writers:
        raise DataError(
            f"unknown track format {suffix!r}: use one of {', '.join(writers)}",
            source=str(path),
        )
    writers[suffix]()
