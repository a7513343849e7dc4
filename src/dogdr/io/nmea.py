"""NMEA 0183 GNSS logs: read GGA/RMC fixes, convert them to a local NED track, write them.

Method
------
Each line of a log holds one sentence ``$<talker><type>,<fields>*<hh>``, optionally followed
by a TAB and a host Unix timestamp (the DogMotion logger's layout). A line is read as bytes
and decoded as Latin-1 (so a stray byte never fails the decoding); anything before the ``$``
is ignored and logged as a repair. The checksum ``hh`` is the XOR of the bytes between ``$``
and ``*``: a sentence whose checksum does not match is dropped, counted and logged.

Only GGA (time, position, fix quality, altitude) and RMC (time, status, position, date)
matter; every other sentence type is skipped. Positions come from GGA when the file has
any valid GGA fix; a file with RMC positions only is read from RMC with altitude 0 m.

Conventions
-----------
- Time: ``t_unix_s = day * 86400 + time_of_day`` (UTC, leap seconds as in Unix time). GGA
  carries only the time of day; its date is the one of the most recent valid RMC (the first
  RMC for GGAs logged before any RMC), with midnight rollover: a time of day more than 12 h
  before the RMC's is on the next day, more than 12 h after it on the previous day. A file
  without any RMC date needs the ``date`` argument (the UTC date of its first fix; later
  fixes roll over at midnight in the same way).
- Altitude: ``alt_m`` is the ellipsoidal (WGS-84) height ``h = H_MSL + N`` (GGA altitude
  plus geoid separation), the height pymap3d's geodetic/NED conversion expects. A missing
  geoid separation is taken as 0 (logged), so ``h`` is then the MSL altitude.
- Fix quality: the GGA quality field (1 GPS, 2 DGPS, 4 RTK fixed, 5 RTK float, 6 dead
  reckoning...). For RMC-only files it is derived from the RMC mode indicator
  (A → 1, D → 2, R → 4, F → 5, E → 6, missing → 1). Quality 0 / status V / mode N: no fix,
  dropped and counted.
- Repairs (each logged on the ``dogdr`` logger naming the file and line, and kept in
  :attr:`NmeaFixes.repairs`): stray bytes, bad checksums, malformed sentences, duplicate
  epochs (same UTC time: the first is kept), epochs going back in time (dropped). At most
  ``_MAX_LOGGED_PER_KIND`` repairs of one kind are logged individually, then one summary.
- Local frame: :func:`fixes_to_track` gives NED metres around the first fix (or a given
  origin) through :func:`dogdr.geo.lla_to_ned_m` (pymap3d, WGS-84), and ``t_s`` relative
  to the first fix time (or a given epoch).
"""

from __future__ import annotations

import datetime as dt
import re
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dogdr.data import Track
from dogdr.errors import DataError, log_repair
from dogdr.geo import Lla, lla_to_ned_m
from dogdr.io._atomic import atomic_write_text

