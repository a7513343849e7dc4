"""Settings of the simulator: sensor errors, gait, path and GNSS, with per-subject defaults.

Every field carries its unit in its name. All settings are frozen dataclasses; build a
variant with :func:`dataclasses.replace` or with the keyword overrides of
:func:`default_config`.

Noise convention (Allan / Kalibr): a white-noise *density* ``N`` (unit/√Hz) is the Allan
deviation at τ = 1 s. A sensor sampled at ``f_s`` then has a per-sample standard deviation
``σ = N · sqrt(f_s)`` and the one-sided power spectral density of its white part is
``2 N²``. A bias random walk ``K`` (unit/√s) adds ``K · sqrt(Δt) · w_k`` per sample to the
bias, w_k ~ N(0, 1).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Literal

Subject = Literal["dog", "robot"]

G0_MPS2 = 9.80665
"""Standard gravity in m/s² (also the magnitude of g_n in the simulator's NED frame)."""

_DEG = math.pi / 180.0


@dataclass(frozen=True)
class SensorErrors:
    """Inertial sensor error model (per axis, independent axes).

    Attributes:
        gyr_bias_rps: 1-σ turn-on bias of each gyro axis in rad/s (paper: 7200 °/h).
        gyr_noise_density_rps_rthz: gyro white-noise density in rad/s/√Hz
            (paper: 0.004 °/s/√Hz); per-sample σ = density · sqrt(rate).
        gyr_bias_rw_rps_rts: gyro bias random walk in rad/s/√s.
        acc_bias_mps2: 1-σ turn-on bias of each accelerometer axis in m/s² (paper: 40 mg).
        acc_noise_density_mps2_rthz: accelerometer white-noise density in m/s²/√Hz
            (paper: 80 µg/√Hz).
        acc_bias_rw_mps2_rts: accelerometer bias random walk in m/s²/√s.
        gyr_range_rps: gyro full scale in rad/s; readings are clipped to ± it (None: off).
        acc_range_mps2: accelerometer full scale in m/s² (None: off).
        gyr_quantum_rps: gyro quantisation step in rad/s (None: off).
        acc_quantum_mps2: accelerometer quantisation step in m/s² (None: off).
    """

    gyr_bias_rps: float
    gyr_noise_density_rps_rthz: float
    gyr_bias_rw_rps_rts: float
    acc_bias_mps2: float
    acc_noise_density_mps2_rthz: float
    acc_bias_rw_mps2_rts: float
    gyr_range_rps: float | None = None
    acc_range_mps2: float | None = None
    gyr_quantum_rps: float | None = None
    acc_quantum_mps2: float | None = None

    def __post_init__(self) -> None:
        for name in (
            "gyr_bias_rps",
            "gyr_noise_density_rps_rthz",
            "gyr_bias_rw_rps_rts",
            "acc_bias_mps2",
            "acc_noise_density_mps2_rthz",
            "acc_bias_rw_mps2_rts",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"SensorErrors.{name} = {value!r} must be finite and >= 0")
        for name in ("gyr_range_rps", "acc_range_mps2", "gyr_quantum_rps", "acc_quantum_mps2"):
            value = getattr(self, name)
            if value is not None and not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"SensorErrors.{name} = {value!r} must be None or > 0")

    @classmethod
    def paper(cls) -> SensorErrors:
        """The paper's IMU specification, plus MEMS-typical bias random walks.

        Gyro: bias 7200 °/h, noise 0.004 °/s/√Hz, bias random walk 2e-5 rad/s/√s
        (≈ 0.07 °/s after one hour). Accelerometer: bias 40 mg, noise 80 µg/√Hz, bias
        random walk 4e-4 m/s²/√s (≈ 2.4 mg after one hour). No saturation, no quantisation.
        """
        return cls(
            gyr_bias_rps=7200.0 / 3600.0 * _DEG,
            gyr_noise_density_rps_rthz=0.004 * _DEG,
            gyr_bias_rw_rps_rts=2e-5,
            acc_bias_mps2=40e-3 * G0_MPS2,
            acc_noise_density_mps2_rthz=80e-6 * G0_MPS2,
            acc_bias_rw_mps2_rts=4e-4,
        )

    @classmethod
    def noise_free(cls) -> SensorErrors:
        """A perfect sensor: the readings equal the clean signals."""
        return cls(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class SpeedClass:
    """A gait with its speed band and how often the path picks it for a moving segment."""

    name: str
    speed_range_mps: tuple[float, float]
    weight: float


@dataclass(frozen=True)
class GaitParams:
    """Body motion over the gait cycle (DESIGN.md §3).

    A *step* is one vertical bounce of the trunk (two per stride in walk and trot). The
    step frequency grows smoothly with speed from ``stride_hz_range[0]`` at the lowest to
    ``stride_hz_range[1]`` at the highest moving speed (times ``steps_per_stride``); the
    step length is speed / step frequency.

    Attributes:
        speed_classes: the gaits the path draws from (name, speed band, weight).
        stride_hz_range: stride frequency at the lowest and the highest gait speed, Hz.
        steps_per_stride: vertical bounces per stride.
        leg_length_m: inverted-pendulum leg length L.
        froude_limit: leg compliance: the pendulum uses the effective leg length
            L_eff = L + v² / (g · froude_limit) (see :mod:`dogdr.sim.body`), which keeps
            the stance deceleration v²/L_eff below froude_limit · g at any speed; None:
            the rigid pendulum with L.
        double_support_fraction: share of a step over which the vertical velocity reverses
            at foot contact (the pendulum's impact, smoothed by a Gaussian).
        surge_fraction: fore-aft oscillation amplitude at step frequency / step length.
        sway_fraction: lateral oscillation amplitude at stride frequency / step length.
        pitch_amp_deg: pitch oscillation amplitude (step frequency) at step length = L.
        roll_amp_deg: roll oscillation amplitude (stride frequency) at step length = L.
        yaw_amp_deg: yaw sway amplitude (stride frequency) at step length = L.
        speed_fluctuation: relative amplitude of the slow speed fluctuation (sum of three
            sinusoids at 0.05–0.4 Hz).
        step_min_speed_mps: a phase crossing counts as a true step only above this speed.
    """

    speed_classes: tuple[SpeedClass, ...]
    stride_hz_range: tuple[float, float]
    steps_per_stride: int = 2
    leg_length_m: float = 0.5
    froude_limit: float | None = 1.0
    double_support_fraction: float = 0.3
    surge_fraction: float = 0.03
    sway_fraction: float = 0.05
    pitch_amp_deg: float = 6.0
    roll_amp_deg: float = 3.0
    yaw_amp_deg: float = 2.0
    speed_fluctuation: float = 0.04
    step_min_speed_mps: float = 0.2

    @property
    def speed_range_mps(self) -> tuple[float, float]:
        """Lowest and highest moving speed over all speed classes."""
        low = min(c.speed_range_mps[0] for c in self.speed_classes)
        high = max(c.speed_range_mps[1] for c in self.speed_classes)
        return low, high


@dataclass(frozen=True)
class PathParams:
    """Random piecewise path: which segments, how long, how sharp.

    Segment kinds: ``straight`` (constant heading, weaving), ``arc`` (constant turn
    rate), ``sharp_turn`` (a fast heading change at walking/trotting speed), ``stop``
    (standing still) and ``sniff`` (standing with the nose down, turning slowly, rocking).
    Levels change with C² quintic smooth-steps at segment starts.

    Attributes:
        kind_weights: relative frequency of (straight, arc, sharp_turn, stop, sniff).
        move_duration_s: duration range of straight and arc segments.
        arc_turn_rate_dps: |turn rate| range of arcs, °/s.
        sharp_turn_angle_deg: |heading change| range of sharp turns.
        sharp_turn_rate_dps: |turn rate| range of sharp turns, °/s.
        sharp_turn_max_speed_mps: the speed is capped at this during a sharp turn.
        max_lateral_acc_mps2: turn rates are capped at this / speed.
        stop_duration_s: duration range of stops.
        sniff_duration_s: duration range of sniffing stops.
        sniff_pitch_deg: nose-down pitch range while sniffing.
        sniff_turn_rate_dps: |turn-in-place rate| range while sniffing.
        sniff_rock_deg: roll/pitch rocking amplitude range while sniffing.
        speed_transition_s: duration range of speed changes.
        turn_transition_s: duration range of turn-rate changes.
        weave_amp_deg: heading weave amplitude at the top speed (scales with speed).
        grade_max: largest |terrain grade| (rise over run) of a segment.
        posture_pitch_max_deg: largest |fixed body pitch| (uniform), the "level-ish" start.
        posture_roll_max_deg: largest |fixed body roll|.
    """

    kind_weights: tuple[float, float, float, float, float]
    move_duration_s: tuple[float, float] = (3.0, 12.0)
    arc_turn_rate_dps: tuple[float, float] = (10.0, 45.0)
    sharp_turn_angle_deg: tuple[float, float] = (60.0, 180.0)
    sharp_turn_rate_dps: tuple[float, float] = (90.0, 240.0)
    sharp_turn_max_speed_mps: float = 2.0
    max_lateral_acc_mps2: float = 6.0
    stop_duration_s: tuple[float, float] = (1.5, 6.0)
    sniff_duration_s: tuple[float, float] = (3.0, 10.0)
    sniff_pitch_deg: tuple[float, float] = (5.0, 15.0)
    sniff_turn_rate_dps: tuple[float, float] = (0.0, 20.0)
    sniff_rock_deg: tuple[float, float] = (0.5, 2.0)
    speed_transition_s: tuple[float, float] = (0.6, 1.5)
    turn_transition_s: tuple[float, float] = (0.2, 0.6)
    weave_amp_deg: float = 5.0
    grade_max: float = 0.03
    posture_pitch_max_deg: float = 5.0
    posture_roll_max_deg: float = 3.0


@dataclass(frozen=True)
class GnssParams:
    """GNSS position noise, per axis: white + first-order Gauss–Markov.

    Horizontal axes get ``white_sigma_m`` white noise plus a stationary Gauss–Markov
    process with standard deviation ``gm_sigma_m`` and correlation time ``gm_tau_s``;
    the down axis gets both scaled by ``vertical_factor``.
    """

    white_sigma_m: float
    gm_sigma_m: float
    gm_tau_s: float
    vertical_factor: float


@dataclass(frozen=True)
class SimConfig:
    """Everything that defines a simulated recording except the seed.

    Attributes:
        subject: "dog" or "robot".
        duration_s: recording length in seconds (IMU samples at k / imu_rate_hz, k = 0..N−1).
        imu_rate_hz: IMU sample rate (dog 125, robot 100 or 400).
        gnss_rate_hz: GNSS fix rate (dog 1, robot 10).
        stationary_start_s: the subject stands exactly still for this long at the start.
        origin_lla: geodetic origin (lat_deg, lon_deg, alt_m) of the NED frame.
        epoch_unix_s: Unix time of t = 0.
        mount_rpy_deg: nominal sensor mount: roll, pitch, yaw (ZYX) of the sensor frame in
            the body FRD frame. Default (180, 0, 0): sensor x forward, y left, z up, so
            the accelerometer reads +g on z at rest, like the DogMotion logger.
        misalignment_max_deg: a fixed random mounting error (uniform random axis, angle
            uniform in [0, max]) on top of the nominal mount.
        sensor_errors: the IMU error model.
        gnss: the GNSS noise model.
        gait: body motion parameters.
        path: path generator parameters.
    """

    subject: Subject
    duration_s: float
    imu_rate_hz: float
    gnss_rate_hz: float
    gnss: GnssParams
    gait: GaitParams
    path: PathParams
    stationary_start_s: float = 2.0
    origin_lla: tuple[float, float, float] = (32.7614, 35.0195, 450.0)
    epoch_unix_s: float = 1_756_821_128.0
    mount_rpy_deg: tuple[float, float, float] = (180.0, 0.0, 0.0)
    misalignment_max_deg: float = 3.0
    sensor_errors: SensorErrors = field(default_factory=SensorErrors.paper)

    def __post_init__(self) -> None:
        if self.subject not in ("dog", "robot"):
            raise ValueError(f"subject {self.subject!r} is not 'dog' or 'robot'")
        positive = {
            "duration_s": self.duration_s,
            "imu_rate_hz": self.imu_rate_hz,
            "gnss_rate_hz": self.gnss_rate_hz,
        }
        for name, value in positive.items():
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"SimConfig.{name} = {value!r} must be > 0")
        if not 0.0 <= self.stationary_start_s < self.duration_s:
            raise ValueError(
                f"stationary_start_s = {self.stationary_start_s} must lie in [0, duration_s)"
            )
        if self.gnss_rate_hz > self.imu_rate_hz:
            raise ValueError("gnss_rate_hz must not exceed imu_rate_hz")
        _check_gait(self.gait, self.imu_rate_hz)

    def to_json(self) -> dict[str, Any]:
        """A JSON-serialisable dict of every setting (tuples become lists)."""
        result: dict[str, Any] = _jsonable(dataclasses.asdict(self))
        return result

    @classmethod
    def from_json(cls, obj: dict[str, Any]) -> SimConfig:
        """Rebuild a config from :meth:`to_json` output."""
        gait = dict(obj["gait"])
        gait["speed_classes"] = tuple(
            SpeedClass(c["name"], _pair(c["speed_range_mps"]), float(c["weight"]))
            for c in gait["speed_classes"]
        )
        gait["stride_hz_range"] = _pair(gait["stride_hz_range"])
        path: dict[str, Any] = {
            k: tuple(v) if isinstance(v, list) else v for k, v in obj["path"].items()
        }
        top = dict(obj)
        top.update(
            gait=GaitParams(**gait),
            path=PathParams(**path),
            gnss=GnssParams(**obj["gnss"]),
            sensor_errors=SensorErrors(**obj["sensor_errors"]),
            origin_lla=tuple(obj["origin_lla"]),
            mount_rpy_deg=tuple(obj["mount_rpy_deg"]),
        )
        return cls(**top)


