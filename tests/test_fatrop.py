"""``[solver] nlp_solver = "fatrop"``: fatrop on the NLP in stage form, its multipliers mapped
back to the NLP, an Ipopt polish, Ipopt alone where fatrop fails (:mod:`foilopt.ocp.fatrop`).
Ipopt on the NLP itself is the independent reference throughout."""

import casadi as ca
import numpy as np
import pytest

import foilopt
from foilopt.io.schema import ProblemError
from foilopt.model.evaluate import reference_of
from foilopt.model.preconditions import check_problem
from foilopt.ocp.fatrop import FatropSolver, nlp_multipliers
from foilopt.ocp.solve import Optimizer
from foilopt.ocp.stageform import StageForm
from foilopt.studies.pareto import pareto

from .conftest import ROOT

pytestmark = pytest.mark.skipif(not ca.has_nlpsol("fatrop"), reason="this CasADi has no fatrop")


def _paper(**changes) -> foilopt.Problem:
    return foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04.toml").replace(rescore=False, **changes)


@pytest.fixture(scope="module", params=["quasi-steady", "unsteady"])
def both(request):
    """The paper case solved cold and then warm at a 1% tighter limit, by Ipopt and by the
    fatrop path, each in its own Optimizer."""
    out = {}
    for name in ("ipopt", "fatrop"):
        opt = Optimizer(_paper(forces=request.param, nlp_solver=name), mesh_check=False)
        cold = opt.solve(settle=False)
        warm = opt.solve(opt.limits.with_(heave_accel=0.99 * opt.limits.heave_accel), warm=cold, settle=False)
        out[name] = (cold, warm)
    return out


def test_fatrop_path_finds_ipopts_optimum(both):
    """Cold (fatrop's default barrier) and warm (a small one, from the neighbour): the same CT
    and slope as Ipopt's, the point made by fatrop and polished, and the acceleration limit held
    exactly (fatrop alone relaxes bounds by ~1e-8; the polish must not)."""
    for i in range(2):
        ref, sol = both["ipopt"][i], both["fatrop"][i]
        assert ref.status == sol.status == "optimal"
        assert ref.solver == "ipopt"
        assert sol.solver == "fatrop+ipopt"
        assert sol.ct == pytest.approx(ref.ct, rel=1e-8)
        assert sol.sensitivity["heave_accel"] == pytest.approx(ref.sensitivity["heave_accel"], rel=1e-5)
        assert sol.peak_heave_accel <= sol.limits.heave_accel * (1 + 1e-12)
        assert sol.peak_heave_accel == pytest.approx(sol.limits.heave_accel, rel=1e-7)  # the limit is active


def test_mapped_multipliers_are_ipopts():
    """fatrop on the stage form from a 2% looser limit's optimum; its multipliers mapped to the
    NLP (the rewritten continuity, lag and mean rows solved for) against Ipopt's own at the same
    limit: stationarity holds to round-off and the multipliers agree (an unmapped row, or one
    of the wrong sign, would be off by its own size)."""
    problem = _paper(forces="unsteady")
    opt = Optimizer(problem, mesh_check=False)
    nlp = opt.main.nlp
    sol = opt.solve(settle=False)
    ref = sol.meshes[nlp.N].result
    start = opt.solve(sol.limits.with_(heave_accel=1.02 * sol.limits.heave_accel), settle=False).meshes[nlp.N].result.w
    sf = StageForm(nlp)
    S = sf.solver(1e-8)
    backoff = sol.meshes[nlp.N].backoff
    lbg_w, ubg_w, eta = nlp.constraint_bounds(sol.limits, None, backoff)
    lbx, ubx, lbg, ubg = sf.bounds(*nlp.bounds(sol.limits, backoff), lbg_w, ubg_w)
    p = [eta, nlp.regularization]
    out = S(x0=sf.to_stage(start), lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg, p=p)
    assert S.stats()["success"]
    derivatives = opt.main.ipopt.derivatives()
    lam_x, lam_g, residual = nlp_multipliers(nlp, sf, derivatives, sf.to_w(out["x"]), p, out["lam_x"], out["lam_g"])
    assert residual < 1e-8  # fatrop's own tolerance
    scale = max(np.abs(ref.lam_g).max(), np.abs(ref.lam_x).max())
    np.testing.assert_allclose(lam_g, ref.lam_g, atol=1e-4 * scale)
    np.testing.assert_allclose(lam_x, ref.lam_x, atol=1e-4 * scale)
    rewritten = np.setdiff1d(np.arange(nlp.lbg.size), sf.row_of[sf.row_of >= 0])
    assert np.abs(ref.lam_g[rewritten]).max() > 1e-2 * scale  # the solved-for rows carry weight


