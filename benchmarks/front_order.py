"""Benchmark (issue 13): ``[solver] front_order = "tight_first"`` on every shipped front and sweep,
against the default (loose first), in one run on this machine.

    python benchmarks/front_order.py [--jobs 2] [--no-write]

A chain solves its limits one after another, each point warm-started from the optimum before it.
Loose to tight (the default), that optimum violates the tighter limit by the step, and Ipopt
first has to restore feasibility; tight to loose, it meets the looser limit, and Ipopt starts
from a feasible point. The NLP is not convex, so the two directions can end at different local
optima: the table counts the points where CT is higher, within 1e-6 (relative) and lower, with
the lowest change on the same reported mesh apart (a change on another mesh includes that mesh's
error). ``optimum_spread.py`` measures each direction against the best optimum several paths find.

Runs as ``warm_push.py`` does (the same function): each study as ``foilopt regenerate`` runs it,
and with ``--set solver.front_order=tight_first``, a front at the shipped front's own limits.
Prints one summary row per study and a total, and writes ``results/front_order.csv`` (one row per
point). Not a test: timings depend on the machine and its load.
"""

from __future__ import annotations

import argparse

from warm_push import compare


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=2, help="studies run at once (worker processes)")
    ap.add_argument("--no-write", action="store_true", help="print only; do not write results/front_order.csv")
    args = ap.parse_args()
    compare({"solver.front_order": "tight_first"},
            'front_order = "tight_first" against the default (loose_first), CT relative to the default\'s; Ipopt on '
            "the reported meshes", "tight_first", None if args.no_write else "front_order.csv", args.jobs)  # fmt: skip


if __name__ == "__main__":
    main()
