"""Does each shipped front's mesh check bound the error of the CT it reports? (issue 13, item 3)

    python benchmarks/mesh_bound.py [--problems paper-st04 heave-st04 ...] [--factor 4]

For every shipped problem with a committed front (``results/<name>/pareto.csv`` and its
``pareto.json``), the front's chain is solved again as ``foilopt pareto`` solves it (the same
limits, loose to tight, warm-started; no panel re-score, which does not move the NLP's optimum),
and each point's CT is checked against the committed one. Then every verified point (status
``optimal`` or ``unconfirmed``: both passed the mesh check) is solved once more on ``--factor``
times its reported mesh (at most ``--largest``, and at least twice), started from its own reported solution (so that the reference is the
same local optimum, not the neighbour's; reached by doubling, each solve from the last), and its
reported CT is compared with that reference. A reference that lands lower than the reported CT
by more than ``mesh_tol`` has left the point's basin (it could have kept the reported cycle): it
is counted apart, not as an error.

The mesh check's figure, ``mesh_change``, is the relative change of CT from N/2 to the reported
N (``[solver] mesh_estimate = "half"``). It is meant as an estimate from above of the reported CT's
own mesh error: this script counts the points where it is, and prints the worst ratio where it
is not. The reference has a mesh error of its own (about 1/16 of the reported one where the error
falls as 1/N^2), so an error within that of the estimate is not counted as a miss.

Writes ``results/mesh_bound.csv`` (one row per point) and prints one summary row per front. Not a
test: it takes minutes (free mode longest), and what it measures is a property of the shipped
fronts, reported in the issue's note.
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
from foilopt.model.evaluate import reference_of
from foilopt.model.limits import resolve_limits, with_limits
from foilopt.ocp.solve import Optimizer, objective_of
from foilopt.studies.pareto import front_limits
from foilopt.studies.swept import limit_name, swept

ROOT = Path(__file__).resolve().parents[1]
VERIFIED = ("optimal", "unconfirmed")


def shipped_fronts() -> list[str]:
    """Names of the shipped problems with a committed front."""
    return sorted(p.parent.name for p in (ROOT / "results").glob("*/pareto.json"))


def check_front(name: str, factor: int, largest: int) -> pd.DataFrame:
    """One row per point of the committed front: the CT reproduced, the estimate, the reference."""
    meta = json.loads((ROOT / "results" / name / "pareto.json").read_text())
    committed = pd.read_csv(ROOT / "results" / name / "pareto.csv")
    spec, channel = meta["problem"], meta["channel"]
    spec["panel"]["rescore"] = False
    problem = Problem.from_dict(spec, source=f"results/{name}/pareto.json")
    # The limits as pareto computes them: the CSV's 12 digits are not enough to retrace the chain
    # (a change of 1e-12 in a limit moves some points to a neighbouring local optimum).
    values, _ = front_limits(problem, channel, int(meta["points"]))
    if len(values) != len(committed) or not np.allclose(values, committed.limit, rtol=1e-10, atol=0.0):
        raise SystemExit(f"{name}: the front's limits are not those of pareto.csv")
    if swept(channel).structural:  # as run_chain: the swept limit's rows exist only if it is set
        problem = with_limits(problem, **{swept(channel).key: float(values[0])})
    base = resolve_limits(problem, reference_of(problem))
    opt = Optimizer(problem, mesh_check=bool(meta.get("mesh_check", True)))
    objective = opt.objective
    rows, last = [], None
    for value, (_, row) in zip(values, committed.iterrows(), strict=True):
        limits = base.with_(**{limit_name(channel): float(value)})
        sol = opt.solve(limits, warm=last, rescore=False)
        if any(m.result.success for m in sol.meshes.values()):
            last = sol
        out = {"problem": name, "limit": value, "status": sol.status, "committed_status": row.status,
               "intervals": sol.intervals, "ct": sol.ct, "committed_ct": row.ct,
               "reproduced": bool(np.isclose(sol.ct, row.ct, rtol=1e-9, atol=0.0)),
               "mesh_change": sol.mesh_change, "mesh_tol": problem.solver.mesh_tol}  # fmt: skip
        out.update(reference_n=math.nan, reference_status="", error=math.nan, left_basin=False)
        if sol.status in VERIFIED and sol.intervals in sol.meshes:
            out.update(_reference(opt, limits, sol.meshes[sol.intervals], factor, largest, objective))
        rows.append(out)
    return pd.DataFrame(rows)


def _reference(opt: Optimizer, limits, mesh, factor: int, largest: int, objective: str) -> dict:
    """The reported mesh's objective against a solve on ``factor`` times its intervals (at most
    ``largest``, at least twice), reached by doubling, each solve started from the one before.

    Each doubling can represent the coarser cycle (the same controls on both halves of an
    interval), so a finer optimum of the same basin is no worse than a coarser one, up to the
    mesh error of the quadrature. A finer solve that lands lower than the reported objective by
    more than ``mesh_tol`` has left that basin (in free mode the start's barrier pushes it out):
    it is flagged, not counted as an error."""
    n, top = mesh.intervals, factor * mesh.intervals
    while top > largest and top > 2 * n:
        top //= 2
    reported = objective_of(opt.transcribed(n).nlp, mesh.result.w, objective)
    current = mesh
    while current.intervals < top:
        current = opt._solve_on(2 * current.intervals, limits, current, warm=None)
        if not current.result.success:
            return {"reference_n": current.intervals, "reference_status": current.result.return_status}
    fine = objective_of(opt.transcribed(top).nlp, current.result.w, objective)
    left = (fine - reported) / abs(reported) < -opt.problem.solver.mesh_tol
    return {"reference_n": top, "reference_status": current.result.return_status,
            "error": math.nan if left else reported / fine - 1, "left_basin": bool(left)}  # fmt: skip


def summarise(df: pd.DataFrame) -> dict:
    """Counts for one front: points verified, references solved, estimates that bound the error."""
    v = df[np.isfinite(df.error)]
    est, err = v.mesh_change.abs(), v.error.abs()
    slack = err / (v.reference_n / v.intervals) ** 2  # the reference's own error, were it to fall as 1/N^2
    bounded = est >= err - slack
    ratio = (err / est.where(est > 0)).max() if len(v) else math.nan
    ns = ", ".join(f"{k}: {c}" for k, c in df.intervals[df.status.isin(VERIFIED)].value_counts().sort_index().items())
    return {"problem": df.problem.iloc[0], "points": len(df), "reproduced": int(df.reproduced.sum()),
            "verified": int(df.status.isin(VERIFIED).sum()), "references": len(v), "bounded": int(bounded.sum()),
            "worst error / estimate": ratio, "above mesh_tol": int((err > v.mesh_tol).sum()),
            "left the basin": int(df.left_basin.sum()), "median |error|": err.median() if len(v) else math.nan,
            "max |error|": err.max() if len(v) else math.nan, "N": ns}  # fmt: skip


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
            f"error above mesh_tol {s['above mesh_tol']}  reference left the basin {s['left the basin']}  "
            f"median |error| {s['median |error|']:.1e}  max {s['max |error|']:.1e}  [{s['N']}]  {s['time (s)']:.0f} s",
            flush=True,
        )
        write_csv(Path(args.out), pd.concat(tables, ignore_index=True))  # after each front: a stop keeps them
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
