"""Windows and labels: hand-made tracks with known speed, course and turn rate."""

from __future__ import annotations

import numpy as np
import pytest

from dogdr import ImuData, Track
from dogdr.nn.windows import (
    Normalisation,
    WindowConfig,
    circular_moving_mean,
    cut_windows,
    make_windows,
    window_starts,
    wrap_rad,
)

RATE = 125.0
CONFIG = WindowConfig().resolved(RATE)


def still_imu(seconds: float) -> ImuData:
    n = int(seconds * RATE)
    k = np.arange(n, dtype=float)
    acc = np.column_stack([np.sin(k), np.cos(k), 9.8 + 0 * k])
    return ImuData(t_s=k / RATE, acc_mps2=acc, gyr_rps=np.column_stack([k, -k, 2 * k]) * 1e-3)


def test_starts_and_windows() -> None:
    np.testing.assert_array_equal(window_starts(10, 4, 3), [0, 3, 6])
    assert len(window_starts(3, 4, 1)) == 0
    channels = np.arange(20, dtype=np.float32).reshape(10, 2)
    windows = cut_windows(channels, np.array([0, 3]), 4)
    assert windows.shape == (2, 2, 4)
    np.testing.assert_array_equal(windows[1, 0], [6, 8, 10, 12])


def test_straight_line_labels() -> None:
    imu = still_imu(20.0)
    t = np.arange(0.0, 21.0)
    speed, course = 1.5, np.deg2rad(30.0)
    unit = np.column_stack([np.cos(course), np.sin(course)])
    truth = Track(t_s=t, pos_m=unit * speed * t[:, None])
    w = make_windows(imu, np.zeros(imu.n_samples), truth, CONFIG, stride=125)
    assert w.n == 20 and w.x.shape == (20, 6, 125) and w.x.dtype == np.float32
    np.testing.assert_allclose(w.speed_mps, speed, rtol=1e-9)
    np.testing.assert_allclose(w.course_rad, course, atol=1e-9)
    assert w.moving.all() and w.labelled.all()
    assert np.isnan(w.dpsi_rad[0]) and not w.turning[0]  # no window before the first
    np.testing.assert_allclose(w.dpsi_rad[1:], 0.0, atol=1e-9)
    assert w.x_boundary.shape == w.x.shape
    # window 1 starts at sample 125; its boundary window at 125 − 62 = 63
    expected = np.concatenate([w.x[0][:, 63:], w.x[1][:, :63]], axis=1)
    np.testing.assert_array_equal(w.x_boundary[1], expected)
    # ψ_m = 0 everywhere: the relative direction is the course minus its moving mean → 0
    np.testing.assert_allclose(w.direction_rel, np.tile([1.0, 0.0], (20, 1)), atol=1e-9)


def test_circle_heading_increment_and_window_integration() -> None:
    imu = still_imu(30.0)
    omega, radius = 0.2, 5.0  # rad/s, m: speed 1 m/s
    t = np.arange(0.0, 31.0, 0.1)
    pos = radius * np.column_stack([np.sin(omega * t), 1.0 - np.cos(omega * t)])
    truth = Track(t_s=t, pos_m=pos)
    w = make_windows(imu, np.zeros(imu.n_samples), truth, CONFIG, stride=125)
    np.testing.assert_allclose(w.dpsi_rad[1:], omega * 1.0, rtol=1e-3)  # chord to chord
    chord = 2 * radius * np.sin(omega / 2) / 1.0
    np.testing.assert_allclose(w.speed_mps, chord, rtol=1e-3)  # chord of the arc over 1 s
    from dogdr.methods.dl import window_track

    track = window_track(imu, w, w.speed_mps, w.course_rad, "labels")
    at_ends = np.column_stack([np.interp(track.t_s, t, pos[:, i]) for i in range(2)])
    np.testing.assert_allclose(track.pos_m, at_ends, atol=1e-6)  # exact up to interpolation


def test_stationary_windows_keep_speed_but_no_direction() -> None:
    imu = still_imu(10.0)
    t = np.arange(0.0, 11.0)
    pos = np.zeros((11, 2))
    pos[6:, 0] = np.arange(1, 6) * 1.0  # still for 5 s, then 1 m/s north
    w = make_windows(imu, np.zeros(imu.n_samples), Track(t_s=t, pos_m=pos), CONFIG, 125)
    assert w.labelled.all()
    np.testing.assert_allclose(w.speed_mps[:5], 0.0, atol=1e-12)
    assert not w.moving[:5].any() and w.moving[7:].all()
    assert np.isnan(w.direction_rel[:5]).all() and np.isnan(w.dpsi_rad[:5]).all()


def test_windows_outside_the_truth_have_no_labels() -> None:
    imu = still_imu(10.0)
    truth = Track(t_s=np.arange(3.0, 8.0), pos_m=np.zeros((5, 2)))
    w = make_windows(imu, np.zeros(imu.n_samples), truth, CONFIG, 125)
    np.testing.assert_array_equal(np.flatnonzero(w.labelled), [3, 4, 5, 6])
    assert np.isnan(w.speed_mps[~w.labelled]).all()


def test_relative_direction_removes_offset_and_drift_of_the_ahrs_heading() -> None:
    imu = still_imu(60.0)
    t = np.arange(0.0, 61.0)
    course = 0.3
    truth = Track(t_s=t, pos_m=np.column_stack([np.cos(course), np.sin(course)]) * t[:, None])
    psi_m = 1.0 + 0.01 * imu.t_s  # offset 1 rad, drift 0.01 rad/s
    config = WindowConfig(heading_error_window_s=10.0).resolved(RATE)
    w = make_windows(imu, psi_m, truth, config, 125)
    rel = np.arctan2(w.direction_rel[:, 1], w.direction_rel[:, 0])
    inner = slice(6, -6)  # a full averaging span on both sides
    np.testing.assert_allclose(rel[inner], 0.0, atol=1e-3)


def test_wrap_and_circular_mean() -> None:
    np.testing.assert_allclose(wrap_rad(np.array([np.pi + 0.1, -np.pi - 0.1])), [-np.pi + 0.1,
                                                                                 np.pi - 0.1])
    angles = np.array([np.pi - 0.1, -np.pi + 0.1])
    assert abs(abs(circular_moving_mean(angles, np.array([0.0, 1.0]), 10.0)[0]) - np.pi) < 1e-9


def test_normalisation() -> None:
    rng = np.random.default_rng(0)
    x = (rng.normal(size=(50, 6, 20)) * np.arange(1, 7)[None, :, None] + 3).astype(np.float32)
    norm = Normalisation.fit(x)
    z = norm.apply(x)
    np.testing.assert_allclose(z.mean(axis=(0, 2)), 0.0, atol=1e-5)
    np.testing.assert_allclose(z.std(axis=(0, 2)), 1.0, atol=1e-4)
    again = Normalisation.from_json(norm.to_json())
    np.testing.assert_array_equal(again.mean, norm.mean)
    with pytest.raises(ValueError):
        Normalisation.from_json({"mean": [0.0] * 5, "std": [1.0] * 5})


def test_default_window_is_one_second_at_any_rate() -> None:
    assert WindowConfig().resolved(125.0).length == 125
    assert WindowConfig().resolved(100.0).length == 100
    assert WindowConfig().resolved(400.0).stride == 80
    assert WindowConfig(window_samples=64, train_stride_samples=8).resolved(100.0).length == 64
    with pytest.raises(ValueError):
        _ = WindowConfig().length
