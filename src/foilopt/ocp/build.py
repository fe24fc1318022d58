"""One flapping cycle as a periodic direct-collocation NLP, built once per problem.

States are the free positions and rates (``h, hdot`` and/or ``theta, thetadot``),
controls the accelerations, piecewise constant on each mesh interval: the
acceleration limits then hold between the nodes exactly, and the state
polynomials are exact on each interval. Each channel is a double integrator, so
the collocation equations of an interval are linear in its start state and
control: they are solved once, in closed form (``Collocation.condensed``), and
only the interval-start states and the controls are NLP variables, joined by
periodic continuity. The NLP is the collocation NLP with its internal equations
eliminated: a third of the variables, a quarter of the equality constraints, and
the same optimum. Everything is scaled by the reference
harmonic motion, so variables are O(1). All limits are variable or constraint
*bounds*, given at solve time: a sweep re-solves without rebuilding (rockit's
"build once, call many"). A small penalty on control jumps between intervals
suppresses chattering; its effect on CT is measured by the verification.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Literal

import casadi as ca
import numpy as np

from foilopt import interrupt
from foilopt.io.schema import Problem
from foilopt.model.evaluate import constants_of, reference_of
from foilopt.model.forces import loads
from foilopt.ocp.limits import Limits, resolve_limits
from foilopt.ocp.transcription import Collocation

Goal = Literal["thrust", "efficiency", "min-heave-accel", "min-pitch-accel"]
#: Position, rate and acceleration of each channel, as the trajectory tables name them.
CHANNEL_KEYS = {"heave": ("h", "hdot", "hddot"), "pitch": ("theta", "thetadot", "thetaddot")}
#: Limits on states, checked between nodes: (channel, row: 0 position, 1 rate).
PATH_ROWS = {"heave_rate": ("heave", 1), "pitch_rate": ("pitch", 1), "heave_amplitude": ("heave", 0)}
TWO_PI = 2 * math.pi
#: The functions Ipopt's interface evaluates (all solvers of one NLP share them).
NLP_FUNCTIONS = ("nlp_f", "nlp_g", "nlp_grad", "nlp_grad_f", "nlp_jac_g", "nlp_hess_l")


@dataclass
class NLPResult:
    """What one Ipopt call returned (numbers only: no CasADi objects)."""

    w: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray
    objective: float
    return_status: str
    success: bool
    iterations: int
    solve_time: float


class CycleNLP:
    """The periodic collocation NLP of one problem.

    Parameters
    ----------
    problem : Problem
        The case; ``[solver]`` sets scheme, degree, intervals and regularization.
    goal : {"thrust", "efficiency", "min-heave-accel", "min-pitch-accel"}, optional
        What to optimise; default from ``[objective] maximize``. The ``min-*`` goals
        minimise the peak acceleration itself (the smallest limit any admissible
        cycle can meet).
    intervals : int, optional
        Mesh intervals N (default ``[solver] intervals``).
    regularization : float, optional
        Weight of the control-jump penalty (default ``[solver] regularization``).
    path_limits : iterable of str, optional
        Which of ``heave_rate``, ``pitch_rate``, ``heave_amplitude`` the NLP checks between
        nodes (default: those the problem limits). A solve may not set others.
    """

    def __init__(
        self,
        problem: Problem,
        goal: Goal | None = None,
        intervals: int | None = None,
        regularization: float | None = None,
        path_limits: tuple[str, ...] | None = None,
    ) -> None:
        t0 = time.perf_counter()
        self.problem = problem
        self.goal: Goal = goal or problem.objective.maximize  # type: ignore[assignment]
        self.N = int(intervals or problem.solver.intervals)
        self.regularization = problem.solver.regularization if regularization is None else float(regularization)
        self.col = Collocation.make(problem.solver.scheme, problem.solver.degree)  # type: ignore[arg-type]
        self.ref = ref = reference_of(problem)
        self.fc = fc = constants_of(problem)
        if path_limits is None:
            finite = resolve_limits(problem, ref).active()
            path_limits = tuple(name for name in PATH_ROWS if name in finite)
        self.path_limits = tuple(path_limits)
        mode = problem.motion.kinematics
        self.heave_free = mode in ("pitch-harmonic", "free")
        self.pitch_free = mode in ("heave-harmonic", "free")
        w = ref.omega
        pitch_scale = max(ref.theta0, ref.alpha_max)
        # Scales of (position, rate, acceleration) per channel.
        self.scales = {
            "heave": (ref.h0, ref.h0 * w, ref.h0 * w**2),
            "pitch": (pitch_scale, pitch_scale * w, pitch_scale * w**2),
        }
        self.channels = [c for c, free in (("heave", self.heave_free), ("pitch", self.pitch_free)) if free]
        N, d = self.N, self.col.degree
        nx, nu = 2 * len(self.channels), len(self.channels)
        self.nx, self.nu = nx, nu
        self.n_nodes = N * (d + 1)

        Xs = ca.SX.sym("X", nx, N)  # (position, rate) of each free channel at interval starts
        U = ca.SX.sym("U", nu, N)
        parts = [ca.vec(Xs), ca.vec(U)]
        self.min_channel = {"min-heave-accel": "heave", "min-pitch-accel": "pitch"}.get(self.goal)
        # The minimised peak, one copy per interval chained by equalities: a single slack in
        # every peak row would make a dense Jacobian column, whose colouring alone costs more
        # than the rest of the build.
        slack = ca.SX.sym("s", 1, N) if self.min_channel else None
        if slack is not None:
            if self.min_channel not in self.channels:
                raise ValueError(f"goal {self.goal!r}: the {self.min_channel} is prescribed in {mode} mode")
            parts.append(ca.vec(slack))
        wvec = ca.vertcat(*parts)
        self.n_w = wvec.numel()
        self._x_index = np.arange(nx * N).reshape(N, nx).T  # [row, interval start]
        self._u_index = nx * N + np.arange(nu * N).reshape(N, nu).T  # [row, interval]

        # Every node (k, j), j = 0 the interval start: the collocation polynomials in closed form.
        X = self._node_states(Xs, U)
        self._nodes_fn = ca.Function("nodes", [wvec], [X])

        # Times of every node (k, j), j = 0 is the interval start.
        self.tau_nodes = ((np.arange(N)[:, None] + self.col.tau[None, :]) / N).ravel()
        U_nodes = ca.repmat(U, 1, 1)[:, np.repeat(np.arange(N), d + 1).tolist()]
        chan = self._channel_values(self.tau_nodes, X, U_nodes)

        g, lbg, ubg = [], [], []
        self._g_slices: dict[str, slice] = {}

        def add(name: str, expr, lo, hi) -> None:
            start = sum(int(e.numel()) for e in g)
            g.append(ca.vec(expr))
            n = int(expr.numel())
            lbg.append(np.broadcast_to(lo, n).astype(float))
            ubg.append(np.broadcast_to(hi, n).astype(float))
            self._g_slices[name] = slice(start, start + n)

        # Periodic continuity: each interval ends where the next one starts (the last at the first).
        ends = ca.horzcat(*[X[:, k * (d + 1) : (k + 1) * (d + 1)] @ self.col.D for k in range(N)])
        add("continuity", ends - Xs[:, [*range(1, N), 0]], 0.0, 0.0)

        # Path limits at every node and halfway between nodes: alpha is not polynomial
        # and touches its limit between nodes, and so can rates and |h|. Their bounds are
        # set per solve, less a back-off that the verification measures (see bounds()).
        alpha = chan["theta"] - ca.atan(chan["hdot"] / fc.speed)
        add("alpha", alpha, -ref.alpha_max, ref.alpha_max)
        s_mid = 0.5 * (self.col.tau + np.append(self.col.tau[1:], 1.0))
        basis_mid = self.col.basis(s_mid)  # (d+1 checks, d+1 nodes)
        X_mid = ca.horzcat(*[X[:, k * (d + 1) : (k + 1) * (d + 1)] @ basis_mid.T for k in range(N)])
        tau_mid = ((np.arange(N)[:, None] + s_mid[None, :]) / N).ravel()
        chan_mid = self._channel_values(tau_mid, X_mid, U_nodes)
        add("alpha_mid", chan_mid["theta"] - ca.atan(chan_mid["hdot"] / fc.speed), -ref.alpha_max, ref.alpha_max)
        inner = np.array([k * (d + 1) + j for k in range(N) for j in range(1, d + 1)])
        for name in self.path_limits:  # scaled positions and rates inside intervals, where limited
            c, row = PATH_ROWS[name]
            if c in self.channels:
                i = self.channels.index(c)
                add(f"{name}_path", ca.horzcat(X[2 * i + row, inner.tolist()], X_mid[2 * i + row, :]), -np.inf, np.inf)

        # Cycle means by the collocation quadrature.
        colpts = inner
        qw = np.tile(self.col.B[1:], N) / N
        sym = ca.SX.sym("q", 5)
        ld = loads(fc, sym[0], sym[1], sym[2], sym[3], sym[4])
        integrand = ca.Function("integrand", [sym], [ca.vertcat(ld.thrust, ld.power)])
        args = ca.vertcat(*[chan[k][:, colpts.tolist()] for k in ("theta", "thetadot", "thetaddot", "hdot", "hddot")])
        vals = integrand.map(colpts.size)(args)
        qdyn = fc.force_scale
        ct = (vals[0, :] @ qw) / qdyn
        cp = (vals[1, :] @ qw) / (qdyn * fc.speed)
        self._ct_cp_fn = ca.Function("ct_cp", [wvec], [ct, cp])

        if self.heave_free:  # h has no level of its own: zero cycle mean
            add("heave_mean", (chan["h"][:, colpts.tolist()] @ qw) / ref.h0, 0.0, 0.0)

        # Parameters: the efficiency floor eta_min (CT - eta_min CP >= 0) and the weight of
        # the control-jump penalty, so neither needs a rebuild.
        p = ca.SX.sym("p", 2)
        eta_min, reg_weight = p[0], p[1]
        # The efficiency-floor row exists only where the problem has a floor: an inactive row
        # would still double the cost of every constraint and Hessian evaluation.
        if self.goal == "thrust" and problem.objective.min_efficiency is not None:
            add("floor", ct - eta_min * cp, 0.0, np.inf)
        elif self.goal == "efficiency":
            add("floor", ct, -np.inf, np.inf)
        if slack is not None:
            ui = self.channels.index(self.min_channel)
            add("peak_upper", U[ui, :] - slack, -np.inf, 0.0)
            add("peak_lower", U[ui, :] + slack, 0.0, np.inf)
            add("peak_chain", slack[:, 1:] - slack[:, :-1], 0.0, 0.0)

        dU = U - U[:, [*range(1, N), 0]]
        reg = reg_weight * ca.sumsqr(dU)
        if self.goal == "thrust":
            f = -ct + reg
        elif self.goal == "efficiency":
            f = -ct / cp + reg
        else:
            f = slack[0, 0] + reg
        self._g = ca.vertcat(*g)
        self._g_fn = ca.Function("g", [wvec, p], [self._g])
        self._n_p = 2
        self._lbg = np.concatenate(lbg)
        self._ubg = np.concatenate(ubg)
        self._nlp = {"x": wvec, "f": f, "g": self._g, "p": p}
        self._solvers: dict[bool | str, ca.Function] = {}
        self._functions: dict[str, ca.Function] = {}
        self._slack_index = np.arange(self.n_w - N, self.n_w) if slack is not None else None
        self.build_time = time.perf_counter() - t0

    # -- the collocation polynomials ---------------------------------------------------------

    def _node_states(self, Xs, U):
        """Scaled states at every node (k, j) from the interval starts ``Xs`` and controls ``U``:
        the solution of each interval's (linear) collocation equations."""
        N, d = self.N, self.col.degree
        a, b = self.col.condensed()
        h = TWO_PI / N  # d(scaled state)/d(local time) = h * (scaled rhs)
        rep = np.repeat(np.arange(N), d + 1).tolist()
        row = lambda coeff: ca.DM(np.tile(coeff, N)).T  # the same coefficients in every interval
        rows = []
        for i in range(self.nu):
            p0, r0, u = Xs[2 * i, rep], Xs[2 * i + 1, rep], U[i, rep]
            rows.append(p0 + row(h * a) * r0 + row(h**2 * b) * u)
            rows.append(r0 + row(h * a) * u)
        return ca.vertcat(*rows)

    def nodes(self, w: np.ndarray) -> np.ndarray:
        """Scaled states at every node (k, j) of a solution: shape (states, N (d+1))."""
        return np.array(self._nodes_fn(w))

    # -- model of the channels -------------------------------------------------------------

    def _channel_values(self, tau: np.ndarray, X, U_at) -> dict:
        """h, hdot, hddot, theta, thetadot, thetaddot (SI) at phases ``tau``.

        Free channels come from the scaled states ``X`` and controls ``U_at`` (one
        column per tau); prescribed ones are the reference harmonic motion.
        """
        presc = {"heave": self.ref.heave(tau), "pitch": self.ref.pitch(tau)}
        out = {}
        for c in ("heave", "pitch"):
            if c in self.channels:
                i = self.channels.index(c)
                s0, s1, s2 = self.scales[c]
                vals = (s0 * X[2 * i, :], s1 * X[2 * i + 1, :], s2 * U_at[i, :])
            else:
                vals = tuple(np.reshape(v, (1, -1)) for v in presc[c])
            out.update(zip(CHANNEL_KEYS[c], vals, strict=True))
        return out

    # -- bounds ----------------------------------------------------------------------------

    def _channel_limits(self, limits: Limits, backoff: dict[str, float]) -> dict[str, tuple[float, float, float]]:
        """(position, rate, acceleration) limits per channel in scaled units, path ones less back-off."""
        bo = lambda name: backoff.get(name, 0.0)
        si = {
            "heave": (
                limits.heave_amplitude - bo("heave_amplitude"),
                limits.heave_rate - bo("heave_rate"),
                limits.heave_accel,
            ),
            "pitch": (np.inf, limits.pitch_rate - bo("pitch_rate"), limits.pitch_accel),
        }
        return {c: tuple(v / s for v, s in zip(si[c], self.scales[c], strict=True)) for c in self.channels}

    def bounds(self, limits: Limits, backoff: dict[str, float] | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Variable bounds (scaled) for ``limits``.

        ``backoff`` (SI, by limit name, and ``alpha`` in rad) tightens the path limits,
        which the NLP imposes at nodes and check points only, by what the dense grid
        showed them to exceed between those points.
        """
        backoff = backoff or {}
        for name in PATH_ROWS:
            if (
                math.isfinite(getattr(limits, name))
                and name not in self.path_limits
                and PATH_ROWS[name][0] in self.channels
            ):
                raise ValueError(f"this NLP was built without {name} checks between nodes: build it with that limit")
        lbx = np.full(self.n_w, -np.inf)
        ubx = np.full(self.n_w, np.inf)
        lim = self._channel_limits(limits, backoff)
        for i, c in enumerate(self.channels):
            for row in range(2):
                idx = self._x_index[2 * i + row]
                lbx[idx], ubx[idx] = -lim[c][row], lim[c][row]
            a = lim[c][2]
            lbx[self._u_index[i]], ubx[self._u_index[i]] = -a, a
        if self.problem.motion.kinematics == "free":
            # Phase fixing: the cycle starts at an upward zero crossing of h.
            lbx[self._x_index[0, 0]] = ubx[self._x_index[0, 0]] = 0.0
            lbx[self._x_index[1, 0]] = 0.0
        if self._slack_index is not None:
            lbx[self._slack_index] = 0.0
        return lbx, ubx

    def constraint_bounds(
        self, limits: Limits, floor: float | None, backoff: dict[str, float] | None = None
    ) -> tuple[np.ndarray, np.ndarray, float]:
        """Constraint bounds (path limits less back-off) and the efficiency-floor parameter."""
        backoff = backoff or {}
        lbg, ubg = self._lbg.copy(), self._ubg.copy()
        a_max = self.ref.alpha_max - backoff.get("alpha", 0.0)
        for name in ("alpha", "alpha_mid"):
            lbg[self._g_slices[name]], ubg[self._g_slices[name]] = -a_max, a_max
        lim = self._channel_limits(limits, backoff)
        for name in self.path_limits:
            c, row = PATH_ROWS[name]
            if c in self.channels:
                sl = self._g_slices[f"{name}_path"]
                lbg[sl], ubg[sl] = -lim[c][row], lim[c][row]
        p = 0.0
        if floor is not None and "floor" not in self._g_slices:
            raise ValueError(f"goal {self.goal!r} of a problem without a floor: this NLP has no floor constraint")
        if "floor" in self._g_slices:
            sl = self._g_slices["floor"]
            if self.goal == "thrust":
                if floor is None:
                    lbg[sl] = -np.inf
                else:
                    p = float(floor)
            else:
                lbg[sl] = -np.inf if floor is None else floor
        return lbg, ubg, p

    # -- solving ---------------------------------------------------------------------------

    def solver(self, warm: bool, robust: bool = False) -> ca.Function:
        """The Ipopt solver (cold, warm-start, or ``robust`` retry options), created once each.

        The robust variant (adaptive barrier, a larger initial barrier and bound push) is
        the last retry after a failed solve: slower, but it recovers from poor starting points.
        """
        key = "robust" if robust else warm
        if key not in self._solvers:
            # The derivative functions (most of a solver's creation time) are generated once
            # and shared by every solver of this NLP.
            shared = {"cache": self._functions or self._first_derivatives()}
            opts = {
                "expand": True,
                "print_time": False,
                "ipopt.print_level": 0,
                "ipopt.sb": "yes",
                "ipopt.tol": self.problem.solver.tol,
                "ipopt.max_iter": self.problem.solver.max_iter,
                "ipopt.linear_solver": "mumps",
                # Exact bounds: the acceleration limits must hold, not hold to 1e-8.
                "ipopt.bound_relax_factor": 0.0,
            }
            if warm:
                opts.update(
                    {
                        "ipopt.warm_start_init_point": "yes",
                        "ipopt.mu_init": 1e-5,
                        "ipopt.warm_start_bound_push": 1e-8,
                        "ipopt.warm_start_mult_bound_push": 1e-8,
                        "ipopt.warm_start_slack_bound_push": 1e-8,
                    }
                )
            if robust:
                opts.update({"ipopt.mu_strategy": "adaptive", "ipopt.mu_init": 0.5, "ipopt.bound_push": 0.1})
            solver = ca.nlpsol("cycle", "ipopt", self._nlp, {**opts, **shared})
            if not self._functions:
                self._functions = {name: solver.get_function(name) for name in NLP_FUNCTIONS}
            self._solvers[key] = solver
        return self._solvers[key]

    def _first_derivatives(self) -> dict[str, ca.Function]:
        """The objective gradient, the constraint Jacobian and, assembled from them, the gradient
        of the Lagrangian, for the first solver of this NLP.

        Left to itself, CasADi would build the Lagrangian gradient by differentiating the whole
        graph once more (a quarter of a solver's creation time), for multipliers of the
        parameters that foilopt never uses.
        """
        x, p, f, g = (self._nlp[k] for k in ("x", "p", "f", "g"))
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
    ) -> NLPResult:
        """Solve for ``limits`` from the initial point ``w0`` (and multipliers, for a warm start).

        ``floor`` is the efficiency floor (goal thrust) or the CT floor (goal efficiency);
        ``regularization`` overrides the control-jump penalty weight for this solve.
        """
        lbx, ubx = self.bounds(limits, backoff)
        lbg, ubg, eta_min = self.constraint_bounds(limits, floor, backoff)
        weight = self.regularization if regularization is None else float(regularization)
        p = [eta_min, weight]
        warm = lam_x0 is not None and lam_g0 is not None and not robust
        args = {"x0": w0, "lbx": lbx, "ubx": ubx, "lbg": lbg, "ubg": ubg, "p": p}
        if warm:
            args.update({"lam_x0": lam_x0, "lam_g0": lam_g0})
        solver = self.solver(warm, robust)
        t0 = time.perf_counter()
        try:
            with interrupt.deferred():
                sol = solver(**args)
        except RuntimeError as exc:  # an evaluation error inside Ipopt: a status, not a crash
            return NLPResult(w0, np.zeros(self.n_w), np.zeros(self._lbg.size), math.nan, f"error: {exc}", False, 0,
                             time.perf_counter() - t0)  # fmt: skip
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

    # -- packing and unpacking ---------------------------------------------------------------

    def ct_cp(self, w: np.ndarray) -> tuple[float, float]:
        """CT and CP of the NLP's own quadrature at ``w``."""
        ct, cp = self._ct_cp_fn(w)
        return float(ct), float(cp)

    def pack(self, traj_t: np.ndarray, traj: dict[str, np.ndarray], slack: float | None = None) -> np.ndarray:
        """Initial point from a trajectory sampled over one cycle (SI; periodic interpolation).

        Controls take the mean of the sampled acceleration over each interval.
        """
        period = self.ref.period
        w = np.zeros(self.n_w)
        t_nodes = self.tau_nodes * period
        t_starts = np.arange(self.N) / self.N * period
        for i, c in enumerate(self.channels):
            for row in range(2):
                vals = np.interp(t_starts, traj_t, traj[CHANNEL_KEYS[c][row]], period=period)
                w[self._x_index[2 * i + row]] = vals / self.scales[c][row]
            acc = np.interp(t_nodes, traj_t, traj[CHANNEL_KEYS[c][2]], period=period).reshape(self.N, -1)
            w[self._u_index[i]] = acc[:, 1:].mean(axis=1) / self.scales[c][2]
        if self._slack_index is not None:
            ui = self.channels.index(self.min_channel)
            w[self._slack_index] = slack if slack is not None else np.max(np.abs(w[self._u_index[ui]]))
        return w

    def slack_value(self, w: np.ndarray) -> float:
        """The minimised peak acceleration (SI) of a min-peak solution."""
        assert self._slack_index is not None and self.min_channel is not None
        return float(w[self._slack_index[0]] * self.scales[self.min_channel][2])

    def dense(self, w: np.ndarray, per_interval: int, closed: bool = False) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """States on a uniform grid of ``per_interval`` cells per mesh interval.

        By default at the cell midpoints (a uniform midpoint grid over the cycle); with
        ``closed`` at the ``per_interval + 1`` cell edges of each interval, both ends included.
        Returns times (s) and ``h, hdot, hddot, theta, thetadot, thetaddot, alpha`` (SI, rad),
        from the collocation polynomials and the piecewise-constant controls.
        """
        N, d = self.N, self.col.degree
        if closed:
            s = np.arange(per_interval + 1) / per_interval
        else:
            s = (np.arange(per_interval) + 0.5) / per_interval
        basis = self.col.basis(s)  # (m, d+1)
        X = self.nodes(w)  # (nx, nodes)
        Xd = np.einsum("mr,xkr->xkm", basis, X.reshape(self.nx, N, d + 1)).reshape(self.nx, -1)
        U = w[self._u_index]  # (nu, N)
        Ud = np.repeat(U, s.size, axis=1)
        tau = ((np.arange(N)[:, None] + s[None, :]) / N).ravel()
        chan = self._channel_values(tau, Xd, Ud)
        st = {k: np.asarray(v).ravel() for k, v in chan.items()}
        st["alpha"] = st["theta"] - np.arctan(st["hdot"] / self.fc.speed)
        return tau * self.ref.period, st

    def control_multipliers(self, lam_x: np.ndarray, w: np.ndarray, channel: str) -> float:
        """Sum over intervals of the bound multipliers of a channel's acceleration, signed by
        the side that is active: d(objective)/d(limit), in the NLP's scaled units."""
        i = self.channels.index(channel)
        idx = self._u_index[i]
        return float(np.sum(lam_x[idx] * np.sign(w[idx])))

    def state_multipliers(self, result: NLPResult, name: str) -> float:
        """As :meth:`control_multipliers`, for a state limit (``heave_rate``, ``pitch_rate``,
        ``heave_amplitude``): its bounds at the interval starts and its constraints inside the
        intervals (collocation and check points)."""
        c, row = PATH_ROWS[name]
        idx = self._x_index[2 * self.channels.index(c) + row]
        total = np.sum(result.lam_x[idx] * np.sign(result.w[idx]))
        sl = self._g_slices[f"{name}_path"]
        gv = np.array(self._g_fn(result.w, [0.0, 0.0])).ravel()[sl]
        total += np.sum(result.lam_g[sl] * np.sign(gv))
        return float(total)
