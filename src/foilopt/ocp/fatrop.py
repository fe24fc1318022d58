"""fatrop for one :class:`CycleNLP` (``[solver] nlp_solver = "fatrop"``): CasADi's
interior-point solver with a Riccati linear solver, on the NLP in stage form
(:mod:`foilopt.ocp.stageform`), then one Ipopt polish on the NLP itself.

Why the polish: fatrop relaxes the bounds by about 1e-8 (the acceleration limits must hold
exactly: Ipopt runs with ``bound_relax_factor`` 0), it reports multipliers of the stage form,
not of the NLP, and an ``optimal`` status should mean one thing whichever solver moved the
active set. So fatrop's point and multipliers are mapped back to the NLP
(:func:`nlp_multipliers`) and Ipopt, warm-started from them, finishes: one iteration at a
typical point (measured by ``benchmarks/fatrop_foilopt.py``). The result says which solver
produced it (:attr:`NLPResult.solver`): ``fatrop+ipopt``, or ``ipopt (fatrop: <why>)`` where
fatrop or its polish failed and Ipopt solved from the original start instead (the fallback).
"""

from __future__ import annotations

import math
import time
from typing import Any

import casadi as ca
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spl

from foilopt import interrupt
from foilopt.model.limits import Limits
from foilopt.ocp.ipopt import IpoptSolver, NLPResult, bounds_cross, error_cause
from foilopt.ocp.nlp import CycleNLP
from foilopt.ocp.stageform import StageForm, handles

#: fatrop stops here; the Ipopt polish takes the point to ``[solver] tol`` (fatrop alone reached
#: 1e-9 at 9 of 10 unsteady points, 1e-8 at all of them).
FATROP_TOL = 1e-8
#: fatrop's iteration limit (it takes 15-60 on the shipped cases): past it, Ipopt takes over.
FATROP_MAX_ITER = 500
#: fatrop's initial barrier parameter from a neighbour's optimum, and from any other start: from a
#: beta baseline the small one found a worse local optimum of paper-st04 (CT 7.7e-4 lower at
#: 3x the harmonic peak), fatrop's default found Ipopt's.
WARM_MU, COLD_MU = 1e-5, 0.1
#: Largest stationarity residual of the mapped multipliers, relative to the objective gradient,
#: at which they are handed to the polish (above it the polish starts from the primal alone).
RECOVERY_TOL = 1e-6


def uses_fatrop(nlp: CycleNLP) -> bool:
    """Whether ``nlp`` is solved by fatrop first: per ``[solver] nlp_solver``, on NLPs the stage
    form handles (thrust goals without a floor or correction term)."""
    return nlp.problem.solver.nlp_solver == "fatrop" and handles(nlp) and ca.has_nlpsol("fatrop")


def nlp_multipliers(
    nlp: CycleNLP,
    sf: StageForm,
    derivatives: tuple[ca.Function, ca.Function],
    w: np.ndarray,
    p: list[float],
    lam_x_stage,
    lam_g_stage,
) -> tuple[np.ndarray, np.ndarray, float]:
    """The NLP's multipliers at ``w`` from the stage form's.

    The bound multipliers and those of every row the stage form keeps carry over: with its extra
    states at the values the NLP's point forces on them, the stage form's objective is the NLP's,
    and a kept row that reads the interval's end instead of the next start differs from the NLP's
    row only by terms that vanish where continuity holds, so its gradient differs by continuity
    rows' gradients, which their multipliers absorb. Those rows the stage form rewrote (the
    continuity, lag-continuity and zero-mean rows) are solved for from stationarity,
    ``grad f + J^T lam_g + lam_x = 0`` (CasADi's signs), in least squares. Returns ``lam_x``, ``lam_g`` and the
    stationarity residual (inf-norm, relative to that of ``grad f``). ``derivatives``: the NLP's
    gradient and Jacobian functions, :meth:`IpoptSolver.derivatives`.
    """
    lam_x = np.asarray(lam_x_stage).ravel()[sf.w_pos]
    lam_s = np.asarray(lam_g_stage).ravel()
    own = sf.row_of >= 0
    lam_g = np.zeros(nlp.lbg.size)
    lam_g[sf.row_of[own]] = lam_s[own]
    rewritten = np.setdiff1d(np.arange(nlp.lbg.size), sf.row_of[own])
    grad_fn, jac_fn = derivatives
    grad_f = np.asarray(grad_fn(w, p)[1]).ravel()
    jac = jac_fn(w, p)[1]
    colind, row = jac.sparsity().get_ccs()  # CasADi's own compressed columns (no dense copy)
    jac = sp.csc_matrix((np.asarray(jac.nonzeros()), np.asarray(row), np.asarray(colind)), shape=jac.shape)
    rest = grad_f + jac.T @ lam_g + lam_x
    Jr = jac[rewritten, :].tocsc()
    # Normal equations (Jr Jr^T is small and sparse). Jr has full row rank here (smallest singular
    # value 0.06 quasi-steady, 0.003 unsteady, on paper-st04); were it singular, the residual is
    # not finite or large and the polish starts from the primal alone.
    lam_g[rewritten] = spl.spsolve((Jr @ Jr.T).tocsc(), -(Jr @ rest))
    residual = np.linalg.norm(grad_f + jac.T @ lam_g + lam_x, np.inf) / max(1.0, np.linalg.norm(grad_f, np.inf))
    return lam_x, lam_g, float(residual)


