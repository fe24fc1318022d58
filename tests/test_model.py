"""The model of MODEL.md sections 1-4 against its check values and invariants."""

import math

import casadi as ca
import numpy as np
import pytest

import foilopt
from foilopt.model.evaluate import TRAJECTORY_COLUMNS, constants_of, motion_of, reference_of
from foilopt.model.forces import loads
from foilopt.model.kinematics import max_abs_harmonic_alpha, reference

INF = math.inf
# MODEL.md section 6: (mode, profile, beta) -> CT, CP, eta, heave accel, pitch accel, h/c
CHECK = [
    ("pitch-harmonic", "harmonic", None, 0.9157, 0.9627, 0.9512, 3.3688, 29.5871, 0.7500),
    ("heave-harmonic", "harmonic", None, 0.9157, 0.9627, 0.9512, 3.3688, 29.5871, 0.7500),
    ("pitch-harmonic", "square", None, 1.0402, 1.1717, 0.8878, INF, 29.5871, 0.8099),
    ("pitch-harmonic", "sawtooth", None, 0.6163, 0.6578, 0.9368, 2.4981, 29.5871, 0.6368),
    ("pitch-harmonic", "cosine", None, 0.7925, 0.8376, 0.9462, 2.7571, 29.5871, 0.6928),
    ("pitch-harmonic", "modified", 0.5, 0.9726, 1.0207, 0.9528, 3.2077, 29.5871, 0.7593),
    ("heave-harmonic", "cosine", None, 0.8847, 0.9322, 0.9490, 3.3688, 51.4994, 0.7500),
    # MODEL.md lists 41.9794 rad/s^2 for the pitch peak here; its own rule (exact derivatives, the
    # larger one-sided limit at a breakpoint) gives 41.9835: see test_heave_harmonic_modified_peak_at_zone_edge.
    ("heave-harmonic", "modified", 0.5, 0.9519, 0.9987, 0.9532, 3.3688, 41.9835, 0.7500),
]


def close_to_digits(value, shown, digits=4):
    """``value`` rounds to ``shown`` at the digits shown (half a unit, plus float slack)."""
    if math.isinf(shown):
        return math.isinf(value)
    return abs(value - shown) <= 0.5 * 10**-digits + 1e-9


def test_theta0_check_value(paper):
    assert math.degrees(reference_of(paper).theta0) == pytest.approx(37.7405, abs=5e-5)


@pytest.mark.parametrize("row", CHECK, ids=lambda r: f"{r[0]}-{r[1]}{'' if r[2] is None else r[2]}")
def test_check_values(paper, row):
    mode, profile, beta, ct, cp, eta, ha, pa, hc = row
    m = foilopt.evaluate(paper.replace(kinematics=mode), profile, beta)
    got = (m.ct, m.cp, m.efficiency, m.peak_heave_accel, m.peak_pitch_accel, m.heave_amplitude)
    for g, want in zip(got, (ct, cp, eta, ha, pa, hc), strict=True):
        assert close_to_digits(g, want), (got, row)
    assert m.theta0_deg == pytest.approx(37.7405, abs=5e-5)


def test_heave_harmonic_modified_peak_at_zone_edge(paper):
    """At tau = (1 - beta)/4 the flat side of modified(0.5) has theta = alpha + atan(pi St cos wt):
    its second derivative there, by an independent finite difference, is the peak."""
    p = paper.replace(kinematics="heave-harmonic")
    ref = reference_of(p)
    w, pst = ref.omega, math.pi * p.motion.strouhal
    t0, dt = 0.125 / ref.frequency, 1e-5
    f = lambda t: math.atan(pst * math.cos(w * t))
    fd = (f(t0 + dt) - 2 * f(t0) + f(t0 - dt)) / dt**2
    peak = foilopt.evaluate(p, "modified", 0.5).peak_pitch_accel
    assert peak == pytest.approx(abs(fd), rel=1e-6)
    assert peak > 41.98


def test_harmonic_max_alpha_equals_alpha_max(paper):
    for st in (0.2, 0.4, 0.6):
        m = foilopt.evaluate(paper.replace(strouhal=st), "harmonic")
        assert m.max_alpha_deg == pytest.approx(15.0, abs=1e-6)
        assert m.notes == []


def test_theta0_root_ends_are_reported():
    # Low St: even pure heave stays below alpha_max -> theta0 = 0, said so.
    low = reference(0.4, 0.075, 0.05, math.radians(15.0))
    assert low.theta0 == 0.0 and low.note and low.alpha_max_achieved < math.radians(15.0)
    # max |alpha| falls monotonically on [0, atan(pi St)]
    vals = [max_abs_harmonic_alpha(t, 0.4, math.pi / 2) for t in np.linspace(0, math.atan(math.pi * 0.4), 30)]
    assert np.all(np.diff(vals) < 0)


def test_pitch_harmonic_needs_theta0_plus_alpha_below_90(paper):
    with pytest.raises(foilopt.ModelError, match="90 deg"):
        foilopt.evaluate(paper.replace(strouhal=2.0, alpha_max_deg=30.0), "square")