__all__ = [
    "NmeaFixes",
    "fixes_to_track",
    "nmea_checksum",
    "read_nmea",
    "read_nmea_track",
    "write_nmea",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
PositionSentence = Literal["GGA", "RMC"]

SECONDS_PER_DAY = 86_400
US_PER_S = 1_000_000
US_PER_DAY = SECONDS_PER_DAY * US_PER_S
HALF_DAY_US = US_PER_DAY // 2
MINUTE_UNITS = 10**7  # the writer prints minutes of arc with 7 decimals
_MAX_LOGGED_PER_KIND = 10
_UNIX_EPOCH_ORDINAL = dt.date(1970, 1, 1).toordinal()

_SENTENCE = re.compile(r"\$(?P<body>[A-Z][A-Z0-9]{2,}(?:,[^*$]*)?)\*(?P<checksum>[0-9A-Fa-f]{2})")
_TIME_OF_DAY = re.compile(r"(\d{2})(\d{2})(\d{2}(?:\.\d*)?)")
_DATE = re.compile(r"(\d{2})(\d{2})(\d{2})")
_ANGLE = re.compile(r"(\d+)(\d{2}(?:\.\d*)?)")
_TALKER = re.compile(r"[A-Z]{2}")
_RMC_MODE_QUALITY = {"A": 1, "D": 2, "R": 4, "F": 5, "E": 6, "P": 3, "M": 7, "S": 8}


@dataclass(frozen=True, eq=False)
class NmeaFixes:
    """The valid GNSS fixes of an NMEA log, in file order, one per UTC epoch.

    Attributes:
        t_unix_s: UTC Unix time of each fix in seconds, strictly increasing, shape (N,).
        lat_deg, lon_deg: WGS-84 latitude and longitude in degrees, shape (N,).
        alt_m: ellipsoidal height in metres (GGA MSL altitude + geoid separation; 0 for
            RMC-only files), shape (N,).
        quality: GGA fix quality (or the RMC mode mapped to it), shape (N,).
        host_t_unix_s: the host timestamp written after the TAB on the fix's line, when
            every fix has one; None otherwise.
        n_lines: lines in the file.
        n_bad_checksum: sentences dropped for a checksum mismatch.
        n_no_fix: GGA with quality 0 and RMC with status V (or mode N), dropped.
        n_duplicates: fixes dropped because an earlier fix has the same UTC time.
        source: the file read.
        n_malformed: lines dropped as malformed (bad fields, too few fields, no sentence).
        n_out_of_order: fixes dropped because their time is before an earlier fix's.
        position_sentence: "GGA" or "RMC", the sentence type the positions come from.
        repairs: the logged repair texts, one sentence each.
    """

    t_unix_s: FloatArray
    lat_deg: FloatArray
    lon_deg: FloatArray
    alt_m: FloatArray
    quality: IntArray
    host_t_unix_s: FloatArray | None
    n_lines: int
    n_bad_checksum: int
    n_no_fix: int
    n_duplicates: int
    source: str
    n_malformed: int = 0
    n_out_of_order: int = 0
    position_sentence: PositionSentence = "GGA"
    repairs: tuple[str, ...] = field(default=())

    def __post_init__(self) -> None:
        n = len(self.t_unix_s)
        arrays = [self.lat_deg, self.lon_deg, self.alt_m, self.quality]
        if self.host_t_unix_s is not None:
            arrays.append(self.host_t_unix_s)
        if any(len(array) != n for array in arrays):
            raise DataError("fix arrays differ in length", source=self.source)

    @property
    def n_fixes(self) -> int:
        return len(self.t_unix_s)


class _Malformed(Exception):
    """A field of one sentence cannot be parsed (internal; becomes a logged repair)."""


@dataclass
class _Repairs:
    """Collects repairs: logs the first few of each kind, then one summary per kind."""

    source: str
    texts: list[str] = field(default_factory=list)
    counts: Counter[str] = field(default_factory=Counter)

    def add(self, kind: str, line: int, message: str) -> None:
        self.counts[kind] += 1
        if self.counts[kind] <= _MAX_LOGGED_PER_KIND:
            self.texts.append(log_repair(self.source, f"line {line}: {message}"))

    def add_summary(self, message: str) -> None:
        self.texts.append(log_repair(self.source, message))

    def finish(self) -> tuple[str, ...]:
        for kind, count in self.counts.items():
            if count > _MAX_LOGGED_PER_KIND:
                hidden = count - _MAX_LOGGED_PER_KIND
                self.add_summary(f"{count} lines with {kind} in all ({hidden} not listed)")
        return tuple(self.texts)


@dataclass
class _Columns:
    """Per-sentence values collected while scanning, one list entry per fix sentence."""

    line: list[int] = field(default_factory=list)
    order: list[int] = field(default_factory=list)
    tod_us: list[int] = field(default_factory=list)
    day: list[int] = field(default_factory=list)
    lat_deg: list[float] = field(default_factory=list)
    lon_deg: list[float] = field(default_factory=list)
    alt_m: list[float] = field(default_factory=list)
    quality: list[int] = field(default_factory=list)
    host_s: list[float] = field(default_factory=list)


@dataclass
class _Scan:
    """Everything a pass over the file found."""

    gga: _Columns = field(default_factory=_Columns)
    rmc: _Columns = field(default_factory=_Columns)
    n_sentences: int = 0
    n_fix_sentences: int = 0
    n_bad_checksum: int = 0
    n_no_fix: int = 0
    n_malformed: int = 0
    n_missing_separation: int = 0
    first_text_line: int | None = None


def nmea_checksum(body: str) -> str:
    """The NMEA checksum of a sentence body (the text between ``$`` and ``*``).

    c = b_1 XOR b_2 XOR ... XOR b_n over the body's bytes, printed as two upper-case hex digits.
    """
    data = np.frombuffer(body.encode("latin-1", errors="replace"), dtype=np.uint8)
    value = int(np.bitwise_xor.reduce(data)) if data.size else 0
    return f"{value:02X}"


def _time_of_day_us(text: str) -> int:
    """hhmmss[.sss] to microseconds of the day: ((hh·60 + mm)·60 + ss)·10⁶."""
    match = _TIME_OF_DAY.fullmatch(text)
    if match is None:
        raise _Malformed(f"time {text!r} is not hhmmss.ss")
    hours, minutes, seconds = int(match[1]), int(match[2]), float(match[3])
    if hours > 23 or minutes > 59 or seconds >= 61.0:
        raise _Malformed(f"time {text!r} out of range")
    return (hours * 3600 + minutes * 60) * US_PER_S + round(seconds * US_PER_S)


def _unix_day(text: str) -> int:
    """ddmmyy to days since 1970-01-01 (years 80-99 → 19yy, 00-79 → 20yy)."""
    match = _DATE.fullmatch(text)
    if match is None:
        raise _Malformed(f"date {text!r} is not ddmmyy")
    year = int(match[3])
    year += 1900 if year >= 80 else 2000
    try:
        date = dt.date(year, int(match[2]), int(match[1]))
    except ValueError as exc:
        raise _Malformed(f"date {text!r}: {exc}") from exc
    return date.toordinal() - _UNIX_EPOCH_ORDINAL


def _angle_deg(
    text: str, hemisphere: str, *, max_deg: float, positive: str, negative: str
) -> float:
    """(d)ddmm.mmmm + hemisphere to signed degrees: ±(deg + minutes / 60)."""
    match = _ANGLE.fullmatch(text)
    if match is None:
        raise _Malformed(f"angle {text!r} is not (d)ddmm.mmmm")
    degrees, minutes = int(match[1]), float(match[2])
    value = degrees + minutes / 60.0
    if minutes >= 60.0 or value > max_deg:
        raise _Malformed(f"angle {text!r} out of range")
    if hemisphere == positive:
        return value
    if hemisphere == negative:
        return -value
    raise _Malformed(f"hemisphere {hemisphere!r} is not {positive} or {negative}")


def _float_field(text: str, name: str) -> float:
    try:
        value = float(text)
    except ValueError as exc:
        raise _Malformed(f"{name} {text!r} is not a number") from exc
    if not np.isfinite(value):
        raise _Malformed(f"{name} {text!r} is not finite")
    return value


def _lat_lon(fields: list[str], first: int) -> tuple[float, float]:
    lat = _angle_deg(fields[first], fields[first + 1], max_deg=90.0, positive="N", negative="S")
    lon = _angle_deg(
        fields[first + 2], fields[first + 3], max_deg=180.0, positive="E", negative="W"
    )
    return lat, lon


def _parse_gga(fields: list[str], scan: _Scan) -> tuple[int, int, float, float, float] | None:
    """GGA fields → (quality, time of day µs, lat, lon, ellipsoidal height); None if no fix."""
    if len(fields) < 10:
        raise _Malformed(f"GGA with {len(fields)} fields, expected at least 10")
    quality_text = fields[6].strip()
    if quality_text in ("", "0"):
        return None
    if not quality_text.isdigit():
        raise _Malformed(f"GGA fix quality {quality_text!r} is not an integer")
    tod_us = _time_of_day_us(fields[1])
    lat, lon = _lat_lon(fields, 2)
    alt_msl_m = _float_field(fields[9], "altitude")
    separation_text = fields[11].strip() if len(fields) > 11 else ""
    if separation_text:
        separation_m = _float_field(separation_text, "geoid separation")
    else:
        separation_m = 0.0
        scan.n_missing_separation += 1
    return int(quality_text), tod_us, lat, lon, alt_msl_m + separation_m


def _parse_rmc(fields: list[str]) -> tuple[int, int, int, float, float] | None:
    """RMC fields → (quality from mode, time of day µs, Unix day, lat, lon); None if no fix."""
    if len(fields) < 10:
        raise _Malformed(f"RMC with {len(fields)} fields, expected at least 10")
    status = fields[2].strip()
    mode = fields[12].strip() if len(fields) > 12 else ""
    if status == "V" or mode == "N":
        return None
    if status != "A":
        raise _Malformed(f"RMC status {status!r} is not A or V")
    if mode and mode not in _RMC_MODE_QUALITY:
        raise _Malformed(f"RMC mode {mode!r} unknown")
    quality = _RMC_MODE_QUALITY.get(mode, 1)
    tod_us = _time_of_day_us(fields[1])
    lat, lon = _lat_lon(fields, 3)
    return quality, tod_us, _unix_day(fields[9]), lat, lon


def _host_time_s(text: str | None, line: int, repairs: _Repairs) -> float:
    if text is None or not text.strip():
        return float("nan")
    try:
        value = float(text)
    except ValueError:
        repairs.add("bad host timestamps", line, f"host timestamp {text.strip()!r} ignored")
        return float("nan")
    return value if np.isfinite(value) else float("nan")


def _scan_sentence(
    sentence: str, host: str | None, line: int, order: int, scan: _Scan, repairs: _Repairs
) -> None:
    """Checksum, type and fields of one sentence; appends a fix to ``scan`` when valid."""
    match = _SENTENCE.fullmatch(sentence)
    if match is None:
        scan.n_malformed += 1
        repairs.add("malformed sentences", line, f"malformed sentence {sentence[:40]!r} dropped")
        return
    scan.n_sentences += 1
    body, checksum = match["body"], match["checksum"].upper()
    expected = nmea_checksum(body)
    if checksum != expected:
        scan.n_bad_checksum += 1
        repairs.add(
            "bad checksums", line, f"checksum {checksum} != {expected}: sentence dropped"
        )
        return
    fields = body.split(",")
    kind = fields[0][-3:] if len(fields[0]) == 5 else ""
    if kind not in ("GGA", "RMC"):
        return
    scan.n_fix_sentences += 1
    try:
        parsed = _parse_gga(fields, scan) if kind == "GGA" else _parse_rmc(fields)
    except _Malformed as exc:
        scan.n_malformed += 1
        repairs.add("malformed sentences", line, f"{kind} dropped: {exc}")
        return
    if parsed is None:
        scan.n_no_fix += 1
        return
    _append_fix(kind, parsed, _host_time_s(host, line, repairs), line, order, scan)


def _append_fix(
    kind: str,
    parsed: tuple[int, int, float, float, float] | tuple[int, int, int, float, float],
    host_s: float,
    line: int,
    order: int,
    scan: _Scan,
) -> None:
    columns = scan.gga if kind == "GGA" else scan.rmc
    columns.line.append(line)
    columns.order.append(order)
    columns.host_s.append(host_s)
    columns.quality.append(int(parsed[0]))
    columns.tod_us.append(int(parsed[1]))
    if kind == "GGA":
        columns.lat_deg.append(float(parsed[2]))
        columns.lon_deg.append(float(parsed[3]))
        columns.alt_m.append(float(parsed[4]))
    else:
        columns.day.append(int(parsed[2]))
        columns.lat_deg.append(float(parsed[3]))
        columns.lon_deg.append(float(parsed[4]))
        columns.alt_m.append(0.0)


def _scan_lines(raw_lines: list[bytes], repairs: _Repairs) -> _Scan:
    """One pass over the lines: split sentence and host time, strip stray bytes, parse."""
    scan = _Scan()
    for order, raw in enumerate(raw_lines):
        line = order + 1
        text = raw.decode("latin-1").strip()
        if not text:
            continue
        if scan.first_text_line is None:
            scan.first_text_line = line
        sentence_part, tab, host = text.partition("\t")
        start = sentence_part.find("$")
        if start < 0:
            scan.n_malformed += 1
            repairs.add("non-NMEA lines", line, f"no '$' sentence in {text[:40]!r}: dropped")
            continue
        if start > 0:
            repairs.add("stray bytes", line, f"{start} stray byte(s) before '$' ignored")
        _scan_sentence(
            sentence_part[start:].strip(), host if tab else None, line, order, scan, repairs
        )
    return scan


def _rollover_days(tod_us: IntArray, reference_tod_us: IntArray) -> IntArray:
    """Day correction for midnight rollover: +1 if tod < ref − 12 h, −1 if tod > ref + 12 h."""
    delta = tod_us - reference_tod_us
    return (delta < -HALF_DAY_US).astype(np.int64) - (delta > HALF_DAY_US).astype(np.int64)


def _bad_checksum_note(scan: _Scan) -> str:
    if scan.n_bad_checksum == 0:
        return ""
    return f"; {scan.n_bad_checksum} sentences were dropped for a bad checksum"


def _gga_days(scan: _Scan, date: dt.date | None, source: str) -> IntArray:
    """The UTC day of each GGA fix: from the most recent RMC, or from ``date``."""
    gga_tod = np.asarray(scan.gga.tod_us, dtype=np.int64)
    if scan.rmc.day:
        rmc_order = np.asarray(scan.rmc.order, dtype=np.int64)
        ref = np.searchsorted(rmc_order, np.asarray(scan.gga.order), side="right") - 1
        ref = np.clip(ref, 0, None)
        ref_day = np.asarray(scan.rmc.day, dtype=np.int64)[ref]
        ref_tod = np.asarray(scan.rmc.tod_us, dtype=np.int64)[ref]
        return ref_day + _rollover_days(gga_tod, ref_tod)
    if date is None:
        raise DataError(
            "GGA sentences carry only the time of day and the file has no valid RMC with a "
            "date: a date is needed (pass date=datetime.date(...), the UTC date of the "
            f"first fix){_bad_checksum_note(scan)}",
            source=source,
            line=scan.gga.line[0],
        )
    wraps = np.concatenate([[0], np.cumsum(np.diff(gga_tod) < -HALF_DAY_US)])
    return (date.toordinal() - _UNIX_EPOCH_ORDINAL) + wraps.astype(np.int64)


def _unix_time_us(day: IntArray, tod_us: IntArray) -> IntArray:
    """t = day · 86400·10⁶ + time_of_day, in integer microseconds."""
    return day * US_PER_DAY + tod_us


def _unique_increasing(
    t_us: IntArray, lines: IntArray, repairs: _Repairs
) -> tuple[NDArray[np.bool_], int, int]:
    """Keep the first fix of each UTC time and drop fixes earlier than a previous one."""
    _, first_index = np.unique(t_us, return_index=True)
    is_first = np.zeros(len(t_us), dtype=bool)
    is_first[first_index] = True
    previous_max = np.concatenate([[np.iinfo(np.int64).min], np.maximum.accumulate(t_us)[:-1]])
    out_of_order = is_first & (t_us < previous_max)
    for index in np.flatnonzero(~is_first):
        repairs.add(
            "duplicate epochs",
            int(lines[index]),
            f"duplicate fix at UTC {t_us[index] / US_PER_S:.3f} s dropped (first kept)",
        )
    for index in np.flatnonzero(out_of_order):
        repairs.add(
            "epochs out of order",
            int(lines[index]),
            f"fix at UTC {t_us[index] / US_PER_S:.3f} s is before an earlier fix: dropped",
        )
    keep = is_first & ~out_of_order
    return keep, int((~is_first).sum()), int(out_of_order.sum())


def _host_times(host_s: FloatArray, repairs: _Repairs) -> FloatArray | None:
    missing = ~np.isfinite(host_s)
    if not missing.any():
        return host_s
    if not missing.all():
        repairs.add_summary(
            f"{int(missing.sum())} of {len(host_s)} fixes have no host timestamp: "
            "host_t_unix_s not returned"
        )
    return None


def _check_any_fix(scan: _Scan, source: str) -> None:
    if scan.n_sentences == 0:
        raise DataError(
            "not an NMEA log: no '$...*hh' sentence found",
            source=source,
            line=scan.first_text_line,
        )
    if scan.n_fix_sentences == 0:
        raise DataError(
            f"no GGA or RMC sentence with a valid checksum ({scan.n_sentences} sentences, "
            f"{scan.n_bad_checksum} with a bad checksum)",
            source=source,
        )
    if not scan.gga.line and not scan.rmc.line:
        raise DataError(
            f"no valid GNSS fix: {scan.n_fix_sentences} GGA/RMC sentences, {scan.n_no_fix} "
            f"without a fix (GGA quality 0 / RMC status V), {scan.n_malformed} malformed",
            source=source,
        )


def read_nmea(path: str | Path, *, date: dt.date | None = None) -> NmeaFixes:
    """Read the valid GNSS fixes of an NMEA 0183 log (GGA + RMC), see the module docstring.

    Args:
        path: the log; each line a sentence, optionally a TAB and a host Unix timestamp.
        date: UTC date of the first fix, used only when the file has no valid RMC date.

    Raises:
        DataError: empty file, not NMEA (names the first line), no GGA/RMC with a valid
            checksum, no valid fix, or GGA without any date.
    """
    source = str(path)
    raw_lines = Path(path).read_bytes().splitlines()
    if not any(raw.strip() for raw in raw_lines):
        raise DataError("empty file: no NMEA sentences", source=source)
    repairs = _Repairs(source)
    scan = _scan_lines(raw_lines, repairs)
    _check_any_fix(scan, source)
    use_gga = bool(scan.gga.line)
    columns = scan.gga if use_gga else scan.rmc
    days = _gga_days(scan, date, source) if use_gga else np.asarray(columns.day, np.int64)
    t_us = _unix_time_us(days, np.asarray(columns.tod_us, dtype=np.int64))
    lines = np.asarray(columns.line, dtype=np.int64)
    keep, n_duplicates, n_out_of_order = _unique_increasing(t_us, lines, repairs)
    if use_gga and scan.n_missing_separation:
        repairs.add_summary(
            f"{scan.n_missing_separation} GGA without geoid separation: taken as 0 m, "
            "altitude is MSL there"
        )
    host = _host_times(np.asarray(columns.host_s, dtype=np.float64)[keep], repairs)
    return NmeaFixes(
        t_unix_s=t_us[keep] / US_PER_S,
        lat_deg=np.asarray(columns.lat_deg, dtype=np.float64)[keep],
        lon_deg=np.asarray(columns.lon_deg, dtype=np.float64)[keep],
        alt_m=np.asarray(columns.alt_m, dtype=np.float64)[keep],
        quality=np.asarray(columns.quality, dtype=np.int64)[keep],
        host_t_unix_s=host,
        n_lines=len(raw_lines),
        n_bad_checksum=scan.n_bad_checksum,
        n_no_fix=scan.n_no_fix,
        n_duplicates=n_duplicates,
        source=source,
        n_malformed=scan.n_malformed,
        n_out_of_order=n_out_of_order,
        position_sentence="GGA" if use_gga else "RMC",
        repairs=repairs.finish(),
    )


def fixes_to_track(
    fixes: NmeaFixes,
    *,
    origin_lla: Lla | None = None,
    epoch_unix_s: float | None = None,
) -> tuple[Track, Lla, float]:
    """Fixes to a local NED track: (track, origin_lla, epoch_unix_s).

    The origin defaults to the first fix (lat, lon, ellipsoidal height); the epoch to the
    first fix time, so ``t_s = t_unix_s − epoch_unix_s``. Positions are (north, east, down)
    metres from :func:`dogdr.geo.lla_to_ned_m`.
    """
    if origin_lla is None:
        origin: Lla = (float(fixes.lat_deg[0]), float(fixes.lon_deg[0]), float(fixes.alt_m[0]))
    else:
        origin = (float(origin_lla[0]), float(origin_lla[1]), float(origin_lla[2]))
    epoch = float(fixes.t_unix_s[0]) if epoch_unix_s is None else float(epoch_unix_s)
    pos_m = lla_to_ned_m(fixes.lat_deg, fixes.lon_deg, fixes.alt_m, origin)
    track = Track(t_s=fixes.t_unix_s - epoch, pos_m=pos_m, source=fixes.source)
    return track, origin, epoch


def read_nmea_track(
    path: str | Path,
    *,
    date: dt.date | None = None,
    origin_lla: Lla | None = None,
    epoch_unix_s: float | None = None,
) -> tuple[Track, Lla, float]:
    """:func:`read_nmea` then :func:`fixes_to_track`: (track, origin_lla, epoch_unix_s)."""
    fixes = read_nmea(path, date=date)
    return fixes_to_track(fixes, origin_lla=origin_lla, epoch_unix_s=epoch_unix_s)


def _as_1d(values: ArrayLike, name: str, n: int | None) -> FloatArray:
    array = np.asarray(values, dtype=np.float64)
    if array.ndim != 1 or len(array) == 0 or (n is not None and len(array) != n):
        expected = "a non-empty 1-D array" if n is None else f"shape ({n},)"
        raise DataError(f"shape {array.shape}, expected {expected}", field=name)
    if not np.isfinite(array).all():
        raise DataError("non-finite values", field=name)
    return array


def _check_write_inputs(t_us: IntArray, lat_deg: FloatArray, lon_deg: FloatArray) -> None:
    if (np.diff(t_us) <= 0).any():
        raise DataError("times not strictly increasing at 1 ms resolution", field="t_unix_s")
    years = (t_us // US_PER_DAY).astype("datetime64[D]").astype("datetime64[Y]").astype(int)
    if years.min() < 10 or years.max() > 109:  # 1980..2079, what a 2-digit year can carry
        raise DataError("times outside 1980..2079 (NMEA years have 2 digits)", field="t_unix_s")
    if (np.abs(lat_deg) > 90.0).any():
        raise DataError("latitude outside [-90, 90] degrees", field="lat_deg")
    if (np.abs(lon_deg) > 180.0).any():
        raise DataError("longitude outside [-180, 180] degrees", field="lon_deg")


def _format_angles(angle_deg: FloatArray, deg_digits: int) -> list[str]:
    """|angle| as (d)ddmm.mmmmmmm: units = round(|a| · 60 · 10⁷), split into deg, min, frac."""
    units = np.rint(np.abs(angle_deg) * 60.0 * MINUTE_UNITS).astype(np.int64)
    degrees, rest = np.divmod(units, 60 * MINUTE_UNITS)
    minutes, fraction = np.divmod(rest, MINUTE_UNITS)
    return [
        f"{d:0{deg_digits}d}{m:02d}.{f:07d}"
        for d, m, f in zip(degrees.tolist(), minutes.tolist(), fraction.tolist(), strict=True)
    ]


def _format_times(t_us: IntArray) -> tuple[list[str], list[str]]:
    """UTC times (µs, already at ms resolution) → (hhmmss.sss, ddmmyy) strings."""
    stamps = t_us.astype("datetime64[us]").astype(dt.datetime).tolist()
    times = [f"{s:%H%M%S}.{s.microsecond // 1000:03d}" for s in stamps]
    dates = [f"{s:%d%m%y}" for s in stamps]
    return times, dates


def _sentence_line(body: str, host_s: float | None) -> str:
    sentence = f"${body}*{nmea_checksum(body)}"
    return sentence if host_s is None else f"{sentence}\t{host_s:.6f}"


def _write_inputs(
    t_unix_s: ArrayLike,
    lat_deg: ArrayLike,
    lon_deg: ArrayLike,
    alt_m: ArrayLike,
    host_t_unix_s: ArrayLike | None,
    talker: str,
    quality: int,
) -> tuple[IntArray, FloatArray, FloatArray, FloatArray, FloatArray | None]:
    """Validated writer inputs: (t µs at 1 ms resolution, lat, lon, alt, host times)."""
    t_s = _as_1d(t_unix_s, "t_unix_s", None)
    n = len(t_s)
    lat = _as_1d(lat_deg, "lat_deg", n)
    lon = _as_1d(lon_deg, "lon_deg", n)
    alt = _as_1d(alt_m, "alt_m", n)
    host = None if host_t_unix_s is None else _as_1d(host_t_unix_s, "host_t_unix_s", n)
    if _TALKER.fullmatch(talker) is None:
        raise DataError(f"talker {talker!r} is not two upper-case letters", field="talker")
    if not 1 <= quality <= 9:
        raise DataError(f"fix quality {quality} is not 1..9", field="quality")
    t_us = np.rint(t_s * 1000.0).astype(np.int64) * 1000
    _check_write_inputs(t_us, lat, lon)
    return t_us, lat, lon, alt, host


def write_nmea(
    path: str | Path,
    t_unix_s: ArrayLike,
    lat_deg: ArrayLike,
    lon_deg: ArrayLike,
    alt_m: ArrayLike,
    *,
    host_t_unix_s: ArrayLike | None = None,
    talker: str = "GN",
    quality: int = 1,
) -> None:
    """Write fixes as an NMEA log: one RMC and one GGA sentence per epoch (atomic write).

    Lines are ``sentence<TAB>host_time`` (DogMotion style) when ``host_t_unix_s`` is given,
    plain sentences otherwise. Times are printed to 1 ms (``hhmmss.sss``), angles with 7
    decimals of minutes (1e-7 arc-minute ≈ 0.2 mm), host times with 6 decimals. ``alt_m``
    is the ellipsoidal height: it goes into the GGA altitude field with a geoid separation
    of 0.0, so :func:`read_nmea` returns it unchanged (to 1 mm). Speed, course, number of
    satellites and HDOP are left empty (unknown).
    """
    try:
        t_us, lat, lon, alt, host = _write_inputs(
            t_unix_s, lat_deg, lon_deg, alt_m, host_t_unix_s, talker, quality
        )
    except DataError as exc:
        raise DataError(exc.message, source=str(path), field=exc.field) from None
    n = len(t_us)
    times, dates = _format_times(t_us)
    lat_text, lon_text = _format_angles(lat, 2), _format_angles(lon, 3)
    north = np.where(lat >= 0.0, "N", "S").tolist()
    east = np.where(lon >= 0.0, "E", "W").tolist()
    lines: list[str] = []
    for k in range(n):
        host_k = None if host is None else float(host[k])
        position = f"{lat_text[k]},{north[k]},{lon_text[k]},{east[k]}"
        rmc = f"{talker}RMC,{times[k]},A,{position},,,{dates[k]},,,A"
        gga = f"{talker}GGA,{times[k]},{position},{quality},,,{alt[k]:.3f},M,0.0,M,,"
        lines += [_sentence_line(rmc, host_k), _sentence_line(gga, host_k)]
    atomic_write_text(path, "\n".join(lines) + "\n")
