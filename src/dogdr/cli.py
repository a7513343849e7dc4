"""The ``dogdr`` command line (typer). Thin: it parses options and calls the library."""

from __future__ import annotations

import json
import logging
from collections.abc import Callable
from enum import StrEnum
from functools import wraps
from pathlib import Path
from typing import Annotated, Any, TypeVar

import typer
from rich.console import Console
from rich.logging import RichHandler
from rich.table import Table

from dogdr import io as dio
from dogdr.data import Recording
from dogdr.errors import DataError
from dogdr.summary import SUMMARY_KEYS, summarise

app = typer.Typer(
    name="dogdr",
    help="Dead reckoning of dogs and legged robots from a body-worn IMU.",
    no_args_is_help=True,
    add_completion=False,
    rich_markup_mode=None,  # help texts carry units in brackets, e.g. [s]: no markup
)
console = Console()
err_console = Console(stderr=True)
F = TypeVar("F", bound=Callable[..., Any])


class SubjectChoice(StrEnum):
    dog = "dog"
    robot = "robot"


class LayoutChoice(StrEnum):
    dogdr = "dogdr"
    ddr = "ddr"


class NoiseChoice(StrEnum):
    paper = "paper"
    none = "none"


class GyroUnitChoice(StrEnum):
    rad_s = "rad/s"
    deg_s = "deg/s"


class AccUnitChoice(StrEnum):
    mps2 = "m/s^2"
    g = "g"


class TimeUnitChoice(StrEnum):
    s = "s"
    ms = "ms"
    us = "us"
    ns = "ns"
    sample_index = "index"


class RoundingChoice(StrEnum):
    floor = "floor"
    nearest = "nearest"


def _setup_logging() -> None:
    logger = logging.getLogger("dogdr")
    if not any(isinstance(handler, RichHandler) for handler in logger.handlers):
        handler = RichHandler(console=err_console, show_time=False, show_path=False)
        logger.addHandler(handler)
        logger.propagate = False
    logger.setLevel(logging.WARNING)


def _data_errors_exit(func: F) -> F:
    """Print a DataError as one clear line and exit with status 2 (no traceback)."""

    @wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        _setup_logging()
        try:
            return func(*args, **kwargs)
        except DataError as exc:
            err_console.print(f"[bold red]error:[/] {exc}", highlight=False, soft_wrap=True)
            raise typer.Exit(code=2) from None

    return wrapper  # type: ignore[return-value]


def _ddr_options(
    gyro_unit: GyroUnitChoice | None, stamp_rounding: RoundingChoice | None
) -> dio.DdrOptions:
    return dio.DdrOptions(
        gyro_unit=None if gyro_unit is None else gyro_unit.value,
        stamp_rounding=None if stamp_rounding is None else stamp_rounding.value,
    )


GyroUnitOption = Annotated[
    GyroUnitChoice | None,
    typer.Option(help="Force the gyro unit of DogMotion 'gyro_x..' columns (rad/s or deg/s)."),
]
RoundingOption = Annotated[
    RoundingChoice | None,
    typer.Option(help="Force how whole-second IMU timestamps were made (floor or nearest)."),
]


@app.command()
@_data_errors_exit
def simulate(
    out: Annotated[Path, typer.Option(help="Folder to write the recordings into.")],
    subject: Annotated[SubjectChoice, typer.Option(help="Simulated subject.")] = SubjectChoice.dog,
    count: Annotated[int, typer.Option(min=1, help="Number of recordings.")] = 1,
    seed: Annotated[int, typer.Option(help="Seed of the dataset (integer).")] = 0,
    duration_s: Annotated[
        float, typer.Option("--duration-s", min=5.0, help="Duration of each recording [s].")
    ] = 120.0,
    layout: Annotated[
        LayoutChoice, typer.Option(help="dogdr's own format or the authors' DogMotion layout.")
    ] = LayoutChoice.dogdr,
    noise: Annotated[
        NoiseChoice, typer.Option(help="Sensor errors: the paper's spec table, or none.")
    ] = NoiseChoice.paper,
) -> None:
    """Simulate recordings with exact ground truth and write them to OUT."""
    from dogdr.sim import SensorErrors, simulate_dataset

    errors = SensorErrors.paper() if noise is NoiseChoice.paper else SensorErrors.noise_free()
    recordings = simulate_dataset(
        subject.value, count, seed, duration_s=duration_s, sensor_errors=errors
    )
    out.mkdir(parents=True, exist_ok=True)
    for recording in recordings:
        folder = dio.write(recording, out / recording.name, layout.value)
        console.print(f"wrote {folder}")


