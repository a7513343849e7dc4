"""Tests of dogdr.metrics: hand-computed cases for matching, alignment and every metric."""

from __future__ import annotations

import json
import logging
import math
from pathlib import Path

import numpy as np
import pytest

from dogdr.data import Track
from dogdr.errors import DataError
from dogdr.metrics import (
    ALIGNMENTS,
    ErrorStats,
    MatchedTracks,
    TrajectoryMetrics,
    alignment_angle_rad,
    apply_alignment,
    evaluate_matched,
    evaluate_track,
    match_tracks,
    rotation_matrix,
    rte_pairs,
    start_direction_index,
)

FloatArray = np.ndarray


def _track(t_s: FloatArray, pos_m: FloatArray, source: str = "<test>") -> Track:
    return Track(t_s=np.asarray(t_s, dtype=float), pos_m=np.asarray(pos_m, dtype=float),
                 source=source)


def _rotate(pos_m: FloatArray, angle_rad: float) -> FloatArray:
    """Rotate (north, east) rows about the origin; +angle adds to every heading."""
    return np.asarray(pos_m) @ rotation_matrix(angle_rad).T


def _curvy_gt(n: int = 61) -> Track:
    """A 1 Hz ground truth: an S-shaped path, non-degenerate for every alignment."""
    t_s = np.arange(n, dtype=float)
    north_m = 1.5 * t_s
    east_m = 8.0 * np.sin(t_s / 10.0) + 0.02 * t_s**2
    return _track(t_s, np.column_stack([north_m, east_m]), "gt")


def _square_tracks() -> tuple[Track, Track]:
    """GT: north 10 m, east 10 m, south 10 m at 1 m/s (1 Hz, t = 0..30 s).

    Estimate: the same first 20 m but the last leg at 2 m/s (20 m south), the whole
    estimate rotated by -20 degrees and started somewhere else.
    """
    t_s = np.arange(31, dtype=float)
    leg = np.arange(11, dtype=float)
    gt = np.concatenate([
        np.column_stack([leg, 0 * leg]),
        np.column_stack([10 + 0 * leg[1:], leg[1:]]),
        np.column_stack([10 - leg[1:], 10 + 0 * leg[1:]]),
    ])
    est = np.concatenate([
        np.column_stack([leg, 0 * leg]),
        np.column_stack([10 + 0 * leg[1:], leg[1:]]),
        np.column_stack([10 - 2 * leg[1:], 10 + 0 * leg[1:]]),
    ])
    est = _rotate(est, math.radians(-20.0)) + np.array([300.0, -40.0])
    return _track(t_s, est, "est"), _track(t_s, gt, "gt")


# ------------------------------------------------------------------ matching


def test_match_interpolates_estimate_at_gt_epochs_inside_its_span() -> None:
    estimate = _track(np.array([0.5, 2.5]), np.array([[0.0, 0.0], [2.0, 4.0]]))
    truth = _track(np.arange(5.0), np.zeros((5, 2)))
    matched = match_tracks(estimate, truth)
    np.testing.assert_array_equal(matched.t_s, [1.0, 2.0])
    # Hand: at t = 1, fraction (1 - 0.5) / 2 = 0.25 -> (0.5, 1.0); at t = 2, 0.75 -> (1.5, 3.0).
    np.testing.assert_allclose(matched.est_m, [[0.5, 1.0], [1.5, 3.0]])
    assert matched.gt_m.shape == (2, 2)


@pytest.mark.parametrize(
    ("t_est", "t_gt"),
    [
        (np.arange(0.0, 10.0, 0.01), np.arange(20.0, 30.0)),  # disjoint
        (np.arange(0.0, 10.0, 0.01), np.arange(9.5, 20.0)),  # one common epoch
    ],
)
def test_no_overlap_raises_data_error(t_est: FloatArray, t_gt: FloatArray) -> None:
    estimate = _track(t_est, np.zeros((len(t_est), 2)), "est.csv")
    truth = _track(t_gt, np.zeros((len(t_gt), 2)), "gt.csv")
    with pytest.raises(DataError, match="do not overlap in time") as info:
        evaluate_track(estimate, truth)
    assert info.value.source == "est.csv"


def test_three_d_inputs_use_only_horizontal() -> None:
    truth2 = _curvy_gt()
    rng = np.random.default_rng(3)
    est2 = truth2.pos_m + rng.normal(0.0, 2.0, truth2.pos_m.shape)
    estimate2 = _track(truth2.t_s, est2)
    down_gt = np.linspace(0.0, 5.0, truth2.n_samples)[:, None]
    down_est = 1000.0 * rng.normal(size=(truth2.n_samples, 1))
    truth3 = _track(truth2.t_s, np.hstack([truth2.pos_m, down_gt]))
    estimate3 = _track(truth2.t_s, np.hstack([est2, down_est]))
    for mode in ALIGNMENTS:
        m2 = evaluate_track(estimate2, truth2, alignment=mode, rte_window_s=20.0)
        m3 = evaluate_track(estimate3, truth3, alignment=mode, rte_window_s=20.0)
        assert m3 == m2
    assert match_tracks(estimate3, truth3).est_m.shape == (truth2.n_samples, 2)


