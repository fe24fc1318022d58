"""foilopt's NLP in stage form, the form fatrop's structure detection reads (a Riccati recursion
runs forward through the stages, so no row may join stages other than neighbours, and the
objective must be a sum of stage terms). :class:`StageForm` keeps the NLP's rows, bounds and
objective; what it changes:

- **the periodic wrap-round**: the last interval ends at a new final state ``x_N`` instead of at
  the first start; the first start (and lag states) are carried along as constant states
  ``c_k`` and the last stage closes ``x_N = c_N``;
- **the zero-mean heave row**, a sum over all intervals: an accumulator state ``m_k`` (``m_0 = 0``,
  ``m_{k+1} = m_k + `` the interval's quadrature, ``m_N = 0``);
- **the control-jump penalty**, which joins neighbouring controls and the last with the first:
  a state ``p_k`` holding the previous control (``p_0``, which has none, pinned to 0) and a
  constant state ``q_k`` holding the first;
- **rows that read the next interval's start** (the exact tangent band rows, the load rows at
  interval ends): that start is replaced by the interval's end, which the continuity rows make
  equal at every feasible point.

Everything else (band and path rows, loads, the lag model, bounds and back-off) is the NLP's own
expression. Only thrust goals without a floor or correction term are handled (anything else
raises :class:`ValueError`). ``tests/test_stagewise.py`` checks the stage form against the NLP.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from foilopt.ocp.nlp import CycleNLP


def handles(nlp: CycleNLP) -> bool:
    """Whether :class:`StageForm` can rewrite ``nlp``: a thrust goal, no floor, no correction term,
    piecewise-constant controls."""
    return nlp.goal == "thrust" and not nlp.correction and "floor" not in nlp.rows.slices and not nlp.linear


class StageForm:
    """A :class:`CycleNLP` in stage order: ``x`` (variables), ``f``, ``g``, ``p`` and the
    ``equality`` flags, with the maps between its variables and the NLP's ``w``."""

    def __init__(self, nlp: CycleNLP) -> None:
        if not handles(nlp):
            raise ValueError(
                f"the stage form handles goal 'thrust' without an efficiency floor or model correction, with "
                f"constant controls, only (got goal {nlp.goal!r}, floor {'floor' in nlp.rows.slices}, "
                f"correction {nlp.correction}, control {nlp.problem.solver.control!r})"
            )
        self.nlp = nlp
        N, nu, d = nlp.N, nlp.nu, nlp.col.degree
        sl, g, w = nlp.rows.slices, nlp.g, nlp.w
        Xs, Zs = nlp.Xs, nlp.Zs
        nst = nlp.nx + nlp.n_lag  # the NLP's own states per stage

        # Which stage owns each variable, and which are states.
        stage = np.full(nlp.n_w, -1)
        is_state = np.zeros(nlp.n_w, dtype=bool)
        for idx, state in ((nlp.x_index, True), (nlp.u_index, False), (nlp.z_index, True)):
            if idx.size:
                stage[idx] = np.arange(N)[None, :].repeat(idx.shape[0], axis=0)
                is_state[idx] = state
        if nlp.n_tangent:
            stage[nlp.t_index] = np.concatenate([nlp.band_quad[n][0] for n in ("alpha_hi", "alpha_lo")])
        assert (stage >= 0).all(), "every variable belongs to one interval"

        # Each interval's end (states, lag states) as expressions of its start and control.
        ends = ca.horzcat(*[nlp.X[:, k * (d + 1) : (k + 1) * (d + 1)] @ nlp.col.D for k in range(N)])
        nxt = [*range(1, N), 0]
        if nlp.n_lag:  # the lag rows are ends - Zs[:, nxt]; SX simplifies (a - z) + z to a, so the ends
            # no longer read the next start (if they did, fatrop would refuse the structure, loudly)
            lag = sl["lag_continuity"]
            ends = ca.vertcat(ends, ca.reshape(g[lag.start : lag.stop], nlp.n_lag, N) + Zs[:, nxt])
        starts = ca.vertcat(Xs, Zs) if nlp.n_lag else Xs
        quad = None
        if "heave_mean" in sl:  # the mean row, split by interval
            hq = (nlp.chan["h"][:, nlp.inner.tolist()] / nlp.ref.h0) * ca.DM(nlp.qw).T
            quad = [ca.sum2(hq[:, k * d : (k + 1) * d]) for k in range(N)]
        coupled = {r for name in ("continuity", "lag_continuity", "heave_mean") if name in sl
                   for r in range(sl[name].start, sl[name].stop)}  # fmt: skip

        # Every other row to the one stage it belongs to (reading, at most, the next start).
        rows_of: list[list[int]] = [[] for _ in range(N)]
        reads_next = [False] * N
        deps: list[list[int]] = [[] for _ in range(g.numel())]
        for r, c in zip(*ca.jacobian_sparsity(g, w).get_triplet(), strict=True):
            deps[r].append(c)
        for r in range(g.numel()):
            if r in coupled:
                continue
            cols = np.array(deps[r], dtype=int)
            owners = set(stage[cols].tolist())
            if len(owners) == 1:
                rows_of[owners.pop()].append(r)
                continue
            k = next((k for k in owners if owners - {k} == {(k + 1) % N}
                      and is_state[cols[stage[cols] != k]].all()), None)  # fmt: skip
            if k is None:
                raise ValueError(f"stage form: row {r} joins intervals {sorted(owners)}")
            rows_of[k].append(r)
            reads_next[k] = True

        # Augmented states: the final start, the carried first start, the mean, previous and first controls.
        x_end = ca.SX.sym("x_N", nst)
        c = [ca.SX.sym(f"c{k}", nst) for k in range(N + 1)]
        m = [ca.SX.sym(f"m{k}", 1 if quad is not None else 0) for k in range(N + 1)]
        prev = [ca.SX.sym(f"p{k}", nu) for k in range(N + 1)]
        first = [ca.SX.sym(f"q{k}", nu) for k in range(N + 1)]

        parts, self.w_pos, size = [], np.full(nlp.n_w, -1), 0

        def put(expr, index=None) -> None:
            nonlocal size
            n = int(expr.numel())
            parts.append(expr)
            if index is not None:
                self.w_pos[np.asarray(index, dtype=int)] = size + np.arange(n)
            size += n

        for k in range(N + 1):
            if k < N:
                own = [*nlp.x_index[:, k], *(nlp.z_index[:, k] if nlp.n_lag else [])]
                put(w[own], own)
            else:
                put(x_end)
            put(ca.vertcat(c[k], m[k], prev[k], first[k]))
            if k < N:
                ctl = [*nlp.u_index[:, k], *(nlp.t_index[stage[nlp.t_index] == k] if nlp.n_tangent else [])]
                put(w[ctl], ctl)
        assert (self.w_pos >= 0).all()

        # row_of: the NLP row a row is (-1: a new row, an equality at 0). fatrop fixes which rows are
        # equalities when its solver is made: the NLP's own rows are those its default bounds make so.
        exprs, self.row_of, equality = [], [], []

        def row(expr, source=None) -> None:
            exprs.append(expr)
            n = int(expr.numel())
            self.row_of += list(source) if source is not None else [-1] * n
            equality.extend([True] * n if source is None else [bool(nlp.lbg[i] == nlp.ubg[i]) for i in source])

        for k in range(N):
            nxt_start = starts[:, k + 1] if k < N - 1 else x_end
            step = ca.vertcat(ends[:, k], c[k], (m[k] + quad[k]) if quad is not None else m[k], nlp.U[:, k], first[k])
            row(ca.vertcat(nxt_start, c[k + 1], m[k + 1], prev[k + 1], first[k + 1]) - step)  # x_{k+1} = F(x_k, u_k)
            if k == 0:
                row(ca.vertcat(c[0] - starts[:, 0], m[0], prev[0], first[0] - nlp.U[:, 0]))
            if rows_of[k]:
                e = g[rows_of[k]]
                if reads_next[k]:
                    e = ca.substitute([e], [starts[:, (k + 1) % N]], [ends[:, k]])[0]
                row(e, rows_of[k])
        row(ca.vertcat(x_end - c[N], m[N]))

        jumps = sum(ca.sumsqr(prev[k] - nlp.U[:, k]) for k in range(1, N)) + ca.sumsqr(prev[N] - first[N])
        self.x, self.g, self.p = ca.vertcat(*parts), ca.vertcat(*exprs), nlp.p
        self.f = -nlp.ct + nlp.p[1] * jumps
        self.equality = np.array(equality)
        self.row_of = np.array(self.row_of)
        # w -> the stage variables: the augmented states are what they carry at a feasible point.
        acc = [ca.SX.zeros(m[0].numel())]
        for k in range(N):
            acc.append(acc[-1] + (quad[k] if quad is not None else 0))
        values = [starts[:, 0], *[starts[:, 0]] * (N + 1), *acc, ca.SX.zeros(nu),
                  *[nlp.U[:, k - 1] for k in range(1, N + 1)], *[nlp.U[:, 0]] * (N + 1)]  # fmt: skip
        full = ca.substitute([self.x], [x_end, *c, *m, *prev, *first], values)[0]
        self._to_stage = ca.Function("to_stage", [w], [full])

    def to_stage(self, w: np.ndarray) -> np.ndarray:
        """The stage variables of a point ``w`` of the NLP."""
        return np.array(self._to_stage(w)).ravel()

    def to_w(self, x) -> np.ndarray:
        """The NLP's ``w`` from the stage variables."""
        return np.asarray(x).ravel()[self.w_pos]

    def bounds(self, lbx_w, ubx_w, lbg_w, ubg_w) -> tuple[np.ndarray, ...]:
        """Variable and row bounds of the stage form from the NLP's (new rows are equalities)."""
        lbx, ubx = np.full(self.x.numel(), -np.inf), np.full(self.x.numel(), np.inf)
        lbx[self.w_pos], ubx[self.w_pos] = lbx_w, ubx_w
        lbg, ubg = np.zeros(self.row_of.size), np.zeros(self.row_of.size)
        own = self.row_of >= 0
        lbg[own], ubg[own] = lbg_w[self.row_of[own]], ubg_w[self.row_of[own]]
        if ((lbg == ubg) != self.equality).any():
            raise ValueError("these bounds make a row an equality that the solver was made with as an inequality")
        return lbx, ubx, lbg, ubg

    def solver(
        self, tol: float, max_iter: int = 3000, mu_init: float = 1e-5, like: ca.Function | None = None
    ) -> ca.Function:
        """fatrop on the stage form (structure detected; ``mu_init`` 1e-5 by default, its best
        setting for a warm primal start here), to the given tolerance. ``like``: another fatrop
        solver of this stage form, whose derivative functions this one reuses (a third of the
        creation time)."""
        opts = {"expand": True, "print_time": False, "structure_detection": "auto",
                "fatrop": {"print_level": 0, "tol": tol, "mu_init": mu_init, "max_iter": max_iter}}  # fmt: skip
        opts["equality"] = [bool(e) for e in self.equality]
        if like is not None:
            opts["cache"] = {name: like.get_function(name) for name in like.get_function()}
        return ca.nlpsol("fatrop", "fatrop", {"x": self.x, "f": self.f, "g": self.g, "p": self.p}, opts)
