"""Physics and contract checks of the simulator dogdr.sim."""

from __future__ import annotations

import dataclasses
import itertools
import json
import math
from functools import cache

import numpy as np
import pytest
from numpy.typing import NDArray
from scipy.signal import welch
from scipy.spatial.transform import Rotation

from dogdr.data import ImuData
from dogdr.geo import lla_to_ned_m
from dogdr.sim import (
    G0_MPS2,
    SensorErrors,
    SimConfig,
    SimResult,
    default_config,
    gnss_lla,
    simulate,
    simulate_dataset,
    simulate_with_truth,
)
from dogdr.sim import jet as jt
from dogdr.sim.body import bounce_coefficients
from dogdr.sim.config import Subject
from dogdr.sim.gnss import gnss_noise_m
from dogdr.sim.path import StepProfile

FloatArray = NDArray[np.float64]
SUBJECTS: tuple[Subject, ...] = ("dog", "robot")


@cache
def _noise_free(subject: Subject, duration_s: float = 60.0, seed: int = 3) -> SimResult:
    config = default_config(
        subject, duration_s=duration_s, sensor_errors=SensorErrors.noise_free()
    )
    return simulate_with_truth(config, seed)


@cache
def _paper(subject: Subject, duration_s: float = 60.0, seed: int = 3) -> SimResult:
    return simulate_with_truth(default_config(subject, duration_s=duration_s), seed)


def _imu(result: SimResult) -> ImuData:
    assert result.recording.imu is not None
    return result.recording.imu


def _dt_s(result: SimResult) -> float:
    return float(result.truth.t_s[1] - result.truth.t_s[0])


def _rotation(quat_wxyz: FloatArray) -> Rotation:
    return Rotation.from_quat(np.roll(quat_wxyz, -1, axis=-1))


def _cumtrapz(values: FloatArray, dt_s: float) -> FloatArray:
    steps = 0.5 * dt_s * (values[1:] + values[:-1])
    return np.vstack([np.zeros((1, values.shape[1])), np.cumsum(steps, axis=0)])


def _integrate_gyro(quat0_wxyz: FloatArray, gyr_rps: FloatArray, dt_s: float) -> FloatArray:
    """R_{k+1} = R_k exp([ω̄ Δt]×), ω̄ the mean of the two samples; rotation matrices (N,3,3)."""
    steps = Rotation.from_rotvec(0.5 * (gyr_rps[1:] + gyr_rps[:-1]) * dt_s).as_matrix()
    out = np.empty((len(gyr_rps), 3, 3))
    out[0] = _rotation(quat0_wxyz).as_matrix()
    for k, step in enumerate(steps):
        out[k + 1] = out[k] @ step
    return out


def _max_angle_error_deg(result: SimResult) -> float:
    truth = result.truth
    estimate = _integrate_gyro(truth.quat_ns_wxyz[0], _imu(result).gyr_rps, _dt_s(result))
    true = _rotation(truth.quat_ns_wxyz).as_matrix()
    error = Rotation.from_matrix(np.einsum("nji,njk->nik", true, estimate)).magnitude()
    return float(np.degrees(error.max()))


# 1. strapdown with the true attitude ------------------------------------------------------
@pytest.mark.parametrize("subject", SUBJECTS)
def test_strapdown_of_clean_specific_force_reproduces_path(subject: Subject) -> None:
    result = _noise_free(subject)
    truth, imu, dt_s = result.truth, _imu(result), _dt_s(result)
    acc_ned = _rotation(truth.quat_ns_wxyz).apply(imu.acc_mps2) + np.array([0, 0, G0_MPS2])
    np.testing.assert_allclose(acc_ned, truth.acc_ned_mps2, atol=1e-9)
    pos = _cumtrapz(_cumtrapz(acc_ned, dt_s), dt_s)
    horizontal_error_m = np.linalg.norm(pos[:, :2] - truth.pos_ned_m[:, :2], axis=1).max()
    assert horizontal_error_m < 0.05  # measured: ≈ 4e-4 m (dog), 1e-4 m (robot) over 60 s
    assert result.recording.ground_truth is not None
    assert result.recording.ground_truth.path_length_m > 20.0  # it did move


