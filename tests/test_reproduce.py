"""dogdr demo and dogdr reproduce: the report, resuming an interrupted run, failures."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from dogdr import DataError
from dogdr.cli import app
from dogdr.reproduce import ReproduceConfig, run

os.environ.setdefault("DOGDR_NO_PROGRESS", "1")
runner = CliRunner()
TINY = ["--count", "4", "--duration-s", "30", "--epochs", "1"]


def tiny_config(out: Path, **over: object) -> ReproduceConfig:
    fields: dict[str, object] = {"dataset": "sim", "out": out, "preset": "quick", "epochs": 1,
                                 "sim_count": 4, "sim_duration_s": 30.0}
    fields.update(over)
    return ReproduceConfig(**fields)  # type: ignore[arg-type]


def test_demo_writes_a_self_contained_report(tmp_path: Path) -> None:
    out = tmp_path / "demo"
    result = runner.invoke(app, ["demo", "--out", str(out), *TINY])
    assert result.exit_code == 0, result.output
    assert "report:" in result.output and "report.html" in result.output
    page = (out / "report.html").read_text()
    assert page.count("data:image/png;base64,") == 2  # one test trajectory + the summary
    assert "http://" not in page and "https://" not in page and "<script" not in page
    rows = json.loads((out / "results.json").read_text())
    assert {r["method"] for r in rows} == {"ins", "mb", "dl1", "dl2"}
    assert {r["alignment"] for r in rows} == {"start", "endpoint"}
    record = json.loads((out / "run.json").read_text())
    assert {"config", "seeds", "versions", "timing_s", "failures"} <= set(record)
    assert record["versions"]["torch"] and record["timing_s"]["total_s"] > 0
    assert sorted(p.name for p in (out / "figures").iterdir()) == ["sim_dog_003.png",
                                                                   "summary.png"]
    markdown = (out / "results.md").read_text()
    assert "| Trajectory | INS PRMSE [m] |" in markdown and "## Failures" in markdown


def test_rerun_reuses_everything_and_refuses_another_configuration(tmp_path: Path) -> None:
    first = run(tiny_config(tmp_path / "r"), progress=False)
    model = tmp_path / "r" / "models" / "paper" / "dl1" / "speed.pt"
    stamp = model.stat().st_mtime_ns
    second = run(tiny_config(tmp_path / "r"), progress=False)
    assert model.stat().st_mtime_ns == stamp  # not retrained
    assert [o.metrics["start"].prmse_m for o in first.outcomes] == [
        o.metrics["start"].prmse_m for o in second.outcomes]
    with pytest.raises(DataError, match="another configuration"):
        run(tiny_config(tmp_path / "r", seed=5), progress=False)


@pytest.mark.skipif(shutil.which("dogdr") is None, reason="the dogdr command is not on PATH")
def test_killed_run_resumes_to_identical_results(tmp_path: Path) -> None:
    dogdr = shutil.which("dogdr")
    assert dogdr is not None
    env = {**os.environ, "DOGDR_NO_PROGRESS": "1"}
    reference = tmp_path / "reference"
    subprocess.run([dogdr, "demo", "--out", str(reference), *TINY], env=env, check=True,
                   capture_output=True, timeout=300)
    out = tmp_path / "interrupted"
    process = subprocess.Popen([dogdr, "demo", "--out", str(out), *TINY], env=env,
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    first_model = out / "models" / "paper" / "dl1" / "model.json"
    deadline = time.monotonic() + 240
    while not first_model.is_file() and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    process.send_signal(signal.SIGKILL)
    process.wait()
    assert first_model.is_file() and not (out / "results.json").exists()
    for saved in out.rglob("*.json"):  # atomic writes: no half-written file under its name
        json.loads(saved.read_text())
    subprocess.run([dogdr, "demo", "--out", str(out), *TINY], env=env, check=True,
                   capture_output=True, timeout=300)
    assert json.loads((out / "results.json").read_text()) == json.loads(
        (reference / "results.json").read_text())
    assert not list(out.rglob(".*.tmp"))  # the killed write's temporary was cleared


def test_a_failure_is_reported_and_the_others_go_on(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import dogdr.reproduce as reproduce

    real = reproduce.evaluate_track

    def flaky(track, truth, alignment="start"):  # type: ignore[no-untyped-def]
        if "dl2" in track.source:
            raise RuntimeError("boom")
        return real(track, truth, alignment=alignment)

    monkeypatch.setattr(reproduce, "evaluate_track", flaky)
    result = run(tiny_config(tmp_path / "f", methods=("mb", "dl2", "nope")), progress=False)
    by_method = {o.method: o for o in result.outcomes}
    assert by_method["mb"].ok and not by_method["dl2"].ok and not by_method["nope"].ok
    markdown = (tmp_path / "f" / "results.md").read_text()
    assert "dl2 on sim_dog_003 (paper): RuntimeError: boom" in markdown
    assert "fitting nope on paper" in markdown
    assert json.loads((tmp_path / "f" / "results.json").read_text())  # mb's rows kept


def test_resplits_report_mean_and_std(tmp_path: Path) -> None:
    result = run(tiny_config(tmp_path / "s", methods=("mb",), resplits=2, sim_count=8),
                 progress=False)
    assert [s.name for s in result.splits] == ["paper", "resplit-01", "resplit-02"]
    assert result.splits[1].test != result.splits[0].test
    assert all(result.splits[0].calibration[0] not in s.test for s in result.splits)
    markdown = (tmp_path / "s" / "results.md").read_text()
    assert "## Re-splits (2 random + the paper's), `start`" in markdown and " ± " in markdown


def test_reproduce_needs_data_and_a_grandtour_mapping(tmp_path: Path) -> None:
    result = runner.invoke(app, ["reproduce", "--dataset", "dogmotion", "--out",
                                 str(tmp_path / "x")])
    assert result.exit_code == 2 and "needs --data" in result.output
    result = runner.invoke(app, ["reproduce", "--dataset", "grandtour", "--data", str(tmp_path),
                                 "--out", str(tmp_path / "y")])
    assert result.exit_code == 2 and "mapping" in result.output
