"""Fronts and sweeps: monotone, above the baseline, multiplier slopes, resume, Dask = local."""

import math
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest

import foilopt
from foilopt.cli import main
from foilopt.studies.pareto import family_curve, pareto
from foilopt.studies.sweep import sweep, sweep_chains

from .conftest import ROOT, kill_once

NO_PANEL = {"panel": {"rescore": False}}  # these tests check the fronts' machinery, not the flow
FRONT = {"limits": {"heave_accel_ratio": 0.9}, "solver": {"intervals": 40}, **NO_PANEL}


@pytest.fixture(scope="module")
def problem():
    return foilopt.Problem.from_dict(FRONT)


@pytest.fixture(scope="module")
def front(problem):
    return pareto(problem, points=14, mesh_check=False)


def test_front_spans_from_loose_to_the_smallest_feasible_limit(front, problem):
    ref = problem.motion.heave_amplitude * problem.foil.chord * (2 * math.pi * 0.4 * 0.4 / 0.15) ** 2
    assert front.limit.iloc[0] == pytest.approx(3 * ref)
    smallest = front.smallest_limit.iloc[0]
    assert 0 < smallest < front.limit.min() <= smallest * 1.01
    assert (np.diff(front.limit) < 0).all()
    assert (front.status == "unverified").all()
    np.testing.assert_allclose(front.limit_ratio, front.limit / ref)


def test_front_is_monotone(front):
    """CT cannot rise as the limit tightens (every tighter cycle is feasible for a looser limit)."""
    assert (np.diff(front.ct) <= 1e-7 * front.ct.abs().max()).all()


def test_every_point_at_least_its_baseline(front):
    """Every baseline, nominal or at a reduced amplitude, is a motion the optimiser could
    choose: no point falls below its own. The gain is defined where the baseline makes thrust."""
    nominal, reduced = front.baseline_scale == 1, front.baseline_scale < 1
    assert nominal.sum() >= 5 and reduced.sum() >= 1  # both regimes are on the front
    has = front.baseline_ct.notna()
    assert (front.ct[has] >= front.baseline_ct[has] - 1e-9).all()
    positive = front.baseline_ct > 0
    assert (front.gain[positive] >= -1e-9).all() and front.gain[~positive].isna().all()


def test_multiplier_slope_agrees_with_the_front(front, problem):
    """The multiplier slope dCT/dlimit, integrated along the front, gives its CT drop; and at
    points of the front it matches a central finite difference of CT(limit) (to 1e-3; measured
    5e-5 and 1e-6).

    Pointwise, where the front is steep, with a step of 1e-4 of the limit: CT(limit) has kinks
    where a switch moves from one interval to the next on this coarse mesh, and a step of 1%
    straddles one at point 8 (a difference 4% off the multiplier, which is right on either side)."""
    lim, ct, slope = front.limit.to_numpy(), front.ct.to_numpy(), front.slope.to_numpy()
    integral = np.sum(0.5 * (slope[1:] + slope[:-1]) * -np.diff(lim))
    assert integral == pytest.approx(ct[0] - ct[-1], rel=0.05)
    for i in (8, 10):
        assert slope[i] > 0.2
        a = lim[i]
        around = pareto(problem, limits=[1.0001 * a, a, 0.9999 * a], mesh_check=False)
        fd = (around.ct.iloc[0] - around.ct.iloc[2]) / (2e-4 * a)
        assert around.slope.iloc[1] == pytest.approx(fd, rel=1e-3)


def test_explicit_limits_and_parallel_sub_chains(problem, front):
    values = front.limit.iloc[[2, 5, 8]].tolist()
    two = pareto(problem, limits=values, jobs=2, mesh_check=False)
    assert two.limit.tolist() == sorted(values, reverse=True)
    assert (two.status == "unverified").all()
    # Another warm-start path: the NLP is not convex, and on this coarse mesh (N = 40) the two
    # paths can settle in optima that differ below the mesh-convergence tolerance.
    np.testing.assert_allclose(two.ct, front.ct.iloc[[2, 5, 8]], rtol=1e-3)


def test_a_tight_first_front_is_a_front(problem, front):
    """``[solver] front_order = "tight_first"`` through :func:`pareto`: the same table (loose to
    tight), every point optimal, monotone and at least its baseline, as loose first. (The order
    itself: the next test. Not the same CTs: on this coarse mesh two of the 14 points settle in
    other local optima, 1.7e-3 higher and 1.0e-3 lower.)"""
    tight = pareto(problem.replace(front_order="tight_first"), limits=front.limit.tolist(), mesh_check=False)
    assert tight.limit.tolist() == front.limit.tolist()
    assert (tight.status == "unverified").all()
    assert (np.diff(tight.ct) <= 1e-7 * tight.ct.abs().max()).all()
    has = tight.baseline_ct.notna()
    assert has.sum() >= 5 and (tight.ct[has] >= tight.baseline_ct[has] - 1e-9).all()


def test_a_tight_first_chain_starts_each_point_from_the_tighter_cycle(problem, monkeypatch, tmp_path):
    """Tight first, the forward pass solves the tightest limit cold, then each looser one
    warm-started from the optimum just solved: a cycle that meets the looser limit. A point's
    cache key is the path solved up to it (the tighter limits, not the looser ones), and a rerun
    takes every point from the cache."""
    from foilopt.ocp.solve import Optimizer
    from foilopt.studies.chains import Chain, run_chain

    starts = []
    solve = Optimizer.solve

    def recording(self, limits=None, warm=None, **kw):
        starts.append((limits.heave_accel, None if warm is None else warm.limits.heave_accel))
        return solve(self, limits, warm, **kw)

    monkeypatch.setattr(Optimizer, "solve", recording)
    limits = (3.0, 2.6, 2.3)
    spec = problem.replace(intervals=24, front_order="tight_first").to_dict()
    chain = Chain(spec=spec, channel="heave", limits=limits, mesh_check=False)
    seen = []
    rows = run_chain(chain, cache_dir=str(tmp_path), on_solution=lambda i, opt, sol: seen.append((i, sol)))
    assert starts == [(2.3, None), (2.6, 2.3), (3.0, 2.6)]  # no backward re-solve: a monotone chain
    assert [i for i, _ in seen] == [2, 1, 0]
    assert [row["limit"] for row in rows] == list(limits)
    assert [sol.warm_start == "neighbouring solution (primal and dual)" for _, sol in seen] == [False, True, True]
    looser = Chain(spec=spec, channel="heave", limits=(9.0, *limits[1:]), mesh_check=False)
    assert looser.point_key(2) == chain.point_key(2)
    other = Chain(spec=spec, channel="heave", limits=(3.0, 2.5, 2.3), mesh_check=False)
    assert other.point_key(0) != chain.point_key(0) and other.point_key(2) == chain.point_key(2)
    again = []
    rerun = run_chain(chain, cache_dir=str(tmp_path), on_solution=lambda i, opt, sol: again.append(i))
    assert pd.DataFrame(rerun).to_csv(index=False) == pd.DataFrame(rows).to_csv(index=False)  # as written
    assert again == [] and len(starts) == 3


