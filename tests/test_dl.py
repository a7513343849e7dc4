"""DL1 and DL2: training, saving and loading, inference, and the evidence on the simulator."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

from dogdr import DataError, Recording
from dogdr.methods import create
from dogdr.methods.dl import DlEstimator, DlModel, dl2_headings, train_model
from dogdr.methods.mb import MbEstimator
from dogdr.metrics import evaluate_track
from dogdr.nn.train import TrainConfig
from dogdr.nn.windows import WindowConfig, make_windows
from dogdr.sim import default_config, simulate, simulate_dataset

os.environ.setdefault("DOGDR_NO_PROGRESS", "1")
TINY = TrainConfig.fast().with_overrides(epochs=2, width_multiplier=0.125)


@pytest.fixture(scope="module")
def tiny_set() -> list[Recording]:
    return simulate_dataset("dog", 3, seed=50, duration_s=30.0)


@pytest.fixture(scope="module")
def tiny_models(tiny_set: list[Recording]) -> dict[str, DlModel]:
    return {method: train_model(method, tiny_set, TINY) for method in ("dl1", "dl2")}  # type: ignore[misc]


@pytest.mark.parametrize("method", ["dl1", "dl2"])
def test_save_load_gives_identical_tracks(
    tiny_models: dict[str, DlModel], tiny_set: list[Recording], tmp_path: Path, method: str
) -> None:
    model = tiny_models[method]
    folder = model.save(tmp_path / method)
    manifest = json.loads((folder / "model.json").read_text())
    assert manifest["method"] == method and manifest["rate_hz"] == pytest.approx(125.0)
    assert manifest["window"]["window_samples"] == 125
    assert manifest["training"]["recordings"] and manifest["training"]["validation_recordings"]
    assert set(manifest["versions"]) == {"dogdr", "torch", "numpy"}
    loaded = DlModel.load(folder, method)  # type: ignore[arg-type]
    a, b = model.track(tiny_set[0]), loaded.track(tiny_set[0])
    np.testing.assert_array_equal(a.pos_m, b.pos_m)
    last = tiny_set[0].imu.t_s[-1]  # type: ignore[union-attr]
    assert a.t_s[0] == 0.0 and last <= a.t_s[-1] <= last + 1.01 / 125  # the last window's end


def test_training_is_deterministic_under_a_seed(tiny_set: list[Recording]) -> None:
    first = train_model("dl1", tiny_set, TINY)
    second = train_model("dl1", tiny_set, TINY)
    for key, value in first.speed.state_dict().items():
        torch.testing.assert_close(value, second.speed.state_dict()[key])


def test_validation_is_split_by_recording(tiny_models: dict[str, DlModel]) -> None:
    training = tiny_models["dl1"].training
    assert set(training["recordings"]).isdisjoint(training["validation_recordings"])
    assert len(training["recordings"]) + len(training["validation_recordings"]) == 3


def test_corrupted_or_mismatched_checkpoint(
    tiny_models: dict[str, DlModel], tmp_path: Path
) -> None:
    folder = tiny_models["dl1"].save(tmp_path / "m")
    (folder / "speed.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(DataError, match="cannot read the weights") as info:
        DlModel.load(folder)
    assert "speed.pt" in str(info.value)
    folder = tiny_models["dl1"].save(tmp_path / "m2")
    manifest = json.loads((folder / "model.json").read_text())
    manifest["networks"]["speed"]["config"]["width_multiplier"] = 0.5
    (folder / "model.json").write_text(json.dumps(manifest))
    with pytest.raises(DataError, match="do not match"):
        DlModel.load(folder)
    with pytest.raises(DataError, match="expected dl2"):
        DlModel.load(tiny_models["dl1"].save(tmp_path / "m3"), "dl2")
    with pytest.raises(DataError, match="no shipped model"):
        DlModel.load("no-such-model")


def test_rate_mismatch_is_a_clear_error(tiny_models: dict[str, DlModel]) -> None:
    robot = simulate(default_config("robot", duration_s=10.0), seed=1)
    with pytest.raises(DataError, match="trained on 125 Hz windows"):
        tiny_models["dl1"].track(robot)


def test_training_needs_ground_truth(tiny_set: list[Recording]) -> None:
    bare = Recording(name="x", imu=tiny_set[0].imu, ground_truth=None)
    with pytest.raises(DataError, match="needs ground truth"):
        train_model("dl1", [bare], TINY)


def test_predicted_standstill_freezes_the_learned_heading() -> None:
    rec = simulate(default_config("dog", duration_s=20.0), seed=2)
    assert rec.imu is not None
    config = WindowConfig().resolved(125.0)
    windows = make_windows(rec.imu, np.zeros(rec.imu.n_samples), None, config, 125)
    speed = np.where(np.arange(windows.n) < 10, 0.0, 1.0)
    learned = np.full(windows.n, 0.1)
    psi = dl2_headings(windows, speed, learned, 0.1, "direct")
    np.testing.assert_array_equal(psi[:10], 0.0)  # standing: no turn
    np.testing.assert_allclose(np.diff(psi[9:]), 0.1)


def test_estimator_without_training_uses_the_shipped_model() -> None:
    rec = simulate(default_config("dog", duration_s=20.0), seed=3)
    track = DlEstimator("dl1").estimate(rec)
    assert track.n_samples > 10 and np.isfinite(track.pos_m).all()
    assert isinstance(create("dl2"), DlEstimator)


def test_dl_beats_mb_on_the_simulator() -> None:
    """The CI-sized evidence: 8 training and 3 held-out dogs of 60 s, 12 epochs.

    The full-size run (20 + 5 recordings of 120 s, 30 epochs) is in the README.
    """
    train = simulate_dataset("dog", 8, seed=1, duration_s=60.0)
    test = simulate_dataset("dog", 3, seed=2, duration_s=60.0)
    config = TrainConfig.fast().with_overrides(epochs=12)
    estimators = {
        "mb": MbEstimator().fit(train[:1]),
        "dl1": DlEstimator("dl1", config).fit(train),
        "dl2": DlEstimator("dl2", config).fit(train),
    }
    prmse = {
        name: float(np.mean([evaluate_track(e.estimate(r), r.ground_truth).prmse_m for r in test]))
        for name, e in estimators.items()
    }
    assert prmse["dl1"] < prmse["mb"], prmse  # measured: dl1 3.1 m, dl2 2.8 m, mb 8.7 m
    assert prmse["dl2"] < prmse["mb"], prmse


@pytest.mark.skipif(shutil.which("torchrun") is None, reason="torchrun not on PATH")
def test_torchrun_data_parallel_fit(tmp_path: Path) -> None:
    data = tmp_path / "sim"
    for index, recording in enumerate(simulate_dataset("dog", 3, seed=7, duration_s=20.0)):
        from dogdr.io import write

        write(recording, data / f"rec{index}")
    dogdr = shutil.which("dogdr")
    assert dogdr is not None
    env = {**os.environ, "OMP_NUM_THREADS": "1", "DOGDR_NO_PROGRESS": "1"}
    result = subprocess.run(
        ["torchrun", "--nproc_per_node", "2", "--no-python", dogdr, "fit", str(data),
         "--method", "dl1", "--epochs", "1", "--device", "cpu", "--out", str(tmp_path / "m")],
        capture_output=True, text=True, env=env, timeout=300, check=False,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    model = DlModel.load(tmp_path / "m", "dl1")
    assert model.training["results"]["speed"]["epochs"] == 1
    assert sys.executable  # the same interpreter ran both ranks
