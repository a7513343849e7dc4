"""Validation of the data model when objects are built."""

from __future__ import annotations

import numpy as np
import pytest

from dogdr import DataError, ImuData, Recording, Track
from dogdr.data import horizontal_path_length_m


def imu(n: int = 10, **over: object) -> ImuData:
    fields: dict[str, object] = {
        "t_s": np.arange(n) / 100.0,
        "acc_mps2": np.zeros((n, 3)),
        "gyr_rps": np.zeros((n, 3)),
        "source": "mem.csv",
    }
    fields.update(over)
    return ImuData(**fields)  # type: ignore[arg-type]


def test_valid_imu_has_rate_and_jitter() -> None:
    t = np.arange(200) / 125.0
    t[1::2] += 0.001
    data = imu(200, t_s=t)
    assert data.rate_hz == pytest.approx(125.0, rel=0.2)
    assert data.jitter_s == pytest.approx(0.001, rel=0.01)
    assert data.duration_s == pytest.approx(t[-1])


@pytest.mark.parametrize(
    ("over", "field", "message"),
    [
        ({"acc_mps2": np.zeros((10, 2))}, "acc_mps2", "shape"),
        ({"gyr_rps": np.zeros((9, 3))}, "gyr_rps", "shape"),
        ({"t_s": np.zeros(10)}, "t_s", "not strictly increasing"),
        ({"t_s": np.r_[np.arange(9.0), np.nan]}, "t_s", "non-finite"),
        ({"acc_mps2": np.full((10, 3), np.inf)}, "acc_mps2", "non-finite"),
        ({"t_s": np.array([])}, "t_s", "no samples"),
        ({"gyr_rps": [["a", "b", "c"]] * 10}, "gyr_rps", "not numeric"),
    ],
)
def test_invalid_imu_names_the_field(over: dict[str, object], field: str, message: str) -> None:
    with pytest.raises(DataError, match=message) as info:
        imu(**over)
    assert info.value.field == field and info.value.source == "mem.csv"
    assert str(info.value).startswith("mem.csv, field")


def test_track_length_and_shapes() -> None:
    track = Track(t_s=[0.0, 1.0, 2.0], pos_m=[[0, 0, 0], [3, 4, 10], [3, 4, -5]])
    assert track.path_length_m == pytest.approx(5.0)  # horizontal only
    assert track.has_down
    assert horizontal_path_length_m(np.zeros((1, 2))) == 0.0
    with pytest.raises(DataError, match="shape"):
        Track(t_s=[0.0, 1.0], pos_m=np.zeros((2, 4)))


def test_recording_checks() -> None:
    truth = Track(t_s=[0.0, 0.05], pos_m=np.zeros((2, 2)))
    rec = Recording(name="a", imu=imu(), ground_truth=truth, nominal_rate_hz=100.0)
    assert rec.has_imu and rec.duration_s == pytest.approx(0.09)
    with pytest.raises(DataError, match="do not overlap"):
        Recording(name="a", imu=imu(), ground_truth=Track(t_s=[5.0, 6.0], pos_m=np.zeros((2, 2))))
    with pytest.raises(DataError, match="name is empty"):
        Recording(name="", imu=imu(), ground_truth=None)
    with pytest.raises(DataError, match="subject"):
        Recording(name="a", imu=imu(), ground_truth=None, subject="cat")  # type: ignore[arg-type]
    with pytest.raises(DataError, match="nominal rate"):
        Recording(name="a", imu=imu(), ground_truth=None, nominal_rate_hz=-1.0)


def test_error_message_composition() -> None:
    error = DataError("bad", source="f.csv", line=3, field="x")
    assert str(error) == "f.csv, line 3, field 'x': bad"
    assert str(DataError("plain")) == "plain"
