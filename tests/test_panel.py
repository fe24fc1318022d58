"""Validation of the unsteady panel method (foilopt.model.panel) against exact classical results
(foilopt.model.classical), and of those results against limits derived by hand.

Figures measured when this file was written (120/240 panels as stated) are quoted in each test;
the tolerances leave room for platform round-off only where a test pins our own numbers, and
are the brief's tolerances where a test compares with theory.
"""

from __future__ import annotations

from math import pi

import numpy as np
import pytest
from scipy.integrate import trapezoid

from foilopt.model import panel
from foilopt.model.classical import (
    garrick_plunge_power,
    garrick_plunge_thrust,
    theodorsen_lift,
    theodorsen_moment,
    wagner,
    wagner_fourier,
)
from foilopt.model.panel import (
    PanelOptions,
    PanelResult,
    _chain_angles,
    _doublet,
    _geometry,
    _march,
    impulsive_start,
    naca4,
    simulate,
    steady_lift_coefficient,
)

# ----------------------------------------------------------------------------- classical results


def test_wagner_limits_and_fourier_form():
    assert wagner(0.0) == pytest.approx(0.5, abs=1e-12)
    s = np.array([0.5, 1.0, 2.0, 5.0, 10.0, 20.0])
    phi = wagner(s)
    assert np.all(np.diff(phi) > 0) and np.all(phi < 1.0)
    assert wagner(1e4) == pytest.approx(1.0, abs=1e-3)
    # two independent integral forms agree (measured: 2e-11)
    for si, pi_ in zip(s, phi, strict=True):
        assert wagner_fourier(si) == pytest.approx(pi_, abs=1e-8)
    # R. T. Jones' approximation is within about 1% (it is an approximation, not the reference)
    jones = 1 - 0.165 * np.exp(-0.0455 * s) - 0.335 * np.exp(-0.3 * s)
    assert np.max(np.abs(jones / phi - 1)) < 0.015


def test_garrick_limits():
    # k -> 0: quasi-steady flat-plate suction, CT = 4 pi k^2 (h0/c)^2 (derived in the docstring)
    k = 1e-4
    assert garrick_plunge_thrust(k, 0.1) / (4 * pi * k**2 * 0.01) == pytest.approx(1.0, abs=2e-3)
    # efficiency (F^2+G^2)/F: -> 1 at low k, -> 1/2 at high k, in between at k = 1
    eta = lambda kk: garrick_plunge_thrust(kk, 0.1) / garrick_plunge_power(kk, 0.1)
    assert eta(1e-4) == pytest.approx(1.0, abs=2e-3)
    assert eta(1e3) == pytest.approx(0.5, abs=1e-3)
    # at k = 1, (F^2 + G^2)/F from the tabulated C(1) = 0.5394 - 0.1003i (test_theodorsen's table),
    # to the table's four digits
    f1, g1 = 0.5394, -0.1003
    assert eta(1.0) == pytest.approx((f1**2 + g1**2) / f1, abs=2e-4)


def test_theodorsen_limits():
    rho, u, c, x0 = 1000.0, 0.4, 0.1, 1 / 3
    b, a = c / 2, 2 * x0 - 1
    kw = dict(speed=u, chord=c, pivot=x0, density=rho)
    # quasi-steady limit: L = 2 pi rho U b (U theta - hdot), circulatory lift at c/4
    w = 1e-6
    th = 0.01
    assert theodorsen_lift(w, 0.0, th, **kw) == pytest.approx(2 * pi * rho * u**2 * b * th, rel=1e-4)
    assert theodorsen_moment(w, 0.0, th, **kw) == pytest.approx(2 * pi * rho * u**2 * b**2 * (a + 0.5) * th, rel=1e-4)
    h = 0.01  # hdot = i w h: L = -2 pi rho U b i w h
    assert theodorsen_lift(w, h, 0.0, **kw) / (-2j * pi * rho * u * b * w * h) == pytest.approx(1.0, rel=1e-4)
    # high frequency: added mass dominates, L -> pi rho b^2 w^2 h (force opposing the acceleration)
    w = 1e4
    assert theodorsen_lift(w, h, 0.0, **kw) / (pi * rho * b**2 * w**2 * h) == pytest.approx(1.0, rel=2e-3)


# ----------------------------------------------------------------------------- helpers

RHO, U, C, X0 = 1000.0, 0.4, 0.1, 1 / 3


