"""Simulator and reader speed on one hour of 125 Hz dog data.

Prints the time to simulate one hour, the time dogdr takes to read that hour back from the
authors' DogMotion layout (parsing, validation, units, GNSS repairs) and, as the named
baseline, a bare ``pandas.read_csv`` of the same two files; the ratio is dogdr's overhead.

    python benchmarks/bench_io.py [--hours H]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import pandas as pd

from _timing import best_time_s
from dogdr.io.ddr import GNSS_FILE, IMU_FILE, read_ddr_recording, write_ddr_recording
from dogdr.sim import default_config, simulate


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--hours", type=float, default=1.0, help="simulated duration [h]")
    args = parser.parse_args()
    duration_s = 3600.0 * args.hours
    config = default_config("dog", duration_s=duration_s)
    start = time.perf_counter()
    recording = simulate(config, seed=1)
    sim_s = time.perf_counter() - start
    with tempfile.TemporaryDirectory() as tmp:
        folder = write_ddr_recording(recording, Path(tmp) / "traj1")
        dogdr_s = best_time_s(lambda: read_ddr_recording(folder), 3)
        pandas_s = best_time_s(
            lambda: (pd.read_csv(folder / IMU_FILE), pd.read_csv(folder / GNSS_FILE)), 3
        )
    n = recording.imu.n_samples if recording.imu else 0
    per_hour = 1.0 / args.hours
    print(f"samples: {n} ({args.hours:g} h at {config.imu_rate_hz:g} Hz)")
    print(f"simulate:               {sim_s * per_hour:8.3f} s per hour")
    print(f"dogdr read_ddr:         {dogdr_s * per_hour:8.3f} s per hour")
    print(f"baseline pandas.read_csv: {pandas_s * per_hour:6.3f} s per hour")
    print(f"dogdr / pandas:         {dogdr_s / pandas_s:8.2f}x")
    print(
        f"sim_s_per_hour={sim_s * per_hour:.3f} read_s_per_hour={dogdr_s * per_hour:.3f} "
        f"pandas_s_per_hour={pandas_s * per_hour:.3f} ratio={dogdr_s / pandas_s:.2f}"
    )


if __name__ == "__main__":
    main()
