"""Simulated recordings with exact ground truth.

``simulate_with_truth(config, seed)`` draws a random path (:mod:`dogdr.sim.path`), adds
the gait's body motion (:mod:`dogdr.sim.body`), derives the clean IMU signals from the
exact derivatives of that motion, corrupts them (:mod:`dogdr.sim.sensors`) and samples
noisy GNSS fixes (:mod:`dogdr.sim.gnss`).

Determinism: the seed feeds a :class:`numpy.random.SeedSequence` whose spawned children
drive five independent streams (path, body, gyro, accelerometer, GNSS). The same
(config, seed) gives bitwise identical arrays, and changing the sensor or GNSS error
settings leaves the trajectory unchanged (so a noise-free and a noisy recording of one
seed share their truth).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.interpolate import CubicHermiteSpline
from scipy.spatial.transform import Rotation

from dogdr.data import ImuData, Recording, RecordingMeta, Track
from dogdr.geo import ned_to_lla
from dogdr.sim.body import (
    Kinematics,
    draw_body,
    kinematics,
    sensor_mount,
    sensor_signals,
    step_instants_s,
)
from dogdr.sim.config import SimConfig, Subject, default_config
from dogdr.sim.gnss import fix_times_s, gnss_noise_m
from dogdr.sim.path import random_path
from dogdr.sim.sensors import accel_errors, gyro_errors, measure

FloatArray = NDArray[np.float64]

SOURCE = "dogdr.sim"


@dataclass(frozen=True, eq=False)
class SimTruth:
    """Exact truth at the IMU sample times (N samples) and at the GNSS fix times (M).

    Attributes:
        t_s: IMU sample times, k / imu_rate_hz, (N,).
        pos_ned_m: trunk (= IMU) position in NED metres from the origin, (N, 3).
        vel_ned_mps: its exact time derivative, (N, 3).
        acc_ned_mps2: its exact second derivative (kinematic acceleration, no gravity).
        quat_ns_wxyz: sensor-to-NED orientation, scalar first, w ≥ 0, (N, 4).
        quat_nb_wxyz: body(FRD)-to-NED orientation, (N, 4).
        quat_bs_wxyz: sensor-to-body mount (nominal mount times misalignment), (4,).
        gyr_clean_rps: noise-free gyro reading ω_s in the sensor frame, (N, 3).
        acc_clean_mps2: noise-free specific force f_s = R_sn (a_n − g_n), (N, 3).
        gyr_bias_rps: the gyro bias added to each sample (turn-on + random walk), (N, 3).
        acc_bias_mps2: the accelerometer bias added to each sample, (N, 3).
        step_times_s: true step instants (foot contact: the bounce's lowest point).
        speed_mps: gait speed along the path (the horizontal speed without the gait's
            surge and sway), (N,).
        heading_rad: direction of travel ψ from north towards east, unwrapped, (N,).
        step_length_m: the gait's current step length v / f, (N,).
        step_hz: the gait's current step frequency, (N,).
        bounce_amplitude_m: the pendulum arc depth h = L_eff − sqrt(L_eff² − (s/2)²),
            L_eff = L with rigid legs (see :mod:`dogdr.sim.body`), (N,).
        gnss_t_s: GNSS fix times, (M,).
        gnss_pos_ned_m: true positions at the fix times (the fixes without noise), (M, 3).
        segment_kinds: the path's segment kinds in order ("stationary" first).
    """

    t_s: FloatArray
    pos_ned_m: FloatArray
    vel_ned_mps: FloatArray
    acc_ned_mps2: FloatArray
    quat_ns_wxyz: FloatArray
    quat_nb_wxyz: FloatArray
    quat_bs_wxyz: FloatArray
    gyr_clean_rps: FloatArray
    acc_clean_mps2: FloatArray
    gyr_bias_rps: FloatArray
    acc_bias_mps2: FloatArray
    step_times_s: FloatArray
    speed_mps: FloatArray
    heading_rad: FloatArray
    step_length_m: FloatArray
    step_hz: FloatArray
    bounce_amplitude_m: FloatArray
    gnss_t_s: FloatArray
    gnss_pos_ned_m: FloatArray
    segment_kinds: tuple[str, ...]


@dataclass(frozen=True, eq=False)
class SimResult:
    """A simulated recording, its exact truth, and its GNSS fixes as (lat, lon, alt)."""

    recording: Recording
    truth: SimTruth
    gnss_lla: FloatArray


def _wxyz(rotation: Rotation) -> FloatArray:
    """scipy [x, y, z, w] to scalar-first [w, x, y, z], sign chosen so that w ≥ 0."""
    xyzw = np.asarray(rotation.as_quat(canonical=True), dtype=np.float64)
    return np.asarray(np.roll(xyzw, 1, axis=-1), dtype=np.float64)


def _streams(seed: int) -> list[np.random.Generator]:
    if seed < 0:
        raise ValueError(f"seed must be >= 0, got {seed}")
    children = np.random.SeedSequence(seed).spawn(5)
    return [np.random.Generator(np.random.PCG64(child)) for child in children]


def _fixes_truth(
    kin: Kinematics, t_s: FloatArray, gnss_t_s: FloatArray, ratio: float
) -> FloatArray:
    """True positions at the fix times: exact samples when the rates divide, else Hermite."""
    stride = round(ratio)
    if abs(ratio - stride) < 1e-9:
        return np.asarray(kin.pos_ned_m[::stride][: len(gnss_t_s)], dtype=np.float64)
    spline = CubicHermiteSpline(t_s, kin.pos_ned_m, kin.vel_ned_mps, axis=0)
    return np.asarray(spline(gnss_t_s), dtype=np.float64)


def simulate_with_truth(config: SimConfig, seed: int, name: str | None = None) -> SimResult:
    """Simulate one recording of ``config`` from ``seed``; return it with its exact truth."""
    rng_path, rng_body, rng_gyr, rng_acc, rng_gnss = _streams(seed)
    n = max(round(config.duration_s * config.imu_rate_hz), 2)
    t_s = np.arange(n, dtype=np.float64) / config.imu_rate_hz
    profiles = random_path(
        rng_path, float(t_s[-1]) + 1.0, config.stationary_start_s, config.gait, config.path
    )
    draws = draw_body(rng_body, config)
    kin = kinematics(t_s, profiles, draws, config.gait)
    mount_bs = sensor_mount(config, draws)
    signals = sensor_signals(kin, mount_bs)
    gyr_clean, acc_clean = signals.gyr_rps, signals.acc_mps2
    gyr, gyr_bias = measure(gyr_clean, config.imu_rate_hz, gyro_errors(config.sensor_errors),
                            rng_gyr)
    acc, acc_bias = measure(acc_clean, config.imu_rate_hz, accel_errors(config.sensor_errors),
                            rng_acc)
    gnss_t = fix_times_s(float(t_s[-1]) + 0.5 / config.imu_rate_hz, config.gnss_rate_hz)
    gnss_true = _fixes_truth(kin, t_s, gnss_t, config.imu_rate_hz / config.gnss_rate_hz)
    gnss_pos = gnss_true + gnss_noise_m(len(gnss_t), 1.0 / config.gnss_rate_hz, config.gnss,
                                        rng_gnss)
    truth = SimTruth(
        t_s=t_s,
        pos_ned_m=kin.pos_ned_m,
        vel_ned_mps=kin.vel_ned_mps,
        acc_ned_mps2=kin.acc_ned_mps2,
        quat_ns_wxyz=signals.quat_ns_wxyz,
        quat_nb_wxyz=signals.quat_nb_wxyz,
        quat_bs_wxyz=_wxyz(mount_bs),
        gyr_clean_rps=gyr_clean,
        acc_clean_mps2=acc_clean,
        gyr_bias_rps=gyr_bias,
        acc_bias_mps2=acc_bias,
        step_times_s=step_instants_s(kin, t_s, config.gait.step_min_speed_mps),
        speed_mps=kin.speed_mps,
        heading_rad=kin.heading_rad,
        step_length_m=kin.step_length_m,
        step_hz=kin.step_hz,
        bounce_amplitude_m=kin.bounce_amplitude_m,
        gnss_t_s=gnss_t,
        gnss_pos_ned_m=gnss_true,
        segment_kinds=profiles.kinds,
    )
    recording = _recording(config, seed, name, truth, gyr, acc, gnss_pos)
    return SimResult(recording, truth, ned_to_lla(gnss_pos, config.origin_lla))


def _recording(
    config: SimConfig,
    seed: int,
    name: str | None,
    truth: SimTruth,
    gyr: FloatArray,
    acc: FloatArray,
    gnss_pos: FloatArray,
) -> Recording:
    label = name if name is not None else f"sim_{config.subject}_seed{seed}"
    source = f"{SOURCE}:{label}"
    meta = RecordingMeta(
        epoch_unix_s=config.epoch_unix_s,
        origin_lla=config.origin_lla,
        gyro_unit="rad/s",
        gyro_unit_source="declared",
        source=SOURCE,
        ground_truth_source="exact",
        extra={"simulator": config.to_json(), "seed": seed},
    )
    return Recording(
        name=label,
        imu=ImuData(truth.t_s, acc, gyr, source=source),
        ground_truth=Track(truth.t_s, truth.pos_ned_m, source=f"{source} (exact truth)"),
        nominal_rate_hz=config.imu_rate_hz,
        subject=config.subject,
        gnss=Track(truth.gnss_t_s, gnss_pos, source=f"{source} (GNSS)"),
        meta=meta,
    )


def simulate(config: SimConfig, seed: int, name: str | None = None) -> Recording:
    """Simulate one recording of ``config`` from ``seed`` (see :func:`simulate_with_truth`)."""
    return simulate_with_truth(config, seed, name).recording


def dataset_seed(seed: int, index: int) -> int:
    """The seed of recording ``index`` of a dataset: SeedSequence([seed, index])'s first word."""
    state = np.random.SeedSequence([seed, index]).generate_state(1, dtype=np.uint32)
    return int(state[0])


def simulate_dataset(
    subject: Subject, count: int, seed: int, **config_overrides: object
) -> list[Recording]:
    """``count`` recordings of ``default_config(subject, **config_overrides)``.

    Recording i uses :func:`dataset_seed`(seed, i) and is named ``sim_<subject>_<iii>``.
    """
    if count < 0:
        raise ValueError(f"count must be >= 0, got {count}")
    config = default_config(subject, **config_overrides)
    width = max(3, len(str(max(count - 1, 0))))
    return [
        simulate(config, dataset_seed(seed, i), name=f"sim_{subject}_{i:0{width}d}")
        for i in range(count)
    ]
