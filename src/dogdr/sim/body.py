"""Body motion: the path plus the gait's bounce, sway and rocking, with exact derivatives.

Frames: navigation NED (g_n = [0, 0, +9.80665] m/s²); body FRD (x forward, y right,
z down); sensor = body rotated by the nominal mount (default 180° about body x, so
sensor z points up and reads +g at rest) and then by a fixed misalignment.

Trunk position (NED) = path + gait offsets:

    p_NE = ∫ v [cos ψ, sin ψ] dt + R(ψ) [x_surge, y_sway],   p_D = −∫ v γ dt + z_bounce,

with speed v, path heading ψ, terrain grade γ. The integrals are evaluated with
3-point Gauss–Legendre quadrature on every sample interval (error ~ Δt⁶, far below a
micrometre); everything else is analytic, and :mod:`dogdr.sim.jet` carries the exact
first and second derivatives through the formulas: velocity and kinematic acceleration
are the exact derivatives of the returned positions.

Gait: step frequency f(v) rises smoothly with speed; gait phase φ = 2π ∫ f dt (a step
every 2π); step length s = v / f. Inverted pendulum: over one step the leg of length
L_eff pivots over the foot, the hip moves from −s/2 to +s/2 and its height follows the
arc, so the depth below the apex is

    h(w) = L_eff − sqrt(L_eff² − (w s/2)²),  w ∈ [−1, 1] across the step,

and the bounce amplitude h(±1) = L_eff − sqrt(L_eff² − (s/2)²) grows with s. The arc is
written h ≈ a₂ w² + a₄ w⁴ with a₂ = s²/(8 L_eff) (its exact curvature) and
a₄ = h(±1) − a₂ (its exact depth), and each periodic w^n is expanded as a cosine series
in φ. At foot contact (φ = 2πn, the true step instants) the vertical velocity reverses;
that impact is spread over the double-support phase by a periodic Gaussian of standard
deviation ``double_support_fraction / 4`` of a step (Fourier factor exp(−2π²k²σ²)); the
smoothing also rounds the arc's lowest point, so the hip's vertical travel per step is
h(±1) times ≈ 0.98 (fraction 0.02), 0.76 (0.3) or 0.60 (0.5, the default). The vertical
acceleration range per step scales with v²/L_eff: physically linked to the step length,
as Weinberg's s = k (a_max − a_min)^{1/4} assumes.

The series drop their means, so the mean trunk height does not change with speed.

Compliant legs (``froude_limit`` = Fr_max): L_eff = L + v²/(g Fr_max) keeps the stance
deceleration v²/L_eff below Fr_max · g at any speed (with Fr_max ≤ 1 the specific force
never turns negative); the rigid pendulum (None) reaches v²/L > g above the walk–run
transition and gives unrealistic multi-g swings at a gallop.

Orientation: ZYX Euler angles of body in NED: yaw = ψ + yaw sway (stride frequency),
pitch = posture + grade γ (as an angle, small-slope approximation) + sniffing +
oscillation (step frequency), roll = posture +
oscillation (stride frequency); rocking while sniffing. Oscillation amplitudes scale with
s/L, so they vanish standing still. Body rate from the Euler rates:

    ω_b = [φ̇ − ψ̇ sin θ,  θ̇ cos φ + ψ̇ sin φ cos θ,  −θ̇ sin φ + ψ̇ cos φ cos θ].

Sensor signals: ω_s = R_sb ω_b, f_s = R_sn (a_n − g_n).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from dogdr.sim import jet as jt
from dogdr.sim.config import G0_MPS2, GaitParams, SimConfig
from dogdr.sim.jet import Jet
from dogdr.sim.path import PathProfiles

FloatArray = NDArray[np.float64]
_DEG = math.pi / 180.0
GRAVITY_NED_MPS2 = np.array([0.0, 0.0, G0_MPS2])

_GL_NODES = np.array([-math.sqrt(0.6), 0.0, math.sqrt(0.6)])
_GL_WEIGHTS = np.array([5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0])


@dataclass(frozen=True)
class BodyDraws:
    """Per-recording random constants of the body model."""

    posture_roll_rad: float
    posture_pitch_rad: float
    fluct_amp: FloatArray
    fluct_hz: FloatArray
    fluct_phase: FloatArray
    weave_amp_rad: FloatArray
    weave_hz: FloatArray
    weave_phase: FloatArray
    gait_phase: FloatArray  # sway, pitch, roll, yaw, rock-roll, rock-pitch offsets
    rock_hz: FloatArray  # roll, pitch
    misalignment: Rotation


def draw_body(rng: np.random.Generator, config: SimConfig) -> BodyDraws:
    """Draw the posture, fluctuations, gait phase offsets and mounting misalignment."""
    path = config.path
    fluct_amp = rng.dirichlet(np.ones(3)) * config.gait.speed_fluctuation
    weave_amp = rng.dirichlet(np.ones(2)) * path.weave_amp_deg * _DEG
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    angle_rad = rng.uniform(0.0, config.misalignment_max_deg) * _DEG
    return BodyDraws(
        posture_roll_rad=rng.uniform(-1.0, 1.0) * path.posture_roll_max_deg * _DEG,
        posture_pitch_rad=rng.uniform(-1.0, 1.0) * path.posture_pitch_max_deg * _DEG,
        fluct_amp=fluct_amp,
        fluct_hz=rng.uniform(0.05, 0.4, size=3),
        fluct_phase=rng.uniform(0.0, 2.0 * math.pi, size=3),
        weave_amp_rad=weave_amp,
        weave_hz=rng.uniform(0.05, 0.3, size=2),
        weave_phase=rng.uniform(0.0, 2.0 * math.pi, size=2),
        gait_phase=rng.uniform(0.0, 2.0 * math.pi, size=6),
        rock_hz=rng.uniform(0.5, 1.5, size=2),
        misalignment=Rotation.from_rotvec(axis * angle_rad),
    )


def _sine_sum(t_s: FloatArray, amp: FloatArray, hz: FloatArray, phase: FloatArray) -> Jet:
    """Σ a_i sin(2π f_i t + p_i) with exact derivatives."""
    t = Jet.time(t_s)
    total = Jet.const(0.0, len(t_s))
    for a, f, p in zip(amp, hz, phase, strict=True):
        total = total + float(a) * jt.sin(t * (2.0 * math.pi * float(f)) + float(p))
    return total


@dataclass(frozen=True)
class PathState:
    """Speed, heading, grade and step frequency at some times, as jets."""

    speed_mps: Jet
    heading_rad: Jet
    grade: Jet
    step_hz: Jet


def step_frequency_hz(speed_mps: Jet, gait: GaitParams) -> Jet:
    """f(v) = n_steps (f_lo + (f_hi − f_lo) S(clip((v − v_lo)/(v_hi − v_lo)))), S quintic."""
    v_low, v_high = gait.speed_range_mps
    f_low, f_high = gait.stride_hz_range
    x = (speed_mps - v_low) / (v_high - v_low)
    stride = f_low + (f_high - f_low) * jt.smoothstep_clipped(x)
    return stride * float(gait.steps_per_stride)


def path_state(
    t_s: FloatArray, profiles: PathProfiles, draws: BodyDraws, gait: GaitParams
) -> PathState:
    """v = V (1 + ε), ψ = ψ₀ + ∫ r + (V / v_max) weave, γ and f(v) at ``t_s``."""
    level = profiles.speed_mps.jet(t_s)
    fluct = _sine_sum(t_s, draws.fluct_amp, draws.fluct_hz, draws.fluct_phase)
    speed = level * (fluct + 1.0)
    rate = profiles.turn_rate_rps.jet(t_s)
    turned = Jet(profiles.turn_rate_rps.integral(t_s) + profiles.heading0_rad, rate.v, rate.d)
    weave = _sine_sum(t_s, draws.weave_amp_rad, draws.weave_hz, draws.weave_phase)
    heading = turned + level * weave * (1.0 / gait.speed_range_mps[1])
    return PathState(speed, heading, profiles.grade.jet(t_s), step_frequency_hz(speed, gait))


def _sine_sum_value(
    t_s: FloatArray, amp: FloatArray, hz: FloatArray, phase: FloatArray
) -> FloatArray:
    """Σ a_i sin(2π f_i t + p_i), values only."""
    total = np.zeros_like(t_s)
    for a, f, p in zip(amp, hz, phase, strict=True):
        total += a * np.sin((2.0 * math.pi * f) * t_s + p)
    return total


def _path_rates(
    t_s: FloatArray, profiles: PathProfiles, draws: BodyDraws, gait: GaitParams
) -> FloatArray:
    """Integrands (dN/dt, dE/dt, dD/dt, dφ/dt) of the path, shape (N, 4).

    The values of :func:`path_state` (the same formulas without derivatives, for speed:
    the quadrature evaluates them at three nodes per sample interval).
    """
    level = profiles.speed_mps.value(t_s)
    v = level * (1.0 + _sine_sum_value(t_s, draws.fluct_amp, draws.fluct_hz, draws.fluct_phase))
    weave = _sine_sum_value(t_s, draws.weave_amp_rad, draws.weave_hz, draws.weave_phase)
    psi = (
        profiles.turn_rate_rps.integral(t_s)
        + profiles.heading0_rad
        + level * weave * (1.0 / gait.speed_range_mps[1])
    )
    v_low, v_high = gait.speed_range_mps
    f_low, f_high = gait.stride_hz_range
    shape = jt.smoothstep_value((v - v_low) / (v_high - v_low))
    step_hz = (f_low + (f_high - f_low) * shape) * float(gait.steps_per_stride)
    return np.column_stack(
        [
            v * np.cos(psi),
            v * np.sin(psi),
            -v * profiles.grade.value(t_s),
            2.0 * math.pi * step_hz,
        ]
    )


def cumulative_gauss_legendre(
    t_s: FloatArray, integrand: Callable[[FloatArray], FloatArray]
) -> FloatArray:
    """∫_{t_0}^{t_k} g dt for every k by 3-point Gauss–Legendre on each interval.

    ∫_a^b g ≈ (b − a)/2 Σ_j w_j g((a + b)/2 + (b − a)/2 x_j), exact for degree-5 polynomials.
    ``integrand`` maps times (M,) to values (M, C); returns (N, C), zero at k = 0.
    """
    mid = 0.5 * (t_s[1:] + t_s[:-1])
    half = 0.5 * np.diff(t_s)
    nodes = (mid[:, None] + half[:, None] * _GL_NODES[None, :]).ravel()
    values = integrand(nodes).reshape(len(mid), 3, -1)
    pieces = np.einsum("j,kjc->kc", _GL_WEIGHTS, values) * half[:, None]
    return np.vstack([np.zeros((1, pieces.shape[1])), np.cumsum(pieces, axis=0)])


def bounce_coefficients(double_support_fraction: float) -> tuple[FloatArray, FloatArray]:
    """Cosine-series coefficients (k = 1..K) of the smoothed periodic w² and w⁴.

    With w = 2u − 1 over a step u ∈ [0, 1):
        w² = 1/3 + Σ 4/(π²k²) cos 2πku,   w⁴ = 1/5 + Σ (8/(π²k²) − 48/(π⁴k⁴)) cos 2πku,
    each multiplied by the Gaussian smoothing factor exp(−2π²k²σ²), σ = fraction / 4;
    K stops where that factor falls below 1e-9 (the means are dropped).
    """
    sigma = double_support_fraction / 4.0
    k_max = math.ceil(math.sqrt(math.log(1e9) / (2.0 * math.pi**2 * sigma**2)))
    k = np.arange(1, k_max + 1, dtype=np.float64)
    smooth = np.exp(-2.0 * math.pi**2 * k**2 * sigma**2)
    c2 = 4.0 / (math.pi**2 * k**2) * smooth
    c4 = (8.0 / (math.pi**2 * k**2) - 48.0 / (math.pi**4 * k**4)) * smooth
    return c2, c4


@dataclass(frozen=True)
class GaitState:
    """The gait at the sample times: phase φ (rad), step length s (m), bounce (m, down)."""

    phase_rad: Jet
    step_length_m: Jet
    bounce_down_m: Jet
    bounce_amplitude_m: FloatArray


def gait_state(phase_rad: Jet, speed_mps: Jet, step_hz: Jet, gait: GaitParams) -> GaitState:
    """Inverted-pendulum bounce: a₂ w² + a₄ w⁴ series in φ, a₂ = s²/(8L), a₄ = h − a₂."""
    step = speed_mps / step_hz
    leg = Jet.const(gait.leg_length_m, len(step.v))
    if gait.froude_limit is not None:
        leg = leg + speed_mps * speed_mps * (1.0 / (G0_MPS2 * gait.froude_limit))
    half_sq = step * step * 0.25
    depth = leg - jt.sqrt(leg * leg - half_sq)
    a2 = half_sq / leg * 0.5
    a4 = depth - a2
    c2, c4 = bounce_coefficients(gait.double_support_fraction)
    series2, series4 = jt.cos_series(phase_rad, c2, c4)
    bounce = a2 * series2 + a4 * series4
    return GaitState(phase_rad, step, bounce, depth.v)


@dataclass(frozen=True)
class Kinematics:
    """Exact trunk motion at the sample times (arrays of shape (N,) or (N, 3))."""

    pos_ned_m: FloatArray
    vel_ned_mps: FloatArray
    acc_ned_mps2: FloatArray
    euler_zyx_rad: FloatArray  # yaw, pitch, roll of body in NED
    body_rate_rps: FloatArray  # ω_b in body FRD
    speed_mps: FloatArray
    heading_rad: FloatArray
    phase_rad: FloatArray
    step_hz: FloatArray
    step_length_m: FloatArray
    bounce_amplitude_m: FloatArray


def _quadrature_jet(integral: FloatArray, rate: Jet) -> Jet:
    """A jet whose value is a quadrature of ``rate`` and whose derivatives are ``rate``'s."""
    return Jet(integral, rate.v, rate.d)