def test_free_mode_has_no_prescribed_profile(paper):
    with pytest.raises(foilopt.ModelError, match="free"):
        foilopt.evaluate(paper.replace(kinematics="free", heave_accel_ratio=1.0, pitch_accel_ratio=1.0), "cosine")


@pytest.mark.parametrize("mode", ["pitch-harmonic", "heave-harmonic"])
@pytest.mark.parametrize("profile", ["harmonic", "cosine"])
def test_efficiency_is_one_without_drag_smooth(paper, mode, profile):
    p = paper.replace(kinematics=mode, cd_friction=0.0, cd_crossflow=0.0)
    assert foilopt.evaluate(p, profile).efficiency == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize(
    ("mode", "profile", "beta"),
    [("pitch-harmonic", "modified", 0.3), ("heave-harmonic", "modified", 0.3), ("pitch-harmonic", "sawtooth", None)],
)
def test_efficiency_is_one_without_drag_piecewise(paper, mode, profile, beta):
    """Profiles with kinks: eta -> 1 at second order in the grid (midpoint rule)."""
    p = paper.replace(kinematics=mode, cd_friction=0.0, cd_crossflow=0.0)
    errs = [abs(foilopt.evaluate(p.replace(samples=n), profile, beta).efficiency - 1) for n in (2000, 8000)]
    assert errs[1] < 1e-7
    assert errs[1] < errs[0] / 8  # second order: 16x in principle


def test_drag_lowers_efficiency(paper):
    for cdp in (0.0, 0.5):
        assert foilopt.evaluate(paper.replace(cd_crossflow=cdp), "cosine").efficiency < 1.0


def test_motionless_foil_only_friction_drag(paper):
    fc = constants_of(paper.replace(cd_crossflow=1.3))
    z = np.zeros(5)
    ld = loads(fc, z, z, z, z, z)
    q = 0.5 * fc.density * fc.speed**2 * fc.chord
    np.testing.assert_allclose(ld.thrust / q, -fc.cd_friction, rtol=1e-14)
    np.testing.assert_allclose([ld.lateral, ld.moment, ld.power], 0.0, atol=1e-14)


@pytest.mark.parametrize("mode", ["pitch-harmonic", "heave-harmonic"])
@pytest.mark.parametrize(
    ("profile", "beta"), [("harmonic", None), ("cosine", None), ("modified", 0.4), ("square", None)]
)
def test_mean_lateral_force_of_symmetric_cycle_is_zero(paper, mode, profile, beta):
    m = foilopt.evaluate(paper.replace(kinematics=mode), profile, beta)
    assert abs(m.mean_lateral) < 1e-12
    assert np.max(np.abs(m.trajectory.lateral)) > 1.0  # the lateral force itself is not zero


def test_numpy_and_casadi_agree(paper):
    m = foilopt.evaluate(paper.replace(cd_crossflow=0.3), "modified", 0.6)
    tr = m.trajectory
    fc = constants_of(paper.replace(cd_crossflow=0.3))
    sym = ca.SX.sym("x", 5)
    ld = loads(fc, sym[0], sym[1], sym[2], sym[3], sym[4])
    f = ca.Function("loads", [sym], [ca.vertcat(ld.thrust, ld.lateral, ld.moment, ld.power)])
    x = np.vstack([tr.theta, tr.thetadot, tr.thetaddot, tr.hdot, tr.hddot])
    out = np.array(f.map(x.shape[1])(x))
    ref = np.vstack([tr.thrust, tr.lateral, tr.moment, tr.power])
    np.testing.assert_allclose(out, ref, rtol=1e-10, atol=1e-10)


def test_trajectory_layout_and_consistency(paper):
    m = foilopt.evaluate(paper, "cosine")
    tr = m.trajectory
    assert tuple(tr.columns) == TRAJECTORY_COLUMNS
    units = tr.attrs["units"]  # the table names its own units, one per column
    assert tuple(units) == TRAJECTORY_COLUMNS
    assert (units["hddot"], units["thetaddot"], units["alpha"], units["thrust"], units["heave_force"]) == (
        "m/s^2", "rad/s^2", "rad", "N/m", "N")  # fmt: skip
    assert len(tr) == paper.model.samples
    period = reference_of(paper).period
    assert tr.t.iloc[0] == pytest.approx(0.5 * period / len(tr))
    # h is the integral of hdot (central differences on the uniform grid)
    dt = period / len(tr)
    dh = (np.roll(tr.h, -1) - np.roll(tr.h, 1)) / (2 * dt)
    np.testing.assert_allclose(dh, tr.hdot, atol=1e-5 * np.max(np.abs(tr.hdot)))
    assert abs(tr.h.mean()) < 1e-15
    # alpha really is theta - atan(hdot/U)
    np.testing.assert_allclose(tr.alpha, tr.theta - np.arctan(tr.hdot / paper.flow.speed), atol=1e-12)
    assert m.max_alpha_deg == pytest.approx(15.0, abs=1e-3)


