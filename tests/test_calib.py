"""Stationary calibration on simulated recordings with known biases and attitude."""

from __future__ import annotations

import logging

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from dogdr import DataError, ImuData
from dogdr.calib import (
    CalibrationSettings,
    calibrate,
    is_stationary,
    observable_acc_bias_mps2,
    roll_pitch_from_gravity,
)
from dogdr.sim import SensorErrors, default_config, simulate_with_truth


def test_still_start_recovers_bias_and_attitude() -> None:
    result = simulate_with_truth(default_config("dog", duration_s=20.0), seed=5)
    imu, truth = result.recording.imu, result.truth
    assert imu is not None
    cal = calibrate(imu)
    assert cal.start_is_stationary and cal.bias_source == "start"
    assert cal.bias_window == (0, 250)
    # white noise 0.004 °/s/√Hz averaged over 2 s: σ ≈ 5e-5 rad/s; random walk adds less
    np.testing.assert_allclose(cal.gyr_bias_rps, truth.gyr_bias_rps[:250].mean(axis=0), atol=3e-4)
    q = truth.quat_ns_wxyz[0]
    true_euler = Rotation.from_quat([q[1], q[2], q[3], q[0]]).as_euler("ZYX")
    # the accelerometer's horizontal bias (40 mg) tilts the estimate by up to ~2.3°
    assert abs(np.angle(np.exp(1j * (cal.roll_rad - true_euler[2])))) < np.deg2rad(5)
    assert abs(cal.pitch_rad - true_euler[1]) < np.deg2rad(5)
    up = cal.mean_specific_force_mps2 / np.linalg.norm(cal.mean_specific_force_mps2)
    true_bias_along_up = float(truth.acc_bias_mps2[:250].mean(axis=0) @ up)
    assert float(cal.acc_bias_mps2 @ up) == pytest.approx(true_bias_along_up, abs=0.02)


def test_noise_free_attitude_is_exact() -> None:
    config = default_config("robot", duration_s=10.0, sensor_errors=SensorErrors.noise_free())
    result = simulate_with_truth(config, seed=2)
    assert result.recording.imu is not None
    cal = calibrate(result.recording.imu)
    q = result.truth.quat_ns_wxyz[0]
    truth_rot = Rotation.from_quat([q[1], q[2], q[3], q[0]])
    est = cal.quat_ns_wxyz
    est_rot = Rotation.from_quat([est[1], est[2], est[3], est[0]])
    # same gravity direction: the tilt error is zero, only yaw differs
    down = np.array([0.0, 0.0, 1.0])
    np.testing.assert_allclose(est_rot.inv().apply(down), truth_rot.inv().apply(down), atol=1e-9)
    np.testing.assert_allclose(cal.gyr_bias_rps, 0.0, atol=1e-12)


def test_roll_pitch_hand_case() -> None:
    g = 9.81
    roll, pitch = np.deg2rad(10.0), np.deg2rad(-20.0)
    f = g * np.array([np.sin(pitch), -np.sin(roll) * np.cos(pitch), -np.cos(roll) * np.cos(pitch)])
    assert roll_pitch_from_gravity(f) == pytest.approx((roll, pitch))
    bias = observable_acc_bias_mps2(np.array([0.0, 0.0, 10.0]), 9.8)
    np.testing.assert_allclose(bias, [0.0, 0.0, 0.2])


def test_moving_start_falls_back_to_a_quiet_window(caplog: pytest.LogCaptureFixture) -> None:
    config = default_config("dog", duration_s=60.0, stationary_start_s=0.0)
    imu = simulate_with_truth(config, seed=9).recording.imu
    assert imu is not None
    still = np.ones(imu.n_samples, dtype=bool)
    still[:250] = False  # keep only the motion at the start; add a still window later
    acc, gyr = imu.acc_mps2.copy(), imu.gyr_rps.copy()
    acc[3000:3300] = acc[0] * 0 + [0.0, 0.0, 9.81]
    gyr[3000:3300] = [0.01, -0.02, 0.03]
    moved = ImuData(t_s=imu.t_s, acc_mps2=acc, gyr_rps=gyr, source="walk.csv")
    assert not is_stationary(moved)
    with caplog.at_level(logging.WARNING, logger="dogdr"):
        cal = calibrate(moved)
    assert cal.bias_source == "quietest" and 3000 <= cal.bias_window[0] <= 3050
    np.testing.assert_allclose(cal.gyr_bias_rps, [0.01, -0.02, 0.03], atol=1e-12)
    assert "not still" in caplog.text and "walk.csv" in caplog.text


def test_moving_throughout_gives_zero_bias(caplog: pytest.LogCaptureFixture) -> None:
    rng = np.random.default_rng(0)
    n = 2000
    acc = rng.normal(0.0, 3.0, (n, 3)) + np.array([0.0, 0.0, 9.8])
    # a spinning dog: the mean rate is not a bias
    gyr = rng.normal(0.0, 2.0, (n, 3)) + np.array([0.0, 0.0, 1.0])
    imu = ImuData(t_s=np.arange(n) / 125.0, acc_mps2=acc, gyr_rps=gyr, source="run.csv")
    with caplog.at_level(logging.WARNING, logger="dogdr"):
        cal = calibrate(imu)
    assert cal.bias_source == "zero"
    np.testing.assert_array_equal(cal.gyr_bias_rps, 0.0)
    assert "no still window" in caplog.text


def test_window_in_seconds_or_samples() -> None:
    imu = ImuData(t_s=np.arange(1000) / 100.0, acc_mps2=np.tile([0, 0, 9.8], (1000, 1)),
                  gyr_rps=np.zeros((1000, 3)))
    assert calibrate(imu).bias_window == (0, 200)  # 2 s at 100 Hz
    assert calibrate(imu, CalibrationSettings(window_samples=250)).bias_window == (0, 250)
    assert calibrate(imu, CalibrationSettings(window_s=0.5)).bias_window == (0, 50)


def test_recording_shorter_than_the_window() -> None:
    imu = ImuData(t_s=np.arange(100) / 125.0, acc_mps2=np.tile([0, 0, 9.8], (100, 1)),
                  gyr_rps=np.zeros((100, 3)), source="short.csv")
    with pytest.raises(DataError, match="shorter than the 250-sample calibration window") as info:
        calibrate(imu)
    assert info.value.source == "short.csv"
