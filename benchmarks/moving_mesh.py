"""Would a mesh whose nodes move (interval lengths as NLP variables) reach the mesh tolerance at
N = 100 where foilopt's fixed uniform mesh needs N = 200 to 400? A prototype, for the paper-st04
front only (quasi-steady, pitch-harmonic, the heave-acceleration limit and the alpha band); not
foilopt's transcription and not a test.

    python benchmarks/moving_mesh.py                    # constant controls, N = 25, 50, 100
    python benchmarks/moving_mesh.py --control linear   # under 1 min each on one core
    python benchmarks/moving_mesh.py --control linear --band backoff --no-write   # the back-off variant

Why: ``results/mesh_richardson.csv`` shows both of foilopt's controls converge as 1/N^2 (constant:
median error 1.1e-3 at N = 100; linear: 4.2e-4), the mark of a control switch inside an interval.
With the interval lengths free, the nodes can sit on the switches. The prototype, in scaled units
(phase phi = 2 pi tau, heave h/h0, rate hdot/(h0 omega), acceleration hddot/(h0 omega^2)):

- node states h_k, r_k (periodic), one acceleration per interval (or two, the ends of a linear one),
  interval lengths T sigma_k / N (``sig`` in the code: sigma_k, summing to N, each in
  [``--sigma-min``, ``--sigma-max``]; 1 on a uniform mesh), node phases tau_k as variables too
  (so each row involves one interval's variables only);
- exact double-integrator continuity; the zero-mean heave exactly;
- CT by Gauss-Legendre quadrature on each interval (``--quad`` points);
- the alpha band in its linear form, U tan(theta - alpha_max) <= hdot <= U tan(theta + alpha_max),
  at ``--checks`` points of each interval. With ``--band exact`` (the default) the checks are
  equally spaced with both ends included, and each also holds the gap to each edge above a margin
  that bounds how far the gap can dip between checks: (delta^2 / 8) times an upper bound of its
  second derivative, from the rate's parabola and the edge's curvature at the interval's middle
  plus a bound on its change (see the code). So the band holds everywhere, at some cost in CT.
  With ``--band backoff`` the checks are at 0, 1/c, ... (c - 1)/c and carry no margin; where a
  grid ``--fine`` times finer finds an excess, that interval's band is backed off by 1.1 times
  the excess and the point re-solved (warm), up to ``--passes`` solves a point. What excess is left
  is reported, and it can flatter CT;
- penalties: ``--reg`` on control jumps (foilopt's default 1e-6) and ``--mesh-reg`` (1e-2) on the
  lengths' jumps, sum (sigma_{k+1} - sigma_k)^2: without it the lengths are not unique where the
  control is constant and the band inactive (on the first 10 points, with one solve a point, 1e-6
  and 1e-4 took 35-70 Ipopt iterations a point against 20). With it the solves can stop at worse
  local optima: at N = 24, 3 m/s^2 (constant controls, ``--band backoff``, one cold solve) it
  ended below the uniform lengths' CT (1.063 against 1.077, though the uniform lengths cost no
  penalty; 1.084 with 1e-4, 1.091 with 1e-6), and on the front the moving mesh's CT is below the
  fixed mesh's at the same N at a few points. The exact band's margins cost CT too (at N = 24,
  6 m/s^2, dropping the margins' curvature-change term alone raised CT by 2.7e-3, unsafely).

With ``--band exact`` the back-off loop stays as a safety net: on the shipped front no point
needed a second solve (the ``passes`` column). Its margins are those of the un-backed-off band.

Each point is also solved on 2N intervals, started from its own cycle split in two (``split``),
with the 2N chain's multipliers: the mesh check "double" (report N, judge it by the change to 2N).

The front is traced loose to tight, each point warm-started from the last (primal and dual), at the
40 limits of ``foilopt pareto``. Each point's CT is re-evaluated on the fine grid with the penalty
removed (so the penalties cannot flatter it) and compared with foilopt's N = 1600 solve with
constant controls at the same limit (``results/mesh_richardson.csv``: a reference, not the exact
value). Prints one row per N and writes ``results/moving_mesh.csv`` (``moving_mesh_linear.csv``
with ``--control linear``). One row a point and N: the limit in m/s^2; Ipopt iterations and wall
time (s) summed over the passes; the NLP's and the fine grid's CT, the reference's and the relative
error; the excess left (deg); the first solve's iterations and excess (deg); the shortest and
longest interval times N; the 2N solve's CT, iterations and relative change. NaN where a solve
failed. The summary line also counts the points within 1e-3 with no excess left (<= 1e-4 deg):
an excess left can flatter a point's CT.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import casadi as ca
import numpy as np
import pandas as pd

import foilopt
from foilopt.io.results import write_csv
from foilopt.model import backend as bk
from foilopt.model.evaluate import constants_of, reference_of
from foilopt.model.forces import loads

ROOT = Path(__file__).resolve().parents[1]


def interval_state(h0, r0, D, u0, u1, s):
    """Heave, rate and acceleration (scaled) at local position ``s`` of an interval of phase length
    ``D`` that starts at ``h0, r0``, its acceleration linear from ``u0`` to ``u1`` (NumPy or CasADi)."""
    r = r0 + D * (u0 * s + (u1 - u0) * s**2 / 2)
    h = h0 + D * r0 * s + D**2 * (u0 * s**2 / 2 + (u1 - u0) * s**3 / 6)
    return h, r, u0 + (u1 - u0) * s


def pitch_at(ref, tau):
    """The reference pitch ``Reference.pitch`` (theta, rate, acceleration) at phases ``tau`` that may
    be CasADi symbols (the node phases are variables here)."""
    arg, w = 2 * math.pi * tau + ref.phase, ref.omega
    return ref.theta0 * bk.sin(arg), ref.theta0 * w * bk.cos(arg), -ref.theta0 * w**2 * bk.sin(arg)


class MovingMesh:
    """The prototype NLP of one problem and N, built once; :meth:`solve` one limit, warm."""

    def __init__(self, problem: foilopt.Problem, N: int, args: argparse.Namespace) -> None:
        ref, fc = reference_of(problem), constants_of(problem)
        self.ref, self.fc, self.N, self.args = ref, fc, N, args
        self.linear = args.control == "linear"
        w, U = ref.omega, fc.speed
        self.Hd, self.Hdd = ref.h0 * w, ref.h0 * w**2
        nu = 2 if self.linear else 1
        h, r = ca.SX.sym("h", N), ca.SX.sym("r", N)
        u = ca.SX.sym("u", nu, N)
        sig = ca.SX.sym("sig", N)  # interval lengths times N (1 on a uniform mesh)
        tn = ca.SX.sym("t", N - 1)  # node phases tau_1 .. tau_{N-1} (tau_0 = 0): rows stay sparse
        x = ca.veccat(h, r, u, sig, tn)
        g, lbg, ubg = [], [], []
        t_start = ca.vertcat(0, tn)
        for k in range(N - 1):
            g += [t_start[k] + sig[k] / N - tn[k]]
            lbg += [0]
            ubg += [0]
        xg, wg = np.polynomial.legendre.leggauss(args.quad)
        sq, wq = 0.5 * (xg + 1), 0.5 * wg
        thrust, mean_h = 0, 0
        self.backoff = ca.SX.sym("backoff", N)  # per interval (rad)
        # C3: the largest |d^3/dphi^3 tan(theta(phi) +- alpha_max)| over the cycle (differences of the
        # exact second derivative on 2^20 samples, 2% above): it bounds how far the edges' curvature
        # moves from its value at an interval's middle
        phi = np.linspace(0.0, 2 * math.pi, 2**20, endpoint=False)
        third = [np.gradient(self._edge_bend(phi, e), phi) for e in (ref.alpha_max, -ref.alpha_max)]
        self.edge_c3 = 1.02 * float(max(np.abs(c).max() for c in third))
        for k in range(N):
            k1 = (k + 1) % N
            D = 2 * math.pi * sig[k] / N  # phase length of the interval (rad)
            u0, u1 = (u[0, k], u[1, k]) if self.linear else (u[0, k], u[0, k])

            def state(s, k=k, D=D, u0=u0, u1=u1):
                return interval_state(h[k], r[k], D, u0, u1, s)

            hE, rE, _ = state(1.0)
            g += [hE - h[k1], rE - r[k1]]
            lbg += [0, 0]
            ubg += [0, 0]
            # zero-mean heave: the exact integral of the interval's polynomial
            mean_h += sig[k] / N * (h[k] + D * r[k] / 2 + D**2 * (u0 / 6 + (u1 - u0) / 24))
            for s, wt in zip(sq, wq, strict=True):
                hh, rr, aa = state(s)
                th, thd, thdd = pitch_at(ref, t_start[k] + s * sig[k] / N)
                ld = loads(fc, th, thd, thdd, self.Hd * rr, self.Hdd * aa)
                thrust += wt * sig[k] / N * ld.thrust
            if args.band == "exact":
                # A gap g(s) >= 0 at checks spaced delta apart (ends included) dips below their chord
                # by at most max(g'', 0) delta^2 / 8 between them. With E'' an edge's curvature at the
                # interval's middle (per phase^2) and C3 bounding its change, over the interval:
                # lower edge (hdot/U - tan(theta - a)): g'' <= (Hd/U) D (u1 - u0) - D^2 (E''_lo - C3 D / 2);
                # upper edge (tan(theta + a) - hdot/U): g'' <= D^2 (E''_hi + C3 D / 2) - (Hd/U) D (u1 - u0).
                # Each check holds g >= 0 and g >= that bound times delta^2 / 8: the band holds between
                # the checks, and the rows stay smooth (no max, no abs).
                checks = np.linspace(0.0, 1.0, args.checks)
                delta = 1.0 / (args.checks - 1)
                bend = self.Hd / U * D * (u1 - u0)
                phi_mid = 2 * math.pi * (t_start[k] + 0.5 * sig[k] / N)
                slack = self.edge_c3 * D / 2
                margins = [(bend - D**2 * (self._edge_bend(phi_mid, -ref.alpha_max) - slack)) * delta**2 / 8,
                           (D**2 * (self._edge_bend(phi_mid, ref.alpha_max) + slack) - bend) * delta**2 / 8]  # fmt: skip
            else:
                checks, margins = np.arange(args.checks) / args.checks, None
            for s in checks:
                _, rr, _ = state(s)
                th = pitch_at(ref, t_start[k] + s * sig[k] / N)[0]
                # the band as two rows: hdot - U tan(theta - a) >= 0 and U tan(theta + a) - hdot >= 0
                a = ref.alpha_max - self.backoff[k]
                gaps = [self.Hd * rr / U - ca.tan(th - a), ca.tan(th + a) - self.Hd * rr / U]
                if margins is not None:
                    gaps += [gaps[0] - margins[0], gaps[1] - margins[1]]
                g += gaps
                lbg += [0] * len(gaps)
                ubg += [ca.inf] * len(gaps)
        g += [mean_h]
        lbg += [0]
        ubg += [0]
        g += [ca.sum1(sig) - N]
        lbg += [0]
        ubg += [0]
        ct = thrust / (0.5 * fc.density * U**2 * fc.chord)
        jumps = sum((u[0, k] - u[-1, (k - 1) % N]) ** 2 for k in range(N))
        sig_jumps = sum((sig[(k + 1) % N] - sig[k]) ** 2 for k in range(N))
        weights = ca.SX.sym("weights", 2)
        f = -ct + weights[0] * jumps + weights[1] * sig_jumps
        p = ca.vertcat(self.backoff, weights)
        nlp = {"x": x, "p": p, "f": f, "g": ca.vertcat(*g)}
        ipopt = {"print_level": 0, "sb": "yes", "tol": problem.solver.tol, "max_iter": 3000,
                 "warm_start_init_point": "yes", "mu_init": 1e-5, "warm_start_bound_push": 1e-8,
                 "warm_start_mult_bound_push": 1e-8}  # fmt: skip
        t0 = time.perf_counter()
        self.solver = ca.nlpsol("mm", "ipopt", nlp, {"ipopt": ipopt, "print_time": False})
        self.cold = ca.nlpsol("mm_cold", "ipopt", nlp, {"ipopt": {**ipopt, "warm_start_init_point": "no",
                              "mu_init": 0.1}, "print_time": False})  # fmt: skip
        self.build_time = time.perf_counter() - t0
        self.lbg, self.ubg = np.array(lbg, float), np.array(ubg, float)
        self.ct_fun = ca.Function("ct", [x], [ct])
        self.nu = nu
        tau0 = (np.arange(N) + 0.5) / N
        self.x = np.concatenate([np.sin(2 * math.pi * tau0 - math.pi / N), np.cos(2 * math.pi * tau0 - math.pi / N),
                                 np.repeat(-np.sin(2 * math.pi * tau0), nu), np.ones(N),
                                 np.arange(1, N) / N])  # fmt: skip
        self.lam_g = None
        self.lam_x = None

    def _edge_bend(self, phi, shift: float):
        """d^2/dphi^2 tan(theta(phi) + shift), per phase^2: the band edge's curvature (NumPy or CasADi)."""
        ref = self.ref
        arg = phi + ref.phase
        th, th1, th2 = ref.theta0 * bk.sin(arg), ref.theta0 * bk.cos(arg), -ref.theta0 * bk.sin(arg)
        t = bk.tan(th + shift)
        return (1 + t**2) * (th2 + 2 * t * th1**2)

    def unpack(self, x: np.ndarray) -> tuple[np.ndarray, ...]:
        """Node heave and rate, the controls' start and end values, ``sig`` (lengths times N), node phases."""
        N, nu = self.N, self.nu
        u = x[2 * N : 2 * N + nu * N].reshape(N, nu)  # CasADi's column-major: interval by interval
        u0, u1 = u[:, 0], u[:, -1]
        return x[:N], x[N : 2 * N], u0, u1, x[2 * N + nu * N : 3 * N + nu * N], x[3 * N + nu * N :]

    def bounds(self, heave_accel: float) -> tuple[np.ndarray, np.ndarray]:
        N, a = self.N, heave_accel / self.Hdd
        lo = np.concatenate([-np.inf * np.ones(2 * N), -a * np.ones(self.nu * N), self.args.sigma_min * np.ones(N),
                             np.zeros(N - 1)])  # fmt: skip
        hi = np.concatenate([np.inf * np.ones(2 * N), a * np.ones(self.nu * N), self.args.sigma_max * np.ones(N),
                             np.ones(N - 1)])  # fmt: skip
        return lo, hi

    def solve(self, heave_accel: float, backoff: np.ndarray, weights: tuple[float, float]) -> dict:
        lbx, ubx = self.bounds(heave_accel)
        kw = {"x0": self.x, "lbx": lbx, "ubx": ubx, "lbg": self.lbg, "ubg": self.ubg,
              "p": np.concatenate([backoff, weights])}  # fmt: skip
        solver = self.cold if self.lam_g is None else self.solver
        if self.lam_g is not None:
            kw.update(lam_g0=self.lam_g, lam_x0=self.lam_x)
        t0 = time.perf_counter()
        sol = solver(**kw)
        wall = time.perf_counter() - t0
        stats = solver.stats()
        ok = stats["success"]
        if ok:
            self.x, self.lam_g, self.lam_x = np.array(sol["x"]).ravel(), np.array(sol["lam_g"]), np.array(sol["lam_x"])
        return {"ok": bool(ok), "wall": wall, "iters": int(stats["iter_count"]), "status": stats["return_status"]}

    def split(self) -> np.ndarray:
        """The variables of the 2N prototype that hold this solution's cycle exactly: each interval
        halved, the state at its middle from the polynomials, a linear control split at its middle
        value (a constant one repeated), both halves' ``sig`` equal to the interval's (a half of an
        N-interval is as long as a 2N-interval of the same ``sig``)."""
        N = self.N
        h, r, u0, u1, sig, _ = self.unpack(self.x)
        D, um = 2 * math.pi * sig / N, 0.5 * (u0 + u1)
        h_mid, r_mid, _ = interval_state(h, r, D, u0, u1, 0.5)
        halves = np.column_stack([u0, um, um, u1]) if self.linear else np.column_stack([u0, u0])
        sig2 = np.repeat(sig, 2)
        return np.concatenate([np.column_stack([h, h_mid]).ravel(), np.column_stack([r, r_mid]).ravel(),
                               halves.ravel(), sig2, np.cumsum(sig2)[:-1] / (2 * N)])  # fmt: skip

    def fine(self, per_interval: int = 50) -> tuple[float, np.ndarray]:
        """CT on a grid ``per_interval`` times finer (4-point Gauss on each of its cells), and each
        interval's largest band excess on it (rad; negative inside)."""
        N, ref, fc = self.N, self.ref, self.fc
        h, r, u0, u1, sig, _ = self.unpack(self.x)
        t_start = np.concatenate([[0], np.cumsum(sig)[:-1]]) / N
        xg, wg = np.polynomial.legendre.leggauss(4)
        cells = (np.arange(per_interval)[:, None] + 0.5 * (xg[None, :] + 1)) / per_interval
        s = cells.ravel()
        wts = np.tile(0.5 * wg / per_interval, per_interval)
        sc = np.linspace(0, 1, per_interval + 1)
        thrust, excess = 0.0, np.zeros(N)
        for k in range(N):
            D = 2 * math.pi * sig[k] / N
            _, rr, aa = interval_state(h[k], r[k], D, u0[k], u1[k], s)
            tau = t_start[k] + s * sig[k] / N
            th, thd, thdd = ref.pitch(tau)
            ld = loads(fc, th, thd, thdd, self.Hd * rr, self.Hdd * aa)
            thrust += float(np.sum(wts * sig[k] / N * ld.thrust))
            rc = interval_state(h[k], r[k], D, u0[k], u1[k], sc)[1]
            thc = ref.pitch(t_start[k] + sc * sig[k] / N)[0]
            alpha = thc - np.arctan(self.Hd * rc / fc.speed)
            excess[k] = float(np.max(np.abs(alpha)) - ref.alpha_max)
        return thrust / (0.5 * fc.density * fc.speed**2 * fc.chord), excess


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--control", choices=("constant", "linear"), default="constant")
    ap.add_argument("--intervals", type=int, nargs="+", default=[25, 50, 100], help="meshes N")
    ap.add_argument("--quad", type=int, default=3, help="Gauss points an interval for CT")
    ap.add_argument("--checks", type=int, default=4, help="band rows an interval (and edge)")
    ap.add_argument("--backoff", type=float, default=0.0, help="initial band back-off (rad)")
    ap.add_argument("--reg", type=float, default=1e-6, help="penalty weight on control jumps")
    ap.add_argument("--mesh-reg", type=float, default=1e-2, help="penalty weight on length jumps")
    ap.add_argument("--sigma-min", type=float, default=0.1, help="shortest interval, times T/N")
    ap.add_argument("--sigma-max", type=float, default=4.0, help="longest interval, times T/N")
    ap.add_argument("--points", type=int, default=40, help="the front's first this many points")
    ap.add_argument("--passes", type=int, default=5, help="solves a point at most (the back-off's)")
    ap.add_argument("--band", choices=("exact", "backoff"), default="exact",
                    help="exact: check rows with a margin that holds the band between them; backoff: rows at "
                         "points, backed off where the fine grid finds an excess")  # fmt: skip
    ap.add_argument("--no-write", action="store_true", help="print only (for other settings)")
    ap.add_argument("--fine", type=int, default=50, help="fine-grid cells per interval")
    args = ap.parse_args()
    problem = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04.toml")
    constant = pd.read_csv(ROOT / "results" / "mesh_richardson.csv", comment="#")
    limits = constant["limit"].to_numpy()[: args.points]
    # the constant controls' front: mesh_richardson_linear.csv's limits differ (by up to 5e-4,
    # relative: its smallest feasible limit is lower), and near the tightest that moves CT by 3e-4
    reference = constant["ct_N1600"].to_numpy()[: args.points]
    rows = []
    for N in args.intervals:
        mm = MovingMesh(problem, N, args)
        # the mesh check "double": the same cycle on 2N intervals, re-solved from there (its
        # neighbour's multipliers, none at the first point); its CT can only rise, up to the margins
        fine_mm = MovingMesh(problem, 2 * N, args)
        walls, iters = [], []
        for i, lim in enumerate(limits):
            # the band held between the checks: back off where the fine grid finds an excess, re-solve
            backoff, passes, wall, its = np.full(N, args.backoff), 0, 0.0, 0
            first_its, first_excess = math.nan, math.nan
            while True:
                res = mm.solve(float(lim), backoff, (args.reg, args.mesh_reg))
                passes, wall, its = passes + 1, wall + res["wall"], its + res["iters"]
                if not res["ok"]:
                    ct_fine, excess = math.nan, math.nan
                    break
                ct_fine, ex = mm.fine(args.fine)
                excess = float(ex.max())
                if passes == 1:
                    first_its, first_excess = res["iters"], math.degrees(excess)
                if excess <= 1e-8 or passes == args.passes:
                    break
                backoff = backoff + np.where(ex > 0, 1.1 * ex, 0.0)
            res["wall"], res["iters"] = wall, its
            err = (reference[i] - ct_fine) / abs(reference[i])
            walls.append(res["wall"])
            iters.append(res["iters"])
            sig = mm.unpack(mm.x)[4] if res["ok"] else np.full(N, math.nan)
            ct2, its2 = math.nan, math.nan
            if res["ok"]:
                fine_mm.x = mm.split()
                if fine_mm.lam_g is None:
                    fine_mm.lam_g, fine_mm.lam_x = np.zeros(fine_mm.lbg.size), np.zeros(fine_mm.x.size)
                res2 = fine_mm.solve(float(lim), np.zeros(2 * N), (args.reg, args.mesh_reg))
                ct2 = fine_mm.fine(args.fine)[0] if res2["ok"] else math.nan
                its2 = res2["iters"]
            rows.append({"N": N, "heave_accel_m_s2": lim, "ok": res["ok"], "status": res["status"], "iters": res["iters"],
                         "wall_s": res["wall"], "ct_nlp": float(mm.ct_fun(mm.x)) if res["ok"] else math.nan,
                         "ct_fine": ct_fine, "ct_ref_N1600": reference[i], "rel_error": err,
                         "band_excess_deg": math.degrees(excess), "passes": passes, "first_solve_iters": first_its,
                         "first_solve_excess_deg": first_excess, "shortest_interval_xN": sig.min(),
                         "longest_interval_xN": sig.max(), "ct_2N_from_split": ct2, "iters_2N": its2,
                         "change_to_2N": (ct2 - ct_fine) / abs(ct_fine)})  # fmt: skip
        d = pd.DataFrame([r for r in rows if r["N"] == N])
        e = d["rel_error"].abs()
        clean = int(((e < 1e-3) & (d["band_excess_deg"] <= 1e-4)).sum())
        passed = d["change_to_2N"].abs() < 1e-3
        worst = float(e[passed].max()) if passed.any() else math.nan
        print(f"N={N:4d} ({args.control}) build {mm.build_time:5.2f} s, solves {np.sum(walls):6.2f} s, "
              f"its median {np.median(iters):5.1f}, passes {d['passes'].mean():.1f}, ok {int(d['ok'].sum())}/{len(d)}; error vs N=1600: median "
              f"{np.nanmedian(d['rel_error']):+.2e}, max |e| {np.nanmax(e):.2e}, |e| < 1e-3 at {int((e < 1e-3).sum())},"
              f" < 3e-4 at {int((e < 3e-4).sum())}, < 1e-3 with no excess left at {clean}; "
              f"{1e3 * np.sum(walls) / np.sum(iters):.1f} ms an iteration; first solves: its median "
              f"{d['first_solve_iters'].median():.0f}, excess max {d['first_solve_excess_deg'].max():.2e} deg; band excess max {np.nanmax(d['band_excess_deg']):.2e} deg; "
              f"intervals x N in [{d['shortest_interval_xN'].min():.2f}, {d['longest_interval_xN'].max():.2f}]; "
              f"against 2N from the split cycle ({d['iters_2N'].median():.0f} its median): change < 1e-3 at "
              f"{int(passed.sum())}, their largest error {worst:.2e}", flush=True)  # fmt: skip
    out = ROOT / "results" / ("moving_mesh.csv" if args.control == "constant" else "moving_mesh_linear.csv")
    if args.no_write:
        return
    write_csv(out, pd.DataFrame(rows), exact="heave_accel_m_s2")
    print(f"wrote {out.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