@pytest.mark.parametrize(("order", "solves"), [("tight_first", 3), ("loose_first", 5)])
def test_the_backward_pass_does_not_repeat_the_forward_solve(problem, monkeypatch, order, solves):
    """A backward re-solve of a point from the cycle its forward solve started from would repeat
    that solve. With every point beaten by the next tighter one (forced): tight first, each
    forward solve started from that very cycle, so none is re-solved; loose first, from the
    looser one, so both are."""
    from foilopt.ocp.solve import Optimizer
    from foilopt.studies import chains

    calls = []
    solve = Optimizer.solve
    monkeypatch.setattr(Optimizer, "solve", lambda self, *a, **kw: calls.append(1) or solve(self, *a, **kw))
    monkeypatch.setattr(chains, "worth_re_solving", lambda rows, *a: [1, 2, None])
    spec = problem.replace(intervals=24, front_order=order).to_dict()
    chains.run_chain(chains.Chain(spec=spec, channel="heave", limits=(3.0, 2.6, 2.3), mesh_check=False))
    assert len(calls) == solves


def test_family_curve(problem):
    curve, named = family_curve(problem, "heave", betas=10)
    assert (np.diff(curve.peak) < 0).all()  # smoother profiles need less acceleration
    sq = named.set_index("profile").loc["square"]
    assert math.isinf(sq.peak) and curve.ct.max() <= sq.ct + 0.01


SWEEP = """
name = "{name}"
[panel]
rescore = false
[solver]
intervals = 30
[sweep]
strouhal = [0.3, 0.4, 0.5]
heave_accel_ratio = [1.5, 1.2, 1.0, 0.9]
"""


def run(args, **kw):
    return subprocess.run([sys.executable, "-m", "foilopt.cli", *args], capture_output=True, text=True, cwd=ROOT, **kw)