def _attitude(
    t_s: FloatArray,
    state: PathState,
    gait_now: GaitState,
    profiles: PathProfiles,
    draws: BodyDraws,
    gait: GaitParams,
) -> tuple[Jet, Jet, Jet]:
    """Yaw, pitch, roll jets of body FRD in NED."""
    rel = gait_now.step_length_m * (1.0 / gait.leg_length_m)
    phi = gait_now.phase_rad
    half = phi * 0.5
    ph = draws.gait_phase
    t = Jet.time(t_s)
    rock = profiles.rock_rad.jet(t_s)
    yaw = state.heading_rad + rel * (gait.yaw_amp_deg * _DEG) * jt.sin(half + float(ph[3]))
    pitch = (
        state.grade
        + profiles.sniff_pitch_rad.jet(t_s)
        + rel * (gait.pitch_amp_deg * _DEG) * jt.sin(phi + float(ph[1]))
        + rock * jt.sin(t * (2.0 * math.pi * float(draws.rock_hz[1])) + float(ph[5]))
        + draws.posture_pitch_rad
    )
    roll = (
        rel * (gait.roll_amp_deg * _DEG) * jt.sin(half + float(ph[2]))
        + rock * jt.sin(t * (2.0 * math.pi * float(draws.rock_hz[0])) + float(ph[4]))
        + draws.posture_roll_rad
    )
    return yaw, pitch, roll


