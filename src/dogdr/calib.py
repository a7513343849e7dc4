"""Stationary calibration: is the start of a recording still?

The methods assume the first ~2 s (250 samples at 125 Hz) are static. Real logs do not
always start still: folder traj9's first 2 s have a |f| standard deviation of 2.4 m/s².
:func:`is_stationary` is the variance test used to tell: over the window, the standard
deviation of |f| must stay below ``acc_std_max_mps2`` and the norm of the per-axis gyro
standard deviations below ``gyr_std_max_rps``. The thresholds sit well above a still MEMS
unit's noise (a few mm/s², a few mrad/s) and below a walking dog's motion (|f| std of
several m/s²); a dog standing on its own feet breathes and shifts, hence the margin.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dogdr.data import ImuData

DEFAULT_WINDOW_S = 2.0
DEFAULT_ACC_STD_MAX_MPS2 = 0.3
DEFAULT_GYR_STD_MAX_RPS = 0.5


@dataclass(frozen=True)
class StationaryTest:
    """Thresholds of the variance test, with units in the names."""

    window_s: float = DEFAULT_WINDOW_S
    acc_std_max_mps2: float = DEFAULT_ACC_STD_MAX_MPS2
    gyr_std_max_rps: float = DEFAULT_GYR_STD_MAX_RPS


def start_window(imu: ImuData, window_s: float) -> slice:
    """The samples of the first ``window_s`` seconds."""
    stop = int(np.searchsorted(imu.t_s, imu.t_s[0] + window_s, side="left"))
    return slice(0, max(stop, 1))


def is_stationary(imu: ImuData, test: StationaryTest | None = None) -> bool:
    """std(|f|) < acc_std_max and ||std(ω)|| < gyr_std_max over the first window."""
    test = test or StationaryTest()
    window = start_window(imu, test.window_s)
    acc_norm = np.linalg.norm(imu.acc_mps2[window], axis=1)
    gyr_std = np.linalg.norm(np.std(imu.gyr_rps[window], axis=0))
    return bool(np.std(acc_norm) < test.acc_std_max_mps2 and gyr_std < test.gyr_std_max_rps)
