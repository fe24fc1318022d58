"""Ipopt for one :class:`CycleNLP`: the solver variants (cold, warm, robust), the derivative
functions they share, and one call returning numbers only (:class:`NLPResult`).

Every solver of one NLP is created with CasADi's ``cache`` option pointing at the same
derivative functions, so only the first pays for a symbolic differentiation. The Lagrangian
gradient CasADi would build by differentiating the whole graph once more (for multipliers of
the parameters, which foilopt never uses) is assembled here from the objective gradient and
the constraint Jacobian. ``tests/test_optimize.py`` pins these functions against CasADi's own.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from foilopt import interrupt
from foilopt.io.schema import Problem
from foilopt.model.limits import Limits
from foilopt.ocp.nlp import CycleNLP

#: The status of a solve whose bounds cross (a lower above an upper): no cycle, and Ipopt not run
#: (it would raise). An infeasible status, like Ipopt's own ``Infeasible_Problem_Detected``.
CROSSED_BOUNDS = "Crossed_Bounds (Ipopt not run)"


def bounds_cross(lbx: np.ndarray, ubx: np.ndarray, lbg: np.ndarray, ubg: np.ndarray) -> bool:
    """Whether a lower bound is above its upper one (a rate limit outside the alpha band, or a band
    narrower than its margins between nodes): no cycle, and the solvers would raise."""
    return bool((lbx > ubx).any() or (lbg > ubg).any())


def error_cause(exc: Exception) -> str:
    """The cause of a CasADi error, its last non-empty line (after one line per call site)."""
    return next((line.strip() for line in reversed(str(exc).splitlines()) if line.strip()), type(exc).__name__)


#: The functions Ipopt's interface evaluates (all solvers of one NLP share them).
NLP_FUNCTIONS = ("nlp_f", "nlp_g", "nlp_grad", "nlp_grad_f", "nlp_jac_g", "nlp_hess_l")


@dataclass
class NLPResult:
    """What one Ipopt call returned (numbers only: no CasADi objects).

    Attributes
    ----------
    w, lam_x, lam_g : ndarray
        Primal solution (scaled), bound and constraint multipliers.
    objective : float
        The NLP objective at ``w``.
    return_status : str
        Ipopt's return status (``Solve_Succeeded``, ``Solved_To_Acceptable_Level``, ...).
    success : bool
        CasADi's success flag (True for both statuses above).
    iterations : int
        Ipopt iterations.
    solve_time : float
        Wall time inside the solver (s).
    solver : str
        Which solver produced ``w``: ``ipopt``, or ``fatrop+ipopt`` (fatrop, then an Ipopt
        polish: :mod:`foilopt.ocp.fatrop`), or ``ipopt (fatrop: <why>)`` (its fallback).
    """

    w: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray
    objective: float
    return_status: str
    success: bool
    iterations: int
    solve_time: float
    solver: str = "ipopt"


#: The warm-start iteration limit in the prescribed modes where ``[solver] warm_max_iter`` is unset.
PRESCRIBED_WARM_MAX_ITER = 300


def warm_iteration_limit(problem: Problem) -> int:
    """Ipopt's iteration limit for a warm start of ``problem`` (``[solver] warm_max_iter``; unset:
    :data:`PRESCRIBED_WARM_MAX_ITER` in the prescribed modes, ``max_iter`` in free mode), at most
    ``max_iter``."""
    settings = problem.solver
    if settings.warm_max_iter is not None:
        return min(settings.max_iter, settings.warm_max_iter)
    if problem.motion.kinematics == "free":
        return settings.max_iter
    return min(settings.max_iter, PRESCRIBED_WARM_MAX_ITER)


def first_derivatives(nlp: dict) -> dict[str, ca.Function]:
    """The objective gradient, the constraint Jacobian and, assembled from them, the gradient
    of the Lagrangian, as Ipopt's interface names them."""
    x, p, f, g = (nlp[k] for k in ("x", "p", "f", "g"))
    grad_f = ca.Function("nlp_grad_f", [x, p], [f, ca.gradient(f, x)], ["x", "p"], ["f", "grad_f_x"])
    jac_g = ca.Function("nlp_jac_g", [x, p], [g, ca.jacobian(g, x)], ["x", "p"], ["g", "jac_g_x"])
    by_p = ca.Function("by_p", [x, p], [ca.jacobian(f, p), ca.jacobian(g, p)])
    X, P = ca.MX.sym("x", x.numel()), ca.MX.sym("p", p.numel())
    lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", g.numel())
    fv, df = grad_f(X, P)
    gv, J = jac_g(X, P)
    f_p, g_p = by_p(X, P)
    grad = ca.Function(
        "nlp_grad", [X, P, lam_f, lam_g],
        [fv, gv, lam_f * df + ca.mtimes(J.T, lam_g), (lam_f * f_p + ca.mtimes(lam_g.T, g_p)).T],
        ["x", "p", "lam_f", "lam_g"], ["f", "g", "grad_gamma_x", "grad_gamma_p"],
    )  # fmt: skip
    return {"nlp_grad_f": grad_f, "nlp_jac_g": jac_g, "nlp_grad": grad}


