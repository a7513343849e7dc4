"""Shared test fixtures: where the real DogMotion data live, and small file writers."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

DATASET_NAME = "ddr_real_dog"


def find_shared_data() -> Path | None:
    """The ``shared/data`` folder: $DOGDR_SHARED_DATA, else ``shared/data`` beside a parent."""
    env = os.environ.get("DOGDR_SHARED_DATA")
    if env:
        return Path(env) if (Path(env) / DATASET_NAME).is_dir() else None
    for parent in Path(__file__).resolve().parents:
        candidate = parent / "shared" / "data"
        if (candidate / DATASET_NAME).is_dir():
            return candidate
    return None


@pytest.fixture(scope="session")
def real_dog_dir() -> Path:
    """The real DogMotion dataset folder; the test is skipped when it is absent."""
    data = find_shared_data()
    if data is None:
        pytest.skip(
            f"real data absent: no shared/data/{DATASET_NAME} beside the checkout "
            "(set DOGDR_SHARED_DATA to the 'data' folder that holds it)"
        )
    return data / DATASET_NAME