def test_velocity_is_derivative_of_position() -> None:
    truth = _noise_free("dog").truth
    dt_s = float(truth.t_s[1] - truth.t_s[0])
    central = (truth.pos_ned_m[2:] - truth.pos_ned_m[:-2]) / (2 * dt_s)
    np.testing.assert_allclose(central, truth.vel_ned_mps[1:-1], atol=0.02)


# 2. gyro integration ----------------------------------------------------------------------
@pytest.mark.parametrize("subject", SUBJECTS)
def test_gyro_integration_reproduces_orientation(subject: Subject) -> None:
    error_deg = _max_angle_error_deg(_noise_free(subject))
    assert error_deg < 0.5  # measured over 60 s: ≈ 0.21° (dog, 125 Hz), 0.004° (robot)


def test_gyro_integration_error_is_second_order() -> None:
    """Halving Δt divides the integration error by ~4: the gyro is the exact rate."""
    coarse = _max_angle_error_deg(_noise_free("dog"))
    config = default_config(
        "dog", duration_s=60.0, imu_rate_hz=250.0, sensor_errors=SensorErrors.noise_free()
    )
    fine = _max_angle_error_deg(simulate_with_truth(config, 3))
    assert fine < 0.35 * coarse


# 3. rest ----------------------------------------------------------------------------------
@pytest.mark.parametrize("subject", SUBJECTS)
def test_rest_reads_gravity(subject: Subject) -> None:
    result = _noise_free(subject)
    truth = result.truth
    rest = truth.t_s < 2.0
    magnitude = np.linalg.norm(_imu(result).acc_mps2[rest], axis=1)
    np.testing.assert_allclose(magnitude, G0_MPS2, rtol=1e-6)
    # nominal mount: sensor z up, so z reads ≈ +g
    assert (truth.acc_clean_mps2[rest, 2] > 0.98 * G0_MPS2).all()


@pytest.mark.parametrize("subject", SUBJECTS)
def test_noisy_rest_mean_is_within_bias_bounds(subject: Subject) -> None:
    result = _paper(subject)
    truth, imu = result.truth, result.recording.imu
    assert imu is not None
    errors = SensorErrors.paper()
    rest = truth.t_s < 2.0
    n = int(rest.sum())
    rate = result.recording.nominal_rate_hz
    assert rate is not None
    for reading, clean, bias, bias_sigma, density in (
        (imu.acc_mps2, truth.acc_clean_mps2, truth.acc_bias_mps2,
         errors.acc_bias_mps2, errors.acc_noise_density_mps2_rthz),
        (imu.gyr_rps, truth.gyr_clean_rps, truth.gyr_bias_rps,
         errors.gyr_bias_rps, errors.gyr_noise_density_rps_rthz),
    ):
        offset = reading[rest].mean(axis=0) - clean[rest].mean(axis=0)
        noise_sigma = density * math.sqrt(rate) / math.sqrt(n)
        assert (np.abs(offset) < 4.0 * bias_sigma + 5.0 * noise_sigma).all()
        np.testing.assert_allclose(offset, bias[rest].mean(axis=0), atol=5.0 * noise_sigma)


# 4. noise densities -----------------------------------------------------------------------
def _density_estimate(residual: FloatArray, rate_hz: float) -> float:
    """sqrt(PSD / 2) averaged over frequency and axes (one-sided PSD of white noise = 2 N²)."""
    _, psd = welch(residual, fs=rate_hz, nperseg=256, axis=0)
    return float(np.sqrt(psd[1:-1].mean() / 2.0))


@pytest.mark.parametrize("subject", SUBJECTS)
def test_noise_density_matches_configuration(subject: Subject) -> None:
    errors = dataclasses.replace(
        SensorErrors.paper(), gyr_bias_rw_rps_rts=0.0, acc_bias_rw_mps2_rts=0.0
    )
    config = default_config(subject, duration_s=60.0, sensor_errors=errors)
    result = simulate_with_truth(config, 5)
    truth, imu = result.truth, result.recording.imu
    assert imu is not None
    gyr_residual = imu.gyr_rps - truth.gyr_clean_rps - truth.gyr_bias_rps
    acc_residual = imu.acc_mps2 - truth.acc_clean_mps2 - truth.acc_bias_mps2
    gyr_density = _density_estimate(gyr_residual, config.imu_rate_hz)
    acc_density = _density_estimate(acc_residual, config.imu_rate_hz)
    assert gyr_density == pytest.approx(errors.gyr_noise_density_rps_rthz, rel=0.10)
    assert acc_density == pytest.approx(errors.acc_noise_density_mps2_rthz, rel=0.10)
    # with the random walk off the bias is the constant turn-on bias
    assert np.ptp(truth.gyr_bias_rps, axis=0).max() == 0.0


