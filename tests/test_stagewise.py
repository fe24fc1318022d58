"""A second transcription of the paper case, written stage by stage for a structure-exploiting
solver (``benchmarks/fatrop_stagewise.py``): its optimum, by fatrop and by Ipopt, against
foilopt's own NLP. The two share the force model, the reference motion and the collocation
points; the states, the band checks, the regularization, the periodicity (by augmented states)
and the zero-mean row are written independently, so agreement of CT and of the trajectory
checks foilopt's transcription, and the stage counts check that fatrop sees the Riccati
structure the augmentation is for."""

import sys

import casadi as ca
import numpy as np
import pytest

import foilopt
from foilopt.ocp.solve import Optimizer

from .conftest import ROOT

sys.path.insert(0, str(ROOT / "benchmarks"))
import fatrop_stagewise as sw  # noqa: E402

pytestmark = pytest.mark.skipif(not ca.has_nlpsol("fatrop"), reason="this CasADi has no fatrop")


@pytest.fixture(scope="module")
def case():
    problem = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04.toml").replace(rescore=False)
    opt = Optimizer(problem, mesh_check=False)
    sol = opt.solve()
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


@pytest.mark.parametrize("forces", ["quasi-steady", "unsteady"])
def test_fatrop_solves_foilopts_own_nlp(forces):
    """foilopt's own NLP rewritten in stage form (``benchmarks/fatrop_foilopt.py``: the wrap-round,
    the mean and the control-jump penalty carried by augmented states) and solved by fatrop, a
    second solver with another linear algebra: Ipopt's optimum, and the limits hold."""
    import fatrop_foilopt as ff

    problem = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04.toml").replace(rescore=False, forces=forces)
    opt = Optimizer(problem, mesh_check=False)
    sol = opt.solve()
    assert sol.status == "optimal"
    nlp = opt.main.nlp
    sf = ff.StageForm(nlp)
    S = sf.solver(1e-9)
    # from the optimum of a 5% looser limit, so fatrop has to move the active set
    start = opt.solve(sol.limits.with_(heave_accel=1.05 * sol.limits.heave_accel)).meshes[nlp.N].result.w
    w, ok, _, _ = ff.fatrop_solve(sf, S, sol.limits, sol.meshes[nlp.N].backoff, start)
    assert ok
    n_own = nlp.nx + nlp.n_lag
    assert set(S.stats()["nx"]) == {2 * n_own + 3}  # own states, their carried copy, mean, previous and first control
    assert nlp.ct_cp(w)[0] == pytest.approx(sol.ct, rel=1e-6)
    ref = sol.meshes[nlp.N].result.w
    np.testing.assert_allclose(w[nlp.x_index], ref[nlp.x_index], atol=1e-4)
    peak = np.abs(w[nlp.u_index]).max() * nlp.scales["heave"][2]
    assert peak <= sol.limits.heave_accel * (1 + 1e-7)
