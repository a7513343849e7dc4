"""Per-sample times for IMU logs whose timestamps are whole seconds.

Some DogMotion exports stamp every sample with the whole second it fell in: about 125 rows
share one value. Some scripts truncated the host time (``floor``: a stamp s covers
[s, s + 1)), one rounded it (``nearest``: a stamp s covers [s − 0.5, s + 0.5)).

Method (:func:`rebuild_whole_second_times`):

1. Rows with the same stamp form a group k with ``c_k`` samples; the group's second starts at
   B_k = s_k (floor) or B_k = s_k − 0.5 (nearest).
2. Inside a group samples are spaced at the nominal period T = 1/f_nom, or 1/c_k when a
   second holds more than f_nom samples, and centred in their slot: t = B_k + (j + ½)·T.
   Every group stays inside its own second, so times increase strictly and continue across
   seconds with a step close to T.
3. The first group is usually partial (the log started mid-second): its samples are placed
   backwards from the next second's start, ending at B_1 − T/2. The last group is placed
   forwards from its start, like an interior group.

Worst-case timing error: T/2 (4 ms at 125 Hz) for a second that holds f_nom samples at the
nominal rate, plus (f_nom − c_k)/f_nom s for a second that holds c_k < f_nom samples,
because where in that second the missing samples were lost is unknown. A wrong rounding
convention shifts all times by 0.5 s, which is why it is an explicit option.
:func:`worst_case_error_s` reports the bound for a given file.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
StampRounding = Literal["floor", "nearest"]
STAMP_ROUNDINGS: tuple[StampRounding, ...] = ("floor", "nearest")


def is_whole_second(stamps_s: FloatArray) -> bool:
    """True when every stamp is an integer and stamps repeat (many rows share one second)."""
    if len(stamps_s) < 2 or not np.all(stamps_s == np.round(stamps_s)):
        return False
    return len(np.unique(stamps_s)) < len(stamps_s) / 2


def group_counts(stamps_s: FloatArray) -> tuple[IntArray, IntArray]:
    """Start index and length of each run of equal stamps (stamps must be non-decreasing)."""
    starts = np.concatenate([[0], np.flatnonzero(np.diff(stamps_s)) + 1]).astype(np.int64)
    counts = np.diff(np.concatenate([starts, [len(stamps_s)]])).astype(np.int64)
    return starts, counts


def second_start_s(stamp_s: FloatArray, rounding: StampRounding) -> FloatArray:
    """B = s for truncated stamps, B = s − 0.5 for stamps rounded to the nearest second."""
    return stamp_s - (0.5 if rounding == "nearest" else 0.0)


def rebuild_whole_second_times(
    stamps_s: FloatArray, nominal_rate_hz: float, rounding: StampRounding
) -> FloatArray:
    """Per-sample times t = B_k + (j + ½)·T_k for whole-second stamps (module docstring).

    Args:
        stamps_s: whole-second stamps, non-decreasing, shape (N,).
        nominal_rate_hz: the logger's configured rate f_nom.
        rounding: how the logger turned time into whole seconds.
    Returns:
        Strictly increasing times in seconds on the same clock as the stamps, shape (N,).
    """
    starts, counts = group_counts(stamps_s)
    group = np.repeat(np.arange(len(starts)), counts)
    within = np.arange(len(stamps_s)) - starts[group]
    period_s = 1.0 / np.maximum(counts, nominal_rate_hz)
    begin_s = second_start_s(stamps_s[starts], rounding)
    times = begin_s[group] + (within + 0.5) * period_s[group]
    if len(starts) > 1:
        first = group == 0
        times[first] = begin_s[1] - (counts[0] - within[first] - 0.5) * period_s[0]
    return times.astype(np.float64)


def worst_case_error_s(stamps_s: FloatArray, nominal_rate_hz: float) -> float:
    """Bound on the rebuilt times' error: T/2 + max_k (f_nom − c_k)/f_nom over full seconds."""
    _, counts = group_counts(stamps_s)
    inner = counts[1:-1]
    missing = float(np.max(nominal_rate_hz - inner, initial=0.0)) / nominal_rate_hz
    return 0.5 / nominal_rate_hz + max(missing, 0.0)
