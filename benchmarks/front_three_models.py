"""A front of the paper case scored by the three force models: for each limit, the optimum of the
quasi-steady NLP and of the unsteady NLP, each with its baseline, by the quasi-steady model, the
unsteady model and the panel method. Prints a table (not a test).

    python benchmarks/front_three_models.py [--points 10] [--intervals 100]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

import foilopt
from foilopt.ocp.solve import Optimizer

ROOT = Path(__file__).parents[1]
MODELS = ("quasi-steady", "unsteady", "panel")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=10)
    ap.add_argument("--intervals", type=int, default=100)
    args = ap.parse_args()
    base = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04.toml").replace(intervals=args.intervals)
    rows = []
    for forces in ("quasi-steady", "unsteady"):
        p = base.replace(forces=forces, rescore=False)
        front = foilopt.pareto(p, points=args.points)
        opt = Optimizer(p, mesh_check=False)
        for r in front.itertuples():
            if not isinstance(r.status, str) or r.status in ("infeasible", "failed"):
                continue
            sol = opt.solve(opt.limits.with_(heave_accel=r.limit), rescore=False)
            row = {"NLP": forces, "limit_ratio": r.limit_ratio, "status": r.status, "baseline_scale": r.baseline_scale}
            if sol.baseline_profile:
                beta = None if sol.baseline_profile == "harmonic" else sol.baseline_beta
                btraj = foilopt.evaluate(p, sol.baseline_profile, beta, sol.baseline_scale).trajectory
            for model in MODELS:
                ct = foilopt.score_trajectory(p, sol.trajectory, model).ct
                row[f"CT {model}"] = ct
                if sol.baseline_profile:
                    b = foilopt.score_trajectory(p, btraj, model).ct
                    row[f"gain {model}"] = ct / b - 1 if b > 0 else float("nan")
            rows.append(row)
    table = pd.DataFrame(rows)
    pd.set_option("display.width", 200)
    print(table.to_string(index=False, float_format=lambda v: f"{v:.4f}"))


if __name__ == "__main__":
    main()
