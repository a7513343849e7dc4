"""The ``dogdr`` command line (typer). Thin: it parses options and calls the library."""

from __future__ import annotations

import json
import logging
from collections.abc import Callable
from dataclasses import replace
from enum import StrEnum
from functools import wraps
from pathlib import Path
from typing import Annotated, Any, Literal, TypeVar

import typer
from rich.console import Console
from rich.logging import RichHandler
from rich.table import Table

from dogdr import io as dio
from dogdr.data import Recording, Subject
from dogdr.errors import DataError
from dogdr.io.timing import StampRounding
from dogdr.io.units import AccUnit, GyroUnit, TimeUnit
from dogdr.metrics import Alignment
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


def _read_options(
    gyro_unit: GyroUnit | None,
    stamp_rounding: StampRounding | None,
    drop_nonfinite: bool = False,
    imu_topic: str | None = None,
    gt_topic: str | None = None,
) -> dio.ReadOptions:
    ddr = dio.DdrOptions(
        gyro_unit=gyro_unit, stamp_rounding=stamp_rounding, drop_nonfinite_rows=drop_nonfinite
    )
    return dio.ReadOptions(ddr=ddr, imu_topic=imu_topic, gt_topic=gt_topic)


GyroUnitOption = Annotated[
    GyroUnit | None,
    typer.Option(help="Force the gyro unit of DogMotion 'gyro_x..' columns (rad/s or deg/s)."),
]
RoundingOption = Annotated[
    StampRounding | None,
    typer.Option(help="Force how whole-second IMU timestamps were made (floor or nearest)."),
]
DropOption = Annotated[
    bool,
    typer.Option(help="Drop IMU rows holding NaN or inf (logged) instead of failing."),
]
ImuTopicOption = Annotated[
    str | None,
    typer.Option(help="Robot data: IMU topic (zarr: cpt7_imu; ROS: /boxi/cpt7/imu)."),
]
GtTopicOption = Annotated[
    str | None,
    typer.Option(help="Robot data: ground-truth topic (zarr: cpt7_ie_tc_odometry; ROS: "
                 "/boxi/inertial_explorer/tc/odometry)."),
]


@app.command()
@_data_errors_exit
def simulate(
    out: Annotated[Path, typer.Option(help="Folder to write the recordings into.")],
    subject: Annotated[Subject, typer.Option(help="Simulated subject.")] = "dog",
    count: Annotated[int, typer.Option(min=1, help="Number of recordings.")] = 1,
    seed: Annotated[int, typer.Option(help="Seed of the dataset (integer).")] = 0,
    duration_s: Annotated[
        float, typer.Option("--duration-s", min=5.0, help="Duration of each recording [s].")
    ] = 120.0,
    layout: Annotated[
        dio.Layout, typer.Option(help="dogdr's own format or the authors' DogMotion layout.")
    ] = "dogdr",
    noise: Annotated[
        Literal["paper", "none"],
        typer.Option(help="Sensor errors: the paper's spec table, or none."),
    ] = "paper",
) -> None:
    """Simulate recordings with exact ground truth and write them to OUT."""
    from dogdr.sim import SensorErrors, simulate_dataset

    errors = SensorErrors.paper() if noise == "paper" else SensorErrors.noise_free()
    recordings = simulate_dataset(
        subject, count, seed, duration_s=duration_s, sensor_errors=errors
    )
    out.mkdir(parents=True, exist_ok=True)
    for recording in recordings:
        folder = dio.write(recording, out / recording.name, layout)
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
    drop_nonfinite: DropOption = False,
    imu_topic: ImuTopicOption = None,
    gt_topic: GtTopicOption = None,
) -> None:
    """Summarise recordings: duration [s], IMU rate [Hz], gyro unit, GT length [m]."""
    options = _read_options(gyro_unit, stamp_rounding, drop_nonfinite, imu_topic, gt_topic)
    recordings = dio.load(path, options)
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
        dio.Layout, typer.Option(help="Write dogdr's own format or the authors' layout.")
    ] = "dogdr",
    columns: Annotated[
        str | None,
        typer.Option(help="Generic IMU CSV column map: 't=time,acc=ax;ay;az,gyr=gx;gy;gz'."),
    ] = None,
    acc_unit: Annotated[
        AccUnit, typer.Option(help="Generic CSV: accelerometer unit (m/s^2 or g).")
    ] = "m/s^2",
    gyr_unit: Annotated[
        GyroUnit, typer.Option(help="Generic CSV: gyro unit (rad/s or deg/s).")
    ] = "rad/s",
    time_unit: Annotated[
        TimeUnit, typer.Option(help="Generic CSV: time unit (s, ms, us, ns, or index).")
    ] = "s",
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
    drop_nonfinite: DropOption = False,
    imu_topic: ImuTopicOption = None,
    gt_topic: GtTopicOption = None,
) -> None:
    """Convert recordings from any reader to dogdr's format (or the authors' layout)."""
    if columns is not None:
        recordings = [_read_generic(src, columns, acc_unit, gyr_unit, time_unit, rate_hz, gt)]
    else:
        options = _read_options(gyro_unit, stamp_rounding, drop_nonfinite, imu_topic, gt_topic)
        recordings = dio.load(src, options)
    out.mkdir(parents=True, exist_ok=True)
    for recording in recordings:
        folder = dio.write(recording, out / recording.name, layout)
        console.print(f"wrote {folder}")
    if gt_out is not None:
        _export_ground_truth(recordings, gt_out)


