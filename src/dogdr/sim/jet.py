"""Second-order jets: a value with its first and second time derivatives, element-wise.

The simulator writes its motion model as ordinary formulas on :class:`Jet` objects; the
arithmetic carries the exact derivatives along (forward-mode differentiation), so the
accelerations and angular rates it returns are the exact derivatives of the positions
and angles it returns (no finite differences, no splines).

Rules, for u = u(t), w = w(t):
    (u w)'  = u' w + u w',           (u w)'' = u'' w + 2 u' w' + u w''
    (1/w)'  = −w'/w²,                (1/w)'' = 2 w'²/w³ − w''/w²
    (√u)'   = u'/(2√u),              (√u)''  = u''/(2√u) − u'²/(4 u^{3/2})
    (sin u)' = u' cos u,             (sin u)'' = u'' cos u − u'² sin u
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class Jet:
    """``v`` the value, ``d`` its first and ``dd`` its second time derivative, shape (N,)."""

    v: FloatArray
    d: FloatArray
    dd: FloatArray

    @staticmethod
    def const(value: float, n: int) -> Jet:
        """A constant: value everywhere, zero derivatives."""
        return Jet(np.full(n, value), np.zeros(n), np.zeros(n))

    @staticmethod
    def time(t_s: FloatArray) -> Jet:
        """The time itself: t, 1, 0."""
        return Jet(t_s, np.ones_like(t_s), np.zeros_like(t_s))

    def __add__(self, other: Jet | float) -> Jet:
        if isinstance(other, Jet):
            return Jet(self.v + other.v, self.d + other.d, self.dd + other.dd)
        return Jet(self.v + other, self.d, self.dd)

    __radd__ = __add__

    def __neg__(self) -> Jet:
        return Jet(-self.v, -self.d, -self.dd)

    def __sub__(self, other: Jet | float) -> Jet:
        return self + (-other)

    def __rsub__(self, other: float) -> Jet:
        return (-self) + other

    def __mul__(self, other: Jet | float) -> Jet:
        if isinstance(other, Jet):
            return Jet(
                self.v * other.v,
                self.d * other.v + self.v * other.d,
                self.dd * other.v + 2.0 * self.d * other.d + self.v * other.dd,
            )
        return Jet(self.v * other, self.d * other, self.dd * other)

    __rmul__ = __mul__

    def __truediv__(self, other: Jet | float) -> Jet:
        if isinstance(other, Jet):
            return self * reciprocal(other)
        return self * (1.0 / other)


def reciprocal(w: Jet) -> Jet:
    """1/w with (1/w)' = −w'/w² and (1/w)'' = 2w'²/w³ − w''/w²."""
    inv = 1.0 / w.v
    inv2 = inv * inv
    return Jet(inv, -w.d * inv2, 2.0 * w.d * w.d * inv2 * inv - w.dd * inv2)


def sqrt(u: Jet) -> Jet:
    """√u with (√u)' = u'/(2√u) and (√u)'' = u''/(2√u) − u'²/(4u^{3/2}); needs u > 0."""
    root = np.sqrt(u.v)
    half_inv = 0.5 / root
    return Jet(root, u.d * half_inv, u.dd * half_inv - u.d * u.d * half_inv / (2.0 * u.v))


def sin(u: Jet) -> Jet:
    """sin u with (sin u)' = u' cos u and (sin u)'' = u'' cos u − u'² sin u."""
    s, c = np.sin(u.v), np.cos(u.v)
    return Jet(s, u.d * c, u.dd * c - u.d * u.d * s)


def cos(u: Jet) -> Jet:
    """cos u with (cos u)' = −u' sin u and (cos u)'' = −u'' sin u − u'² cos u."""
    s, c = np.sin(u.v), np.cos(u.v)
    return Jet(c, -u.d * s, -u.dd * s - u.d * u.d * c)


def smoothstep_clipped(x: Jet) -> Jet:
    """S(clip(x, 0, 1)) with the quintic S(x) = 6x⁵ − 15x⁴ + 10x³ (C² at both ends)."""
    inside = (x.v > 0.0) & (x.v < 1.0)
    xc = np.clip(x.v, 0.0, 1.0)
    s0, s1, s2 = smoothstep(xc)
    s1 = np.where(inside, s1, 0.0)
    s2 = np.where(inside, s2, 0.0)
    return Jet(s0, s1 * x.d, s2 * x.d * x.d + s1 * x.dd)


def smoothstep(x: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """S(x) = 6x⁵ − 15x⁴ + 10x³ and its derivatives S' = 30x²(x−1)², S'' = 60x(x−1)(2x−1)."""
    x2 = x * x
    value = x2 * x * (10.0 + x * (-15.0 + 6.0 * x))
    xm1 = x - 1.0
    first = 30.0 * x2 * xm1 * xm1
    second = 60.0 * x * xm1 * (2.0 * x - 1.0)
    return value, first, second


def smoothstep_value(x: FloatArray) -> FloatArray:
    """S(clip(x, 0, 1)), values only."""
    xc = np.clip(x, 0.0, 1.0)
    return np.asarray(xc * xc * xc * (10.0 + xc * (-15.0 + 6.0 * xc)), dtype=np.float64)


def smoothstep_integral(x: FloatArray) -> FloatArray:
    """∫₀ˣ S = x⁶ − 3x⁵ + 2.5x⁴ for 0 ≤ x ≤ 1, 0 below and x − ½ above."""
    xc = np.clip(x, 0.0, 1.0)
    inner = xc**4 * (2.5 + xc * (-3.0 + xc))
    return np.where(x > 1.0, x - 0.5, inner)


def cos_series(phase: Jet, *coeffs: FloatArray) -> list[Jet]:
    """Σ_k c_k cos(k φ), k = 1..K, for each coefficient array, with derivatives via φ', φ''.

    (Σ c_k cos kφ)' = −φ' Σ k c_k sin kφ,
    (Σ c_k cos kφ)'' = −φ'² Σ k² c_k cos kφ − φ'' Σ k c_k sin kφ.
    cos kφ and sin kφ come from the angle-addition recursion (two trig calls in all).
    """
    c1, s1 = np.cos(phase.v), np.sin(phase.v)
    ck, sk = c1.copy(), s1.copy()
    n_terms = max(len(c) for c in coeffs)
    sums = [[np.zeros_like(c1) for _ in range(3)] for _ in coeffs]
    for k in range(1, n_terms + 1):
        for (value, k_sin, k2_cos), c in zip(sums, coeffs, strict=True):
            if k <= len(c):
                weight = float(c[k - 1])
                value += weight * ck
                k_sin += (k * weight) * sk
                k2_cos += (k * k * weight) * ck
        ck, sk = ck * c1 - sk * s1, sk * c1 + ck * s1
    return [
        Jet(value, -phase.d * k_sin, -phase.d * phase.d * k2_cos - phase.dd * k_sin)
        for value, k_sin, k2_cos in sums
    ]