def _harmonic(k, h0=0.0, th0=0.0, *, thickness, panels, steps, cycles=3, free_wake=False, pivot=X0):
    """h = h0 sin(wt), theta = th0 sin(wt) at reduced frequency k = pi f c / U."""
    f = k * U / (pi * C)
    w = 2 * pi * f
    t = np.arange(steps) / (f * steps)
    opts = PanelOptions(panels=panels, steps=steps, cycles=cycles, thickness=thickness, free_wake=free_wake)
    sw, cw = np.sin(w * t), np.cos(w * t)
    r = simulate(
        1 / f, h0 * sw, h0 * w * cw, th0 * sw, th0 * w * cw, speed=U, chord=C, pivot=pivot, density=RHO, options=opts
    )
    # complex amplitudes: x(t) = Re(X e^{iwt}); sin(wt) = Re(-i e^{iwt})
    lift = 2 * np.mean(r.lateral * np.exp(-1j * w * r.t))
    mom = 2 * np.mean(r.moment * np.exp(-1j * w * r.t))
    kw = dict(speed=U, chord=C, pivot=pivot, density=RHO)
    return r, lift, mom, theodorsen_lift(w, -1j * h0, -1j * th0, **kw), theodorsen_moment(w, -1j * h0, -1j * th0, **kw)


def _phase_deg(z):
    return np.degrees(np.angle(z))


# ----------------------------------------------------------------------------- geometry and steady


def test_naca_geometry():
    x, y = naca4(120, 0.12)
    assert x[0] == x[-1] == pytest.approx(1.0) and y[0] == y[-1] == 0.0  # closed TE
    assert x[60] == pytest.approx(0.0, abs=1e-15)  # LE at the middle node
    assert np.all(y[1:60] < 0) and np.all(y[61:120] > 0)  # lower surface first
    assert y.max() == pytest.approx(0.06, abs=2e-4)  # t/c = 0.12
    # clockwise ordering (TE -> lower -> LE -> upper): negative signed area
    assert 0.5 * np.sum(x[:-1] * y[1:] - x[1:] * y[:-1]) < 0


def test_steady_lift_slope_naca0012():
    """Measured: 6.8604/rad at 120 panels, 0.05% from 2 pi (1 + 0.77 t/c) = 6.8637 (240: +0.4%)."""
    alpha = np.radians(2.0)
    slope = steady_lift_coefficient(alpha) / alpha
    assert slope == pytest.approx(2 * pi * (1 + 0.77 * 0.12), rel=0.01)
    assert steady_lift_coefficient(0.0) == pytest.approx(0.0, abs=1e-12)
    assert steady_lift_coefficient(-alpha) == pytest.approx(-alpha * slope, rel=1e-10)


def test_camber_zero_lift_angle():
    """NACA2412: zero-lift angle -2.12 deg against thin-airfoil theory's -2.08 deg."""
    o = PanelOptions(camber=0.02, camber_position=0.4)
    c0 = steady_lift_coefficient(0.0, o)
    c1 = steady_lift_coefficient(np.radians(2.0), o)
    alpha0 = -c0 / ((c1 - c0) / np.radians(2.0))
    m, p = 0.02, 0.4
    # thin-airfoil theory: alpha_L0 = -(1/pi) int_0^pi dyc/dx (cos t - 1) dt, x = (1 - cos t)/2
    t = np.linspace(0.0, pi, 200001)
    x = 0.5 * (1 - np.cos(t))
    dyc = np.where(x < p, 2 * m / p**2 * (p - x), 2 * m / (1 - p) ** 2 * (p - x))
    theory = -trapezoid(dyc * (np.cos(t) - 1), t) / pi
    assert np.degrees(alpha0) == pytest.approx(np.degrees(theory), abs=0.15)
    assert c0 > 0


# ----------------------------------------------------------------------------- unsteady validation


def test_wagner_impulsive_start():
    """NACA0002 (thickness matters: the deficit grows with t/c, about 2% for 4% thick and 8% for
    NACA0012 at s = 1: the next test), 240 panels, ds = 0.05 semichord. Measured max |error| on
    [1, 20]: 0.37%."""
    opts = PanelOptions(panels=240, steps=400, thickness=0.02)
    alpha = np.radians(1.0)
    s, cl = impulsive_start(alpha, 20.0, opts)
    ratio = cl / steady_lift_coefficient(alpha, opts)
    sel = (s >= 1.0 - 1e-9) & (s <= 20.0 + 1e-9)
    err = ratio[sel] / wagner(s[sel]) - 1.0
    assert np.max(np.abs(err)) < 0.02
    assert s[0] == pytest.approx(0.05) and s[-1] == pytest.approx(20.0)


