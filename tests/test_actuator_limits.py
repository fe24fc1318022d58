"""Limits on the actuators' force, torque and power: they hold between nodes (on the dense grid
and in the trajectory the NumPy evaluation path recomputes), bind where tightest, and their
sensitivities are the derivative of the optimum."""

from __future__ import annotations

import numpy as np
import pytest

import foilopt
from foilopt.model.baseline import load_peaks
from foilopt.model.limits import with_limits
from foilopt.ocp.quality import continuous_excess
from foilopt.ocp.setpoints import solution_nlp
from foilopt.ocp.solve import Optimizer

RIG = foilopt.Problem().replace(intervals=60, mass=2.0, inertia=0.01, heave_accel_ratio=1.5)


@pytest.fixture(scope="module")
def unlimited():
    return foilopt.optimize(RIG, mesh_check=False, rescore=False)


def _peak(sol, column):
    values = sol.trajectory[column].to_numpy()
    return float(np.max(values)) if column.endswith("power") else float(np.max(np.abs(values)))


@pytest.mark.parametrize("name", ["heave_force", "pitch_torque", "heave_power", "pitch_power"])
def test_load_limit_holds_binds_and_costs_thrust(unlimited, name):
    limit = 0.85 * _peak(unlimited, name)
    sol = foilopt.optimize(RIG, mesh_check=False, rescore=False, **{name: limit})
    assert sol.status == "unverified" and sol.limits_hold
    assert _peak(sol, name) <= limit * (1 + 1e-7)  # the NumPy evaluation path's trajectory
    # it binds: the largest excess on closed intervals (both one-sided ends of each, where the
    # acceleration jumps) is zero to the back-off
    nlp, w = solution_nlp(sol)
    excess = continuous_excess(nlp, w, sol.limits, 80)[name]
    assert -1e-4 * limit < excess <= 1e-7 * limit
    assert sol.ct < unlimited.ct
    assert sol.sensitivity[name] > 0
    if sol.baseline_profile:  # the baseline meets the limit too
        beta = None if sol.baseline_profile == "harmonic" else sol.baseline_beta
        assert load_peaks(RIG, sol.baseline_profile, beta, sol.baseline_scale)[name] <= limit * (1 + 1e-9)


def test_power_limit_bounds_only_the_delivered_power(unlimited):
    limit = 0.5 * _peak(unlimited, "heave_power")
    sol = foilopt.optimize(RIG, heave_power=limit, mesh_check=False, rescore=False)
    assert sol.has_numbers and np.max(sol.trajectory.heave_power) <= limit * (1 + 1e-7)
    # the absorbed side is free: the cycle still takes power back beyond -limit somewhere, or at
    # least is not clipped to it
    assert np.min(sol.trajectory.heave_power) < 0


def test_force_sensitivity_is_the_derivative(unlimited):
    limit = 0.85 * _peak(unlimited, "heave_force")
    opt = Optimizer(with_limits(RIG, heave_force=limit), mesh_check=False)
    s0 = opt.solve(rescore=False, settle=False)
    step = 1e-4 * limit
    up = opt.solve(limits=opt.limits.with_(heave_force=limit + step), rescore=False, settle=False)
    down = opt.solve(limits=opt.limits.with_(heave_force=limit - step), rescore=False, settle=False)
    assert s0.sensitivity["heave_force"] == pytest.approx((up.ct - down.ct) / (2 * step), rel=1e-3)  # measured 1.5e-5


def test_unsteady_model_force_limit_holds_in_the_independent_evaluation():
    """The NLP checks the unsteady model's force with its own lag polynomials; the trajectory is
    recomputed with the lag solved periodically on the uniform grid (a second method)."""
    p = RIG.replace(forces="unsteady")
    free = foilopt.optimize(p, mesh_check=False, rescore=False)
    limit = 0.85 * _peak(free, "heave_force")
    sol = foilopt.optimize(p, heave_force=limit, mesh_check=False, rescore=False)
    assert sol.status == "unverified"
    assert _peak(sol, "heave_force") <= limit * (1 + 1e-5)
    nlp, w = solution_nlp(sol)
    assert continuous_excess(nlp, w, sol.limits, 80)["heave_force"] > -1e-4 * limit  # binds