def _read_generic(
    src: Path,
    columns: str,
    acc_unit: AccUnit,
    gyr_unit: GyroUnit,
    time_unit: TimeUnit,
    rate_hz: float | None,
    gt: Path | None,
) -> Recording:
    from dogdr.io.export import read_track_csv
    from dogdr.io.generic import ColumnMap, CsvUnits, read_imu_csv

    units = CsvUnits(acc=acc_unit, gyr=gyr_unit, time=time_unit, rate_hz=rate_hz)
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


class AlignmentChoice(StrEnum):
    """The alignment modes as an Enum: typer takes a list of Enum values, not of Literal."""

    start = "start"
    endpoint = "endpoint"
    fit = "fit"


def _names(text: str | None) -> list[str]:
    return [] if not text else [name.strip() for name in text.split(",") if name.strip()]


@app.command()
@_data_errors_exit
def track(
    recording: Annotated[Path, typer.Argument(help="A recording folder (any layout).")],
    out: Annotated[Path, typer.Option(help="Track file: .csv, .tum, .geojson or .gpx.")],
    method: Annotated[
        str, typer.Option(help="Method: ins, mb, mb-authors, dl1 or dl2.")
    ] = "mb",
    calibration: Annotated[
        Path | None,
        typer.Option(help="Recording with ground truth to calibrate on (mb: Weinberg k)."),
    ] = None,
    model: Annotated[
        str | None,
        typer.Option(help="dl1/dl2: a model folder from 'dogdr fit', or a shipped model name "
                     "(dog-dl1, dog-dl2, robot-dl1, robot-dl2, dog-real-dl1, dog-real-dl2); "
                     "default: the shipped model for the recording's subject."),
    ] = None,
    plot: Annotated[
        Path | None, typer.Option(help="Also draw the track (and any ground truth), PNG [m].")
    ] = None,
    gyro_unit: GyroUnitOption = None,
    stamp_rounding: RoundingOption = None,
    drop_nonfinite: DropOption = False,
    imu_topic: ImuTopicOption = None,
    gt_topic: GtTopicOption = None,
) -> None:
    """Estimate the trajectory of RECORDING from its IMU alone and write it to OUT."""
    from dogdr.evaluation import build_estimators, without_ground_truth
    from dogdr.io.export import write_track
    from dogdr.report import save_figure, track_figure

    options = _read_options(gyro_unit, stamp_rounding, drop_nonfinite, imu_topic, gt_topic)
    rec = dio.load_one(recording, options)
    train = [] if calibration is None else [dio.load_one(calibration, options)]
    if method.startswith("mb") and not train:
        logging.getLogger("dogdr").warning(
            "no --calibration recording: MB-DDR uses the default Weinberg k"
        )
    models = [] if model is None else [_model_path(model)]
    estimator = build_estimators([method], train, models=models)[0]
    estimate = estimator.estimate(without_ground_truth(rec))
    write_track(estimate, out, origin_lla=rec.meta.origin_lla, epoch_unix_s=rec.meta.epoch_unix_s)
    console.print(f"wrote {out} ({estimate.n_samples} positions)")
    if plot is not None:
        truth = rec.ground_truth
        angle = 0.0
        if truth is not None:
            from dogdr.metrics import evaluate_track

            angle = evaluate_track(estimate, truth).alignment_angle_rad
        save_figure(track_figure(truth, [(method, estimate, angle)], rec.name), plot)
        console.print(f"wrote {plot}")


