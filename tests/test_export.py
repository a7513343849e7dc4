"""Tests of dogdr.io.export: CSV/TUM round trips, GeoJSON/GPX geodesy, errors, atomic writes."""

from __future__ import annotations

import datetime as dt
import json
import os
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from dogdr.data import Track
from dogdr.errors import DataError
from dogdr.geo import lla_to_ned_m, ned_to_lla
from dogdr.io._atomic import atomic_write_text
from dogdr.io.export import (
    read_track_csv,
    read_tum,
    write_geojson,
    write_gpx,
    write_track,
    write_track_csv,
    write_tum,
)

ORIGIN = (32.879743, 35.269821, 277.5)
EPOCH_UNIX_S = 1770467823.0
GPX = "{http://www.topografix.com/GPX/1/1}"


def _track(dims: int, n: int = 40, seed: int = 3) -> Track:
    rng = np.random.default_rng(seed)
    t_s = np.cumsum(rng.uniform(0.05, 1.0, n))
    pos_m = np.cumsum(rng.normal(0.0, 1.5, (n, dims)), axis=0)
    return Track(t_s=t_s, pos_m=pos_m, source="sim")


@pytest.fixture(params=[2, 3], ids=["2d", "3d"])
def track(request: pytest.FixtureRequest) -> Track:
    return _track(int(request.param))


def test_csv_round_trip_exact(track: Track, tmp_path: Path) -> None:
    path = tmp_path / "track.csv"
    write_track_csv(track, path)
    header = path.read_text().splitlines()[0]
    assert header == ("t_s,north_m,east_m,down_m" if track.has_down else "t_s,north_m,east_m")
    back = read_track_csv(path)
    assert np.array_equal(back.t_s, track.t_s)
    assert np.array_equal(back.pos_m, track.pos_m)
    assert back.source == str(path)


def test_tum_round_trip(track: Track, tmp_path: Path) -> None:
    path = tmp_path / "track.tum"
    write_tum(track, path, epoch_unix_s=EPOCH_UNIX_S)
    rows = np.loadtxt(path, comments="#")  # evo reads it the same way: spaces, '#' comments
    assert rows.shape == (track.n_samples, 8)
    np.testing.assert_allclose(rows[:, 0], EPOCH_UNIX_S + track.t_s, rtol=0, atol=0)
    np.testing.assert_array_equal(rows[:, 4:], np.tile([0.0, 0.0, 0.0, 1.0], (len(rows), 1)))
    back = read_tum(path, epoch_unix_s=EPOCH_UNIX_S)
    np.testing.assert_allclose(back.t_s, track.t_s, rtol=0, atol=1e-6)
    assert np.array_equal(back.pos_m[:, :2], track.pos_m[:, :2])
    expected_down = track.pos_m[:, 2] if track.has_down else np.zeros(track.n_samples)
    assert np.array_equal(back.pos_m[:, 2], expected_down)
    relative = tmp_path / "relative.txt"
    write_tum(track, relative)
    assert np.array_equal(read_tum(relative).t_s, track.t_s)


def test_tum_heading_is_yaw_about_down(tmp_path: Path) -> None:
    track = _track(3, n=8)
    heading_rad = np.linspace(-3.0, 3.0, 8)
    path = tmp_path / "track.tum"
    write_tum(track, path, heading_rad=heading_rad)
    rows = np.loadtxt(path)
    # scipy quaternions are x, y, z, w, like TUM
    expected_xyzw = Rotation.from_euler("z", heading_rad[:, None]).as_quat()
    np.testing.assert_allclose(rows[:, 4:], expected_xyzw, atol=1e-15)
    forward_ned = Rotation.from_quat(rows[:, 4:]).apply([1.0, 0.0, 0.0])  # body x in NED
    heading_ne = np.column_stack([np.cos(heading_rad), np.sin(heading_rad)])
    np.testing.assert_allclose(forward_ned[:, :2], heading_ne, atol=1e-12)  # psi: N towards E
    with pytest.raises(DataError, match="heading"):
        write_tum(track, path, heading_rad=heading_rad[:3])


def test_geojson_back_to_ned_within_a_millimetre(track: Track, tmp_path: Path) -> None:
    path = tmp_path / "track.geojson"
    write_geojson(track, path, origin_lla=ORIGIN, epoch_unix_s=EPOCH_UNIX_S)
    collection = json.loads(path.read_text())
    assert collection["type"] == "FeatureCollection"
    (feature,) = collection["features"]
    assert feature["geometry"]["type"] == "LineString"
    coords = np.array(feature["geometry"]["coordinates"])
    assert coords.shape == (track.n_samples, 3 if track.has_down else 2)
    alt_m = coords[:, 2] if track.has_down else np.full(len(coords), ORIGIN[2])
    ned_m = lla_to_ned_m(coords[:, 1], coords[:, 0], alt_m, ORIGIN)  # [lon, lat] order
    width = track.pos_m.shape[1]
    assert np.abs(ned_m[:, :width] - track.pos_m).max() < 1e-3
    properties = feature["properties"]
    assert properties["t_s"] == track.t_s.tolist()
    first = dt.datetime.fromisoformat(properties["coordTimes"][0]).timestamp()
    assert abs(first - (EPOCH_UNIX_S + track.t_s[0])) <= 5e-4


