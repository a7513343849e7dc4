"""Trajectory error metrics: PRMSE, ADE, FDE, ATE statistics and RTE, after alignment.

Method (DESIGN.md §1 "Metrics" and §4 "Initial heading"):

1. **Time matching** (:func:`match_tracks`). The metrics are evaluated at the
   ground-truth epochs that lie inside the estimate's time span; the estimate (usually at
   IMU rate) is linearly interpolated to those epochs (GNSS truth is usually at 1 Hz).
   Only the horizontal components (north, east) are used, even for 3-D tracks.
2. **Alignment** (:func:`alignment_angle_rad`, :func:`apply_alignment`). An estimator starts
   at heading psi = 0 (or a heading its user gives). The evaluator translates the estimate
   so that at the first matched epoch it coincides with the ground truth (the known
   initial position), then rotates it about that start point by an angle theta chosen by
   one of three modes, identical for every method:

   - ``"start"`` (default, the honest one): the direction from the start point to the
     first point whose cumulative path length reaches D metres (``start_distance_m``,
     10 m by default), for the estimate and for the truth; theta = psi_GT - psi_est.
   - ``"endpoint"``: the start-to-end directions; this uses ground truth at the end of the
     run, as the paper's authors do, and is for comparing with their tables only.
   - ``"fit"``: the rotation about the start point that minimises PRMSE (closed-form 2-D
     Procrustes); an upper bound on what any initial heading could give.

   This is the one documented use of ground truth in evaluation; every result carries
   its mode.
3. **Errors** (:func:`evaluate_track`): PRMSE (= ATE RMSE), ATE statistics in the style of
   evo, ADE (path-length difference), FDE (final error) and RoNIN-style RTE over windows.
   Percentages are of the ground-truth path length l_GT.

Conventions: positions are (north, east) in metres; a heading psi is measured from north
towards east, psi = atan2(east, north); a rotation by theta adds theta to every heading:
R(theta) = [[cos theta, -sin theta], [sin theta, cos theta]] acting on (north, east)
column vectors. Angles are wrapped to [-pi, pi]. Every returned number is finite: a
quantity that cannot be computed is ``None`` (RTE of a track shorter than its window) or
raises :class:`dogdr.DataError` (no time overlap, a track that never moves, l_GT = 0).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, fields
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from dogdr.data import Track, horizontal_path_length_m
from dogdr.errors import DataError

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
Alignment = Literal["start", "endpoint", "fit"]
ALIGNMENTS: tuple[Alignment, ...] = ("start", "endpoint", "fit")

DEFAULT_START_DISTANCE_M = 10.0
DEFAULT_RTE_WINDOW_S = 60.0

_TIME_TOLERANCE_S = 1e-6
"""Slack when comparing epochs (GT epoch at an estimate's span edge, RTE window ends)."""
_LENGTH_REL_TOLERANCE = 1e-9
"""Relative slack when testing whether a cumulative path length reaches D."""
_MIN_DISPLACEMENT_M = 1e-9
"""A direction needs a displacement longer than this."""

logger = logging.getLogger("dogdr")


# --------------------------------------------------------------------------- matching


@dataclass(frozen=True, eq=False)
class MatchedTracks:
    """Estimate and ground truth at common epochs, horizontal only.

    Attributes:
        t_s: the common epochs in seconds, shape (N,), N >= 2, strictly increasing
            (ground-truth epochs inside the estimate's time span).
        est_m: the estimate at those epochs, (north, east) metres, shape (N, 2).
        gt_m: the ground truth at those epochs, (north, east) metres, shape (N, 2).
        est_source: where the estimate came from (used in error messages).
        gt_source: where the ground truth came from (used in error messages).
    """

    t_s: FloatArray
    est_m: FloatArray
    gt_m: FloatArray
    est_source: str = "<estimate>"
    gt_source: str = "<ground truth>"

    @property
    def n_epochs(self) -> int:
        return len(self.t_s)

    @property
    def duration_s(self) -> float:
        return float(self.t_s[-1] - self.t_s[0])

    @property
    def period_s(self) -> float:
        """Median interval between matched epochs (the ground-truth period), seconds."""
        return float(np.median(np.diff(self.t_s)))


def match_tracks(estimate: Track, ground_truth: Track) -> MatchedTracks:
    """Evaluate both tracks at the ground-truth epochs inside the estimate's time span.

    Epochs: t_k ∈ {t_GT : t_est,0 - ε <= t_GT <= t_est,M-1 + ε} (ε = 1 µs).
    Estimate: p̂(t_k) = p̂_m + (t_k - t_m) / (t_{m+1} - t_m) · (p̂_{m+1} - p̂_m) for
    t_m <= t_k <= t_{m+1} (linear interpolation per axis), horizontal (north, east) only.

    Raises:
        DataError: fewer than 2 common epochs (the tracks do not overlap in time).
    """
    t_gt = ground_truth.t_s
    t_est = estimate.t_s
    inside = (t_gt >= t_est[0] - _TIME_TOLERANCE_S) & (t_gt <= t_est[-1] + _TIME_TOLERANCE_S)
    if np.count_nonzero(inside) < 2:
        raise DataError(
            f"the estimate (t = {t_est[0]:.3f}..{t_est[-1]:.3f} s) and the ground truth "
            f"({ground_truth.source}, t = {t_gt[0]:.3f}..{t_gt[-1]:.3f} s) do not overlap in "
            f"time: {np.count_nonzero(inside)} common epoch(s), at least 2 needed",
            source=estimate.source,
            field="t_s",
        )
    t_s = t_gt[inside]
    est_ne = estimate.north_east_m
    est_m = np.column_stack([np.interp(t_s, t_est, est_ne[:, axis]) for axis in range(2)])
    return MatchedTracks(
        t_s=t_s.copy(),
        est_m=est_m,
        gt_m=ground_truth.north_east_m[inside].copy(),
        est_source=estimate.source,
        gt_source=ground_truth.source,
    )


# --------------------------------------------------------------------------- alignment


def wrap_angle_rad(angle_rad: float) -> float:
    """Wrap an angle to [-pi, pi]: theta - 2 pi · round(theta / (2 pi))."""
    return math.remainder(angle_rad, 2.0 * math.pi)


def heading_rad(vector_ne_m: FloatArray) -> float:
    """Heading of a horizontal vector, from north towards east: psi = atan2(east, north)."""
    return math.atan2(float(vector_ne_m[1]), float(vector_ne_m[0]))


def rotation_matrix(angle_rad: float) -> FloatArray:
    """R(theta) = [[cos theta, -sin theta], [sin theta, cos theta]] on (north, east).

    R(theta) adds theta to the heading of every vector it rotates.
    """
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[c, -s], [s, c]])