def test_fatrop_failure_falls_back_to_ipopt(monkeypatch):
    """Where fatrop (or its polish) fails, Ipopt solves from the original start, and the point
    says so."""
    ref = Optimizer(_paper(), mesh_check=False).solve(settle=False)
    monkeypatch.setattr(FatropSolver, "_fatrop", lambda self, *args: (None, "MaxIter", 7, 0.0))
    sol = Optimizer(_paper(nlp_solver="fatrop"), mesh_check=False).solve(settle=False)
    assert sol.status == "optimal"
    assert sol.solver == "ipopt (fatrop: MaxIter)"
    assert sol.ct == pytest.approx(ref.ct, rel=1e-12)
    assert sol.iterations == ref.iterations + 7  # fatrop's iterations count too


def test_front_says_which_solver_made_each_point():
    problem = _paper()
    ref = reference_of(problem)
    limits = [0.9 * ref.h0 * ref.omega**2 * r for r in (1.0, 0.99, 0.98)]
    ipopt = pareto(problem, limits=limits, mesh_check=False)
    fatrop = pareto(problem.replace(nlp_solver="fatrop"), limits=limits, mesh_check=False)
    assert list(ipopt.solver) == ["ipopt"] * 3
    assert list(fatrop.solver) == ["fatrop+ipopt"] * 3
    np.testing.assert_allclose(fatrop.ct, ipopt.ct, rtol=1e-8)


@pytest.mark.parametrize("changes", [{"min_efficiency": 0.3}, {"maximize": "efficiency", "min_ct": 0.1}])
def test_fatrop_refuses_goals_with_a_floor(changes):
    with pytest.raises(ProblemError, match=r"\[solver\] nlp_solver = 'fatrop': expected \"ipopt\""):
        check_problem(_paper(nlp_solver="fatrop", **changes))


def _spy_polish(monkeypatch, fail_polish: bool = False) -> list:
    """Record every Ipopt call made from inside the fatrop path (the polish, and any fallback);
    with ``fail_polish`` the first of them, the polish, reports a failure."""
    import foilopt.ocp.fatrop as fatrop_module

    calls = []
    solve = fatrop_module.IpoptSolver.solve

    def spy(self, limits, w0, lam_x0=None, lam_g0=None, **kw):
        res = solve(self, limits, w0, lam_x0, lam_g0, **kw)
        if fail_polish and not calls:
            res.success, res.return_status = False, "Maximum_Iterations_Exceeded"
        calls.append((lam_x0 is not None, res.iterations, res.success))
        return res

    monkeypatch.setattr(fatrop_module.IpoptSolver, "solve", spy)
    return calls


def test_the_polish_starts_from_fatrops_multipliers(monkeypatch):
    """The polish gets the mapped multipliers and so takes a few iterations at most: from the
    primal alone it took about 20 (measured), which would undo what fatrop saved."""
    opt = Optimizer(_paper(nlp_solver="fatrop"), mesh_check=False)
    first = opt.solve(settle=False)
    calls = _spy_polish(monkeypatch)
    sol = opt.solve(opt.limits.with_(heave_accel=0.99 * opt.limits.heave_accel), warm=first, settle=False)
    assert sol.status == "optimal" and sol.solver == "fatrop+ipopt"
    assert len(calls) == 1  # the polish, and no back-off round or fallback
    warm, iterations, ok = calls[0]
    assert warm and ok
    assert iterations <= 3


def test_a_failed_polish_falls_back_to_ipopt_from_the_start(monkeypatch):
    ref_opt = Optimizer(_paper(), mesh_check=False)
    ref = ref_opt.solve(settle=False)
    opt = Optimizer(_paper(nlp_solver="fatrop"), mesh_check=False)
    calls = _spy_polish(monkeypatch, fail_polish=True)
    sol = opt.solve(settle=False)
    assert sol.status == "optimal"
    assert sol.solver == "ipopt (fatrop: polish Maximum_Iterations_Exceeded)"
    assert [c[0] for c in calls[:2]] == [True, False]  # the polish (warm), then Ipopt cold from the start
    assert sol.ct == pytest.approx(ref.ct, rel=1e-10)