class IpoptSolver:
    """Ipopt for one NLP: cold, warm-start, from-the-optimum and robust variants, created on first use.

    Parameters
    ----------
    nlp : CycleNLP
        The transcribed cycle; ``[solver] tol`` and ``max_iter`` of its problem set Ipopt's.
    """

    def __init__(self, nlp: CycleNLP) -> None:
        self.nlp = nlp
        self._solvers: dict[bool | str, ca.Function] = {}
        self._functions: dict[str, ca.Function] = {}

    def function(self, warm: bool, robust: bool = False, from_optimum: bool = False) -> ca.Function:
        """The CasADi solver function (cold, warm-start, ``from_optimum`` or ``robust`` retry options).

        The robust variant (adaptive barrier, a larger initial barrier and bound push) is the
        last retry after a failed solve: slower, but it recovers from poor starting points. The
        ``from_optimum`` variant is a warm start whose barrier begins at 1e-9 instead of 1e-5, for
        a start that is the optimum of a nearly identical NLP (the same limits without the
        control-jump penalty): 2-6 iterations there instead of 4-13.
        """
        key = "robust" if robust else ("from_optimum" if from_optimum and warm else warm)
        if key not in self._solvers:
            shared = {"cache": self._functions or first_derivatives(self.nlp.nlp_dict())}
            settings = self.nlp.problem.solver
            opts = {
                "expand": False,  # the NLP is SX already: expanding would only copy its graph
                "print_time": False,
                "ipopt.print_level": 0,
                "ipopt.sb": "yes",
                "ipopt.tol": settings.tol,
                # A warm start that stalls (steps of 1e-6 against a bound for thousands of iterations)
                # costs more than the restart without multipliers that follows it.
                "ipopt.max_iter": warm_iteration_limit(self.nlp.problem) if warm else settings.max_iter,
                "ipopt.linear_solver": "mumps",
                # Exact bounds: the acceleration limits must hold, not hold to 1e-8.
                "ipopt.bound_relax_factor": 0.0,
            }
            if warm:
                # A start from the optimum of a nearly identical NLP meets its constraints: a push
                # would only move it away. A neighbouring point's optimum violates them by the
                # limit's step (``[solver] warm_start_push``).
                push = 1e-8 if key == "from_optimum" else settings.warm_start_push
                opts.update(
                    {
                        "ipopt.warm_start_init_point": "yes",
                        "ipopt.mu_init": 1e-9 if key == "from_optimum" else 1e-5,
                        "ipopt.warm_start_bound_push": push,
                        "ipopt.warm_start_mult_bound_push": push,
                        "ipopt.warm_start_slack_bound_push": push,
                    }
                )
            if robust:
                opts.update({"ipopt.mu_strategy": "adaptive", "ipopt.mu_init": 0.5, "ipopt.bound_push": 0.1})
            solver = ca.nlpsol("cycle", "ipopt", self.nlp.nlp_dict(), {**opts, **shared})
            if not self._functions:
                self._functions = {name: solver.get_function(name) for name in NLP_FUNCTIONS}
            self._solvers[key] = solver
        return self._solvers[key]

    def derivatives(self) -> tuple[ca.Function, ca.Function]:
        """The objective gradient (``x, p -> f, grad_f``) and the constraint Jacobian
        (``x, p -> g, jac_g``) every solver of this NLP shares (building the warm solver if no
        solver exists yet: the first one pays for the differentiation)."""
        if not self._functions:
            self.function(warm=True)
        return self._functions["nlp_grad_f"], self._functions["nlp_jac_g"]

    def solve(
        self,
        limits: Limits,
        w0: np.ndarray,
        lam_x0: np.ndarray | None = None,
        lam_g0: np.ndarray | None = None,
        floor: float | None = None,
        backoff: dict[str, float] | None = None,
        regularization: float | None = None,
        robust: bool = False,
        box: tuple[np.ndarray, np.ndarray] | None = None,
        correction: np.ndarray | None = None,
        from_optimum: bool = False,
    ) -> NLPResult:
        """Solve for ``limits`` from the initial point ``w0`` (and multipliers, for a warm start;
        ``from_optimum``: from the optimum of a nearly identical NLP, see :meth:`function`).

        ``floor`` is the efficiency floor (goal thrust) or the CT floor (goal efficiency);
        ``regularization`` overrides the control-jump penalty weight for this solve; ``box``
        (lower, upper) further bounds the variables (a trust region); ``correction`` is the
        gradient ``g`` of an NLP built with ``correction=True``. An evaluation error inside
        Ipopt is a status, not an exception.
        """
        nlp = self.nlp
        lbx, ubx, lbg, ubg, p = nlp.solve_data(limits, floor, backoff, box, regularization, correction)
        if bounds_cross(lbx, ubx, lbg, ubg):
            return NLPResult(w0, np.zeros(nlp.n_w), np.zeros(nlp.lbg.size), math.nan, CROSSED_BOUNDS,
                             False, 0, 0.0)  # fmt: skip
        warm = lam_x0 is not None and lam_g0 is not None and not robust
        args = {"x0": w0, "lbx": lbx, "ubx": ubx, "lbg": lbg, "ubg": ubg, "p": p}
        if warm:
            args.update({"lam_x0": lam_x0, "lam_g0": lam_g0})
        solver = self.function(warm, robust, from_optimum)
        t0 = time.perf_counter()
        try:
            with interrupt.deferred():
                sol = solver(**args)
        except RuntimeError as exc:
            return NLPResult(w0, np.zeros(nlp.n_w), np.zeros(nlp.lbg.size), math.nan, f"error: {error_cause(exc)}",
                             False, 0, time.perf_counter() - t0)  # fmt: skip
        elapsed = time.perf_counter() - t0
        stats = solver.stats()
        return NLPResult(
            w=np.array(sol["x"]).ravel(),
            lam_x=np.array(sol["lam_x"]).ravel(),
            lam_g=np.array(sol["lam_g"]).ravel(),
            objective=float(sol["f"]),
            return_status=str(stats.get("return_status", "unknown")),
            success=bool(stats.get("success", False)),
            iterations=int(stats.get("iter_count", -1)),
            solve_time=elapsed,
        )