def cumulative_length_m(pos_m: FloatArray) -> FloatArray:
    """L_k = Σ_{i=1..k} ||p_i - p_{i-1}||, L_0 = 0; shape (N,)."""
    steps_m = np.linalg.norm(np.diff(pos_m, axis=0), axis=1)
    return np.concatenate([[0.0], np.cumsum(steps_m)])


def start_direction_index(pos_m: FloatArray, start_distance_m: float) -> int:
    """k* = min{k : L_k >= D}, the first point whose cumulative path length reaches D.

    When the track never travels D metres, k* is its farthest-along point (the first
    index where L_k reaches its total length L_{N-1}); a warning says so.
    """
    length_m = cumulative_length_m(pos_m)
    reached = length_m >= start_distance_m * (1.0 - _LENGTH_REL_TOLERANCE)
    if reached.any():
        return int(np.argmax(reached))
    logger.warning(
        "start alignment: the track travels only %.3f m, less than D = %.3f m; its "
        "farthest-along point is used for the initial direction",
        length_m[-1],
        start_distance_m,
    )
    return int(np.argmax(length_m >= length_m[-1]))


def _direction_rad(displacement_m: FloatArray, *, what: str, source: str) -> float:
    if float(np.linalg.norm(displacement_m)) <= _MIN_DISPLACEMENT_M:
        raise DataError(
            f"{what} has no direction: the track does not move away from its start point",
            source=source,
            field="pos_m",
        )
    return heading_rad(displacement_m)


def start_angle_rad(matched: MatchedTracks, start_distance_m: float) -> float:
    """theta = psi_GT - psi_est, psi = heading of (p_{k*} - p_0), k* from D metres of path.

    k* is found separately on each track (:func:`start_direction_index`).
    """
    k_gt = start_direction_index(matched.gt_m, start_distance_m)
    k_est = start_direction_index(matched.est_m, start_distance_m)
    what = f"the direction over the first {start_distance_m:g} m"
    psi_gt = _direction_rad(
        matched.gt_m[k_gt] - matched.gt_m[0], what=what, source=matched.gt_source
    )
    psi_est = _direction_rad(
        matched.est_m[k_est] - matched.est_m[0], what=what, source=matched.est_source
    )
    return wrap_angle_rad(psi_gt - psi_est)