@app.command()
@_data_errors_exit
def evaluate(
    dataset: Annotated[Path, typer.Argument(help="A dataset folder of recordings.")],
    out: Annotated[Path, typer.Option(help="Folder for results.json, results.md, PNGs.")],
    methods: Annotated[
        str, typer.Option(help="Comma-separated methods: ins, mb, mb-authors.")
    ] = "ins,mb",
    calibrate_on: Annotated[
        str, typer.Option(help="Comma-separated recordings to fit/calibrate on.")
    ] = "",
    test: Annotated[
        str,
        typer.Option(help="Comma-separated test recordings (default: all others with IMU)."),
    ] = "",
    train: Annotated[
        str, typer.Option(help="dl1/dl2: comma-separated recordings to train on.")
    ] = "",
    model: Annotated[
        list[str] | None,
        typer.Option(help="dl1/dl2: a model folder or shipped name (repeat for both)."),
    ] = None,
    preset: Annotated[
        Literal["fast", "paper"], typer.Option(help="dl1/dl2 training preset.")
    ] = "fast",
    epochs: Annotated[
        int | None, typer.Option(min=1, help="dl1/dl2: override the preset's epochs.")
    ] = None,
    alignment: Annotated[
        list[AlignmentChoice] | None,
        typer.Option(help="Initial-heading alignment (repeat for several): start, endpoint, fit."),
    ] = None,
    protocol_name: Annotated[
        Literal["dogmotion", "grandtour"] | None,
        typer.Option("--protocol", help="Take calibration, training and test recordings from "
                     "the paper's protocol (explicit --calibrate-on/--train/--test win)."),
    ] = None,
    mapping: Annotated[
        Path | None,
        typer.Option(help="Paper trajectory number -> recording name CSV (grandtour needs it)."),
    ] = None,
    gyro_unit: GyroUnitOption = None,
    stamp_rounding: RoundingOption = None,
    drop_nonfinite: DropOption = False,
    imu_topic: ImuTopicOption = None,
    gt_topic: GtTopicOption = None,
) -> None:
    """Fit methods on --calibrate-on, estimate every --test recording, score and plot."""
    from dogdr.evaluation import build_estimators, pick
    from dogdr.evaluation import evaluate as run_evaluation
    from dogdr.report import write_results_json, write_results_markdown, write_track_figures

    options = _read_options(gyro_unit, stamp_rounding, drop_nonfinite, imu_topic, gt_topic)

    recordings = dio.load(dataset, options)
    if protocol_name is not None:
        from dogdr.protocol import protocol

        chosen = protocol(protocol_name, mapping)
        calibrate_on = calibrate_on or ",".join(chosen.names([chosen.calibration]))
        train = train or ",".join(r.name for r in chosen.select(recordings, chosen.train, "train"))
        test = test or ",".join(r.name for r in chosen.select(recordings, chosen.test, "test"))
    calibration = pick(recordings, _names(calibrate_on))
    training = pick(recordings, _names(train))
    used = set(_names(calibrate_on)) | set(_names(train))
    test_names = _names(test) or [r.name for r in recordings if r.has_imu and r.name not in used]
    tests = pick(recordings, test_names)
    modes: list[Alignment] = [choice.value for choice in alignment or [AlignmentChoice.start]]
    estimators = build_estimators(
        _names(methods),
        calibration,
        training,
        [_model_path(spec) for spec in model or []],
        _train_config(preset, epochs),
    )
    results = run_evaluation(estimators, tests, modes)
    out.mkdir(parents=True, exist_ok=True)
    write_results_json(results, out / "results.json")
    write_results_markdown(results, out / "results.md", f"dogdr evaluate {dataset.name}")
    truths = {r.name: r.ground_truth for r in tests if r.ground_truth is not None}
    write_track_figures(results, truths, out, modes[0])
    console.print((out / "results.md").read_text(encoding="utf-8"), highlight=False, markup=False)
    console.print(f"wrote {out / 'results.json'}, {out / 'results.md'} and {len(tests)} figures")