def test_a_thick_sections_indicial_lift_lags_wagners_and_recovers():
    """NACA0012, the section every result here is scored on: normalised by its own steady lift, its
    indicial lift is below Wagner's function by a deficit that decays with the distance travelled
    (measured, 240 panels, ds = 0.05: -8.2% at s = 1, -5.1% at 3, -2.1% at 10; a physics reviewer
    found the docstring's '5-6% at s = 1-3' and MODEL.md's '2%' were the thin section's figures).
    The 4% section's deficit is a quarter of it: thickness, not the discretisation."""
    alpha = np.radians(1.0)
    deficit = {}
    for thickness in (0.12, 0.04):
        opts = PanelOptions(panels=240, steps=200, thickness=thickness)
        s, cl = impulsive_start(alpha, 10.0, opts)
        err = cl / steady_lift_coefficient(alpha, opts) / wagner(s) - 1.0
        deficit[thickness] = np.array([err[np.argmin(np.abs(s - si))] for si in (1.0, 3.0, 10.0)])
    thick, thin = deficit[0.12], deficit[0.04]
    np.testing.assert_allclose(thick, [-0.082, -0.051, -0.021], atol=0.003)
    assert np.all(np.diff(thick) > 0) and np.all(thick < 0)  # below Wagner's, recovering
    assert np.all(np.abs(thin) < 0.35 * np.abs(thick))


@pytest.mark.parametrize(
    ("k", "h0c", "ct_meas", "lift_meas"),
    [(0.5, 0.05, 1.008, 1.012), (1.0, 0.05, 1.002, 1.006), (2.0, 0.025, 0.996, 1.003)],
)
def test_garrick_thrust_and_theodorsen_plunge(k, h0c, ct_meas, lift_meas):
    """4% thick section, 240 panels, 100 steps per cycle, 3 cycles. Measured CT/Garrick
    1.008 / 1.002 / 0.996, CP/Garrick 1.014 / 1.014 / 1.015; lift amplitude / Theodorsen
    1.012 / 1.006 / 1.003 at phase -0.7 / -0.6 / -0.4 deg; moment 1.005 / 1.005 / 1.006 at
    -0.9 / -0.7 / -0.6 deg; periodic change 0.13% / 0.10% / 0.04% at cycle 3."""
    r, lift, mom, lift_th, mom_th = _harmonic(k, h0=h0c * C, thickness=0.04, panels=240, steps=100)
    assert r.ct / garrick_plunge_thrust(k, h0c) == pytest.approx(1.0, abs=0.03)
    assert r.ct / garrick_plunge_thrust(k, h0c) == pytest.approx(ct_meas, abs=0.003)
    assert r.cp / garrick_plunge_power(k, h0c) == pytest.approx(1.0, abs=0.03)
    assert abs(lift) / abs(lift_th) == pytest.approx(1.0, abs=0.02)
    assert abs(lift) / abs(lift_th) == pytest.approx(lift_meas, abs=0.003)
    assert abs(_phase_deg(lift / lift_th)) < 1.5
    assert abs(mom) / abs(mom_th) == pytest.approx(1.0, abs=0.02)
    assert abs(_phase_deg(mom / mom_th)) < 2.0
    assert r.periodic_change < 0.005


@pytest.mark.parametrize("k", [0.5, 1.0, 2.0])
def test_theodorsen_pitch(k):
    """Pitch 2 deg about x0 = 1/3, 4% thick, 240 panels, 100 steps, 3 cycles. Measured lift
    amplitude / Theodorsen 1.012 / 1.006 / 1.006 at phase -0.6 / -0.5 / -0.4 deg, moment
    1.009 / 1.008 / 1.009 at -0.5 / -0.2 / -0.3 deg (k = 0.5 / 1 / 2). The residual is panel
    discretisation at the thin leading edge and thickness: 120 panels give 2-3% high."""
    r, lift, mom, lift_th, mom_th = _harmonic(k, th0=np.radians(2.0), thickness=0.04, panels=240, steps=100)
    assert abs(lift) / abs(lift_th) == pytest.approx(1.0, abs=0.02)
    assert abs(_phase_deg(lift / lift_th)) < 1.5
    assert abs(mom) / abs(mom_th) == pytest.approx(1.0, abs=0.02)
    assert abs(_phase_deg(mom / mom_th)) < 1.5


