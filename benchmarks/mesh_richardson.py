"""Would a Richardson estimate let the mesh check pass coarser meshes, and would it still bound
the error? Measured on the paper-st04 front (quasi-steady, 40 points, no panel re-score).

    python benchmarks/mesh_richardson.py [--control linear]     # about 2 min on 2 cores

Issue 13 asks for a mesh-error estimate without a second full solve, e.g. Richardson from a
subsample. The shipped check (``[solver] mesh_estimate = "half"``) takes the change of CT from
N/2 to N as N's error. Richardson's estimate with three meshes N/4, N/2, N takes the observed
order ``p = log2(d1 / d2)`` (``d1 = CT(N/2) - CT(N/4)``, ``d2 = CT(N) - CT(N/2)``) and the error
``Fs |d2| / (2^p - 1)``, Roache's grid convergence index with the safety factor ``Fs = 1.25`` of
three grids, ``p`` capped at 2 (the constant controls' error falls as 1/N^2, docs/speed.md, "Linear controls"); where
the convergence is not monotone (``d1``, ``d2`` of different signs, or ``|d2| >= |d1|``) it falls
back to ``|d2|``. An N/4 solve costs little, so where Richardson passes N and the half rule does
not, the solves on 2N and 4N are saved.

Each mesh's front is traced as ``foilopt pareto`` traces it (warm-started along the front, the
dense-grid check only), on N = 25 ... 1600 (a point not optimal on a mesh counts as failing
every check that needs it; Richardson falls back to the half rule where N/4 failed), and each estimate at N = 100, 200 and 400 is compared
with the "true" error against N = 1600 (itself a reference, not the exact value). Prints one row per N
and writes ``results/mesh_richardson.csv`` (``mesh_richardson_linear.csv`` with ``--control linear``:
CT per point and mesh). Not a test.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

import foilopt
from foilopt.io.results import write_csv
from foilopt.ocp.solution import CONVERGED  # a converged optimum, verified or not
from foilopt.studies.pareto import front_limits

ROOT = Path(__file__).resolve().parents[1]
MESHES = (25, 50, 100, 200, 400, 800, 1600)
JUDGED = (100, 200, 400)
SAFETY = 1.25  # Roache's factor for three grids
P_MAX = 2.0


def richardson(ct4: np.ndarray, ct2: np.ndarray, ct1: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The Richardson estimate of the finest mesh's error (absolute), whether the three meshes
    converged monotonically, and the observed order (capped)."""
    d1, d2 = ct2 - ct4, ct1 - ct2
    monotone = (np.sign(d1) == np.sign(d2)) & (np.abs(d2) < np.abs(d1))  # False where N/4 failed (NaN)
    with np.errstate(divide="ignore", invalid="ignore"):
        p = np.clip(np.log2(np.abs(d1 / d2)), 0.5, P_MAX)
    return np.where(monotone, SAFETY * np.abs(d2) / (2**p - 1), np.abs(d2)), monotone, p


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--control", choices=("constant", "linear"), default="constant")
    control = ap.parse_args().control
    problem = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04.toml").replace(rescore=False, control=control)
    limits, _ = front_limits(problem, "heave", 40)
    ct = {}
    for n in MESHES:
        front = foilopt.pareto(problem.replace(intervals=n, max_intervals=max(n, 800)), limits=limits, mesh_check=False)
        ct[n] = np.where(front.status.isin(CONVERGED), front.ct, np.nan)  # a point not converged counts nowhere
        if np.isnan(ct[n]).any():
            print(f"N = {n}: {int(np.isnan(ct[n]).sum())} points not optimal")
    reference = ct[MESHES[-1]]
    tol = problem.solver.mesh_tol
    print(f"{'N':>5} {'passes: half':>13} {'Richardson':>11} {'true error < tol':>17} {'bounds: half':>13} "
          f"{'Richardson':>11} {'worst true/est: half':>21} {'Richardson':>11} {'observed p':>16}")  # fmt: skip
    for n in JUDGED:
        rich, monotone, p = richardson(ct[n // 4], ct[n // 2], ct[n])
        half = np.abs(ct[n] - ct[n // 2])
        true = np.abs(ct[n] - reference)
        scale = np.maximum(np.abs(ct[n]), problem.solver.mesh_atol / tol)  # mesh_tolerance_abs's floor
        print(f"{n:>5} {int((half / scale < tol).sum()):>13} {int((rich / scale < tol).sum()):>11} "
              f"{int((true / scale < tol).sum()):>17} {int((half >= true).sum()):>13} {int((rich >= true).sum()):>11} "
              f"{np.nanmax(true / half):>21.2f} {np.nanmax(true / rich):>11.2f} "
              f"{np.median(p[monotone]):>6.2f} [{p[monotone].min():.2f}, {p[monotone].max():.2f}]")  # fmt: skip
    table = pd.DataFrame({"limit": limits, **{f"ct_N{n}": ct[n] for n in MESHES}})
    out = ROOT / "results" / ("mesh_richardson.csv" if control == "constant" else f"mesh_richardson_{control}.csv")
    write_csv(out, table, exact="limit")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