def _pair(values: Any) -> tuple[float, float]:
    return float(values[0]), float(values[1])


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    return value


def _check_gait(gait: GaitParams, imu_rate_hz: float) -> None:
    low, high = gait.speed_range_mps
    if not 0.0 < low < high:
        raise ValueError(f"speed range ({low}, {high}) m/s must satisfy 0 < low < high")
    f_low, f_high = gait.stride_hz_range
    if not 0.0 < f_low <= f_high:
        raise ValueError(f"stride_hz_range ({f_low}, {f_high}) must satisfy 0 < low <= high")
    if not 0.0 < gait.double_support_fraction < 1.0:
        raise ValueError("double_support_fraction must lie in (0, 1)")
    if gait.froude_limit is not None and not gait.froude_limit > 0.0:
        raise ValueError("froude_limit must be None or > 0")
    if gait.steps_per_stride < 1:
        raise ValueError("steps_per_stride must be >= 1")
    step_hz = f_high * gait.steps_per_stride
    if 4.0 * step_hz > imu_rate_hz / 2.0:
        raise ValueError(
            f"imu_rate_hz = {imu_rate_hz} is too low for a {step_hz} Hz step frequency "
            "(the bounce's 4th harmonic would alias)"
        )
    # The pendulum needs the half step below the (effective) leg length at every speed.
    for speed in (low, high):
        step_m = speed / (gait.steps_per_stride * _stride_hz_at(gait, speed))
        leg_m = effective_leg_length_m(gait, speed)
        if step_m / 2.0 >= 0.95 * leg_m:
            raise ValueError(
                f"step length {step_m:.2f} m at {speed} m/s is too long for an inverted "
                f"pendulum with leg length {leg_m:.2f} m"
            )


