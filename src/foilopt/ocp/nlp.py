"""One flapping cycle as a periodic direct-collocation NLP: variables, constraints, objective.

States are the free positions and rates (``h, hdot`` and/or ``theta, thetadot``), controls
the accelerations, piecewise constant on each mesh interval: the acceleration limits then
hold between the nodes exactly, and the state polynomials are exact on each interval. Each
channel is a double integrator, so the collocation equations of an interval are linear in
its start state and control: they are solved once, in closed form
(:meth:`Collocation.condensed`), and only the interval-start states and the controls are NLP
variables, joined by periodic continuity (the collocation NLP with its internal equations
eliminated: a third of the variables, the same optimum). Everything is scaled by the
reference harmonic motion, so variables are O(1). All limits are variable or constraint
*bounds*, given per solve: a sweep re-solves without rebuilding (rockit's "build once, call
many"). A small penalty on control jumps between intervals suppresses chattering; its
effect on CT is measured by the quality checks.

With ``[solver] control = "linear"`` each acceleration is linear on an interval instead, its two
end values the controls, free to jump between intervals: the rate a parabola, the position a
cubic, condensed the same way, and the alpha band of the pitch-harmonic mode held between nodes
by linear rows (:meth:`CycleNLP._add_band_bernstein_rows`). It costs one more control per free
channel and interval and cuts the mesh error (about 5x at N = 100 on paper-st04 at 0.9 of the
harmonic peak, ``benchmarks/fast_fronts.py``): the constant control's error is mostly its lines
under the band's curved edges.

With a jerk limit every free channel is a triple integrator instead: the acceleration is a state
and the jerk the control (continuous, piecewise-linear accelerations), condensed the same way.

The NLP is assembled by small steps, in this order (the order of the constraint rows):
:meth:`CycleNLP._add_states`, ``_add_continuity``, ``_add_path_rows``, ``_add_lag``,
``_add_load_rows`` (the actuators' force, torque and power limits), ``_add_quadrature``,
``_add_parameters``, ``_add_floor``, ``_add_peak_rows`` and ``_add_objective``. Solving it is
:mod:`foilopt.ocp.ipopt`'s job.

With ``[model] forces = "unsteady"`` the two lag states of Wagner's function
(:mod:`foilopt.model.unsteady`) are states of the NLP too, periodic like the others: their
collocation equations are linear in the interval's start value and in the (nonlinear)
three-quarter-chord normal velocity at its collocation points, so they are eliminated in closed
form as well, and only their interval-start values are NLP variables.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Literal

import casadi as ca
import numpy as np

from foilopt.io.schema import Problem
from foilopt.model.actuators import LOADS, Drive
from foilopt.model.channels import HEAVE, PITCH, Channel, channel, free_channels
from foilopt.model.evaluate import constants_of, loads_by_model, reference_of
from foilopt.model.forces import relative_flow
from foilopt.model.kinematics import angle_of_attack, effective_angle_of_attack
from foilopt.model.limits import Limits, resolve_limits
from foilopt.model.unsteady import lag_rates, periodic_lag
from foilopt.ocp.transcription import Collocation

#: What an NLP optimises: thrust, efficiency, or the peak of one limited quantity (the smallest
#: limit any admissible cycle can meet): ``min-heave-accel``, ``min-pitch-accel`` or ``min-<load>``
#: for a load of :data:`LOAD_LIMITS` (``min-heave_force``, ...).
Goal = Literal[
    "thrust", "efficiency", "min-heave-accel", "min-pitch-accel", "min-heave_force", "min-pitch_torque",
    "min-heave_power", "min-pitch_power", "min-heave_jerk", "min-pitch_jerk", "min-heave_amplitude",
    "min-pitch_amplitude",
]  # fmt: skip
#: State limits checked inside the intervals: limit name -> (channel, 0 position / 1 rate).
PATH_ROWS: dict[str, tuple[Channel, int]] = {
    "heave_rate": (HEAVE, 1),
    "pitch_rate": (PITCH, 1),
    "heave_amplitude": (HEAVE, 0),
    "pitch_amplitude": (PITCH, 0),
}
#: Min-peak goals on a state or the control: the channel, and which quantity.
MIN_STATE_GOALS = {
    "min-heave_jerk": (HEAVE, "jerk"), "min-pitch_jerk": (PITCH, "jerk"),
    "min-heave_amplitude": (HEAVE, "position"), "min-pitch_amplitude": (PITCH, "position"),
}  # fmt: skip
#: Limits on the actuators' loads (:mod:`foilopt.model.actuators`), in the order of their rows.
LOAD_LIMITS = LOADS
TWO_PI = 2 * math.pi
#: The linear (banded) form of |alpha| <= alpha_max in the prescribed modes; False restores the
#: nonlinear rows at every node and midpoint (kept for the benchmark of the two formulations).
LINEAR_ALPHA = True


@dataclass(frozen=True)
class _Grid:
    """Sample positions on the mesh (interval ``k``, local ``s``, phase ``tau``), the collocation
    basis there, and the prescribed channel's reference motion there: what does not depend on a
    solution (:meth:`CycleNLP.dense` keeps one per grid)."""

    k: np.ndarray
    s: np.ndarray
    tau: np.ndarray
    basis: np.ndarray
    prescribed: dict[str, np.ndarray]


@dataclass
class _Rows:
    """The constraint rows g(w, p) <= ... as they are added, with their default bounds."""

    exprs: list = field(default_factory=list)
    lower: list = field(default_factory=list)
    upper: list = field(default_factory=list)
    slices: dict[str, slice] = field(default_factory=dict)
    size: int = 0

    def add(self, name: str, expr, lo, hi) -> None:
        n = int(expr.numel())
        self.exprs.append(ca.vec(expr))
        self.lower.append(np.broadcast_to(lo, n).astype(float))
        self.upper.append(np.broadcast_to(hi, n).astype(float))
        self.slices[name] = slice(self.size, self.size + n)
        self.size += n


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
    correction : bool
        Add a linear term ``g . w`` to the maximised objective, ``g`` a parameter (one per
        variable): the first-order model correction of :mod:`foilopt.ocp.correct`.
    ct_floor : bool
        A min-peak goal with a CT floor (its value the ``floor`` of each solve): the smallest
        limit that still admits a given thrust (:func:`foilopt.ocp.size.smallest_limit_for`).
    """

    def __init__(
        self,
        problem: Problem,
        goal: Goal | None = None,
        intervals: int | None = None,
        regularization: float | None = None,
        path_limits: tuple[str, ...] | None = None,
        correction: bool = False,
        ct_floor: bool = False,
    ) -> None:
        t0 = time.perf_counter()
        self.problem = problem
        self.correction = correction
        self.ct_floor = ct_floor
        self.goal: Goal = goal or problem.objective.maximize  # type: ignore[assignment]
        self.N = int(intervals or problem.solver.intervals)
        self.regularization = problem.solver.regularization if regularization is None else float(regularization)
        self.col = Collocation.make(problem.solver.scheme, problem.solver.degree)  # type: ignore[arg-type]
        self.ref = reference_of(problem)
        self.fc = constants_of(problem)
        self.drive = Drive.of(problem)
        if path_limits is None:
            finite = resolve_limits(problem, self.ref).active()
            path_limits = tuple(name for name in PATH_ROWS if name in finite)
        self.path_limits = tuple(path_limits)
        self.mode = problem.motion.kinematics
        self.channels: tuple[Channel, ...] = free_channels(self.mode)
        self.scales = {ch.name: ch.scales(self.ref) for ch in (HEAVE, PITCH)}
        self.min_channel: Channel | None = {"min-heave-accel": HEAVE, "min-pitch-accel": PITCH}.get(self.goal)
        if self.min_channel is not None and self.min_channel not in self.channels:
            raise ValueError(f"goal {self.goal!r}: the {self.min_channel.name} is prescribed in {self.mode} mode")
        self.min_load: str | None = self.goal[4:] if self.goal[4:] in LOAD_LIMITS else None
        self.min_state: tuple[Channel, str] | None = MIN_STATE_GOALS.get(self.goal)
        if self.min_state is not None and self.min_state[0] not in self.channels:
            raise ValueError(f"goal {self.goal!r}: the {self.min_state[0].name} is prescribed in {self.mode} mode")
        # With a jerk limit, every free channel is a triple integrator: (position, rate,
        # acceleration) states and the jerk as the control, so the acceleration is continuous
        # (piecewise linear: its limit still holds exactly between nodes, by its bounds at the
        # interval starts) and the jerk limit is the control's bound.
        self.jerk = any(math.isfinite(resolve_limits(problem, self.ref).jerk(ch)) for ch in self.channels)
        self.ns = 3 if self.jerk else 2  # states per free channel
        # ``[solver] control = "linear"``: each free acceleration is linear on an interval, its two
        # end values the controls (bounded, so the limit holds between nodes exactly), and may jump
        # between intervals. With a jerk limit the accelerations are piecewise linear already.
        self.linear = problem.solver.control == "linear" and not self.jerk
        self.nx, self.nu = self.ns * len(self.channels), len(self.channels)
        if self.min_state is not None and self.min_state[1] == "jerk" and not self.jerk:
            raise ValueError(f"goal {self.goal!r}: a jerk is a control only in an NLP built with a jerk limit")
        self.unsteady = problem.model.forces == "unsteady"
        self.n_lag = 2 if self.unsteady else 0
        # With one channel prescribed, |alpha| <= alpha_max is exactly a band on one state, linear in
        # the variables (the row of that state, and where inside an interval it is checked):
        # hdot in [U tan(theta - alpha_max), U tan(theta + alpha_max)] in pitch-harmonic mode, a
        # line inside each interval; theta in [phi - alpha_max, phi + alpha_max] in heave-harmonic
        # mode, a parabola, checked at three points inside. In free mode it stays the nonlinear row.
        # With a jerk limit hdot is a parabola too, and is checked the same way.
        inside = (0.25, 0.5, 0.75)
        self.band: tuple[int, tuple[float, ...]] | None = (
            {"pitch-harmonic": (1, inside if self.jerk else ()), "heave-harmonic": (0, inside)}.get(self.mode)
            if LINEAR_ALPHA else None
        )  # fmt: skip
        #: The exact tangent rows of the pitch-harmonic band (hdot a line on each interval).
        self.tangent_band = (
            self.band is not None and self.mode == "pitch-harmonic" and not self.jerk and not self.linear
        )
        #: With linear accelerations hdot is a parabola on each interval: the band holds between nodes
        #: by its Bernstein coefficients (:meth:`_add_band_bernstein_rows`).
        self.bernstein_band = self.band is not None and self.mode == "pitch-harmonic" and self.linear
        self.n_nodes = self.N * (self.col.degree + 1)
        self.rows = _Rows()
        self._quad_error: dict[tuple, np.ndarray] = {}  # the band edges' fit errors, by edge, alpha_max, samples
        self._grids: dict[tuple[int, bool], _Grid] = {}  # dense()'s grids, by cells per interval and closed

        self._add_states()
        self._add_continuity()
        self._add_path_rows()
        self._add_lag()
        self._add_load_rows()
        self._add_quadrature()
        self._add_parameters()
        self._add_floor()
        self._add_peak_rows()
        self._add_objective()

        self.g = ca.vertcat(*self.rows.exprs)
        self.lbg = np.concatenate(self.rows.lower)
        self.ubg = np.concatenate(self.rows.upper)
        self._g_fn = ca.Function("g", [self.w, self.p], [self.g])
        self.build_time = time.perf_counter() - t0

    # -- assembly --------------------------------------------------------------------------

    def _add_states(self) -> None:
        """Interval-start states, controls (and the minimised peak), and the node values of
        the collocation polynomials in closed form."""
        N, nx, nu = self.N, self.nx, self.nu
        self.Xs = ca.SX.sym("X", nx, N)  # (position, rate) of each free channel at interval starts
        self.U = ca.SX.sym("U", nu, N)  # the accelerations (with linear ones: at the interval starts)
        parts = [ca.vec(self.Xs), ca.vec(self.U)]
        self.U1 = ca.SX.sym("U1", nu, N) if self.linear else None  # linear: the accelerations at the ends
        if self.linear:
            parts.append(ca.vec(self.U1))
        n_ctl = nu * (2 if self.linear else 1)  # controls per interval
        # Scaled lag states zeta_i = lambda_i z_i / U at the interval starts (unsteady model only).
        self.Zs = ca.SX.sym("Z", self.n_lag, N)
        if self.n_lag:
            parts.append(ca.vec(self.Zs))
        self.n_tangent = 0
        if self.tangent_band:
            self._band_quadratics()
            parts.append(self.Ts)
        # The minimised peak, one copy per interval chained by equalities: a single slack in
        # every peak row would make a dense Jacobian column, whose colouring alone costs more
        # than the rest of the build.
        minimised = (self.min_channel, self.min_load, self.min_state)
        self.slack = ca.SX.sym("s", 1, N) if any(m is not None for m in minimised) else None
        if self.slack is not None:
            parts.append(ca.vec(self.slack))
        self.w = ca.vertcat(*parts)
        self.n_w = self.w.numel()
        self.x_index = np.arange(nx * N).reshape(N, nx).T  # [row, interval start]
        self.u_index = nx * N + np.arange(nu * N).reshape(N, nu).T  # [row, interval]
        self.u1_index = (nx + nu) * N + np.arange(nu * N).reshape(N, nu).T if self.linear else None
        self.z_index = (nx + n_ctl) * N + np.arange(self.n_lag * N).reshape(N, self.n_lag).T  # [lag state, interval]
        self.slack_index = np.arange(self.n_w - N, self.n_w) if self.slack is not None else None
        start = (nx + n_ctl + self.n_lag) * N
        self.t_index = np.arange(start, start + self.n_tangent)
        # The variables that set the motion (interval starts and controls): the lag states follow
        # from them, and the tangent points and slacks are the limits' own, free where a row is slack.
        self.motion_index = np.arange((nx + n_ctl) * N)

        self.X = self._node_states(self.Xs, self.U)  # every node (k, j), j = 0 the interval start
        self._nodes_fn = ca.Function("nodes", [self.w], [self.X])
        self.tau_nodes = ((np.arange(N)[:, None] + self.col.tau[None, :]) / N).ravel()
        self.U_nodes = self._accel_at(self.col.tau)
        self.chan = self._channel_values(self.tau_nodes, self.X, self.U_nodes)

    def _accel_at(self, s: np.ndarray):
        """The scaled free accelerations (or jerks, with a jerk limit) at local positions ``s`` of
        every interval: (nu, N len(s)), interval by interval."""
        rep = np.repeat(np.arange(self.N), len(s)).tolist()
        if not self.linear:
            return self.U[:, rep]
        s_all = ca.repmat(ca.DM(np.tile(np.asarray(s, dtype=float), self.N)).T, self.nu, 1)
        return self.U[:, rep] * (1 - s_all) + self.U1[:, rep] * s_all

    def _add_continuity(self) -> None:
        """Periodic continuity: each interval ends where the next one starts (the last at the first)."""
        N, d = self.N, self.col.degree
        ends = ca.horzcat(*[self.X[:, k * (d + 1) : (k + 1) * (d + 1)] @ self.col.D for k in range(N)])
        self.rows.add("continuity", ends - self.Xs[:, [*range(1, N), 0]], 0.0, 0.0)

    def _edge_quadratics(self) -> dict[str, np.ndarray]:
        """The pitch-harmonic band's edges, signed (``alpha_hi`` +1, ``alpha_lo`` -1: the limit is
        sign * hdot <= sign * edge), as quadratics ``c0 + c1 s + c2 s^2`` on each interval through
        their values at s = 0, 1/2, 1: (N, 3) coefficients by edge name (scaled)."""
        N, a_max = self.N, self.ref.alpha_max
        s = np.array([0.0, 0.5, 1.0])
        lo, hi = (e.reshape(N, 3) for e in self.alpha_band(((np.arange(N)[:, None] + s) / N).ravel(), a_max))
        out = {}
        for name, edge, sign in (("alpha_hi", hi, 1.0), ("alpha_lo", lo, -1.0)):
            c2 = sign * 2 * (edge[:, 0] - 2 * edge[:, 1] + edge[:, 2])
            c1 = sign * (edge[:, 2] - edge[:, 0]) - c2
            out[name] = np.column_stack([sign * edge[:, 0], c1, c2])
        return out

    def _band_quadratics(self) -> None:
        """The pitch-harmonic band's edges as quadratics on the intervals where they bend towards
        hdot, and one tangent-point variable for each (see :meth:`_add_band_tangent_rows`)."""
        self.edge_quad = self._edge_quadratics()
        self.band_quad: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        for name, c in self.edge_quad.items():
            k = np.flatnonzero(c[:, 2] > 0)  # bending towards the line: a check at the ends is not enough
            self.band_quad[name] = (k, c[k])
        self.n_tangent = sum(k.size for k, _ in self.band_quad.values())
        self.Ts = ca.SX.sym("t", self.n_tangent)

    def _add_band_bernstein_rows(self) -> None:
        """The pitch-harmonic band between nodes, exactly, with linear accelerations: rows linear
        in the variables.

        On an interval hdot is the parabola r(s) = r0 + h u0 s + h (u1 - u0) s^2 / 2 (s in [0, 1],
        ``h`` the interval in scaled time), and so is e - r for an edge's quadratic e (signed). A
        parabola lies above the smallest of its three Bernstein coefficients: its values at the two
        ends, which the start bounds hold, and the middle one, e(0) + e'(0)/2 - (r0 + h u0 / 2),
        one row per interval and edge. Their bound is the quadratic's largest error on the interval
        (:meth:`_bernstein_margin`; at the ends too, by the start bounds: :meth:`bounds`), so the
        limit holds everywhere. The condition is sufficient, and necessary where the parabola
        follows the edge (all three coefficients alike), as it does where alpha rides its limit.
        It is conservative where the parabola only touches the edge inside an interval (its middle
        coefficient can then be negative): near a front's tightest limits, where alpha touches its
        limit at single points with the acceleration saturated, linear controls lose CT against
        constant ones at the same N (up to 4.8e-4 at N = 100 at paper-st04's six tightest limits,
        CT 0.11 to -0.098).
        """
        N, row = self.N, self.band[0]
        self.edge_quad = self._edge_quadratics()
        h = TWO_PI / N
        middle = self.Xs[row, :] + 0.5 * h * self.U[0, :]  # the free channel is the heave
        for name, sign in (("alpha_hi", 1.0), ("alpha_lo", -1.0)):
            c = self.edge_quad[name]
            self.rows.add(f"{name}_bernstein", ca.DM(c[:, 0] + 0.5 * c[:, 1]).T - sign * middle, 0.0, np.inf)

    def _edge_fit_error(self, name: str, a_max: float, per_interval: int = 64) -> np.ndarray:
        """How far the edge's quadratic (:meth:`_edge_quadratics`) exceeds the edge itself on each
        interval (N,; scaled, >= 0), its largest value on ``per_interval`` cells: by how much the
        limit's rows must keep inside it."""
        key = (f"{name}_all", float(a_max), per_interval)
        if key not in self._quad_error:
            c = self.edge_quad[name]
            s = np.arange(per_interval + 1) / per_interval
            tau = ((np.arange(self.N)[:, None] + s) / self.N).ravel()
            lo, hi = (e.reshape(self.N, -1) for e in self.alpha_band(tau, a_max))
            edge, sign = (hi, 1.0) if name == "alpha_hi" else (lo, -1.0)
            quad = c[:, :1] + c[:, 1:2] * s + c[:, 2:] * s**2
            self._quad_error[key] = np.maximum((quad - sign * edge).max(axis=1), 0.0) + 1e-12
        return self._quad_error[key]

    def _bernstein_margin(self, name: str) -> np.ndarray:
        """The Bernstein rows' and start bounds' margin (N,; scaled): the edge quadratic's fit error,
        sampled finely enough and with 0.1% to spare. The rows hold a parabola that follows the
        edge at the margin everywhere, so it touches the edge where the fit error peaks: 64 samples
        miss that peak by ~1e-3 of it (alpha over its limit by up to 5e-7 rad at N = 10), 1024 by
        ~4e-6 of it."""
        return self._edge_fit_error(name, self.ref.alpha_max, per_interval=1024) * 1.001

    def _add_band_tangent_rows(self) -> None:
        """The pitch-harmonic band between nodes, exactly, by linear-in-the-line smooth rows.

        hdot is a line on each interval, l(s) = a + b s (s in [0, 1]; a, b from the interval's
        two start states). Where the edge e bends away from it, the line inside the band at both
        ends (the start bounds) is inside throughout. Where it bends towards it (e convex, for
        the upper edge), l <= e on [0, 1] holds exactly when l lies below one of e's tangents at
        both ends: below the tangent at the point nearest to it, and a tangent of a convex
        function is below it. The tangent point t in [0, 1] is a variable and the two rows
        l(0) <= T_t(0), l(1) <= T_t(1) are smooth and define a convex set; e is the quadratic
        through its values at s = 0, 1/2, 1, and the rows' bound is the quadratic's largest
        error on the interval (:meth:`_band_quad_error`), so the limit holds everywhere.
        One tangent per interval and edge: at most two active rows for three variables, where
        checks at several points per interval made many active rows for one control.
        """
        N, row = self.N, self.band[0]
        a_all = self.Xs[row, :].T
        b_all = self.Xs[row, [*range(1, N), 0]].T - a_all
        offset = 0
        self.t_slices: dict[str, slice] = {}
        for name, sign in (("alpha_hi", 1.0), ("alpha_lo", -1.0)):
            k, c = self.band_quad[name]
            self.t_slices[name] = slice(offset, offset + k.size)
            if k.size == 0:
                continue
            t = self.Ts[offset : offset + k.size]
            offset += k.size
            a, b = sign * a_all[k.tolist()], sign * b_all[k.tolist()]
            c0, c1, c2 = c[:, 0], c[:, 1], c[:, 2]
            at_start = c0 - c2 * t**2 - a
            at_end = c0 + c1 + 2 * c2 * t - c2 * t**2 - (a + b)
            self.rows.add(name, ca.vertcat(at_start, at_end), 0.0, np.inf)

    def tangent_points(self, w: np.ndarray) -> np.ndarray:
        """The tangent points (see :meth:`_add_band_tangent_rows`) that fit the lines of ``w``:
        where each line is nearest its edge's quadratic (what a start from a trajectory needs)."""
        row, N, out = self.band[0], self.N, []
        x = w[self.x_index[row]]
        for name, sign in (("alpha_hi", 1.0), ("alpha_lo", -1.0)):
            k, c = self.band_quad[name]
            b = sign * (x[(k + 1) % N] - x[k])
            out.append(np.clip((b - c[:, 1]) / (2 * c[:, 2]), 0.0, 1.0))
        return np.concatenate(out)

    def _row_at_node(self, name: str) -> np.ndarray:
        """Interval starts (N,) that end or start an interval with a ``name`` row: the row holds
        the edge there too (its minimum over [0, 1] includes both ends), and a bound as well would
        duplicate it (two active constraints with one gradient: degenerate)."""
        has = np.zeros(self.N, dtype=bool)
        has[self.band_quad[name][0]] = True
        return has | np.roll(has, 1)

    def _band_quad_error(self, name: str, a_max: float, per_interval: int = 64) -> np.ndarray:
        """How far the edge's quadratic exceeds the edge itself on each interval of the
        ``name`` tangent rows (scaled; >= 0): what their bound must add for the limit to hold exactly."""
        return self._edge_fit_error(name, a_max, per_interval)[self.band_quad[name][0]]

    def _add_path_rows(self) -> None:
        """Path limits at every node and halfway between nodes: alpha is not polynomial and
        touches its limit between nodes, and so can rates and |h|. Their bounds are set per
        solve, less a back-off that the quality checks measure (see :meth:`constraint_bounds`)."""
        N, d, X, rows = self.N, self.col.degree, self.X, self.rows
        amax = self.ref.alpha_max
        s_mid = 0.5 * (self.col.tau + np.append(self.col.tau[1:], 1.0))
        basis_mid = self.col.basis(s_mid)  # (d+1 checks, d+1 nodes)
        X_mid = ca.horzcat(*[X[:, k * (d + 1) : (k + 1) * (d + 1)] @ basis_mid.T for k in range(N)])
        tau_mid = ((np.arange(N)[:, None] + s_mid[None, :]) / N).ravel()
        chan_mid = self._channel_values(tau_mid, X_mid, self._accel_at(s_mid))
        self.basis_mid, self.X_mid, self.chan_mid = basis_mid, X_mid, chan_mid  # the load rows check here too
        if self.band is not None:
            # |alpha| <= alpha_max as a band on one state, linear in the variables, at the interval
            # starts (variable bounds) and at a few points inside (rows): hdot is a line on each
            # interval in pitch-harmonic mode, theta a parabola in heave-harmonic mode, and the
            # band's edges are smooth. Where the state crosses an edge between check points the
            # back-off narrows the band on that interval alone, by what the dense grid measured
            # (band_excess): the limit then holds everywhere, at the price of only the intervals
            # where it binds between check points.
            row, s_in = self.band
            if self.tangent_band:
                self._add_band_tangent_rows()
            if self.bernstein_band:
                self._add_band_bernstein_rows()
            if s_in:
                basis = self.col.basis(np.array(s_in))
                vals = ca.horzcat(*[X[row, k * (d + 1) : (k + 1) * (d + 1)] @ basis.T for k in range(N)])
                self.band_tau = ((np.arange(N)[:, None] + np.array(s_in)[None, :]) / N).ravel()
                rows.add("alpha_band", vals, -np.inf, np.inf)
        else:
            rows.add("alpha", angle_of_attack(self.chan["theta"], self.chan["hdot"], self.fc.speed), -amax, amax)
            rows.add("alpha_mid", angle_of_attack(chan_mid["theta"], chan_mid["hdot"], self.fc.speed), -amax, amax)
        self.has_alpha_eff = math.isfinite(resolve_limits(self.problem, self.ref).alpha_eff)
        if self.has_alpha_eff:  # the effective angle at the three-quarter chord, where it is limited
            th, thd, hd = ca.SX.sym("th"), ca.SX.sym("thd"), ca.SX.sym("hd")
            arm = (0.75 - self.fc.pivot) * self.fc.chord
            fn = ca.Function("alpha_eff", [th, thd, hd], [effective_angle_of_attack(th, thd, hd, self.fc.speed, arm)])
            for name, ch in (("alpha_eff", self.chan), ("alpha_eff_mid", chan_mid)):
                n = self.tau_nodes.size
                rows.add(name, fn.map(n)(ch["theta"], ch["thetadot"], ch["hdot"]), -np.inf, np.inf)
        inner = np.array([k * (d + 1) + j for k in range(N) for j in range(1, d + 1)])
        self.inner = inner
        for name in self.path_limits:  # scaled positions and rates inside intervals, where limited
            ch, row = PATH_ROWS[name]
            if ch in self.channels:
                i = self.ns * self.channels.index(ch) + row
                rows.add(f"{name}_path", ca.horzcat(X[i, inner.tolist()], X_mid[i, :]), -np.inf, np.inf)

    def _add_lag(self) -> None:
        """The lag states' node values in closed form, and their periodic continuity.

        On each interval ``zeta' = lambda (w/U - zeta)`` (per second) collocated at the d points:
        ``zeta_0 C[0] + zeta_in C[1:] = h lambda (w_in/U - zeta_in)`` with ``h`` the interval's
        duration, so ``zeta_in = (h lambda w_in/U - zeta_0 C[0]) (C[1:] + h lambda I)^-1``.
        """
        self.lag_inner: list = []
        if not self.unsteady:
            return
        N, d, fc = self.N, self.col.degree, self.fc
        h = self.ref.period / N
        th, thd, hd = ca.SX.sym("th"), ca.SX.sym("thd"), ca.SX.sym("hd")
        w_fn = ca.Function("w34", [th, thd, hd], [relative_flow(fc, th, thd, hd).vn_three_quarter / fc.speed])
        inner = self.inner.tolist()
        w_hat = w_fn.map(len(inner))(*(self.chan[k][:, inner] for k in ("theta", "thetadot", "hdot")))
        ends = []
        for i, lam in enumerate(lag_rates(fc)):
            M = np.linalg.inv(self.col.C[1:, :] + h * lam * np.eye(d))
            a = -self.col.C[0, :] @ M  # zeta_in = zeta_0 a + w_in B
            B = h * lam * M
            vals, end = [], []
            for k in range(N):
                z0 = self.Zs[i, k]
                zin = z0 * ca.DM(a).T + ca.mtimes(w_hat[:, k * d : (k + 1) * d], ca.DM(B))
                vals.append(zin)
                end.append(self.col.D[0] * z0 + ca.mtimes(zin, ca.DM(self.col.D[1:])))
            self.lag_inner.append(ca.horzcat(*vals))
            ends.append(ca.horzcat(*end))
        self.rows.add("lag_continuity", ca.vertcat(*ends) - self.Zs[:, [*range(1, N), 0]], 0.0, 0.0)

    def _lag_nodes(self):
        """The lag states at every node (2, N (d+1)): interval starts and collocation points."""
        N, d = self.N, self.col.degree
        rows = []
        for i in range(self.n_lag):
            inner = self.lag_inner[i]
            rows.append(ca.horzcat(*[ca.horzcat(self.Zs[i, k], inner[:, k * d : (k + 1) * d]) for k in range(N)]))
        return ca.vertcat(*rows)

    def _symbolic_loads(self):
        """A symbol (theta, thetadot, thetaddot, hdot, hddot[, zeta1, zeta2]) and the loads per unit
        span at it, by the problem's force model (the scaled lag states zeta = lambda z / U)."""
        sym = ca.SX.sym("q", 5 + self.n_lag)
        lag = (sym[5], sym[6]) if self.unsteady else None
        ld = loads_by_model(self.fc, self.problem.model.forces, *(sym[i] for i in range(5)), lag=lag,
                            lag_scale=self.fc.speed)  # fmt: skip
        return sym, ld

    def _load_function(self) -> ca.Function:
        """(theta, thetadot, thetaddot, hdot, hddot[, zeta1, zeta2]) -> actuator force, torque and
        their powers (N, N m, W, W), by the problem's force model."""
        drive = self.drive
        sym, ld = self._symbolic_loads()
        th, thd, thdd, hd, hdd = (sym[i] for i in range(5))
        force = drive.heave_force(ld.lateral, hddot=hdd, theta=th, thetadot=thd, thetaddot=thdd)
        torque = drive.pitch_torque(ld.moment, hddot=hdd, theta=th, thetaddot=thdd)
        return ca.Function("actuators", [sym], [ca.vertcat(force, torque, force * hd, torque * thd)])

    def _add_load_rows(self) -> None:
        """Actuator force, torque and power limits, where set: nonlinear in the states, checked at
        every node, halfway between nodes and at each interval's end with its own control (the
        accelerations jump between intervals, so force and torque do too: both one-sided values
        are checked). Rows are in units of the reference loads (``load_scales``); bounds per solve."""
        limits = resolve_limits(self.problem, self.ref)
        self.load_limits = tuple(
            name for name in LOAD_LIMITS if math.isfinite(getattr(limits, name)) or name == self.min_load
        )
        if not self.load_limits:
            return
        N, d = self.N, self.col.degree
        fn = self._load_fn = self._load_function()
        keys = ("theta", "thetadot", "thetaddot", "hdot", "hddot")
        nxt = [*range(1, N), 0]
        X_end = self.Xs[:, nxt]
        chan_end = self._channel_values((np.arange(N) + 1.0) / N, X_end, self.U1 if self.linear else self.U)
        args = [ca.vertcat(*[c[k] for k in keys]) for c in (self.chan, self.chan_mid, chan_end)]
        if self.unsteady:
            Z = self._lag_nodes()
            Z_mid = ca.horzcat(*[Z[:, k * (d + 1) : (k + 1) * (d + 1)] @ self.basis_mid.T for k in range(N)])
            args = [ca.vertcat(a, z) for a, z in zip(args, (Z, Z_mid, self.Zs[:, nxt]), strict=True)]
            self._lag_fn = ca.Function("lag_nodes", [self.w], [Z])
        if self.jerk:  # the acceleration is continuous: an interval's end row is the next start's (degenerate)
            args = args[:2]
        vals = ca.horzcat(*[fn.map(int(a.shape[1]))(a) for a in args])
        # the interval each row checks: nodes and midpoints (d + 1 of each per interval), then ends
        self.load_interval = np.concatenate(
            [np.repeat(np.arange(N), d + 1)] * 2 + ([] if self.jerk else [np.arange(N)])
        )
        self.load_rows: dict = {}
        for name in self.load_limits:
            i = LOAD_LIMITS.index(name)
            self.load_rows[name] = vals[i, :] / self.load_scales[name]
            self.rows.add(f"{name}_load", self.load_rows[name], -np.inf, np.inf)

    @property
    def load_scales(self) -> dict[str, float]:
        """Reference sizes of the actuator loads (N, N m, W): q c s, q c^2 s and q c s U."""
        q = self.fc.force_scale * self.drive.span
        return {"heave_force": q, "pitch_torque": q * self.fc.chord, "heave_power": q * self.fc.speed,
                "pitch_power": q * self.fc.speed}  # fmt: skip

    def _add_quadrature(self) -> None:
        """Cycle means by the collocation quadrature, and h of zero cycle mean where h is free."""
        N, fc = self.N, self.fc
        inner = self.inner.tolist()
        self.qw = np.tile(self.col.B, N) / N
        sym, ld = self._symbolic_loads()
        integrand = ca.Function("integrand", [sym], [ca.vertcat(ld.thrust, ld.power)])
        args = ca.vertcat(
            *[self.chan[k][:, inner] for k in ("theta", "thetadot", "thetaddot", "hdot", "hddot")], *self.lag_inner
        )
        vals = integrand.map(len(inner))(args)
        qdyn = fc.force_scale
        self.ct = (vals[0, :] @ self.qw) / qdyn
        self.cp = (vals[1, :] @ self.qw) / (qdyn * fc.speed)
        self._ct_cp_fn = ca.Function("ct_cp", [self.w], [self.ct, self.cp])
        if HEAVE in self.channels:  # h has no level of its own: zero cycle mean
            self.rows.add("heave_mean", (self.chan["h"][:, inner] @ self.qw) / self.ref.h0, 0.0, 0.0)

    def _add_parameters(self) -> None:
        """The efficiency floor eta_min (CT - eta_min CP >= 0) and the weight of the control-jump
        penalty, NLP parameters so that neither needs a rebuild (and the correction's gradient)."""
        self.p = ca.SX.sym("p", 2 + (self.n_w if self.correction else 0))

    def _add_floor(self) -> None:
        """The efficiency floor (goal thrust) or the CT floor (goal efficiency), where the problem
        has one: an inactive row would still double the cost of every constraint and Hessian
        evaluation."""
        if self.goal == "thrust" and self.problem.objective.min_efficiency is not None:
            self.rows.add("floor", self.ct - self.p[0] * self.cp, 0.0, np.inf)
        elif self.goal == "efficiency" or (self.goal.startswith("min-") and self.ct_floor):
            self.rows.add("floor", self.ct, -np.inf, np.inf)

    def _add_peak_rows(self) -> None:
        """-s <= u <= s on every interval for the minimised peak s (min-peak goals)."""
        if self.slack is None:
            return
        if self.min_load is not None:  # -s <= load <= s at each load row, s that row's interval's copy
            vals, s = self.load_rows[self.min_load], self.slack[:, self.load_interval.tolist()]
            self.rows.add("peak_upper", vals - s, -np.inf, 0.0)
            if not self.min_load.endswith("power"):  # a power limit bounds the delivered side only
                self.rows.add("peak_lower", vals + s, 0.0, np.inf)
        elif self.min_state is not None and self.min_state[1] == "position":  # at nodes and halfway between
            ch, _ = self.min_state
            b0 = self.ns * self.channels.index(ch)
            vals = ca.horzcat(self.X[b0, :], self.X_mid[b0, :])
            s = self.slack[:, np.tile(np.repeat(np.arange(self.N), self.col.degree + 1), 2).tolist()]
            self.rows.add("peak_upper", vals - s, -np.inf, 0.0)
            self.rows.add("peak_lower", vals + s, 0.0, np.inf)
        else:  # an acceleration (a control, or a state with a jerk limit) or a jerk (the control)
            ch = self.min_channel or self.min_state[0]
            ui = self.channels.index(ch)
            if self.min_state is not None:
                vals = self.U[ui, :]
            else:
                vals = self.Xs[self.ns * ui + 2, :] if self.jerk else self.U[ui, :]
            slack = self.slack
            if self.linear and self.min_state is None:  # both ends of each interval
                vals, slack = ca.horzcat(vals, self.U1[ui, :]), ca.horzcat(slack, slack)
            self.rows.add("peak_upper", vals - slack, -np.inf, 0.0)
            self.rows.add("peak_lower", vals + slack, 0.0, np.inf)
        self.rows.add("peak_chain", self.slack[:, 1:] - self.slack[:, :-1], 0.0, 0.0)

    def _add_objective(self) -> None:
        # the jumps between intervals: each interval's (end) acceleration against the next one's start
        dU = (self.U1 if self.linear else self.U) - self.U[:, [*range(1, self.N), 0]]
        reg = self.p[1] * ca.sumsqr(dU)
        if self.correction:  # maximise objective + g . w
            reg = reg - ca.dot(self.p[2:], self.w)
        if self.goal == "thrust":
            self.f = -self.ct + reg
        elif self.goal == "efficiency":
            self.f = -self.ct / self.cp + reg
        else:
            self.f = self.slack[0, 0] + reg

    def nlp_dict(self) -> dict:
        """The NLP as ``casadi.nlpsol`` takes it."""
        return {"x": self.w, "f": self.f, "g": self.g, "p": self.p}

    # -- the collocation polynomials ---------------------------------------------------------

    def _node_states(self, Xs, U):
        """Scaled states at every node (k, j) from the interval starts ``Xs`` and controls ``U``:
        the solution of each interval's (linear) collocation equations."""
        N, d = self.N, self.col.degree
        h = TWO_PI / N  # d(scaled state)/d(local time) = h * (scaled rhs)
        rep = np.repeat(np.arange(N), d + 1).tolist()
        row = lambda coeff: ca.DM(np.tile(coeff, N)).T  # the same coefficients in every interval
        out = []
        for i in range(self.nu):
            b0 = self.ns * i
            p0, r0, u = Xs[b0, rep], Xs[b0 + 1, rep], U[i, rep]
            if self.jerk:  # the scaled jerk is d(scaled accel)/d(omega t), as the other states
                A, B, C = self.col.condensed_triple()
                a0 = Xs[b0 + 2, rep]
                out.append(p0 + row(h * A) * r0 + row(h**2 * B) * a0 + row(h**3 * C) * u)
                out.append(r0 + row(h * A) * a0 + row(h**2 * B) * u)
                out.append(a0 + row(h * A) * u)
            elif self.linear:
                a, A0, A1, B0, B1 = self.col.condensed_linear()
                u1 = self.U1[i, rep]
                out.append(p0 + row(h * a) * r0 + row(h**2 * B0) * u + row(h**2 * B1) * u1)
                out.append(r0 + row(h * A0) * u + row(h * A1) * u1)
            else:
                a, b = self.col.condensed()
                out.append(p0 + row(h * a) * r0 + row(h**2 * b) * u)
                out.append(r0 + row(h * a) * u)
        return ca.vertcat(*out)

    def nodes(self, w: np.ndarray) -> np.ndarray:
        """Scaled states at every node (k, j) of a solution: shape (states, N (d+1))."""
        return np.array(self._nodes_fn(w))

    def _channel_values(self, tau: np.ndarray, X, U_at, prescribed: dict[str, np.ndarray] | None = None) -> dict:
        """h, hdot, hddot, theta, thetadot, thetaddot (SI) at phases ``tau``.

        Free channels come from the scaled states ``X`` and controls ``U_at`` (one column per
        tau); prescribed ones are the reference harmonic motion (``prescribed``: its values at
        ``tau``, computed before; copies are returned).
        """
        out = {}
        for ch in (HEAVE, PITCH):
            if ch in self.channels:
                i = self.channels.index(ch)
                s0, s1, s2 = self.scales[ch.name]
                b0 = self.ns * i
                if self.jerk:
                    vals = (s0 * X[b0, :], s1 * X[b0 + 1, :], s2 * X[b0 + 2, :])
                    out[ch.jerk] = s2 * self.ref.omega * U_at[i, :]
                else:
                    vals = (s0 * X[b0, :], s1 * X[b0 + 1, :], s2 * U_at[i, :])
            elif prescribed is not None:
                vals = tuple(prescribed[key].reshape(1, -1).copy() for key in ch.keys)
            else:
                vals = tuple(np.reshape(v, (1, -1)) for v in ch.reference_motion(self.ref, tau))
            out.update(zip(ch.keys, vals, strict=True))
        return out

    # -- bounds ----------------------------------------------------------------------------

    def _channel_limits(self, limits: Limits, backoff: dict[str, float]) -> dict[str, tuple[float, float, float]]:
        """(position, rate, acceleration) limits per free channel in scaled units, path ones less back-off."""
        bo = lambda name: backoff.get(name, 0.0)
        si = {
            "heave": (
                limits.heave_amplitude - bo("heave_amplitude"),
                limits.heave_rate - bo("heave_rate"),
                limits.heave_accel,
            ),
            "pitch": (
                limits.pitch_amplitude - bo("pitch_amplitude"),
                limits.pitch_rate - bo("pitch_rate"),
                limits.pitch_accel,
            ),
        }
        return {
            ch.name: tuple(v / s for v, s in zip(si[ch.name], self.scales[ch.name], strict=True))
            for ch in self.channels
        }

    def bounds(self, limits: Limits, backoff: dict[str, float] | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Variable bounds (scaled) for ``limits``.

        ``backoff`` (SI, by limit name, and ``alpha`` in rad) tightens the path limits,
        which the NLP imposes at nodes and check points only, by what the dense grid
        showed them to exceed between those points.
        """
        backoff = backoff or {}
        for name, (ch, _) in PATH_ROWS.items():
            if math.isfinite(getattr(limits, name)) and name not in self.path_limits and ch in self.channels:
                raise ValueError(f"this NLP was built without {name} checks between nodes: build it with that limit")
        lbx = np.full(self.n_w, -np.inf)
        ubx = np.full(self.n_w, np.inf)
        lim = self._channel_limits(limits, backoff)
        for i, ch in enumerate(self.channels):
            for row in range(self.ns):  # with a jerk limit, the acceleration (row 2) is a state
                idx = self.x_index[self.ns * i + row]
                lbx[idx], ubx[idx] = -lim[ch.name][row], lim[ch.name][row]
            if not self.jerk and math.isfinite(limits.jerk(ch)):
                raise ValueError(f"this NLP was built without a jerk limit: build it with {ch.jerk_limit} set")
            u = limits.jerk(ch) / (self.scales[ch.name][2] * self.ref.omega) if self.jerk else lim[ch.name][2]
            lbx[self.u_index[i]], ubx[self.u_index[i]] = -u, u
            if self.linear:
                lbx[self.u1_index[i]], ubx[self.u1_index[i]] = -u, u
        if self.mode == "free":
            # Phase fixing: the cycle starts at an upward zero crossing of h.
            lbx[self.x_index[0, 0]] = ubx[self.x_index[0, 0]] = 0.0
            lbx[self.x_index[1, 0]] = 0.0
        if self.band is not None:  # the alpha band at the interval starts
            idx = self.x_index[self.band[0]]
            lo, hi, _, _ = self.band_edges(self.ref.alpha_max, self._band_backoff(backoff))
            if self.tangent_band:  # a start with a row on either side is held by that row
                lo, hi = (
                    np.where(self._row_at_node("alpha_lo"), -np.inf, lo),
                    np.where(self._row_at_node("alpha_hi"), np.inf, hi),
                )
            if self.bernstein_band:  # a start is an end of two intervals: inside both one's quadratics
                fit = {n: self._bernstein_margin(n) for n in ("alpha_lo", "alpha_hi")}
                lo = lo + np.maximum(fit["alpha_lo"], np.roll(fit["alpha_lo"], 1))
                hi = hi - np.maximum(fit["alpha_hi"], np.roll(fit["alpha_hi"], 1))
            lbx[idx], ubx[idx] = np.maximum(lbx[idx], lo), np.minimum(ubx[idx], hi)
        if self.slack_index is not None:
            lbx[self.slack_index] = 0.0
        lbx[self.t_index], ubx[self.t_index] = 0.0, 1.0
        return lbx, ubx

    def band_edges(self, a_max: float, local: np.ndarray | None = None) -> tuple[np.ndarray, ...]:
        """The band's edges (scaled) at the interval starts, ``lo_start, hi_start`` (N,), and at the
        check points inside, ``lo_in, hi_in`` (N, points); ``local`` (N,) narrows the band on
        each interval (its start, its check points and its end) by that interval's own back-off."""
        N, s_in = self.N, self.band[1]
        nodes = np.array([0.0, *s_in])
        tau = (np.arange(N)[:, None] + nodes[None, :]) / N
        lo, hi = (e.reshape(N, -1) for e in self.alpha_band(tau.ravel(), a_max))
        if local is not None:
            node = np.maximum(local, np.roll(local, 1))  # a start also ends the interval before
            lo, hi = (
                lo + np.column_stack([node, *[local] * len(s_in)]),
                hi - np.column_stack([node, *[local] * len(s_in)]),
            )
        return lo[:, 0], hi[:, 0], lo[:, 1:], hi[:, 1:]

    def band_excess(
        self, w: np.ndarray, a_max: float, per_interval: int, states: dict[str, np.ndarray] | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """How far the banded state crosses the band on each interval (N,; <= 0 inside), on a
        closed grid of ``per_interval`` cells per interval: in the state's scaled units (what a
        back-off must take off the band) and as the excess of |alpha| over ``a_max`` (rad).
        ``states``: ``dense(w, per_interval, closed=True)``'s, where the caller has them already."""
        st = self.dense(w, per_interval, closed=True)[1] if states is None else states
        tau = ((np.arange(self.N)[:, None] + np.arange(per_interval + 1)[None, :] / per_interval) / self.N).ravel()
        lo, hi = self.alpha_band(tau, a_max)
        row, ch = self.band[0], (HEAVE if self.mode == "pitch-harmonic" else PITCH)
        value = st[ch.keys[row]] / self.scales[ch.name][row]
        state = np.max(np.maximum(value - hi, lo - value).reshape(self.N, -1), axis=1)
        alpha = np.max((np.abs(st["alpha"]) - a_max).reshape(self.N, -1), axis=1)
        return state, alpha

    def _band_backoff(self, backoff: dict) -> np.ndarray | None:
        """The band's back-off per interval (scaled), from ``backoff["alpha_band"]``."""
        local = backoff.get("alpha_band")
        return None if local is None else np.asarray(local, dtype=float)

    def alpha_band(self, tau: np.ndarray, a_max: float) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper edges of the band |alpha| <= ``a_max`` on the banded state at phases
        ``tau``, scaled: hdot in pitch-harmonic mode, theta in heave-harmonic mode."""
        U = self.fc.speed
        if self.mode == "pitch-harmonic":
            theta = self.ref.pitch(tau)[0]
            s = self.scales["heave"][1]
            return U * np.tan(theta - a_max) / s, U * np.tan(theta + a_max) / s
        phi = np.arctan(self.ref.heave(tau)[1] / U)
        s = self.scales["pitch"][0]
        return (phi - a_max) / s, (phi + a_max) / s

    def constraint_bounds(
        self, limits: Limits, floor: float | None, backoff: dict[str, float] | None = None
    ) -> tuple[np.ndarray, np.ndarray, float]:
        """Constraint bounds (path limits less back-off) and the efficiency-floor parameter."""
        backoff = backoff or {}
        lbg, ubg, sl = self.lbg.copy(), self.ubg.copy(), self.rows.slices
        a_max = self.ref.alpha_max - backoff.get("alpha", 0.0)
        if self.band is not None:
            local = self._band_backoff(backoff)
            if "alpha_band" in sl:
                _, _, lo, hi = self.band_edges(self.ref.alpha_max, local)
                lbg[sl["alpha_band"]], ubg[sl["alpha_band"]] = lo.ravel(), hi.ravel()
            for name in ("alpha_hi", "alpha_lo"):
                if name in sl:
                    k = self.band_quad[name][0]
                    bound = self._band_quad_error(name, self.ref.alpha_max) + (0.0 if local is None else local[k])
                    lbg[sl[name]] = np.tile(bound, 2)
                if f"{name}_bernstein" in sl:
                    bound = self._bernstein_margin(name) + (0.0 if local is None else local)
                    lbg[sl[f"{name}_bernstein"]] = bound
        else:
            for name in ("alpha", "alpha_mid"):
                lbg[sl[name]], ubg[sl[name]] = -a_max, a_max
        if "alpha_eff" in sl:
            e_max = limits.alpha_eff - backoff.get("alpha_eff", 0.0)
            for name in ("alpha_eff", "alpha_eff_mid"):
                lbg[sl[name]], ubg[sl[name]] = -e_max, e_max
        lim = self._channel_limits(limits, backoff)
        for name in self.path_limits:
            ch, row = PATH_ROWS[name]
            if ch in self.channels:
                rows = sl[f"{name}_path"]
                lbg[rows], ubg[rows] = -lim[ch.name][row], lim[ch.name][row]
        for name in LOAD_LIMITS:
            value = getattr(limits, name)
            if math.isfinite(value) and name not in self.load_limits:
                raise ValueError(f"this NLP was built without {name} rows: build it with that limit")
            if name in self.load_limits:
                bound = (value - backoff.get(name, 0.0)) / self.load_scales[name]
                rows = sl[f"{name}_load"]
                # a power limit bounds the power the drive delivers; what the foil gives back is free
                lbg[rows], ubg[rows] = (-np.inf if name.endswith("power") else -bound), bound
        p = 0.0
        if floor is not None and "floor" not in sl:
            raise ValueError(f"goal {self.goal!r} of a problem without a floor: this NLP has no floor constraint")
        if "floor" in sl:
            if self.goal == "thrust":
                if floor is None:
                    lbg[sl["floor"]] = -np.inf
                else:
                    p = float(floor)
            else:
                lbg[sl["floor"]] = -np.inf if floor is None else floor
        return lbg, ubg, p

    # -- packing and unpacking ---------------------------------------------------------------

    def solve_data(
        self,
        limits: Limits,
        floor: float | None = None,
        backoff: dict[str, float] | None = None,
        box: tuple[np.ndarray, np.ndarray] | None = None,
        regularization: float | None = None,
        correction: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, list[float]]:
        """What any solver of this NLP needs besides a start: ``lbx, ubx`` (the variable bounds,
        within ``box`` where a trust region is given), ``lbg, ubg`` and the parameters ``p`` (the
        floor, the control-jump weight, default ``regularization`` of the NLP, and ``correction``
        where the NLP has one)."""
        lbx, ubx = self.bounds(limits, backoff)
        if box is not None:
            lbx, ubx = np.maximum(lbx, box[0]), np.minimum(ubx, box[1])
        lbg, ubg, eta_min = self.constraint_bounds(limits, floor, backoff)
        p = [eta_min, self.regularization if regularization is None else float(regularization)]
        if self.correction:
            p += list(np.zeros(self.n_w) if correction is None else correction)
        return lbx, ubx, lbg, ubg, p

    def ct_cp(self, w: np.ndarray) -> tuple[float, float]:
        """CT and CP of the NLP's own quadrature at ``w``."""
        ct, cp = self._ct_cp_fn(w)
        return float(ct), float(cp)

    def pack(self, traj_t: np.ndarray, traj: dict[str, np.ndarray], slack: float | None = None) -> np.ndarray:
        """Initial point from a trajectory sampled over one cycle (SI; periodic interpolation).

        Constant controls take the mean of the sampled acceleration at each interval's collocation
        points; linear ones the line through its samples at a quarter and three quarters of it.
        """
        period = self.ref.period
        w = np.zeros(self.n_w)
        t_nodes = self.tau_nodes * period
        t_starts = np.arange(self.N) / self.N * period
        for i, ch in enumerate(self.channels):
            scales = self.scales[ch.name]
            for row in range(self.ns):
                vals = np.interp(t_starts, traj_t, traj[ch.keys[row]], period=period)
                w[self.x_index[self.ns * i + row]] = vals / scales[row]
            if self.jerk:  # the jerk that joins the accelerations at the interval starts
                a = w[self.x_index[self.ns * i + 2]]
                w[self.u_index[i]] = (np.roll(a, -1) - a) / (TWO_PI / self.N)
            elif self.linear:  # strictly inside the interval: a Radau point at its end would read the jump
                t_in = t_starts[:, None] + np.array([0.25, 0.75]) * period / self.N
                a1, a3 = np.interp(t_in, traj_t, traj[ch.accel], period=period).T  # u at 1/4 and 3/4
                w[self.u_index[i]] = (1.5 * a1 - 0.5 * a3) / scales[2]
                w[self.u1_index[i]] = (1.5 * a3 - 0.5 * a1) / scales[2]
            else:
                acc = np.interp(t_nodes, traj_t, traj[ch.accel], period=period).reshape(self.N, -1)
                w[self.u_index[i]] = acc[:, 1:].mean(axis=1) / scales[2]
        if self.slack_index is not None and self.min_load is not None:
            w[self.slack_index] = slack if slack is not None else self._load_peak_of(w)
        elif self.slack_index is not None and self.min_state is not None:
            ch, kind = self.min_state
            i = self.channels.index(ch)
            idx = self.u_index[i] if kind == "jerk" else self.x_index[self.ns * i]
            w[self.slack_index] = slack if slack is not None else np.max(np.abs(w[idx]))
        elif self.slack_index is not None:
            w[self.slack_index] = slack if slack is not None else np.max(np.abs(w[self.accel_index(self.min_channel)]))
        if self.unsteady:  # the lag states of the sampled motion, solved periodically
            fc = self.fc
            vn = relative_flow(fc, traj["theta"], traj["thetadot"], traj["hdot"]).vn_three_quarter
            for i, lam in enumerate(lag_rates(fc)):
                zeta = periodic_lag(traj_t, np.asarray(vn, dtype=float), period, lam) / fc.speed
                w[self.z_index[i]] = np.interp(t_starts, traj_t, zeta, period=period)
        if self.n_tangent:
            w[self.t_index] = self.tangent_points(w)
        return w

    def _load_peak_of(self, w: np.ndarray) -> float:
        """The minimised load's peak (scaled) at the start ``w`` (slack entries not yet set)."""
        w = w.copy()
        w[self.slack_index] = 0.0
        g = np.array(self._g_fn(w, np.zeros(self.p.numel()))).ravel()[self.rows.slices[f"{self.min_load}_load"]]
        return float(np.max(g) if self.min_load.endswith("power") else np.max(np.abs(g)))

    def slack_value(self, w: np.ndarray) -> float:
        """The minimised peak (SI) of a min-peak solution."""
        assert self.slack_index is not None
        if self.min_load is not None:
            return float(w[self.slack_index[0]] * self.load_scales[self.min_load])
        if self.min_state is not None:
            ch, kind = self.min_state
            s0, _, s2 = self.scales[ch.name]
            return float(w[self.slack_index[0]] * (s2 * self.ref.omega if kind == "jerk" else s0))
        return float(w[self.slack_index[0]] * self.scales[self.min_channel.name][2])

    def peak_accels(self, w: np.ndarray) -> dict[str, float]:
        """Peak acceleration of each channel (SI): exact for the free ones (piecewise constant or
        linear), the reference motion's for the prescribed one."""
        out = {}
        for ch in (HEAVE, PITCH):
            if ch in self.channels:  # piecewise constant, or piecewise linear: the extremes are in w
                out[ch.name] = float(np.max(np.abs(w[self.accel_index(ch)]))) * self.scales[ch.name][2]
            else:
                out[ch.name] = ch.reference_peak(self.ref)
        return out

    def dense(self, w: np.ndarray, per_interval: int, closed: bool = False) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """States on a uniform grid of ``per_interval`` cells per mesh interval.

        By default at the cell midpoints (a uniform midpoint grid over the cycle); with
        ``closed`` at the ``per_interval + 1`` cell edges of each interval, both ends included.
        Returns times (s) and ``h, hdot, hddot, theta, thetadot, thetaddot, alpha`` (SI, rad),
        from the collocation polynomials and the controls.
        """
        key = (per_interval, closed)
        if key not in self._grids:  # every check of every solve samples the same few grids
            if closed:
                s = np.arange(per_interval + 1) / per_interval
            else:
                s = (np.arange(per_interval) + 0.5) / per_interval
            self._grids[key] = self._grid(np.repeat(np.arange(self.N), s.size), np.tile(s, self.N))
        tau, st = self._states_on(w, self._grids[key])
        return tau * self.ref.period, st

    def states_at(self, w: np.ndarray, k: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """States at local positions ``s`` in [0, 1] of mesh intervals ``k`` (arrays of one shape).

        Returns the phases ``tau = (k + s) / N`` and ``h, hdot, hddot, theta, thetadot,
        thetaddot, alpha, alpha_eff`` (SI, rad) there, from the collocation polynomials and the
        controls, piecewise constant or linear (at ``s = 1`` the interval's own: the left limit).
        """
        return self._states_on(w, self._grid(k, s))

    def _grid(self, k: np.ndarray, s: np.ndarray) -> _Grid:
        k, s = np.asarray(k, dtype=int).ravel(), np.asarray(s, dtype=float).ravel()
        tau = (k + s) / self.N
        prescribed = {key: np.asarray(v).ravel() for ch in (HEAVE, PITCH) if ch not in self.channels
                      for key, v in zip(ch.keys, ch.reference_motion(self.ref, tau), strict=True)}  # fmt: skip
        return _Grid(k, s, tau, self.col.basis(s), prescribed)

    def _states_on(self, w: np.ndarray, grid: _Grid) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """:meth:`states_at` on a grid."""
        k, s, tau = grid.k, grid.s, grid.tau
        d = self.col.degree
        X = self.nodes(w).reshape(self.nx, self.N, d + 1)
        Xd = np.einsum("mr,xmr->xm", grid.basis, X[:, k, :])
        Ud = w[self.u_index][:, k]
        if self.linear:
            Ud = Ud * (1 - s) + w[self.u1_index][:, k] * s
        st = {key: np.asarray(v).ravel() for key, v in self._channel_values(tau, Xd, Ud, grid.prescribed).items()}
        st["alpha"] = angle_of_attack(st["theta"], st["hdot"], self.fc.speed)
        arm = (0.75 - self.fc.pivot) * self.fc.chord
        st["alpha_eff"] = effective_angle_of_attack(st["theta"], st["thetadot"], st["hdot"], self.fc.speed, arm)
        if self.load_limits:  # the actuators' loads, from the NLP's own lag polynomials where unsteady
            args = [st[k] for k in ("theta", "thetadot", "thetaddot", "hdot", "hddot")]
            if self.unsteady:
                Z = np.array(self._lag_fn(w)).reshape(self.n_lag, self.N, d + 1)
                args += list(np.einsum("mr,xmr->xm", grid.basis, Z[:, k, :]))
            vals = np.array(self._load_fn.map(s.size)(np.vstack(args)))
            for i, name in enumerate(LOAD_LIMITS):
                st[name] = vals[i]
            for name in ("heave_power", "pitch_power"):  # what the power limits bound
                st[f"{name}_delivered"] = np.maximum(st[name], 0.0)
        return tau, st

    # -- multipliers -------------------------------------------------------------------------

    def accel_index(self, ch: Channel) -> np.ndarray:
        """Where a free channel's scaled acceleration is in ``w``: the controls (one per interval,
        or with linear ones its two ends: the extremes), or with a jerk limit the acceleration
        states at the interval starts."""
        i = self.channels.index(ch)
        if self.linear:
            return np.concatenate([self.u_index[i], self.u1_index[i]])
        return self.x_index[self.ns * i + 2] if self.jerk else self.u_index[i]

    def control_multipliers(self, lam_x: np.ndarray, w: np.ndarray, ch: Channel, jerk: bool = False) -> float:
        """Sum over intervals of the bound multipliers of a channel's acceleration (or, with
        ``jerk``, of its jerk control), signed by the side that is active: d(objective)/d(limit),
        in the NLP's scaled units."""
        idx = self.u_index[self.channels.index(ch)] if jerk else self.accel_index(ch)
        return float(np.sum(lam_x[idx] * np.sign(w[idx])))

    def state_multipliers(
        self, w: np.ndarray, lam_x: np.ndarray, lam_g: np.ndarray, name: str, limit: float = np.inf
    ) -> float:
        """As :meth:`control_multipliers`, for a state limit (``heave_rate``, ``pitch_rate``,
        ``heave_amplitude``, ``pitch_amplitude``): its bounds at the interval starts and its
        constraints inside the intervals (collocation and check points). Where the alpha band
        bounds the same start state (theta in heave-harmonic mode), a start nearer the band's
        edge than the limit ``limit`` (scaled) holds the band's multiplier and is left out."""
        ch, row = PATH_ROWS[name]
        idx = self.x_index[self.ns * self.channels.index(ch) + row]
        lam = lam_x[idx]
        if self.band is not None and self.mode == "heave-harmonic" and ch is PITCH and row == self.band[0]:
            lo, hi, _, _ = self.band_edges(self.ref.alpha_max)
            to_edge = np.minimum(np.abs(w[idx] - lo), np.abs(w[idx] - hi))
            lam = np.where(to_edge < np.abs(np.abs(w[idx]) - limit), 0.0, lam)
        total = np.sum(lam * np.sign(w[idx]))
        sl = self.rows.slices[f"{name}_path"]
        gv = np.array(self._g_fn(w, np.zeros(self.p.numel()))).ravel()[sl]
        total += np.sum(lam_g[sl] * np.sign(gv))
        return float(total)

    def row_multipliers(self, w: np.ndarray, lam_g: np.ndarray, rows: str) -> float:
        """Sum of the multipliers of a group of limit rows, signed by the side that is active."""
        sl = self.rows.slices[rows]
        gv = np.array(self._g_fn(w, np.zeros(self.p.numel()))).ravel()[sl]
        return float(np.sum(lam_g[sl] * np.sign(gv)))


def peak_goal(ch: Channel | str) -> Goal:
    """The goal that minimises the peak acceleration of channel ``ch``."""
    ch = channel(ch) if isinstance(ch, str) else ch
    return "min-heave-accel" if ch is HEAVE else "min-pitch-accel"  # type: ignore[return-value]
