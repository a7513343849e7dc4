"""The strapdown INS baseline: near-exact without sensor errors, divergent with them."""

from __future__ import annotations

import numpy as np
import pytest

from dogdr.methods.ins import InsEstimator, mid_interval_rates
from dogdr.metrics import evaluate_track
from dogdr.sim import SensorErrors, default_config, simulate


@pytest.mark.parametrize("subject", ["dog", "robot"])
def test_noise_free_is_near_exact(subject: str) -> None:
    config = default_config(subject, duration_s=60.0, sensor_errors=SensorErrors.noise_free())
    rec = simulate(config, seed=3)
    track = InsEstimator().estimate(rec)
    assert track.n_samples == rec.imu.n_samples  # type: ignore[union-attr]
    metrics = evaluate_track(track, rec.ground_truth, alignment="fit")
    assert metrics.prmse_m < 0.2  # measured: 0.05 m (dog), 0.0002 m (robot)
    assert metrics.ade_m < 0.5


def test_paper_noise_diverges() -> None:
    rec = simulate(default_config("dog", duration_s=60.0), seed=3)
    metrics = evaluate_track(InsEstimator().estimate(rec), rec.ground_truth, alignment="fit")
    assert metrics.fde_m > 50.0  # the paper's point: a MEMS INS drifts far within a minute


def test_mid_interval_rates_are_exact_for_cubics() -> None:
    t = np.arange(10.0)
    cubic = 0.5 * t**3 - t**2 + 3.0
    rates = mid_interval_rates(np.column_stack([cubic, cubic, cubic]))
    mid = t[:-1] + 0.5
    np.testing.assert_allclose(rates[1:-1, 0], (0.5 * mid**3 - mid**2 + 3.0)[1:-1], atol=1e-12)
