"""The optimizer: optimum vs baseline, limits between nodes, mesh convergence, multipliers,
infeasibility, determinism. Each assertion would break if the NLP or its checks were wrong."""

import dataclasses
import json
import math

import numpy as np
import pytest

import foilopt
from foilopt.model.evaluate import cycle_means
from foilopt.ocp.quality import CT_TOL, LIMIT_TOL, mesh_tolerance

#: These tests check the NLP and its verification, not the flow: no panel re-score (test_physics.py does that).
NO_PANEL = {"panel": {"rescore": False}}
PAPER = {"limits": {"heave_accel_ratio": 0.9}, **NO_PANEL}


@pytest.fixture(scope="module")
def paper_problem():
    return foilopt.Problem.from_dict(PAPER)


@pytest.fixture(scope="module")
def paper_solution(paper_problem):
    return foilopt.optimize(paper_problem)


@pytest.fixture(scope="module")
def coarse_problem():
    """Fewer intervals for loops over limits: every property tested holds at any mesh."""
    return foilopt.Problem.from_dict({**PAPER, "solver": {"intervals": 50}})


def test_paper_case_is_optimal_and_its_checks_pass(paper_solution):
    s = paper_solution
    assert s.status == "unverified" and not s.success and s.ipopt_status == "Solve_Succeeded"
    # the mesh checked and converged, but not re-scored (rescore off): not verified, and the message says why
    assert not s.verified and s.message.startswith("not verified: not re-scored by the panel method"), s.message
    assert "mesh" not in s.message
    assert s.limits_hold
    tr = s.trajectory  # the limits on the reported cycle itself, not through the check's own verdict
    assert np.abs(tr.alpha).max() <= math.radians(15.0) * (1 + LIMIT_TOL)
    assert np.abs(tr.hddot).max() <= s.limits.heave_accel * (1 + LIMIT_TOL)
    assert abs(s.objective_dense / s.ct - 1) < CT_TOL
    assert s.intervals == 200 and all(c.passed for c in s.checks)  # N = 100 judged against 50 failed: refined
    assert s.converged and abs(s.mesh_change) < 1e-3
    assert abs(s.regularization_change) < 1e-4
    assert s.baseline_beta == pytest.approx(0.6366, abs=1e-3)
    assert s.ct > s.baseline_ct


def test_an_optimizers_solve_is_optimal_only_where_verified(coarse_problem):
    """The notebook path, Optimizer(...).solve(), names its status as optimize() does: without the
    mesh check and the panel re-score the converged optimum is "unverified" and says what was not
    checked; settle=False (a front's background check completes it later) keeps Ipopt's verdict,
    with the same caveat."""
    from foilopt.ocp.solve import Optimizer

    opt = Optimizer(coarse_problem, mesh_check=False)
    raw = opt.solve(rescore=False, settle=False)
    assert raw.status == "optimal" and raw.ipopt_status == "Solve_Succeeded" and raw.converged is None
    sol = opt.solve(rescore=False, warm=raw)
    assert sol.status == "unverified" and not sol.success
    assert "its mesh was not checked" in sol.message and "not re-scored by the panel method" in sol.message
    assert raw.caveat == sol.message
    assert sol.ct == pytest.approx(raw.ct, rel=1e-6)  # the same optimum, only named for what it is
    with pytest.raises(TypeError, match=r"^Optimizer.solve: settle = 'no': expected True or False$"):
        opt.solve(settle="no")  # truthy: it would have settled


def test_the_dense_grid_check_flags_a_limit_the_cycle_exceeds(coarse_problem):
    """The check is not a formality: judged against a limit 1e-4 below the peak it was solved
    for, the same cycle fails that limit by the known gap (and passes the limit it was solved for)."""
    from foilopt.ocp.quality import dense_grid_check
    from foilopt.ocp.solve import Optimizer

    opt = Optimizer(coarse_problem, mesh_check=False)
    s = opt.solve(rescore=False, settle=False)
    assert s.status == "optimal"
    nlp, w, lim = opt.transcribed(s.intervals).nlp, s.nlp_result.w, s.limits
    assert dense_grid_check(nlp, w, lim).passed
    tight = lim.with_(heave_accel=lim.heave_accel * (1 - 1e-4))
    check = dense_grid_check(nlp, w, tight)
    assert not check.passed and not check.limits_hold
    assert [c.name for c in check.checks if not c.passed] == ["limit heave_accel"]
    assert check.max_violation["heave_accel"] == pytest.approx(s.peak_heave_accel - tight.heave_accel, rel=1e-6)
    assert check.max_violation["heave_accel"] == pytest.approx(1e-4 * lim.heave_accel, rel=1e-3)  # the limit binds
    assert "limit heave_accel" in check.reason() and "m/s^2 above" in check.reason()


def test_baseline_sits_on_the_limit(paper_solution):
    """CT of modified(beta) rises as beta falls (towards square) while its peak heave acceleration
    rises too: the best feasible beta is the one whose exact peak equals the limit."""
    s = paper_solution
    limit = s.limits.heave_accel
    at = foilopt.evaluate(s.problem, "modified", s.baseline_beta)
    assert at.peak_heave_accel == pytest.approx(limit, rel=1e-9)
    assert at.ct == pytest.approx(s.baseline_ct, rel=1e-12)
    below = foilopt.evaluate(s.problem, "modified", s.baseline_beta * 0.99)
    above = foilopt.evaluate(s.problem, "modified", s.baseline_beta * 1.01)
    assert below.peak_heave_accel > limit and below.ct > at.ct  # more thrust, but infeasible
    assert above.peak_heave_accel < limit and above.ct < at.ct  # feasible, less thrust


def test_dense_trajectory_is_a_consistent_cycle_within_the_limits(paper_solution):
    """From the trajectory samples alone (not the solution's report, not the collocation code):
    the accelerations integrate to the rates (exactly: they are piecewise constant), the rates
    to the positions (to the grid's order), the cycle closes, and the limits hold."""
    s, tr = paper_solution, paper_solution.trajectory
    assert tr.attrs["units"]["hddot"] == "m/s^2" and tr.attrs["units"]["pitch_torque"] == "N m"
    U, dt = s.problem.flow.speed, tr.t.iloc[1] - tr.t.iloc[0]
    h, hdot, hddot = (tr[c].to_numpy() for c in ("h", "hdot", "hddot"))
    # trapezoid of a piecewise-constant acceleration between cell midpoints is exact, wrap-around included
    incr = 0.5 * (hddot + np.roll(hddot, -1)) * dt
    np.testing.assert_allclose(np.roll(hdot, -1) - hdot, incr, atol=1e-12 * np.max(np.abs(hdot)))
    # central differences of h, periodic: exact for a quadratic, off by at most J dt / 4 where the
    # acceleration jumps by J between neighbouring samples
    dh = (np.roll(h, -1) - np.roll(h, 1)) / (2 * dt)
    jump = np.maximum(np.abs(np.roll(hddot, -1) - hddot), np.abs(hddot - np.roll(hddot, 1)))
    assert np.all(np.abs(dh - hdot) <= jump * dt / 4 * (1 + 1e-6) + 1e-12)
    assert abs(np.mean(h)) < 1e-6 * np.max(np.abs(h))  # zero cycle mean
    alpha = tr.theta.to_numpy() - np.arctan(hdot / U)  # MODEL.md section 1, written out here
    assert np.degrees(np.max(np.abs(alpha))) <= 15.0 * (1 + LIMIT_TOL)
    assert np.max(np.abs(hddot)) <= s.limits.heave_accel * (1 + 1e-12)
    assert np.max(np.abs(hddot)) == pytest.approx(s.limits.heave_accel, rel=1e-7)  # binds (to the barrier)
    ct, _, _, _ = cycle_means(s.problem, tr.t.to_numpy(), {c: tr[c].to_numpy() for c in tr.columns})
    assert ct == pytest.approx(s.ct, rel=CT_TOL)
    assert len(tr) == s.intervals * s.problem.solver.verify_factor


@pytest.mark.parametrize("ratio", [0.85, 1.0, 1.3, 2.0])
def test_optimum_beats_baseline(coarse_problem, ratio):
    s = foilopt.optimize(coarse_problem, mesh_check=False, heave_accel_ratio=ratio)
    assert s.status == "unverified"
    assert math.isfinite(s.baseline_ct)
    assert s.ct >= s.baseline_ct
    b = foilopt.evaluate(coarse_problem, "modified", s.baseline_beta)
    assert b.peak_heave_accel <= s.limits.heave_accel * (1 + 1e-9)  # the baseline is feasible


