"""Rebuilding per-sample times from whole-second stamps, against known true times."""

from __future__ import annotations

import numpy as np
import pytest

from dogdr.io.timing import (
    is_whole_second,
    rebuild_whole_second_times,
    worst_case_error_s,
)


def true_times(rate_hz: float, duration_s: float, start_s: float) -> np.ndarray:
    return start_s + np.arange(int(duration_s * rate_hz)) / rate_hz


@pytest.mark.parametrize("rate_hz", [125.0, 124.98, 125.03])
@pytest.mark.parametrize("start_s", [1756821804.0, 1756821804.37, 1756821804.9963])
def test_floor_stamps_rebuilt_within_the_documented_bound(rate_hz: float, start_s: float) -> None:
    truth = true_times(rate_hz, 40.0, start_s)
    stamps = np.floor(truth)
    rebuilt = rebuild_whole_second_times(stamps, 125.0, "floor")
    bound = worst_case_error_s(stamps, 125.0)
    assert 0.004 - 1e-12 <= bound <= 0.012 + 1e-12  # T/2, plus 8 ms if a second held 124
    assert np.all(np.diff(rebuilt) > 0)
    # the bound is for the nominal rate; a rate 0.03 Hz off adds at most 1 s * 0.03/125;
    # 1e-6 s covers float64 resolution at Unix times (2.4e-7 s)
    drift = abs(rate_hz - 125.0) / 125.0
    assert np.max(np.abs(rebuilt - truth)) <= bound + drift + 1e-6


def test_nearest_stamps_need_the_half_second_shift() -> None:
    truth = true_times(125.0, 30.0, 1770369784.21)
    stamps = np.round(truth)
    rebuilt = rebuild_whole_second_times(stamps, 125.0, "nearest")
    assert np.max(np.abs(rebuilt - truth)) <= 0.004 + 1e-6
    wrong = rebuild_whole_second_times(stamps, 125.0, "floor")
    assert np.median(wrong - truth) == pytest.approx(0.5, abs=0.005)


def test_dropped_samples_stay_within_the_bound() -> None:
    rng = np.random.default_rng(3)
    truth = true_times(125.0, 30.0, 1756822657.42)
    keep = np.ones(len(truth), dtype=bool)
    keep[rng.choice(len(truth), size=60, replace=False)] = False
    truth = truth[keep]
    stamps = np.floor(truth)
    rebuilt = rebuild_whole_second_times(stamps, 125.0, "floor")
    bound = worst_case_error_s(stamps, 125.0)
    assert bound > 0.004
    assert np.all(np.diff(rebuilt) > 0)
    assert np.max(np.abs(rebuilt - truth)) <= bound + 1e-6


def test_more_samples_than_nominal_stay_inside_their_second() -> None:
    stamps = np.repeat([100.0, 101.0, 102.0], [130, 131, 20])
    rebuilt = rebuild_whole_second_times(stamps, 125.0, "floor")
    assert np.all(np.diff(rebuilt) > 0)
    assert np.all(np.floor(rebuilt) == stamps)


def test_whole_second_detection() -> None:
    assert is_whole_second(np.repeat([5.0, 6.0, 7.0], 125))
    assert not is_whole_second(true_times(125.0, 3.0, 5.0))
    assert not is_whole_second(np.arange(10.0))  # integer but one per row: e.g. a sample index