def endpoint_angle_rad(matched: MatchedTracks) -> float:
    """theta = psi(p_{N-1} - p_0) - psi(p̂_{N-1} - p̂_0): start-to-end directions."""
    what = "the start-to-end direction"
    psi_gt = _direction_rad(
        matched.gt_m[-1] - matched.gt_m[0], what=what, source=matched.gt_source
    )
    psi_est = _direction_rad(
        matched.est_m[-1] - matched.est_m[0], what=what, source=matched.est_source
    )
    return wrap_angle_rad(psi_gt - psi_est)


def fit_angle_rad(matched: MatchedTracks) -> float:
    """theta = argmin Σ_k ||R(theta) e_k - g_k||² = atan2(Σ cross(e_k, g_k), Σ e_k · g_k).

    e_k = p̂_k - p̂_0, g_k = p_k - p_0 (relative to the start points), and
    cross(e, g) = e_n g_e - e_e g_n. A degenerate case (all sums zero) gives theta = 0.
    """
    e_m = matched.est_m - matched.est_m[0]
    g_m = matched.gt_m - matched.gt_m[0]
    cross_m2 = float(np.sum(e_m[:, 0] * g_m[:, 1] - e_m[:, 1] * g_m[:, 0]))
    dot_m2 = float(np.sum(e_m * g_m))
    return math.atan2(cross_m2, dot_m2)


def alignment_angle_rad(
    matched: MatchedTracks,
    mode: Alignment,
    *,
    start_distance_m: float = DEFAULT_START_DISTANCE_M,
) -> float:
    """The rotation theta (radians, in [-pi, pi]) to apply to the estimate about its start.

    ``"start"``: :func:`start_angle_rad` (D = ``start_distance_m``);
    ``"endpoint"``: :func:`endpoint_angle_rad`; ``"fit"``: :func:`fit_angle_rad`.

    Raises:
        ValueError: unknown mode or a non-positive ``start_distance_m``.
        DataError: a track with no direction (it never moves away from its start).
    """
    if mode == "start":
        _check_positive(start_distance_m, "start_distance_m")
        return start_angle_rad(matched, start_distance_m)
    if mode == "endpoint":
        return endpoint_angle_rad(matched)
    if mode == "fit":
        return fit_angle_rad(matched)
    raise ValueError(f"alignment {mode!r} is not one of {ALIGNMENTS}")


def apply_alignment(matched: MatchedTracks, angle_rad: float) -> MatchedTracks:
    """p̂'_k = p_0 + R(theta) (p̂_k - p̂_0): translate to the GT start, rotate about it.

    The ground truth is returned unchanged.
    """
    rotated_m = (matched.est_m - matched.est_m[0]) @ rotation_matrix(angle_rad).T
    return MatchedTracks(
        t_s=matched.t_s,
        est_m=matched.gt_m[0] + rotated_m,
        gt_m=matched.gt_m,
        est_source=matched.est_source,
        gt_source=matched.gt_source,
    )


# --------------------------------------------------------------------------- errors


@dataclass(frozen=True)
class ErrorStats:
    """Statistics of per-epoch errors d_k in metres, in the style of evo.

    rmse = sqrt(mean d_k²), mean, median, std (population, ddof = 0), max, min.
    """

    rmse: float
    mean: float
    median: float
    std: float
    max: float
    min: float

    @classmethod
    def from_errors(cls, errors_m: FloatArray) -> ErrorStats:
        """Statistics of a non-empty 1-D array of errors in metres."""
        return cls(
            rmse=float(np.sqrt(np.mean(errors_m**2))),
            mean=float(np.mean(errors_m)),
            median=float(np.median(errors_m)),
            std=float(np.std(errors_m)),
            max=float(np.max(errors_m)),
            min=float(np.min(errors_m)),
        )

    def to_json(self) -> dict[str, float]:
        return {f.name: _finite(getattr(self, f.name), f.name) for f in fields(self)}

    @classmethod
    def from_json(cls, obj: dict[str, Any]) -> ErrorStats:
        return cls(**{f.name: float(obj[f.name]) for f in fields(cls)})


def position_errors_m(matched: MatchedTracks) -> FloatArray:
    """d_k = ||p_k - p̂_k|| at every matched epoch, shape (N,)."""
    return np.asarray(np.linalg.norm(matched.gt_m - matched.est_m, axis=1), dtype=np.float64)


def prmse_m(matched: MatchedTracks) -> float:
    """PRMSE = sqrt(mean_k ||p_k - p̂_k||²) over the matched epochs (= ATE RMSE)."""
    return float(np.sqrt(np.mean(np.sum((matched.gt_m - matched.est_m) ** 2, axis=1))))