def test_loose_limit_reaches_square(coarse_problem):
    s = foilopt.optimize(coarse_problem, mesh_check=False, heave_accel_ratio=20.0)
    assert s.status == "unverified"
    assert s.ct >= foilopt.evaluate(coarse_problem, "square").ct


def test_below_every_beta_profile_the_baseline_is_a_reduced_amplitude(coarse_problem):
    """Below the cosine profile's peak no beta is admissible at the nominal amplitude: the
    baseline is then modified(beta) with its heave scaled down, a motion the optimiser could
    choose too (same pitch, alpha within its limit), so the gain cannot be negative."""
    cos_peak = foilopt.evaluate(coarse_problem, "cosine").peak_heave_accel
    s = foilopt.optimize(coarse_problem, mesh_check=False, heave_accel=0.95 * cos_peak)
    assert s.status == "unverified" and s.baseline_profile == "modified"
    assert 0.9 < s.baseline_scale < 1
    assert "minimum-peak" in s.warm_start
    assert s.peak_heave_accel <= s.limits.heave_accel * (1 + 1e-12)
    base = foilopt.evaluate(coarse_problem, "modified", s.baseline_beta, scale=s.baseline_scale)
    assert base.ct == pytest.approx(s.baseline_ct, rel=1e-12)
    assert base.peak_heave_accel <= s.limits.heave_accel * (1 + 1e-9)  # admissible...
    assert base.max_alpha_deg <= 15 * (1 + 1e-9)
    np.testing.assert_array_equal(base.trajectory.theta, foilopt.evaluate(coarse_problem, "cosine").trajectory.theta)
    assert s.gain >= 0 and s.ct >= s.baseline_ct  # ...so the optimum is at least as good


def test_infeasible_limit_reports_reason(coarse_problem):
    s = foilopt.optimize(coarse_problem, heave_accel_ratio=0.2)
    assert s.status == "infeasible"
    assert "heave_accel = " in s.message and "below the smallest peak any admissible cycle needs" in s.message
    smallest = s.smallest_limit["heave_accel"]
    assert s.limits.heave_accel < smallest
    # given as a ratio, the smallest is said as one too: the SI value over the harmonic peak h0 omega^2
    m = coarse_problem.motion
    h0 = m.heave_amplitude * coarse_problem.foil.chord
    peak = h0 * (2 * math.pi * m.strouhal * coarse_problem.flow.speed / (2 * h0)) ** 2
    assert s.limits.heave_accel == pytest.approx(0.2 * peak, rel=1e-12)
    assert f"(heave_accel_ratio = 0.2 given: the smallest is {smallest / peak:.4g})" in s.message
    # just above that smallest limit the problem is feasible again
    ok = foilopt.optimize(coarse_problem, mesh_check=False, heave_accel=smallest * 1.02)
    assert ok.status == "unverified"


def test_multiplier_sensitivity_matches_finite_difference(coarse_problem):
    a = foilopt.optimize(coarse_problem, mesh_check=False).limits.heave_accel
    mid = foilopt.optimize(coarse_problem, mesh_check=False, heave_accel=a)
    d = 0.01 * a
    up = foilopt.optimize(coarse_problem, mesh_check=False, heave_accel=a + d)
    down = foilopt.optimize(coarse_problem, mesh_check=False, heave_accel=a - d)
    fd = (up.ct - down.ct) / (2 * d)
    assert fd > 0
    assert mid.sensitivity["heave_accel"] == pytest.approx(fd, rel=1e-3)  # measured 1e-4


def test_mesh_error_falls_with_the_mesh(coarse_problem):
    fixed = {"max_intervals": None}
    s50 = foilopt.optimize(coarse_problem.replace(intervals=50, mesh_tol=0.5, **fixed))
    s100 = foilopt.optimize(coarse_problem.replace(intervals=100, mesh_tol=0.5, **fixed))
    assert s50.intervals == 50 and s100.intervals == 100  # a loose tolerance: no refinement
    assert abs(s100.mesh_change) < abs(s50.mesh_change)


def test_the_mesh_is_refined_until_converged(coarse_problem):
    """On a coarse mesh the objective still moves by more than mesh_tol: the solver doubles N
    until it does not, and reports the final N with its (now small) mesh change."""
    coarse = coarse_problem.replace(intervals=20, mesh_tol=1e-3)
    s = foilopt.optimize(coarse)
    assert s.status == "unverified" and s.converged
    assert s.intervals > 20 and abs(s.mesh_change) < 1e-3
    assert any("refined to" in n for n in s.notes)
    assert len(s.trajectory) == s.intervals * coarse.solver.verify_factor  # the reported mesh's cycle


def test_unconverged_is_a_status_with_its_numbers(coarse_problem):
    """Refinement capped below what the tolerance needs: the point is unconverged, not optimal,
    and its figures are still reported."""
    s = foilopt.optimize(coarse_problem.replace(intervals=12, max_intervals=24, mesh_tol=1e-6))
    assert s.status == "unconverged" and not s.success and s.converged is False
    assert "changes by" in s.message and "from N = 12 to 24" in s.message
    assert s.intervals == 24  # the finest mesh solved
    assert np.isfinite(s.ct) and s.limits_hold


def test_mesh_tolerance_is_relative_or_absolute():
    """The mesh check passes a relative change below mesh_tol, or an absolute one below mesh_atol:
    near a zero objective the absolute tolerance governs."""
    assert mesh_tolerance(1.2, 1e-3, 1e-4) == 1e-3  # |CT| above mesh_atol / mesh_tol: relative
    assert mesh_tolerance(-0.004, 1e-3, 1e-4) == pytest.approx(0.025)  # 1e-4 of CT is 2.5% of -0.004
    assert mesh_tolerance(-0.004, 1e-3, 0.0) == 1e-3  # mesh_atol = 0: relative alone
    assert mesh_tolerance(0.0, 1e-3, 1e-4) == math.inf  # no relative change from zero exists to compare


def test_a_pass_by_mesh_atol_alone_needs_the_next_doubling(coarse_problem):
    """A mesh whose relative change fails mesh_tol passes where its absolute change is below
    mesh_atol, but only once the next doubling passes too: at max_intervals it stays unconverged;
    one doubling more (max_intervals 48) confirms it, and the coarser mesh of that pair is reported.
    Just above the absolute change, it fails as before."""
    tight = coarse_problem.replace(intervals=12, max_intervals=24, mesh_tol=1e-6, mesh_atol=0.0)
    s0 = foilopt.optimize(tight)
    assert s0.status == "unconverged" and s0.intervals == 24
    ct12 = s0.ct / (1 + s0.mesh_change)  # the change is relative to the coarser mesh's CT
    delta = abs(s0.ct - ct12)
    assert delta > 1e-6 * abs(ct12)  # fails the relative tolerance by a wide margin
    capped = foilopt.optimize(tight.replace(mesh_atol=1.01 * delta))
    assert capped.status == "unconverged" and capped.converged is False
    assert "within mesh_atol" in capped.message and "not confirmed" in capped.message
    assert capped.mesh_change == pytest.approx(s0.mesh_change, rel=1e-9)  # the same pair, 12 and 24
    confirmed = foilopt.optimize(tight.replace(mesh_atol=1.01 * delta, max_intervals=48))
    assert confirmed.converged and confirmed.status == "unverified", confirmed.message
    assert confirmed.intervals == 24  # the "double" check (N < 16) reports the coarser of the pair 24, 48
    assert any("within mesh_atol only; refined to 24" in n for n in confirmed.notes)
    above = foilopt.optimize(tight.replace(mesh_atol=0.99 * delta, max_intervals=48))
    assert any(n.startswith("N = 12: mesh change") and "above" in n for n in above.notes)  # 12 fails
    assert above.status == "unconverged" and above.intervals == 48  # 24 passes by mesh_atol alone, unconfirmed
    assert "not confirmed" in above.message


@pytest.fixture(scope="module")
def half_problem():
    """The default "half" check from N = 16, a relative tolerance no mesh here meets: CT changes
    by 0.086, 0.039 and 0.006 from N = 8 to 16, 32 and 64."""
    return foilopt.Problem.from_dict({**PAPER, "solver": {"intervals": 16, "max_intervals": 64, "mesh_tol": 1e-6}})