def test_peaks_are_exact_not_sampled(paper):
    """Peaks do not depend on the evaluation grid (MODEL.md's 2.4981 m/s^2 for the sawtooth on 40
    samples as on 4,000), and bound every sample, which approach them from below as the grid grows."""
    sampled = []
    for n in (40, 400, 4000):
        m = foilopt.evaluate(paper.replace(samples=n), "sawtooth")
        assert close_to_digits(m.peak_heave_accel, 2.4981), (n, m.peak_heave_accel)
        sampled.append(float(np.max(np.abs(m.trajectory.hddot))))
        assert sampled[-1] <= m.peak_heave_accel
    assert sampled[0] < sampled[1] < sampled[2] and m.peak_heave_accel - sampled[2] < 1e-2 * m.peak_heave_accel
    # sawtooth in heave-harmonic mode: thetadot jumps, so the pitch acceleration is unbounded
    hh = foilopt.evaluate(paper.replace(kinematics="heave-harmonic"), "sawtooth")
    assert math.isinf(hh.peak_pitch_accel) and math.isfinite(hh.peak_heave_accel)


def test_motion_of_reference_and_harmonic(paper):
    mo = motion_of(paper, "harmonic")
    assert mo.peak("hddot") == pytest.approx(mo.ref.heave_accel, rel=1e-12)
    assert mo.peak("thetaddot") == pytest.approx(mo.ref.pitch_accel, rel=1e-12)


def test_cycle_means_are_smooth_in_beta_with_jumping_derivatives(paper):
    """In heave-harmonic mode thetaddot of modified(beta) jumps at (1 +- beta)/4: the mean must
    not jump each time such a breakpoint crosses a grid sample (cells are split there)."""
    p = paper.replace(kinematics="heave-harmonic")
    betas = np.linspace(0.52, 0.53, 21)
    ct = np.array([foilopt.evaluate(p, "modified", float(b)).ct for b in betas])
    assert np.max(np.abs(np.diff(ct, 2))) < 1e-6  # the curvature itself is ~1e-7 here; the jumps were 1e-4
    fine = foilopt.evaluate(p.replace(samples=40000), "modified", 0.5255).ct
    assert foilopt.evaluate(p, "modified", 0.5255).ct == pytest.approx(fine, abs=1e-6)


@pytest.mark.parametrize("mode", ["pitch-harmonic", "heave-harmonic"])
def test_scalar_evaluations_equal_evaluate(mode):
    """The baseline's CT-only and amplitude-only paths give MODEL.md's check values (section 6),
    which both share with evaluate, and evaluate's at other betas to rounding."""
    from foilopt.model.evaluate import profile_ct_cp, profile_heave_amplitude

    problem = foilopt.Problem().replace(kinematics=mode)
    _, _, _, ct, cp, _, _, _, hc = next(r for r in CHECK if r[:3] == (mode, "modified", 0.5))
    got_ct, got_cp = profile_ct_cp(problem, "modified", 0.5)
    assert close_to_digits(got_ct, ct) and close_to_digits(got_cp, cp), (got_ct, got_cp)
    assert close_to_digits(profile_heave_amplitude(problem, "modified", 0.5), hc)
    for beta in (0.2, 0.63, 1.0):
        m = foilopt.evaluate(problem, "modified", beta)
        assert profile_ct_cp(problem, "modified", beta) == (m.ct, m.cp)  # to the bit, as documented
        assert profile_heave_amplitude(problem, "modified", beta) == m.heave_amplitude


@pytest.mark.parametrize("mode", ["pitch-harmonic", "heave-harmonic"])
def test_a_memoized_motion_gives_evaluates_means_at_every_scale(mode):
    """The baseline's search over scales reuses one motion's unscaled states: whatever scales it
    visited before (each rescales the states it is handed), the means at a scale are evaluate's,
    to the bit."""
    from foilopt.model.evaluate import piecewise_means

    problem = foilopt.Problem().replace(kinematics=mode, samples=400)
    memo = motion_of(problem, "modified", 0.4).memoized()
    for s in (0.5, 1.0, 0.3, 1.0, 0.5):
        ct, cp, _ = piecewise_means(problem, memo.with_scale(s), problem.model.samples)
        m = foilopt.evaluate(problem, "modified", 0.4, s)
        assert (ct, cp) == (m.ct, m.cp)
    assert memo.memo  # the states were kept


@pytest.mark.parametrize(("mode", "factor"), [("pitch-harmonic", 0.5), ("heave-harmonic", 1.0)])
def test_a_scaled_harmonic_motion_reports_its_own_heave_amplitude(mode, factor):
    """The harmonic profile at half its free channel's amplitude: in pitch-harmonic mode the heave
    is halved (h0/c 0.75 -> 0.375), in heave-harmonic mode it stays (the pitch is scaled). Against
    the sampled cycle's own max |h| (a reviewer's finding: 0.75 was reported for both)."""
    p = foilopt.Problem().replace(kinematics=mode)
    m = foilopt.evaluate(p, "harmonic", scale=0.5)
    assert m.heave_amplitude == pytest.approx(0.75 * factor, rel=1e-12)
    assert m.heave_amplitude == pytest.approx(np.abs(m.trajectory.h).max() / p.foil.chord, rel=1e-4)