# ------------------------------------------------------------------ zero and offset cases


def test_identical_tracks_give_zero_errors() -> None:
    truth = _curvy_gt()
    for mode in ALIGNMENTS:
        metrics = evaluate_track(truth, truth, alignment=mode, rte_window_s=10.0)
        assert metrics.alignment == mode
        assert metrics.alignment_angle_rad == pytest.approx(0.0, abs=1e-12)
        for value in (metrics.prmse_m, metrics.ade_m, metrics.fde_m, metrics.ate.max,
                      metrics.prmse_pct, metrics.ade_pct, metrics.fde_pct):
            assert value == pytest.approx(0.0, abs=1e-9)
        assert metrics.rte_m == pytest.approx(0.0, abs=1e-9)
        assert metrics.length_est_m == pytest.approx(metrics.length_gt_m)
        assert metrics.n_epochs == truth.n_samples
        assert metrics.duration_s == pytest.approx(60.0)


def test_whole_track_translation_is_removed_by_the_start_point() -> None:
    truth = _curvy_gt()
    estimate = _track(truth.t_s, truth.pos_m + np.array([120.0, -45.0]))
    metrics = evaluate_track(estimate, truth)
    assert metrics.prmse_m == pytest.approx(0.0, abs=1e-9)
    assert metrics.fde_m == pytest.approx(0.0, abs=1e-9)


def test_constant_offset_after_the_start() -> None:
    # GT: north 0..20 m at 1 m/s, 1 Hz. Estimate: the same but 3 m further north at every
    # epoch after the first. The direction stays north, so every mode gives angle 0.
    t_s = np.arange(21, dtype=float)
    gt = np.column_stack([t_s, np.zeros(21)])
    est = gt.copy()
    est[1:, 0] += 3.0
    for mode in ALIGNMENTS:
        m = evaluate_track(_track(t_s, est), _track(t_s, gt), alignment=mode, rte_window_s=5.0)
        assert m.alignment_angle_rad == pytest.approx(0.0, abs=1e-12)
        p = 20.0 / 21.0  # fraction of epochs with a 3 m error
        assert m.prmse_m == pytest.approx(3.0 * math.sqrt(p))
        assert m.ate.rmse == pytest.approx(m.prmse_m)
        assert m.ate.mean == pytest.approx(3.0 * p)
        assert m.ate.median == pytest.approx(3.0)
        assert m.ate.std == pytest.approx(3.0 * math.sqrt(p * (1.0 - p)))
        assert (m.ate.max, m.ate.min) == pytest.approx((3.0, 0.0))
        assert m.fde_m == pytest.approx(3.0)
        assert m.length_gt_m == pytest.approx(20.0)
        assert m.length_est_m == pytest.approx(23.0)
        assert m.ade_m == pytest.approx(3.0)
        assert m.ade_pct == pytest.approx(15.0)
        assert m.fde_pct == pytest.approx(15.0)
        assert m.prmse_pct == pytest.approx(3.0 * math.sqrt(p) / 20.0 * 100.0)
        # Only the pair starting at epoch 0 sees the jump: e = 3 for 1 of 16 pairs.
        assert m.rte_m == pytest.approx(math.sqrt(9.0 / 16.0))


# ------------------------------------------------------------------ alignment modes


@pytest.mark.parametrize("mode", ALIGNMENTS)
@pytest.mark.parametrize("angle_deg", [37.0, -150.0, 179.0])
def test_each_mode_recovers_a_known_rotation(mode: str, angle_deg: float) -> None:
    truth = _curvy_gt()
    angle_rad = math.radians(angle_deg)
    # The estimator's heading is off by -angle: its track is the truth rotated by -angle.
    est = _rotate(truth.pos_m - truth.pos_m[0], -angle_rad) + np.array([5.0, 7.0])
    metrics = evaluate_track(_track(truth.t_s, est), truth, alignment=mode)  # type: ignore[arg-type]
    assert metrics.alignment_angle_rad == pytest.approx(angle_rad, abs=1e-9)
    assert metrics.prmse_m == pytest.approx(0.0, abs=1e-8)
    assert metrics.fde_m == pytest.approx(0.0, abs=1e-8)


