"""MB-DDR: each stage on hand-made signals, the whole method on the simulator, bad input."""

from __future__ import annotations

import logging
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from dogdr import DataError, ImuData, Recording
from dogdr.io.ddr import DdrOptions, read_ddr_recording, write_ddr_recording
from dogdr.methods import create, names
from dogdr.methods.mb import (
    MbEstimator,
    MbSettings,
    integrate_steps,
    moving_average,
    peak_indices,
    step_intervals,
    weinberg_d,
)
from dogdr.metrics import evaluate_track
from dogdr.sim import SensorErrors, default_config, simulate


def test_registered_by_name() -> None:
    assert {"ins", "mb"} <= set(names())
    assert isinstance(create("mb"), MbEstimator)
    with pytest.raises(DataError, match="unknown method"):
        create("nope")


def test_moving_average_is_centred() -> None:
    signal = np.zeros(11)
    signal[5] = 3.0
    np.testing.assert_allclose(moving_average(signal, 3)[4:7], [1.0, 1.0, 1.0])
    assert moving_average(signal, 3).sum() == pytest.approx(3.0)


def test_peaks_follow_the_threshold_and_the_minimum_period() -> None:
    rate = 125.0
    t = np.arange(1250) / rate
    pulses = np.maximum(np.sin(2 * np.pi * 2.0 * t), 0.0) ** 8  # 2 steps a second, 20 in all
    magnitude = 9.8 + 6.0 * pulses
    assert magnitude.max() - magnitude.mean() > 1.5 * magnitude.std()
    peaks = peak_indices(magnitude, MbSettings(), rate)
    assert len(peaks) == 20
    np.testing.assert_allclose(np.diff(t[peaks]), 0.5, atol=1.01 / rate)  # peaks on the grid
    slow = replace(MbSettings(), min_step_period_s=0.9)  # suppresses every other step
    assert len(peak_indices(magnitude, slow, rate)) == 10
    fixed = replace(MbSettings(), fixed_height_mps2=16.0)  # above the 15.8 peaks
    assert len(peak_indices(magnitude, fixed, rate)) == 0


def test_weinberg_intervals_and_d_by_hand() -> None:
    peaks = np.array([2, 6, 12])
    starts, stops = step_intervals(peaks, 15)
    np.testing.assert_array_equal(starts, [0, 4, 9])
    np.testing.assert_array_equal(stops, [4, 9, 15])
    smoothed = np.array([9, 9, 25, 9, 9, 9, 10, 10, 10, 26, 10, 10, 11, 11, 11], dtype=float)
    d = weinberg_d(smoothed, starts, stops)
    # [0, 4): 9 9 25 9 → 16; [4, 9): 9 9 10 10 10 → 1; [9, 15): 26 10 10 11 11 11 → 16
    np.testing.assert_allclose(d, [2.0, 1.0, 2.0])


def test_integrate_steps_by_hand() -> None:
    positions = integrate_steps(np.array([1.0, 2.0]), np.array([0.0, np.pi / 2]))
    np.testing.assert_allclose(positions, [[0, 0], [1, 0], [1, 2]], atol=1e-12)


def test_presets() -> None:
    authors = MbSettings.authors()
    assert (authors.fixed_height_mps2, authors.smoothing_window_samples) == (10.5, 10)
    assert authors.heading == "gyro_z" and authors.weinberg_k == 0.25
    assert round(authors.min_step_period_s * 125) == 5
    assert MbSettings.paper() == MbSettings()
    assert MbSettings().threshold_sigma == 1.5


@pytest.fixture(scope="module")
def sim_pair() -> tuple[Recording, Recording]:
    config = default_config("dog", duration_s=120.0)
    return simulate(config, seed=31), simulate(config, seed=32)


def test_fit_calibrates_k_on_length(sim_pair: tuple[Recording, Recording]) -> None:
    calibration, test = sim_pair
    estimator = MbEstimator().fit([calibration])
    assert estimator.settings.weinberg_k != MbSettings().weinberg_k
    own = evaluate_track(estimator.estimate(calibration), calibration.ground_truth)
    assert own.ade_pct < 5.0  # least squares on one recording's length: nearly exact
    other = evaluate_track(estimator.estimate(test), test.ground_truth, alignment="fit")
    # measured: ADE 26 %, PRMSE 12 %. A 1.5 σ threshold misses the small walking bounces
    # of a recording that also gallops, so the simulator's lengths come out short.
    assert other.ade_pct < 35.0
    assert other.prmse_pct < 20.0