@pytest.mark.slow
def test_sweep_killed_midway_resumes_to_the_same_table(tmp_path):
    """With the per-point mesh checks on: the resumed chains warm-start both meshes from the cache."""
    f = tmp_path / "s.toml"
    f.write_text(SWEEP.format(name="s"))
    full = tmp_path / "full"
    assert run(["sweep", str(f), "--out", str(full), "--quiet"]).returncode == 1  # 1: unverified, not re-scored
    part = tmp_path / "part"
    proc = subprocess.Popen([sys.executable, "-m", "foilopt.cli", "sweep", str(f), "--out", str(part), "--quiet"],
                            cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
    cache = part / "s" / ".cache" / "sweep"
    deadline = time.time() + 120
    while time.time() < deadline and len(list(cache.glob("*.npz"))) < 4:
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    cached = len(list(cache.glob("*.npz")))
    assert 4 <= cached < 12, "the kill should land mid-sweep"
    assert not (part / "s" / "sweep.csv").exists()
    for p in cache.glob("*.npz"):  # every cached point is whole (writes are atomic)
        with np.load(p) as data:
            assert "row" in data
    assert run(["sweep", str(f), "--out", str(part), "--quiet"]).returncode == 1
    a = pd.read_csv(full / "s" / "sweep.csv").drop(columns="solve_time")
    b = pd.read_csv(part / "s" / "sweep.csv").drop(columns="solve_time")
    pd.testing.assert_frame_equal(a, b)


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_interrupt_is_clean_and_resumes(tmp_path, sig):
    f = tmp_path / "s.toml"
    f.write_text(SWEEP.format(name="s"))
    out = tmp_path / "res"
    args = [sys.executable, "-m", "foilopt.cli", "sweep", str(f), "--out", str(out), "--quiet", "--no-mesh-check"]
    proc = subprocess.Popen(args, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    cache = out / "s" / ".cache" / "sweep"
    deadline = time.time() + 120
    while time.time() < deadline and len(list(cache.glob("*.npz"))) < 3:
        time.sleep(0.05)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "interrupted" in lines[0] and "Traceback" not in err
    assert not (out / "s" / "sweep.csv").exists()
    assert not list((out / "s").rglob("*.tmp"))
    done = run(["sweep", str(f), "--out", str(out), "--quiet", "--no-mesh-check"])
    assert done.returncode == 1  # finished: every point unverified (not re-scored, no mesh check)
    table = pd.read_csv(out / "s" / "sweep.csv", converters={"limit": float})
    assert len(table) == 12
    # Its limits are the chains' own, to the bit (not rounded to the table's 12 digits).
    chains = sweep_chains(foilopt.Problem.from_toml(f), mesh_check=False)
    assert sorted(table.limit) == sorted(v for c in chains for v in c.limits)


@pytest.mark.slow
def test_dask_cluster_equals_local(tmp_path):
    distributed = pytest.importorskip("distributed", reason="the test extras install distributed")
    p = foilopt.Problem.from_dict({"solver": {"intervals": 30}, **NO_PANEL, "sweep": {"strouhal": [0.3, 0.4],
                                   "heave_accel_ratio": [1.2, 0.95]}})  # fmt: skip
    local = sweep(p, jobs=1, mesh_check=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=None,
                                  processes=True) as cluster:  # fmt: skip
        remote = sweep(p, scheduler=cluster.scheduler_address, mesh_check=False)
    pd.testing.assert_frame_equal(local.drop(columns="solve_time"), remote.drop(columns="solve_time"))
    assert (local.status == "unverified").all()


def test_sweep_table_layout(tmp_path):
    p = foilopt.Problem.from_dict({"solver": {"intervals": 30}, **NO_PANEL, "sweep": {"strouhal": [0.3, 0.4],
                                   "heave_accel_ratio": [1.0, 1.2]}})  # fmt: skip
    t = sweep(p, jobs=2, mesh_check=False)
    assert list(t.columns[:4]) == ["strouhal", "heave_amplitude", "alpha_max_deg", "heave_accel_ratio"]
    assert len(t) == 4
    # within a chain the ratios run loose to tight
    for _, g in t.groupby("strouhal"):
        assert g.heave_accel_ratio.tolist() == [1.2, 1.0]
    assert (t.ct >= t.baseline_ct - 1e-12).all()


def test_a_sweeps_ratio_column_holds_the_grids_values_to_the_bit(tmp_path, capsys):
    """At St 0.5 the reference peak p gives 0.9 * p / p = 0.9000000000000001: the point must still
    read 0.9 (a map user's slice and `== 0.9` lost it). And a [limits] value of the swept channel,
    which holds at no point of the sweep, is said (it was silently replaced)."""
    from foilopt.studies.swept import reference_peak

    p = foilopt.Problem.from_dict({"solver": {"intervals": 20}, **NO_PANEL, "motion": {"strouhal": 0.5},
                                   "limits": {"heave_accel": 4.0}, "sweep": {"heave_accel_ratio": [1.0, 0.9]}})  # fmt: skip
    peak = reference_peak(p, "heave")
    assert 0.9 * peak / peak != 0.9  # the case: the ratio a limit / peak division gives is one ulp off
    with pytest.warns(UserWarning, match=r"\[limits\] heave_accel = 4 holds at no point of the sweep"):
        t = sweep(p, mesh_check=False)  # (in Python too: the map user ran foilopt.sweep)
    assert t.heave_accel_ratio.tolist() == [1.0, 0.9] and t.limit_ratio.tolist() == [1.0, 0.9]
    assert t.limit.tolist() == [1.0 * peak, 0.9 * peak]  # the limits solved at are the grid's times the peak
    units = t.attrs["units"]  # every column's unit beside the table in Python too (a map user found none)
    assert set(units) == set(t.columns) and units["limit"] == "m/s^2" and units["alpha_max_deg"] == "deg"
    f = tmp_path / "conflict.toml"
    f.write_text('studies = ["sweep"]\n[limits]\nheave_accel = 4.0\n[sweep]\nheave_accel_ratio = [1.0, 0.9]\n')
    assert main(["check", str(f)]) == 0
    said = capsys.readouterr()
    assert "[limits] heave_accel = 4 holds at no point of the sweep: [sweep] heave_accel_ratio replaces it" in said.err
    assert said.out.rstrip().endswith("sweep: 1 strouhal x 1 heave_amplitude x 1 alpha_max_deg x 2 heave_accel_ratio = "
                                      "2 points, heave_accel swept")  # fmt: skip
    # check's count of a shipped sweep's points is the committed table's (a map user read only the nominal point)
    assert main(["check", str(ROOT / "problems" / "sweep-st-limit.toml")]) == 0
    rows = len(pd.read_csv(ROOT / "results" / "sweep-st-limit" / "sweep.csv"))
    assert f"= {rows} points, heave_accel swept" in capsys.readouterr().out


def test_cache_keys_change_with_the_code(monkeypatch):
    """A point cached by other code is never reused: the key covers foilopt's source."""
    from foilopt.io import cache
    from foilopt.studies import chains

    chain = chains.Chain(spec=foilopt.Problem().to_dict(), channel="heave", limits=(3.0, 2.0))
    key = chain.point_key(1)
    assert key == chain.point_key(1) and key != chain.point_key(0)
    monkeypatch.setattr(cache, "code_fingerprint", lambda: "edited")
    assert chain.point_key(1) != key


def test_a_chain_hands_each_point_on_and_a_finer_mesh_holds_its_cycle(problem):
    """The two hooks ``benchmarks/mesh_bound.py`` retraces fronts with: ``run_chain`` hands each
    point it solves to ``on_solution``, in order; and a mesh of twice the intervals solved from a
    point's own cycle (``Optimizer.solve_from_coarse``) finds at least its CT, since it can hold
    that cycle (each interval's control on both its halves)."""
    from foilopt.ocp.solve import objective_of
    from foilopt.studies.chains import Chain, run_chain

    chain = Chain(spec=problem.replace(intervals=24).to_dict(), channel="heave", limits=(3.0, 2.6))
    seen = []
    rows = run_chain(chain, on_solution=lambda i, opt, sol: seen.append((opt, sol)))
    assert [sol.ct for _, sol in seen] == [row["ct"] for row in rows]  # a monotone chain: no re-solve
    assert [sol.limits.heave_accel for _, sol in seen] == [3.0, 2.6]
    for opt, sol in seen:
        assert sol.status == "optimal", sol.message
        mesh = sol.meshes[sol.intervals]
        fine = opt.solve_from_coarse(2 * mesh.intervals, sol.limits, mesh)
        assert fine.result.success and fine.intervals == 2 * sol.intervals
        ct_fine = objective_of(opt.transcribed(fine.intervals).nlp, fine.result.w, "ct")
        assert ct_fine >= sol.ct - 1e-6 * abs(sol.ct), (ct_fine, sol.ct)


def _rows(*values, status="optimal"):
    """Chain rows, loose to tight, with these CTs (NaN: a point without numbers)."""
    return [{"limit": 3.0 - 0.1 * i, "ct": v, "status": status if math.isfinite(v) else "failed", "message": "",
             "beaten_by": math.nan} for i, v in enumerate(values)]  # fmt: skip


def test_a_point_a_tighter_one_beats_is_worth_re_solving_from_the_best_of_them():
    """A tighter limit's cycle meets the looser limit too, so the front can only rise as the limit
    loosens; a dip deeper than both points' mesh tolerances (1e-3 relative, 1e-4 absolute: here
    2e-3 of CT ~1) is a point the continuation may have left on a worse local optimum."""
    from foilopt.studies.chains import worth_re_solving

    assert worth_re_solving(_rows(1.0, 0.9, 0.8), "ct", 1e-3, 1e-4) == [None, None, None]
    assert worth_re_solving(_rows(0.9, 1.0, 0.95), "ct", 1e-3, 1e-4) == [1, None, None]
    assert worth_re_solving(_rows(0.9, 0.95, 1.0), "ct", 1e-3, 1e-4) == [2, 2, None]  # the best, not the nearest
    assert worth_re_solving(_rows(1.0, 1.0019, 0.5), "ct", 1e-3, 1e-4) == [None, None, None]  # within 2e-3
    assert worth_re_solving(_rows(1.0, 1.0021, 0.5), "ct", 1e-3, 1e-4) == [1, None, None]
    assert worth_re_solving(_rows(0.01, 0.0103, 0.0), "ct", 1e-3, 1e-4) == [1, None, None]  # 3e-4 > 2 x 1e-4
    assert worth_re_solving(_rows(0.01, 0.0101, 0.0), "ct", 1e-3, 1e-4) == [None, None, None]
    assert worth_re_solving(_rows(math.nan, 0.5, math.nan), "ct", 1e-3, 1e-4) == [1, None, None]  # a cycle after
    rows = _rows(0.5, 0.9, 0.8)
    rows[1]["status"] = "unconverged"  # numbers, unverified: worth a re-solve
    assert worth_re_solving(rows, "ct", 1e-3, 1e-4) == [1, None, None]
    rows[1]["status"] = "infeasible"  # no numbers: beats nothing, and the cycle after it is worth a try
    assert worth_re_solving(rows, "ct", 1e-3, 1e-4) == [2, 2, None]


def test_only_a_verified_point_beyond_twice_both_tolerances_shows_a_point_beaten():
    """Each reported CT may be off its optimum's by its mesh error and by the penalty's effect, each
    within the tolerance: a verified point must beat a looser one by more than twice both
    tolerances (4e-3 at CT ~1) to show it is not the best under its limits; any cycle shows that
    a point without one could have had one."""
    from foilopt.studies.chains import beaten_by

    assert beaten_by(_rows(1.0, 1.0039, 0.5), "ct", 1e-3, 1e-4) == [None, None, None]
    assert beaten_by(_rows(1.0, 1.0041, 0.5), "ct", 1e-3, 1e-4) == [1, None, None]
    rows = _rows(1.0, 1.05, 1.03)
    rows[1]["status"] = "unconverged"  # its mesh error is unknown: the verified 1.03 is the proof
    assert beaten_by(rows, "ct", 1e-3, 1e-4) == [2, None, None]
    rows[2]["status"] = "acceptable"
    assert beaten_by(rows, "ct", 1e-3, 1e-4) == [None, None, None]
    assert beaten_by(_rows(math.nan, 0.5), "ct", 1e-3, 1e-4) == [1, None]
    rows = _rows(math.nan, 0.5)
    rows[1]["status"] = "unconverged"  # a cycle that held every limit, verified or not
    assert beaten_by(rows, "ct", 1e-3, 1e-4) == [1, None]


def test_a_beaten_point_loses_optimal_and_infeasible():
    from foilopt.studies.chains import flag_beaten

    rows = _rows(0.9, math.nan, 0.8, 1.0, 0.95)
    rows[1]["status"], rows[1]["message"] = "infeasible", "below the smallest peak"
    rows[2]["status"], rows[2]["message"] = "unconfirmed", "the panel method does not confirm the gain"
    out = flag_beaten(rows, "ct", "m/s^2", 1e-3, 1e-4)
    assert [r["status"] for r in out] == ["unconverged", "failed", "unconverged", "optimal", "optimal"]
    assert [r["beaten_by"] for r in out[:3]] == [pytest.approx(2.7)] * 3 and all(
        math.isnan(r["beaten_by"]) for r in out[3:]
    )
    assert "tighter limit 2.7 m/s^2 reaches ct = 1" in out[0]["message"] and out[1]["message"].endswith(
        "below the smallest peak"
    )
    assert out[2]["message"].endswith("does not confirm the gain")
    assert flag_beaten(out, "ct", "m/s^2", 1e-3, 1e-4) == out  # flagged once


def test_a_front_of_several_chains_is_flagged_across_them(problem, monkeypatch):
    """Each sub-chain (``jobs`` > 1) goes back over its own points only; ``pareto`` flags a point
    that another sub-chain's beats."""
    from foilopt.studies import pareto as pareto_module
    from foilopt.studies.chains import FRONT_COLUMNS

    def run_chains(chains, **kw):  # two sub-chains; the tighter one's first point beats the looser one's last
        assert [len(c.limits) for c in chains] == [2, 2]
        return [{**dict.fromkeys(FRONT_COLUMNS, math.nan), **r} for r in _rows(1.0, 0.5, 0.9, 0.8)]

    monkeypatch.setattr(pareto_module, "run_chains", run_chains)
    df = pareto(problem, limits=[3.0, 2.9, 2.8, 2.7], jobs=2)
    assert list(df.status) == ["optimal", "unconverged", "optimal", "optimal"]
    assert df.beaten_by.iloc[1] == pytest.approx(2.8) and df.beaten_by.isna().sum() == 3


@pytest.fixture(scope="module")
def failing_first(problem):
    """A chain of two points whose looser point's forward solve is made to fail."""
    from foilopt.studies.chains import Chain

    return Chain(spec=problem.replace(intervals=24).to_dict(), channel="heave", limits=(3.0, 2.6))


def _fail_on(monkeypatch, calls, made=None):
    """``Optimizer.solve`` failing on the calls numbered in ``calls`` (from 0), or returning a
    solution without a cycle made of ``made[n]`` (status, ct...) on call n; solving otherwise."""
    from foilopt.ocp.solution import Solution
    from foilopt.ocp.solve import Optimizer

    real, count, made = Optimizer.solve, [0], made or {}

    def solve(self, limits=None, warm=None, **kw):
        n, count[0] = count[0], count[0] + 1
        if n in calls or n in made:
            fields = made.get(n, {"status": "failed", "message": "made to fail"})
            return Solution(problem=self.problem, limits=limits, **{"message": "", **fields})
        return real(self, limits, warm, **kw)

    monkeypatch.setattr(Optimizer, "solve", solve)
    return count


def test_the_backward_pass_re_solves_a_beaten_point_from_the_tighter_cycle(failing_first, monkeypatch, tmp_path):
    """The looser point fails forward; the tighter one then starts cold and succeeds; going back,
    the looser point is re-solved from the tighter cycle, which meets its limit, so it reaches at
    least that CT. A rerun takes both, the re-solve included, from the cache."""
    from foilopt.studies.chains import run_chain

    count = _fail_on(monkeypatch, {0})
    seen = []
    rows = run_chain(failing_first, cache_dir=str(tmp_path), on_solution=lambda i, opt, sol: seen.append((i, sol)))
    assert count[0] == 3
    assert [r["status"] for r in rows] == ["unverified", "unverified"], rows[0]["message"]
    assert rows[0]["restarted_from"] == 2.6 and math.isnan(rows[1]["restarted_from"])
    assert all(math.isnan(r["beaten_by"]) for r in rows)
    assert rows[0]["ct"] >= rows[1]["ct"] - 1e-6
    assert rows[0]["attempts"] == 2  # the failed forward solve counts
    assert [(i, sol.status) for i, sol in seen] == [(0, "failed"), (1, "optimal"), (0, "optimal")]  # replaced
    assert seen[2][1].ct == rows[0]["ct"]
    count[0] = 100  # solve nothing more
    rerun = pd.DataFrame(run_chain(failing_first, cache_dir=str(tmp_path)))
    assert rerun.to_csv() == pd.DataFrame(rows).to_csv()  # (the cache keeps an empty "confirmed" as NaN)
    assert count[0] == 100


def test_a_point_the_re_solve_cannot_mend_is_flagged(failing_first, monkeypatch):
    from foilopt.studies.chains import run_chain

    _fail_on(monkeypatch, {0, 2})
    rows = run_chain(failing_first)
    assert [r["status"] for r in rows] == ["failed", "unverified"]
    assert rows[0]["beaten_by"] == 2.6 and math.isnan(rows[0]["restarted_from"])
    assert "re-solved from the cycle at 2.6 m/s^2: failed" in rows[0]["message"]


def test_a_verified_point_is_not_replaced_by_an_unverified_re_solve(failing_first, monkeypatch):
    """The looser point is made a poor verified optimum (CT 0.1), its re-solve an unverified one
    (CT 2): the re-solve does not replace it, and the tighter verified point flags it."""
    from foilopt.studies.chains import run_chain

    made = {0: {"status": "optimal", "ct": 0.1, "iterations": 5}, 2: {"status": "unconverged", "ct": 2.0}}
    _fail_on(monkeypatch, set(), made)
    rows = run_chain(failing_first)
    assert rows[0]["ct"] == 0.1 and rows[0]["status"] == "unconverged" and rows[0]["beaten_by"] == 2.6
    assert math.isnan(rows[0]["restarted_from"]) and rows[0]["iterations"] == 5
    assert "re-solved from the cycle at 2.6 m/s^2: unconverged, ct = 2" in rows[0]["message"]


@pytest.mark.parametrize(
    "re_solve, why",
    [
        ({"status": "optimal", "ct": "looser"}, "not better by more than both points' mesh tolerances"),
        ({"status": "unconverged", "ct": "higher"}, "unconverged where this point is mesh-checked"),
        ({"status": "failed", "message": "made to fail"}, "no cycle: made to fail"),
    ],
)
def test_a_re_solve_not_kept_is_said_in_the_message(failing_first, monkeypatch, tmp_path, re_solve, why):
    """The looser point is made a verified optimum below the tighter point's CT by three times one
    point's mesh tolerance: above both points' tolerances together (so it is re-solved), within
    twice them (so it is not flagged). Its re-solve is made no better, or unverified, or failed: the
    point keeps its cycle, status and CT, its message says what was tried and why it was not kept,
    once, and a rerun from the cache says the same."""
    from foilopt.ocp.quality import mesh_tolerance_abs
    from foilopt.studies.chains import Chain, run_chain

    spec = failing_first.spec
    tight = run_chain(Chain(spec=spec, channel="heave", limits=(2.6,)))[0]
    assert tight["status"] == "unverified"  # not re-scored
    solver = foilopt.Problem.from_dict(spec).solver
    looser = tight["ct"] - 3 * mesh_tolerance_abs(tight["ct"], solver.mesh_tol, solver.mesh_atol)
    values = {"looser": looser, "higher": tight["ct"] + 1.0}
    made = {0: {"status": "optimal", "ct": looser, "iterations": 5},
            2: {k: values.get(v, v) for k, v in re_solve.items()}}  # fmt: skip
    count = _fail_on(monkeypatch, set(), made)
    rows = run_chain(failing_first, cache_dir=str(tmp_path))
    assert count[0] == 3  # the re-solve ran
    assert [r["status"] for r in rows] == ["unverified", "unverified"]
    assert rows[0]["ct"] == looser and math.isnan(rows[0]["beaten_by"]) and math.isnan(rows[0]["restarted_from"])
    assert rows[1]["ct"] == pytest.approx(tight["ct"], rel=1e-12)
    settled = {"optimal": "unverified"}.get(re_solve["status"], re_solve["status"])  # not re-scored
    outcome = settled + (f", ct = {values[re_solve['ct']]:.6g}" if "ct" in re_solve else "")
    caveat = rows[1]["message"]  # rescore off here: each point is unverified and says why
    assert caveat.startswith("not verified: not re-scored by the panel method") and "re-solved" not in caveat
    assert rows[0]["message"].startswith(f"re-solved from the cycle at 2.6 m/s^2: {outcome} (not kept, {why}); "
                                         "not verified: ")  # fmt: skip
    count[0] = 100  # solve nothing more
    rerun = run_chain(failing_first, cache_dir=str(tmp_path))
    assert count[0] == 100 and pd.DataFrame(rerun).to_csv() == pd.DataFrame(rows).to_csv()


# -- the panel check in a background worker ------------------------------------------------------

#: A front whose points the panel method re-scores, coarse enough to be quick; at its looser limits
#: the panel method does not confirm the gain (``unconfirmed``), at its tighter ones it does.
PANEL_FRONT = {"solver": {"intervals": 24}, "panel": {"panels": 40, "steps": 40, "cycles": 3}}


def _panel_chain(**kw):
    from foilopt.studies.chains import Chain

    spec = foilopt.Problem.from_dict(PANEL_FRONT).to_dict()
    return Chain(spec=spec, channel="heave", limits=(4.0, 3.0, 2.0, 1.2, 0.9), mesh_check=False, **kw)


def test_confirm_reads_the_two_panel_scores():
    """The panel check's verdict from the two scores alone: a gain below zero makes an optimal
    point unconfirmed (its message says by how much), one at or above zero keeps it optimal, and a
    point of another status keeps its status whatever the scores."""
    from foilopt.model.scoring import Score
    from foilopt.ocp.panel_check import confirm
    from foilopt.ocp.solution import Solution

    problem = foilopt.Problem.from_dict(PANEL_FRONT)
    sol = Solution(status="optimal", message="", problem=problem, limits=None, ct=0.5, gain=0.25)
    own, base = Score("panel", 0.3, 1.0, 0.3), Score("panel", 0.4, 1.0, 0.4)
    worse = confirm(sol, own, base)
    assert worse.status == "unconfirmed" and worse.gain_panel == pytest.approx(-0.25) and worse.confirmed is False
    assert worse.message == ("the panel method does not confirm the gain: -25.0% over the baseline there, "
                             "against +25.0% under the quasi-steady model")  # fmt: skip
    check = lambda s, name: next(c for c in s.checks if c.name == name)  # noqa: E731
    assert (worse.ct_panel, worse.baseline_ct_panel, check(worse, "panel").passed) == (0.3, 0.4, False)
    better = confirm(sol, base, own)
    assert better.status == "optimal" and better.gain_panel == pytest.approx(1 / 3) and check(better, "panel").passed
    unconverged = confirm(Solution(**{**sol.__dict__, "status": "unconverged", "message": "mesh"}), own, base)
    assert (unconverged.status, unconverged.message) == ("unconverged", "mesh")
    assert unconverged.notes[-1] == "panel method: gain -25.00% against the model's +25.00%"
    alone = confirm(sol, own, None)  # no baseline: nothing to confirm, and the caveat says so
    assert alone.status == "optimal" and alone.confirmed is None and math.isnan(alone.gain_panel)
    assert alone.caveat.endswith(
        "no admissible baseline to compare with: the panel method (CT 0.3) has no gain to confirm"
    )
    # Both in drag by the panel method (its friction): better or not is still a comparison, with no relative
    # gain; where the model itself finds drag, less drag than the baseline's is confirmed...
    drag, more_drag = Score("panel", -0.29, 1.0, -0.29), Score("panel", -0.30, 1.0, -0.30)
    in_drag = Solution(**{**sol.__dict__, "ct": -0.1, "gain": math.nan, "baseline_ct": -0.2})
    less = confirm(in_drag, drag, more_drag)
    assert less.status == "optimal" and less.confirmed is True and math.isnan(less.gain_panel)
    # ... but a thrust the panel method finds to be drag is not, however much more drag the baseline makes
    thrust = confirm(Solution(**{**sol.__dict__, "baseline_ct": 0.4}), drag, more_drag)
    assert (
        thrust.status == "unconfirmed" and thrust.confirmed is False and check(thrust, "panel thrust").passed is False
    )
    assert thrust.message == ("the panel method does not confirm the gain: drag, CT -0.29 (the baseline's -0.3), where "
                              "the model finds thrust (the quasi-steady model's gain +25.0%)")  # fmt: skip
    # ... nor is one without a baseline (none admissible): the thrust itself does not survive
    alone_drag = confirm(Solution(**{**sol.__dict__, "gain": math.nan}), drag, None)
    assert alone_drag.status == "unconfirmed" and alone_drag.confirmed is False
    assert alone_drag.message == ("the panel method does not confirm the gain: drag, CT -0.29 (no baseline), where the "
                                  "model finds thrust (the quasi-steady model's CT 0.5)")  # fmt: skip
    more = confirm(sol, more_drag, drag)
    assert more.status == "unconfirmed" and more.confirmed is False and math.isnan(more.gain_panel)
    assert more.message == ("the panel method does not confirm the gain: CT -0.3 against the baseline's -0.29 "
                            "there, against +25.0% under the quasi-steady model")  # fmt: skip
    assert more.notes[-1] == "panel method: CT -0.3 against the baseline's -0.29 (the model's gain +25.00%)"
    hair = confirm(sol, Score("panel", 0.39998, 1.0, 0.39998), base)  # 5e-5 below: not "-0.0%"
    assert hair.message.startswith("the panel method does not confirm the gain: -0.005% over the baseline there")


def test_a_close_panel_verdict_must_hold_with_finer_panels():
    """A verdict closer than CLOSE_VERDICT is judged again with finer panels: where it turns, the
    point is unconfirmed and the message gives both; where it holds, the point stays optimal."""
    from foilopt.model.scoring import Score
    from foilopt.ocp.panel_check import CLOSE_VERDICT, confirm, fine_problem, is_close
    from foilopt.ocp.solution import Solution

    problem = foilopt.Problem.from_dict(PANEL_FRONT)
    assert fine_problem(problem).panel.panels == 2 * problem.panel.panels
    assert fine_problem(problem).panel.steps == problem.panel.steps  # the panels move the verdict, not the steps
    assert is_close(0.697, 0.691) and not is_close(0.70, 0.70 * (1 - 1.01 * CLOSE_VERDICT)) and is_close(-0.29, -0.30)
    sol = Solution(status="optimal", message="", problem=problem, limits=None, ct=0.9, gain=0.24)
    own, base = Score("panel", 0.6972, 1.0, 0.6972), Score("panel", 0.6914, 1.0, 0.6914)  # free-st04-unsteady's
    fine_own, fine_base = Score("panel", 0.6726, 1.0, 0.6726), Score("panel", 0.6766, 1.0, 0.6766)
    turned = confirm(sol, own, base, fine=(fine_own, fine_base))
    assert turned.status == "unconfirmed" and turned.confirmed is False and turned.gain_panel > 0
    assert turned.message == ("the panel method does not confirm the gain: +0.8% over the baseline at 40 panels, "
                              "-0.6% at 80: the verdict changes with the panelling (the quasi-steady model's gain "
                              "+24.0%)")  # fmt: skip
    resolution = next(c for c in turned.checks if c.name == "panel resolution")
    assert resolution.passed is False and resolution.value == pytest.approx(0.6726 / 0.6766 - 1)
    held = confirm(sol, own, base, fine=(fine_base, fine_own))
    assert held.status == "optimal" and held.confirmed is True
    assert next(c for c in held.checks if c.name == "panel resolution").passed


def test_the_background_panel_gives_the_inline_rows_and_cache(tmp_path):
    """A chain whose panel check ran in a background worker gives the rows the inline check gives,
    bit for bit (timings aside), ``unconfirmed`` points included; and it caches each point whole,
    panel columns included, so a rerun from that cache, solving nothing, gives them again."""
    from foilopt.ocp.panel_check import BackgroundPanel
    from foilopt.studies.chains import run_chain

    chain = _panel_chain()
    inline = pd.DataFrame(run_chain(chain))
    with BackgroundPanel() as panel:
        background = pd.DataFrame(run_chain(chain, cache_dir=str(tmp_path), panel=panel))
    verdicts = set(inline.status)
    assert "unconfirmed" in verdicts and verdicts & {"optimal", "unverified"}, (
        "the test front should show both verdicts"
    )
    drop = ["solve_time"]
    assert background.drop(columns=drop).to_csv() == inline.drop(columns=drop).to_csv()
    rerun = pd.DataFrame(run_chain(chain, cache_dir=str(tmp_path)))
    assert rerun.to_csv() == background.to_csv()


def test_the_background_panel_completes_a_re_solved_point(failing_first, monkeypatch):
    """The backward pass's re-solve of a point gets its panel columns from the background worker
    too, and keeps the failed forward solve's cost in its own."""
    from foilopt.ocp.panel_check import BackgroundPanel
    from foilopt.studies.chains import Chain, run_chain

    chain = Chain(
        spec={**failing_first.spec, "panel": PANEL_FRONT["panel"]}, channel="heave", limits=failing_first.limits
    )
    _fail_on(monkeypatch, {0})
    inline = run_chain(chain)
    _fail_on(monkeypatch, {0})
    with BackgroundPanel() as panel:
        background = run_chain(chain, panel=panel)
    assert inline[0]["restarted_from"] == 2.6 and inline[0]["attempts"] == 2 and math.isfinite(inline[0]["ct_panel"])
    drop = ["solve_time"]
    assert pd.DataFrame(background).drop(columns=drop).to_csv() == pd.DataFrame(inline).drop(columns=drop).to_csv()


def test_an_interrupt_before_the_panel_scores_caches_nothing_unscored(tmp_path, monkeypatch):
    """Points whose background scores never arrive (an interrupt) are not cached: a rerun solves
    them again, and the table is the uninterrupted one."""
    from foilopt.ocp import panel_check
    from foilopt.ocp.panel_check import BackgroundPanel
    from foilopt.studies.chains import run_chain

    chain = _panel_chain()
    real = panel_check.confirm

    def interrupted(*args, **kw):
        raise KeyboardInterrupt

    monkeypatch.setattr(panel_check, "confirm", interrupted)
    with pytest.raises(KeyboardInterrupt), BackgroundPanel() as panel:
        run_chain(chain, cache_dir=str(tmp_path), panel=panel)
    assert not list(tmp_path.rglob("*.npz"))  # every point had numbers: each waited for its scores
    monkeypatch.setattr(panel_check, "confirm", real)
    drop = ["solve_time"]
    again = pd.DataFrame(run_chain(chain, cache_dir=str(tmp_path))).drop(columns=drop)
    assert again.to_csv() == pd.DataFrame(run_chain(chain)).drop(columns=drop).to_csv()


def test_fronts_and_sweeps_use_the_background_panel_where_a_second_cpu_is_free(monkeypatch):
    """``run_chains`` in one process hands its chains a background panel where they re-score points
    and a second CPU is free, and none otherwise."""
    from foilopt.ocp import panel_check
    from foilopt.studies import chains

    seen = []
    monkeypatch.setattr(
        chains,
        "run_chain",
        lambda c, cache_dir, on_point=None, panel=None, baseline_worker=None: seen.append(panel) or [],
    )
    for possible in (True, False):
        monkeypatch.setattr(chains, "background_possible", lambda possible=possible: possible)
        chains.run_chains([_panel_chain()])
        chains.run_chains([_panel_chain(rescore=(False,) * 5)])
    assert isinstance(seen[0], panel_check.BackgroundPanel) and seen[1:] == [None, None, None]


def _cgroups(tmp_path, membership: str, files: dict[str, str]):
    """A fake cgroup mount under ``tmp_path`` and a fake /proc/self/cgroup."""
    root = tmp_path / "cgroup"
    for name, text in files.items():
        (root / name).parent.mkdir(parents=True, exist_ok=True)
        (root / name).write_text(text)
    (tmp_path / "self-cgroup").write_text(membership)
    return root, tmp_path / "self-cgroup"


@pytest.mark.parametrize(
    "membership, files, quota",
    [
        ("0::/\n", {"cpu.max": "max 100000\n"}, None),  # v2, no quota
        ("0::/\n", {"cpu.max": "150000 100000\n"}, 1.5),  # v2, a container's 1.5 CPUs
        # v2: the tightest quota along the group's path counts, a deeper one looser than its parent's
        ("0::/a/b\n", {"cpu.max": "max 100000", "a/cpu.max": "100000 100000", "a/b/cpu.max": "400000 100000"}, 1.0),
        # v1 (cpu and cpuacct mounted together), the host's path of a container's group not mounted inside it
        (
            "4:cpu,cpuacct:/docker/abc\n1:name=systemd:/\n",
            {"cpu/cpu.cfs_quota_us": "50000\n", "cpu/cpu.cfs_period_us": "100000\n"},
            0.5,
        ),
        ("4:cpu,cpuacct:/\n", {"cpu/cpu.cfs_quota_us": "-1\n", "cpu/cpu.cfs_period_us": "100000\n"}, None),
        ("0::/\n", {"cpu.max": "garbage"}, None),  # unreadable: no quota
        ("", {}, None),
    ],
)
def test_the_cgroup_cpu_quota_is_read_from_either_hierarchy(tmp_path, membership, files, quota):
    """A container's CPU quota (quota / period, the tightest along its group's path), None without one."""
    from foilopt.background import cgroup_cpu_quota

    root, self_cgroup = _cgroups(tmp_path, membership, files)
    assert cgroup_cpu_quota(root, self_cgroup) == quota


def test_no_background_panel_on_a_quota_of_less_than_two_cpus(monkeypatch):
    """Two CPUs of affinity under a 1.5-CPU quota: the background process would share the same CPU time."""
    from foilopt import background

    monkeypatch.setattr(background.os, "sched_getaffinity", lambda pid: {0, 1}, raising=False)
    monkeypatch.setattr(background, "cgroup_cpu_quota", lambda: 1.5)
    assert background.usable_cpus() == 1.5 and not background.background_possible()
    monkeypatch.setattr(background, "cgroup_cpu_quota", lambda: None)
    assert background.usable_cpus() == 2.0 and background.background_possible() == background.FORKS


def test_the_background_panel_scores_each_problem_s_baseline_for_that_problem():
    """A sweep's chains share one background worker, and two design points can share a baseline's
    beta and scale (the harmonic motion, at every Strouhal number): each is scored for its own
    problem, as the panel method scores it directly."""
    from foilopt.model.baseline import Baseline
    from foilopt.model.evaluate import evaluate
    from foilopt.ocp.panel_check import BackgroundPanel, score_baseline
    from foilopt.ocp.solution import Solution

    made = []
    for strouhal in (0.3, 0.4):
        problem = foilopt.Problem.from_dict(PANEL_FRONT).replace(strouhal=strouhal)
        harmonic = Baseline(None, 1.0, problem.motion.kinematics, 0.1, 0.1, problem, "harmonic")
        traj = evaluate(problem, "harmonic").trajectory
        made.append(Solution(status="optimal", message="", problem=problem, limits=None, ct=0.2, gain=1.0,
                             trajectory=traj, baseline=harmonic))  # fmt: skip
    with BackgroundPanel() as panel:
        done = [pending.result() for pending in [panel.submit(s) for s in made]]
    for sol, out in zip(made, done, strict=True):
        assert out.baseline_ct_panel == score_baseline(sol.problem, sol.baseline).ct
    assert done[0].baseline_ct_panel != done[1].baseline_ct_panel


@pytest.mark.slow
@pytest.mark.parametrize("extra", [[], ["--panel-inline"], ["--jobs", "2"]],
                         ids=["panel worker", "baseline worker", "two processes"])  # fmt: skip
def test_an_interrupted_front_stops_whole_and_resumes(tmp_path, extra):
    """Ctrl-C in a front whose panel check runs in a background worker (or, ``--panel-inline``,
    whose baselines are searched ahead in one; or, ``--jobs 2``, solved on two worker processes):
    one line, exit code 130, no table, no process left behind (the workers too), the points scored
    so far cached; the rerun ends with the uninterrupted table."""
    import os

    f = tmp_path / "f.toml"
    f.write_text('name = "f"\n[solver]\nintervals = 24\n[panel]\npanels = 40\nsteps = 40\ncycles = 3\n')
    full, part = tmp_path / "full", tmp_path / "part"
    args = ["pareto", str(f), "--points", "30", "--no-mesh-check", "--quiet", *extra]
    finished = (1,)  # finished, and no point optimal (no mesh check: unverified, or unconfirmed)
    assert run([*args, "--out", str(full)]).returncode in finished
    proc = subprocess.Popen([sys.executable, "-m", "foilopt.cli", *args, "--out", str(part)], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)  # fmt: skip
    deadline = time.time() + 120
    while time.time() < deadline and len(list(part.rglob("*.npz"))) < 3:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGINT)  # as a terminal's Ctrl-C: to the run's whole process group
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "interrupted" in lines[0] and "Traceback" not in err
    time.sleep(0.5)
    with pytest.raises(ProcessLookupError):  # nothing of the run's session is left
        os.killpg(proc.pid, 0)
    assert 3 <= len(list(part.rglob("*.npz"))) < 30
    assert not (part / "f" / "pareto.csv").exists()
    assert run([*args, "--out", str(part)]).returncode in finished
    a = pd.read_csv(full / "f" / "pareto.csv").drop(columns="solve_time")
    b = pd.read_csv(part / "f" / "pareto.csv").drop(columns="solve_time")
    pd.testing.assert_frame_equal(a, b)


def test_a_point_is_cached_as_soon_as_its_background_scores_are_in(tmp_path):
    """With scores that are in at once (an executor that computes them when asked), each point is
    cached, whole, before the chain moves on: an interrupt loses at most the points whose scores
    are still being computed."""
    from concurrent.futures import Executor, Future

    from foilopt.ocp.panel_check import BackgroundPanel
    from foilopt.studies.chains import run_chain

    class AtOnce(Executor):
        def submit(self, fn, /, *args, **kwargs):
            done = Future()
            done.set_result(fn(*args, **kwargs))
            return done

    cached = []
    with BackgroundPanel(AtOnce()) as panel:
        rows = run_chain(_panel_chain(), cache_dir=str(tmp_path), panel=panel,
                         on_point=lambda row: cached.append(len(list(tmp_path.rglob("*.npz")))))  # fmt: skip
    assert cached == [1, 2, 3, 4, 5]
    assert all(math.isfinite(r["ct_panel"]) for r in rows)


def test_the_passes_rank_optimal_and_unconfirmed_alike():
    """What lets the background panel fill in its verdicts after the passes: every decision of the
    backward pass and of the flags is the same whether a point is ``optimal`` or ``unconfirmed``
    (the one change the panel check makes to a status)."""
    from foilopt.studies.chains import _rank, beaten_by, worth_re_solving

    base = [{"status": s, "ct": ct, "limit": lim, "beaten_by": math.nan}
            for s, ct, lim in (("optimal", 1.0, 3.0), ("optimal", 1.2, 2.0), ("failed", math.nan, 1.5),
                               ("optimal", 0.9, 1.0), ("unconverged", 1.1, 0.8))]  # fmt: skip
    for i in (0, 1, 3):
        flipped = [dict(r) for r in base]
        flipped[i]["status"] = "unconfirmed"
        assert _rank(flipped[i]) == _rank(base[i])
        assert worth_re_solving(flipped, "ct", 1e-3, 1e-4) == worth_re_solving(base, "ct", 1e-3, 1e-4)
        assert beaten_by(flipped, "ct", 1e-3, 1e-4) == beaten_by(base, "ct", 1e-3, 1e-4)
    assert worth_re_solving(base, "ct", 1e-3, 1e-4)[0] == 1  # the test's rows do make decisions


def test_a_dead_background_worker_hands_the_scores_to_this_process(monkeypatch):
    """The worker killed after the first point: the rest are scored here, with a warning, and the
    rows are the inline ones."""
    from foilopt import background
    from foilopt.ocp.panel_check import BackgroundPanel
    from foilopt.studies.chains import run_chain

    if not background.FORKS:
        pytest.skip("the background worker is a thread here")
    chain = _panel_chain()
    inline = pd.DataFrame(run_chain(chain)).drop(columns="solve_time")
    killed: list[int] = []
    with BackgroundPanel() as panel, pytest.warns(RuntimeWarning, match="background worker stopped"):
        rows = run_chain(chain, panel=panel, on_point=kill_once(panel, killed))
    assert panel.broken
    assert pd.DataFrame(rows).drop(columns="solve_time").to_csv() == inline.to_csv()


def test_the_background_worker_ends_with_its_parent(tmp_path):
    """A parent killed outright (no clean-up runs) takes its background worker with it: an orphan
    would hold the results folder's lock and the terminal's output open."""
    import os

    from foilopt import background

    if not background.FORKS:
        pytest.skip("the background worker is a thread here")
    script = tmp_path / "parent.py"
    script.write_text(
        "import time, os\n"
        "from foilopt.ocp.panel_check import BackgroundPanel\n"
        "panel = BackgroundPanel()\n"
        "panel._pool.submit(os.getpid).result()\n"
        "print(*[p.pid for p in panel._pool._processes.values()], flush=True)\n"
        "time.sleep(60)\n"
    )
    proc = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True)
    worker = int(proc.stdout.readline())
    os.kill(worker, 0)  # alive
    proc.kill()
    proc.wait()
    deadline = time.time() + 10
    while time.time() < deadline:
        try:
            os.kill(worker, 0)
        except ProcessLookupError:
            break
        time.sleep(0.05)
    else:
        pytest.fail(f"the worker {worker} outlived its parent")


