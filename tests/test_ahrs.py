"""Madgwick: agreement with the ahrs package, streaming = batch, headings on the simulator."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from dogdr.ahrs import Madgwick, MadgwickSettings, heading_ned_rad, madgwick, ned_to_up_quat
from dogdr.calib import calibrate
from dogdr.heading import heading
from dogdr.sim import SensorErrors, default_config, simulate_with_truth


@pytest.fixture(scope="module")
def walk() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """10 000 samples (80 s at 125 Hz) of a simulated dog with the paper's noise."""
    imu = simulate_with_truth(default_config("dog", duration_s=80.0), seed=4).recording.imu
    assert imu is not None and imu.n_samples == 10_000
    return imu.t_s, imu.gyr_rps, imu.acc_mps2


def test_matches_the_ahrs_package(walk: tuple[np.ndarray, np.ndarray, np.ndarray]) -> None:
    ahrs_filters = pytest.importorskip("ahrs.filters")
    t, gyr, acc = walk
    assert np.all(np.linalg.norm(gyr, axis=1) > 0)  # ahrs skips samples with ω = 0
    q0 = np.array([0.1, 0.98, -0.1, 0.05])
    q0 /= np.linalg.norm(q0)
    for beta in (0.033, 0.3):
        reference = ahrs_filters.Madgwick(gyr=gyr, acc=acc, frequency=125.0, gain=beta, q0=q0).Q
        ours = madgwick(t, gyr, acc, q0, beta)
        assert np.max(np.abs(ours - reference)) < 1e-6


def test_streaming_equals_batch(walk: tuple[np.ndarray, np.ndarray, np.ndarray]) -> None:
    t, gyr, acc = walk
    q0 = np.array([0.0, 1.0, 0.0, 0.0])
    batch = madgwick(t[:2000], gyr[:2000], acc[:2000], q0)
    stream = Madgwick(MadgwickSettings(), q0)
    rows = [stream.quaternion_wxyz]
    for k in range(1, 2000):
        rows.append(stream.update(gyr[k], acc[k], t[k] - t[k - 1]))
    np.testing.assert_array_equal(np.array(rows), batch)
    assert stream.heading_rad == pytest.approx(float(heading_ned_rad(batch[-1:])[0]))


def test_level_left_turn_lowers_the_ned_heading() -> None:
    n = 500
    t = np.arange(n) / 125.0
    gyr = np.tile([0.0, 0.0, 0.5], (n, 1))  # sensor z up: +z rate is a left (CCW) turn
    acc = np.tile([0.0, 0.0, 9.81], (n, 1))
    q = madgwick(t, gyr, acc, np.array([1.0, 0.0, 0.0, 0.0]))
    psi = np.unwrap(heading_ned_rad(q))
    assert psi[-1] == pytest.approx(-0.5 * t[-1], rel=1e-3)


def test_ned_to_up_quat_flips_the_vertical() -> None:
    q_ns = Rotation.from_euler("ZYX", [0.3, 0.1, -0.2]).as_quat()  # x, y, z, w
    q_up = ned_to_up_quat(np.array([q_ns[3], *q_ns[:3]]))
    up = Rotation.from_quat([*q_up[1:], q_up[0]])
    ned = Rotation.from_quat(q_ns)
    v = np.array([0.3, -0.4, 0.8])
    np.testing.assert_allclose(up.apply(v), ned.apply(v) * [1.0, -1.0, -1.0], atol=1e-12)
    assert float(heading_ned_rad(q_up[None, :])[0]) == pytest.approx(0.3)


def sensor_heading_truth(quat_ns_wxyz: np.ndarray) -> np.ndarray:
    """Heading of the sensor's x axis in NED from the true orientation."""
    rot = Rotation.from_quat(np.column_stack([quat_ns_wxyz[:, 1:], quat_ns_wxyz[:, :1]]))
    x_axis = rot.apply([1.0, 0.0, 0.0])
    return np.unwrap(np.arctan2(x_axis[:, 1], x_axis[:, 0]))


@pytest.mark.parametrize(
    ("errors", "bound_deg"), [(SensorErrors.noise_free(), 2.0), (SensorErrors.paper(), 10.0)]
)
def test_heading_error_is_bounded_on_the_simulator(errors: SensorErrors, bound_deg: float) -> None:
    config = default_config("dog", duration_s=60.0, sensor_errors=errors)
    result = simulate_with_truth(config, seed=8)
    imu = result.recording.imu
    assert imu is not None
    cal = calibrate(imu)
    psi = heading(cal.corrected(imu), cal, "madgwick")
    truth = sensor_heading_truth(result.truth.quat_ns_wxyz)
    error = np.rad2deg(np.angle(np.exp(1j * ((psi - psi[0]) - (truth - truth[0])))))
    moving = result.truth.speed_mps > 0.2
    assert np.max(np.abs(error[moving])) < bound_deg


def test_heading_pass_equals_unwrapped_quaternion_heading(
    walk: tuple[np.ndarray, np.ndarray, np.ndarray],
) -> None:
    from dogdr.ahrs import madgwick_heading_rad

    t, gyr, acc = walk
    q0 = np.array([0.0, 1.0, 0.0, 0.0])
    expected = heading_ned_rad(madgwick(t, gyr, acc, q0))
    np.testing.assert_allclose(madgwick_heading_rad(t, gyr, acc, q0), expected, atol=1e-12)
    at = np.array([0, 0, 17, 500, 9999])
    np.testing.assert_allclose(madgwick_heading_rad(t, gyr, acc, q0, at=at), expected[at],
                               atol=1e-12)