def effective_leg_length_m(gait: GaitParams, speed_mps: float) -> float:
    """L_eff = L + v² / (g · Fr_max): the compliant pendulum's leg length (L when rigid)."""
    if gait.froude_limit is None:
        return gait.leg_length_m
    return gait.leg_length_m + speed_mps * speed_mps / (G0_MPS2 * gait.froude_limit)


def _stride_hz_at(gait: GaitParams, speed_mps: float) -> float:
    low, high = gait.speed_range_mps
    x = min(max((speed_mps - low) / (high - low), 0.0), 1.0)
    s = x * x * x * (10.0 - 15.0 * x + 6.0 * x * x)
    f_low, f_high = gait.stride_hz_range
    return f_low + (f_high - f_low) * s


def _dog_config() -> dict[str, Any]:
    gait = GaitParams(
        speed_classes=(
            SpeedClass("walk", (0.5, 1.3), 0.35),
            SpeedClass("trot", (1.3, 2.8), 0.45),
            SpeedClass("gallop", (2.8, 4.0), 0.20),
        ),
        stride_hz_range=(1.5, 3.5),
        leg_length_m=0.4,
        froude_limit=1.5,
        double_support_fraction=0.5,
        surge_fraction=0.012,
    )
    path = PathParams(kind_weights=(0.30, 0.30, 0.15, 0.12, 0.13))
    gnss = GnssParams(white_sigma_m=0.5, gm_sigma_m=1.5, gm_tau_s=60.0, vertical_factor=1.8)
    return {
        "subject": "dog",
        "duration_s": 120.0,
        "imu_rate_hz": 125.0,
        "gnss_rate_hz": 1.0,
        "gnss": gnss,
        "gait": gait,
        "path": path,
    }