def ade_m(matched: MatchedTracks) -> float:
    """ADE = |l_GT - l_est|, l = Σ_k ||p_k - p_{k-1}|| over the matched epochs.

    Both lengths use the same epochs, so an estimate's IMU-rate wiggles between
    ground-truth epochs do not inflate its length.
    """
    return abs(horizontal_path_length_m(matched.gt_m) - horizontal_path_length_m(matched.est_m))


def fde_m(matched: MatchedTracks) -> float:
    """FDE = ||p_{N-1} - p̂_{N-1}||, the error at the last matched epoch."""
    return float(np.linalg.norm(matched.gt_m[-1] - matched.est_m[-1]))


def percent_of_length(value_m: float, length_gt_m: float, *, source: str) -> float:
    """value / l_GT · 100.

    Raises:
        DataError: l_GT == 0 (a relative error cannot be expressed).
    """
    if not length_gt_m > 0.0:
        raise DataError(
            "the ground truth has zero path length over the matched epochs: relative "
            "errors (% of l_GT) cannot be expressed",
            source=source,
            field="pos_m",
        )
    return value_m / length_gt_m * 100.0


def rte_pairs(t_s: FloatArray, window_s: float) -> tuple[IntArray, IntArray]:
    """Epoch pairs (i, j) for RTE: j = min{j : t_j >= t_i + W}, kept if t_j - (t_i + W) <= T/2.

    T is the median interval of ``t_s`` (the ground-truth period); comparisons allow
    1 µs of slack for floating-point time stamps.
    """
    if len(t_s) < 2:
        empty = np.zeros(0, dtype=np.int64)
        return empty, empty
    half_period_s = 0.5 * float(np.median(np.diff(t_s)))
    target_s = t_s + window_s
    j = np.searchsorted(t_s, target_s - _TIME_TOLERANCE_S, side="left").astype(np.int64)
    i = np.arange(len(t_s), dtype=np.int64)
    has_j = j < len(t_s)
    i, j = i[has_j], j[has_j]
    close = t_s[j] - target_s[i] <= half_period_s + _TIME_TOLERANCE_S
    return i[close], j[close]


def rte_m(matched: MatchedTracks, window_s: float) -> float | None:
    """RTE = sqrt(mean_(i,j) e_ij²), e_ij = ||(p̂_j - p̂_i) - (p_j - p_i)||, RoNIN style.

    Pairs (i, j) span ``window_s`` seconds (:func:`rte_pairs`). ``None`` when no pair
    exists (the matched track is shorter than the window); never NaN.
    """
    i, j = rte_pairs(matched.t_s, window_s)
    if len(i) == 0:
        return None
    delta_m = (matched.est_m[j] - matched.est_m[i]) - (matched.gt_m[j] - matched.gt_m[i])
    return float(np.sqrt(np.mean(np.sum(delta_m**2, axis=1))))


# --------------------------------------------------------------------------- result


