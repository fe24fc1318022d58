"""Benchmark (issue 13, item 2): a structure-exploiting solve. The pitch-harmonic quasi-steady
cycle NLP restated stage by stage, as CasADi's ``fatrop`` (an interior-point method with a
Riccati linear solver) detects it, solved by fatrop and by Ipopt on the very same NLP, and by
foilopt's own Ipopt NLP at the same limits. Prints a table; ``run_all.py`` adds the rows to
``results/benchmarks.csv``. Not a test: timings depend on the machine and its load.

    python benchmarks/fatrop_stagewise.py [--meshes 50 100 200 400 800]

The stage-wise NLP (for comparison only; the physics is foilopt's own force model):

- stage k has the states ``x_k = (h, hdot, h_0, hdot_0, m)`` (scaled by the reference harmonic
  heave) and one control, the heave acceleration ``a_k`` (piecewise constant, so ``h`` is an
  exact parabola on each interval and the collocation equations are solved in closed form:
  the condensed form foilopt's own NLP uses);
- the periodic wrap-round and the zero-mean heave couple the first and the last stage, which
  a Riccati recursion cannot carry: two augmented states carry the first stage's ``(h, hdot)``
  to the last (``h_0, hdot_0`` constant along the cycle) and one accumulates the heave's
  quadrature ``m``; the first stage sets ``h_0 = h``, ``m = 0``, the last ``h = h_0``, ``m = 0``;
- ``|alpha| <= alpha_max`` as the linear band on hdot at four points per interval; the
  regularization ``1e-6 a_k^2 / N`` (stage-wise: foilopt's control-jump penalty couples two stages).

So the figures compare solvers on one NLP (fatrop against Ipopt) and that NLP against foilopt's
(CTs differ by the two formulations' band checks and regularization: 1e-5 at N = 50, 1e-6 at
N = 100, less on finer meshes). Each mesh solves a chain of 10 limits 1% apart from 0.9 of the
harmonic heave's peak, each warm from the last success (Ipopt: primal and dual, with foilopt's
warm-start options; fatrop: the primal only, as it ignores given multipliers, and ``mu_init``
1e-5, its best setting here).

Only the case it restates: pitch-harmonic mode, quasi-steady forces, an acceleration limit on the
heave and no other limit (anything else raises).
"""

from __future__ import annotations

import math
import statistics
import time
from pathlib import Path

import casadi as ca
import numpy as np
from bench_table import MESHES, Rows, main_over_meshes

import foilopt
from foilopt.model.evaluate import constants_of, reference_of
from foilopt.model.forces import loads
from foilopt.model.limits import resolve_limits
from foilopt.ocp.solve import Optimizer, Transcribed, _trajectory_start, objective_of
from foilopt.ocp.transcription import Collocation

ROOT = Path(__file__).parents[1]
CHECKS = np.array([0.0, 0.25, 0.5, 0.75])  # band checks per interval (its end is the next start)
#: foilopt's warm-start options (``foilopt.ocp.ipopt``), so that only the NLP differs.
IPOPT_WARM = {"warm_start_init_point": "yes", "mu_init": 1e-5, "warm_start_bound_push": 1e-8,
              "warm_start_mult_bound_push": 1e-8, "warm_start_slack_bound_push": 1e-8, "bound_relax_factor": 0.0}  # fmt: skip