def test_gpx_lat_lon_time(track: Track, tmp_path: Path) -> None:
    path = tmp_path / "track.gpx"
    write_gpx(track, path, origin_lla=ORIGIN, epoch_unix_s=EPOCH_UNIX_S)
    root = ET.parse(path).getroot()
    assert root.tag == f"{GPX}gpx" and root.get("version") == "1.1"
    points = root.findall(f"{GPX}trk/{GPX}trkseg/{GPX}trkpt")
    assert len(points) == track.n_samples
    lat = np.array([float(p.attrib["lat"]) for p in points])
    lon = np.array([float(p.attrib["lon"]) for p in points])
    expected = ned_to_lla(track.pos_m, ORIGIN)
    assert np.abs(lat - expected[:, 0]).max() <= 5e-10
    assert np.abs(lon - expected[:, 1]).max() <= 5e-10
    times = [p.find(f"{GPX}time") for p in points]
    texts = [str(e.text) for e in times if e is not None]
    stamps = np.array([dt.datetime.fromisoformat(text).timestamp() for text in texts])
    assert len(stamps) == track.n_samples
    assert np.abs(stamps - (EPOCH_UNIX_S + track.t_s)).max() <= 5e-4
    assert all(text.endswith("Z") for text in texts)
    elevations = [p.find(f"{GPX}ele") for p in points]
    if track.has_down:
        ele = np.array([float(str(e.text)) for e in elevations if e is not None])
        assert np.abs(ele - expected[:, 2]).max() <= 5e-4
    else:
        assert all(e is None for e in elevations)


def test_geodetic_exports_need_origin_and_epoch(tmp_path: Path) -> None:
    track = _track(3)
    with pytest.raises(DataError, match="geodetic origin"):
        write_geojson(track, tmp_path / "a.geojson", origin_lla=None)
    with pytest.raises(DataError, match="geodetic origin"):
        write_gpx(track, tmp_path / "a.gpx", origin_lla=None, epoch_unix_s=EPOCH_UNIX_S)
    with pytest.raises(DataError, match="epoch"):
        write_gpx(track, tmp_path / "a.gpx", origin_lla=ORIGIN, epoch_unix_s=None)
    with pytest.raises(DataError, match="geodetic origin"):
        write_track(track, tmp_path / "a.json")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("suffix", [".csv", ".tum", ".txt", ".geojson", ".json", ".gpx"])
def test_write_track_dispatch(suffix: str, tmp_path: Path) -> None:
    track = _track(3, n=5)
    path = tmp_path / f"out{suffix.upper() if suffix == '.gpx' else suffix}"
    write_track(track, path, origin_lla=ORIGIN, epoch_unix_s=EPOCH_UNIX_S)
    text = path.read_text()
    if suffix == ".csv":
        assert np.array_equal(read_track_csv(path).pos_m, track.pos_m)
    elif suffix in (".tum", ".txt"):
        assert np.array_equal(read_tum(path).pos_m, track.pos_m)
    elif suffix in (".geojson", ".json"):
        assert json.loads(text)["type"] == "FeatureCollection"
    else:
        assert ET.parse(path).getroot().tag == f"{GPX}gpx"
    assert [p.name for p in tmp_path.iterdir()] == [path.name]


def test_write_track_unknown_suffix(tmp_path: Path) -> None:
    with pytest.raises(DataError, match=r"unknown track format '\.kml'"):
        write_track(_track(2), tmp_path / "track.kml")


@pytest.mark.parametrize(
    ("text", "line", "message"),
    [
        ("t_s,north_m,east_m\n0,1,2\n1,x,3\n", 3, "non-numeric value 'x'"),
        ("t_s,north_m,east_m\n0,1,2\n\n1,2\n3,4,5\n", 4, "2 fields, the header has 3"),
        ("t_s,north_m,east_m,down_m\n0,1,2,3\n1,2,3,4,5\n", 3, "5 fields"),
        ("t_s,north_m,east_m\n0,1,2\n1,nan,3\n", 3, "non-finite value 'nan'"),
        ("t_s,north_m,east_m\n0,1,2\n0,1,2\n", 3, "time repeats"),
        ("time,x,y\n0,1,2\n", 1, "missing column"),
        ("t_s,north_m,east_m\n", 2, "no data rows"),
    ],
)
def test_malformed_csv(text: str, line: int, message: str, tmp_path: Path) -> None:
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(DataError, match=message) as info:
        read_track_csv(path)
    assert info.value.line == line
    assert str(path) in str(info.value) and f"line {line}" in str(info.value)


def test_malformed_csv_names_column(tmp_path: Path) -> None:
    path = tmp_path / "bad.csv"
    path.write_text("t_s,north_m,east_m\n0,1,2\n1,2,oops\n")
    with pytest.raises(DataError) as info:
        read_track_csv(path)
    assert info.value.field == "east_m"


@pytest.mark.parametrize(
    ("text", "line", "message"),
    [
        ("# ts tx ty tz qx qy qz qw\n0 1 2 3 0 0 0 1\n1 a 2 3 0 0 0 1\n", 3, "non-numeric"),
        ("0 1 2 3 0 0 0 1\n\n1 1 2 3 0 0 1\n2 1 2 3 0 0 0 1\n", 3, "7 fields, the header has 8"),
        ("0 1 2 3 0 0 0 1\n0 1 2 3 0 0 0 1\n", 2, "time repeats"),
    ],
)
def test_malformed_tum(text: str, line: int, message: str, tmp_path: Path) -> None:
    path = tmp_path / "bad.tum"
    path.write_text(text)
    with pytest.raises(DataError, match=message) as info:
        read_tum(path)
    assert info.value.line == line


def test_atomic_write_keeps_old_file_on_failure(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = tmp_path / "track.csv"
    write_track_csv(_track(2, n=3), path)
    before = path.read_text()

    def fail(src: str, dst: str) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", fail)
    with pytest.raises(OSError, match="disk full"):
        write_track_csv(_track(3, n=10), path)
    assert path.read_text() == before
    assert [p.name for p in tmp_path.iterdir()] == ["track.csv"]
    monkeypatch.undo()
    atomic_write_text(path, "new\n")
    assert path.read_text() == "new\n"
