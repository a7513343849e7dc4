"""Reading a numeric text table with errors that name the file, line and column.

Comma-separated files with a header line (the IMU and GNSS CSVs), or whitespace-separated
files with fixed column names and ``#`` comments (TUM trajectories): :class:`TableFormat`.

A fast path parses the file with pandas' C engine. Only when that fails, or the result holds
non-finite values, does a slow line-by-line pass run to find the first bad line and say
exactly what is wrong with it. One repair is made, logged and recorded: a last line with
fewer fields than the header (a logger stopped mid-write) is dropped.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from dogdr.errors import DataError, log_repair

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class TableFormat:
    """How a table is laid out.

    Attributes:
        delimiter: the field separator; None means runs of whitespace.
        names: the column names when the file has no header line; None means the first
            (non-comment) line is the header.
        comment: lines starting with this character are skipped; None means no comments.
    """

    delimiter: str | None = ","
    names: tuple[str, ...] | None = None
    comment: str | None = None


CSV = TableFormat()


@dataclass(frozen=True)
class NumericTable:
    """A parsed table: one float64 array per column, plus where each row came from.

    Attributes:
        source: the file path, as text, for messages.
        columns: the header names, stripped, in file order.
        values: array (n_rows, n_columns).
        layout: the table's format (used to map rows back to file lines).
        repairs: the logged repairs made while reading.
        row_lines: the file line of each row when the slow pass ran (it may drop rows);
            None when lines are found again on demand.
    """

    source: str
    columns: tuple[str, ...]
    values: FloatArray
    layout: TableFormat = CSV
    repairs: tuple[str, ...] = ()
    row_lines: NDArray[np.int64] | None = None

    @property
    def n_rows(self) -> int:
        return int(self.values.shape[0])

    def has(self, name: str) -> bool:
        return name in self.columns

    def column(self, name: str) -> FloatArray:
        if name not in self.columns:
            raise DataError(
                f"missing column {name!r} (header has {list(self.columns)})",
                source=self.source,
                line=1,
                field=name,
            )
        return np.ascontiguousarray(self.values[:, self.columns.index(name)])

    def check_increasing(self, name: str, *, strict: bool = True) -> FloatArray:
        """The column ``name``, after checking that it never goes backwards.

        ``strict`` also rejects a repeated value. The error names the offending line.
        """
        values = self.column(name)
        steps = np.diff(values)
        bad = steps <= 0 if strict else steps < 0
        if bad.any():
            row = int(np.argmax(bad)) + 1
            problem = "goes backwards" if steps[row - 1] < 0 else "repeats"
            raise DataError(
                f"time {problem}: {float(values[row])!r} after {float(values[row - 1])!r}",
                source=self.source,
                line=self.line_of_row(row),
                field=name,
            )
        return values

    def line_of_row(self, row: int) -> int:
        """The 1-based file line that holds data row ``row``."""
        if self.row_lines is not None:
            return int(self.row_lines[row])
        text = Path(self.source).read_text(encoding="utf-8-sig", errors="replace")
        for index, (number, _) in enumerate(_data_lines(text, self.layout)):
            if index == row:
                return number
        return row + 2


def read_numeric_table(
    path: Path,
    *,
    required: Sequence[str] = (),
    layout: TableFormat = CSV,
    drop_nonfinite: bool = False,
) -> NumericTable:
    """Parse a numeric table laid out as ``layout`` (comma-separated with a header by default).

    Raises DataError for a missing or empty file, a header without data, a missing required
    column, a non-numeric or non-finite cell, or a row with the wrong number of fields.
    With ``drop_nonfinite``, rows holding NaN or inf are dropped instead (logged, with the
    count and the first line), leaving a gap in time.
    """
    source = str(path)
    raw = _read_bytes(path)
    header = layout.names or _parse_header(raw, layout, source)
    missing = [name for name in required if name not in header]
    if missing:
        raise DataError(
            f"missing column(s) {missing} (header has {list(header)})", source=source, line=1
        )
    values = _fast_parse(raw, layout, len(header))
    repairs: tuple[str, ...] = ()
    row_lines = None
    if values is None:
        text = _decode(raw, source)
        values, repairs, row_lines = _diagnostic_parse(
            text, layout, header, source, drop_nonfinite
        )
    if values.shape[0] == 0:
        if layout.names is None:
            raise DataError("header only: no data rows", source=source, line=2)
        raise DataError("no data rows", source=source, line=1)
    return NumericTable(
        source=source,
        columns=header,
        values=values,
        layout=layout,
        repairs=repairs,
        row_lines=row_lines,
    )


def _read_bytes(path: Path) -> bytes:
    try:
        raw = path.read_bytes()
    except FileNotFoundError as exc:
        raise DataError("file not found", source=str(path)) from exc
    except OSError as exc:
        raise DataError(f"cannot read file: {exc}", source=str(path)) from exc
    if not raw or raw.isspace():
        raise DataError("empty file", source=str(path), line=1)
    return raw


def _decode(raw: bytes, source: str) -> str:
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise DataError(f"not UTF-8 text: {exc.reason}", source=source, line=line) from exc


def _split(line: str, layout: TableFormat) -> list[str]:
    if layout.delimiter is None:
        return line.split()
    return next(csv.reader([line], delimiter=layout.delimiter))


def _content_lines(text: str, layout: TableFormat) -> Iterator[tuple[int, str]]:
    """(line number, line) for every non-blank, non-comment line, header included (lazy)."""
    for number, line in enumerate(io.StringIO(text), start=1):
        stripped = line.strip()
        if stripped and not (layout.comment and stripped.startswith(layout.comment)):
            yield number, line.rstrip("\r\n")


def _data_lines(text: str, layout: TableFormat) -> Iterator[tuple[int, str]]:
    lines = _content_lines(text, layout)
    if layout.names is None:
        next(lines, None)
    return lines


def _parse_header(raw: bytes, layout: TableFormat, source: str) -> tuple[str, ...]:
    number, first = _first_content_line(raw, layout, source)
    names = tuple(name.strip() for name in _split(first, layout))
    if any(not name for name in names):
        raise DataError(f"header has an empty column name: {first!r}", source=source, line=number)
    if any(_is_number(name) for name in names):
        raise DataError(
            f"first line is not a header (it holds numbers): {first!r}",
            source=source,
            line=number,
        )
    if len(set(names)) != len(names):
        raise DataError(f"header repeats a column name: {first!r}", source=source, line=number)
    return names


def _first_content_line(raw: bytes, layout: TableFormat, source: str) -> tuple[int, str]:
    for number, line_bytes in enumerate(io.BytesIO(raw), start=1):
        line = _decode(line_bytes, source).lstrip("\ufeff").strip()
        if line and not (layout.comment and line.startswith(layout.comment)):
            return number, line
    raise DataError("empty file", source=source, line=1)


def _fast_parse(raw: bytes, layout: TableFormat, n_columns: int) -> FloatArray | None:
    """pandas' C parser; None when anything is off, so that the slow pass can say what."""
    try:
        frame = pd.read_csv(
            io.BytesIO(raw),
            encoding="utf-8-sig",
            sep=r"\s+" if layout.delimiter is None else layout.delimiter,
            header=None if layout.names else 0,
            comment=layout.comment,
            dtype=np.float64,
            engine="c",
        )
    except (ValueError, UnicodeDecodeError, pd.errors.ParserError):
        return None
    values = frame.to_numpy(dtype=np.float64)
    if values.shape[1] != n_columns or not np.isfinite(values).all():
        return None
    return np.ascontiguousarray(values)