def _model_path(spec: str) -> Path:
    from dogdr.nn.checkpoint import resolve_model_dir

    return resolve_model_dir(spec)


def _train_config(preset: str, epochs: int | None) -> Callable[[str], Any]:
    from dogdr.nn.train import TrainConfig

    def config_for(method: str) -> TrainConfig:
        config = TrainConfig.preset(preset, method)  # type: ignore[arg-type]
        return config if epochs is None else config.with_overrides(epochs=epochs)

    return config_for


@app.command()
@_data_errors_exit
def fit(
    dataset: Annotated[Path, typer.Argument(help="A dataset folder of recordings with GT.")],
    out: Annotated[Path, typer.Option(help="Model folder to write.")],
    method: Annotated[Literal["dl1", "dl2"], typer.Option(help="dl1 or dl2.")] = "dl1",
    train: Annotated[
        str, typer.Option(help="Comma-separated recordings to train on (default: all).")
    ] = "",
    preset: Annotated[
        Literal["fast", "paper"],
        typer.Option(help="fast (small, minutes on a CPU) or paper (the paper's settings)."),
    ] = "fast",
    epochs: Annotated[int | None, typer.Option(min=1, help="Override the epochs.")] = None,
    seed: Annotated[int | None, typer.Option(help="Override the seed (integer).")] = None,
    window_samples: Annotated[
        int | None, typer.Option(min=8, help="Window length [samples] (default: 1 s).")
    ] = None,
    stride_samples: Annotated[
        int | None,
        typer.Option(min=1, help="Step between training windows [samples] (default: L/5)."),
    ] = None,
    device: Annotated[
        Literal["auto", "cpu", "cuda"], typer.Option(help="auto: CUDA when present.")
    ] = "auto",
    gyro_unit: GyroUnitOption = None,
    stamp_rounding: RoundingOption = None,
    drop_nonfinite: DropOption = False,
    imu_topic: ImuTopicOption = None,
    gt_topic: GtTopicOption = None,
) -> None:
    """Train DL1 or DL2 on recordings of DATASET and save the model folder.

    Under torchrun (several processes) training is data-parallel; rank 0 writes the model.
    """
    from dogdr.methods.dl import train_model
    from dogdr.nn.train import init_distributed, rank

    init_distributed()
    options = _read_options(gyro_unit, stamp_rounding, drop_nonfinite, imu_topic, gt_topic)
    recordings = dio.load(dataset, options)
    chosen = [r for r in recordings if r.has_imu and r.ground_truth is not None]
    if _names(train):
        from dogdr.evaluation import pick

        chosen = pick(recordings, _names(train))
    config = _train_config(preset, epochs)(method)
    config = config.with_overrides(device=device, **({} if seed is None else {"seed": seed}))
    if window_samples is not None or stride_samples is not None:
        window = replace(
            config.window,
            window_samples=window_samples or config.window.window_samples,
            train_stride_samples=stride_samples or config.window.train_stride_samples,
        )
        config = config.with_overrides(window=window)
    model = train_model(method, chosen, config)
    if rank() == 0:
        model.save(out)
        console.print(f"wrote {out} (trained on {', '.join(r.name for r in chosen)})")