def body_rate_rps(yaw: Jet, pitch: Jet, roll: Jet) -> FloatArray:
    """ω_b = [φ̇ − ψ̇ sθ, θ̇ cφ + ψ̇ sφ cθ, −θ̇ sφ + ψ̇ cφ cθ] (ZYX Euler rates), (N, 3)."""
    s_th, c_th = np.sin(pitch.v), np.cos(pitch.v)
    s_ph, c_ph = np.sin(roll.v), np.cos(roll.v)
    return np.column_stack(
        [
            roll.d - yaw.d * s_th,
            pitch.d * c_ph + yaw.d * s_ph * c_th,
            -pitch.d * s_ph + yaw.d * c_ph * c_th,
        ]
    )


def kinematics(
    t_s: FloatArray, profiles: PathProfiles, draws: BodyDraws, gait: GaitParams
) -> Kinematics:
    """Trunk position, velocity, acceleration, attitude and body rate at ``t_s`` (t_s[0] = 0)."""
    integrals = cumulative_gauss_legendre(
        t_s, lambda t: _path_rates(t, profiles, draws, gait)
    )
    state = path_state(t_s, profiles, draws, gait)
    v, psi = state.speed_mps, state.heading_rad
    cos_psi, sin_psi = jt.cos(psi), jt.sin(psi)
    north = _quadrature_jet(integrals[:, 0], v * cos_psi)
    east = _quadrature_jet(integrals[:, 1], v * sin_psi)
    down = _quadrature_jet(integrals[:, 2], -(v * state.grade))
    phase = _quadrature_jet(integrals[:, 3], state.step_hz * (2.0 * math.pi))
    gait_now = gait_state(phase, v, state.step_hz, gait)
    step = gait_now.step_length_m
    surge = gait.surge_fraction * step * jt.sin(phase)
    sway = gait.sway_fraction * step * jt.sin(phase * 0.5 + float(draws.gait_phase[0]))
    north = north + surge * cos_psi - sway * sin_psi
    east = east + surge * sin_psi + sway * cos_psi
    down = down + gait_now.bounce_down_m
    yaw, pitch, roll = _attitude(t_s, state, gait_now, profiles, draws, gait)
    axes = (north, east, down)
    return Kinematics(
        pos_ned_m=np.column_stack([a.v for a in axes]),
        vel_ned_mps=np.column_stack([a.d for a in axes]),
        acc_ned_mps2=np.column_stack([a.dd for a in axes]),
        euler_zyx_rad=np.column_stack([yaw.v, pitch.v, roll.v]),
        body_rate_rps=body_rate_rps(yaw, pitch, roll),
        speed_mps=v.v,
        heading_rad=psi.v,
        phase_rad=phase.v,
        step_hz=state.step_hz.v,
        step_length_m=step.v,
        bounce_amplitude_m=gait_now.bounce_amplitude_m,
    )


