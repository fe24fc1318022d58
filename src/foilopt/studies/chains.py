"""Continuation chains: a list of limits solved loose to tight, each point warm-started from
its neighbour; cached on disk per point; run in-process, in worker processes or on Dask.

A chain is described by numbers only (the problem as a dict, the limit values), so it
can be shipped to any worker: each worker rebuilds its NLPs from the spec (CasADi
objects do not pickle).
"""

from __future__ import annotations

import hashlib
import io
import json
import math
import sys
import time
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from foilopt import __version__, interrupt
from foilopt.io.results import atomic_write, jsonable, remove_stale_temporaries
from foilopt.io.schema import Problem
from foilopt.model.evaluate import reference_of
from foilopt.ocp.build import NLPResult
from foilopt.ocp.limits import resolve_limits
from foilopt.ocp.solve import Optimizer, Solution

#: Columns of a front's table, in order.
FRONT_COLUMNS = (
    "limit", "limit_ratio", "ct", "cp", "efficiency", "status", "iterations", "solve_time", "baseline_beta",
    "baseline_ct", "gain", "slope", "converged", "mesh_change", "attempts", "reason",
)  # fmt: skip


@dataclass(frozen=True)
class Chain:
    """One continuation chain: a problem and the values of one acceleration limit, loose to tight.

    Attributes
    ----------
    spec : dict
        The problem, as :meth:`Problem.to_dict` gives it.
    channel : str
        "heave" or "pitch": which acceleration limit is swept.
    limits : tuple of float
        The limit values (m/s^2 or rad/s^2), in the order solved.
    tags : dict
        Extra columns for every row (the design point of a sweep).
    verify : bool
        Run the mesh and regularization re-solves at every point.
    """

    spec: dict
    channel: str
    limits: tuple[float, ...]
    tags: tuple[tuple[str, Any], ...] = ()
    verify: bool = True

    def point_key(self, i: int) -> str:
        """Cache key of point ``i``: the spec, the channel and the path of limits up to it
        (a warm-started point depends on the points before it)."""
        blob = json.dumps(
            {"v": __version__, "code": code_fingerprint(), "spec": self.spec, "channel": self.channel,
             "path": self.limits[: i + 1], "verify": self.verify},
            sort_keys=True, default=str,
        )  # fmt: skip
        return hashlib.sha256(blob.encode()).hexdigest()[:24]