@app.command()
@_data_errors_exit
def demo(
    out: Annotated[Path, typer.Option(help="Report folder to write.")] = Path("dogdr-demo"),
    count: Annotated[int, typer.Option(min=4, help="Simulated dogs (a quarter test).")] = 12,
    duration_s: Annotated[
        float, typer.Option("--duration-s", min=20.0, help="Duration of each dog [s].")
    ] = 90.0,
    epochs: Annotated[int, typer.Option(min=1, help="DL training epochs.")] = 10,
    seed: Annotated[int, typer.Option(help="Training seed (integer).")] = 0,
) -> None:
    """Simulate dogs, fit and evaluate INS, MB-DDR, DL1 and DL2, and write a report.

    No arguments and no network needed; a few minutes on 2 CPU cores.
    """
    from dogdr.reproduce import ReproduceConfig, run

    config = ReproduceConfig(dataset="sim", out=out, preset="quick", epochs=epochs, seed=seed,
                             sim_count=count, sim_duration_s=duration_s)
    result = run(config)
    console.print((out / "results.md").read_text(encoding="utf-8"), markup=False)
    console.print(f"report: {(out / 'report.html').resolve()} "
                  f"({result.timing_s['total_s']:.0f} s)", markup=False)


@app.command()
@_data_errors_exit
def reproduce(
    dataset: Annotated[
        Literal["dogmotion", "grandtour"], typer.Option(help="Which paper protocol.")
    ] = "dogmotion",
    data: Annotated[Path | None, typer.Option(help="The dataset folder.")] = None,
    out: Annotated[Path, typer.Option(help="Report folder (a rerun resumes it).")] = Path(
        "dogdr-reproduce"
    ),
    mapping: Annotated[
        Path | None, typer.Option(help="Paper number -> recording CSV (grandtour needs it).")
    ] = None,
    preset: Annotated[
        Literal["fast", "paper"], typer.Option(help="DL training: fast (CPU) or paper (GPU).")
    ] = "fast",
    quick: Annotated[bool, typer.Option(help="A quick run: the fast preset, 8 epochs.")] = False,
    resplits: Annotated[
        int, typer.Option(min=0, help="Random train/test re-splits for the ablation.")
    ] = 0,
    methods: Annotated[str, typer.Option(help="Comma-separated methods.")] = "ins,mb,dl1,dl2",
    seed: Annotated[int, typer.Option(help="Training seed; re-split k uses seed + k.")] = 0,
    epochs: Annotated[int | None, typer.Option(min=1, help="Override the epochs.")] = None,
    with_extras: Annotated[
        bool, typer.Option(help="Also train on the dataset's extra recordings (traj2, traj5).")
    ] = False,
) -> None:
    """Run the paper's protocol with every method and write the report (Markdown + HTML)."""
    from dogdr.reproduce import ReproduceConfig, run

    config = ReproduceConfig(
        dataset=dataset, out=out, data=data, mapping=mapping,
        preset="quick" if quick else preset, methods=tuple(_names(methods)), seed=seed,
        resplits=resplits, epochs=epochs, with_extras=with_extras,
    )
    result = run(config)
    console.print((out / "results.md").read_text(encoding="utf-8"), markup=False)
    console.print(f"report: {(out / 'report.html').resolve()} "
                  f"({result.timing_s['total_s']:.0f} s)", markup=False)


@app.command("mapping-template")
@_data_errors_exit
def mapping_template(
    out: Annotated[Path, typer.Argument(help="CSV file to write.")],
    protocol_name: Annotated[
        Literal["dogmotion", "grandtour"], typer.Option("--protocol", help="Which protocol.")
    ] = "grandtour",
) -> None:
    """Write a paper-trajectory -> recording-name mapping file to fill in."""
    from dogdr.protocol import PROTOCOLS, write_mapping_template

    write_mapping_template(out, PROTOCOLS[protocol_name])
    console.print(f"wrote {out}")


def main() -> None:
    app()


if __name__ == "__main__":
    main()
