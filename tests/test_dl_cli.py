"""dogdr fit / track / evaluate with the neural methods, end to end on simulated files."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
from typer.testing import CliRunner

from dogdr.cli import app
from dogdr.io.export import read_track_csv

os.environ.setdefault("DOGDR_NO_PROGRESS", "1")
runner = CliRunner()


def invoke(*args: str) -> str:
    result = runner.invoke(app, list(args))
    assert result.exit_code == 0, result.output
    return result.stdout


@pytest.fixture(scope="module")
def dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("sim")
    invoke("simulate", "--count", "3", "--seed", "11", "--duration-s", "30", "--out", str(out))
    return out


def test_fit_then_track_with_the_model(dataset: Path, tmp_path: Path) -> None:
    model = tmp_path / "dl1-model"
    invoke("fit", str(dataset), "--method", "dl1", "--train", "sim_dog_000,sim_dog_001",
           "--epochs", "1", "--out", str(model))
    manifest = json.loads((model / "model.json").read_text())
    assert manifest["method"] == "dl1"
    assert sorted(manifest["training"]["recordings"] + manifest["training"][
        "validation_recordings"]) == ["sim_dog_000", "sim_dog_001"]
    out = tmp_path / "t.csv"
    invoke("track", str(dataset / "sim_dog_002"), "--method", "dl1", "--model", str(model),
           "--out", str(out))
    assert read_track_csv(out).n_samples >= 30


def test_track_with_the_shipped_model(dataset: Path, tmp_path: Path) -> None:
    out = tmp_path / "t.csv"
    invoke("track", str(dataset / "sim_dog_002"), "--method", "dl2", "--out", str(out))
    assert read_track_csv(out).n_samples >= 30
    result = runner.invoke(app, ["track", str(dataset / "sim_dog_002"), "--method", "dl1",
                                 "--model", "robot-dl1", "--out", str(out)])
    assert result.exit_code == 2 and "trained on 100 Hz windows" in result.output


def test_evaluate_trains_inside_the_run(dataset: Path, tmp_path: Path) -> None:
    out = tmp_path / "eval"
    invoke("evaluate", str(dataset), "--methods", "mb,dl1,dl2", "--calibrate-on", "sim_dog_000",
           "--train", "sim_dog_000,sim_dog_001", "--test", "sim_dog_002", "--epochs", "1",
           "--out", str(out))
    rows = json.loads((out / "results.json").read_text())
    assert {row["method"] for row in rows} == {"mb", "dl1", "dl2"}
    assert "DL1-DDR PRMSE [m]" in (out / "results.md").read_text()


def test_evaluate_with_model_folders(dataset: Path, tmp_path: Path) -> None:
    model = tmp_path / "m2"
    invoke("fit", str(dataset), "--method", "dl2", "--epochs", "1", "--window-samples", "100",
           "--stride-samples", "50", "--out", str(model))
    window = json.loads((model / "model.json").read_text())["window"]
    assert (window["window_samples"], window["train_stride_samples"]) == (100, 50)
    out = tmp_path / "eval"
    invoke("evaluate", str(dataset), "--methods", "dl2", "--model", str(model),
           "--test", "sim_dog_002", "--out", str(out))
    rows = json.loads((out / "results.json").read_text())
    assert [row["method"] for row in rows] == ["dl2"]