def _robot_config() -> dict[str, Any]:
    gait = GaitParams(
        speed_classes=(SpeedClass("trot", (0.2, 1.0), 1.0),),
        stride_hz_range=(1.2, 1.6),
        leg_length_m=0.5,
        froude_limit=1.5,
        double_support_fraction=0.5,
        surge_fraction=0.01,
        sway_fraction=0.02,
        pitch_amp_deg=1.5,
        roll_amp_deg=1.5,
        yaw_amp_deg=0.5,
        speed_fluctuation=0.01,
        step_min_speed_mps=0.1,
    )
    path = PathParams(
        kind_weights=(0.40, 0.45, 0.0, 0.15, 0.0),
        move_duration_s=(4.0, 15.0),
        arc_turn_rate_dps=(5.0, 20.0),
        max_lateral_acc_mps2=1.0,
        stop_duration_s=(1.5, 5.0),
        speed_transition_s=(1.0, 2.0),
        turn_transition_s=(0.8, 1.5),
        weave_amp_deg=0.0,
        grade_max=0.05,
        posture_pitch_max_deg=1.0,
        posture_roll_max_deg=1.0,
    )
    gnss = GnssParams(white_sigma_m=0.01, gm_sigma_m=0.0, gm_tau_s=60.0, vertical_factor=2.0)
    return {
        "subject": "robot",
        "duration_s": 120.0,
        "imu_rate_hz": 100.0,
        "gnss_rate_hz": 10.0,
        "gnss": gnss,
        "gait": gait,
        "path": path,
        "misalignment_max_deg": 1.0,
    }