def test_the_half_check_confirms_a_pass_by_mesh_atol_on_the_next_doubling(half_problem):
    """8 -> 16 changes CT by 0.086: within mesh_atol = 0.09, far above mesh_tol, so not enough
    alone; 16 -> 32 (0.039) confirms it, and N = 32, the finer mesh of that pair, is reported
    without a solve on 64."""
    s = foilopt.optimize(half_problem.replace(mesh_atol=0.09))
    assert s.status == "unverified" and s.converged, (s.status, s.notes)
    assert s.intervals == 32 and sorted(s.meshes) == [8, 16, 32]  # the finer mesh of the confirming pair
    assert any("N = 16: change" in n and "within mesh_atol only" in n for n in s.notes)
    mesh = next(c for c in s.checks if c.name == "mesh")
    assert mesh.passed and mesh.threshold == pytest.approx(0.09 / abs(s.ct / (1 + s.mesh_change)))
    reg = next(c for c in s.checks if c.name == "regularization")
    assert reg.threshold == pytest.approx(mesh_tolerance(s.ct, 1e-6, 0.09))  # the penalty check, the same rule


def test_the_half_check_unconfirmed_at_max_intervals_fails_in_check_and_status(half_problem):
    s = foilopt.optimize(half_problem.replace(mesh_atol=0.09, max_intervals=16))
    assert s.status == "unconverged" and s.converged is False and s.intervals == 16
    mesh = next(c for c in s.checks if c.name == "mesh")
    assert mesh.passed is False and abs(s.mesh_change) < mesh.threshold  # the check agrees with converged


def _scripted_refinement(monkeypatch, problem, changes):
    """``Optimizer._refine`` with every solve succeeding and the pairs' relative changes scripted
    (their tolerance that of a CT of 0.01: mesh_tol 1e-3 and mesh_atol 1e-4 allow 1e-2)."""
    from types import SimpleNamespace

    from foilopt.ocp.solution import MeshSolve
    from foilopt.ocp.solve import Optimizer

    opt = Optimizer(problem)
    ok = SimpleNamespace(success=True, return_status="Solve_Succeeded")
    monkeypatch.setattr(opt, "_solve_on", lambda n, *args: MeshSolve(n, ok, {}))
    it = iter(changes)
    monkeypatch.setattr(opt, "_mesh_change", lambda coarse, fine: (next(it), opt._tolerance(0.01)))
    return opt._refine({"meshes": {}, "notes": []}, None, MeshSolve(problem.solver.intervals, ok, {}), None)


@pytest.mark.parametrize(("estimate", "n0"), [("half", 16), ("double", 12)])
def test_a_pass_by_mesh_atol_is_not_confirmed_across_a_failing_pair(monkeypatch, estimate, n0):
    """Pairs: within mesh_atol, failed, within mesh_atol, within mesh_atol: the fourth confirms
    the third, not the first; a NaN change neither passes nor confirms."""
    p = foilopt.Problem.from_dict({**PAPER, "solver": {"intervals": n0, "max_intervals": 64 * n0,
                                                        "mesh_estimate": estimate}})  # fmt: skip
    mesh, change, _, _, passed = _scripted_refinement(monkeypatch, p, [5e-3, 5e-2, 5e-3, 4e-3, 1e-4])
    assert passed and change == 4e-3 and mesh.intervals == 8 * n0  # half: 128, the finer; double: 96, the coarser
    mesh, change, _, _, passed = _scripted_refinement(monkeypatch, p, [5e-3, math.nan, 5e-3, 6e-3])
    assert passed and change == 6e-3


def _refine_with_objectives(monkeypatch, solved, resolved, estimate="half", n0=16):
    """``Optimizer._refine`` from N = ``n0`` up to ``max_intervals`` = 32, each mesh's solve
    scripted to reach the objective ``solved[N]``, and a re-solve of N from another mesh's cycle
    ``resolved[N]``."""
    from types import SimpleNamespace

    from foilopt.ocp import solve
    from foilopt.ocp.solution import MeshSolve

    p = foilopt.Problem.from_dict({**PAPER, "solver": {"intervals": n0, "max_intervals": 32,
                                                        "mesh_estimate": estimate}})  # fmt: skip
    opt = solve.Optimizer(p)

    def mesh(n, value):  # the "cycle" is its objective
        return MeshSolve(n, SimpleNamespace(success=True, return_status="Solve_Succeeded", w=value, iterations=10,
                                            solve_time=0.1), {})  # fmt: skip

    monkeypatch.setattr(opt, "transcribed", lambda n: SimpleNamespace(nlp=SimpleNamespace(N=n)))
    monkeypatch.setattr(solve, "objective_of", lambda nlp, w, objective: w)
    monkeypatch.setattr(opt, "_solve_on", lambda n, *args: mesh(n, solved[n]))
    monkeypatch.setattr(opt, "solve_from_coarse", lambda n, limits, coarse: mesh(n, resolved[n]))
    f = {"meshes": {}, "notes": []}
    return opt._refine(f, None, mesh(n0, solved[n0]), None), f


@pytest.mark.parametrize("estimate", ["half", "double"])
def test_a_pair_on_two_local_optima_at_max_intervals_is_judged_on_one(monkeypatch, estimate):
    """At max_intervals the failed pair's worse mesh is re-solved from the better one's cycle: the
    two meshes had found two local optima (free-st04's 0.064 on N = 200, 0.086 on N = 400)."""
    n0 = 16 if estimate == "half" else 8  # the pair at the cap: (16, 32)
    solved = {8: 0.0635, 16: 0.0640, 32: 0.0856}
    (mesh, change, against, _, passed), f = _refine_with_objectives(monkeypatch, solved, {16: 0.08556}, estimate, n0)
    assert passed and mesh.intervals == 32 and against == 16 and change == pytest.approx(0.0856 / 0.08556 - 1)
    assert any("N = 16 re-solved from the N = 32 cycle: ct 0.064 -> 0.08556" in n for n in f["notes"]), f["notes"]
    assert f["meshes"][16].result.w == 0.08556  # the next point warm-starts from the re-solve
    assert mesh.result.iterations == 10  # N = 16's re-solve is not the reported mesh's
    # the same optimum again (within the tolerance, mesh_atol = 1e-4 here): the pair stands, unconverged
    (mesh, change, _, _, passed), f = _refine_with_objectives(monkeypatch, solved, {16: 0.06405}, estimate, n0)
    assert not passed and change == pytest.approx(0.0856 / 0.064 - 1) and not any("re-solved" in n for n in f["notes"])
    assert f["meshes"][16].result.w == 0.064
    # another optimum, still too far: unconverged, on the re-solved pair
    (mesh, change, _, _, passed), _ = _refine_with_objectives(monkeypatch, solved, {16: 0.08}, estimate, n0)
    assert not passed and change == pytest.approx(0.0856 / 0.08 - 1)
    # the finer mesh the worse one: it is re-solved from the coarser cycle, and reported, every solve counted
    solved = {8: 0.0899, 16: 0.0900, 32: 0.060}
    (mesh, change, _, _, passed), f = _refine_with_objectives(monkeypatch, solved, {32: 0.09004}, estimate, n0)
    assert passed and mesh.intervals == 32 and mesh.result.w == 0.09004 and f["meshes"][32] is mesh
    assert mesh.result.iterations == 20 and mesh.result.solve_time == pytest.approx(0.2)
    # ... and where the re-solve does not beat it, the reported mesh still counts it
    (mesh, change, _, _, passed), _ = _refine_with_objectives(monkeypatch, solved, {32: 0.060}, estimate, n0)
    assert not passed and mesh.result.w == 0.060 and mesh.result.iterations == 20


def test_a_pair_re_solved_at_max_intervals_passes_by_mesh_tol_only(monkeypatch):
    """Near CT = 0 a change within mesh_atol but above mesh_tol needs a confirming pair, and the
    pair before the re-solve judged the other optimum: the re-solved pair stays unconverged."""
    solved = {8: 0.0059, 16: 0.0060, 32: 0.0150}
    (mesh, change, _, tol, passed), _ = _refine_with_objectives(monkeypatch, solved, {16: 0.01495})
    assert not passed and 1e-3 < change < tol  # within mesh_atol = 1e-4 (6.7e-3 relative here), unconfirmed


