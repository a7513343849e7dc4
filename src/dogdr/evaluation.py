"""Evaluate methods on a dataset: fit on calibration recordings, estimate the test ones,
score every (recording, method, alignment) with :func:`dogdr.metrics.evaluate_track`.

Estimators see only the IMU of a test recording; its ground truth is used by the metrics
alone (and there only for the documented initial alignment, DESIGN.md §4).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from dogdr.data import Recording, RecordingMeta, Track
from dogdr.errors import DataError
from dogdr.methods import Estimator, create
from dogdr.metrics import Alignment, TrajectoryMetrics, evaluate_track

if TYPE_CHECKING:
    from dogdr.nn.train import TrainConfig

logger = logging.getLogger("dogdr")

RESULT_KEYS = (
    "recording",
    "method",
    "alignment",
    "prmse_m",
    "prmse_pct",
    "ade_m",
    "ade_pct",
    "fde_m",
    "length_gt_m",
    "length_est_m",
    "duration_s",
)


@dataclass(frozen=True)
class MethodResult:
    """One method on one recording: its track and its metrics per alignment mode."""

    recording: str
    method: str
    track: Track
    metrics: dict[Alignment, TrajectoryMetrics]
    estimate_s: float

    def rows(self) -> list[dict[str, Any]]:
        """One results.json object per alignment mode, with exactly :data:`RESULT_KEYS`."""
        return [result_row(self.recording, self.method, m) for m in self.metrics.values()]


def result_row(recording: str, method: str, m: TrajectoryMetrics) -> dict[str, Any]:
    """The results.json object of one recording, method and alignment: :data:`RESULT_KEYS`."""
    return {
        "recording": recording,
        "method": method,
        "alignment": m.alignment,
        "prmse_m": m.prmse_m,
        "prmse_pct": m.prmse_pct,
        "ade_m": m.ade_m,
        "ade_pct": m.ade_pct,
        "fde_m": m.fde_m,
        "length_gt_m": m.length_gt_m,
        "length_est_m": m.length_est_m,
        "duration_s": m.duration_s,
    }


def without_ground_truth(recording: Recording) -> Recording:
    """The recording as an estimator may see it at test time: IMU only."""
    meta = RecordingMeta(
        epoch_unix_s=recording.meta.epoch_unix_s,
        origin_lla=recording.meta.origin_lla,
        gyro_unit=recording.meta.gyro_unit,
        gyro_unit_source=recording.meta.gyro_unit_source,
        source=recording.meta.source,
        repairs=recording.meta.repairs,
    )
    return Recording(
        name=recording.name,
        imu=recording.imu,
        ground_truth=None,
        nominal_rate_hz=recording.nominal_rate_hz,
        subject=recording.subject,
        meta=meta,
    )


NEURAL_METHODS = ("dl1", "dl2")


def build_estimators(
    methods: Sequence[str],
    calibration: Sequence[Recording],
    train: Sequence[Recording] = (),
    models: Sequence[Path] = (),
    train_config: Callable[[str], TrainConfig] | None = None,
) -> list[Estimator]:
    """Estimators for ``methods``, each fitted the way the protocol says.

    Model-based methods (ins, mb) fit on ``calibration`` (MB-DDR's Weinberg k). Neural ones
    (dl1, dl2) load a model folder of theirs from ``models`` when one is given, else train
    on ``train`` when it is not empty, else use the model shipped for the subject.
    """
    estimators: list[Estimator] = []
    loaded = _models_by_method(models)
    for name in methods:
        if name not in NEURAL_METHODS:
            estimators.append(create(name).fit(list(calibration)))
            continue
        from dogdr.methods.dl import DlEstimator

        config = None if train_config is None else train_config(name)
        estimator = DlEstimator(name, config, loaded.get(name))  # type: ignore[arg-type]
        if name not in loaded and train:
            estimator.fit(list(train))
        elif name not in loaded:
            logger.warning("%s: no --model and no --train; using the shipped model", name)
        estimators.append(estimator)
    return estimators


def _models_by_method(models: Sequence[Path]) -> dict[str, Any]:
    if not models:
        return {}
    from dogdr.methods.dl import DlModel

    out: dict[str, Any] = {}
    for spec in models:
        model = DlModel.load(spec)
        if model.method in out:
            raise DataError(f"two models for {model.method}", source=str(spec), field="model")
        out[model.method] = model
    return out


def evaluate(
    estimators: Sequence[Estimator],
    test: Sequence[Recording],
    alignments: Sequence[Alignment] = ("start",),
) -> list[MethodResult]:
    """Every estimator on every test recording, scored under every alignment mode."""
    results = []
    for recording in test:
        if recording.ground_truth is None:
            raise DataError("a test recording needs ground truth", source=recording.meta.source)
        for estimator in estimators:
            start = time.perf_counter()
            track = estimator.estimate(without_ground_truth(recording))
            elapsed = time.perf_counter() - start
            metrics = {
                mode: evaluate_track(track, recording.ground_truth, alignment=mode)
                for mode in alignments
            }
            results.append(MethodResult(recording.name, estimator.name, track, metrics, elapsed))
    return results


def pick(recordings: Sequence[Recording], names: Sequence[str]) -> list[Recording]:
    """The recordings called ``names``, in that order; an unknown name is a DataError."""
    by_name = {recording.name: recording for recording in recordings}
    missing = [name for name in names if name not in by_name]
    if missing:
        raise DataError(f"no recording named {missing}; have {sorted(by_name)}", field="names")
    return [by_name[name] for name in names]
