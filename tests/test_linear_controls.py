"""``[solver] control = "linear"``: each free acceleration is linear on a mesh interval (its two end
values the controls). The node states are the exact polynomials, a constant acceleration gives the
constant-control NLP's cycle, the limits hold between nodes without a back-off, and the mesh
error at N = 100 is a fraction of the constant control's (against a reference at N = 800)."""

from __future__ import annotations

from pathlib import Path

import casadi as ca
import numpy as np
import pytest

import foilopt
from foilopt.io.schema import ProblemError
from foilopt.model.limits import with_limits
from foilopt.ocp.nlp import TWO_PI, CycleNLP
from foilopt.ocp.quality import continuous_excess
from foilopt.ocp.setpoints import solution_nlp
from foilopt.ocp.solve import Optimizer
from foilopt.ocp.stageform import handles
from foilopt.ocp.transcription import Collocation

ROOT = Path(__file__).resolve().parents[1]


def _paper(**changes) -> foilopt.Problem:
    return foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04.toml").replace(rescore=False, **changes)


@pytest.mark.parametrize("scheme", ["legendre", "radau"])
def test_condensed_linear_is_the_exact_polynomial(scheme):
    """r' = u0 (1 - s) + u1 s, p' = r: r = r0 + u0 (s - s^2/2) + u1 s^2/2 and
    p = p0 + r0 s + u0 (s^2/2 - s^3/6) + u1 s^3/6, which degree-3 collocation holds exactly."""
    col = Collocation.make(scheme, 3)
    s = col.tau
    a, A0, A1, B0, B1 = col.condensed_linear()
    np.testing.assert_allclose(a, s, atol=1e-14)
    np.testing.assert_allclose(A0, s - s**2 / 2, atol=1e-14)
    np.testing.assert_allclose(A1, s**2 / 2, atol=1e-14)
    np.testing.assert_allclose(B0, s**2 / 2 - s**3 / 6, atol=1e-14)
    np.testing.assert_allclose(B1, s**3 / 6, atol=1e-14)
    # degree 2: the rate (a parabola) is still exact
    _, A0, A1, _, _ = Collocation.make(scheme, 2).condensed_linear()
    s2 = Collocation.make(scheme, 2).tau
    np.testing.assert_allclose(A0, s2 - s2**2 / 2, atol=1e-14)
    np.testing.assert_allclose(A1, s2**2 / 2, atol=1e-14)


def test_node_states_and_interval_ends_are_the_exact_polynomials():
    nlp = CycleNLP(_paper(control="linear", intervals=16))
    rng = np.random.default_rng(1)
    w = rng.normal(size=nlp.n_w)
    h = TWO_PI / nlp.N  # scaled time per interval
    p0, r0 = w[nlp.x_index[0]], w[nlp.x_index[1]]
    u0, u1 = w[nlp.u_index[0]], w[nlp.u1_index[0]]
    s = nlp.col.tau[None, :]
    X = nlp.nodes(w).reshape(nlp.nx, nlp.N, -1)
    r = r0[:, None] + h * (u0[:, None] * (s - s**2 / 2) + u1[:, None] * s**2 / 2)
    p = p0[:, None] + h * r0[:, None] * s + h**2 * (u0[:, None] * (s**2 / 2 - s**3 / 6) + u1[:, None] * s**3 / 6)
    np.testing.assert_allclose(X[1], r, atol=1e-12)
    np.testing.assert_allclose(X[0], p, atol=1e-12)
    # the NLP's own accelerations at the nodes (what its forces and loads see): the line
    scale = nlp.scales["heave"]
    hddot = np.array(ca.Function("a", [nlp.w], [nlp.chan["hddot"]])(w)).reshape(nlp.N, -1)
    np.testing.assert_allclose(hddot, scale[2] * (u0[:, None] * (1 - s) + u1[:, None] * s), rtol=1e-12)
    # the dense grid: hddot is the line between the two controls, hdot its integral
    k, sl = np.arange(nlp.N), np.full(nlp.N, 0.3)
    _, st = nlp.states_at(w, k, sl)
    np.testing.assert_allclose(st["hddot"], scale[2] * (0.7 * u0 + 0.3 * u1), rtol=1e-12)
    np.testing.assert_allclose(st["hdot"], scale[1] * (r0 + h * (u0 * (0.3 - 0.045) + u1 * 0.045)), rtol=1e-10)
    # in physical time, independently of the scaling: d(hdot)/dt is hddot, d(h)/dt is hdot (central differences)
    ds = 1e-4
    (t_a, a), (t_b, b) = (nlp.states_at(w, k, np.full(nlp.N, x)) for x in (0.5 - ds, 0.5 + ds))
    _, mid = nlp.states_at(w, k, np.full(nlp.N, 0.5))
    dt = (t_b - t_a) * nlp.ref.period
    np.testing.assert_allclose((b["hdot"] - a["hdot"]) / dt, mid["hddot"], rtol=1e-6)
    np.testing.assert_allclose((b["h"] - a["h"]) / dt, mid["hdot"], rtol=1e-6)