def test_a_coarse_objective_of_exactly_zero_fails_the_pair_instead_of_dividing_by_it(monkeypatch, half_problem):
    from types import SimpleNamespace

    from foilopt.ocp import solve
    from foilopt.ocp.solution import MeshSolve

    opt = solve.Optimizer(half_problem)
    monkeypatch.setattr(opt, "transcribed", lambda n: SimpleNamespace(nlp=SimpleNamespace(N=n)))
    values = {8: 0.0, 16: 0.02}
    monkeypatch.setattr(solve, "objective_of", lambda nlp, w, objective: values[nlp.N])
    coarse, fine = MeshSolve(8, SimpleNamespace(w=None), {}), MeshSolve(16, SimpleNamespace(w=None), {})
    change, tol = opt._mesh_change(coarse, fine)
    assert change == math.inf and tol == math.inf and not opt._passes(change, tol, confirming=True)
    values[16] = 0.0
    change, tol = opt._mesh_change(coarse, fine)
    assert change == 0.0 and opt._passes(change, tol, confirming=False)  # the same objective on both meshes


def test_without_the_mesh_check_convergence_is_unknown(coarse_problem):
    s = foilopt.optimize(coarse_problem, mesh_check=False)
    assert s.status == "unverified" and s.converged is None and math.isnan(s.mesh_change)
    assert json.loads(s.to_json())["converged"] is None


def test_results_identical_across_runs(coarse_problem):
    a = foilopt.optimize(coarse_problem, mesh_check=False)
    b = foilopt.optimize(coarse_problem, mesh_check=False)
    assert a.ct == b.ct and a.iterations == b.iterations
    assert a.trajectory.equals(b.trajectory)


@pytest.mark.parametrize(
    ("mode", "limits"),
    [("heave-harmonic", {"pitch_accel_ratio": 2.0}), ("free", {"heave_accel_ratio": 1.0, "pitch_accel_ratio": 1.5})],
)
def test_other_modes(mode, limits):
    p = foilopt.Problem.from_dict(
        {"motion": {"kinematics": mode}, "limits": limits, "solver": {"intervals": 50}, **NO_PANEL}
    )
    s = foilopt.optimize(p, mesh_check=False)
    assert s.status == "unverified" and s.limits_hold
    assert s.ct >= s.baseline_ct
    tr = s.trajectory
    if mode == "free":
        assert np.max(np.abs(tr.h)) <= p.motion.heave_amplitude * p.foil.chord * (1 + LIMIT_TOL)
        assert abs(tr.h.iloc[0] + tr.h.iloc[-1]) < 1e-3 * p.foil.chord  # phase fixed: h(0) = 0
        assert s.peak_pitch_accel <= s.limits.pitch_accel * (1 + 1e-12)
    else:  # the heave is the prescribed harmonic one
        np.testing.assert_allclose(np.max(np.abs(tr.h)), p.motion.heave_amplitude * p.foil.chord, rtol=1e-5)
    assert s.peak_pitch_accel <= s.limits.pitch_accel * (1 + 1e-12)


def test_rate_limit_holds_and_has_a_multiplier(coarse_problem):
    free_rate = np.max(np.abs(foilopt.optimize(coarse_problem, mesh_check=False).trajectory.hdot))
    s = foilopt.optimize(coarse_problem, mesh_check=False, heave_rate=0.9 * free_rate)
    assert s.status == "unverified"
    assert np.max(np.abs(s.trajectory.hdot)) <= 0.9 * free_rate * (1 + LIMIT_TOL)
    assert s.sensitivity["heave_rate"] > 0


def test_efficiency_objective_with_ct_floor():
    p = foilopt.Problem.from_dict(
        {**PAPER, "objective": {"maximize": "efficiency", "min_ct": 0.9}, "solver": {"intervals": 50}}
    )
    s = foilopt.optimize(p, mesh_check=False)
    assert s.status == "unverified"
    assert s.ct >= 0.9 - 1e-8
    thrust = foilopt.optimize(p.replace(maximize="thrust", min_ct=None), mesh_check=False)
    assert s.efficiency >= thrust.efficiency


def test_to_json_roundtrip(paper_solution):
    data = json.loads(paper_solution.to_json())
    assert data["status"] == "unverified" and data["casadi_version"] and data["foilopt_version"]
    assert foilopt.Problem.from_dict(data["problem"]) == paper_solution.problem
    assert data["ct"] == pytest.approx(paper_solution.ct)
    assert set(data["max_violation"]) == {"alpha", "heave_accel"}


def test_failure_is_a_status_not_an_exception(coarse_problem):
    s = foilopt.optimize(coarse_problem.replace(max_iter=2))
    assert s.status == "failed" and "Maximum_Iterations_Exceeded" in s.message
    assert any("retry from the harmonic motion" in n for n in s.notes)  # the retries ran first
    assert s.trajectory is not None  # the last iterate, flagged
    assert not s.success


def test_radau_scheme_agrees_with_legendre(coarse_problem):
    leg = foilopt.optimize(coarse_problem, mesh_check=False)
    rad = foilopt.optimize(coarse_problem.replace(scheme="radau"), mesh_check=False)
    assert rad.status == "unverified" and rad.limits_hold
    assert rad.ct == pytest.approx(leg.ct, rel=3e-3)  # two quadratures of one problem, within mesh error


def test_thrust_with_efficiency_floor(coarse_problem):
    free = foilopt.optimize(coarse_problem, mesh_check=False)
    floor = free.efficiency + 0.002
    s = foilopt.optimize(coarse_problem.replace(min_efficiency=floor), mesh_check=False)
    assert s.status == "unverified"
    assert s.efficiency >= floor - 1e-8
    assert s.ct <= free.ct  # the floor costs thrust


def test_pitch_rate_limit_in_heave_harmonic_mode():
    p = foilopt.Problem.from_dict(
        {
            "motion": {"kinematics": "heave-harmonic"},
            "limits": {"pitch_accel_ratio": 2.0},
            "solver": {"intervals": 40},
            **NO_PANEL,
        }
    )
    loose = foilopt.optimize(p, mesh_check=False)
    cap = 0.9 * float(np.max(np.abs(loose.trajectory.thetadot)))
    s = foilopt.optimize(p, mesh_check=False, pitch_rate=cap)
    assert s.status == "unverified" and s.limits_hold
    assert np.max(np.abs(s.trajectory.thetadot)) <= cap * (1 + LIMIT_TOL)
    assert s.ct <= loose.ct and s.sensitivity["pitch_rate"] > 0


@pytest.mark.parametrize("scheme", ["legendre", "radau"])
@pytest.mark.parametrize("degree", [1, 2, 3, 5])
def test_condensed_nodes_solve_the_collocation_equations(scheme, degree):
    """The closed-form node values satisfy the interval's collocation equations of the double
    integrator p' = r, r' = u; for d >= 2 the polynomial is the exact quadratic."""
    from foilopt.ocp.transcription import Collocation

    col = Collocation.make(scheme, degree)
    a, b = col.condensed()
    h, p0, r0, u = 0.37, 0.8, -1.3, 2.1
    p = p0 + h * a * r0 + h**2 * b * u
    r = r0 + h * a * u
    assert np.allclose(p @ col.C, h * r[1:], atol=1e-12)
    assert np.allclose(r @ col.C, h * u, atol=1e-12)
    if degree >= 2:
        assert np.allclose(p, p0 + h * col.tau * r0 + 0.5 * (h * col.tau) ** 2 * u, atol=1e-12)


@pytest.mark.parametrize("scheme", ["legendre", "radau"])
@pytest.mark.parametrize("degree", range(1, 10))
def test_quadrature_weights_integrate_polynomials_exactly(scheme, degree):
    """The NLP's cycle means use the weights on the collocation points alone: they integrate
    tau^k over [0, 1] to 1/(k+1) up to the rule's degree of exactness, 2d-1 (Gauss-Legendre)
    or 2d-2 (Radau IIA). (CasADi's own weights for one Radau point are the trapezoid's 1/2, the
    start's half dropped.)"""
    from foilopt.ocp.transcription import Collocation

    col = Collocation.make(scheme, degree)
    exact = 2 * degree - 1 if scheme == "legendre" else 2 * degree - 2
    tau = col.tau[1:]
    for k in range(exact + 1):  # CasADi's high-degree points are good to about 1e-13
        assert col.B @ tau**k == pytest.approx(1.0 / (k + 1), rel=1e-10), k
    if degree <= 4:  # and no further (beyond, the rule's error at 2d is below round-off)
        assert col.B @ tau ** (exact + 1) != pytest.approx(1.0 / (exact + 2), rel=1e-9)