def stagewise_nlp(problem: foilopt.Problem, N: int) -> dict:
    """The stage-wise NLP: ``nlp`` (x, f, g), bounds, initial guess (the harmonic heave), the
    ``equality`` flags fatrop's structure detection needs, and the mask of the accelerations."""
    others = set(resolve_limits(problem, reference_of(problem)).active()) - {"heave_accel"}
    if problem.motion.kinematics != "pitch-harmonic" or problem.model.forces != "quasi-steady" or others:
        raise ValueError(
            f"{problem.name}: the stage-wise NLP restates only the pitch-harmonic, quasi-steady case with a heave "
            f"acceleration limit (this one: {problem.motion.kinematics}, {problem.model.forces}, limits "
            f"{sorted(others) or 'none'} besides)"
        )
    ref, fc = reference_of(problem), constants_of(problem)
    col = Collocation.make(problem.solver.scheme, problem.solver.degree)
    d, U, amax = col.degree, fc.speed, ref.alpha_max
    Hd, Hdd = ref.h0 * ref.omega, ref.h0 * ref.omega**2
    qS = 0.5 * fc.density * U**2 * fc.chord
    dt = 2 * math.pi / N  # an interval in scaled time
    s = col.tau[1:]
    X = [ca.MX.sym(f"x{k}", 5) for k in range(N + 1)]
    A = [ca.MX.sym(f"a{k}") for k in range(N)]
    w, lbw, ubw, w0, is_accel = [], [], [], [], []
    g, lbg, ubg, equality = [], [], [], []
    ct, reg = 0, 0

    def row(expr, lo, hi, eq):
        n = int(expr.numel())
        g.append(expr)
        lbg.append(np.broadcast_to(lo, n).astype(float))
        ubg.append(np.broadcast_to(hi, n).astype(float))
        equality.extend([eq] * n)

    for k in range(N + 1):  # variables in stage order: x_0, a_0, x_1, a_1, ..., x_N
        phase = 2 * math.pi * k / N
        w.append(X[k]), lbw.append(np.full(5, -np.inf)), ubw.append(np.full(5, np.inf))
        w0.append([math.sin(phase), math.cos(phase), 0.0, 1.0, 0.0]), is_accel.append(np.zeros(5, bool))
        if k < N:
            w.append(A[k]), lbw.append([-np.inf]), ubw.append([np.inf])
            w0.append([-math.sin(phase + dt / 2)]), is_accel.append([True])
    for k in range(N):  # rows in stage order: the gap-closing row first, then the stage's own rows
        h, hd, a = X[k][0], X[k][1], A[k]
        h_in, hd_in = h + dt * s * hd + 0.5 * (dt * s) ** 2 * a, hd + dt * s * a
        mean = sum(col.B[j] / N * h_in[j] for j in range(d))
        nxt = ca.vertcat(h + dt * hd + 0.5 * dt**2 * a, hd + dt * a, X[k][2], X[k][3], X[k][4] + mean)
        row(X[k + 1] - nxt, 0.0, 0.0, True)
        if k == 0:
            row(ca.vertcat(X[0][2] - X[0][0], X[0][3] - X[0][1], X[0][4]), 0.0, 0.0, True)
        th, thd, thdd = ref.pitch((k + s) / N)
        for j in range(d):
            ct += col.B[j] / N * loads(fc, th[j], thd[j], thdd[j], Hd * hd_in[j], Hdd * a).thrust / qS
        th_c = ref.pitch((k + CHECKS) / N)[0]
        row(hd + dt * CHECKS * a, U * np.tan(th_c - amax) / Hd, U * np.tan(th_c + amax) / Hd, False)
        reg += 1e-6 * a**2 / N
    row(ca.vertcat(X[N][0] - X[N][2], X[N][1] - X[N][3], X[N][4]), 0.0, 0.0, True)

    def flat(parts):
        return np.concatenate([np.ravel(np.asarray(p, dtype=float)) for p in parts])

    x = ca.vcat(w)
    return {"nlp": {"x": x, "f": reg - ct, "g": ca.vcat(g)}, "ct": ca.Function("ct", [x], [ct]), "lbx": flat(lbw), "ubx": flat(ubw), "x0": flat(w0),
            "lbg": flat(lbg), "ubg": flat(ubg), "equality": equality, "accel": flat(is_accel).astype(bool),
            "accel_scale": Hdd}  # fmt: skip


def solver(stage: dict, name: str, tol: float) -> ca.Function:
    """fatrop (structure detected) or Ipopt on the stage-wise NLP."""
    if name == "fatrop":
        opts = {"expand": True, "print_time": False, "structure_detection": "auto", "equality": stage["equality"],
                "fatrop": {"print_level": 0, "tol": tol, "mu_init": 1e-5}}  # fmt: skip
    else:
        opts = {"expand": True, "print_time": False, "ipopt": {"print_level": 0, "sb": "yes", "tol": tol, **IPOPT_WARM}}
    return ca.nlpsol(name, name, stage["nlp"], opts)