@lru_cache(maxsize=1)
def code_fingerprint() -> str:
    """A hash of foilopt's own source and CasADi's version: part of every cache key, so a point
    cached by other code (an edited checkout, another release under the same version) is never
    reused as if this code had computed it."""
    h = hashlib.sha256(ca.__version__.encode())
    package = Path(__file__).parents[1]
    for path in sorted(package.rglob("*.py")):
        h.update(str(path.relative_to(package)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def solution_row(sol: Solution, channel: str, reference_peak: float, attempts: int) -> dict[str, Any]:
    """One table row of a solved point."""
    limit = getattr(sol.limits, f"{channel}_accel")
    return {
        "limit": limit,
        "limit_ratio": limit / reference_peak,
        "ct": sol.ct if sol.ok else math.nan,
        "cp": sol.cp if sol.ok else math.nan,
        "efficiency": sol.efficiency if sol.ok else math.nan,
        "status": sol.status,
        "iterations": sol.iterations,
        "solve_time": sol.solve_time,
        "baseline_beta": sol.baseline_beta,
        "baseline_ct": sol.baseline_ct,
        "gain": sol.gain if sol.ok else math.nan,
        "slope": sol.sensitivity.get(f"{channel}_accel", math.nan),
        "converged": bool(sol.converged),
        "mesh_change": sol.mesh_change,
        "attempts": attempts,
        "reason": sol.reason,
    }


def _save(path: Path, row: dict[str, Any], sol: Solution | None) -> None:
    arrays: dict[str, np.ndarray] = {"row": np.array(json.dumps(jsonable(row)))}
    if sol is not None and sol.nlp_result is not None and sol.ok:
        r = sol.nlp_result
        arrays.update(w=r.w, lam_x=r.lam_x, lam_g=r.lam_g, backoff=np.array(json.dumps(sol.backoff)))
        f = sol.fine_result  # the 2N solution warm-starts the next point's mesh check
        if f is not None and f.success:
            arrays.update(fine_w=f.w, fine_lam_x=f.lam_x, fine_lam_g=f.lam_g)

    def write(tmp: Path) -> None:
        buf = io.BytesIO()
        np.savez(buf, **arrays)
        tmp.write_bytes(buf.getvalue())

    atomic_write(path, write)


def _load(path: Path, problem: Problem, limits) -> tuple[dict[str, Any], Solution | None]:
    with np.load(path) as data:
        row = json.loads(str(data["row"]))
        row = {k: (math.nan if v == "nan" else v) for k, v in row.items()}
        if "w" not in data:
            return row, None
        res = NLPResult(data["w"], data["lam_x"], data["lam_g"], math.nan, "Solve_Succeeded", True, 0, 0.0)
        backoff = json.loads(str(data["backoff"]))
        fine = None
        if "fine_w" in data:
            fine = NLPResult(data["fine_w"], data["fine_lam_x"], data["fine_lam_g"], math.nan, "Solve_Succeeded",
                             True, 0, 0.0)  # fmt: skip
    stub = Solution(status="optimal", ipopt_status="Solve_Succeeded", reason="", problem=problem, limits=limits,
                    nlp_result=res, backoff=backoff, fine_result=fine)  # fmt: skip
    return row, stub


def run_chain(chain: Chain, cache_dir: str | None = None, on_point: Callable[[dict], None] | None = None) -> list[dict]:
    """Solve a chain point by point, warm-starting each from the last optimum.

    A point whose warm start fails is retried cold (inside :meth:`Optimizer.solve`);
    one that still fails is recorded with its status and reason and the chain goes on
    from the last optimum. Finished points are cached under ``cache_dir`` and skipped
    on a rerun. This is the function workers run: it takes numbers, returns numbers.
    """
    problem = Problem.from_dict(chain.spec, source=chain.spec.get("name", "<chain>"))
    ref = reference_of(problem)
    ref_peak = ref.peak_accel(chain.channel)
    limits = resolve_limits(problem, ref)
    opt: Optimizer | None = None  # built on the first point not in the cache
    last: Solution | None = None
    rows = []
    cache = Path(cache_dir) if cache_dir else None
    for i, value in enumerate(chain.limits):
        path = cache / f"{chain.point_key(i)}.npz" if cache else None
        point_limits = limits.with_(**{f"{chain.channel}_accel": float(value)})
        if path is not None and path.exists():
            row, stub = _load(path, problem, point_limits)
            last = stub or last
        else:
            opt = opt or Optimizer(problem, verify_solution=chain.verify)
            sol = opt.solve(point_limits, warm=last)
            interrupt.check()  # an interrupted solve is neither cached nor reported
            attempts = 1 + sum("failed (" in n for n in sol.notes)  # each retry leaves a note
            row = solution_row(sol, chain.channel, ref_peak, attempts)
            if sol.ok:
                last = sol
            if path is not None:
                _save(path, row, sol)
        row = {**dict(chain.tags), **row}
        rows.append(row)
        if on_point:
            on_point(row)
    return rows


class Progress:
    """Points done, failures and rate on one line of stderr."""

    def __init__(self, total: int, label: str, enabled: bool) -> None:
        self.total, self.label, self.enabled = total, label, enabled
        self.done = self.failed = 0
        self.start = time.perf_counter()
        self._last = -1.0

    def update(self, rows: list[dict] | dict) -> None:
        rows = [rows] if isinstance(rows, dict) else rows
        self.done += len(rows)
        self.failed += sum(r["status"] != "optimal" for r in rows)
        if not self.enabled:
            return
        now = time.perf_counter() - self.start
        tty = sys.stderr.isatty()
        if not tty and self.done < self.total and now - self._last < 5.0:
            return
        self._last = now
        rate = self.done / now if now > 0 else 0.0
        line = f"{self.label}: {self.done}/{self.total} points, {self.failed} failed, {rate:.1f} points/s, {now:.1f} s"
        sys.stderr.write(("\r" + line + ("\n" if self.done >= self.total else "")) if tty else line + "\n")
        sys.stderr.flush()


def run_chains(
    chains: list[Chain],
    jobs: int = 1,
    scheduler: str | None = None,
    cache_dir: str | None = None,
    show_progress: bool = False,
    label: str = "sweep",
) -> list[dict]:
    """Run chains in-process (``jobs=1``), in ``jobs`` worker processes, or on the Dask
    cluster at ``scheduler`` (``tcp://host:port``). Rows come back in chain order."""
    if cache_dir:
        Path(cache_dir).mkdir(parents=True, exist_ok=True)
        remove_stale_temporaries(Path(cache_dir))
    bar = Progress(sum(len(c.limits) for c in chains), label, show_progress)
    results: list[list[dict] | None] = [None] * len(chains)
    if scheduler:
        from distributed import Client
        from distributed import as_completed as dask_completed

        with Client(scheduler, timeout="30s") as client:
            futures = {client.submit(run_chain, c, cache_dir, pure=False): i for i, c in enumerate(chains)}
            for fut in dask_completed(futures):
                results[futures[fut]] = fut.result()
                bar.update(results[futures[fut]])  # type: ignore[arg-type]
    elif jobs > 1 and len(chains) > 1:
        pool = ProcessPoolExecutor(max_workers=jobs)
        try:
            futs = {pool.submit(run_chain, c, cache_dir): i for i, c in enumerate(chains)}
            for fut in as_completed(futs):
                results[futs[fut]] = fut.result()
                bar.update(results[futs[fut]])  # type: ignore[arg-type]
        except KeyboardInterrupt:  # stop the workers now; finished points are cached
            for proc in list(getattr(pool, "_processes", {}).values()):
                proc.terminate()
            raise
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
    else:
        for i, c in enumerate(chains):
            results[i] = run_chain(c, cache_dir, on_point=bar.update)
    return [row for chunk in results for row in chunk]  # type: ignore[union-attr]


def split(values: list[float], parts: int) -> Iterator[list[float]]:
    """Contiguous chunks of ``values`` (for parallel sub-chains of one front)."""
    for chunk in np.array_split(np.asarray(values, dtype=float), max(1, min(parts, len(values)))):
        if chunk.size:
            yield [float(v) for v in chunk]
