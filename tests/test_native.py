"""dogdr's own recording format: round trip, atomic manifest, bad manifests."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from dogdr import DataError, ImuData, Recording, RecordingMeta, Track
from dogdr.io import load, load_one, write
from dogdr.io.native import read_recording, write_recording


def make_recording(with_mag: bool = False) -> Recording:
    rng = np.random.default_rng(1)
    n = 500
    t = np.arange(n) / 125.0
    imu = ImuData(
        t_s=t,
        acc_mps2=rng.normal(size=(n, 3)) + np.array([0, 0, 9.8]),
        gyr_rps=rng.normal(size=(n, 3)),
        mag_ut=rng.normal(size=(n, 3)) * 40 if with_mag else None,
    )
    truth = Track(t_s=t[::25], pos_m=rng.normal(size=(20, 3)))
    gnss = Track(t_s=t[::125], pos_m=rng.normal(size=(4, 2)))
    meta = RecordingMeta(
        epoch_unix_s=1.7e9, origin_lla=(32.1, 34.8, 20.0), gyro_unit="rad/s",
        gyro_unit_source="declared", ground_truth_source="exact", repairs=("a repair",),
        extra={"seed": 3},
    )
    return Recording(name="walk", imu=imu, ground_truth=truth, nominal_rate_hz=125.0,
                     subject="robot", gnss=gnss, meta=meta)


@pytest.mark.parametrize("with_mag", [False, True])
def test_round_trip(tmp_path: Path, with_mag: bool) -> None:
    rec = make_recording(with_mag)
    folder = write_recording(rec, tmp_path / "walk")
    back = read_recording(folder)
    assert back.imu is not None and rec.imu is not None
    np.testing.assert_allclose(back.imu.t_s, rec.imu.t_s, atol=1e-9)
    np.testing.assert_allclose(back.imu.acc_mps2, rec.imu.acc_mps2, rtol=1e-9)
    np.testing.assert_allclose(back.imu.gyr_rps, rec.imu.gyr_rps, rtol=1e-9)
    assert (back.imu.mag_ut is not None) is with_mag
    assert back.ground_truth is not None and back.ground_truth.has_down
    assert back.gnss is not None and not back.gnss.has_down
    assert (back.name, back.subject, back.nominal_rate_hz) == ("walk", "robot", 125.0)
    assert back.meta.origin_lla == (32.1, 34.8, 20.0)
    assert back.meta.repairs == ("a repair",) and back.meta.extra == {"seed": 3}
    assert back.meta.source == str(folder)
    assert sorted(p.name for p in folder.iterdir()) == [
        "gnss.csv", "ground_truth.csv", "imu.csv", "recording.json"
    ]


def test_load_recognises_recording_and_dataset(tmp_path: Path) -> None:
    rec = make_recording()
    write(rec, tmp_path / "ds" / "a")
    write(rec, tmp_path / "ds" / "b", layout="ddr")
    assert load_one(tmp_path / "ds" / "a").name == "walk"
    assert [r.name for r in load(tmp_path / "ds")] == ["walk", "b"]
    with pytest.raises(DataError, match="holds 2 recordings"):
        load_one(tmp_path / "ds")


def test_ddr_layout_round_trip_keeps_imu_and_gnss(tmp_path: Path) -> None:
    rec = make_recording()
    back = load_one(write(rec, tmp_path / "traj1", layout="ddr"))
    assert back.imu is not None and rec.imu is not None and rec.gnss is not None
    np.testing.assert_allclose(back.imu.gyr_rps, rec.imu.gyr_rps, rtol=1e-8)
    np.testing.assert_allclose(back.imu.t_s, rec.imu.t_s, atol=2e-6)
    assert back.ground_truth is not None
    np.testing.assert_allclose(back.ground_truth.north_east_m, rec.gnss.pos_m, rtol=1e-8)
    assert back.meta.origin_lla is not None  # from the gps.txt NMEA log written beside
    np.testing.assert_allclose(back.meta.origin_lla[:2], (32.1, 34.8), atol=1e-4)


def test_no_half_written_files(tmp_path: Path) -> None:
    folder = write_recording(make_recording(), tmp_path / "walk")
    assert not [p for p in folder.iterdir() if p.name.endswith(".tmp")]


@pytest.mark.parametrize(
    ("manifest", "message"),
    [
        ("{not json", "invalid JSON"),
        ('{"format": "other"}', "not a dogdr-recording manifest"),
        ('{"format": "dogdr-recording", "version": 99, "name": "x"}', "format version 99"),
        ('{"format": "dogdr-recording", "version": 1}', "missing the recording name"),
        ('{"format": "dogdr-recording", "version": 1, "name": "x", "subject": "cat"}',
         "subject 'cat'"),
    ],
)
def test_bad_manifest(tmp_path: Path, manifest: str, message: str) -> None:
    (tmp_path / "recording.json").write_text(manifest)
    with pytest.raises(DataError, match=message) as info:
        read_recording(tmp_path)
    assert "recording.json" in str(info.value)


def test_manifest_pointing_to_missing_file(tmp_path: Path) -> None:
    folder = write_recording(make_recording(), tmp_path / "walk")
    (folder / "imu.csv").unlink()
    with pytest.raises(DataError, match="file not found"):
        read_recording(folder)
    manifest = json.loads((folder / "recording.json").read_text())
    assert manifest["files"]["imu"] == "imu.csv"
