"""Result files: results.json, results.md (the paper's table layout) and track figures.

Figures are drawn with matplotlib's object API (a Figure and its Agg canvas, no pyplot,
no display needed): ground truth and every method,
equal axes in metres, the start marked. A method that wanders far beyond the ground truth
(the INS baseline drifts by kilometres) would shrink the truth to a dot, so the axes are
set by the truth and the methods that stay within 3 times its extent; the others are drawn
clipped and labelled "off scale". Every file is written atomically.
"""

from __future__ import annotations

import io
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from dogdr.data import Track
from dogdr.evaluation import MethodResult
from dogdr.io._atomic import atomic_write_bytes, atomic_write_text
from dogdr.metrics import Alignment, apply_alignment, match_tracks

OFF_SCALE_FACTOR = 3.0
METHOD_LABELS = {
    "ins": "INS",
    "mb": "MB-DDR",
    "mb-authors": "MB-DDR (authors' code)",
    "dl1": "DL1-DDR",
    "dl2": "DL2-DDR",
}


def result_rows(results: Sequence[MethodResult]) -> list[dict[str, Any]]:
    return [row for result in results for row in result.rows()]


def write_results_json(results: Sequence[MethodResult], path: Path) -> None:
    atomic_write_text(path, json.dumps(result_rows(results), indent=2, allow_nan=False) + "\n")


def _label(method: str) -> str:
    return METHOD_LABELS.get(method, method)


def markdown_table(rows: Sequence[Sequence[str]]) -> list[str]:
    """A Markdown table: the first row is the header."""
    return ["| " + " | ".join(rows[0]) + " |", "|" + "---|" * len(rows[0])] + [
        "| " + " | ".join(row) + " |" for row in rows[1:]
    ]


def results_markdown(results: Sequence[MethodResult], title: str = "Results") -> str:
    """One table per alignment: a row per recording plus the mean, PRMSE and ADE per method."""
    methods = list(dict.fromkeys(result.method for result in results))
    recordings = list(dict.fromkeys(result.recording for result in results))
    alignments = list(dict.fromkeys(m for result in results for m in result.metrics))
    by_key = {(r.recording, r.method): r for r in results}
    lines = [f"# {title}", ""]
    for mode in alignments:
        lines += [f"## Alignment `{mode}`", ""]
        header = ["Trajectory"] + [
            f"{_label(m)} {what}" for m in methods for what in ("PRMSE [m]", "ADE [m]")
        ]
        rows = [header]
        for name in recordings:
            cells = [name]
            for method in methods:
                metrics = by_key[(name, method)].metrics[mode]
                cells += [
                    f"{metrics.prmse_m:.2f} ({metrics.prmse_pct:.0f}%)",
                    f"{metrics.ade_m:.2f} ({metrics.ade_pct:.0f}%)",
                ]
            rows.append(cells)
        mean = ["**mean**"]
        for method in methods:
            chosen = [by_key[(name, method)].metrics[mode] for name in recordings]
            mean += [
                f"**{np.mean([m.prmse_m for m in chosen]):.2f}**",
                f"**{np.mean([m.ade_m for m in chosen]):.2f}**",
            ]
        rows.append(mean)
        lines += [*markdown_table(rows), ""]
    lines.append(
        "PRMSE: RMS horizontal position error at the ground-truth epochs; ADE: |l_GT − l_est|;"
        " percentages of the ground-truth path length. Alignment modes: DESIGN.md §4."
    )
    return "\n".join(lines) + "\n"


def write_results_markdown(results: Sequence[MethodResult], path: Path, title: str) -> None:
    atomic_write_text(path, results_markdown(results, title))


def _aligned_estimate(track: Track, truth: Track, angle_rad: float) -> np.ndarray:
    matched = apply_alignment(match_tracks(track, truth), angle_rad)
    return np.asarray(matched.est_m)


def track_figure(
    truth: Track | None,
    estimates: Sequence[tuple[str, Track, float]],
    title: str,
) -> Figure:
    """GT and each (label, track, alignment angle) in north/east metres, equal axes."""
    figure = Figure(figsize=(6.4, 6.4))
    axes = figure.subplots()
    extents = []
    if truth is not None:
        gt = truth.north_east_m
        axes.plot(gt[:, 1], gt[:, 0], "k-", lw=2.0, label="ground truth")
        extents.append(gt)
    for label, track, angle in estimates:
        points = (
            _aligned_estimate(track, truth, angle) if truth is not None else track.north_east_m
        )
        off_scale = truth is not None and _off_scale(points, truth.north_east_m)
        axes.plot(points[:, 1], points[:, 0], lw=1.2,
                  label=label + (" (off scale)" if off_scale else ""))
        if not off_scale:
            extents.append(points)
    start = truth.north_east_m[0] if truth is not None else np.zeros(2)
    axes.plot(start[1], start[0], "go", ms=9, label="start")
    _set_limits(axes, np.vstack(extents) if extents else np.zeros((1, 2)))
    axes.set_aspect("equal", adjustable="box")
    axes.set_xlabel("east [m]")
    axes.set_ylabel("north [m]")
    axes.set_title(title)
    axes.grid(True, alpha=0.3)
    axes.legend(loc="best", fontsize=8)
    figure.tight_layout()
    return figure


def _off_scale(points: np.ndarray, truth: np.ndarray) -> bool:
    size = max(float(np.ptp(truth, axis=0).max()), 1.0)
    centre = truth.mean(axis=0)
    return bool(np.abs(points - centre).max() > OFF_SCALE_FACTOR * size)


def _set_limits(axes: Any, points: np.ndarray) -> None:
    low, high = points.min(axis=0), points.max(axis=0)
    pad = 0.05 * max(float((high - low).max()), 1.0)
    axes.set_xlim(low[1] - pad, high[1] + pad)
    axes.set_ylim(low[0] - pad, high[0] + pad)


def save_figure(figure: Figure, path: Path) -> None:
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=110)
    atomic_write_bytes(path, buffer.getvalue())


def write_track_figures(
    results: Sequence[MethodResult],
    truths: dict[str, Track],
    out_dir: Path,
    alignment: Alignment,
) -> list[Path]:
    """One PNG per recording: its ground truth and every method under ``alignment``."""
    paths = []
    for name in dict.fromkeys(result.recording for result in results):
        estimates = [
            (_label(r.method), r.track, r.metrics[alignment].alignment_angle_rad)
            for r in results
            if r.recording == name
        ]
        figure = track_figure(truths.get(name), estimates, f"{name} (alignment: {alignment})")
        path = out_dir / f"{name}.png"
        save_figure(figure, path)
        paths.append(path)
    return paths