@app.command()
@_data_errors_exit
def info(
    path: Annotated[Path, typer.Argument(help="A recording folder, a dataset folder or NMEA log.")],
    as_json: Annotated[
        bool, typer.Option("--json", help="Print a JSON list of objects instead of a table.")
    ] = False,
    gyro_unit: GyroUnitOption = None,
    stamp_rounding: RoundingOption = None,
) -> None:
    """Summarise recordings: duration [s], IMU rate [Hz], gyro unit, GT length [m]."""
    recordings = dio.load(path, _ddr_options(gyro_unit, stamp_rounding))
    summaries = [summarise(recording).to_json() for recording in recordings]
    if as_json:
        typer.echo(json.dumps(summaries, indent=2))
        return
    console.print(_summary_table(summaries))


def _summary_table(summaries: list[dict[str, Any]]) -> Table:
    units = {"duration_s": "duration [s]", "imu_rate_hz": "IMU rate [Hz]", "gt_length_m":
             "GT length [m]"}
    table = Table()
    for key in SUMMARY_KEYS:
        table.add_column(units.get(key, key))
    for summary in summaries:
        table.add_row(*("—" if summary[key] is None else str(summary[key]) for key in SUMMARY_KEYS))
    return table


@app.command()
@_data_errors_exit
def convert(
    src: Annotated[Path, typer.Argument(help="Recording, dataset folder, NMEA log or IMU CSV.")],
    out: Annotated[Path, typer.Argument(help="Output folder (one sub-folder per recording).")],
    layout: Annotated[
        LayoutChoice, typer.Option(help="Write dogdr's own format or the authors' layout.")
    ] = LayoutChoice.dogdr,
    columns: Annotated[
        str | None,
        typer.Option(help="Generic IMU CSV column map: 't=time,acc=ax;ay;az,gyr=gx;gy;gz'."),
    ] = None,
    acc_unit: Annotated[
        AccUnitChoice, typer.Option(help="Generic CSV: accelerometer unit (m/s^2 or g).")
    ] = AccUnitChoice.mps2,
    gyr_unit: Annotated[
        GyroUnitChoice, typer.Option(help="Generic CSV: gyro unit (rad/s or deg/s).")
    ] = GyroUnitChoice.rad_s,
    time_unit: Annotated[
        TimeUnitChoice, typer.Option(help="Generic CSV: time unit (s, ms, us, ns, or index).")
    ] = TimeUnitChoice.s,
    rate_hz: Annotated[
        float | None, typer.Option(help="Generic CSV: sample rate [Hz] for an index column.")
    ] = None,
    gt: Annotated[
        Path | None,
        typer.Option(help="Generic CSV: ground-truth track CSV (t_s [s], north_m, east_m [m])."),
    ] = None,
    gt_out: Annotated[
        Path | None,
        typer.Option(help="Also export the ground truth: .csv, .tum, .geojson or .gpx."),
    ] = None,
    gyro_unit: GyroUnitOption = None,
    stamp_rounding: RoundingOption = None,
) -> None:
    """Convert recordings from any reader to dogdr's format (or the authors' layout)."""
    if columns is not None:
        recordings = [_read_generic(src, columns, acc_unit, gyr_unit, time_unit, rate_hz, gt)]
    else:
        recordings = dio.load(src, _ddr_options(gyro_unit, stamp_rounding))
    out.mkdir(parents=True, exist_ok=True)
    for recording in recordings:
        folder = dio.write(recording, out / recording.name, layout.value)
        console.print(f"wrote {folder}")
    if gt_out is not None:
        _export_ground_truth(recordings, gt_out)


def _read_generic(
    src: Path,
    columns: str,
    acc_unit: AccUnitChoice,
    gyr_unit: GyroUnitChoice,
    time_unit: TimeUnitChoice,
    rate_hz: float | None,
    gt: Path | None,
) -> Recording:
    from dogdr.io.export import read_track_csv
    from dogdr.io.generic import ColumnMap, CsvUnits, read_imu_csv

    units = CsvUnits(
        acc=acc_unit.value,
        gyr=gyr_unit.value,
        time=time_unit.value,
        rate_hz=rate_hz,
    )
    truth = None if gt is None else read_track_csv(gt)
    return read_imu_csv(src, ColumnMap.parse(columns), units, ground_truth=truth)


def _export_ground_truth(recordings: list[Recording], gt_out: Path) -> None:
    from dogdr.io.export import write_track

    if len(recordings) != 1:
        raise DataError(
            f"--gt-out needs a single recording, got {len(recordings)}", field="gt-out"
        )
    recording = recordings[0]
    if recording.ground_truth is None:
        raise DataError("the recording has no ground truth", source=recording.meta.source)
    write_track(
        recording.ground_truth,
        gt_out,
        origin_lla=recording.meta.origin_lla,
        epoch_unix_s=recording.meta.epoch_unix_s,
    )
    console.print(f"wrote {gt_out}")


def main() -> None:
    app()


if __name__ == "__main__":
    main()
