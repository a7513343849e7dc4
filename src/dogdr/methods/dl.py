"""DL1-DDR and DL2-DDR: learned speed plus learned direction or heading increment.

Both cut the calibrated IMU into windows (:mod:`dogdr.nn.windows`; inference windows tile
the recording, 1 s each by default) and predict per window k a speed v̂_k (ResNet1d):

- DL1: a second ResNet1d predicts the direction of motion relative to the Madgwick heading
  ψ_m as a unit vector r̂_k; the direction is ψ_k = ψ_m,k + atan2(r̂_k); then
  p_k = p_{k−1} + v̂_k T [cos ψ_k, sin ψ_k] (T the window length in seconds).
- DL2: a transformer predicts the heading increment Δψ̂_k from window k − 1 to window k
  (seeing the samples between their middles); ψ_k = ψ_{k−1} + Δψ̂_k and
  p_k = p_{k−1} + v̂_k T [cos ψ_k, sin ψ_k]. In the default "residual" mode
  Δψ̂_k = (ψ̄_m,k − ψ̄_m,k−1) + δ̂_k: the network predicts the correction δ̂ to the change
  of the window-mean Madgwick heading. A learned increment is integrated, so its errors
  accumulate as a random walk: on the simulator a direct transformer regression of the
  whole increment (the paper's, "direct" mode) left 0.3 rad RMS error per window, far
  worse than the gyro; the residual form keeps the gyro's precision and learns what the
  gyro misses.

Stationary handling uses predictions only: where v̂_k < ``min_speed_mps`` the learned
increment is frozen (δ̂_k = 0 in residual mode, Δψ̂_k = 0 in direct mode), so standing
still does not turn the track by itself. Positions are
reported at the window boundaries; after the last full window the position is held.

``fit(train)`` trains the networks (:mod:`dogdr.nn.train`) on recordings with ground
truth, holding out whole recordings for validation; ``estimate`` never sees ground truth.
Without ``fit`` or a model, the model shipped for the recording's subject is used
(``dog-dl1``, ``robot-dl2``, …; trained on the simulator).
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Self

import numpy as np
import torch
from numpy.typing import NDArray
from torch import nn

from dogdr.ahrs import DEFAULT_BETA
from dogdr.calib import calibrate
from dogdr.data import ImuData, Recording, Track
from dogdr.errors import DataError
from dogdr.heading import heading_madgwick
from dogdr.methods import register, require_imu
from dogdr.nn.checkpoint import load_state, read_manifest, resolve_model_dir, write_model_dir
from dogdr.nn.models import (
    DirectionNet,
    HeadingTransformer,
    ResNetConfig,
    SpeedNet,
    TransformerConfig,
    direction_loss,
    heading_loss,
    speed_loss,
)
from dogdr.nn.train import Method, TrainConfig, seed_everything, train_network
from dogdr.nn.windows import Normalisation, WindowConfig, Windows, make_windows, wrap_rad
from dogdr.quality import warn_if_saturated

logger = logging.getLogger("dogdr")
FloatArray = NDArray[np.float64]
RATE_TOLERANCE = 0.02
INFERENCE_BATCH = 4096
SECOND_NETWORK = {"dl1": "direction", "dl2": "heading"}


def recording_windows(
    recording: Recording, window: WindowConfig, stride: int, *, with_truth: bool
) -> Windows:
    """Calibrate, run Madgwick, cut windows (and label them when ``with_truth``)."""
    imu = require_imu(recording)
    warn_if_saturated(imu)
    calibration = calibrate(imu)
    corrected = calibration.corrected(imu)
    psi = heading_madgwick(corrected, calibration, DEFAULT_BETA)
    truth = recording.ground_truth if with_truth else None
    return make_windows(corrected, psi, truth, window, stride)


@dataclass
class DlModel:
    """Trained networks of one method, with their normalisation and window settings."""

    method: Method
    rate_hz: float
    window: WindowConfig
    normalisation: Normalisation
    speed: SpeedNet
    second: nn.Module  # DirectionNet (dl1) or HeadingTransformer (dl2)
    configs: dict[str, dict[str, Any]]
    training: dict[str, Any]
    dl2_heading: str = "residual"

    def networks(self) -> dict[str, nn.Module]:
        return {"speed": self.speed, SECOND_NETWORK[self.method]: self.second}

    def save(self, folder: Path) -> Path:
        manifest = {
            "method": self.method,
            "rate_hz": self.rate_hz,
            "window": self.window.to_json(),
            "normalisation": self.normalisation.to_json(),
            "networks": {
                name: {"file": f"{name}.pt", "kind": name, "config": self.configs[name]}
                for name in self.networks()
            },
            "training": self.training,
            "dl2_heading": self.dl2_heading,
        }
        return write_model_dir(folder, manifest, self.networks())

    @classmethod
    def load(cls, spec: str | Path, method: Method | None = None) -> DlModel:
        """A model folder, or the name of a shipped model; checks the method when given."""
        folder = resolve_model_dir(spec)
        manifest = read_manifest(folder)
        found = manifest["method"]
        if found not in SECOND_NETWORK or (method is not None and found != method):
            raise DataError(
                f"model method {found!r}, expected {method or 'dl1 or dl2'}",
                source=str(folder),
                field="method",
            )
        try:
            window = WindowConfig.from_json(manifest["window"])
            normalisation = Normalisation.from_json(manifest["normalisation"])
            configs = {n: spec_["config"] for n, spec_ in manifest["networks"].items()}
            speed = SpeedNet(ResNetConfig.from_json(configs["speed"]))
            second_name = SECOND_NETWORK[found]
            second = _second_network(found, configs[second_name])
        except (KeyError, TypeError, ValueError) as exc:
            raise DataError(f"bad model description: {exc}", source=str(folder)) from exc
        load_state(folder / manifest["networks"]["speed"]["file"], speed)
        load_state(folder / manifest["networks"][second_name]["file"], second)
        return cls(
            method=found,
            rate_hz=float(manifest["rate_hz"]),
            window=window,
            normalisation=normalisation,
            speed=speed,
            second=second,
            configs=configs,
            training=manifest.get("training", {}),
            dl2_heading=str(manifest.get("dl2_heading", "direct")),
        )

    def predict(self, windows: Windows) -> tuple[FloatArray, FloatArray]:
        """Per window: speed (m/s) and DL1's relative direction (rad) or DL2's Δψ (rad)."""
        if windows.n == 0:
            return np.zeros(0), np.zeros(0)
        speed = self._run(self.speed, windows.x)
        if self.method == "dl1":
            out = self._run(self.second, windows.x)
            return speed, np.arctan2(out[:, 1], out[:, 0])
        return speed, self._run(self.second, windows.x_boundary)

    def _run(self, network: nn.Module, x: NDArray[np.float32]) -> FloatArray:
        z = self.normalisation.apply(x)
        with torch.no_grad():
            parts = [
                network(torch.from_numpy(z[start : start + INFERENCE_BATCH])).numpy()
                for start in range(0, len(z), INFERENCE_BATCH)
            ]
        return np.concatenate(parts).astype(np.float64)

    def track(self, recording: Recording) -> Track:
        """The trajectory of ``recording`` (module docstring), without its ground truth."""
        imu = require_imu(recording)
        self.check_rate(imu)
        windows = recording_windows(recording, self.window, self.window.length, with_truth=False)
        speed, second = self.predict(windows)
        if self.method == "dl1":
            psi = windows.ahrs_heading_rad + second
        else:
            psi = dl2_headings(windows, speed, second, self.window.min_speed_mps,
                               self.dl2_heading)
        return window_track(imu, windows, speed, psi, f"{self.method}({imu.source})")

    def check_rate(self, imu: ImuData) -> None:
        if abs(imu.rate_hz - self.rate_hz) > RATE_TOLERANCE * self.rate_hz:
            raise DataError(
                f"the model was trained on {self.rate_hz:g} Hz windows; this IMU runs at "
                f"{imu.rate_hz:.1f} Hz",
                source=imu.source,
                field="rate_hz",
            )


def dl2_headings(
    windows: Windows, speed: FloatArray, learned: FloatArray, min_speed_mps: float, mode: str
) -> FloatArray:
    """ψ_k = ψ_{k−1} + Δψ_k with Δψ_k = [Δψ̄_m,k +] δ̂_k; δ̂ frozen where v̂ < min speed.

    ψ_0 is the first window's mean Madgwick heading (residual mode) or 0 (direct mode).
    """
    increment = np.where((speed < min_speed_mps) | ~windows.has_previous, 0.0, learned)
    if mode == "residual":
        increment = increment + windows.ahrs_dpsi_rad
        start = windows.ahrs_heading_rad[0] if windows.n else 0.0
        return np.asarray(start + np.cumsum(increment), dtype=np.float64)
    return np.asarray(np.cumsum(increment), dtype=np.float64)


def window_track(
    imu: ImuData, windows: Windows, speed: FloatArray, psi: FloatArray, source: str
) -> Track:
    """p_k = p_{k−1} + v_k T_k [cos ψ_k, sin ψ_k] at the window ends, from (0, 0) at t_0."""
    duration = windows.t_end_s - windows.t_start_s
    steps = (speed * duration)[:, None] * np.column_stack([np.cos(psi), np.sin(psi)])
    positions = np.vstack([np.zeros((1, 2)), np.cumsum(steps, axis=0)])
    times = np.concatenate([[imu.t_s[0]], windows.t_end_s])
    if times[-1] < imu.t_s[-1]:
        times = np.append(times, imu.t_s[-1])
        positions = np.vstack([positions, positions[-1:]])
    return Track(t_s=times, pos_m=positions, source=source)


def _second_network(method: Method, config: dict[str, Any]) -> nn.Module:
    if method == "dl1":
        return DirectionNet(ResNetConfig.from_json(config))
    return HeadingTransformer(TransformerConfig.from_json(config))


def _split(recordings: Sequence[Recording], config: TrainConfig) -> tuple[list[int], list[int]]:
    """Training and validation recording indices, by recording (seeded)."""
    n = len(recordings)
    n_val = 0 if n < 2 else max(1, round(config.val_fraction * n))
    order = np.random.default_rng(config.seed).permutation(n)
    return sorted(order[n_val:].tolist()), sorted(order[:n_val].tolist())


def _targets(w: Windows, method: Method, second: bool, dl2_heading: str) -> FloatArray:
    """Per-window targets: speed; DL1's relative direction; DL2's Δψ (or its residual)."""
    if not second:
        return w.speed_mps
    if method == "dl1":
        return w.direction_rel
    return wrap_rad(w.dpsi_rad - (w.ahrs_dpsi_rad if dl2_heading == "residual" else 0.0))


def _inputs_and_mask(
    w: Windows, method: Method, second: bool
) -> tuple[NDArray[np.float32], NDArray[np.bool_]]:
    """Which windows train a network, and what it sees (DL2's heading: the boundary)."""
    if not second:
        return w.x, w.labelled
    if method == "dl1":
        return w.x, w.moving
    return w.x_boundary, w.turning


def _arrays(
    windows: list[Windows], method: Method, normalisation: Normalisation, second: bool,
    dl2_heading: str,
) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
    xs, ys = [], []
    for w in windows:
        x, mask = _inputs_and_mask(w, method, second)
        ys.append(_targets(w, method, second, dl2_heading)[mask])
        xs.append(x[mask])
    x = normalisation.apply(np.concatenate(xs)) if xs else np.zeros((0, 6, 1), np.float32)
    y = np.concatenate(ys).astype(np.float32) if ys else np.zeros(0, np.float32)
    return x, y


def train_model(method: Method, recordings: Sequence[Recording], config: TrainConfig) -> DlModel:
    """Train DL1 or DL2 on ``recordings`` (all need ground truth and one IMU rate)."""
    if not recordings:
        raise DataError("training needs at least one recording", field="train")
    rate = _common_rate(recordings)
    window = config.window.resolved(rate)
    all_windows = []
    for recording in recordings:
        if recording.ground_truth is None:
            raise DataError("training needs ground truth", source=recording.meta.source)
        all_windows.append(
            recording_windows(recording, window, window.stride, with_truth=True)
        )
    train_idx, val_idx = _split(recordings, config)
    train_w = [all_windows[i] for i in train_idx]
    val_w = [all_windows[i] for i in val_idx]
    normalisation = Normalisation.fit(np.concatenate([w.x[w.labelled] for w in train_w]))
    resnet = ResNetConfig(width_multiplier=config.width_multiplier)
    configs: dict[str, dict[str, Any]] = {"speed": resnet.to_json()}
    seed_everything(config.seed)
    speed = SpeedNet(resnet)
    if method == "dl1":
        second: nn.Module = DirectionNet(resnet)
        configs["direction"] = resnet.to_json()
    else:
        second = HeadingTransformer(config.transformer)
        configs["heading"] = config.transformer.to_json()
    results = {}
    for name, network, loss, is_second in (
        ("speed", speed, speed_loss, False),
        (SECOND_NETWORK[method], second, direction_loss if method == "dl1" else heading_loss,
         True),
    ):
        seed_everything(config.seed)
        train = _arrays(train_w, method, normalisation, is_second, config.dl2_heading)
        val = (
            _arrays(val_w, method, normalisation, is_second, config.dl2_heading)
            if val_w else None
        )
        if len(train[0]) == 0:
            raise DataError(f"no training windows for the {name} network", field="train")
        result = train_network(network, loss, train, val, config, f"{method} {name}")
        network.load_state_dict(result.state_dict)
        network.eval()
        results[name] = {"best_val_loss": result.best_val_loss, "epochs": result.epochs_run,
                         "train_windows": len(train[0])}
    training = {
        "config": config.to_json(),
        "recordings": [recordings[i].name for i in train_idx],
        "validation_recordings": [recordings[i].name for i in val_idx],
        "minutes_of_imu": round(sum(r.duration_s for r in recordings) / 60.0, 2),
        "results": results,
    }
    return DlModel(method, rate, window, normalisation, speed, second, configs, training,
                   config.dl2_heading)


def _common_rate(recordings: Sequence[Recording]) -> float:
    rates = []
    for recording in recordings:
        if recording.imu is None:
            raise DataError("training needs IMU samples", source=recording.meta.source)
        rates.append(recording.imu.rate_hz)
    reference = float(np.median(rates))
    for recording, rate in zip(recordings, rates, strict=True):
        if abs(rate - reference) > RATE_TOLERANCE * reference:
            raise DataError(
                f"IMU rate {rate:.1f} Hz differs from the others ({reference:.1f} Hz): train "
                "one model per rate",
                source=recording.meta.source,
            )
    return round(reference, 3)


def shipped_name(subject: str, method: Method) -> str:
    """The shipped model for a subject: ``dog-dl1``, ``robot-dl2``, …"""
    return f"{subject}-{method}"


class DlEstimator:
    """DL1 or DL2 as an estimator: ``fit`` trains, ``estimate`` integrates predictions."""

    def __init__(
        self,
        method: Method,
        config: TrainConfig | None = None,
        model: DlModel | None = None,
    ) -> None:
        self.name: str = method
        self.method: Method = method
        self.config = config or TrainConfig.fast()
        self.model = model

    def fit(self, train: Sequence[Recording]) -> Self:
        """Train on ``train``; with no recordings keep the current (or shipped) model."""
        if train:
            self.model = train_model(self.method, train, self.config)
        return self

    def estimate(self, recording: Recording) -> Track:
        model = self.model or DlModel.load(shipped_name(recording.subject, self.method))
        if self.model is None:
            logger.info("using the shipped %s model for %s", self.method, recording.subject)
        return model.track(recording)


register("dl1", lambda: DlEstimator("dl1"))
register("dl2", lambda: DlEstimator("dl2"))
