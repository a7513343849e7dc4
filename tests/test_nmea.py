"""Tests of dogdr.io.nmea: parsing, repairs, errors, writer round trip, real DogMotion log."""

from __future__ import annotations

import datetime as dt
import logging
import os
import re
from pathlib import Path

import numpy as np
import pytest

from dogdr.errors import DataError
from dogdr.geo import lla_to_ned_m
from dogdr.io.nmea import (
    fixes_to_track,
    nmea_checksum,
    read_nmea,
    read_nmea_track,
    write_nmea,
)

LAT0_DEG, LON0_DEG = 32.879743, 35.269821
SPHERE_RADIUS_M = 6_371_000.0  # the authors' flat-earth conversion (found from their files)


def _shared_data() -> Path:
    override = os.environ.get("DOGDR_SHARED_DATA")
    if override:
        return Path(override)
    return Path(__file__).resolve().parents[2] / "shared" / "data"


TRAJ9 = _shared_data() / "ddr_real_dog" / "traj9"


def _ddmm(value_deg: float, deg_digits: int) -> str:
    degrees = int(value_deg)
    minutes = (value_deg - degrees) * 60.0
    return f"{degrees:0{deg_digits}d}{minutes:08.5f}"


def _line(body: str, host_s: float | None = None, *, checksum: str | None = None) -> str:
    sentence = f"${body}*{checksum or nmea_checksum(body)}"
    return sentence if host_s is None else f"{sentence}\t{host_s:.6f}"


def _gga(time: str, lat: float = LAT0_DEG, lon: float = LON0_DEG, quality: int = 1) -> str:
    position = f"{_ddmm(lat, 2)},N,{_ddmm(lon, 3)},E"
    return f"GNGGA,{time},{position},{quality},12,0.76,258.6,M,18.9,M,,"


def _rmc(
    time: str, date: str, lat: float = LAT0_DEG, lon: float = LON0_DEG, status: str = "A"
) -> str:
    position = f"{_ddmm(lat, 2)},N,{_ddmm(lon, 3)},E"
    return f"GNRMC,{time},{status},{position},0.2,,{date},,,A"


def _write(path: Path, lines: list[str]) -> Path:
    path.write_text("\n".join(lines) + "\n", encoding="latin-1")
    return path


def _utc(text: str) -> float:
    return dt.datetime.fromisoformat(text).replace(tzinfo=dt.UTC).timestamp()


def test_checksum_matches_receiver_sentence() -> None:
    # a sentence from a real u-blox log, with the checksum the receiver printed
    body = "GNGGA,123703.00,3252.78458,N,03516.18925,E,2,12,0.76,258.6,M,18.9,M,,0000"
    assert nmea_checksum(body) == "48"
    assert nmea_checksum("A") == "41"
    assert nmea_checksum("AB") == f"{ord('A') ^ ord('B'):02X}"


def test_gga_with_rmc_date(tmp_path: Path) -> None:
    lines = [
        _line(_rmc("123703.00", "070226"), 100.25),
        _line(_gga("123703.00", LAT0_DEG + 1e-4), 100.5),
        _line("GNVTG,,T,,M,0.200,N,0.371,K,D", 100.6),
        _line(_gga("123704.50", LAT0_DEG + 2e-4), 101.5),
    ]
    fixes = read_nmea(_write(tmp_path / "log.nmea", lines))
    assert fixes.position_sentence == "GGA"
    assert fixes.t_unix_s.tolist() == [_utc("2026-02-07T12:37:03"), _utc("2026-02-07T12:37:04.5")]
    np.testing.assert_allclose(fixes.lat_deg, [LAT0_DEG + 1e-4, LAT0_DEG + 2e-4], atol=1e-7)
    np.testing.assert_allclose(fixes.alt_m, 258.6 + 18.9)  # ellipsoidal = MSL + separation
    assert fixes.host_t_unix_s is not None
    assert fixes.host_t_unix_s.tolist() == [100.5, 101.5]
    assert fixes.quality.tolist() == [1, 1]
    assert (fixes.n_lines, fixes.n_bad_checksum, fixes.n_no_fix, fixes.n_duplicates) == (4, 0, 0, 0)


def test_empty_file_raises(tmp_path: Path) -> None:
    path = tmp_path / "empty.nmea"
    path.write_text("\n\n")
    with pytest.raises(DataError, match="empty") as info:
        read_nmea(path)
    assert info.value.source == str(path)


