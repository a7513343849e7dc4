"""Checks of IMU samples that estimators run before they trust them.

Gyro saturation: a saturated axis reads its full-scale value, flat, for several samples in
a row. :func:`saturated_samples` counts samples that sit at an axis's extreme |value| in
runs of at least ``min_run`` samples. Estimators log a warning with the count (handling
documented: the estimate goes on, but rotation beyond full scale is lost, so headings and
attitudes are wrong by the clipped angle from then on).
"""

from __future__ import annotations

import logging

import numpy as np
from numpy.typing import NDArray

from dogdr.data import ImuData

logger = logging.getLogger("dogdr")
MIN_SATURATION_RUN = 3


def _runs_at_extreme(values: NDArray[np.float64], min_run: int) -> int:
    extreme = max(float(values.max()), -float(values.min()))
    if extreme == 0.0:
        return 0
    level = extreme * (1.0 - 1e-9)
    at_extreme = (values >= level) | (values <= -level)
    edges = np.diff(np.concatenate([[0], at_extreme.astype(np.int8), [0]]))
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    lengths = stops - starts
    return int(lengths[lengths >= min_run].sum())


def saturated_samples(gyr_rps: NDArray[np.float64], min_run: int = MIN_SATURATION_RUN) -> int:
    """Samples that sit at an axis's extreme |ω| in runs of ≥ ``min_run`` (all axes)."""
    return sum(_runs_at_extreme(gyr_rps[:, axis], min_run) for axis in range(gyr_rps.shape[1]))


def warn_if_saturated(imu: ImuData) -> int:
    """Log a warning when the gyro looks saturated; returns the count of such samples."""
    count = saturated_samples(imu.gyr_rps)
    if count:
        full_scale = np.rad2deg(np.abs(imu.gyr_rps).max(axis=0))
        logger.warning(
            "%s: the gyro looks saturated on %d samples (flat at |ω| = %s °/s); rotation "
            "beyond full scale is lost, so the heading is off from then on",
            imu.source, count, np.array2string(full_scale, precision=1),
        )
    return count