def sensor_mount(config: SimConfig, draws: BodyDraws) -> Rotation:
    """R_bs: the nominal mount (ZYX roll, pitch, yaw in body FRD), then the misalignment."""
    roll, pitch, yaw = config.mount_rpy_deg
    nominal = Rotation.from_euler("ZYX", [yaw, pitch, roll], degrees=True)
    return nominal * draws.misalignment


def euler_zyx_matrix(
    yaw_rad: FloatArray, pitch_rad: FloatArray, roll_rad: FloatArray
) -> FloatArray:
    """R = R_z(ψ) R_y(θ) R_x(φ), shape (N, 3, 3)."""
    cy, sy = np.cos(yaw_rad), np.sin(yaw_rad)
    cp, sp = np.cos(pitch_rad), np.sin(pitch_rad)
    cr, sr = np.cos(roll_rad), np.sin(roll_rad)
    rows = [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
    return np.stack([np.stack(row, axis=-1) for row in rows], axis=-2)


def euler_zyx_quat_wxyz(
    yaw_rad: FloatArray, pitch_rad: FloatArray, roll_rad: FloatArray
) -> FloatArray:
    """q = q_z(ψ) ⊗ q_y(θ) ⊗ q_x(φ), scalar first, shape (N, 4)."""
    cy, sy = np.cos(0.5 * yaw_rad), np.sin(0.5 * yaw_rad)
    cp, sp = np.cos(0.5 * pitch_rad), np.sin(0.5 * pitch_rad)
    cr, sr = np.cos(0.5 * roll_rad), np.sin(0.5 * roll_rad)
    return np.column_stack(
        [
            cy * cp * cr + sy * sp * sr,
            cy * cp * sr - sy * sp * cr,
            cy * sp * cr + sy * cp * sr,
            sy * cp * cr - cy * sp * sr,
        ]
    )


def quat_multiply_wxyz(p: FloatArray, q: FloatArray) -> FloatArray:
    """Hamilton product p ⊗ q of scalar-first quaternions (broadcasting over rows)."""
    pw, px, py, pz = np.moveaxis(np.atleast_2d(p), -1, 0)
    qw, qx, qy, qz = np.moveaxis(np.atleast_2d(q), -1, 0)
    return np.column_stack(
        [
            pw * qw - px * qx - py * qy - pz * qz,
            pw * qx + px * qw + py * qz - pz * qy,
            pw * qy - px * qz + py * qw + pz * qx,
            pw * qz + px * qy - py * qx + pz * qw,
        ]
    )


def canonical_wxyz(quat: FloatArray) -> FloatArray:
    """The same rotations with w ≥ 0, unit norm."""
    sign = np.where(quat[:, :1] < 0.0, -1.0, 1.0)
    unit = quat / np.linalg.norm(quat, axis=1, keepdims=True)
    return np.asarray(unit * sign, dtype=np.float64)


@dataclass(frozen=True)
class SensorSignals:
    """Orientations (scalar-first, w ≥ 0) and clean sensor-frame signals, N rows."""

    quat_nb_wxyz: FloatArray
    quat_ns_wxyz: FloatArray
    gyr_rps: FloatArray
    acc_mps2: FloatArray


def sensor_signals(kin: Kinematics, mount_bs: Rotation) -> SensorSignals:
    """R_ns = R_nb R_bs, clean gyro ω_s = R_sb ω_b and specific force f_s = R_sn (a_n − g_n)."""
    yaw, pitch, roll = kin.euler_zyx_rad.T
    r_nb = euler_zyx_matrix(yaw, pitch, roll)
    m_bs = np.asarray(mount_bs.as_matrix(), dtype=np.float64)
    q_bs = np.roll(np.asarray(mount_bs.as_quat(), dtype=np.float64), 1)
    q_nb = euler_zyx_quat_wxyz(yaw, pitch, roll)
    gyr = kin.body_rate_rps @ m_bs  # rows: R_bs^T ω_b
    body_force = np.einsum("nji,nj->ni", r_nb, kin.acc_ned_mps2 - GRAVITY_NED_MPS2)
    return SensorSignals(
        quat_nb_wxyz=canonical_wxyz(q_nb),
        quat_ns_wxyz=canonical_wxyz(quat_multiply_wxyz(q_nb, q_bs)),
        gyr_rps=np.asarray(gyr, dtype=np.float64),
        acc_mps2=np.asarray(body_force @ m_bs, dtype=np.float64),
    )


def step_instants_s(kin: Kinematics, t_s: FloatArray, min_speed_mps: float) -> FloatArray:
    """Times where φ crosses 2πn (foot contact) while v ≥ ``min_speed_mps``.

    t* = t_k + (2πn − φ_k) / φ̇_k, a Newton step from the sample before the crossing.
    """
    cycles = np.floor(kin.phase_rad / (2.0 * math.pi))
    k = np.flatnonzero(np.diff(cycles) > 0)
    target = (cycles[k] + 1.0) * 2.0 * math.pi
    rate = 2.0 * math.pi * kin.step_hz[k]
    times = t_s[k] + (target - kin.phase_rad[k]) / rate
    keep = kin.speed_mps[k] >= min_speed_mps
    return np.asarray(times[keep], dtype=np.float64)