def _diagnostic_parse(
    text: str, layout: TableFormat, header: tuple[str, ...], source: str, drop_nonfinite: bool
) -> tuple[FloatArray, tuple[str, ...], NDArray[np.int64]]:
    rows = [(number, _split(line, layout)) for number, line in _data_lines(text, layout)]
    repairs: list[str] = []
    if rows and len(rows[-1][1]) < len(header):
        number, fields = rows.pop()
        repairs.append(
            log_repair(
                source,
                f"line {number}: dropped the truncated last line "
                f"({len(fields)} of {len(header)} fields)",
            )
        )
    out = np.empty((len(rows), len(header)), dtype=np.float64)
    for index, (number, fields) in enumerate(rows):
        out[index] = _parse_row(fields, header, source, number, allow_nonfinite=drop_nonfinite)
    lines = np.array([number for number, _ in rows], dtype=np.int64)
    finite = np.isfinite(out).all(axis=1)
    dropped = lines[~finite]
    if len(dropped):
        repairs.append(
            log_repair(
                source,
                f"dropped {len(dropped)} rows holding NaN or inf, the first at line "
                f"{dropped[0]}, the last at line {dropped[-1]}",
            )
        )
    return out[finite], tuple(repairs), lines[finite]


def _parse_row(
    fields: list[str],
    header: tuple[str, ...],
    source: str,
    line: int,
    *,
    allow_nonfinite: bool = False,
) -> FloatArray:
    if len(fields) != len(header):
        raise DataError(
            f"{len(fields)} fields, the header has {len(header)}", source=source, line=line
        )
    row = np.empty(len(header), dtype=np.float64)
    for column, (name, cell) in enumerate(zip(header, fields, strict=True)):
        try:
            value = float(cell)
        except ValueError:
            raise DataError(
                f"non-numeric value {cell!r}", source=source, line=line, field=name
            ) from None
        if not (allow_nonfinite or np.isfinite(value)):
            raise DataError(f"non-finite value {cell!r}", source=source, line=line, field=name)
        row[column] = value
    return row


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True