def test_front_against_the_heave_force():
    """A front of CT against the heave actuator's force: CT falls as the limit tightens, every
    point holds its limit, and the smallest feasible force is where feasibility ends."""
    from foilopt.ocp.solve import min_peak_cycle

    p = RIG.replace(intervals=40, rescore=False)
    front = foilopt.pareto(p, points=5, channel="heave_force", mesh_check=False)
    assert list(front.status) == ["unverified"] * 5
    assert np.all(np.diff(front.ct) <= 1e-6)
    assert np.all(np.diff(front.limit) < 0) and front.limit_ratio.iloc[0] == pytest.approx(3.0)
    smallest = front.smallest_limit.iloc[0]
    assert smallest == pytest.approx(min_peak_cycle(p, "heave_force")[0])
    assert foilopt.optimize(p, heave_force=1.01 * smallest, mesh_check=False).has_numbers
    assert foilopt.optimize(p, heave_force=0.99 * smallest, mesh_check=False).status == "infeasible"


def test_sweep_over_a_load_limit():
    from foilopt.io.schema import ProblemError

    p = RIG.replace(intervals=40, rescore=False, **{"sweep.strouhal": [0.3, 0.4], "sweep.limit": "heave_force",
                                                      "sweep.limit_ratio": [1.0, 2.0]})  # fmt: skip
    table = foilopt.sweep(p, mesh_check=False)
    assert list(table.status) == ["unverified"] * 4 and set(table.swept_limit) == {"heave_force"}
    assert {k: table.attrs[k] for k in ("limit", "limit_unit")} == {
        "limit": "heave_force",
        "limit_unit": "N",
    }  # as a front says
    assert table.attrs["units"]["limit"] == "N" and table.attrs["units"]["peak_heave_force"] == "N"
    assert np.all(table.peak_heave_force <= table.limit * (1 + 1e-6))
    for _, chain in table.groupby("strouhal"):
        assert list(chain.limit_ratio) == [2.0, 1.0] and chain.ct.iloc[0] >= chain.ct.iloc[1]
    with pytest.raises(ProblemError, match=r"\[sweep\] limit_ratio = unset: expected limit and limit_ratio together"):
        RIG.replace(**{"sweep.limit": "heave_force"})
    with pytest.raises(ProblemError, match=r"\[sweep\] limit = unset: expected limit and limit_ratio together"):
        RIG.replace(**{"sweep.limit_ratio": [1.0]})  # the missing key is named, not the other's value under it
    with pytest.raises(ProblemError, match="pitch is prescribed in pitch-harmonic mode"):
        foilopt.sweep(RIG.replace(**{"sweep.limit": "pitch_jerk", "sweep.limit_ratio": [1.0]}))


@pytest.mark.parametrize("forces", ["quasi-steady", "unsteady"])
@pytest.mark.parametrize("mode", ["pitch-harmonic", "heave-harmonic"])
def test_sampled_load_peaks_are_those_of_the_evaluated_trajectory(forces, mode):
    """The baseline's direct load peaks, one scale or many in one pass, are what the full
    evaluation's trajectory holds, to the bit."""
    from foilopt.model.actuators import load_peaks_of
    from foilopt.model.evaluate import motion_of, sampled_load_peaks

    problem = RIG.replace(forces=forces, kinematics=mode, samples=400)
    scales = np.array([1.0, 0.8, 0.35])
    over = sampled_load_peaks(problem, motion_of(problem, "modified", 0.6), scales)
    for i, s in enumerate(scales):
        want = load_peaks_of(foilopt.evaluate(problem, "modified", 0.6, float(s)).trajectory)
        assert sampled_load_peaks(problem, motion_of(problem, "modified", 0.6, float(s))) == want
        assert {k: float(v[i]) for k, v in over.items()} == want
    # the scales replace the motion's own scale (they do not multiply it), and stay in (0, 1]
    halved = sampled_load_peaks(problem, motion_of(problem, "modified", 0.6, 0.5), scales)
    assert all(np.array_equal(halved[k], over[k]) for k in over)
    with pytest.raises(ValueError, match="scales"):
        sampled_load_peaks(problem, motion_of(problem, "modified", 0.6), np.array([1.2]))


