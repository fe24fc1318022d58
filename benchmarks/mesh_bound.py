"""Does each shipped front's mesh check bound the error of the CT it reports?

    python benchmarks/mesh_bound.py [--problems paper-st04 heave-st04 ...] [--factor 4] [--largest 800]

For every shipped problem with a committed front (``results/<name>/pareto.json``, which lists
its limits exactly, and ``pareto.csv``), the front's chain is solved again as ``foilopt pareto``
solves it (the same limits, loose to tight, warm-started; no panel re-score, which does not move
the NLP's optimum), and each point's CT is checked against the committed one. Then every
verified point (status ``optimal`` or ``unconfirmed``: both passed the mesh check) is solved
again on ``--factor`` times its reported mesh (fewer where that would exceed ``--largest``, but
at least twice), reached by doubling, each solve started from the one before and the first from
the point's own cycle, so that the reference is the same local optimum, not the neighbour's.
The reported CT is compared with that reference.

The mesh check's figure, ``mesh_change``, is the relative change of CT from N/2 to the reported
N (``[solver] mesh_estimate = "half"``), an estimate of the reported CT's own mesh error: this
script counts the points where it bounds the error against the reference, and prints the worst
ratio where it does not.

Each finer mesh can hold the coarser cycle (the same control on both halves of an interval), so
a reference below the reported CT by more than the mesh check's tolerance (``mesh_tol``
relative, or ``mesh_atol`` absolute: :func:`foilopt.ocp.quality.mesh_tolerance`) has left the
point's basin: that solve is retried with the robust barrier options, and if it is still that low
the point is counted apart (its reference CT is kept in the table). So an error of that sign is
below the tolerance by this rule; an error of the other sign (the reported CT below the finer one, as with a converging
mesh) is measured.

Writes ``results/mesh_bound.csv`` (one row per point, after each front) and prints one summary
row per front. Not a test: it takes about half an hour (free mode longest).
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np
import pandas as pd

from foilopt.io.results import write_csv
from foilopt.io.schema import Problem
from foilopt.ocp.quality import mesh_tolerance
from foilopt.ocp.solution import MESH_CHECKED, MeshSolve, Solution
from foilopt.ocp.solve import Optimizer, objective_of
from foilopt.studies.chains import Chain, run_chain

ROOT = Path(__file__).resolve().parents[1]


def shipped_fronts() -> list[str]:
    """Names of the shipped problems with a committed front."""
    return sorted(p.parent.name for p in (ROOT / "results").glob("*/pareto.json"))


def check_front(name: str, factor: int, largest: int) -> pd.DataFrame:
    """One row per point of the committed front: the CT reproduced, the estimate, the reference."""
    meta = json.loads((ROOT / "results" / name / "pareto.json").read_text())
    committed = pd.read_csv(ROOT / "results" / name / "pareto.csv")
    spec = meta["problem"]
    spec["panel"].update(rescore=False, correct=0)  # the panel loop needs the re-score, and moves no NLP optimum
    values = tuple(float(v) for v in meta["limits"])  # exact: the CSV's text need not read back to the bit
    if len(values) != len(committed):
        raise SystemExit(f"{name}: pareto.json lists {len(values)} limits, pareto.csv has {len(committed)} rows")
    references: dict[int, dict] = {}

    def reference(i: int, opt: Optimizer, sol: Solution) -> None:
        out = {"reference_n": math.nan, "reference_status": "", "reference_ct": math.nan, "error": math.nan,
               "error_abs": math.nan, "left_basin": False, "retried": False}  # fmt: skip
        if sol.status in MESH_CHECKED and sol.intervals in sol.meshes:
            out.update(_reference(opt, sol.limits, sol.meshes[sol.intervals], factor, largest))
        references[i] = out  # a point the chain's backward pass re-solves is seen again

    chain = Chain(spec, meta["channel"], values, mesh_check=bool(meta.get("mesh_check", True)))
    rows = run_chain(chain, on_solution=reference)
    solver = Problem.from_dict(spec).solver
    out = []
    for row, ref, (_, old) in zip(rows, (references[i] for i in range(len(rows))), committed.iterrows(), strict=True):
        out.append({"problem": name, "limit": row["limit"], "status": row["status"],
                    "committed_status": old.status, "intervals": row["intervals"], "ct": row["ct"],
                    "committed_ct": old.ct, "reproduced": bool(np.isclose(row["ct"], old.ct, rtol=1e-9, atol=0.0)),
                    "mesh_change": row["mesh_change"],
                    "tolerance": mesh_tolerance(row["ct"], solver.mesh_tol, solver.mesh_atol), **ref})  # fmt: skip
    return pd.DataFrame(out)


def _reference(opt: Optimizer, limits, mesh: MeshSolve, factor: int, largest: int) -> dict:
    """The reported mesh's objective against a solve on ``factor`` times its intervals (fewer
    where that exceeds ``largest``, at least twice), reached by doubling (see the module's
    docstring for the retry and for a reference that leaves the point's basin)."""
    n, top = mesh.intervals, factor * mesh.intervals
    while top > largest and top > 2 * n:
        top //= 2
    value = lambda m: objective_of(opt.transcribed(m.intervals).nlp, m.result.w, opt.objective)  # noqa: E731
    reported = value(mesh)
    tol = mesh_tolerance(reported, opt.problem.solver.mesh_tol, opt.problem.solver.mesh_atol)
    current, retried = mesh, False
    while current.intervals < top:
        coarse = current
        current = opt.solve_from_coarse(2 * coarse.intervals, limits, coarse)
        if not current.result.success or (value(current) - reported) / abs(reported) < -tol:
            current, retried = opt.solve_from_coarse(2 * coarse.intervals, limits, coarse, robust=True), True
        if not current.result.success:
            return {"reference_n": current.intervals, "reference_status": current.result.return_status,
                    "retried": retried}  # fmt: skip
    fine = value(current)
    left = (fine - reported) / abs(reported) < -tol
    return {"reference_n": top, "reference_status": current.result.return_status, "reference_ct": fine,
            "error": math.nan if left else reported / fine - 1, "error_abs": math.nan if left else reported - fine,
            "left_basin": bool(left), "retried": retried}  # fmt: skip


def summarise(df: pd.DataFrame) -> dict:
    """Counts for one front: points verified, references solved, estimates that bound the error."""
    v = df[np.isfinite(df.error)]
    est, err = v.mesh_change.abs(), v.error.abs()
    bounded = est >= err
    ratio = (err / est.where(est > 0)).max() if len(v) else math.nan
    ns = ", ".join(
        f"{k}: {c}" for k, c in df.intervals[df.status.isin(MESH_CHECKED)].value_counts().sort_index().items()
    )
    return {"problem": df.problem.iloc[0], "points": len(df), "reproduced": int(df.reproduced.sum()),
            "verified": int(df.status.isin(MESH_CHECKED).sum()), "references": len(v), "bounded": int(bounded.sum()),
            "worst error / estimate": ratio, "above tolerance": int((err > v.tolerance).sum()),
            "left the basin": int(df.left_basin.sum()), "retried": int(df.retried.sum()), "median |error|": err.median() if len(v) else math.nan,
            "max |error|": err.max() if len(v) else math.nan,
            "max |error| in CT": v.error_abs.abs().max() if len(v) else math.nan, "N": ns}  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problems", nargs="+", default=None, help="front names (default: every shipped front)")
    ap.add_argument("--factor", type=int, default=4, help="reference mesh = this x the reported N (default 4)")
    ap.add_argument(
        "--largest",
        type=int,
        default=800,
        help="the largest reference mesh (default 800; at least twice the reported N)",
    )
    ap.add_argument("--out", default=str(ROOT / "results" / "mesh_bound.csv"))
    args = ap.parse_args()
    names = args.problems or sorted(shipped_fronts(), key=lambda n: n.startswith("free"))  # free mode is slowest
    tables, summary = [], []
    for name in names:
        t0 = time.perf_counter()
        df = check_front(name, args.factor, args.largest)
        tables.append(df)
        s = summarise(df)
        s["time (s)"] = time.perf_counter() - t0
        summary.append(s)
        print(
            f"{s['problem']:<26} points {s['points']:3d}  reproduced {s['reproduced']:3d}  verified {s['verified']:3d}  "
            f"bounded {s['bounded']:3d}/{s['references']:<3d} worst error/estimate {s['worst error / estimate']:6.2f}  "
            f"error above the tolerance {s['above tolerance']}  retried {s['retried']}, left the basin {s['left the basin']}  "
            f"median |error| {s['median |error|']:.1e}  max {s['max |error|']:.1e} ({s['max |error| in CT']:.1e} in CT)  [{s['N']}]  {s['time (s)']:.0f} s",
            flush=True,
        )
        write_csv(
            Path(args.out), pd.concat(tables, ignore_index=True), exact="limit"
        )  # after each front: a stop keeps them
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