def test_zero_motion():
    steps = 40
    z = np.zeros(steps)
    # no free stream, no motion: every singularity strength is exactly zero
    r0 = simulate(
        1.0, z, z, z, z, speed=0.0, chord=C, pivot=X0, density=RHO, options=PanelOptions(steps=steps, cycles=2)
    )
    for arr in (r0.thrust, r0.lateral, r0.moment, r0.power):
        assert np.all(arr == 0.0)
    # free stream, no motion: no lift, no moment beyond round-off; the only force is the
    # constant discretisation drag of the steady solution (measured CT = -4.8e-5 at 120 panels,
    # -9.2e-6 at 240: a d'Alembert error that falls like N^-2), identical at every step
    r = simulate(1.0, z, z, z, z, speed=U, chord=C, pivot=X0, density=RHO, options=PanelOptions(steps=steps, cycles=2))
    q = 0.5 * RHO * U**2 * C
    assert np.max(np.abs(r.lateral)) / q < 1e-12
    assert np.max(np.abs(r.moment)) / (q * C) < 1e-12
    assert np.ptp(r.thrust) / q < 1e-13
    assert abs(r.ct) < 1e-4


def test_galilean_invariance():
    """A foil heaving down at constant speed V in a stream U is the same flow as the foil pitched
    by atan(V/U) in a stream sqrt(U^2 + V^2) (the prescribed wake lies along the relative flow in
    both): forces in the relative-flow frame and the moment agree (measured after 100 steps:
    4.2e-4 in lift, 1.0e-4 in drag, 1.9e-4 in moment, of their peaks)."""
    steps, v = 300, 0.28
    wrel, phi = np.hypot(U, v), np.arctan2(v, U)
    t = np.arange(steps) * 0.005
    o = PanelOptions(steps=steps, cycles=1)
    z = np.zeros(steps)
    a = simulate(t[-1] + 0.005, -v * t, -v + z, z, z, speed=U, chord=C, pivot=X0, density=RHO, options=o)
    b = simulate(t[-1] + 0.005, z, z, phi + z, z, speed=wrel, chord=C, pivot=X0, density=RHO, options=o)
    fx, fy = -a.thrust, a.lateral
    lift_a = -fx * np.sin(phi) + fy * np.cos(phi)
    drag_a = fx * np.cos(phi) + fy * np.sin(phi)
    sl = slice(100, None)
    scale = np.max(np.abs(b.lateral))
    assert np.max(np.abs(lift_a[sl] - b.lateral[sl])) / scale < 1e-3
    assert np.max(np.abs(drag_a[sl] + b.thrust[sl])) / scale < 1e-3
    assert np.max(np.abs(a.moment[sl] - b.moment[sl])) / np.max(np.abs(b.moment)) < 1e-3


