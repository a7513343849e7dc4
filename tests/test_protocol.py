"""The paper's protocols and the user-supplied trajectory mapping."""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import pytest

from dogdr import DataError, ImuData, Recording
from dogdr.protocol import DOGMOTION, GRANDTOUR, protocol, read_mapping, write_mapping_template


def test_paper_splits() -> None:
    assert GRANDTOUR.train == (1, 2, 3, 4, 5, 6, 8, 9, 10, 11, 12, 13, 14, 15)
    assert GRANDTOUR.test == (7, 16, 17) and GRANDTOUR.calibration == 12
    assert set(GRANDTOUR.train) | set(GRANDTOUR.test) == set(range(1, 18))
    assert DOGMOTION.names(DOGMOTION.test) == ["traj6", "traj9", "traj10"]
    assert DOGMOTION.names([DOGMOTION.calibration]) == ["traj3"]
    assert 11 not in DOGMOTION.mapping  # no DogMotion folder matches the paper's 98.2 m


def test_template_round_trip(tmp_path: Path) -> None:
    path = write_mapping_template(tmp_path / "map.csv")
    assert read_mapping(path) == {}  # all names empty
    lines = path.read_text().splitlines()
    lines = [("7, mission_seven  # test" if line.startswith("7,") else line) for line in lines]
    lines = [("12, m12" if line.startswith("12,") else line) for line in lines]
    text = "\n".join(lines) + "\n"
    path.write_text(text)
    assert read_mapping(path) == {7: "mission_seven", 12: "m12"}
    chosen = protocol("grandtour", path)
    assert chosen.names(chosen.test) == ["mission_seven"]


@pytest.mark.parametrize(
    ("text", "line", "message"),
    [
        ("paper,name\n1,a\n", 1, "header"),
        ("paper,recording\nx,a\n", 2, "not an integer"),
        ("paper,recording\n1,a\n1,b\n", 3, "mapped twice"),
        ("paper,recording\n1,a,b\n", 2, "expected 'number,name'"),
    ],
)
def test_bad_mapping_names_the_line(tmp_path: Path, text: str, line: int, message: str) -> None:
    path = tmp_path / "map.csv"
    path.write_text(text)
    with pytest.raises(DataError, match=message) as info:
        read_mapping(path)
    assert info.value.line == line and "map.csv" in str(info.value)


def test_grandtour_without_mapping_says_what_to_do() -> None:
    with pytest.raises(DataError, match="mapping-template"):
        protocol("grandtour")
    with pytest.raises(DataError, match="unknown protocol"):
        protocol("nope")


def test_missing_trajectories_are_reported_and_skipped(caplog: pytest.LogCaptureFixture) -> None:
    imu = ImuData(t_s=np.arange(10) / 100.0, acc_mps2=np.zeros((10, 3)), gyr_rps=np.zeros((10, 3)))
    recordings = [Recording(name=n, imu=imu, ground_truth=None) for n in ("a", "c")]
    spec = GRANDTOUR.with_mapping({7: "a", 16: "b"})
    with caplog.at_level(logging.WARNING, logger="dogdr"):
        chosen = spec.select(recordings, spec.test, "test")
    assert [r.name for r in chosen] == ["a"]
    assert "16 (b)" in caplog.text and "17 (no recording mapped)" in caplog.text
