"""Benchmark (issue 13): the 40-point ``paper-st04`` front against its two peers, measured in one
run on this machine, and what the band formulation changed. Prints a table; ``run_all.py`` adds
the rows to ``results/benchmarks.csv``. Not a test: timings depend on the machine and its load.

    python benchmarks/fast_fronts.py [--naive-points 8] [--quick]

Rows:
- the front at N = 100, d = 3, quasi-steady, no panel re-score: foilopt unverified (dense-grid
  check only) and verified (the mesh check at every point: ``[solver] mesh_estimate``), in one
  process and in two (``pareto(jobs=2)``: two sub-chains, one per core), the careful user's Opti script
  (``careful_opti.py``: built once, the limit a parameter, primal-dual warm start) and the naive
  loop (``naive_opti.py``: Opti rebuilt per point, cold; timed on a subset, scaled to 40);
- their CT agreement, point by point;
- the same front with ``[solver] control = "linear"`` (two controls per interval), and the mesh
  error of either control at one point against a reference at N = 800;
- the same front with ``[solver] warm_start_push = 1e-3`` (a warm start pushed further inside its
  bounds: fewer blocked first steps), its CT against the default's, and its warm re-solves;
- the same front with |alpha| sampled at 8 points per interval (the formulation before the band,
  ``LINEAR_ALPHA = False``): time, iterations and CT difference;
- degeneracy at the optimum (active constraints against the rank of their Jacobian) for both
  formulations at three limits;
- the warm re-solve at a limit 1% tighter, and its cost against N up to 800;
- the same front with ``[model] forces = "unsteady"`` (two lag states per stage), and its warm
  re-solves against N (neither peer has that model, so it has no peer rows).
The minimum of ``--repeats`` runs is reported for each front (the machine is shared).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import casadi as ca
import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

from bench_table import MESHES, Rows, header  # noqa: E402
from careful_opti import careful_front  # noqa: E402
from naive_opti import solve_naive_timed  # noqa: E402

import foilopt  # noqa: E402
import foilopt.ocp.nlp as nlp_module  # noqa: E402
from foilopt.ocp.solution import CONVERGED  # a converged optimum, verified or not
from foilopt.ocp.solve import Optimizer, Transcribed, _trajectory_start  # noqa: E402
from foilopt.studies.pareto import front_limits, pareto  # noqa: E402

ROOT = Path(__file__).parents[1]


def _front(problem: foilopt.Problem, limits: list[float], mesh_check: bool, repeats: int, jobs: int = 1, **kw):
    """The front's fastest time of ``repeats`` runs, and its table (``kw``: more of ``pareto``'s arguments)."""
    best, table = np.inf, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        table = pareto(problem, limits=limits, mesh_check=mesh_check, jobs=jobs, **kw)
        best = min(best, time.perf_counter() - t0)
    return best, table


def _relative(ct, ref) -> np.ndarray:
    """Each point's CT against the reference front's, relative."""
    ct, ref = np.asarray(ct, dtype=float), np.asarray(ref, dtype=float)
    return (ct - ref) / np.abs(ref)


def _variant_rows(
    variant: foilopt.Problem,
    what: str,
    faster_than: str,
    against: str,
    rows: Rows,
    limits: list[float],
    fronts: tuple,
    repeats: int,
    quick: bool,
) -> dict[bool, float]:
    """The unverified and verified fronts of ``variant`` (the problem with one setting changed), a
    row each against the default's ``fronts`` ((mesh check, time, table) pairs): time, speed-up,
    meshes, iterations and CT point by point. Returns the times by mesh check."""
    times = {}
    for check, t_c, ref in fronts:
        t_v, tab = _front(variant, limits, check, 1 if (quick and check) else repeats)
        times[check] = t_v
        rel = _relative(tab.ct, ref.ct)
        meshes = ", ".join(f"{k}: {v}" for k, v in tab.intervals.value_counts().items())
        rows.add(f"  the same, {what} ({'verified' if check else 'unverified'})", t_v, "s",
                 "<= 2.0" if check else "<= 1.0",
                 f"{t_c / t_v:.2f}x faster than {faster_than}; {int(tab.status.isin(CONVERGED).sum())}/40 converged; "
                 f"N {meshes}; median {tab.iterations.median():.0f} iterations; CT against {against}: {_counts(rel)} "
                 f"(min {rel.min():.1e}, max {rel.max():.1e})")  # fmt: skip
    return times


def _counts(rel: np.ndarray) -> str:
    """How many points are higher, within 1e-6, and lower."""
    return (f"higher at {int((rel > 1e-6).sum())}, within 1e-6 at {int((np.abs(rel) <= 1e-6).sum())}, "
            f"lower at {int((rel < -1e-6).sum())}")  # fmt: skip


def _degeneracy_note(g: dict) -> str:
    return (f"{g['active']} active of {g['rows']} rows + bounds, {g['variables']} variables; "
            f"alpha rows {g['alpha_active']}/{g['alpha_rows']} active; {g['iterations']} iterations")  # fmt: skip


def degeneracy(problem: foilopt.Problem, ratio: float) -> dict:
    """Active constraints at the optimum (|multiplier| > 1e-8 of the largest, and every equality),
    the rank of their Jacobian, and the active |alpha| rows."""
    opt = Optimizer(problem.replace(heave_accel_ratio=ratio), mesh_check=False)
    sol = opt.solve(rescore=False)
    nlp, r = opt.main.nlp, sol.nlp_result
    jac = np.array(ca.Function("j", [nlp.w, nlp.p], [ca.jacobian(nlp.g, nlp.w)])(r.w, [0.0, nlp.regularization]))
    thr = 1e-8 * max(np.abs(r.lam_g).max(), np.abs(r.lam_x).max())
    rows = np.union1d(np.flatnonzero(np.abs(r.lam_g) > thr), np.flatnonzero(nlp.lbg == nlp.ubg))
    active = np.vstack([jac[rows], np.eye(nlp.n_w)[np.abs(r.lam_x) > thr]])
    rank = np.linalg.matrix_rank(active, tol=1e-9 * np.abs(active).max())
    sl = nlp.rows.slices
    names = [
        n for n in ("alpha", "alpha_mid", "alpha_hi", "alpha_lo", "alpha_hi_bernstein", "alpha_lo_bernstein") if n in sl
    ]
    n_alpha = sum(sl[n].stop - sl[n].start for n in names)
    a_active = sum(int(np.count_nonzero(np.abs(r.lam_g[sl[n]]) > thr)) for n in names)
    return {"variables": nlp.n_w, "rows": nlp.lbg.size, "alpha_rows": n_alpha, "alpha_active": a_active,
            "active": active.shape[0], "deficiency": active.shape[0] - rank, "iterations": sol.iterations,
            "ct": sol.ct}  # fmt: skip


def warm_resolve_runs(problem: foilopt.Problem, meshes: tuple[int, ...], step: float = -0.01) -> dict[int, list]:
    """On each mesh, ten warm re-solves in a row, each at a limit ``step`` (of the problem's)
    away from the one before, from its optimum (primal and dual): their results."""
    opt = Optimizer(problem, mesh_check=False)
    base = opt.solve()
    out = {}
    for n in meshes:
        tr = Transcribed.build(problem, intervals=n)
        prev = tr.ipopt.solve(opt.limits, _trajectory_start(tr.nlp, base.trajectory))
        out[n] = []
        for i in range(1, 11):
            lim = opt.limits.with_(heave_accel=opt.limits.heave_accel * (1 + step * i))
            prev = tr.ipopt.solve(lim, prev.w, prev.lam_x, prev.lam_g)
            out[n].append(prev)
    return out


def warm_resolves(
    problem: foilopt.Problem, meshes: tuple[int, ...], label: str = "", target: str = "", step: float = -0.01
) -> list[dict]:
    """The warm re-solve at a limit 1% tighter (``step`` -0.01; +0.01: 1% looser, from a tighter
    optimum, as ``front_order = "tight_first"`` steps), ten times in a row from the optimum before
    (median), on each mesh, and its cost at the finest mesh against N = 100. ``label`` heads the
    rows (a model, a variant), ``target`` is the N = 100 row's. (``fatrop_foilopt.py`` times the
    same loop, its own way, beside fatrop's.)"""
    rows = Rows()
    per_n = {}
    for n, runs in warm_resolve_runs(problem, meshes, step).items():
        times, its, ok = [r.solve_time for r in runs], [r.iterations for r in runs], sum(r.success for r in runs)
        per_n[n] = statistics.median(times)
        rows.add(f"{label}warm re-solve, limit 1% {'tighter' if step < 0 else 'looser'}, N = {n} (median of 10)",
                 per_n[n], "s",
                 target if n == 100 else "",
                 f"median {statistics.median(its):.0f} iterations, {1e3 * per_n[n] / statistics.median(its):.2f} ms each"
                 + f"; {ok}/10 succeeded")  # fmt: skip
    top = max(per_n)
    rows.add(
        f"  {label}warm re-solve time ratio N = {top} / N = 100", per_n[top] / per_n[100], "x", f"{top // 100}x linear"
    )
    return rows


def measure(naive_points: int = 8, repeats: int = 3, quick: bool = False) -> list[dict]:
    rows = Rows()
    add = rows.add

    problem = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04.toml").replace(rescore=False)
    limits, _ = front_limits(problem, "heave", 40)

    t_unv, unv = _front(problem, limits, False, repeats)
    t_ver, ver = _front(problem, limits, True, 1 if quick else repeats)
    add("front, 40 points, N = 100: foilopt unverified", t_unv, "s", "<= 1.0",
        f"{int(unv.status.isin(CONVERGED).sum())}/40 converged, median {unv.iterations.median():.0f} iterations")  # fmt: skip
    add("front, 40 points, N = 100: foilopt verified (mesh check)", t_ver, "s", "<= 2.0",
        f"{int(ver.status.isin(CONVERGED).sum())}/40 converged; N {', '.join(f'{k}: {v}' for k, v in ver.intervals.value_counts().items())}")  # fmt: skip

    fronts = ((False, t_unv, unv), (True, t_ver, ver))
    for check, t_default, ref in fronts:  # the baselines searched in this process, as each point is reached
        t_here, tab = _front(problem, limits, check, 1 if (quick and check) else repeats, background_baselines=False)
        same = tab.drop(columns="solve_time").equals(ref.drop(columns="solve_time"))
        add(f"  the same, the baselines searched in this process ({'verified' if check else 'unverified'})", t_here,
            "s", "", f"the default (searched ahead in a background process) {t_here / t_default:.2f}x faster; "
            f"the same table: {same}")  # fmt: skip
    # The same fronts with [solver] control = "linear", and with [solver] warm_start_push = 1e-3.
    variant = {"rows": rows, "limits": limits, "fronts": fronts, "repeats": repeats, "quick": quick}
    _variant_rows(problem.replace(control="linear"), "control = linear", "constant", "constant's", **variant)
    pushed = problem.replace(warm_start_push=1e-3)
    t_pushed = _variant_rows(pushed, "warm_start_push = 1e-3", "the default push", "the default's", **variant)
    tight = problem.replace(front_order="tight_first")  # each warm start a cycle that meets its limit
    t_tight = _variant_rows(tight, 'front_order = "tight_first"', "loose first", "loose first's", **variant)
    _variant_rows(tight.replace(control="linear"), 'front_order = "tight_first", control = linear', "the default",
                  "the default's", **variant)  # fmt: skip
    reference = foilopt.optimize(problem.replace(intervals=800), mesh_check=False, heave_accel_ratio=0.9).ct
    for n in (50, 100, 200):
        err = {c: foilopt.optimize(problem.replace(control=c, intervals=n), mesh_check=False,
                                   heave_accel_ratio=0.9).ct / reference - 1 for c in ("constant", "linear")}  # fmt: skip
        add(f"  mesh error at ratio 0.9, N = {n}, control = linear (against constant at N = 800)", err["linear"], "-",
            "", f"constant: {err['constant']:.2e} ({err['constant'] / err['linear']:.1f}x)")  # fmt: skip

    for check, t_one, ref in ((False, t_unv, unv), (True, t_ver, ver)):  # both cores: two sub-chains
        t_two, tab = _front(problem, limits, check, 1 if (quick and check) else repeats, jobs=2)
        rel_2 = _relative(tab.ct, ref.ct)
        add(f"  the same, 2 worker processes (pareto jobs = 2, {'verified' if check else 'unverified'})", t_two, "s",
            "<= 2.0" if check else "<= 1.0",
            f"{t_one / t_two:.2f}x faster than one process; {int(tab.status.isin(CONVERGED).sum())}/40 converged; CT against "
            f"one process: {_counts(rel_2)} (the second sub-chain starts cold)")  # fmt: skip

    fatrop = problem.replace(nlp_solver="fatrop")  # the same fronts, [solver] nlp_solver = "fatrop"
    for check, t_ipopt, ref in ((False, t_unv, unv), (True, t_ver, ver)):
        t_f, tab = _front(fatrop, limits, check, 1 if (quick or check) else repeats)
        rel_f = _relative(tab.ct, ref.ct)
        add(f"  the same, nlp_solver = fatrop ({'verified' if check else 'unverified'})", t_f, "s", "",
            f"{t_f / t_ipopt:.2f}x Ipopt's time; in the solvers, on the reported meshes, {tab.solve_time.sum():.2f} s against "
            f"{ref.solve_time.sum():.2f} s; {int(tab.status.isin(CONVERGED).sum())}/40 converged; solver "
            f"{', '.join(f'{k}: {v}' for k, v in tab.solver.value_counts().items())}; CT against Ipopt's: "
            f"{_counts(rel_f)} (min {rel_f.min():.1e}, max {rel_f.max():.1e})")  # fmt: skip

    careful = [careful_front(problem, limits) for _ in range(repeats)]
    cts_c, statuses_c, build_c, _ = careful[0]
    t_careful = min(b + s for _, _, b, s in careful)
    add("front, 40 points, N = 100: careful Opti script (build + solves)", t_careful, "s", "",
        f"build {build_c:.2f} s; {statuses_c.count('Solve_Succeeded')}/40 Solve_Succeeded")  # fmt: skip
    add("  speed-up, careful / foilopt unverified", t_careful / t_unv, "x", ">= 5")
    add("  speed-up, careful / foilopt verified", t_careful / t_ver, "x", "")
    add("  speed-up, careful / foilopt unverified, warm_start_push = 1e-3", t_careful / t_pushed[False], "x", ">= 5")
    add('  speed-up, careful / foilopt unverified, front_order = "tight_first"', t_careful / t_tight[False], "x",
        ">= 5")  # fmt: skip
    rel = (unv.ct.to_numpy() - np.array(cts_c)) / np.abs(np.array(cts_c))
    add("  CT, foilopt - careful, relative: median", float(np.median(rel)), "-", "",
        f"min {rel.min():.2e}, max {rel.max():.2e}; |diff| <= 1e-6 at {int((np.abs(rel) <= 1e-6).sum())}/40, "
        f"foilopt higher at {int((rel > 1e-6).sum())}")  # fmt: skip

    subset = list(range(0, 40, max(1, 40 // naive_points)))[:naive_points]
    naive = [solve_naive_timed(problem, float(limits[i])) for i in subset]
    t_naive = statistics.mean(r[2] for r in naive) * 40
    add(f"front, 40 points: naive loop (mean of {len(subset)} points x 40)", t_naive, "s", "",
        f"median {statistics.median(r[4] for r in naive):.0f} iterations, cold")  # fmt: skip
    add("  speed-up, naive / foilopt unverified", t_naive / t_unv, "x", ">= 50")
    rel_n = np.array([(unv.ct[i] - r[0]) / abs(r[0]) for i, r in zip(subset, naive, strict=True)])
    add("  CT, foilopt - naive, relative: median", float(np.median(rel_n)), "-", "",
        f"min {rel_n.min():.2e}, max {rel_n.max():.2e}")  # fmt: skip

    nlp_module.LINEAR_ALPHA = False
    try:
        t_old, old = _front(problem, limits, False, repeats)
    finally:
        nlp_module.LINEAR_ALPHA = True
    add("front unverified, |alpha| sampled at 8 points/interval (before)", t_old, "s", "",
        f"median {old.iterations.median():.0f} iterations")  # fmt: skip
    d = _relative(unv.ct, old.ct)
    add("  CT, band - sampled, relative: median", float(np.median(d)), "-", "",
        f"{_counts(d)} (min {d.min():.2e} at ratio {unv.limit_ratio[int(np.argmin(d))]:.3f})")  # fmt: skip

    for ratio in (3.0, 0.9, 0.5):
        for linear in (False, True):
            nlp_module.LINEAR_ALPHA = linear
            try:
                g = degeneracy(problem, ratio)
            finally:
                nlp_module.LINEAR_ALPHA = True
            add(f"degeneracy at ratio {ratio}, {'band' if linear else 'sampled'}: rank deficiency", g["deficiency"],
                "rows", "", _degeneracy_note(g))  # fmt: skip
        g = degeneracy(problem.replace(control="linear"), ratio)
        add(
            f"degeneracy at ratio {ratio}, band, control = linear: rank deficiency",
            g["deficiency"],
            "rows",
            "",
            _degeneracy_note(g),
        )

    rows += warm_resolves(problem, MESHES if not quick else (50, 100, 200), target="<= 0.01")
    rows += warm_resolves(pushed, (100, 800), label="warm_start_push = 1e-3: ", target="<= 0.01")
    rows += warm_resolves(tight, (100, 800), label="tight first: ", target="<= 0.01", step=0.01)

    unsteady = problem.replace(forces="unsteady")
    lim_u, _ = front_limits(unsteady, "heave", 40)
    t_u, fu = _front(unsteady, lim_u, False, 1)
    t_uv, fuv = _front(unsteady, lim_u, True, 1)
    add("unsteady front, 40 points, N = 100: unverified", t_u, "s", "",
        f"{int(fu.status.isin(CONVERGED).sum())}/40 converged, median {fu.iterations.median():.0f} iterations")  # fmt: skip
    add("unsteady front, 40 points, N = 100: verified", t_uv, "s", "",
        f"{int(fuv.status.isin(CONVERGED).sum())}/40 converged; N "
        f"{', '.join(f'{k}: {v}' for k, v in fuv.intervals.value_counts().items())}")  # fmt: skip
    for check, t_c in ((False, t_u), (True, t_uv)):
        t_l, tab = _front(unsteady.replace(control="linear"), lim_u, check, 1)
        add(f"  the same, control = linear ({'verified' if check else 'unverified'})", t_l, "s", "",
            f"{t_c / t_l:.2f}x faster than constant; {int(tab.status.isin(CONVERGED).sum())}/40 converged; N "
            f"{', '.join(f'{k}: {v}' for k, v in tab.intervals.value_counts().items())}")  # fmt: skip
    rows += warm_resolves(unsteady, MESHES if not quick else (50, 100, 200), label="unsteady: ")
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--naive-points", type=int, default=8)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help="fewer repeats and meshes (a smoke run)")
    args = ap.parse_args()
    header()
    measure(args.naive_points, 1 if args.quick else args.repeats, args.quick)


if __name__ == "__main__":
    main()