def test_pivot_moves_only_the_moment():
    """Pure plunge: the body motion does not depend on the pivot; M(x0') = M(x0) + (x0'-x0) c Fy."""
    r1 = _harmonic(1.0, h0=0.05 * C, thickness=0.12, panels=60, steps=40, cycles=2)[0]
    r2 = _harmonic(1.0, h0=0.05 * C, thickness=0.12, panels=60, steps=40, cycles=2, pivot=0.5)[0]
    np.testing.assert_allclose(r2.lateral, r1.lateral, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(r2.thrust, r1.thrust, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(r2.moment, r1.moment + (0.5 - X0) * C * r1.lateral, rtol=1e-9, atol=1e-12)


def test_free_wake_small_amplitude():
    """At small amplitude the free wake barely moves: CT and lift as the prescribed wake (measured
    differences -0.3% in CT, -0.6% in lift amplitude, 120 panels)."""
    kw = dict(h0=0.05 * C, thickness=0.04, panels=120, steps=80, cycles=3)
    rp, lp = _harmonic(1.0, **kw)[:2]
    rf, lf = _harmonic(1.0, free_wake=True, **kw)[:2]
    assert rf.ct == pytest.approx(rp.ct, rel=0.02)
    assert abs(lf) == pytest.approx(abs(lp), rel=0.01)


def test_chain_angles_are_the_segment_doublets():
    """The wake's columns, computed node-wise in blocks, are :func:`_doublet` of each segment, the
    same numbers bit for bit (segments node k+1 -> node k, blocks narrower than the chain)."""
    rng = np.random.default_rng(3)
    px, py = rng.normal(scale=0.05, size=30), rng.normal(scale=0.05, size=30)
    wx, wy = np.linspace(0.07, 2.0, 41) + rng.normal(scale=1e-3, size=41), rng.normal(scale=0.05, size=41)
    ang = _chain_angles(px, py, wx, wy, chunk=16)
    direct = np.column_stack([_doublet(px, py, wx[k + 1], wy[k + 1], wx[k], wy[k]) for k in range(40)])
    assert ang.shape == (30, 40)
    assert np.array_equal(ang, direct)


def _march_both(steps, cycles, speed=U, camber=0.0, free_wake=False, tiled=True):
    """The loads of one motion marched with the period's copy (``period_steps``) and without."""
    geom = _geometry(PanelOptions(panels=40, camber=camber), C, X0)
    h0, st, theta0 = 0.075, 0.4, np.radians(37.7405)
    f = st * U / (2 * h0)
    w = 2 * pi * f
    t = np.arange(steps * (1 if tiled else cycles)) / (f * steps)
    one = [h0 * np.sin(w * t), h0 * w * np.cos(w * t), theta0 * np.cos(w * t), -theta0 * w * np.sin(w * t)]
    reps = [np.tile(a, cycles) for a in one] if tiled else one
    kw = dict(chord=C, free_wake=free_wake)
    return (_march(geom, *reps, 1 / (f * steps), speed, RHO, period_steps=steps, **kw),
            _march(geom, *reps, 1 / (f * steps), speed, RHO, **kw))  # fmt: skip


@pytest.mark.parametrize(
    "steps, cycles, speed, camber",
    [(40, 4, U, 0.0), (37, 3, U, 0.0), (24, 2, U, 0.04), (30, 3, 0.0, 0.0)],
)
def test_period_copy_changes_no_load(steps, cycles, speed, camber):
    """The march copies a segment's wake column from the segment shed one period earlier (a
    prescribed wake): the loads are those of the march that computes every column, bit for bit,
    for a large-amplitude heave and pitch (the paper's St and theta0), odd step counts, two
    cycles, camber and no free stream."""
    copied, direct = _march_both(steps, cycles, speed, camber)
    for name in ("thrust", "lateral", "moment"):
        assert np.array_equal(getattr(copied, name), getattr(direct, name)), name
    assert np.ptp(copied.thrust) > 0  # a motion that loads the foil


def _count_columns(monkeypatch) -> list[int]:
    """The wake columns each march step computes (appended as they are), counted through
    ``panel._chain_angles``."""
    computed: list[int] = []
    chain = panel._chain_angles

    def counting(px, py, wx, wy, *args, **kwargs):
        computed.append(wx.size - 1)
        return chain(px, py, wx, wy, *args, **kwargs)

    monkeypatch.setattr(panel, "_chain_angles", counting)
    return computed


def test_period_copy_computes_only_the_oldest_period(monkeypatch):
    """With the copy, step k computes min(k, S + 1) of its k wake columns (all k without it): the
    copy is really taken, through ``simulate`` too (a guard that always refused it would leave the
    loads unchanged and only cost time)."""
    computed = _count_columns(monkeypatch)
    steps, cycles = 24, 3
    _march_both(steps, cycles)
    n = steps * cycles
    with_copy, without = computed[: n - 1], computed[n - 1 :]
    assert without == list(range(1, n))
    assert with_copy == [min(k, steps + 1) for k in range(1, n)]
    computed.clear()
    t = np.arange(steps) / steps
    simulate(1.0, 0.01 * np.sin(2 * pi * t), 0.02 * pi * np.cos(2 * pi * t), 0.2 * np.cos(2 * pi * t),
             -0.4 * pi * np.sin(2 * pi * t), speed=U, chord=C, pivot=X0, density=RHO,
             options=PanelOptions(panels=40, steps=steps, cycles=cycles))  # fmt: skip
    assert computed == [min(k, steps + 1) for k in range(1, n)]


def test_period_copy_only_where_it_is_exact(monkeypatch):
    """No copy where it would not be exact: a free wake, positions sampled over every cycle (equal
    to a tiled cycle only to round-off: the copy would change the loads at 1e-13), or the columns
    over the memory budget (none kept: every column computed)."""
    for kw in ({"free_wake": True}, {"tiled": False}):
        copied, direct = _march_both(24, 3, **kw)
        assert np.array_equal(copied.thrust, direct.thrust), kw
    monkeypatch.setattr(panel, "_WAKE_COPY_BYTES", 40 * 8 * 30)  # room for a few steps' columns
    copied, direct = _march_both(24, 3)
    assert np.array_equal(copied.moment, direct.moment)
    computed = _count_columns(monkeypatch)
    monkeypatch.setattr(panel, "_WAKE_COPY_BYTES", 0)  # no room: none kept, every column computed
    n = 24 * 3
    copied, direct = _march_both(24, 3)
    assert computed[: n - 1] == list(range(1, n)) == computed[n - 1 :]
    assert np.array_equal(copied.thrust, direct.thrust)


# ----------------------------------------------------------------------------- the paper's case


def _paper_case(panels=120, steps=200, cycles=4):
    h0, st, theta0 = 0.075, 0.4, np.radians(37.7405)
    f = st * U / (2 * h0)
    w = 2 * pi * f
    t = np.arange(steps) / (f * steps)
    h, hdot = h0 * np.sin(w * t), h0 * w * np.cos(w * t)
    th, thdot = theta0 * np.cos(w * t), -theta0 * w * np.sin(w * t)
    opts = PanelOptions(panels=panels, steps=steps, cycles=cycles)
    r = simulate(1 / f, h, hdot, th, thdot, speed=U, chord=C, pivot=X0, density=RHO, options=opts)
    # MODEL.md section 4 friction term: D = 0.5 rho c CDF vt^2 along the relative flow at c/4
    vt = U * np.cos(th) + hdot * np.sin(th)
    vn = U * np.sin(th) - hdot * np.cos(th) + (0.25 - X0) * C * thdot
    wx, wy = vt * np.cos(th) + vn * np.sin(th), -vt * np.sin(th) + vn * np.cos(th)
    wabs = np.hypot(vt, vn)
    drag = 0.5 * RHO * C * 0.02 * vt**2
    tx = r.thrust - drag * wx / wabs
    fy = r.lateral + drag * wy / wabs
    m = r.moment + (X0 - 0.25) * C * drag * vn / wabs
    p = -(fy * hdot + m * thdot)
    q = 0.5 * RHO * U**2 * C
    return r, tx.mean() / q, p.mean() / (q * U)


def test_paper_harmonic_case():
    """U = 0.4 m/s, c = 0.1 m, h0 = 0.075 m, St = 0.4, theta0 = 37.7405 deg, NACA0012, 120 panels,
    200 steps, 4 cycles. Measured (pressure only) CT = 0.6847, CP = 1.1600, efficiency 0.590;
    with the friction term CT = 0.6597, CP = 1.1819, efficiency 0.558. MODEL.md section 7 (another
    panel code): CT 0.732, efficiency 0.57 with friction. We are 10% lower in CT and 2% in
    efficiency, i.e. NOT within a few percent; converged in panels (480) our CT is 0.636 with
    friction. Nothing is tuned: this test pins our figures and bounds the gap to MODEL.md."""
    r, ct, cp = _paper_case()
    assert isinstance(r, PanelResult)
    assert r.periodic_change < 0.005  # measured 0.0039 between cycles 3 and 4
    assert r.ct == pytest.approx(0.6847, abs=2e-3)
    assert ct == pytest.approx(0.6597, abs=2e-3)
    assert ct / cp == pytest.approx(0.558, abs=2e-3)
    # The gap to MODEL.md section 7 (0.732 / 0.57), 10% in CT and 2% in efficiency, follows from
    # the pinned values above: reported in the docstring, not asserted twice.


# ----------------------------------------------------------------------------- interface


def test_interface_checks():
    with pytest.raises(ValueError):
        PanelOptions(panels=121)
    with pytest.raises(ValueError):
        PanelOptions(thickness=0.0)
    z = np.zeros(10)
    with pytest.raises(ValueError, match="shape"):
        simulate(1.0, z, z, z, z, speed=U, chord=C, pivot=X0, density=RHO, options=PanelOptions(steps=20))
    r = simulate(1.0, z, z, z, z, speed=U, chord=C, pivot=X0, density=RHO, options=PanelOptions(steps=10, cycles=1))
    assert np.isnan(r.periodic_change) and r.cycle_thrust.shape == (1,) and r.t.shape == (10,)