def test_bias_random_walk_increments() -> None:
    truth = _paper("dog").truth
    errors = SensorErrors.paper()
    dt_s = float(truth.t_s[1])
    for bias, rw in ((truth.gyr_bias_rps, errors.gyr_bias_rw_rps_rts),
                     (truth.acc_bias_mps2, errors.acc_bias_rw_mps2_rts)):
        step_sigma = np.diff(bias, axis=0).std()
        assert step_sigma == pytest.approx(rw * math.sqrt(dt_s), rel=0.05)


def test_saturation_and_quantisation() -> None:
    errors = dataclasses.replace(
        SensorErrors.paper(),
        gyr_range_rps=1.0,
        acc_range_mps2=15.0,
        gyr_quantum_rps=0.01,
        acc_quantum_mps2=0.05,
    )
    imu = simulate(default_config("dog", duration_s=30.0, sensor_errors=errors), 2).imu
    assert imu is not None
    assert np.abs(imu.gyr_rps).max() <= 1.0 + 1e-12
    assert np.abs(imu.acc_mps2).max() <= 15.0 + 1e-12
    assert (np.abs(imu.gyr_rps) == 1.0).any()  # it did clip
    np.testing.assert_allclose(imu.gyr_rps / 0.01, np.round(imu.gyr_rps / 0.01), atol=1e-6)
    np.testing.assert_allclose(imu.acc_mps2 / 0.05, np.round(imu.acc_mps2 / 0.05), atol=1e-6)


# 5. contracts -----------------------------------------------------------------------------
def test_same_seed_is_bitwise_identical_and_other_seed_differs() -> None:
    config = default_config("dog", duration_s=20.0)
    first, again, other = (simulate(config, s) for s in (11, 11, 12))
    for a, b in ((first.imu, again.imu), (first.ground_truth, again.ground_truth),
                 (first.gnss, again.gnss)):
        for name in ("t_s", "acc_mps2", "gyr_rps", "pos_m"):
            if hasattr(a, name):
                assert np.array_equal(getattr(a, name), getattr(b, name))
    assert other.imu is not None and first.imu is not None
    assert not np.array_equal(first.imu.acc_mps2, other.imu.acc_mps2)


def test_sensor_errors_do_not_change_the_trajectory() -> None:
    noisy, clean = _paper("dog").truth, _noise_free("dog").truth
    assert np.array_equal(noisy.pos_ned_m, clean.pos_ned_m)
    assert np.array_equal(noisy.acc_clean_mps2, clean.acc_clean_mps2)


@pytest.mark.parametrize("subject", SUBJECTS)
def test_speed_stays_in_subject_range(subject: Subject) -> None:
    config = default_config(subject, duration_s=120.0)
    truth = simulate_with_truth(config, 7).truth
    low, high = config.gait.speed_range_mps
    speed = truth.speed_mps
    assert speed.min() >= 0.0
    assert speed.max() <= high
    assert (speed > low).mean() > 0.5
    # below the range only while speeding up from or slowing down to a stop
    slow = (speed > 0.0) & (speed < low)
    edges = np.diff(np.concatenate([[0], slow.astype(np.int8), [0]]))
    run_s = (np.flatnonzero(edges == -1) - np.flatnonzero(edges == 1)) / config.imu_rate_hz
    assert run_s.max(initial=0.0) <= config.path.speed_transition_s[1] + 0.01
    horizontal = np.linalg.norm(truth.vel_ned_mps[:, :2], axis=1)
    assert horizontal.max() < 1.2 * high  # gait surge and sway stay small


