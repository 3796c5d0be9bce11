"""Time-parameterized references r(t), r'(t), r''(t) for the tracking task (pure, batched).

Three shapes in the horizontal plane (NED, m; ``th = w t + th0``, ``w = 2 pi / period``),
each translated so that it passes through the home point at ``t = 0``:

* ``circle``: ``x = a cos(th)``, ``y = b sin(th)`` (``a = size_m[0] / 2``,
  ``b = size_m[1] / 2``: an ellipse; equal sizes give a circle).
* ``figure8``: the lemniscate of Gerono, ``x = a sin(th)``, ``y = b sin(2 th)``: ``size_m``
  is the full width and height (2 m x 1 m: a = 1, b = 0.5), one loop per ``period_s``.
* ``random``: per axis a sum of ``random_terms`` sinusoids with random frequencies in
  ``random_freq_hz`` and random phases; the amplitudes are scaled so that the speed and the
  acceleration never exceed ``max_speed_m_s`` / ``max_accel_m_s2`` (a sum of sinusoids is
  bounded by the sum of its terms' amplitudes), and each axis stays within ``size_m / 2``.
  ``z`` moves too, within ``size_m[2] / 2``.

Per episode the size is scaled by a factor drawn from ``size_scale``, the period from
``period_s`` (a range) and the start phase from ``[0, 2 pi) * phase_fraction``. Everything
is a ``(K, N)`` struct-of-arrays so it vectorizes over environments; nothing keeps state.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, NamedTuple

import numpy as np

from quadgym.config import check, check_number

KINDS = ("circle", "figure8", "random")


def _range(key: str, value, low: float = 0.0, strict: bool = True) -> None:
    ok = (
        len(value) == 2
        and all(math.isfinite(v) for v in value)
        and value[0] <= value[1]
        and (value[0] > low if strict else value[0] >= low)
    )
    check(ok, key, f"[min, max] with {low} {'<' if strict else '<='} min <= max", list(value))


@dataclass(frozen=True)
class TrackConfig:
    """The reference of ``quadgym/Track-v0`` and what the observation shows of it."""

    reference: Literal["circle", "figure8", "random"] = "figure8"
    size_m: tuple[float, float, float] = (2.0, 1.0, 0.0)
    size_scale: tuple[float, float] = (1.0, 1.0)
    period_s: tuple[float, float] = (10.0, 10.0)
    phase_fraction: float = 1.0
    random_terms: int = 3
    random_freq_hz: tuple[float, float] = (0.05, 0.2)
    max_speed_m_s: float = 1.5
    max_accel_m_s2: float = 2.0
    lookahead_steps: tuple[int, ...] = (10, 25)
    transient_s: float = 3.0
    success_rms_m: float = 0.15

    def __post_init__(self) -> None:
        check(self.reference in KINDS, "track.reference", f"one of {list(KINDS)}", self.reference)
        check(
            len(self.size_m) == 3 and all(math.isfinite(s) and s >= 0 for s in self.size_m),
            "track.size_m",
            "three finite sizes >= 0 (x, y, z full extent, m)",
            self.size_m,
        )
        _range("track.size_scale", self.size_scale)
        _range("track.period_s", self.period_s)
        check(
            0 <= self.phase_fraction <= 1, "track.phase_fraction", "in [0, 1]", self.phase_fraction
        )
        check(self.random_terms >= 1, "track.random_terms", "an integer >= 1", self.random_terms)
        _range("track.random_freq_hz", self.random_freq_hz)
        for key in ("max_speed_m_s", "max_accel_m_s2", "success_rms_m"):
            check_number(f"track.{key}", getattr(self, key), gt=0)
        check(
            all(isinstance(k, int) and k >= 0 for k in self.lookahead_steps),
            "track.lookahead_steps",
            "a list of integers >= 0 (control steps ahead)",
            list(self.lookahead_steps),
        )
        check_number("track.transient_s", self.transient_s, ge=0)


class Reference(NamedTuple):
    """Per-env parameters of the reference, ``(N,)`` or ``(3, K, N)`` arrays (see module)."""

    center: np.ndarray  # (3, N) NED m
    amp: np.ndarray  # (3, K, N) m
    omega: np.ndarray  # (3, K, N) rad/s
    phase: np.ndarray  # (3, K, N) rad


def _shape_terms(kind: str, a, b, omega, th0):
    """Amplitudes, angular rates and phases ``(3, K, N)`` of the sinusoid terms of a shape.

    Every shape is a sum of ``A sin(w t + p)`` terms per axis, so one evaluator serves all.
    """
    n = a.shape[0]
    amp, om, ph = (np.zeros((3, 1, n)) for _ in range(3))
    half_pi = 0.5 * math.pi
    if kind == "circle":  # x = a cos(th) = a sin(th + pi/2), y = b sin(th)
        amp[0, 0], om[0, 0], ph[0, 0] = a, omega, th0 + half_pi
        amp[1, 0], om[1, 0], ph[1, 0] = b, omega, th0
    else:  # figure8 (Gerono): x = a sin(th), y = b sin(2 th)
        amp[0, 0], om[0, 0], ph[0, 0] = a, omega, th0
        amp[1, 0], om[1, 0], ph[1, 0] = b, 2.0 * omega, 2.0 * th0
    return amp, om, ph


def _random_terms(rng: np.random.Generator, n: int, cfg: TrackConfig, scale: np.ndarray):
    """Random sums of sinusoids, amplitudes bounded by size, speed and acceleration."""
    k = cfg.random_terms
    f = rng.uniform(*cfg.random_freq_hz, size=(3, k, n))
    om = 2.0 * math.pi * f
    ph = rng.uniform(0.0, 2.0 * math.pi, size=(3, k, n))
    w = rng.uniform(0.2, 1.0, size=(3, k, n))
    w /= w.sum(axis=1, keepdims=True)  # sum of amplitudes per axis = 1 before scaling
    half = np.asarray(cfg.size_m, dtype=np.float64)[:, None] * 0.5 * scale[None, :]  # (3, N)
    per_axis = 1.0 / math.sqrt(3.0)  # each axis within bound / sqrt(3): the norm stays within
    speed = np.einsum("akn,akn->an", w, om)  # |v_axis| <= A * sum(w om)
    accel = np.einsum("akn,akn->an", w, om * om)
    with np.errstate(divide="ignore"):
        cap = np.minimum.reduce(
            [
                half,
                per_axis * cfg.max_speed_m_s / speed,
                per_axis * cfg.max_accel_m_s2 / accel,
            ]
        )
    return w * cap[:, None, :], om, ph


def sample_reference(
    rng: np.random.Generator, n: int, home: np.ndarray, cfg: TrackConfig
) -> Reference:
    """Draw ``n`` references around ``home`` (3,) or (3, n) (size, period, phase per env)."""
    scale = rng.uniform(*cfg.size_scale, size=n)
    period = rng.uniform(*cfg.period_s, size=n)
    th0 = cfg.phase_fraction * rng.uniform(0.0, 2.0 * math.pi, size=n)
    center = np.broadcast_to(np.asarray(home, dtype=np.float64).reshape(3, -1), (3, n)).copy()
    if cfg.reference == "random":
        amp, om, ph = _random_terms(rng, n, cfg, scale)
    else:
        a = 0.5 * cfg.size_m[0] * scale
        b = 0.5 * cfg.size_m[1] * scale
        amp, om, ph = _shape_terms(cfg.reference, a, b, 2.0 * math.pi / period, th0)
    return Reference(center, amp, om, ph)


def evaluate(ref: Reference, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position, velocity and acceleration ``(3, N)`` of the references at times ``t`` (N,) s.

    The reference is ``center + sum_k A_k (sin(w_k t + p_k) - sin(p_k))``: it starts at the
    centre (the home point) at ``t = 0``, so the start distribution of hover applies.
    """
    t = np.asarray(t, dtype=np.float64)
    arg = ref.omega * t + ref.phase
    s, c = np.sin(arg), np.cos(arg)
    pos = ref.center + np.add.reduce(ref.amp * (s - np.sin(ref.phase)), axis=1)
    vel = np.add.reduce(ref.amp * ref.omega * c, axis=1)
    acc = -np.add.reduce(ref.amp * ref.omega * ref.omega * s, axis=1)
    return pos, vel, acc