def test_square_path_start_and_endpoint_angles_by_hand() -> None:
    estimate, truth = _square_tracks()
    matched = match_tracks(estimate, truth)
    # start, D = 5 m: GT goes north (0 deg); the estimate heads -20 deg -> theta = +20 deg.
    start = alignment_angle_rad(matched, "start", start_distance_m=5.0)
    assert math.degrees(start) == pytest.approx(20.0)
    # endpoint: GT end (0, 10) -> 90 deg; estimate end (-10, 10) -> 135 deg - 20 deg.
    endpoint = alignment_angle_rad(matched, "endpoint")
    assert math.degrees(endpoint) == pytest.approx(90.0 - (135.0 - 20.0))
    # start, D = 25 m: GT reaches 25 m at t = 25 s, point (5, 10); the estimate has 24 m
    # at t = 22 s and 26 m at t = 23 s, point (10 - 6, 10) = (4, 10) before its rotation.
    far = alignment_angle_rad(matched, "start", start_distance_m=25.0)
    expected = math.atan2(10.0, 5.0) - (math.atan2(10.0, 4.0) - math.radians(20.0))
    assert far == pytest.approx(expected)
    # After the start alignment the first 20 m coincide; the last leg overshoots.
    aligned = apply_alignment(matched, start)
    np.testing.assert_allclose(aligned.est_m[:21], truth.pos_m[:21], atol=1e-9)
    # Errors on the last leg: at t = 20 + k the estimate is k metres further south.
    m = evaluate_matched(matched, alignment="start", start_distance_m=5.0)
    errors = np.concatenate([np.zeros(21), np.arange(1.0, 11.0)])
    assert m.prmse_m == pytest.approx(math.sqrt(np.mean(errors**2)))
    assert m.fde_m == pytest.approx(10.0)
    assert m.ade_m == pytest.approx(10.0)  # 40 m vs 30 m
    assert m.ade_pct == pytest.approx(100.0 / 3.0)


def test_fit_angle_minimises_the_squared_error() -> None:
    estimate, truth = _square_tracks()
    matched = match_tracks(estimate, truth)
    best = alignment_angle_rad(matched, "fit")

    def sse(angle_rad: float) -> float:
        aligned = apply_alignment(matched, angle_rad)
        return float(np.sum((aligned.est_m - aligned.gt_m) ** 2))

    for delta in (-1e-3, 1e-3, -0.1, 0.1):
        assert sse(best) < sse(best + delta)


@pytest.mark.parametrize("seed", range(8))
def test_fit_prmse_never_exceeds_start_or_endpoint(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = 120
    t_s = np.arange(n, dtype=float)
    heading = np.cumsum(rng.normal(0.0, 0.3, n))
    steps = rng.uniform(0.5, 2.5, n)[:, None] * np.column_stack([np.cos(heading),
                                                                 np.sin(heading)])
    gt = np.cumsum(steps, axis=0)
    est = _rotate(gt * rng.uniform(0.8, 1.2), rng.uniform(-math.pi, math.pi))
    est += np.cumsum(rng.normal(0.0, 0.5, (n, 2)), axis=0)
    estimate, truth = _track(t_s, est), _track(t_s, gt)
    fit = evaluate_track(estimate, truth, alignment="fit")
    for mode in ("start", "endpoint"):
        other = evaluate_track(estimate, truth, alignment=mode)
        assert fit.prmse_m <= other.prmse_m + 1e-9
    assert fit.prmse_m > 0.0


def test_start_direction_falls_back_to_farthest_along_point(
    caplog: pytest.LogCaptureFixture,
) -> None:
    pos = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 1.0], [2.0, 1.0]])
    with caplog.at_level(logging.WARNING, logger="dogdr"):
        assert start_direction_index(pos, 100.0) == 2
    assert "less than D" in caplog.text
    assert start_direction_index(pos, 1.0) == 1
    assert start_direction_index(pos, 1.5) == 2


def test_a_track_that_never_moves_has_no_start_direction() -> None:
    t_s = np.arange(10, dtype=float)
    still = _track(t_s, np.zeros((10, 2)), "est.csv")
    moving = _track(t_s, np.column_stack([t_s, np.zeros(10)]), "gt.csv")
    for mode in ("start", "endpoint"):
        with pytest.raises(DataError, match="does not move") as info:
            evaluate_track(still, moving, alignment=mode)
        assert info.value.source == "est.csv"


def test_zero_length_ground_truth_cannot_give_percentages() -> None:
    t_s = np.arange(10, dtype=float)
    still = _track(t_s, np.zeros((10, 2)), "gt.csv")
    moving = _track(t_s, np.column_stack([t_s, np.zeros(10)]), "est.csv")
    with pytest.raises(DataError, match="zero path length"):
        evaluate_track(moving, still, alignment="fit")