@pytest.mark.parametrize("subject", SUBJECTS)
def test_stationary_start_is_exactly_still(subject: Subject) -> None:
    result = _paper(subject)
    truth = result.truth
    rest = truth.t_s < 2.0
    assert rest.sum() == round(2.0 / _dt_s(result))
    for array in (truth.pos_ned_m, truth.vel_ned_mps, truth.acc_ned_mps2,
                  truth.gyr_clean_rps, truth.speed_mps):
        assert np.all(array[rest] == 0.0)
    assert np.ptp(truth.quat_ns_wxyz[rest], axis=0).max() == 0.0
    tilt_deg = np.degrees(np.arccos(truth.acc_clean_mps2[0, 2] / G0_MPS2))
    assert tilt_deg < 10.0  # level-ish
    assert truth.speed_mps[truth.t_s > 6.0].max() > 0.0  # and then it moves
    assert truth.step_times_s.min() > 2.0


@pytest.mark.parametrize("subject", SUBJECTS)
def test_gnss_rate_and_noise_level(subject: Subject) -> None:
    config = default_config(subject, duration_s=120.0)
    result = simulate_with_truth(config, 9)
    gnss, truth = result.recording.gnss, result.truth
    assert gnss is not None and gnss.has_down
    np.testing.assert_allclose(np.diff(gnss.t_s), 1.0 / config.gnss_rate_hz, rtol=1e-9)
    assert len(gnss.t_s) == round(config.duration_s * config.gnss_rate_hz)
    # fixes without noise are the exact truth at their times
    index = np.searchsorted(truth.t_s, gnss.t_s)
    np.testing.assert_allclose(truth.gnss_pos_ned_m, truth.pos_ned_m[index], atol=1e-12)
    error = gnss.pos_m - truth.gnss_pos_ned_m
    params = config.gnss
    horizontal_sigma = math.hypot(params.white_sigma_m, params.gm_sigma_m)
    if params.gm_sigma_m == 0.0:  # robot RTK: white cm noise, many fixes
        assert error[:, :2].std() == pytest.approx(horizontal_sigma, rel=0.1)
        assert error[:, 2].std() == pytest.approx(horizontal_sigma * params.vertical_factor,
                                                  rel=0.1)
    else:  # dog: metre level, correlated over ~a minute
        assert 0.3 * horizontal_sigma < np.sqrt((error[:, :2] ** 2).mean()) < 3 * horizontal_sigma


def test_gnss_noise_statistics() -> None:
    params = default_config("dog").gnss
    rng = np.random.default_rng(0)
    noise = gnss_noise_m(200_000, 1.0, params, rng)
    variance = params.white_sigma_m**2 + params.gm_sigma_m**2
    assert noise[:, 0].std() == pytest.approx(math.sqrt(variance), rel=0.05)
    assert noise[:, 2].std() == pytest.approx(math.sqrt(variance) * params.vertical_factor,
                                              rel=0.05)
    lag1 = np.corrcoef(noise[1:, 1], noise[:-1, 1])[0, 1]
    expected = params.gm_sigma_m**2 * math.exp(-1.0 / params.gm_tau_s) / variance
    assert lag1 == pytest.approx(expected, abs=0.02)


@pytest.mark.parametrize("subject", SUBJECTS)
def test_weinberg_link_between_step_length_and_vertical_acceleration(subject: Subject) -> None:
    result = _noise_free(subject, 120.0, 4)
    truth = result.truth
    index = np.searchsorted(truth.t_s, truth.step_times_s)
    lengths, ranges = [], []
    for start, stop in itertools.pairwise(index):
        if (stop - start) * _dt_s(result) > 2.0 / truth.step_hz[start]:
            continue  # a stop lies between these steps
        lengths.append(np.linalg.norm(truth.pos_ned_m[stop, :2] - truth.pos_ned_m[start, :2]))
        vertical = truth.acc_ned_mps2[start : stop + 1, 2]
        ranges.append(vertical.max() - vertical.min())
    assert len(lengths) > 100
    correlation = np.corrcoef(lengths, np.asarray(ranges) ** 0.25)[0, 1]
    assert correlation > 0.8  # measured ≈ 0.97 (dog), 0.99 (robot)


