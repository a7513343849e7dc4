"""MB-DDR speed on one hour of simulated 125 Hz dog data, against two AHRS baselines.

Times the whole MB-DDR estimate (calibration, saturation check, step detection, Weinberg
lengths, Madgwick heading, integration; file loading excluded, numba compiled beforehand)
and, on the same samples, ``ahrs.filters.Madgwick`` (pure Python, timed on the first
``--ahrs-samples`` samples and reported per sample) and an imufusion per-sample loop
(``update_no_magnetometer`` + ``get_quaternion``, the whole hour). Prints µs/sample and the
ratios; the last line is machine-readable.

    python benchmarks/bench_mb.py [--hours H] [--ahrs-samples N] [--repeats R]
"""

from __future__ import annotations

import argparse

import numpy as np

from _timing import best_time_s
from dogdr.data import ImuData, Recording
from dogdr.methods.mb import MbEstimator
from dogdr.sim import default_config, simulate


def ahrs_loop(imu: ImuData, n: int) -> None:
    from ahrs.filters import Madgwick

    Madgwick(gyr=imu.gyr_rps[:n], acc=imu.acc_mps2[:n], frequency=imu.rate_hz)


def imufusion_loop(imu: ImuData) -> None:
    import imufusion

    ahrs = imufusion.Ahrs()
    settings = imufusion.AhrsSettings()
    settings.sample_rate = round(imu.rate_hz)
    ahrs.set_settings(settings)
    gyr_dps = np.rad2deg(imu.gyr_rps)
    acc_g = imu.acc_mps2 / 9.80665
    quats = np.empty((imu.n_samples, 4))
    for k in range(imu.n_samples):
        ahrs.update_no_magnetometer(gyr_dps[k], acc_g[k])
        quats[k] = ahrs.get_quaternion()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--hours", type=float, default=1.0, help="simulated duration [h]")
    parser.add_argument("--ahrs-samples", type=int, default=50_000,
                        help="samples for the slow pure-Python ahrs baseline")
    parser.add_argument("--repeats", type=int, default=5, help="best of this many runs")
    args = parser.parse_args()
    recording: Recording = simulate(default_config("dog", duration_s=3600.0 * args.hours), seed=1)
    imu = recording.imu
    assert imu is not None
    n = imu.n_samples
    estimator = MbEstimator()
    estimator.estimate(recording)  # compile the numba kernels outside the timing
    mb_s = best_time_s(lambda: estimator.estimate(recording), args.repeats)
    n_ahrs = min(args.ahrs_samples, n)
    ahrs_s = best_time_s(lambda: ahrs_loop(imu, n_ahrs), 1)
    fusion_s = best_time_s(lambda: imufusion_loop(imu), 1)
    mb_us, ahrs_us, fusion_us = 1e6 * mb_s / n, 1e6 * ahrs_s / n_ahrs, 1e6 * fusion_s / n
    print(f"samples: {n} ({args.hours:g} h at {imu.rate_hz:.0f} Hz)")
    print(f"MB-DDR (whole estimate):        {mb_us:8.3f} us/sample  ({mb_s:.3f} s)")
    print(f"ahrs.filters.Madgwick:          {ahrs_us:8.3f} us/sample  ({n_ahrs} samples)")
    print(f"imufusion per-sample loop:      {fusion_us:8.3f} us/sample  ({fusion_s:.3f} s)")
    print(f"imufusion / MB-DDR: {fusion_us / mb_us:.1f}x   ahrs / MB-DDR: {ahrs_us / mb_us:.1f}x")
    print(f"target: MB-DDR <= 0.25 us/sample: {'met' if mb_us <= 0.25 else 'NOT met'}")
    print(f"mb_us_per_sample={mb_us:.4f} ahrs_us_per_sample={ahrs_us:.4f} "
          f"imufusion_us_per_sample={fusion_us:.4f}")


if __name__ == "__main__":
    main()