def test_one_radau_point_is_refused_in_one_line():
    """The right-endpoint rule is first order: no mesh would pass the dense-grid check."""
    with pytest.raises(foilopt.ProblemError, match=r'\[solver\] degree = 1: expected at least 2 with scheme = "radau"'):
        foilopt.Problem.from_dict({**PAPER, "solver": {"scheme": "radau", "degree": 1}})
    midpoint = {"scheme": "legendre", "degree": 1}  # the midpoint rule: second order, accepted
    foilopt.Problem.from_dict({**PAPER, "solver": midpoint})


def test_a_quadrature_too_coarse_says_what_to_change():
    """One Legendre point (the midpoint rule) on 24 intervals integrates CT to about 1e-2 of
    the dense grid's, above the check's 1e-4: a failure whose message names the remedy."""
    p = foilopt.Problem.from_dict({**PAPER, "solver": {"degree": 1, "intervals": 24}})
    s = foilopt.optimize(p, mesh_check=False, rescore=False, heave_accel_ratio=2.0)
    assert s.status == "failed" and not s.success
    assert "ct agreement" in s.message and "(relative)" in s.message
    assert "more [solver] intervals or a higher degree" in s.message


def test_shared_derivatives_equal_casadis_own():
    """The solvers' shared derivative functions (the Lagrangian gradient assembled from grad_f
    and jac_g) agree with what CasADi generates for the same NLP, parameters included."""
    import casadi as ca

    from foilopt.ocp.ipopt import NLP_FUNCTIONS, IpoptSolver
    from foilopt.ocp.nlp import CycleNLP

    problem = foilopt.Problem.from_dict({**PAPER, "objective": {"min_efficiency": 0.2}, "solver": {"intervals": 20}})
    nlp = CycleNLP(problem)
    ours = IpoptSolver(nlp).function(True)
    theirs = ca.nlpsol(
        "plain", "ipopt", nlp.nlp_dict(), {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes"}
    )
    rng = np.random.default_rng(3)
    x, lam_g = rng.normal(size=nlp.n_w), rng.normal(size=nlp.lbg.size)
    args = {"nlp_f": (x, [0.3, 1e-3]), "nlp_g": (x, [0.3, 1e-3]), "nlp_grad_f": (x, [0.3, 1e-3]),
            "nlp_jac_g": (x, [0.3, 1e-3]), "nlp_grad": (x, [0.3, 1e-3], 1.7, lam_g),
            "nlp_hess_l": (x, [0.3, 1e-3], 1.7, lam_g)}  # fmt: skip
    for name in NLP_FUNCTIONS:
        a = ours.get_function(name)(*args[name])
        b = theirs.get_function(name)(*args[name])
        for u, v in zip(a if isinstance(a, tuple) else (a,), b if isinstance(b, tuple) else (b,), strict=True):
            u, v = ca.DM(u), ca.DM(v)
            assert float(ca.norm_inf(ca.densify(u) - ca.densify(v))) <= 1e-12 * (1 + float(ca.norm_inf(v))), name


# -- the alpha band (pitch-harmonic mode) -------------------------------------------------------


def test_tangent_rows_hold_a_line_below_a_convex_edge_exactly():
    """The band's tangent rows, at the tangent points ``tangent_points`` picks, hold exactly when
    the interval's line of hdot is below the edge's quadratic everywhere on it (a dense grid of the
    interval decides): a line is below a convex function on [0, 1] exactly when it is below the
    tangent at the point nearest to it at both ends. Random cycles, most of them crossing it."""
    from foilopt.ocp.nlp import CycleNLP

    nlp = CycleNLP(foilopt.Problem.from_dict({**PAPER, "solver": {"intervals": 24}}))
    row, n = nlp.band[0], nlp.N
    s = np.linspace(0.0, 1.0, 2001)
    rng = np.random.default_rng(11)
    agree = checked = crossing = 0
    for _ in range(40):
        w = rng.normal(size=nlp.n_w)  # hdot (scaled) near the edges' reference, with noise
        w[nlp.x_index[row]] = np.cos(2 * np.pi * np.arange(n) / n) + 0.3 * rng.normal(size=n)
        w[nlp.t_index] = nlp.tangent_points(w)
        g = np.array(nlp._g_fn(w, np.zeros(nlp.p.numel()))).ravel()
        xs = w[nlp.x_index[row]]
        for name, sign in (("alpha_hi", 1.0), ("alpha_lo", -1.0)):
            k, c = nlp.band_quad[name]
            rows = g[nlp.rows.slices[name]].reshape(2, -1)
            for j, kk in enumerate(k):
                a, b = sign * xs[kk], sign * (xs[(kk + 1) % n] - xs[kk])
                below = bool(np.all(a + b * s <= c[j, 0] + c[j, 1] * s + c[j, 2] * s**2 + 1e-12))
                agree += below == bool(np.all(rows[:, j] >= -1e-12))
                checked += 1
                crossing += not below
    assert checked > 100 and 0.2 * checked < crossing < 0.8 * checked  # both verdicts tested often
    assert agree == checked


@pytest.mark.parametrize("intervals", [12, 24])
def test_the_alpha_band_holds_between_nodes_without_a_back_off(intervals):
    """On a coarse mesh, where alpha bends most between nodes, the band's rows alone keep
    |alpha| <= alpha_max on a dense grid of the dense trajectory: no safety-net back-off is
    needed (a check at a few points per interval would need one)."""
    from foilopt.model.evaluate import evaluate
    from foilopt.ocp.solve import Transcribed, _solve_with_backoff, _trajectory_start

    p = foilopt.Problem.from_dict({**PAPER, "limits": {"heave_accel_ratio": 1.5}, "solver": {"intervals": intervals}})
    tr = Transcribed.build(p)
    from foilopt.model.evaluate import reference_of
    from foilopt.model.limits import resolve_limits

    limits = resolve_limits(p, reference_of(p))
    res, backoff = _solve_with_backoff(tr, limits, _trajectory_start(tr.nlp, evaluate(p, "harmonic").trajectory), None)
    assert res.success and not backoff
    _, st = tr.nlp.dense(res.w, 256, closed=True)
    alpha_max = math.radians(p.motion.alpha_max_deg)
    assert np.max(np.abs(st["alpha"])) <= alpha_max * (1 + 1e-9)
    assert np.max(np.abs(st["alpha"])) >= alpha_max * (1 - 1e-6)  # and it binds


def test_dense_grids_are_reused_without_sharing_their_arrays():
    """dense() keeps each grid's samples and the prescribed channel's reference motion: the
    pitch it returns is the reference pitch at those phases, a second call (from the kept grid)
    gives what states_at computes afresh, and changing a returned array changes neither."""
    from foilopt.model.evaluate import evaluate, reference_of
    from foilopt.ocp.solve import Transcribed, _trajectory_start

    p = foilopt.Problem.from_dict({**PAPER, "solver": {"intervals": 16}})
    nlp = Transcribed.build(p).nlp
    w = _trajectory_start(nlp, evaluate(p, "harmonic").trajectory)
    ref = reference_of(p)
    t, first = nlp.dense(w, 5, closed=True)
    theta, thetadot, thetaddot = ref.pitch(t / ref.period)
    np.testing.assert_allclose(first["theta"], theta, rtol=0, atol=1e-15)
    np.testing.assert_allclose(first["thetaddot"], thetaddot, rtol=0, atol=1e-12)
    kept = {key: v.copy() for key, v in first.items()}
    for v in first.values():
        v += 1.0  # a caller's in-place change must not reach the kept grid
    _, again = nlp.dense(w, 5, closed=True)
    s = np.arange(6) / 5
    _, fresh = nlp.states_at(w, np.repeat(np.arange(16), 6), np.tile(s, 16))
    for key in kept:
        assert np.array_equal(again[key], kept[key]), key
        assert np.array_equal(fresh[key], kept[key]), key


def test_the_banded_optimum_satisfies_licq_where_the_sampled_one_did_not():
    """Degeneracy at the optimum: active constraints (multiplier above 1e-8 of the largest, and
    every equality) against the rank of their Jacobian. With |alpha| checked at 8 points per
    interval hundreds of active rows are linearly dependent; the band has none at a loose limit."""
    import casadi as ca

    import foilopt.ocp.nlp as nlpmod
    from foilopt.ocp.solve import Optimizer

    deficiency = {}
    for linear in (False, True):
        nlpmod.LINEAR_ALPHA = linear
        try:
            p = foilopt.Problem.from_dict({**PAPER, "limits": {"heave_accel_ratio": 3.0}, "solver": {"intervals": 40}})
            opt = Optimizer(p, mesh_check=False)
            sol = opt.solve(settle=False)
        finally:
            nlpmod.LINEAR_ALPHA = True
        nlp, r = opt.main.nlp, sol.nlp_result
        jac = np.array(ca.Function("j", [nlp.w, nlp.p], [ca.jacobian(nlp.g, nlp.w)])(r.w, [0.0, nlp.regularization]))
        thr = 1e-8 * max(np.abs(r.lam_g).max(), np.abs(r.lam_x).max())
        rows = np.union1d(np.flatnonzero(np.abs(r.lam_g) > thr), np.flatnonzero(nlp.lbg == nlp.ubg))
        active = np.vstack([jac[rows], np.eye(nlp.n_w)[np.abs(r.lam_x) > thr]])
        deficiency[linear] = active.shape[0] - np.linalg.matrix_rank(active, tol=1e-9 * np.abs(active).max())
    assert deficiency[False] > 100 and deficiency[True] == 0, deficiency


def test_a_failed_warm_start_restarts_from_the_neighbours_primal(monkeypatch):
    """A warm start that stalls (here every primal-dual warm start is made to fail, as one did
    at 3,000 iterations on paper-st02-unsteady before ``[solver] warm_max_iter``) is followed not
    by a cold start from the baseline but by a restart from the same point without its
    multipliers: the neighbour's optimum is still the best start, only the warm barrier failed
    there."""
    from foilopt.ocp.ipopt import IpoptSolver, NLPResult
    from foilopt.ocp.solve import Optimizer

    problem = foilopt.Problem().replace(rescore=False, intervals=60, heave_accel_ratio=0.9)
    ref_opt = Optimizer(problem, mesh_check=False)
    first = ref_opt.solve(settle=False)
    tighter = first.limits.with_(heave_accel=0.97 * first.limits.heave_accel)
    ref = ref_opt.solve(tighter, warm=first, settle=False)
    assert ref.status == "optimal" and ref.warm_start == "neighbouring solution (primal and dual)"

    solve = IpoptSolver.solve

    def stalls(self, limits, w0, lam_x0=None, lam_g0=None, **kw):
        if lam_x0 is not None:
            return NLPResult(w0, lam_x0, lam_g0, math.nan, "Maximum_Iterations_Exceeded", False, 3000, 0.0)
        return solve(self, limits, w0, **kw)

    opt = Optimizer(problem, mesh_check=False)
    start = opt.solve(settle=False)
    monkeypatch.setattr(IpoptSolver, "solve", stalls)
    sol = opt.solve(tighter, warm=start, settle=False)
    assert sol.status == "optimal"
    assert sol.warm_start == "neighbouring solution (primal only)"
    stopped = "warm start failed (Maximum_Iterations_Exceeded; warm starts stop at warm_max_iter = 300); restart"
    assert any(n.startswith(stopped) for n in sol.notes)
    assert not any("cold start" in n for n in sol.notes)
    assert sol.ct == pytest.approx(ref.ct, rel=1e-8)
    assert sol.iterations > 3000  # the stalled attempt counts


def test_a_warm_start_stops_at_warm_max_iter_and_the_point_is_restarted():
    """``[solver] warm_max_iter`` caps Ipopt's warm starts, not its cold ones: the warm start to a
    tighter limit stops at the cap, and the restart without multipliers that follows it finds the
    optimum an uncapped warm start finds. Unset, the cap is 300 in the prescribed modes and
    ``max_iter`` in free mode (a long warm start found better optima there)."""
    from foilopt.ocp.ipopt import PRESCRIBED_WARM_MAX_ITER, warm_iteration_limit
    from foilopt.ocp.solve import Optimizer

    from .conftest import ROOT

    problem = foilopt.Problem().replace(rescore=False, intervals=60, heave_accel_ratio=0.9)
    free = foilopt.Problem.from_toml(ROOT / "problems" / "free-st04.toml")
    assert warm_iteration_limit(problem) == PRESCRIBED_WARM_MAX_ITER == 300
    assert warm_iteration_limit(free) == free.solver.max_iter
    assert warm_iteration_limit(free.replace(warm_max_iter=40)) == 40
    assert warm_iteration_limit(problem.replace(warm_max_iter=5000, max_iter=200)) == 200

    default = Optimizer(problem, mesh_check=False)  # capped at 300: this warm start needs far fewer
    first = default.solve(settle=False)
    tighter = first.limits.with_(heave_accel=0.97 * first.limits.heave_accel)
    ref = default.solve(tighter, warm=first, settle=False)
    assert ref.warm_start == "neighbouring solution (primal and dual)" and ref.iterations > 3

    capped = Optimizer(problem.replace(warm_max_iter=3), mesh_check=False)
    start = capped.solve(settle=False)
    mesh = start.meshes[60]
    r = mesh.result
    warm = capped.main.ipopt.solve(tighter, r.w, r.lam_x, r.lam_g, backoff=mesh.backoff)
    assert (warm.return_status, warm.iterations) == ("Maximum_Iterations_Exceeded", 3)
    sol = capped.solve(tighter, warm=start, settle=False)
    assert sol.status == "optimal" and sol.warm_start == "neighbouring solution (primal only)"
    stopped = "warm start failed (Maximum_Iterations_Exceeded; warm starts stop at warm_max_iter = 3); restart"
    assert any(n.startswith(stopped) for n in sol.notes)
    assert sol.iterations > 3 + 3  # the capped attempt, then an uncapped restart
    assert sol.ct == pytest.approx(ref.ct, rel=1e-8)


def test_warm_start_push_shortens_the_path_of_a_warm_start():
    """``[solver] warm_start_push`` reaches Ipopt's warm starts. From the optimum at one limit, the
    warm start to a limit 1% tighter violates its constraints by that step. Pushed 1e-3 inside its
    bounds instead of 1e-8 (the default), it takes fewer iterations (its first steps are not cut
    short by the fraction-to-boundary rule), and here it ends at the same optimum. The NLP is not
    convex: elsewhere the other path can end at another local optimum (``benchmarks/warm_push.py``
    counts them on the shipped fronts)."""
    from foilopt.ocp.solve import Optimizer

    problem = foilopt.Problem().replace(rescore=False, intervals=100, heave_accel_ratio=1.5)
    assert problem.solver.warm_start_push == 1e-8  # the default: the shipped results' path
    first = Optimizer(problem, mesh_check=False).solve(settle=False)
    # The limit binds (an interior point ends ~1e-8 inside its bounds; an inactive limit is far away).
    assert first.peak_heave_accel == pytest.approx(first.limits.heave_accel, rel=1e-6)
    mesh = first.meshes[100]
    r = mesh.result
    tighter = first.limits.with_(heave_accel=0.99 * first.limits.heave_accel)
    ends = {}
    for push in (1e-8, 1e-3):
        opt = Optimizer(problem.replace(warm_start_push=push), mesh_check=False)
        res = opt.main.ipopt.solve(tighter, r.w, r.lam_x, r.lam_g, backoff=mesh.backoff)
        assert res.success
        ends[push] = (opt.main.nlp.ct_cp(res.w)[0], res.iterations)
    (ct_default, it_default), (ct_push, it_push) = ends[1e-8], ends[1e-3]
    assert ct_push == pytest.approx(ct_default, rel=1e-8)
    assert it_push < 0.75 * it_default  # 11 against 21 with CasADi 3.8.2


def test_a_back_off_round_that_fails_warm_is_re_solved_without_multipliers(monkeypatch):
    """A back-off round re-solves warm from the converged cycle with its bounds tightened. Where that
    warm start fails (as one stopped at ``warm_max_iter`` does), the round is re-solved from the same
    cycle without multipliers: every caller gets the cycle, not the failed round (a cold start, a
    minimum-peak cycle and a sizing have no other fallback)."""
    from foilopt.ocp.ipopt import IpoptSolver, NLPResult
    from foilopt.ocp.nlp import CycleNLP
    from foilopt.ocp.solve import Optimizer, _solve_with_backoff, _trajectory_start

    problem = foilopt.Problem().replace(rescore=False, intervals=60, heave_accel_ratio=0.9)
    opt = Optimizer(problem, mesh_check=False)
    ref = opt.solve(settle=False)
    w0 = _trajectory_start(opt.main.nlp, foilopt.evaluate(problem, "harmonic").trajectory)

    band_excess, first = CycleNLP.band_excess, []

    def one_back_off(self, w, a_max, per_interval, states=None):  # the first check asks for one round
        state, alpha = band_excess(self, w, a_max, per_interval, states)
        if not first:
            first.append(True)
            return np.full_like(state, 1e-6), np.full_like(alpha, 1e-3)
        return state, alpha

    solve, calls = IpoptSolver.solve, []

    def warm_fails(self, limits, w0, lam_x0=None, lam_g0=None, **kw):
        calls.append(lam_x0 is not None)
        if lam_x0 is not None:
            return NLPResult(w0, lam_x0, lam_g0, math.nan, "Maximum_Iterations_Exceeded", False, 300, 0.0)
        return solve(self, limits, w0, **kw)

    monkeypatch.setattr(CycleNLP, "band_excess", one_back_off)
    monkeypatch.setattr(IpoptSolver, "solve", warm_fails)
    res, backoff = _solve_with_backoff(opt.main, ref.limits, w0, opt.floor)
    assert calls == [False, True, False]  # cold, the round warm (fails), the round without multipliers
    assert res.success and res.iterations > 300  # the failed round counts
    assert max(backoff["alpha_band"]) > 1e-6  # the round's tighter band was solved
    assert opt.main.nlp.ct_cp(res.w)[0] == pytest.approx(ref.ct, rel=1e-4)


@pytest.mark.parametrize("cold_converges", [True, False])
def test_the_penalty_check_restarts_without_multipliers_and_never_passes_unchecked(monkeypatch, cold_converges):
    """Where both warm re-solves without the anti-chattering penalty fail (as a capped warm start
    can), the check re-solves from the penalised optimum without its multipliers. Where that fails
    too, the penalty's effect is unknown: the point is not ``optimal``, and its message says why."""
    from foilopt.ocp.ipopt import IpoptSolver, NLPResult
    from foilopt.ocp.solve import Optimizer

    # a penalty heavy enough for its effect to be measured (1.9e-4; 3.6e-10 at the default 1e-6)
    problem = foilopt.Problem().replace(rescore=False, intervals=60, heave_accel_ratio=0.9, regularization=1e-3)
    ref = Optimizer(problem).solve(settle=False)
    assert ref.status == "optimal" and ref.regularization_change > 1e-5

    solve = IpoptSolver.solve
    unpenalised = []

    def fails_without_penalty(self, limits, w0, lam_x0=None, lam_g0=None, **kw):
        if kw.get("regularization") == 0.0:
            unpenalised.append(lam_x0 is not None)
            if lam_x0 is not None or not cold_converges:
                return NLPResult(w0, np.zeros(self.nlp.n_w), np.zeros(self.nlp.lbg.size), math.nan,
                                 "Maximum_Iterations_Exceeded", False, 300, 0.0)  # fmt: skip
        return solve(self, limits, w0, lam_x0, lam_g0, **kw)

    monkeypatch.setattr(IpoptSolver, "solve", fails_without_penalty)
    sol = Optimizer(problem).solve(settle=False)
    assert unpenalised == [True, True, False]  # from the optimum, plain warm, then without multipliers
    assert sol.ct == pytest.approx(ref.ct, rel=1e-12)
    if cold_converges:
        assert sol.status == "optimal"
        # the unpenalised optimum is not unique (the penalty is what removes chattering): the two figures
        # agree to 1.1e-6 of CT here, against the check's tolerance of 1e-3
        assert sol.regularization_change == pytest.approx(ref.regularization_change, rel=0.05)
    else:
        assert sol.status == "unconverged" and math.isnan(sol.regularization_change)
        assert sol.message == (
            "the penalty check failed: no re-solve without the anti-chattering penalty converged "
            "(Maximum_Iterations_Exceeded, Maximum_Iterations_Exceeded, Maximum_Iterations_Exceeded)"
        )
        assert [c.passed for c in sol.checks if c.name == "regularization"] == [False]


def test_a_penalty_change_found_by_a_restart_is_not_blamed_on_the_penalty_alone(monkeypatch):
    """A change above the tolerance that only the re-solve without multipliers measured may be the
    penalty's or another local optimum's (a cold barrier can leave the basin): the point is
    ``unconverged`` either way, and the message says which re-solve measured it and both readings.
    Measured with the warm re-solves it names the penalty (+1.43e-3 here, the tolerance 1e-3)."""
    from foilopt.ocp.ipopt import IpoptSolver, NLPResult
    from foilopt.ocp.solve import Optimizer

    problem = foilopt.Problem().replace(rescore=False, intervals=60, heave_accel_ratio=0.9, regularization=3e-2)
    ref = Optimizer(problem).solve(settle=False)
    assert ref.status == "unconverged" and ref.regularization_change > 1.2e-3
    assert ref.message == f"the anti-chattering penalty changes the objective by {ref.regularization_change:+.2e}"

    solve = IpoptSolver.solve

    def warm_fails_without_penalty(self, limits, w0, lam_x0=None, lam_g0=None, **kw):
        if kw.get("regularization") == 0.0 and lam_x0 is not None:
            return NLPResult(w0, np.zeros(self.nlp.n_w), np.zeros(self.nlp.lbg.size), math.nan,
                             "Maximum_Iterations_Exceeded", False, 300, 0.0)  # fmt: skip
        return solve(self, limits, w0, lam_x0, lam_g0, **kw)

    monkeypatch.setattr(IpoptSolver, "solve", warm_fails_without_penalty)
    sol = Optimizer(problem).solve(settle=False)
    assert sol.status == "unconverged"
    assert sol.regularization_change == pytest.approx(ref.regularization_change, rel=0.05)
    assert sol.message == (
        "the penalty check re-solved without multipliers (the warm re-solves: Maximum_Iterations_Exceeded, "
        f"Maximum_Iterations_Exceeded) and ends {sol.regularization_change:+.2e} from the penalised optimum: "
        "the penalty's effect, or another local optimum"
    )


def _scripted_penalty_check(monkeypatch, penalised: float, outcomes: dict, tol: float = 1e-3):
    """``_regularization_change`` with its re-solves scripted: ``outcomes`` maps ``from_optimum``,
    ``warm`` and ``cold`` to the objective each reaches (None: it fails)."""
    from types import SimpleNamespace

    import foilopt.ocp.solve as solve_module
    from foilopt.ocp.ipopt import NLPResult

    def scripted(tr, limits, w0, floor, lam=None, backoff=None, regularization=None, from_optimum=False, **kw):
        value = outcomes["cold" if lam is None else ("from_optimum" if from_optimum else "warm")]
        status = "Solve_Succeeded" if value is not None else "Maximum_Iterations_Exceeded"
        return NLPResult(np.array([value or 0.0]), None, None, 0.0, status, value is not None, 10, 0.0), {}

    monkeypatch.setattr(solve_module, "_solve_with_backoff", scripted)
    monkeypatch.setattr(solve_module, "objective_of", lambda nlp, w, objective: float(w[0]))
    tr = SimpleNamespace(nlp=SimpleNamespace(regularization=1e-6))
    mesh = SimpleNamespace(result=NLPResult(np.array([penalised]), None, None, 0.0, "Solve_Succeeded", True, 10, 0.0),
                           backoff={})  # fmt: skip
    return solve_module._regularization_change(tr, mesh, None, None, "ct", tol)


def test_the_penalty_check_measures_only_what_a_re_solve_in_the_same_basin_finds(monkeypatch):
    """The penalised optimum is open to the problem without the penalty, so a re-solve in its basin
    ends no lower. A warm re-solve's figure is taken as it is; one without multipliers (Ipopt's cold
    barrier may leave the basin) that ends lower than the penalised optimum by more than the
    tolerance measured another local optimum, not the penalty: NaN, and a note that says so. Lower
    means a lower objective, also where CT is negative (where the relative change has the other sign)."""
    ok = {"from_optimum": 1.0002, "warm": None, "cold": None}
    assert _scripted_penalty_check(monkeypatch, 1.0, ok) == (pytest.approx(2e-4), "")
    warm_failed = {"from_optimum": None, "warm": None}
    change, note = _scripted_penalty_check(monkeypatch, 1.0, {**warm_failed, "cold": 1.0001})
    assert change == pytest.approx(1e-4)
    assert note == ("the penalty check re-solved without multipliers (the warm re-solves: Maximum_Iterations_Exceeded, "
                    "Maximum_Iterations_Exceeded)")  # fmt: skip
    change, note = _scripted_penalty_check(monkeypatch, 1.0, {**warm_failed, "cold": 0.998})
    assert math.isnan(change) and note.endswith("and found another local optimum (ct 1 -> 0.998)")
    assert math.isfinite(_scripted_penalty_check(monkeypatch, 1.0, {**warm_failed, "cold": 0.9995})[0])  # within tol
    change, _ = _scripted_penalty_check(monkeypatch, -0.1, {**warm_failed, "cold": -0.0999})  # higher: same basin
    assert change == pytest.approx(-1e-3)
    assert math.isnan(_scripted_penalty_check(monkeypatch, -0.1, {**warm_failed, "cold": -0.1002})[0])  # lower


def test_the_penalty_check_from_the_optimum_finds_what_a_plain_warm_start_finds():
    """The check without the anti-chattering penalty re-solves from the penalised optimum with a
    barrier starting at 1e-9 (``from_optimum``). A plain warm start (1e-5) from the same point
    reaches the same unpenalised optimum, in more iterations: the shortcut changes the cost of the
    check, not its figure."""
    from foilopt.ocp.solve import Optimizer, _solve_with_backoff

    opt = Optimizer(foilopt.Problem.from_dict(PAPER), mesh_check=False)
    sol = opt.solve(rescore=False, settle=False)
    tr, r = opt.main, sol.nlp_result
    start = (tr, sol.limits, r.w, opt.floor, (r.lam_x, r.lam_g), {})
    fast, _ = _solve_with_backoff(*start, regularization=0.0, from_optimum=True)
    plain, _ = _solve_with_backoff(*start, regularization=0.0)
    assert fast.success and plain.success
    ct_fast, ct_plain = tr.nlp.ct_cp(fast.w)[0], tr.nlp.ct_cp(plain.w)[0]
    assert abs(ct_fast / ct_plain - 1) < 1e-8
    assert fast.iterations < plain.iterations


def test_a_back_off_moves_between_meshes_by_the_square_of_the_spacing():
    from foilopt.ocp.solve import _rescaled_backoff

    per_interval = {"alpha": [0.32, 0.16], "heave_rate": 0.08}
    fine = _rescaled_backoff(per_interval, 2)  # each interval in two halves: half the spacing
    assert fine["alpha"] == pytest.approx([0.08, 0.08, 0.04, 0.04]) and fine["heave_rate"] == pytest.approx(0.02)
    coarse = _rescaled_backoff({"alpha": [0.01, 0.02, 0.0, 0.005]}, 0.5)  # the larger of each pair, x4
    assert coarse["alpha"] == pytest.approx([0.08, 0.02])
    back = _rescaled_backoff(fine, 0.5)
    assert back["alpha"] == pytest.approx(per_interval["alpha"]) and back["heave_rate"] == pytest.approx(0.08)


def test_a_solutions_repr_is_its_verdict_and_headline_figures_not_the_whole_record():
    # the dataclass's own repr echoed the problem and every check: 5.5 kB in a notebook cell
    from foilopt.model.limits import Limits
    from foilopt.ocp.solution import Solution

    problem = foilopt.Problem()
    failed = Solution(status="infeasible", message="no cycle meets heave_accel = 0.1 m/s^2", problem=problem,
                      limits=Limits())  # fmt: skip
    text = repr(failed)
    assert "infeasible" in text and "no cycle meets heave_accel = 0.1 m/s^2" in text
    assert "CT" not in text  # an infeasible solve reports no figures
    solved = Solution(status="unverified", message="not verified: ...", problem=problem, limits=Limits(),
                      ct=1.1028512, gain=0.1759, baseline_profile="modified", baseline_beta=0.6366,
                      baseline_scale=1.0, peak_heave_accel=3.0321, intervals=200)  # fmt: skip
    text = repr(solved)
    assert len(text) < 800 and "'alpha_max_deg'" not in text  # no echo of the problem's keys
    assert "CT 1.10285" in text and "+17.59%" in text and "modified(0.6366)" in text
    assert "3.032 m/s^2" in text and "N = 200" in text and "mesh not checked" in text
    drag = Solution(status="unverified", message="...", problem=problem, limits=Limits(), ct=-0.1, intervals=100)
    assert "nan%" not in repr(drag) and "no admissible baseline to gain over" in repr(drag)
    dragging = dataclasses.replace(drag, baseline_profile="modified", baseline_beta=0.1, baseline_scale=1.0)
    assert "no gain over modified(0.1) (its objective is not positive)" in repr(dragging)


def test_a_limit_given_to_optimize_that_replaces_the_files_other_form_is_said():
    """optimize(p, heave_accel=5.0) on a file with heave_accel_ratio = 0.9 (3.03 m/s^2) loosened the
    file's limit without a word (a cold user); it still replaces it, as documented, and says so."""
    p = foilopt.Problem().replace(intervals=30, rescore=False, heave_accel_ratio=0.9)
    s = foilopt.optimize(p, heave_accel=5.0, mesh_check=False)
    h0 = p.motion.heave_amplitude * p.foil.chord
    peak = 0.9 * h0 * (2 * math.pi * p.motion.strouhal * p.flow.speed / (2 * h0)) ** 2  # 0.9 h0 omega^2
    assert s.limits.heave_accel == 5.0
    assert (
        f"heave_accel = 5.0 (given to optimize) replaces the problem's heave_accel_ratio = 0.9 ({peak:.6g} m/s^2)"
        in s.notes
    )
    quiet = foilopt.optimize(p, heave_accel_ratio=0.5, mesh_check=False)  # the same form: no note
    assert not any("replaces" in n for n in quiet.notes)
    gone = foilopt.optimize(p, heave_accel=None, mesh_check=False)  # None removes the limit in either form: said
    assert math.isinf(gone.limits.heave_accel)
    assert (
        f"heave_accel = None (given to optimize) removes the problem's heave_accel_ratio = 0.9 ({peak:.6g} m/s^2)"
        in gone.notes
    )


def test_an_optimum_far_from_the_nominal_strouhal_number_says_so():
    """A vehicle engineer asked for St 0.35 under 2.5 m/s^2 and got a cycle at St 0.214, said only
    by ``achieved_strouhal``: the notes now say it, with the stroke the optimiser chose."""
    from foilopt.ocp.solve import STROUHAL_NOTE

    p = foilopt.Problem.from_dict({"flow": {"speed": 0.5}, "foil": {"chord": 0.08, "span": 0.3},
                                   "motion": {"strouhal": 0.35}, "limits": {"heave_accel": 2.5},
                                   "solver": {"intervals": 40}, "panel": {"rescore": False}})  # fmt: skip
    for limits, far in (({"heave_accel": 2.5}, True), ({"heave_accel": None, "heave_accel_ratio": 1.2}, False)):
        s = foilopt.optimize(p.replace(**limits), mesh_check=False)
        # St = 2 f A / U with A half the cycle's own stroke and f = 0.35 U / (2 h0): a reading of the samples
        amplitude = (s.trajectory.h.max() - s.trajectory.h.min()) / 2
        achieved = 2 * (0.35 * 0.5 / (2 * 0.75 * 0.08)) * amplitude / 0.5
        assert s.achieved_strouhal == pytest.approx(achieved, rel=1e-3)
        said = [n for n in s.notes if n.startswith("the optimum's heave stroke gives St")]
        assert bool(said) == far == (abs(achieved / 0.35 - 1) > STROUHAL_NOTE), (achieved, said)
        if far:
            assert f"St {achieved:.3g}, not the nominal 0.35" in said[0] and f"{amplitude / 0.08:.3g} c" in said[0]