def test_a_constant_acceleration_gives_the_constant_control_cycle():
    """With both ends equal, the linear NLP's cycle is the constant one's: the same node states,
    CT and CP (a limit of the parameterisation, checked against the other formulation)."""
    const = CycleNLP(_paper(intervals=20))
    lin = CycleNLP(_paper(control="linear", intervals=20))
    rng = np.random.default_rng(2)
    wc = rng.normal(size=const.n_w)
    wl = np.zeros(lin.n_w)
    wl[lin.x_index] = wc[const.x_index]
    wl[lin.u_index] = wl[lin.u1_index] = wc[const.u_index]
    np.testing.assert_allclose(lin.nodes(wl), const.nodes(wc), atol=1e-12)
    np.testing.assert_allclose(lin.ct_cp(wl), const.ct_cp(wc), rtol=1e-12)


@pytest.fixture(scope="module")
def fronts_at_n100():
    """The paper case at 0.9 of the harmonic heave's peak acceleration: each control at N = 100,
    and a constant-control reference at N = 800."""
    out = {c: foilopt.optimize(_paper(control=c), mesh_check=False, heave_accel_ratio=0.9)
           for c in ("constant", "linear")}  # fmt: skip
    out["reference"] = foilopt.optimize(_paper(intervals=800), mesh_check=False, heave_accel_ratio=0.9)
    return out


def test_linear_controls_hold_the_band_between_nodes_without_a_back_off(fronts_at_n100):
    sol = fronts_at_n100["linear"]
    assert sol.status == "unverified" and sol.limits_hold
    nlp, w = solution_nlp(sol)
    assert nlp.bernstein_band and not nlp.tangent_band
    assert not np.any(sol.meshes[nlp.N].backoff.get("alpha_band", [0.0]))  # the rows alone held it
    band, alpha = nlp.band_excess(w, nlp.ref.alpha_max, 200)
    assert alpha.max() <= 1e-9  # rad, on 200 cells per interval
    assert alpha.max() > -1e-6  # and it binds: alpha rides its limit
    # the acceleration limit: exact at the two ends of each interval, the peak
    limit = sol.limits.heave_accel
    assert np.max(np.abs(sol.trajectory.hddot)) <= limit * (1 + 1e-12)
    assert sol.peak_heave_accel == pytest.approx(limit, rel=1e-7)  # binds (Ipopt stays inside by ~1e-8)


@pytest.mark.parametrize(
    "case",
    [{"intervals": 10}, {"intervals": 16, "alpha_max_deg": 5.0},
     {"intervals": 24, "strouhal": 0.6, "alpha_max_deg": 10.0, "heave_amplitude": 0.5}],
)  # fmt: skip
def test_the_band_holds_exactly_on_coarse_meshes(case):
    """Where the parabola follows the edge at its margin, it touches the edge where the edge's
    quadratic fits worst: the margin must be that error's true peak (a 64-point sample of it let
    alpha exceed its limit by 5e-7 rad at N = 10, a reviewer found). Checked on 2000 cells per
    interval, and with no back-off needed."""
    sol = foilopt.optimize(_paper(control="linear", **case), mesh_check=False, heave_accel_ratio=0.9)
    assert sol.status == "unverified"
    nlp, w = solution_nlp(sol)
    assert not np.any(sol.meshes[nlp.N].backoff.get("alpha_band", [0.0]))
    _, alpha = nlp.band_excess(w, nlp.ref.alpha_max, 2000)
    assert alpha.max() <= 1e-9  # rad


def test_linear_controls_cut_the_mesh_error(fronts_at_n100):
    ref = fronts_at_n100["reference"].ct
    err = {c: fronts_at_n100[c].ct / ref - 1 for c in ("constant", "linear")}
    assert fronts_at_n100["linear"].ct > fronts_at_n100["constant"].ct  # more freedom, the same mesh
    assert abs(err["linear"]) < abs(err["constant"]) / 3  # measured: -1.7e-4 against -8.0e-4


def test_linear_acceleration_sensitivity_is_the_derivative():
    p = with_limits(_paper(control="linear", intervals=40), heave_accel_ratio=0.8)
    opt = Optimizer(p, mesh_check=False)
    s0 = opt.solve(rescore=False, settle=False)
    a = opt.limits.heave_accel
    step = 1e-4 * a
    up = opt.solve(limits=opt.limits.with_(heave_accel=a + step), rescore=False, settle=False)
    down = opt.solve(limits=opt.limits.with_(heave_accel=a - step), rescore=False, settle=False)
    assert s0.sensitivity["heave_accel"] == pytest.approx((up.ct - down.ct) / (2 * step), rel=0.02)