def chain(stage: dict, S: ca.Function, limits: list[float]) -> list[tuple[float, bool, int, float]]:
    """Solve ``limits`` in turn, each warm from the last success: (CT, success, iterations, wall s)."""
    out, start = [], {"x0": stage["x0"]}
    for value in limits:
        lbx, ubx = stage["lbx"].copy(), stage["ubx"].copy()
        lbx[stage["accel"]], ubx[stage["accel"]] = -value / stage["accel_scale"], value / stage["accel_scale"]
        t0 = time.perf_counter()
        sol = S(lbx=lbx, ubx=ubx, lbg=stage["lbg"], ubg=stage["ubg"], **start)
        wall = time.perf_counter() - t0
        stats = S.stats()
        out.append((float(stage["ct"](sol["x"])), bool(stats["success"]), int(stats["iter_count"]), wall))
        if stats["success"]:
            start = {"x0": sol["x"], "lam_x0": sol["lam_x"], "lam_g0": sol["lam_g"]}
    return out


def foilopt_chain(problem: foilopt.Problem, N: int, limits: list[float]) -> list[tuple[float, bool, int, float]]:
    """foilopt's own NLP and Ipopt solver on the same chain (as ``fast_fronts.py`` times it)."""
    opt = Optimizer(problem, mesh_check=False)
    tr = Transcribed.build(problem, intervals=N)
    first = opt.limits.with_(heave_accel=limits[0])
    prev = tr.ipopt.solve(first, _trajectory_start(tr.nlp, opt.solve(first, rescore=False).trajectory))
    out = []
    for value in limits[1:]:
        r = tr.ipopt.solve(opt.limits.with_(heave_accel=value), prev.w, prev.lam_x, prev.lam_g)
        out.append((objective_of(tr.nlp, r.w, "ct"), r.success, r.iterations, r.solve_time))
        prev = r if r.success else prev
    return out


def measure(meshes=MESHES) -> list[dict]:
    rows = Rows()
    add = rows.add

    problem = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04.toml").replace(rescore=False)
    peak = Optimizer(problem, mesh_check=False).limits.heave_accel / 0.9  # the file's limit is 0.9 x the peak
    limits = [0.9 * peak * (1 - 0.01 * i) for i in range(11)]
    per = {}
    for N in meshes:
        stage = stagewise_nlp(problem, N)
        res = {}
        for name in ("ipopt", "fatrop"):
            t0 = time.perf_counter()
            S = solver(stage, name, problem.solver.tol)
            build = time.perf_counter() - t0
            res[name] = chain(stage, S, limits)[1:]  # the first solve is cold: not a re-solve
            its = statistics.median(r[2] for r in res[name])
            t = statistics.median(r[3] for r in res[name])
            per[(name, N)] = t
            add(f"stage-wise NLP, {name}: warm re-solve, N = {N} (median of 10)", t, "s", "",
                f"median {its:.0f} iterations, {1e3 * t / its:.2f} ms each; {sum(r[1] for r in res[name])}/10 "
                f"succeeded; solver creation {build:.2f} s")  # fmt: skip
        rel = np.array([a[0] / b[0] - 1 for a, b in zip(res["fatrop"], res["ipopt"], strict=True)])
        add(f"  CT, fatrop - Ipopt on the stage-wise NLP, N = {N}: largest |relative|", float(np.abs(rel).max()),
            "-", "", f"fatrop lower at {int((rel < -1e-6).sum())}/10, higher at {int((rel > 1e-6).sum())}/10")  # fmt: skip
        own = foilopt_chain(problem, N, limits)
        t_own = statistics.median(r[3] for r in own)
        per[("foilopt", N)] = t_own
        both = [(a[0], b[0]) for a, b in zip(res["fatrop"], own, strict=True) if a[1] and b[1]]
        rel_own = np.array([a / b - 1 for a, b in both])
        add(f"  foilopt's own NLP (Ipopt), same limits, N = {N}", t_own, "s", "",
            f"median {statistics.median(r[2] for r in own):.0f} iterations; {sum(r[1] for r in own)}/10 succeeded; "
            f"CT fatrop / foilopt - 1 where both succeeded: median {np.median(rel_own):.1e}, "
            f"min {rel_own.min():.1e}, max {rel_own.max():.1e}")  # fmt: skip
    top = max(meshes)
    if 100 in meshes and top > 100:
        for name in ("ipopt", "fatrop", "foilopt"):
            add(f"  warm re-solve ratio N = {top} / N = 100, {name}", per[(name, top)] / per[(name, 100)], "x",
                f"{top // 100}x linear")  # fmt: skip
    return rows


def main() -> None:
    main_over_meshes(__doc__, measure)


if __name__ == "__main__":
    main()
