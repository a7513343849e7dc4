"""Random piecewise paths: segments, and smooth level profiles built from them.

A path is a sequence of segments (straight, arc, sharp turn, stop, sniff) drawn from a
numpy Generator. Each segment sets the *levels* of a few channels — speed, turn rate,
nose-down pitch, rocking amplitude, terrain grade — and each level changes at the
segment's start through a quintic smooth-step of its own duration τ:

    c(t) = c_{j−1} + (c_j − c_{j−1}) S((t − t_j) / τ_j),   S(x) = 6x⁵ − 15x⁴ + 10x³,

with j the last segment starting at or before t. The profile is C² (continuous up to its
second derivative). The integral of a profile (heading from turn rate) is analytic:

    ∫₀ᵗ c = C(t_j) + c_{j−1} (t − t_j) + (c_j − c_{j−1}) τ_j I((t − t_j)/τ_j),

I(x) = ∫₀ˣ S (x⁶ − 3x⁵ + 2.5x⁴ on [0, 1], x − ½ beyond). The first segment is the
stationary start: all levels zero, and nothing changes before it ends.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from dogdr.sim.config import GaitParams, PathParams
from dogdr.sim.jet import Jet, smoothstep, smoothstep_integral, smoothstep_value

FloatArray = NDArray[np.float64]
_DEG = math.pi / 180.0

KINDS = ("straight", "arc", "sharp_turn", "stop", "sniff")


@dataclass(frozen=True)
class StepProfile:
    """A C² piecewise-constant profile: ``levels[j]`` reached at ``knots_s[j] + taus_s[j]``.

    ``knots_s[0]`` is 0 and ``levels[0]`` holds from t = 0 (no transition there).
    """

    knots_s: FloatArray
    levels: FloatArray
    taus_s: FloatArray

    def _locate(self, t_s: FloatArray) -> tuple[NDArray[np.intp], FloatArray, FloatArray]:
        j = np.searchsorted(self.knots_s, t_s, side="right") - 1
        j = np.clip(j, 0, len(self.knots_s) - 1)
        previous = np.concatenate([self.levels[:1], self.levels[:-1]])
        x = (t_s - self.knots_s[j]) / self.taus_s[j]
        return j, previous, x

    def jet(self, t_s: FloatArray) -> Jet:
        """c(t), c'(t), c''(t) at ``t_s``."""
        j, previous, x = self._locate(t_s)
        step = self.levels[j] - previous[j]
        inside = (x > 0.0) & (x < 1.0)
        s0, s1, s2 = smoothstep(np.clip(x, 0.0, 1.0))
        tau = self.taus_s[j]
        first = np.where(inside, s1, 0.0) * step / tau
        second = np.where(inside, s2, 0.0) * step / (tau * tau)
        return Jet(previous[j] + step * s0, first, second)

    def value(self, t_s: FloatArray) -> FloatArray:
        """c(t) at ``t_s``."""
        j, previous, x = self._locate(t_s)
        return previous[j] + (self.levels[j] - previous[j]) * smoothstep_value(x)

    def integral(self, t_s: FloatArray) -> FloatArray:
        """∫₀ᵗ c(t') dt' at ``t_s``."""
        previous = np.concatenate([self.levels[:1], self.levels[:-1]])
        span = np.diff(self.knots_s)
        x_end = span / self.taus_s[:-1]
        pieces = previous[:-1] * span + (self.levels[:-1] - previous[:-1]) * self.taus_s[
            :-1
        ] * smoothstep_integral(x_end)
        at_knots = np.concatenate([[0.0], np.cumsum(pieces)])
        j, prev, x = self._locate(t_s)
        return (
            at_knots[j]
            + prev[j] * (t_s - self.knots_s[j])
            + (self.levels[j] - prev[j]) * self.taus_s[j] * smoothstep_integral(x)
        )


@dataclass(frozen=True)
class PathProfiles:
    """The level profiles of one random path, and its segment list for inspection.

    Attributes:
        speed_mps: gait speed level (before the slow fluctuation).
        turn_rate_rps: path turn rate; the heading is ψ₀ + its integral (+ weave).
        sniff_pitch_rad: extra body pitch while sniffing (negative: nose down).
        rock_rad: rocking amplitude while sniffing.
        grade: terrain grade (rise over run) along the path.
        heading0_rad: the initial heading ψ₀.
        kinds: the kind of each segment ("stationary" first).
    """

    speed_mps: StepProfile
    turn_rate_rps: StepProfile
    sniff_pitch_rad: StepProfile
    rock_rad: StepProfile
    grade: StepProfile
    heading0_rad: float
    kinds: tuple[str, ...]


@dataclass
class _Segment:
    kind: str
    duration_s: float
    speed_mps: float
    turn_rate_rps: float
    sniff_pitch_rad: float
    rock_rad: float
    grade: float


def _uniform(rng: np.random.Generator, bounds: tuple[float, float]) -> float:
    return float(rng.uniform(bounds[0], bounds[1]))