def test_rigid_pendulum_bounce_amplitude() -> None:
    """At steady speed the hip's vertical travel per step is the arc depth L − √(L² − s²/4)."""
    base = default_config(
        "robot", duration_s=40.0, imu_rate_hz=400.0, sensor_errors=SensorErrors.noise_free()
    )
    gait = dataclasses.replace(
        base.gait, froude_limit=None, double_support_fraction=0.02, speed_fluctuation=0.0
    )
    path = dataclasses.replace(base.path, kind_weights=(1.0, 0.0, 0.0, 0.0, 0.0), grade_max=0.0)
    truth = simulate_with_truth(dataclasses.replace(base, gait=gait, path=path), 1).truth
    index = np.searchsorted(truth.t_s, truth.step_times_s[truth.step_times_s > 8.0])
    leg = gait.leg_length_m
    checked = 0
    for start, stop in itertools.pairwise(index):
        if np.ptp(truth.speed_mps[start:stop]) > 1e-9:
            continue  # speed changing: the bounce depth changes within the step
        step = truth.step_length_m[start]
        depth = leg - math.sqrt(leg * leg - step * step / 4.0)
        travel = np.ptp(truth.pos_ned_m[start - 1 : stop + 1, 2])
        assert travel == pytest.approx(depth, rel=0.03)  # the smoothed impact rounds ≈ 2 %
        checked += 1
    assert checked > 20


def test_recording_contract() -> None:
    config = default_config("robot", duration_s=20.0, imu_rate_hz=400.0)
    result = simulate_with_truth(config, 1, name="r1")
    recording = result.recording
    assert recording.name == "r1" and recording.subject == "robot"
    assert recording.nominal_rate_hz == 400.0
    assert recording.imu is not None and recording.ground_truth is not None
    assert recording.imu.t_s[0] == 0.0
    assert recording.imu.rate_hz == pytest.approx(400.0)
    assert np.array_equal(recording.ground_truth.t_s, recording.imu.t_s)
    assert np.array_equal(recording.ground_truth.pos_m[0], np.zeros(3))
    meta = recording.meta
    assert meta.gyro_unit == "rad/s" and meta.gyro_unit_source == "declared"
    assert meta.ground_truth_source == "exact" and meta.source == "dogdr.sim"
    assert meta.extra["seed"] == 1
    restored = SimConfig.from_json(json.loads(json.dumps(meta.to_json()))["extra"]["simulator"])
    assert restored == config
    norms = np.linalg.norm(result.truth.quat_ns_wxyz, axis=1)
    np.testing.assert_allclose(norms, 1.0, atol=1e-12)


def test_gnss_lla_round_trip() -> None:
    result = _paper("dog")
    recording = result.recording
    assert recording.gnss is not None and recording.meta.origin_lla is not None
    lla = gnss_lla(recording)
    np.testing.assert_allclose(lla, result.gnss_lla)
    back = lla_to_ned_m(lla[:, 0], lla[:, 1], lla[:, 2], recording.meta.origin_lla)
    np.testing.assert_allclose(back, recording.gnss.pos_m, atol=1e-6)
    assert abs(lla[0, 0] - recording.meta.origin_lla[0]) < 1e-3


def test_simulate_dataset_names_and_seeds() -> None:
    recordings = simulate_dataset("dog", 3, 5, duration_s=10.0)
    assert [r.name for r in recordings] == ["sim_dog_000", "sim_dog_001", "sim_dog_002"]
    seeds = {r.meta.extra["seed"] for r in recordings}
    assert len(seeds) == 3
    again = simulate_dataset("dog", 3, 5, duration_s=10.0)
    first, repeat = recordings[2].imu, again[2].imu
    assert first is not None and repeat is not None
    assert np.array_equal(first.acc_mps2, repeat.acc_mps2)
    assert first.duration_s == pytest.approx(10.0, abs=0.01)


def test_config_validation() -> None:
    with pytest.raises(ValueError, match="unknown"):
        default_config("dog", not_a_field=1)
    with pytest.raises(ValueError, match="too low"):
        default_config("dog", imu_rate_hz=30.0)
    with pytest.raises(ValueError):
        default_config("dog", duration_s=1.0)  # shorter than the stationary start
    with pytest.raises(ValueError):
        SensorErrors(-1.0, 0.0, 0.0, 0.0, 0.0, 0.0)