def test_bad_parameters_raise_value_error() -> None:
    truth = _curvy_gt()
    with pytest.raises(ValueError, match="not one of"):
        evaluate_track(truth, truth, alignment="north")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="start_distance_m"):
        evaluate_track(truth, truth, start_distance_m=0.0)
    with pytest.raises(ValueError, match="rte_window_s"):
        evaluate_track(truth, truth, rte_window_s=-1.0)


# ------------------------------------------------------------------ rates, scale, RTE


def test_100hz_estimate_vs_1hz_truth_with_scale_error() -> None:
    # GT: 1 m/s north, 1 Hz, t = 0..10 s. Estimate: 1.1 m/s at 100 Hz with a lateral
    # 5 Hz wiggle that is zero at every whole second (it must not inflate the length).
    t_gt = np.arange(11, dtype=float)
    t_est = np.arange(1001) * 0.01
    est = np.column_stack([1.1 * t_est, 0.05 * np.sin(2 * math.pi * 5.0 * t_est)])
    estimate = _track(t_est, est)
    truth = _track(t_gt, np.column_stack([t_gt, np.zeros(11)]))
    assert estimate.path_length_m > 12.0  # the raw 100 Hz length is inflated by the wiggle
    m = evaluate_track(estimate, truth, rte_window_s=5.0)
    assert m.n_epochs == 11
    assert m.alignment_angle_rad == pytest.approx(0.0, abs=1e-9)
    # Errors 0.1 k at t = k: PRMSE = 0.1 sqrt(mean k²) = 0.1 sqrt(385 / 11).
    assert m.prmse_m == pytest.approx(0.1 * math.sqrt(385.0 / 11.0), rel=1e-9)
    assert m.ate.mean == pytest.approx(0.5)
    assert m.length_est_m == pytest.approx(11.0)
    assert m.ade_m == pytest.approx(1.0)
    assert m.ade_pct == pytest.approx(10.0)
    assert m.fde_m == pytest.approx(1.0)
    assert m.fde_pct == pytest.approx(10.0)
    # RTE over 5 s: every pair (i, i + 5) has e = 5.5 - 5 = 0.5 m.
    assert m.rte_m == pytest.approx(0.5)


def test_rte_pairs_skip_a_missing_epoch() -> None:
    t_s = np.array([0.0, 1, 2, 3, 4, 5, 6, 8, 9, 10])  # epoch 7 missing
    i, j = rte_pairs(t_s, 5.0)
    np.testing.assert_array_equal(t_s[i], [0, 1, 3, 4, 5])
    np.testing.assert_array_equal(t_s[j], [5, 6, 8, 9, 10])


def test_rte_hand_case_and_short_track() -> None:
    # GT north 1 m/s; the estimate has a 2 m east error appearing at t = 6 s only.
    t_s = np.arange(11, dtype=float)
    gt = np.column_stack([t_s, np.zeros(11)])
    est = gt.copy()
    est[6, 1] = 2.0
    matched = MatchedTracks(t_s=t_s, est_m=est, gt_m=gt)
    # Window 4 s: pairs (0,4) .. (6,10); e = 2 for pairs (2,6) and (6,10) -> sqrt(8 / 7).
    m = evaluate_matched(matched, alignment="endpoint", rte_window_s=4.0)
    assert m.rte_m == pytest.approx(math.sqrt(8.0 / 7.0))
    assert evaluate_matched(matched, alignment="endpoint", rte_window_s=10.0).rte_m == 0.0
    short = evaluate_matched(matched, alignment="endpoint", rte_window_s=11.0)
    assert short.rte_m is None
    assert short.rte_window_s == 11.0


# ------------------------------------------------------------------ serialisation


def test_to_json_has_every_field_no_nan_and_round_trips(tmp_path: Path) -> None:
    estimate, truth = _square_tracks()
    results = [
        evaluate_track(estimate, truth, alignment=mode, rte_window_s=window)
        for mode in ALIGNMENTS
        for window in (10.0, 100.0)
    ]
    path = tmp_path / "metrics.json"
    path.write_text(json.dumps([r.to_json() for r in results], allow_nan=False))
    loaded = json.loads(path.read_text())
    field_names = set(TrajectoryMetrics.__dataclass_fields__)
    for obj, result in zip(loaded, results, strict=True):
        assert set(obj) == field_names
        assert set(obj["ate"]) == set(ErrorStats.__dataclass_fields__)
        assert isinstance(obj["n_epochs"], int)
        assert isinstance(obj["alignment"], str)
        assert TrajectoryMetrics.from_json(obj) == result
    assert loaded[1]["rte_m"] is None
    assert loaded[0]["rte_m"] is not None
    assert "NaN" not in path.read_text()