@pytest.mark.parametrize("loads", [{"heave_force": 5.76}, {"heave_force": 5.76, "heave_power": 2.13}])
def test_baseline_is_found_where_only_a_window_of_scales_meets_a_force_limit(loads):
    """A pitching foil with little heave meets the flow at a large angle: its heave force falls
    as the heave grows before the inertia makes it rise again, so under a tight force limit the
    admissible scales of modified(beta) are a window inside (0, 1). The baseline must be found
    there (it used to be reported missing), be admissible by the full evaluation with a load
    limit active (the largest admissible scale), and beat every member of a brute-force grid."""
    from foilopt.model.actuators import load_peaks_of
    from foilopt.model.baseline import Baselines, BetaFamily
    from foilopt.model.evaluate import reference_of
    from foilopt.model.limits import resolve_limits

    from .conftest import ROOT

    problem = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04-rig.toml")
    limits = resolve_limits(problem, reference_of(problem)).with_(**loads)
    family = BetaFamily(problem)
    assert family._load_margins(0.4, limits, 0.05)[0] < 0 < family._load_margins(0.4, limits, 0.78)[0]
    alpha_max = np.degrees(reference_of(problem).alpha_max)

    def admissible(m) -> bool:
        peaks = load_peaks_of(m.trajectory)
        return m.max_alpha_deg <= alpha_max * (1 + 1e-9) and all(peaks[k] <= v * (1 + 1e-9) for k, v in loads.items())

    base = Baselines(problem).best(limits)
    assert base.exists and base.scale < 1
    assert admissible(base.metrics)
    peaks = load_peaks_of(base.metrics.trajectory)
    assert max(peaks[k] / v for k, v in loads.items()) > 1 - 1e-6  # a load limit binds: no larger scale
    grid_best = -np.inf
    for beta in (0.3, 0.4, 0.5, 0.6, 0.7):
        for s in np.arange(0.70, 0.86, 0.01):
            e = foilopt.evaluate(problem, "modified", beta, float(s))
            if admissible(e):
                grid_best = max(grid_best, e.ct)
    assert np.isfinite(grid_best) and base.ct >= grid_best


def test_the_forces_figure_draws_the_drives_limits():
    """forces.png: a set force limit as two lines at +-its value, a delivered-power limit as one
    upwards; unset limits draw nothing."""
    import foilopt.plots as plots

    sol = foilopt.optimize(RIG.replace(intervals=30), heave_force=9.0, pitch_power=0.5, mesh_check=False,
                           rescore=False)  # fmt: skip
    fig = plots.forces(sol)
    drawn = {}
    for ax in fig.axes:
        for line in ax.get_lines():
            if line.get_label().startswith("[limits]"):
                drawn.setdefault(line.get_label(), set()).add(float(line.get_ydata()[0]))
    assert drawn == {"[limits] heave_force": {9.0, -9.0}, "[limits] pitch_power": {0.5}}


