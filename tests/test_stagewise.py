"""Two independent looks at foilopt's NLP through a structure-exploiting solver, fatrop:

- a second transcription of the paper case, written stage by stage (``benchmarks/
  fatrop_stagewise.py``): its optimum, by fatrop and by Ipopt, against foilopt's. The two share
  the force model, the reference motion and the collocation points; the states, the band checks,
  the regularization, the periodicity (by augmented states) and the zero-mean row are written
  independently, so agreement of CT and of the trajectory checks foilopt's transcription;
- foilopt's own NLP rewritten in stage form (:mod:`foilopt.ocp.stageform`): the same
  objective and rows at every point, and fatrop's optimum is Ipopt's (a second solver).

The stage counts check that fatrop sees the Riccati structure the augmentation is for."""

import sys

import casadi as ca
import numpy as np
import pytest

import foilopt
from foilopt.ocp.solve import Optimizer
from foilopt.ocp.stageform import StageForm

from .conftest import ROOT

sys.path.insert(0, str(ROOT / "benchmarks"))
import fatrop_stagewise as sw  # noqa: E402

pytestmark = pytest.mark.skipif(not ca.has_nlpsol("fatrop"), reason="this CasADi has no fatrop")


@pytest.fixture(scope="module")
def case():
    problem = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04.toml").replace(rescore=False)
    opt = Optimizer(problem, mesh_check=False)
    sol = opt.solve(settle=False)
    assert sol.status == "optimal"
    return problem, sol, opt.main.nlp, sw.stagewise_nlp(problem, problem.solver.intervals)


def _solve(stage, name, limit):
    """CT, success, the solver's stats and the stage-wise solution at one heave-acceleration limit."""
    S = sw.solver(stage, name, 1e-9)
    lbx, ubx = stage["lbx"].copy(), stage["ubx"].copy()
    lbx[stage["accel"]], ubx[stage["accel"]] = -limit / stage["accel_scale"], limit / stage["accel_scale"]
    x = np.asarray(S(x0=stage["x0"], lbx=lbx, ubx=ubx, lbg=stage["lbg"], ubg=stage["ubg"])["x"]).ravel()
    return float(stage["ct"](x)), bool(S.stats()["success"]), S.stats(), x


def test_fatrop_sees_one_stage_per_interval(case):
    problem, sol, _, stage = case
    _, ok, stats, _ = _solve(stage, "fatrop", sol.limits.heave_accel)
    n = problem.solver.intervals
    assert ok
    # The wrap-round and the mean are carried by states: N + 1 stages of 5 states, 1 control each.
    assert stats["N"] == n
    assert list(stats["nx"]) == [5] * (n + 1)
    assert list(stats["nu"]) == [1] * n + [0]


def test_second_transcription_matches_foilopt(case):
    """Both solvers on the stage-wise NLP, and foilopt's NLP, at the file's limit (0.9 x the
    harmonic peak): the same optimum. The stage-wise band is checked at four points per interval
    where foilopt's holds exactly between nodes, so its CT may be higher (by 1.2e-6 here)."""
    problem, sol, nlp, stage = case
    ct_fatrop, ok_f, _, x = _solve(stage, "fatrop", sol.limits.heave_accel)
    ct_ipopt, ok_i, _, _ = _solve(stage, "ipopt", sol.limits.heave_accel)
    assert ok_f and ok_i
    assert ct_fatrop == pytest.approx(ct_ipopt, rel=1e-6)
    assert ct_fatrop == pytest.approx(sol.ct, rel=5e-6)
    assert ct_fatrop >= sol.ct * (1 - 1e-6)  # the looser band cannot lose thrust
    # The trajectory too: CT does not see the level of h, so the zero-mean row and the heave's
    # parabola are checked by h itself (scaled by h0; both NLPs scale alike), and hdot.
    w = sol.meshes[problem.solver.intervals].result.w
    starts = 6 * np.arange(problem.solver.intervals)  # x_k = (h, hdot, h_0, hdot_0, m), then a_k
    np.testing.assert_allclose(x[starts], w[nlp.x_index[0]], atol=1e-5)
    np.testing.assert_allclose(x[starts + 1], w[nlp.x_index[1]], atol=1e-4)