# building blocks --------------------------------------------------------------------------
def test_jet_derivatives_match_finite_differences() -> None:
    t = np.linspace(0.1, 2.0, 2001)
    h = t[1] - t[0]
    u = jt.Jet.time(t)
    expr = jt.sqrt(u * u + 1.0) * jt.sin(u * 3.0) / (u + 2.0) + jt.smoothstep_clipped(u - 0.5)
    d1 = np.gradient(expr.v, h)
    d2 = np.gradient(expr.d, h)
    # away from the smooth-step's ends, where its third derivative jumps
    away = (np.abs(t - 0.5) > 0.01) & (np.abs(t - 1.5) > 0.01)
    away[:5] = away[-5:] = False
    np.testing.assert_allclose(expr.d[away], d1[away], atol=1e-4)
    np.testing.assert_allclose(expr.dd[away], d2[away], atol=1e-3)


def test_step_profile_integral_and_derivatives() -> None:
    profile = StepProfile(
        knots_s=np.array([0.0, 1.0, 3.0, 3.5]),
        levels=np.array([0.0, 2.0, -1.0, 0.5]),
        taus_s=np.array([1.0, 0.8, 0.4, 0.2]),
    )
    t = np.linspace(0.0, 5.0, 50001)
    jet = profile.jet(t)
    fine = np.concatenate([[0.0], np.cumsum(0.5 * (jet.v[1:] + jet.v[:-1]) * np.diff(t))])
    np.testing.assert_allclose(profile.integral(t), fine, atol=1e-7)
    np.testing.assert_allclose(jet.d, np.gradient(jet.v, t), atol=1e-3)
    np.testing.assert_allclose(profile.value(t), jet.v)
    assert jet.v[-1] == 0.5 and jet.v[t < 1.0].max() == 0.0


def test_bounce_series_reproduces_the_arc_shape() -> None:
    c2, c4 = bounce_coefficients(1e-3)
    u = np.linspace(0.0, 0.999, 37)
    k = np.arange(1, len(c2) + 1)
    cosines = np.cos(2 * np.pi * np.outer(u, k))
    w = 2 * u - 1
    np.testing.assert_allclose(cosines @ c2 + 1 / 3, w**2, atol=2e-3)
    np.testing.assert_allclose(cosines @ c4 + 1 / 5, w**4, atol=5e-3)


def test_gnss_between_imu_samples_is_interpolated() -> None:
    """125 Hz IMU with 10 Hz GNSS: fix times fall between samples (cubic Hermite truth)."""
    truth = simulate_with_truth(default_config("dog", duration_s=30.0, gnss_rate_hz=10.0), 2).truth
    assert len(truth.gnss_t_s) == 300
    linear = np.column_stack(
        [np.interp(truth.gnss_t_s, truth.t_s, truth.pos_ned_m[:, i]) for i in range(3)]
    )
    np.testing.assert_allclose(truth.gnss_pos_ned_m, linear, atol=2e-3)


def test_frames_and_heading_convention() -> None:
    """Body x (forward) points along the velocity; ψ from north towards east; q_ns = q_nb ⊗ q_bs."""
    truth = _noise_free("dog").truth
    expected = Rotation.from_quat(np.roll(truth.quat_nb_wxyz, -1, axis=1)) * _rotation(
        truth.quat_bs_wxyz
    )
    np.testing.assert_allclose(
        (expected.inv() * _rotation(truth.quat_ns_wxyz)).magnitude(), 0.0, atol=1e-9
    )
    forward = _rotation(truth.quat_nb_wxyz).apply([1.0, 0.0, 0.0])
    moving = truth.speed_mps > 1.0
    course = np.arctan2(truth.vel_ned_mps[moving, 1], truth.vel_ned_mps[moving, 0])
    np.testing.assert_allclose(np.cos(course - truth.heading_rad[moving]), 1.0, atol=0.05)
    body_yaw = np.arctan2(forward[moving, 1], forward[moving, 0])
    assert np.median(np.abs(np.angle(np.exp(1j * (body_yaw - course))))) < np.radians(5.0)
    # the mount: sensor z is body −z (up), sensor x is body x up to the misalignment
    mount = _rotation(truth.quat_bs_wxyz).as_matrix()
    assert mount[2, 2] < -0.99 and mount[0, 0] > 0.99


def test_no_stationary_start_moves_from_the_first_sample() -> None:
    config = default_config("dog", duration_s=20.0, stationary_start_s=0.0)
    result = simulate_with_truth(config, seed=9)
    assert result.recording.imu is not None
    assert np.isfinite(result.recording.imu.acc_mps2).all()
    assert result.truth.segment_kinds[0] != "stationary"
    assert result.truth.speed_mps[0] > 0.1