def test_linear_controls_meet_a_force_limit_at_both_ends_of_each_interval():
    """The heave force jumps with the acceleration between intervals: its rows check each
    interval's end with that interval's own end control."""
    rig = foilopt.Problem().replace(intervals=60, mass=2.0, inertia=0.01, heave_accel_ratio=1.5, control="linear")
    free = foilopt.optimize(rig, mesh_check=False, rescore=False)
    limit = 0.85 * float(np.max(np.abs(free.trajectory.heave_force)))
    sol = foilopt.optimize(rig, mesh_check=False, rescore=False, heave_force=limit)
    assert sol.status == "unverified" and sol.limits_hold
    assert np.max(np.abs(sol.trajectory.heave_force)) <= limit * (1 + 1e-7)
    nlp, w = solution_nlp(sol)
    assert nlp.linear
    excess = continuous_excess(nlp, w, sol.limits, 80)["heave_force"]
    assert -1e-4 * limit < excess <= 1e-7 * limit  # binds, and holds between nodes
    assert sol.ct < free.ct


@pytest.mark.parametrize("mode", ["heave-harmonic", "free"])
def test_linear_controls_in_the_other_modes(mode):
    limits = {"heave_accel_ratio": None, "pitch_accel_ratio": 0.8}
    if mode == "free":
        limits = {"heave_accel_ratio": 0.9, "pitch_accel_ratio": 0.9}
    p = _paper(control="linear", kinematics=mode, intervals=40, **limits)
    const = foilopt.optimize(p.replace(control="constant"), mesh_check=False)
    sol = foilopt.optimize(p, mesh_check=False)
    assert sol.status == "unverified" and sol.limits_hold
    assert solution_nlp(sol)[0].linear
    for ch in ("heave", "pitch"):
        key = "hddot" if ch == "heave" else "thetaddot"
        limit = getattr(sol.limits, f"{ch}_accel")
        if np.isfinite(limit):
            assert np.max(np.abs(sol.trajectory[key])) <= limit * (1 + 1e-12)
    assert sol.ct > const.ct * (1 - 1e-3)  # a richer control: not worse than the mesh tolerance
    assert sol.ct != const.ct  # and not the constant NLP under another name


def test_linear_controls_with_the_unsteady_model_and_an_efficiency_goal():
    unsteady = foilopt.optimize(_paper(control="linear", forces="unsteady", intervals=40), mesh_check=False)
    assert unsteady.status == "unverified" and unsteady.limits_hold and solution_nlp(unsteady)[0].linear
    eff = foilopt.optimize(_paper(control="linear", intervals=40, maximize="efficiency", min_ct=0.8), mesh_check=False)
    assert eff.status == "unverified" and eff.limits_hold
    assert eff.ct >= 0.8 * (1 - 1e-6)


def test_the_smallest_limit_with_linear_controls_is_the_peak_it_meets():
    """The min-peak goal bounds both ends of every interval: the minimised peak is the cycle's
    own peak acceleration on the dense grid, and a front starting there is feasible."""
    from foilopt.ocp.solve import smallest_limit

    p = _paper(control="linear", intervals=40)
    a_min = smallest_limit(p, "heave")
    sol = foilopt.optimize(p, mesh_check=False, heave_accel=a_min * (1 + 1e-6))
    assert sol.status == "unverified"
    assert np.max(np.abs(sol.trajectory.hddot)) <= a_min * (1 + 1e-6) * (1 + 1e-12)
    assert foilopt.optimize(p, mesh_check=False, heave_accel=a_min * (1 - 1e-3)).status == "infeasible"


def test_a_front_with_linear_controls():
    tab = foilopt.pareto(_paper(control="linear", intervals=40), points=4, mesh_check=False)
    const = foilopt.pareto(_paper(intervals=40), points=4, mesh_check=False)
    assert (tab.status == "unverified").all()
    assert not np.allclose(tab.ct, const.ct, rtol=1e-9)  # the option reached the NLP
    assert np.all(np.diff(tab.ct.to_numpy()) < 0)  # tighter limits, less thrust
    assert (tab.solver == "ipopt").all()


def test_linear_controls_are_not_in_the_stage_form():
    assert not handles(CycleNLP(_paper(control="linear", intervals=16)))
    assert handles(CycleNLP(_paper(intervals=16)))


