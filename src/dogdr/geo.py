"""Geodetic conversions between WGS-84 latitude/longitude/altitude and local NED metres.

Thin, typed wrappers around pymap3d (no hand-rolled geodesy).
"""

from __future__ import annotations

import numpy as np
import pymap3d
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
Lla = tuple[float, float, float]


def lla_to_ned_m(
    lat_deg: FloatArray, lon_deg: FloatArray, alt_m: FloatArray, origin_lla: Lla
) -> FloatArray:
    """Geodetic points to local NED (north, east, down) metres around ``origin_lla``.

    Returns an array of shape (N, 3).
    """
    lat0, lon0, alt0 = origin_lla
    north, east, down = pymap3d.geodetic2ned(
        np.asarray(lat_deg, dtype=np.float64),
        np.asarray(lon_deg, dtype=np.float64),
        np.asarray(alt_m, dtype=np.float64),
        lat0,
        lon0,
        alt0,
    )
    return np.column_stack([north, east, down]).astype(np.float64)


def enu_to_ned_m(pos_enu_m: FloatArray) -> FloatArray:
    """ENU (x east, y north, z up) to NED: (north, east, down) = (y, x, −z), shape (N, 3)."""
    pos = np.asarray(pos_enu_m, dtype=np.float64)
    return np.column_stack([pos[:, 1], pos[:, 0], -pos[:, 2]])


def ned_to_lla(pos_ned_m: FloatArray, origin_lla: Lla) -> FloatArray:
    """Local NED metres (N, 2 or 3) around ``origin_lla`` to (lat_deg, lon_deg, alt_m), (N, 3).

    A 2-D track (north, east) is taken at the origin's altitude (down = 0).
    """
    pos = np.asarray(pos_ned_m, dtype=np.float64)
    down = pos[:, 2] if pos.shape[1] == 3 else np.zeros(len(pos))
    lat0, lon0, alt0 = origin_lla
    lat, lon, alt = pymap3d.ned2geodetic(pos[:, 0], pos[:, 1], down, lat0, lon0, alt0)
    return np.column_stack([lat, lon, alt]).astype(np.float64)
