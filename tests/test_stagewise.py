"""A second transcription of the paper case, written stage by stage for a structure-exploiting
solver (``benchmarks/fatrop_stagewise.py``): its optimum, by fatrop and by Ipopt, against
foilopt's own NLP. The two NLPs share the force model and nothing else (states, band checks,
regularization, periodicity by augmented states), so agreement checks foilopt's transcription,
and the stage counts check that fatrop sees the Riccati structure the augmentation is for."""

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
    sol = Optimizer(problem, mesh_check=False).solve()
    assert sol.status == "optimal"
    return problem, sol, sw.stagewise_nlp(problem, problem.solver.intervals)


def _solve(stage, name, limit):
    return sw.chain(stage, sw.solver(stage, name, 1e-9), [limit])[0]


def test_fatrop_sees_one_stage_per_interval(case):
    problem, sol, stage = case
    S = sw.solver(stage, "fatrop", 1e-9)
    ct, ok, _, _ = sw.chain(stage, S, [sol.limits.heave_accel])[0]
    stats = S.stats()
    n = problem.solver.intervals
    assert ok
    # The wrap-round and the mean are carried by states: N + 1 stages of 5 states, 1 control each.
    assert stats["N"] == n
    assert list(stats["nx"]) == [5] * (n + 1)
    assert list(stats["nu"]) == [1] * n + [0]


def test_second_transcription_matches_foilopt(case):
    """Both solvers on the stage-wise NLP, and foilopt's NLP, at the file's limit (0.9 x the
    harmonic peak): the same optimum. The stage-wise band is checked at four points per interval
    where foilopt's holds exactly between nodes, so its CT may be higher, by about 1e-6."""
    _, sol, stage = case
    ct_fatrop, ok_f, _, _ = _solve(stage, "fatrop", sol.limits.heave_accel)
    ct_ipopt, ok_i, _, _ = _solve(stage, "ipopt", sol.limits.heave_accel)
    assert ok_f and ok_i
    assert ct_fatrop == pytest.approx(ct_ipopt, rel=1e-6)
    assert ct_fatrop == pytest.approx(sol.ct, rel=2e-5)
    assert ct_fatrop >= sol.ct * (1 - 1e-6)  # the looser band cannot lose thrust


def test_stagewise_limit_binds_and_holds(case):
    """The stage-wise optimum's accelerations meet the limit and touch it (the front's premise)."""
    _, sol, stage = case
    limit = sol.limits.heave_accel
    S = sw.solver(stage, "fatrop", 1e-9)
    lbx, ubx = stage["lbx"].copy(), stage["ubx"].copy()
    lbx[stage["accel"]], ubx[stage["accel"]] = -limit / stage["accel_scale"], limit / stage["accel_scale"]
    x = np.asarray(S(x0=stage["x0"], lbx=lbx, ubx=ubx, lbg=stage["lbg"], ubg=stage["ubg"])["x"]).ravel()
    peak = np.abs(x[stage["accel"]]).max() * stage["accel_scale"]
    assert peak <= limit * (1 + 1e-8)
    assert peak >= limit * (1 - 1e-6)