@dataclass(frozen=True)
class TrajectoryMetrics:
    """Errors of one estimated trajectory against ground truth, labelled with the alignment.

    Attributes:
        alignment: the initial-heading alignment mode ("start", "endpoint" or "fit").
        alignment_angle_rad: the rotation theta applied to the estimate about its start.
        start_distance_m: D of the "start" mode (recorded for every mode).
        prmse_m, prmse_pct: sqrt(mean ||p_k - p̂_k||²), metres and % of l_GT.
        ade_m, ade_pct: |l_GT - l_est|, metres and % of l_GT.
        fde_m, fde_pct: ||p_{N-1} - p̂_{N-1}||, metres and % of l_GT.
        length_gt_m, length_est_m: path lengths over the matched epochs.
        duration_s: time span of the matched epochs.
        n_epochs: number of matched epochs.
        ate: statistics of the per-epoch errors ||p_k - p̂_k|| (ate.rmse == prmse_m).
        rte_m: relative trajectory error over ``rte_window_s`` windows, or None when the
            matched track is shorter than the window.
        rte_window_s: the RTE window in seconds.
    """

    alignment: Alignment
    alignment_angle_rad: float
    start_distance_m: float
    prmse_m: float
    prmse_pct: float
    ade_m: float
    ade_pct: float
    fde_m: float
    fde_pct: float
    length_gt_m: float
    length_est_m: float
    duration_s: float
    n_epochs: int
    ate: ErrorStats
    rte_m: float | None
    rte_window_s: float

    def to_json(self) -> dict[str, Any]:
        """Plain str/int/float/None values (``ate`` as a nested dict); no NaN anywhere."""
        out: dict[str, Any] = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, ErrorStats):
                out[f.name] = value.to_json()
            elif value is None or isinstance(value, str):
                out[f.name] = value
            elif isinstance(value, int) and not isinstance(value, bool):
                out[f.name] = int(value)
            else:
                out[f.name] = _finite(value, f.name)
        return out

    @classmethod
    def from_json(cls, obj: dict[str, Any]) -> TrajectoryMetrics:
        """Inverse of :meth:`to_json`."""
        alignment = obj["alignment"]
        if alignment not in ALIGNMENTS:
            raise DataError(
                f"alignment {alignment!r} is not one of {ALIGNMENTS}", field="alignment"
            )
        rte = obj["rte_m"]
        return cls(
            alignment=alignment,
            alignment_angle_rad=float(obj["alignment_angle_rad"]),
            start_distance_m=float(obj["start_distance_m"]),
            prmse_m=float(obj["prmse_m"]),
            prmse_pct=float(obj["prmse_pct"]),
            ade_m=float(obj["ade_m"]),
            ade_pct=float(obj["ade_pct"]),
            fde_m=float(obj["fde_m"]),
            fde_pct=float(obj["fde_pct"]),
            length_gt_m=float(obj["length_gt_m"]),
            length_est_m=float(obj["length_est_m"]),
            duration_s=float(obj["duration_s"]),
            n_epochs=int(obj["n_epochs"]),
            ate=ErrorStats.from_json(obj["ate"]),
            rte_m=None if rte is None else float(rte),
            rte_window_s=float(obj["rte_window_s"]),
        )


def evaluate_matched(
    matched: MatchedTracks,
    *,
    alignment: Alignment = "start",
    start_distance_m: float = DEFAULT_START_DISTANCE_M,
    rte_window_s: float = DEFAULT_RTE_WINDOW_S,
) -> TrajectoryMetrics:
    """All metrics of already matched tracks: align (translate + rotate), then measure."""
    _check_positive(start_distance_m, "start_distance_m")
    _check_positive(rte_window_s, "rte_window_s")
    angle_rad = alignment_angle_rad(matched, alignment, start_distance_m=start_distance_m)
    aligned = apply_alignment(matched, angle_rad)
    length_gt_m = horizontal_path_length_m(aligned.gt_m)
    source = aligned.gt_source
    prmse = prmse_m(aligned)
    ade = ade_m(aligned)
    fde = fde_m(aligned)
    return TrajectoryMetrics(
        alignment=alignment,
        alignment_angle_rad=angle_rad,
        start_distance_m=float(start_distance_m),
        prmse_m=prmse,
        prmse_pct=percent_of_length(prmse, length_gt_m, source=source),
        ade_m=ade,
        ade_pct=percent_of_length(ade, length_gt_m, source=source),
        fde_m=fde,
        fde_pct=percent_of_length(fde, length_gt_m, source=source),
        length_gt_m=length_gt_m,
        length_est_m=horizontal_path_length_m(aligned.est_m),
        duration_s=aligned.duration_s,
        n_epochs=aligned.n_epochs,
        ate=ErrorStats.from_errors(position_errors_m(aligned)),
        rte_m=rte_m(aligned, rte_window_s),
        rte_window_s=float(rte_window_s),
    )


def evaluate_track(
    estimate: Track,
    ground_truth: Track,
    *,
    alignment: Alignment = "start",
    start_distance_m: float = DEFAULT_START_DISTANCE_M,
    rte_window_s: float = DEFAULT_RTE_WINDOW_S,
) -> TrajectoryMetrics:
    """Match the tracks in time (:func:`match_tracks`), align, and compute every metric.

    Raises:
        DataError: no time overlap, a track with no direction for the alignment, or a
            ground truth of zero path length.
        ValueError: an unknown alignment or a non-positive distance/window.
    """
    return evaluate_matched(
        match_tracks(estimate, ground_truth),
        alignment=alignment,
        start_distance_m=start_distance_m,
        rte_window_s=rte_window_s,
    )


# --------------------------------------------------------------------------- helpers


def _check_positive(value: float, name: str) -> None:
    if not (math.isfinite(value) and value > 0.0):
        raise ValueError(f"{name} must be a positive finite number, got {value!r}")


def _finite(value: float, name: str) -> float:
    number = float(value)
    if not math.isfinite(number):
        raise ValueError(f"metric {name} is not finite ({number!r}): this is a bug")
    return number
