"""Jerk limits: the acceleration becomes a state (continuous, piecewise linear) and the jerk the
control. The limit holds in the recomputed trajectory, binds, costs thrust in order, and its
sensitivity is the derivative of the optimum."""

from __future__ import annotations

import numpy as np
import pytest

import foilopt
from foilopt.io.schema import ProblemError
from foilopt.model.baseline import jerk_peak
from foilopt.model.channels import HEAVE
from foilopt.model.evaluate import motion_of, reference_of
from foilopt.model.limits import with_limits
from foilopt.ocp.solve import Optimizer

P = foilopt.Problem().replace(intervals=60, heave_accel_ratio=1.5, rescore=False)
REF = reference_of(P)
J0 = REF.h0 * REF.omega**3  # the harmonic heave's peak jerk


def _jerk(sol, column="hddot"):
    tr = sol.trajectory  # the NumPy evaluation path's samples, differenced: a second method
    return np.abs(np.diff(tr[column]) / np.diff(tr.t))


def test_harmonic_jerk_is_h0_omega_cubed():
    assert jerk_peak(motion_of(P, "harmonic"), HEAVE) == pytest.approx(J0, rel=1e-5)


def test_jerk_limit_holds_binds_and_sits_between_unlimited_and_baseline():
    unlimited = foilopt.optimize(P, mesh_check=False)
    loose = foilopt.optimize(P, heave_jerk=1000 * J0, mesh_check=False)  # the same formulation, inactive
    sol = foilopt.optimize(P, heave_jerk=3 * J0, mesh_check=False)
    assert sol.status == "unverified" and sol.limits_hold
    jerk = _jerk(sol)
    assert jerk.max() <= 3 * J0 * (1 + 1e-6)
    assert jerk.max() >= 3 * J0 * (1 - 1e-3)  # binds
    # continuous: no step larger than the limit allows over one sample, where the unlimited
    # optimum's piecewise-constant acceleration jumps by far more
    dt = float(np.diff(sol.trajectory.t).max())
    assert np.abs(np.diff(unlimited.trajectory.hddot)).max() > 10 * 3 * J0 * dt
    # what export tells a rig: the unlimited cycle's acceleration steps (by more than 5% of its peak), the
    # limited one's changes between its close samples by no more than the jerk limit allows
    from foilopt.ocp.setpoints import STEP_SAMPLES, acceleration_steps

    period = 2 * np.pi / REF.omega
    steps = acceleration_steps(sol)["hddot"]
    assert steps["largest_step"] <= 3 * J0 * period / (STEP_SAMPLES * sol.intervals) * (1 + 1e-6)
    assert acceleration_steps(unlimited)["hddot"]["largest_step"] > 0.05 * steps["peak"]
    assert sol.baseline_ct <= sol.ct <= min(unlimited.ct, loose.ct)
    # the baseline meets the jerk limit too
    assert jerk_peak(motion_of(P, "modified", sol.baseline_beta, sol.baseline_scale), HEAVE) <= 3 * J0 * (1 + 1e-6)
    # a looser jerk limit costs less: CT falls monotonically as it tightens
    tight = foilopt.optimize(P, heave_jerk=1.5 * J0, mesh_check=False)
    assert tight.ct < sol.ct


def test_jerk_sensitivity_is_the_derivative():
    opt = Optimizer(with_limits(P, heave_jerk=3 * J0), mesh_check=False)
    s0 = opt.solve(rescore=False, settle=False)
    step = 1e-4 * 3 * J0
    up = opt.solve(limits=opt.limits.with_(heave_jerk=3 * J0 + step), rescore=False, settle=False)
    down = opt.solve(limits=opt.limits.with_(heave_jerk=3 * J0 - step), rescore=False, settle=False)
    assert s0.sensitivity["heave_jerk"] == pytest.approx((up.ct - down.ct) / (2 * step), rel=0.02)


def test_pitch_jerk_in_heave_harmonic_mode():
    p = P.replace(kinematics="heave-harmonic", heave_accel_ratio=None, pitch_accel_ratio=1.5)
    ref = reference_of(p)
    limit = 3 * ref.theta0 * ref.omega**3
    sol = foilopt.optimize(p, pitch_jerk=limit, mesh_check=False)
    assert sol.status == "unverified"
    assert _jerk(sol, "thetaddot").max() <= limit * (1 + 1e-6)


def test_jerk_limit_on_a_prescribed_channel_is_bad_input():
    with pytest.raises(ProblemError, match="pitch is prescribed in pitch-harmonic mode .*peak jerk"):
        foilopt.optimize(P, pitch_jerk=100.0)


@pytest.mark.parametrize("name, key", [("heave_jerk", "heave_jerk"), ("heave_stroke", "heave_stroke")])
def test_front_against_a_jerk_or_stroke_limit(name, key):
    p = P.replace(intervals=40)
    front = foilopt.pareto(p, points=4, channel=name, mesh_check=False)
    assert list(front.status) == ["unverified"] * 4
    assert np.all(np.diff(front.ct) <= 1e-6) and front.limit_ratio.iloc[0] == pytest.approx(3.0)
    smallest = front.smallest_limit.iloc[0]
    assert foilopt.optimize(p, mesh_check=False, **{key: 1.01 * smallest}).has_numbers
    assert foilopt.optimize(p, mesh_check=False, **{key: 0.99 * smallest}).status == "infeasible"
