"""What the benchmark scripts share: their one table (each row printed as it is measured, and
kept for ``results/benchmarks.csv``: ``run_all.py`` gathers every script's rows), and
:func:`clocks`, which splits a run's wall time into foilopt's phases."""

from __future__ import annotations

import argparse
import time
from collections import defaultdict
from collections.abc import Callable, Iterator
from contextlib import contextmanager

import foilopt.ocp.solve as solve_module
from foilopt.model.baseline import Baselines
from foilopt.ocp.ipopt import IpoptSolver
from foilopt.ocp.nlp import CycleNLP
from foilopt.ocp.panel_check import PanelScores
from foilopt.studies.ahead import BaselinesAhead

#: The meshes the scaling benchmarks run on (N = 800 / N = 100 is the issue's linearity check).
MESHES = (50, 100, 200, 400, 800)


def header() -> None:
    """The table's header line."""
    print(f"{'benchmark':<62} {'value':>10} {'unit':<6} {'target':<9} note")


class Rows(list):
    """The rows a script measured (dicts with ``benchmark, value, unit, target, note``)."""

    def add(self, name: str, value: float, unit: str, target: str = "", note: str = "") -> None:
        """Keep one row and print it at once (a long run shows its progress)."""
        self.append({"benchmark": name, "value": value, "unit": unit, "target": target, "note": note})
        print(f"{name:<62} {value:>10.4g} {unit:<6} {target:<9} {note}", flush=True)


def main_over_meshes(doc: str, measure: Callable[[tuple[int, ...]], list]) -> None:
    """A script's ``main``: ``--meshes`` (default :data:`MESHES`), the header, then ``measure``."""
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("--meshes", type=int, nargs="+", default=list(MESHES))
    args = ap.parse_args()
    header()
    measure(tuple(args.meshes))


@contextmanager
def clocks() -> Iterator[dict[str, float]]:
    """Accumulate the time of foilopt's phases while a front or sweep runs in this process (its
    functions monkeypatched, then restored): Ipopt's own time, building, the baseline search (or the
    wait for a background worker's), the dense-grid check and the inline panel check, by name; and
    Ipopt's time and iterations on each mesh (``"ipopt N=100"``, ``"iterations N=100"``). Work in
    other processes is not seen. A clock counts only the outermost of its calls (a search a
    background worker missed runs inside the wait for it)."""
    spent: dict[str, float] = defaultdict(float)
    patched: list[tuple[object, str, Callable]] = []
    running: dict[str, int] = defaultdict(int)

    def wrap(owner: object, name: str, clock: str) -> None:
        original = getattr(owner, name)

        def timed(*args, **kwargs):
            running[clock] += 1
            t0 = time.perf_counter()
            try:
                return original(*args, **kwargs)
            finally:
                running[clock] -= 1
                if not running[clock]:
                    spent[clock] += time.perf_counter() - t0

        patched.append((owner, name, original))
        setattr(owner, name, timed)

    original_solve = IpoptSolver.solve

    def timed_solve(self, *args, **kwargs):  # Ipopt's own time, from the result; and by mesh
        result = original_solve(self, *args, **kwargs)
        spent["ipopt"] += result.solve_time
        spent[f"ipopt N={self.nlp.N}"] += result.solve_time
        spent[f"iterations N={self.nlp.N}"] += result.iterations
        return result

    patched.append((IpoptSolver, "solve", original_solve))
    IpoptSolver.solve = timed_solve
    wrap(CycleNLP, "__init__", "build")
    wrap(IpoptSolver, "function", "build")
    wrap(Baselines, "best", "baseline")
    wrap(BaselinesAhead, "best", "baseline")
    wrap(solve_module, "dense_grid_check", "verify")
    wrap(PanelScores, "submit", "panel")  # inline: the scores are computed in submit
    try:
        yield spent
    finally:
        for owner, name, original in reversed(patched):
            setattr(owner, name, original)
