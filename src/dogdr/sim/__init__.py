"""dogdr.sim: a seeded, deterministic simulator of dog and legged-robot recordings.

Each recording holds a noisy IMU at the configured rate, the exact ground-truth trunk
track at the IMU sample times and noisy GNSS fixes, all in local NED metres from the
origin (0, 0, 0) at ``config.origin_lla``; :class:`SimTruth` adds the exact velocity,
acceleration, orientation, clean sensor signals, biases and step instants.

Model in brief (see the module docstrings for the equations):

- path (:mod:`dogdr.sim.path`): random segments — straight, arc, sharp turn, stop,
  sniff — with C² quintic transitions, after an exactly still start;
- body (:mod:`dogdr.sim.body`): inverted-pendulum bounce per step (bounce depth
  h = L − sqrt(L² − (s/2)²)), surge, lateral sway, pitch/roll/yaw oscillation at gait
  frequency, a nominal sensor mount (180° about body x: sensor z up, +g at rest) and a
  random misalignment; exact derivatives by forward-mode differentiation;
- sensors (:mod:`dogdr.sim.sensors`): f_s = R_sn (a_n − g_n), g_n = [0, 0, 9.80665];
  turn-on bias, bias random walk, white noise with per-sample σ = density · sqrt(rate)
  (the density is the Allan deviation at 1 s; one-sided PSD 2 · density²), optional
  clipping and quantisation;
- GNSS (:mod:`dogdr.sim.gnss`): white + first-order Gauss–Markov noise per axis.
"""

from dogdr.sim.config import (
    G0_MPS2,
    GaitParams,
    GnssParams,
    PathParams,
    SensorErrors,
    SimConfig,
    SpeedClass,
    default_config,
)
from dogdr.sim.gnss import gnss_lla
from dogdr.sim.simulate import (
    SimResult,
    SimTruth,
    dataset_seed,
    simulate,
    simulate_dataset,
    simulate_with_truth,
)

__all__ = [
    "G0_MPS2",
    "GaitParams",
    "GnssParams",
    "PathParams",
    "SensorErrors",
    "SimConfig",
    "SimResult",
    "SimTruth",
    "SpeedClass",
    "dataset_seed",
    "default_config",
    "gnss_lla",
    "simulate",
    "simulate_dataset",
    "simulate_with_truth",
]
