"""Benchmark (issue 13): how reproducible a front's CT is, when nothing but round-off changes.

The 40-point ``paper-st04`` front (quasi-steady, N = 100, d = 3, no panel re-score) is solved
twice: as shipped, and with the flow speed U multiplied by 1 + 4e-16 (a few units in the last
place: the physics moves by about 1e-15 of CT). Every floating-point result downstream changes
in its last bits, and with it Ipopt's path: where a point moves by more than that, the solver went
to a nearby local optimum, or stopped elsewhere inside its tolerance. Where a point is reported on
another mesh than before (its mesh change near ``mesh_tol``), the change includes that mesh's
error, and is reported apart. The change on the same mesh is a floor under any claim that two
runs, machines or formulations give "the same CT": a change of the code that only reorders
floating-point operations moves the fronts by as much.

    python benchmarks/roundoff.py

Prints a table and writes ``results/roundoff.csv``; with and without the mesh check, for both
``[solver] control`` values. Not a test: it measures a property of the solver's path, not of
the model.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).parent))

from bench_table import Rows, header  # noqa: E402

import foilopt  # noqa: E402
from foilopt.io.results import write_csv  # noqa: E402
from foilopt.ocp.solution import CONVERGED  # a converged optimum, verified or not
from foilopt.studies.pareto import front_limits, pareto  # noqa: E402

ROOT = Path(__file__).parents[1]
#: The relative change of U: a few units in the last place of 0.4 m/s.
NUDGE = 4e-16


def measure() -> list[dict]:
    rows = Rows()
    problem = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04.toml").replace(rescore=False)
    limits, _ = front_limits(problem, "heave", 40)
    nudged_speed = problem.flow.speed * (1 + NUDGE)
    assert nudged_speed != problem.flow.speed
    for control in ("constant", "linear"):
        for check in (False, True):
            base = problem.replace(control=control)
            a = pareto(base, limits=limits, mesh_check=check)
            b = pareto(base.replace(speed=nudged_speed), limits=limits, mesh_check=check)
            both = (a.status.isin(CONVERGED) & b.status.isin(CONVERGED)).to_numpy()
            same_mesh = (a.intervals == b.intervals).to_numpy()
            rel = ((b.ct - a.ct) / a.ct.abs()).to_numpy()
            same = rel[both & same_mesh]  # the same mesh reported: what moved is the optimum on it
            moved = np.abs(same) > 1e-9
            other = rel[both & ~same_mesh]  # another mesh reported: the change includes the mesh error
            what = f"control = {control}, {'verified' if check else 'unverified'}"
            rows.add(f"CT moved by U x (1 + {NUDGE:g}): largest |relative|, same mesh, {what}",
                     float(np.max(np.abs(same))), "-", "",
                     f"{int(moved.sum())} of {same.size} points both optimal on the same mesh moved by more than "
                     f"1e-9 (higher at {int((same > 1e-9).sum())}, lower at {int((same < -1e-9).sum())}); reported "
                     f"on another mesh: {other.size} point(s)"
                     + (f", moved by {', '.join(f'{v:+.1e}' for v in other)}" if other.size else "")
                     + f"; status changed at {int((a.status != b.status).sum())}; iterations differ at "
                     f"{int((a.iterations != b.iterations).sum())}")  # fmt: skip
    return rows


def main() -> None:
    header()
    rows = measure()
    path = ROOT / "results" / "roundoff.csv"
    write_csv(path, pd.DataFrame(rows))
    print(f"\nwrote {path}")


if __name__ == "__main__":
    main()
