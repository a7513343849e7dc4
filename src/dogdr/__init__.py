"""dogdr: dead reckoning of dogs and legged robots from a body-worn IMU."""

from dogdr.data import ImuData, Recording, RecordingMeta, Track
from dogdr.errors import DataError

__all__ = ["DataError", "ImuData", "Recording", "RecordingMeta", "Track", "__version__"]

__version__ = "0.1.0"