def test_linear_controls_need_degree_two():
    with pytest.raises(ProblemError, match=r"\[solver\] control = 'linear': expected degree >= 2"):
        _paper(control="linear", degree=1)


def test_the_jump_penalty_sees_only_jumps_between_intervals():
    """The anti-chattering penalty charges each interval's end acceleration against the next
    one's start: a continuous piecewise-linear acceleration pays nothing, a jump its square."""
    nlp = CycleNLP(_paper(control="linear", intervals=12))
    f = ca.Function("f", [nlp.w, nlp.p], [nlp.f])
    rng = np.random.default_rng(3)
    w = rng.normal(size=nlp.n_w)
    u0 = w[nlp.u_index[0]]
    w[nlp.u1_index[0]] = np.roll(u0, -1)  # each end meets the next start
    penalty = lambda x: float(f(x, [0.0, 1.0]) - f(x, [0.0, 0.0]))  # noqa: E731
    assert penalty(w) == pytest.approx(0.0, abs=1e-12)
    w[nlp.u1_index[0][3]] += 0.5
    assert penalty(w) == pytest.approx(0.25, rel=1e-12)


@pytest.mark.parametrize("scheme", ["legendre", "radau"])
def test_a_start_from_a_linear_acceleration_recovers_its_two_ends(scheme):
    """pack() fits each interval's line to the sampled acceleration: a trajectory whose
    acceleration is piecewise linear gives back its own controls (Radau's last collocation point
    is the interval's end, where the acceleration jumps: pack must not read it)."""
    nlp = CycleNLP(_paper(control="linear", intervals=12, scheme=scheme))
    rng = np.random.default_rng(4)
    w = rng.normal(size=nlp.n_w)
    t, st = nlp.dense(w, 40)  # cell midpoints: every sample inside its own interval
    w2 = nlp.pack(t, st)
    np.testing.assert_allclose(w2[nlp.u_index], w[nlp.u_index], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(w2[nlp.u1_index], w[nlp.u1_index], rtol=1e-9, atol=1e-12)


def test_a_force_limited_arc_converges_with_linear_controls():
    """A force-limited arc needs a varying acceleration: constant controls converge as 1/N there
    (0.814 / 0.837 / 0.848 / 0.854 at N = 100 / 200 / 400 / 800, the rig case at 8 N without its
    jerk limit), linear ones follow it (0.8585 / 0.8589 / 0.8590 / 0.8590)."""
    rig = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04-rig.toml").replace(rescore=False, heave_jerk=None)
    ct = {(c, n): foilopt.optimize(rig.replace(control=c, intervals=n), mesh_check=False, heave_force=8.0).ct
          for c in ("constant", "linear") for n in (100, 200)}  # fmt: skip
    assert abs(ct["linear", 100] / ct["linear", 200] - 1) < 1e-3  # converged where constant moves by 3%
    assert abs(ct["constant", 100] / ct["constant", 200] - 1) > 1e-2
    assert ct["linear", 100] > ct["constant", 200]


def test_the_agreement_check_is_not_fooled_by_its_own_coarse_midpoint_rule():
    """At a loose limit (20 x the harmonic peak) linear accelerations make CP's integrand curve
    strongly inside each interval: the midpoint rule on the dense grid's 20 cells per interval is
    then off by more than the tolerance, while 400 cells agree with the NLP's quadrature. The
    check extrapolates from 20 and 40 cells instead, and lands on what 400 cells give (to 1e-6 of
    mean |CP(t)|: an extrapolation by another factor than 1/3 misses it by 1e-5 or more)."""
    from foilopt.model.evaluate import cycle_means
    from foilopt.ocp.quality import CT_TOL, dense_grid_check

    problem = _paper(control="linear", heave_accel_ratio=20.0)
    opt = Optimizer(problem, mesh_check=False)
    sol = opt.solve(rescore=False, settle=False)
    nlp, w = opt.main.nlp, sol.nlp_result.w
    own = nlp.ct_cp(w)[1]
    _, cp400, _, traj = cycle_means(problem, *nlp.dense(w, 400))
    _, cp20, _, _ = cycle_means(problem, *nlp.dense(w, 20))
    scale = float(np.mean(np.abs(traj.power / (nlp.fc.force_scale * nlp.fc.speed))))

    check = next(c for c in sol.checks if c.name == "cp agreement")
    assert sol.status == "optimal" and check.passed and "extrapolated" in check.note
    assert abs(cp20 - own) / scale > CT_TOL  # the plain rule alone would call this cycle failed
    assert abs(cp400 - own) / scale < 0.25 * CT_TOL  # and it is the rule's error, not the NLP's
    assert abs(dense_grid_check(nlp, w, sol.limits).cp_dense - cp400) / scale < 1e-6