@pytest.fixture(scope="module", params=["quasi-steady", "unsteady"])
def own(request):
    """foilopt's optimum of the paper case by Ipopt, its NLP, and that NLP in stage form."""
    problem = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04.toml")
    problem = problem.replace(rescore=False, forces=request.param)
    opt = Optimizer(problem, mesh_check=False)
    sol = opt.solve(settle=False)
    assert sol.status == "optimal"
    return opt, sol, opt.main.nlp, StageForm(opt.main.nlp)


def test_stage_form_is_the_same_nlp(own):
    """At any point (not only feasible ones: a random w) the objective is the NLP's, with the
    control-jump penalty at full weight so that it counts; at the optimum every stage-form row
    holds exactly, and the map back to w is the identity."""
    _, sol, nlp, sf = own
    rng = np.random.default_rng(1)
    w = rng.normal(size=nlp.n_w)
    f_nlp = ca.Function("f", [nlp.w, nlp.p], [nlp.f])
    f_stage = ca.Function("f", [sf.x, sf.p], [sf.f])
    assert float(f_stage(sf.to_stage(w), [0.0, 1.0])) == pytest.approx(float(f_nlp(w, [0.0, 1.0])), rel=1e-12)
    w_opt = sol.meshes[nlp.N].result.w
    np.testing.assert_array_equal(sf.to_w(sf.to_stage(w_opt)), w_opt)
    backoff = sol.meshes[nlp.N].backoff
    lbg_w, ubg_w, eta = nlp.constraint_bounds(sol.limits, None, backoff)
    _, _, lbg, ubg = sf.bounds(*nlp.bounds(sol.limits, backoff), lbg_w, ubg_w)
    g = np.array(ca.Function("g", [sf.x, sf.p], [sf.g])(sf.to_stage(w_opt), [eta, nlp.regularization])).ravel()
    assert np.all(g >= lbg - 1e-12) and np.all(g <= ubg + 1e-12)


def test_fatrop_solves_foilopts_own_nlp(own):
    """fatrop on the stage form (the wrap-round, the mean and the control-jump penalty carried by
    augmented states), started from the optimum of a 5% looser limit so that it has to move the
    active set: Ipopt's optimum, and every row and bound of the NLP holds (to fatrop's bound
    relaxation, about 1e-8)."""
    import fatrop_foilopt as ff

    opt, sol, nlp, sf = own
    S = sf.solver(1e-9)
    start = opt.solve(sol.limits.with_(heave_accel=1.05 * sol.limits.heave_accel), settle=False).meshes[nlp.N].result.w
    backoff = sol.meshes[nlp.N].backoff
    w, ok, _, _ = ff.fatrop_solve(sf, S, sol.limits, backoff, start)
    assert ok
    n_own = nlp.nx + nlp.n_lag  # one control and the mean row here: + 3 (mean, previous and first control)
    assert set(S.stats()["nx"]) == {2 * n_own + 3}
    assert nlp.ct_cp(w)[0] == pytest.approx(sol.ct, rel=1e-6)
    np.testing.assert_allclose(w[nlp.x_index], sol.meshes[nlp.N].result.w[nlp.x_index], atol=1e-4)
    lbx, ubx = nlp.bounds(sol.limits, backoff)
    lbg, ubg, eta = nlp.constraint_bounds(sol.limits, None, backoff)
    g = np.array(nlp._g_fn(w, [eta, nlp.regularization])).ravel()
    assert np.all(w >= lbx - 2e-8) and np.all(w <= ubx + 2e-8)
    assert np.all(g >= lbg - 2e-8) and np.all(g <= ubg + 2e-8)