def test_an_interrupt_keeps_the_scores_already_in(tmp_path, monkeypatch):
    """Scores that came in while the next point solved are kept when that solve is interrupted:
    the points they complete are cached."""
    from concurrent.futures import Executor, Future

    from foilopt.ocp.panel_check import BackgroundPanel
    from foilopt.ocp.solve import Optimizer
    from foilopt.studies.chains import run_chain

    class WhenReleased(Executor):  # scores computed when released, as a worker would meanwhile
        queue: list = []

        def submit(self, fn, /, *args, **kwargs):
            self.queue.append((Future(), fn, args))
            return self.queue[-1][0]

        def release(self):
            while self.queue:
                future, fn, args = self.queue.pop(0)
                future.set_result(fn(*args))

    executor, real, calls = WhenReleased(), Optimizer.solve, [0]

    def solve(self, *args, **kw):
        calls[0] += 1
        if calls[0] == 3:  # the third solve: the first two points' scores are in, then Ctrl-C
            executor.release()
            raise KeyboardInterrupt
        return real(self, *args, **kw)

    monkeypatch.setattr(Optimizer, "solve", solve)
    with pytest.raises(KeyboardInterrupt), BackgroundPanel(executor) as panel:
        run_chain(_panel_chain(), cache_dir=str(tmp_path), panel=panel)
    assert len(list(tmp_path.rglob("*.npz"))) == 2