class FatropSolver:
    """fatrop on the stage form of one NLP, polished by that NLP's Ipopt; Ipopt alone where
    fatrop fails. Same call as :meth:`IpoptSolver.solve`.

    Parameters
    ----------
    nlp : CycleNLP
        The transcribed cycle (a thrust goal without a floor or correction term).
    ipopt : IpoptSolver
        Its Ipopt: the polish and the fallback.
    """

    def __init__(self, nlp: CycleNLP, ipopt: IpoptSolver) -> None:
        self.nlp, self.ipopt = nlp, ipopt
        self._stage: StageForm | None = None
        self._solvers: dict[bool, ca.Function] = {}

    def _built(self, warm: bool) -> tuple[StageForm, ca.Function]:
        """The stage form and its fatrop solver (warm or cold), each on first use."""
        nlp = self.nlp
        if self._stage is None:
            self._stage = StageForm(nlp)
        if warm not in self._solvers:
            tol = max(nlp.problem.solver.tol, FATROP_TOL)
            mu = WARM_MU if warm else COLD_MU
            like = next(iter(self._solvers.values()), None)
            max_iter = min(nlp.problem.solver.max_iter, FATROP_MAX_ITER)
            self._solvers[warm] = self._stage.solver(tol, max_iter, mu, like)
        return self._stage, self._solvers[warm]

    def solve(
        self,
        limits: Limits,
        w0: np.ndarray,
        lam_x0: np.ndarray | None = None,
        lam_g0: np.ndarray | None = None,
        robust: bool = False,
        from_optimum: bool = False,
        **kw: Any,
    ) -> NLPResult:
        """Solve for ``limits`` from ``w0``: fatrop (primal start: it takes no multipliers; a small
        initial barrier where ``lam_x0`` and ``lam_g0`` say ``w0`` is a neighbour's optimum), then
        Ipopt from fatrop's point and mapped multipliers. Where fatrop or the polish fails, Ipopt
        from ``w0`` (and ``lam_x0``, ``lam_g0``). ``robust`` retries and re-solves
        ``from_optimum`` are Ipopt's alone. Keywords as :meth:`IpoptSolver.solve`."""
        if robust or from_optimum:
            return self.ipopt.solve(limits, w0, lam_x0, lam_g0, robust=robust, from_optimum=from_optimum, **kw)
        polished, why, iterations, seconds = self._fatrop(limits, w0, lam_x0 is not None and lam_g0 is not None, kw)
        if polished is not None:
            return polished
        res = self.ipopt.solve(limits, w0, lam_x0, lam_g0, **kw)
        res.solver = f"ipopt (fatrop: {why})"
        res.solve_time += seconds  # the failed attempt counts too
        res.iterations += iterations
        return res

    def _fatrop(self, limits: Limits, w0: np.ndarray, warm: bool, kw: dict) -> tuple[NLPResult | None, str, int, float]:
        """fatrop and the polish: the polished result (None where either failed), why it failed,
        and the iterations and solve time (s) spent where it did."""
        nlp = self.nlp
        sf, S = self._built(warm)
        lbx_w, ubx_w, lbg_w, ubg_w, p = nlp.solve_data(limits, **kw)
        if bounds_cross(lbx_w, ubx_w, lbg_w, ubg_w):  # Ipopt's fallback says so (ipopt.CROSSED_BOUNDS)
            return None, "empty bounds", 0, 0.0
        try:
            lbx, ubx, lbg, ubg = sf.bounds(lbx_w, ubx_w, lbg_w, ubg_w)
        except ValueError:
            return None, "a bound turns a row into an equality", 0, 0.0
        t0 = time.perf_counter()
        try:
            with interrupt.deferred():
                out = S(x0=sf.to_stage(w0), lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg, p=p)
        except RuntimeError as exc:
            return None, f"error {error_cause(exc)[:60]}", 0, time.perf_counter() - t0
        stats = S.stats()
        iterations = int(stats.get("iter_count", 0))
        if not stats.get("success", False):
            return None, str(stats.get("return_status", "failed")), iterations, time.perf_counter() - t0
        w = sf.to_w(out["x"])
        lam_x, lam_g, residual = nlp_multipliers(nlp, sf, self.ipopt.derivatives(), w, p, out["lam_x"], out["lam_g"])
        t_fatrop = time.perf_counter() - t0
        if not math.isfinite(residual) or residual > RECOVERY_TOL:
            lam_x, lam_g = None, None
        polish = self.ipopt.solve(limits, w, lam_x, lam_g, **kw)
        if not polish.success:
            return None, f"polish {polish.return_status}", iterations + polish.iterations, t_fatrop + polish.solve_time
        polish.solver = "fatrop+ipopt"
        polish.solve_time += t_fatrop
        polish.iterations += iterations
        return polish, "", iterations, t_fatrop
