"""Izhikevich neurons (paper §3.9.1; Izhikevich 2003).

    dv/dt = 0.04 v² + 5 v + 140 − u + I
    du/dt = a (b v − u)
    if v ≥ 30 mV:  v ← c,  u ← u + d

Integration: explicit Euler on a coarse sub-step h (default 0.5 ms, ten per 5 ms control
step), refined to ``n_fine`` micro-steps of h/n_fine where the membrane moves fast — when
v > ``v_refine`` (−45 mV) or a coarse step would change v by more than ``dv_refine``
(4 mV) — i.e. near and right after a spike. Far from threshold the dynamics are slow and
the coarse step is accurate; near threshold the micro-steps are those of a 0.1 ms
reference. This keeps firing rates of RS and FS neurons within 3 % of a 0.1 ms Euler
reference (tests/test_neural_izhikevich.py) while refining only ~2 % of the neurons of an
active network per sub-step.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

V_PEAK = 30.0  # mV, spike cut-off


@dataclass(frozen=True)
class NeuronType:
    """Izhikevich parameters of a neuron class."""

    a: float
    b: float
    c: float
    d: float

    @property
    def v_rest(self) -> float:
        """Stable resting potential at I = 0 (mV): the lower root of 0.04v² + (5−b)v + 140 = 0."""
        p = 5.0 - self.b
        return (-p - np.sqrt(p * p - 4 * 0.04 * 140.0)) / (2 * 0.04)


@numba.njit(cache=True, inline="always")
def dv_dt(v, u, current):
    """Eq. 1, membrane: dv/dt = 0.04 v² + 5 v + 140 − u + I (mV/ms)."""
    return 0.04 * v * v + 5.0 * v + 140.0 - u + current


@numba.njit(cache=True, inline="always")
def du_dt(v, u, a, b):
    """Eq. 1, recovery: du/dt = a (b v − u)."""
    return a * (b * v - u)


@numba.njit(cache=True, inline="always")
def _euler(v, u, a, b, current, h):
    return v + h * dv_dt(v, u, current), u + h * du_dt(v, u, a, b)


@numba.njit(cache=True, inline="always")
def advance(v, u, a, b, c, d, current, h, n_fine, v_refine, dv_refine):
    """One coarse sub-step ``h`` (ms) of one neuron, refined near threshold; returns (v, u, spikes)."""
    spikes = 0
    dv = dv_dt(v, u, current)
    if v > v_refine or abs(dv * h) > dv_refine:
        hf = h / n_fine
        for _ in range(n_fine):
            v, u = _euler(v, u, a, b, current, hf)
            if v >= V_PEAK:
                v = c
                u += d
                spikes += 1
    else:
        v, u = _euler(v, u, a, b, current, h)
        if v >= V_PEAK:
            v = c
            u += d
            spikes += 1
    return v, u, spikes


@numba.njit(cache=True)
def _run_isolated(v, u, a, b, c, d, current, h, n_fine, v_refine, dv_refine, steps):
    n = 0
    for _ in range(steps):
        v, u, k = advance(v, u, a, b, c, d, current, h, n_fine, v_refine, dv_refine)
        n += k
    return n


def firing_rate(
    kind: NeuronType,
    current: float,
    duration_ms: float = 4000.0,
    h: float = 0.5,
    n_fine: int = 5,
    v_refine: float = -45.0,
    dv_refine: float = 4.0,
) -> float:
    """Firing rate (Hz) of one isolated neuron under a constant current, with flocke's integrator.

    Args:
        kind: neuron parameters.
        current: constant input current.
        duration_ms: simulated time (ms).
        h: coarse sub-step (ms); ``n_fine=1`` with ``v_refine=inf`` gives plain Euler at ``h``.
        n_fine, v_refine, dv_refine: refinement settings (see module docstring).
    """
    n = _run_isolated(
        kind.v_rest,
        kind.b * kind.v_rest,
        kind.a,
        kind.b,
        kind.c,
        kind.d,
        float(current),
        h,
        n_fine,
        v_refine,
        dv_refine,
        round(duration_ms / h),
    )
    return n / (duration_ms / 1000.0)