def test_bad_checksum_dropped_counted_logged(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    lines = [
        _line(_rmc("120000.00", "010125")),
        _line(_gga("120000.00")),
        _line(_gga("120001.00"), checksum="00"),
        _line(_gga("120002.00")),
    ]
    path = _write(tmp_path / "log.nmea", lines)
    with caplog.at_level(logging.WARNING, logger="dogdr"):
        fixes = read_nmea(path)
    assert fixes.n_bad_checksum == 1
    assert fixes.n_fixes == 2
    assert np.diff(fixes.t_unix_s).tolist() == [2.0]
    messages = [r.getMessage() for r in caplog.records if "checksum" in r.getMessage()]
    assert len(messages) == 1
    assert str(path) in messages[0] and "line 3" in messages[0]
    assert any("line 3" in text for text in fixes.repairs)


def test_only_bad_checksums_raises(tmp_path: Path) -> None:
    lines = [_line(_gga(f"12000{k}.00"), checksum="00") for k in range(3)]
    with pytest.raises(DataError, match="valid checksum"):
        read_nmea(_write(tmp_path / "log.nmea", lines))


def test_no_fix_raises_naming_file(tmp_path: Path) -> None:
    lines = [
        _line(_rmc("120000.00", "010125", status="V")),
        _line("GNGGA,120000.00,,,,,0,00,99.99,,,,,,"),
        _line("GNGGA,120001.00,,,,,0,00,99.99,,,,,,"),
    ]
    path = _write(tmp_path / "nofix.nmea", lines)
    with pytest.raises(DataError, match="no valid GNSS fix") as info:
        read_nmea(path)
    assert str(path) in str(info.value)
    assert "3 without a fix" in str(info.value)


def test_non_nmea_text_raises_with_line(tmp_path: Path) -> None:
    path = tmp_path / "data.csv"
    path.write_text("\ntimestamp,north,east,down\n1770467839,0,0,0\n")
    with pytest.raises(DataError, match="not an NMEA log") as info:
        read_nmea(path)
    assert info.value.line == 2
    assert str(path) in str(info.value) and "line 2" in str(info.value)


def test_isolated_garbage_dropped_and_logged(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    lines = [
        _line(_rmc("120000.00", "010125")),
        _line(_gga("120000.00")),
        "garbage without a dollar",
        _line("GNGGA,120001.00,32xx.5,N,03516.18925,E,1,12,0.76,258.6,M,18.9,M,,"),
        _line("GNGGA,120002.00,3252.5,N"),
        _line(_gga("120003.00")),
    ]
    path = _write(tmp_path / "log.nmea", lines)
    with caplog.at_level(logging.WARNING, logger="dogdr"):
        fixes = read_nmea(path)
    assert fixes.n_fixes == 2
    assert fixes.n_malformed == 3
    logged = " | ".join(r.getMessage() for r in caplog.records)
    for line in (3, 4, 5):
        assert f"{path}: line {line}:" in logged


def test_stray_bytes_before_dollar_survived(tmp_path: Path) -> None:
    path = tmp_path / "log.nmea"
    text = "\n".join([_line(_rmc("120000.00", "010125"), 5.0), _line(_gga("120000.00"), 5.1)])
    path.write_bytes(b"\xc2\xb1" + text.encode("ascii") + b"\n")
    fixes = read_nmea(path)
    assert fixes.n_fixes == 1 and fixes.n_bad_checksum == 0
    assert any("stray" in text and "line 1" in text for text in fixes.repairs)


def test_duplicate_epoch_keeps_first(tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    lines = [
        _line(_rmc("120000.00", "010125")),
        _line(_gga("120000.00", LAT0_DEG)),
        _line(_gga("120000.00", LAT0_DEG + 0.01)),
        _line(_gga("120001.00", LAT0_DEG + 0.02)),
    ]
    path = _write(tmp_path / "log.nmea", lines)
    with caplog.at_level(logging.WARNING, logger="dogdr"):
        fixes = read_nmea(path)
    assert fixes.n_duplicates == 1
    np.testing.assert_allclose(fixes.lat_deg, [LAT0_DEG, LAT0_DEG + 0.02], atol=1e-7)
    assert any("duplicate" in r.getMessage() and "line 3" in r.getMessage() for r in caplog.records)


def test_gga_without_date_needs_date_argument(tmp_path: Path) -> None:
    path = _write(tmp_path / "gga.nmea", [_line(_gga(t)) for t in ("235958", "235959.5")])
    with pytest.raises(DataError, match="date is needed") as info:
        read_nmea(path)
    assert info.value.line == 1


def test_gga_only_midnight_rollover_with_date(tmp_path: Path) -> None:
    times = ("235958.00", "235959.00", "000000.00", "000001.00")
    path = _write(tmp_path / "gga.nmea", [_line(_gga(t)) for t in times])
    fixes = read_nmea(path, date=dt.date(2025, 12, 31))
    assert fixes.t_unix_s[0] == _utc("2025-12-31T23:59:58")
    assert np.diff(fixes.t_unix_s).tolist() == [1.0, 1.0, 1.0]


def test_rmc_date_midnight_rollover(tmp_path: Path) -> None:
    lines = [
        _line(_rmc("235959.00", "311225")),
        _line(_gga("235959.00")),
        _line(_gga("000000.00")),  # after midnight, before the next RMC: next day
        _line(_rmc("000001.00", "010126")),
        _line(_gga("000001.00")),
    ]
    fixes = read_nmea(_write(tmp_path / "log.nmea", lines))
    assert fixes.t_unix_s[0] == _utc("2025-12-31T23:59:59")
    assert np.diff(fixes.t_unix_s).tolist() == [1.0, 1.0]


def test_rmc_only_positions_with_zero_altitude(tmp_path: Path) -> None:
    lines = [_line(_rmc(f"12000{k}.00", "010125", LAT0_DEG + k * 1e-4)) for k in range(3)]
    fixes = read_nmea(_write(tmp_path / "rmc.nmea", lines))
    assert fixes.position_sentence == "RMC"
    assert fixes.n_fixes == 3
    assert (fixes.alt_m == 0.0).all()
    np.testing.assert_allclose(np.diff(fixes.lat_deg), 1e-4, atol=1e-7)
    assert fixes.host_t_unix_s is None


def test_write_read_round_trip(tmp_path: Path) -> None:
    rng = np.random.default_rng(7)
    n = 50
    t_unix_s = _utc("2026-02-07T23:59:30") + np.arange(n) * 1.25  # crosses midnight
    lat_deg = LAT0_DEG + np.cumsum(rng.normal(0.0, 2e-5, n))
    lon_deg = -(LON0_DEG + np.cumsum(rng.normal(0.0, 2e-5, n)))  # western hemisphere
    alt_m = 270.0 + rng.normal(0.0, 1.0, n)
    host_s = t_unix_s + 15.5 + rng.uniform(0.0, 0.1, n)
    path = tmp_path / "out" / "gps.txt"
    path.parent.mkdir()
    write_nmea(path, t_unix_s, lat_deg, lon_deg, alt_m, host_t_unix_s=host_s)
    fixes = read_nmea(path)
    assert fixes.n_fixes == n and fixes.n_bad_checksum == 0
    assert fixes.t_unix_s.tolist() == t_unix_s.tolist()
    assert np.abs(fixes.lat_deg - lat_deg).max() < 1e-6
    assert np.abs(fixes.lon_deg - lon_deg).max() < 1e-6
    assert np.abs(fixes.alt_m - alt_m).max() <= 5e-4
    assert fixes.host_t_unix_s is not None
    assert np.abs(fixes.host_t_unix_s - host_s).max() <= 5e-7
    assert os.listdir(path.parent) == ["gps.txt"]  # atomic write left no temporary file


def test_written_lines_are_valid_dogmotion_nmea(tmp_path: Path) -> None:
    path = tmp_path / "gps.txt"
    t_unix_s = _utc("2026-02-07T12:37:03") + np.arange(3.0)
    write_nmea(path, t_unix_s, np.full(3, LAT0_DEG), np.full(3, LON0_DEG), np.zeros(3),
               host_t_unix_s=t_unix_s + 0.5, talker="GP")
    lines = path.read_text().splitlines()
    assert len(lines) == 6
    pattern = re.compile(r"\$(GP(?:RMC|GGA),[^*]*)\*([0-9A-F]{2})\t\d+\.\d{6}")
    for line in lines:
        match = pattern.fullmatch(line)
        assert match is not None, line
        assert nmea_checksum(match[1]) == match[2]
    plain = tmp_path / "plain.nmea"
    write_nmea(plain, t_unix_s, np.full(3, LAT0_DEG), np.full(3, LON0_DEG), np.zeros(3))
    assert "\t" not in plain.read_text()
    assert read_nmea(plain).host_t_unix_s is None


def test_write_rejects_bad_inputs(tmp_path: Path) -> None:
    t_unix_s = _utc("2026-02-07T12:37:03") + np.arange(3.0)
    ones = np.ones(3)
    with pytest.raises(DataError, match="strictly increasing") as info:
        write_nmea(tmp_path / "a", t_unix_s[::-1], ones, ones, ones)
    assert info.value.source == str(tmp_path / "a")
    with pytest.raises(DataError, match="latitude"):
        write_nmea(tmp_path / "a", t_unix_s, ones * 91.0, ones, ones)
    with pytest.raises(DataError, match="shape"):
        write_nmea(tmp_path / "a", t_unix_s, ones[:2], ones, ones)
    assert not (tmp_path / "a").exists()


def test_fixes_to_track_origin_and_epoch(tmp_path: Path) -> None:
    t_unix_s = _utc("2026-02-07T12:37:03") + np.arange(4.0)
    lat_deg = LAT0_DEG + np.array([0.0, 1e-4, 2e-4, 3e-4])
    lon_deg = np.full(4, LON0_DEG)
    alt_m = np.array([270.0, 271.0, 272.0, 273.0])
    path = tmp_path / "gps.txt"
    write_nmea(path, t_unix_s, lat_deg, lon_deg, alt_m)
    track, origin, epoch = read_nmea_track(path)
    assert origin == pytest.approx((LAT0_DEG, LON0_DEG, 270.0), abs=1e-9)
    assert epoch == t_unix_s[0]
    assert track.t_s.tolist() == [0.0, 1.0, 2.0, 3.0]
    np.testing.assert_allclose(track.pos_m[0], 0.0, atol=1e-9)
    np.testing.assert_allclose(track.pos_m[:, 2], -(alt_m - 270.0), atol=1e-3)
    assert np.all(np.diff(track.pos_m[:, 0]) > 11.0)  # 1e-4 deg of latitude is about 11 m
    other = (LAT0_DEG - 1e-3, LON0_DEG, 0.0)
    moved, origin2, epoch2 = fixes_to_track(read_nmea(path), origin_lla=other,
                                            epoch_unix_s=t_unix_s[0] - 10.0)
    assert origin2 == other and epoch2 == t_unix_s[0] - 10.0
    assert moved.t_s[0] == 10.0
    np.testing.assert_allclose(
        moved.pos_m, lla_to_ned_m(lat_deg, lon_deg, alt_m, other), atol=2e-3
    )


def _authors_radii_ratio(origin: tuple[float, float, float]) -> tuple[float, float]:
    """WGS-84 metres per radian (north, east) at the origin, through dogdr.geo, over 6371 km."""
    step_deg = 1e-5
    lat0, lon0, alt0 = origin
    north = lla_to_ned_m(np.array([lat0 + step_deg]), np.array([lon0]), np.array([alt0]), origin)
    east = lla_to_ned_m(np.array([lat0]), np.array([lon0 + step_deg]), np.array([alt0]), origin)
    per_rad_north = north[0, 0] / np.radians(step_deg)
    per_rad_east = east[0, 1] / (np.radians(step_deg) * np.cos(np.radians(lat0)))
    return per_rad_north / SPHERE_RADIUS_M, per_rad_east / SPHERE_RADIUS_M


@pytest.mark.skipif(
    not (TRAJ9 / "gps.txt").is_file(),
    reason=f"real DogMotion log not found at {TRAJ9} (set DOGDR_SHARED_DATA to the data folder)",
)
def test_real_traj9_matches_authors_conversion() -> None:
    fixes = read_nmea(TRAJ9 / "gps.txt")
    raw = (TRAJ9 / "gps.txt").read_bytes().decode("latin-1").splitlines()
    assert fixes.n_lines == len(raw)
    assert fixes.n_fixes == sum("GGA," in line for line in raw)
    assert (fixes.n_bad_checksum, fixes.n_no_fix, fixes.n_duplicates) == (0, 0, 0)
    assert any("stray" in text and "line 1" in text for text in fixes.repairs)
    track, origin, _ = fixes_to_track(fixes)
    authors = np.loadtxt(TRAJ9 / "gps_converted.csv", delimiter=",", skiprows=1)
    # One row per GGA fix, in order; the authors' timestamp is the GGA line's host time
    # rounded to the nearest second (hence the repeats followed by 2 s gaps).
    assert len(authors) == fixes.n_fixes
    assert fixes.host_t_unix_s is not None
    assert np.array_equal(np.rint(fixes.host_t_unix_s), authors[:, 0])
    # Their positions are an equirectangular projection on a 6371 km sphere; ours are the
    # WGS-84 tangent plane. The two differ by the radii of curvature (M, N at 33° N versus
    # 6371 km, a scale of -0.26 % north and +0.22 % east). Their down is -(H - H0), ours
    # also includes the tangent plane's curvature, d²/2R = 0.7 mm at 94 m.
    offset = track.pos_m - authors[:, 1:]
    distance_m = np.hypot(authors[:, 1], authors[:, 2])
    horizontal_m = np.hypot(offset[:, 0], offset[:, 1])
    assert horizontal_m.max() < 0.003 * distance_m.max()  # measured 0.203 m at <= 94 m
    assert np.all(horizontal_m <= 0.003 * distance_m + 1e-3)
    assert np.abs(offset[:, 2]).max() < 2e-3
    # With the radius ratio applied, the two conversions agree to the printed digits.
    scale_north, scale_east = _authors_radii_ratio(origin)
    rescaled = authors[:, 1:3] * np.array([scale_north, scale_east])
    assert np.abs(track.pos_m[:, :2] - rescaled).max() < 1e-3
