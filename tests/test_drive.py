"""A capped drive's delivered cycle (foilopt.studies.drive), against its limits and a second integrator."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from foilopt.studies.drive import saturated

T, A, N = 2.0, 0.1, 200
W = 2 * math.pi / T
PEAK = A * W * W


def harmonic():
    t = np.arange(N) * T / N
    return t, A * np.sin(W * t), A * W * np.cos(W * t), -PEAK * np.sin(W * t)


def test_a_drive_above_the_setpoints_peak_delivers_them_exactly():
    """Below its cap the loop's error obeys a homogeneous stable equation from zero: it stays zero,
    however coarsely the setpoints are sampled."""
    t, x, v, a = harmonic()
    got = saturated(t, x, v, a, T, cap=1.001 * PEAK, bandwidth=10.0)
    for delivered, want in zip((got.x, got.xdot, got.xddot), (x, v, a), strict=True):
        np.testing.assert_array_equal(delivered, want)
    assert got.at_cap == 0.0 and got.periodic_change == 0.0


@pytest.mark.parametrize(("frac", "bandwidth"), [(0.95, 3.0), (0.9, 2.0), (0.97, 10.0)])
def test_a_capped_drive_is_the_saturated_loop_integrated_another_way(frac, bandwidth):
    """The same loop on the exact sinusoid in absolute coordinates, by scipy's RK45 to 1e-10, cycle
    after cycle until periodic: the delivered position within 2e-4 of the stroke, the rate within
    3e-3 of its peak (the drive's semi-implicit Euler is first order: measured 2e-5 to 4e-5 and
    2e-4 to 7e-4)."""
    t, x, v, a = harmonic()
    cap, wn = frac * PEAK, 2 * math.pi * bandwidth

    def rhs(tt, y):
        xr, vr, ar = A * np.sin(W * tt), A * W * np.cos(W * tt), -PEAK * np.sin(W * tt)
        return [y[1], np.clip(ar + wn * wn * (xr - y[0]) + 2 * wn * (vr - y[1]), -cap, cap)]

    y = np.array([0.0, A * W])
    for _ in range(100):
        sol = solve_ivp(rhs, (0, T), y, rtol=1e-10, atol=1e-12, dense_output=True, max_step=T / 2000)
        settled = np.max(np.abs(sol.y[:, -1] - y)) < 1e-11
        y = sol.y[:, -1]
        if settled:
            break
    ref = sol.sol(t)
    got = saturated(t, x, v, a, T, cap, bandwidth)
    assert np.max(np.abs(got.x - ref[0])) < 2e-4 * 2 * A
    assert np.max(np.abs(got.xdot - ref[1])) < 3e-3 * A * W
    assert np.max(np.abs(got.xddot)) <= cap * (1 + 1e-12) and got.periodic_change < 1e-10
    # at its cap at least wherever the setpoints ask for more, and for part of its recovery
    assert 1 - (2 / math.pi) * math.asin(frac) < got.at_cap < 1


def test_a_drive_far_below_the_peak_loses_the_cycle_and_says_how():
    """At half the peak the saturated loop does not settle in 200 cycles (measured: its start state
    still moves by 2.5e-3 of the peak rate a cycle, under tracking's 1% for "does not repeat"),
    and its cycle is far from the setpoints (80% of the stroke, over tracking's 25%): lost."""
    t, x, v, a = harmonic()
    got = saturated(t, x, v, a, T, 0.5 * PEAK, 10.0)
    assert got.periodic_change > 1e-6 and np.max(np.abs(got.x - x)) > 0.5 * 2 * A
    assert got.at_cap > 0.9
    with pytest.raises(ValueError, match="heave drive: cap = -1: expected a positive number"):
        saturated(t, x, v, a, T, -1, 10.0, what="heave drive")
    with pytest.raises(ValueError, match="heave drive: bandwidth = nan"):
        saturated(t, x, v, a, T, PEAK, float("nan"), what="heave drive")
    with pytest.raises(ValueError, match="not 199 uniform samples"):
        saturated(np.delete(t, 5), x[1:], v[1:], a[1:], T, PEAK, 10.0)
    assert saturated(t, x, v, a, T, np.float32(2 * PEAK), np.int64(10)).at_cap == 0.0  # numpy numbers are numbers
