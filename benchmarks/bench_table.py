"""The benchmark scripts' one table: each row printed as it is measured, and kept for
``results/benchmarks.csv`` (``run_all.py`` gathers every script's rows)."""

from __future__ import annotations

import argparse
from collections.abc import Callable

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