def test_the_panel_method_checks_the_loads_the_nlp_held_by_its_own_model():
    """paper-st04-rig-unsteady at heave_force = 12 N: the unsteady model's cycle meets it, but with
    the panel method's fluid loads its heave drive needs about 14.4 N (a cold controls engineer
    found 19.4 N for 12 in free mode, and nothing said so). Not a cycle the rig is known to drive:
    ``unconfirmed``, saying by how much. The panel peak against a second construction: the drive's
    force m hddot - span lateral at the panel method's own time steps."""
    from pathlib import Path

    from foilopt.model.evaluate import reference_of
    from foilopt.model.scoring import score_trajectory

    root = Path(__file__).resolve().parents[1]
    p = foilopt.Problem.from_toml(root / "problems" / "paper-st04-rig-unsteady.toml").replace(
        heave_force=12.0, intervals=60
    )
    sol = foilopt.optimize(p, mesh_check=False)
    assert sol.status == "unconfirmed", sol.message
    assert sol.message.startswith("the panel method's loads break heave_force = 12 N: its peak 14."), sol.message
    assert sol.message.endswith("which the unsteady model's meet") and sol.limits_hold  # the model's loads meet it
    check = next(c for c in sol.checks if c.name == "panel heave_force")
    assert not check.passed and check.threshold == pytest.approx(0.12)
    loads = score_trajectory(p, sol.trajectory, "panel").loads
    period = reference_of(p).period
    hddot = np.interp(loads.t, sol.trajectory.t, sol.trajectory.hddot, period=period)
    force = p.foil.mass * hddot - p.foil.span * loads.lateral
    assert 12.0 + check.value == pytest.approx(np.max(np.abs(force)), rel=2e-2)  # 100 steps against the dense grid
    # a limit the panel method's loads meet is checked and passes: the status is the gain's
    loose = foilopt.optimize(p.replace(heave_force=20.0), mesh_check=False)
    check = next(c for c in loose.checks if c.name == "panel heave_force")
    assert check.passed and "loads break" not in loose.message
    # without a load limit there is nothing of the loads to check
    assert not any(c.name.startswith("panel heave") for c in foilopt.optimize(p.replace(heave_force=None),
                                                                                 mesh_check=False).checks)  # fmt: skip


def test_a_point_neither_re_scored_nor_with_a_baseline_says_both():
    """A heave force just above the smallest any cycle needs: no admissible baseline, and not
    re-scored (a cold controls engineer read only the second in the message)."""
    from foilopt.ocp.solve import min_peak_cycle

    p = RIG.replace(intervals=40, rescore=False)
    smallest = min_peak_cycle(p, "heave_force")[0]
    sol = foilopt.optimize(p, heave_force=1.05 * smallest, mesh_check=False)
    assert sol.status == "unverified" and not sol.baseline_profile
    assert "not re-scored by the panel method" in sol.message
    assert sol.message.endswith("and no admissible baseline to compare with: there is no gain to confirm")


def test_time_at_a_limit_is_the_arcsine_share_for_a_harmonic_and_about_half_for_the_optimum():
    """|sin| >= 1 - f over a share 1 - (2/pi) asin(1 - f) of a cycle (9.0% for f = 1%, 28.7% for
    10%); the committed in-range optimum rides its acceleration limit over about half its cycle."""
    import json
    from pathlib import Path

    import pandas as pd

    from foilopt.model.limit_check import time_at_limits
    from foilopt.model.limits import Limits

    n, peak = 20000, 3.0
    t = (np.arange(n) + 0.5) / n
    harmonic = pd.DataFrame({"t": t, "hddot": -peak * np.sin(2 * np.pi * t), "thetaddot": np.cos(2 * np.pi * t)})
    shares = time_at_limits(harmonic, Limits(heave_accel=peak), near=(0.01, 0.1))
    assert list(shares) == ["heave_accel"]  # no other finite limit
    expected = [1 - 2 / np.pi * np.arcsin(1 - f) for f in (0.01, 0.1)]
    np.testing.assert_allclose(shares["heave_accel"], expected, atol=2 / n)
    # a limit twice the peak: never near it; a square wave: on it throughout
    assert time_at_limits(harmonic, Limits(heave_accel=2 * peak))["heave_accel"] == (0.0, 0.0)
    square = harmonic.assign(hddot=peak * np.sign(np.sin(2 * np.pi * t)))
    assert time_at_limits(square, Limits(heave_accel=peak))["heave_accel"] == (1.0, 1.0)
    with pytest.raises(ValueError, match="uniform grid"):
        time_at_limits(harmonic.iloc[np.r_[0:10, 20:40]], Limits(heave_accel=peak))
    root = Path(__file__).parents[1] / "results" / "paper-st04-unsteady-in-range"
    traj = pd.read_csv(root / "trajectory.csv")
    limit = json.loads((root / "summary.json").read_text())["limits_si"]["heave_accel"]
    on, near = time_at_limits(traj, Limits(heave_accel=limit))["heave_accel"]
    assert 0.4 < on <= near < 0.6  # measured: 48% within 1%, 50% within 10%