@pytest.mark.parametrize("source", ["madgwick", "gyro_z", "imufusion"])
def test_heading_sources_all_track_the_simulator(
    sim_pair: tuple[Recording, Recording], source: str
) -> None:
    if source == "imufusion":
        pytest.importorskip("imufusion")
    calibration, test = sim_pair
    settings = replace(MbSettings(), heading=source)  # type: ignore[arg-type]
    estimator = MbEstimator(settings).fit([calibration])
    metrics = evaluate_track(estimator.estimate(test), test.ground_truth, alignment="fit")
    assert metrics.prmse_pct < 20.0


def test_no_steps_stays_at_the_start(caplog: pytest.LogCaptureFixture) -> None:
    n = 1000
    rng = np.random.default_rng(1)
    imu = ImuData(t_s=np.arange(n) / 125.0, acc_mps2=np.tile([0, 0, 9.8], (n, 1)),
                  gyr_rps=rng.normal(0, 1e-4, (n, 3)), source="still.csv")
    fixed = replace(MbSettings(), fixed_height_mps2=11.0)
    with caplog.at_level(logging.WARNING, logger="dogdr"):
        track = MbEstimator(fixed).estimate(Recording(name="still", imu=imu, ground_truth=None))
    assert "no steps detected" in caplog.text
    np.testing.assert_array_equal(track.pos_m, 0.0)
    assert track.t_s[-1] == pytest.approx(imu.t_s[-1])


def test_recording_shorter_than_the_calibration_window() -> None:
    imu = ImuData(t_s=np.arange(100) / 125.0, acc_mps2=np.tile([0, 0, 9.8], (100, 1)),
                  gyr_rps=np.zeros((100, 3)), source="short.csv")
    with pytest.raises(DataError, match="calibration window"):
        MbEstimator().estimate(Recording(name="short", imu=imu, ground_truth=None))


def test_gyro_saturation_is_warned(caplog: pytest.LogCaptureFixture) -> None:
    errors = replace(SensorErrors.paper(), gyr_range_rps=2.0)
    rec = simulate(default_config("dog", duration_s=30.0, sensor_errors=errors), seed=3)
    with caplog.at_level(logging.WARNING, logger="dogdr"):
        MbEstimator().estimate(rec)
    assert "saturated" in caplog.text
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="dogdr"):
        MbEstimator().estimate(simulate(default_config("dog", duration_s=30.0), seed=3))
    assert "saturated" not in caplog.text


def _with_nan_burst(tmp_path: Path) -> Path:
    rec = simulate(default_config("dog", duration_s=40.0), seed=6)
    folder = write_ddr_recording(rec, tmp_path / "traj1")
    lines = (folder / "imu_converted.csv").read_text().splitlines()
    for index in range(2001, 2041):  # a 0.3 s burst of NaN, like a logger glitch
        cells = lines[index].split(",")
        lines[index] = ",".join(["nan"] * 6 + cells[6:])
    (folder / "imu_converted.csv").write_text("\n".join(lines) + "\n")
    return folder


def test_nan_burst_is_an_error_by_default(tmp_path: Path) -> None:
    with pytest.raises(DataError, match="non-finite") as info:
        read_ddr_recording(_with_nan_burst(tmp_path))
    assert info.value.line == 2002 and info.value.field == "acc_x"


def test_nan_burst_dropped_on_request_and_bridged(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    with caplog.at_level(logging.WARNING, logger="dogdr"):
        rec = read_ddr_recording(_with_nan_burst(tmp_path), DdrOptions(drop_nonfinite_rows=True))
    assert "dropped 40 rows holding NaN or inf, the first at line 2002" in caplog.text
    assert rec.imu is not None and rec.imu.n_samples == 5000 - 40
    assert np.max(np.diff(rec.imu.t_s)) == pytest.approx(41 / 125.0, abs=1e-5)
    track = MbEstimator().estimate(rec)
    assert np.isfinite(track.pos_m).all() and track.n_samples > 10


def test_fit_without_recordings_keeps_the_preset_k() -> None:
    assert MbEstimator().fit([]).settings.weinberg_k == 0.25
    authors = create("mb-authors")
    assert authors.name == "mb-authors"
    assert isinstance(authors, MbEstimator) and authors.settings.fixed_height_mps2 == 10.5