def test_the_cli_panel_inline_switch_gives_the_same_front(tmp_path):
    """The panel check in a background process (the default, where a second CPU is free), in this
    process with the baselines searched ahead in a background one (``--panel-inline``), and
    everything in this process (``--baselines-inline`` too): the same table. (On one CPU all
    three run in this process, and the test checks only that the switches are taken.)"""
    from .conftest import run_cli

    f = tmp_path / "f.toml"
    f.write_text('name = "f"\n[solver]\nintervals = 24\n[panel]\npanels = 40\nsteps = 40\ncycles = 3\n')
    tables = []
    for extra, out in (([], "a"), (["--panel-inline"], "b"), (["--panel-inline", "--baselines-inline"], "c")):
        proc = run_cli("pareto", str(f), "--points", "4", "--no-mesh-check", "--quiet", "--out", str(tmp_path / out),
                       *extra)  # fmt: skip
        assert proc.returncode == 1, proc.stderr  # no mesh check: no point optimal
        tables.append(pd.read_csv(tmp_path / out / "f" / "pareto.csv").drop(columns="solve_time"))
    pd.testing.assert_frame_equal(tables[0], tables[1])
    pd.testing.assert_frame_equal(tables[0], tables[2])


def test_a_panel_error_in_the_worker_names_its_point(tmp_path):
    """An error inside the background panel reaches the caller as itself, naming the point it
    scored; that point is not cached."""
    from concurrent.futures import Executor, Future

    from foilopt.ocp.panel_check import BackgroundPanel
    from foilopt.studies.chains import run_chain

    class Failing(Executor):
        def submit(self, fn, /, *args, **kwargs):
            failed = Future()
            failed.set_exception(ValueError("the panel method could not score this cycle"))
            return failed

    with pytest.raises(ValueError, match="could not score") as caught, BackgroundPanel(Failing()) as panel:
        run_chain(_panel_chain(), cache_dir=str(tmp_path), panel=panel)
    assert caught.value.__notes__ == ["while the panel method scored heave_accel = 4 (paper-st04)"]
    assert not list(tmp_path.rglob("*.npz"))
