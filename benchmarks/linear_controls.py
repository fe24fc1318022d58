"""The shipped fronts and sweeps again with ``[solver] control = "linear"``, against the committed
ones (constant controls, the default): statuses, meshes, iterations, solver time and CT, front by
front. Not a test: it regenerates every shipped problem (about 10 min on 2 cores).

    python benchmarks/linear_controls.py [--jobs 2] [--keep DIR]

Each problem file is copied with ``control = "linear"`` added to its ``[solver]`` section and run
by ``foilopt regenerate`` into a temporary folder (``--keep`` to keep it). Prints one row per
front and every point whose status differs, and writes ``results/linear_controls.csv``
(CT columns: the relative difference, linear against constant, over the points converged in both:
optimal or unverified; the optimal_ columns count those too).
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

from foilopt.io.results import write_csv
from foilopt.ocp.solution import CONVERGED  # a converged optimum, verified or not

ROOT = Path(__file__).resolve().parents[1]
TABLES = ("pareto.csv", "sweep.csv")


def linear_problems(target: Path) -> None:
    """Every shipped problem file, with ``control = "linear"`` in its ``[solver]`` section."""
    target.mkdir(parents=True, exist_ok=True)
    for path in sorted((ROOT / "problems").glob("*.toml")):
        text = path.read_text(encoding="utf-8")
        if re.search(r"^\[solver\]\s*$", text, flags=re.M):
            text = re.sub(r"^\[solver\]\s*$", '[solver]\ncontrol = "linear"', text, count=1, flags=re.M)
        else:
            text += '\n[solver]\ncontrol = "linear"\n'
        (target / path.name).write_text(text, encoding="utf-8")


def compare(linear_root: Path) -> pd.DataFrame:
    """One row per shipped front or sweep: the committed table against the linear one."""
    rows = []
    for table in TABLES:
        for before_path in sorted((ROOT / "results").glob(f"*/{table}")):
            after_path = linear_root / before_path.parent.name / table
            a, b = pd.read_csv(before_path), pd.read_csv(after_path)
            both = (a.status.isin(CONVERGED) & b.status.isin(CONVERGED)).to_numpy()
            rel = ((b.ct - a.ct) / a.ct.abs()).to_numpy()[both]
            changed = [f"{i}: {a.status[i]} -> {b.status[i]}" for i in range(len(a)) if a.status[i] != b.status[i]]
            rows.append({
                "table": f"{before_path.parent.name}/{table}", "points": len(a),
                "optimal_constant": int(a.status.isin(CONVERGED).sum()), "optimal_linear": int(b.status.isin(CONVERGED).sum()),
                "mean_intervals_constant": a.intervals.mean(), "mean_intervals_linear": b.intervals.mean(),
                "iterations_constant": int(a.iterations.sum()), "iterations_linear": int(b.iterations.sum()),
                "solve_time_constant_s": a.solve_time.sum(), "solve_time_linear_s": b.solve_time.sum(),
                "ct_rel_median": np.median(rel) if rel.size else np.nan,
                "ct_rel_min": rel.min() if rel.size else np.nan, "ct_rel_max": rel.max() if rel.size else np.nan,
                "lower_than_mesh_tol": int((rel < -1e-3).sum()), "status_changes": "; ".join(changed),
            })  # fmt: skip
    return pd.DataFrame(rows)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--keep", type=Path, help="regenerate into this folder and keep it")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        work = args.keep or Path(tmp)
        linear_problems(work / "problems")
        cmd = [sys.executable, "-m", "foilopt.cli", "regenerate", "--problems", str(work / "problems"),
               "--out", str(work / "results"), "--jobs", str(args.jobs), "--quiet"]  # fmt: skip
        code = subprocess.run(cmd).returncode  # 1: some study reported a point that is not optimal
        if code not in (0, 1):
            raise SystemExit(f"foilopt regenerate exited {code}")
        table = compare(work / "results")
    with pd.option_context("display.width", 250, "display.max_columns", 20, "display.max_colwidth", 60):
        print(table.drop(columns="status_changes").to_string(index=False, float_format=lambda v: f"{v:.3g}"))
        for _, row in table[table.status_changes != ""].iterrows():
            print(f"{row.table}: {row.status_changes}")
    write_csv(ROOT / "results" / "linear_controls.csv", table)


if __name__ == "__main__":
    main()