def default_config(subject: Subject, **overrides: Any) -> SimConfig:
    """The default configuration of ``subject`` with top-level fields replaced by ``overrides``.

    Dog: 125 Hz IMU, 1 Hz standalone GNSS (0.5 m white + 1.5 m Gauss–Markov, τ = 60 s),
    walk/trot/gallop at 0.5–4 m/s, stride 1.5–3.5 Hz, stops, sniffing and sharp turns.
    Robot: ANYmal-like trot at 0.2–1.0 m/s, 100 Hz IMU, 10 Hz RTK (1 cm white), smooth
    turns. Both: paper sensor errors, 2 s stationary start.

    Nested settings are replaced whole, e.g. ``default_config("dog",
    gait=dataclasses.replace(default_config("dog").gait, leg_length_m=0.6))``.
    """
    if subject == "dog":
        fields = _dog_config()
    elif subject == "robot":
        fields = _robot_config()
    else:
        raise ValueError(f"subject {subject!r} is not 'dog' or 'robot'")
    known = {f.name for f in dataclasses.fields(SimConfig)}
    unknown = sorted(set(overrides) - known)
    if unknown:
        raise ValueError(f"unknown SimConfig field(s): {', '.join(unknown)}")
    fields.update(overrides)
    return SimConfig(**fields)