def _moving_speed(rng: np.random.Generator, gait: GaitParams) -> float:
    """A speed level from a randomly chosen gait, kept inside the band after fluctuation."""
    weights = np.array([c.weight for c in gait.speed_classes], dtype=np.float64)
    index = int(rng.choice(len(weights), p=weights / weights.sum()))
    low, high = gait.speed_classes[index].speed_range_mps
    band_low, band_high = gait.speed_range_mps
    low = max(low, band_low / (1.0 - gait.speed_fluctuation))
    high = min(high, band_high / (1.0 + gait.speed_fluctuation))
    return _uniform(rng, (low, max(low, high)))


def _draw_segment(
    rng: np.random.Generator, kind: str, gait: GaitParams, path: PathParams
) -> _Segment:
    grade = _uniform(rng, (-path.grade_max, path.grade_max))
    sign = float(rng.choice([-1.0, 1.0]))
    if kind in ("stop", "sniff"):
        sniff = kind == "sniff"
        duration = _uniform(rng, path.sniff_duration_s if sniff else path.stop_duration_s)
        return _Segment(
            kind,
            duration,
            0.0,
            sign * _uniform(rng, path.sniff_turn_rate_dps) * _DEG if sniff else 0.0,
            -_uniform(rng, path.sniff_pitch_deg) * _DEG if sniff else 0.0,
            _uniform(rng, path.sniff_rock_deg) * _DEG if sniff else 0.0,
            grade,
        )
    speed = _moving_speed(rng, gait)
    if kind == "sharp_turn":
        speed = min(speed, path.sharp_turn_max_speed_mps)
        rate = _uniform(rng, path.sharp_turn_rate_dps) * _DEG
        rate = min(rate, path.max_lateral_acc_mps2 / speed)
        duration = _uniform(rng, path.sharp_turn_angle_deg) * _DEG / rate
        duration = max(duration, 2.0 * path.turn_transition_s[1])
        return _Segment(kind, duration, speed, sign * rate, 0.0, 0.0, grade)
    rate = 0.0
    if kind == "arc":
        rate = min(_uniform(rng, path.arc_turn_rate_dps) * _DEG, path.max_lateral_acc_mps2 / speed)
    return _Segment(
        kind, _uniform(rng, path.move_duration_s), speed, sign * rate, 0.0, 0.0, grade
    )


def _draw_segments(
    rng: np.random.Generator,
    duration_s: float,
    stationary_s: float,
    gait: GaitParams,
    path: PathParams,
) -> list[_Segment]:
    weights = np.asarray(path.kind_weights, dtype=np.float64)
    # no zero-length segment: without a stationary start the first move holds from t = 0
    segments = (
        [_Segment("stationary", stationary_s, 0.0, 0.0, 0.0, 0.0, 0.0)] if stationary_s > 0 else []
    )
    elapsed = stationary_s
    previous = "stationary"
    while elapsed < duration_s:
        kind = KINDS[int(rng.choice(len(KINDS), p=weights / weights.sum()))]
        if kind in ("stop", "sniff") and previous in ("stop", "sniff", "stationary"):
            kind = "straight"  # never two standing segments in a row
        segment = _draw_segment(rng, kind, gait, path)
        segments.append(segment)
        elapsed += segment.duration_s
        previous = kind
    return segments


def _transition_s(rng: np.random.Generator, bounds: tuple[float, float], room_s: float) -> float:
    """A transition duration from ``bounds``, at most 90 % of the segment it starts."""
    return min(_uniform(rng, bounds), 0.9 * room_s)


def random_path(
    rng: np.random.Generator,
    duration_s: float,
    stationary_s: float,
    gait: GaitParams,
    path: PathParams,
) -> PathProfiles:
    """Draw a random path of at least ``duration_s`` seconds that starts standing still."""
    segments = _draw_segments(rng, duration_s, stationary_s, gait, path)
    starts = np.concatenate([[0.0], np.cumsum([s.duration_s for s in segments])[:-1]])
    durations = np.array([s.duration_s for s in segments])
    speed_tau = np.array([_transition_s(rng, path.speed_transition_s, d) for d in durations])
    turn_tau = np.array([_transition_s(rng, path.turn_transition_s, d) for d in durations])
    slow_tau = np.array([_transition_s(rng, (1.0, 2.0), d) for d in durations])

    def profile(attribute: str, taus: FloatArray) -> StepProfile:
        levels = np.array([getattr(s, attribute) for s in segments], dtype=np.float64)
        return StepProfile(starts, levels, taus)

    return PathProfiles(
        speed_mps=profile("speed_mps", speed_tau),
        turn_rate_rps=profile("turn_rate_rps", turn_tau),
        sniff_pitch_rad=profile("sniff_pitch_rad", slow_tau),
        rock_rad=profile("rock_rad", slow_tau),
        grade=profile("grade", slow_tau),
        heading0_rad=float(rng.uniform(-math.pi, math.pi)),
        kinds=tuple(s.kind for s in segments),
    )
