"""Stroke and pitch-amplitude limits: they hold on the dense grid, bind where tightest, and their
sensitivities agree with a finite difference of re-solves."""

from __future__ import annotations

import math

import numpy as np
import pytest

import foilopt
from foilopt.io.schema import ProblemError
from foilopt.model.limits import with_limits
from foilopt.ocp.solve import Optimizer

PITCH_H = foilopt.Problem().replace(intervals=60)
HEAVE_H = foilopt.Problem().replace(kinematics="heave-harmonic", intervals=60)


def _fd_check(problem, key, value, si_name, step):
    opt = Optimizer(with_limits(problem, **{key: value}), mesh_check=False)
    s0 = opt.solve(rescore=False)
    assert s0.status in ("optimal", "unconfirmed") and s0.limits_hold
    up = opt.solve(limits=opt.limits.with_(**{si_name: getattr(opt.limits, si_name) + step}), rescore=False)
    down = opt.solve(limits=opt.limits.with_(**{si_name: getattr(opt.limits, si_name) - step}), rescore=False)
    fd = (up.ct - down.ct) / (2 * step)
    return s0, fd


def test_heave_stroke_binds_and_its_sensitivity_is_the_derivative():
    free = foilopt.optimize(PITCH_H, heave_accel_ratio=1.5, mesh_check=False, rescore=False)
    stroke = 0.9 * free.heave_amplitude * PITCH_H.foil.chord  # tighter than the unlimited optimum's
    s0, fd = _fd_check(PITCH_H.replace(heave_accel_ratio=1.5), "heave_stroke", stroke, "heave_amplitude", 1e-5)
    peak = float(np.max(np.abs(s0.trajectory.h)))
    assert peak <= stroke * (1 + 1e-7) and peak >= stroke * (1 - 1e-4)  # holds, and binds
    assert s0.ct < free.ct
    assert s0.sensitivity["heave_amplitude"] == pytest.approx(fd, rel=0.02)
    assert fd > 0


def test_pitch_amplitude_binds_and_its_sensitivity_is_the_derivative():
    """In heave-harmonic mode the alpha band bounds theta too: the multiplier must be the limit's."""
    free = foilopt.optimize(HEAVE_H, pitch_accel_ratio=1.5, mesh_check=False, rescore=False)
    amp = 36.8  # deg: below the unlimited optimum's, above the smallest |theta| the band allows
    assert math.degrees(np.max(np.abs(free.trajectory.theta))) > amp
    s0, fd = _fd_check(HEAVE_H.replace(pitch_accel_ratio=1.5), "pitch_amplitude_deg", amp, "pitch_amplitude", 1e-5)
    peak = math.degrees(float(np.max(np.abs(s0.trajectory.theta))))
    assert peak <= amp * (1 + 1e-7) and peak >= amp * (1 - 1e-4)
    # 4.5% below the finite difference, at every step from 1e-4 to 1e-6 rad (measured): the limit
    # binds at several near-parallel rows of one interval where |theta| is flat at its peak, so
    # the multipliers are not unique and the derivative is only bounded by their sum
    assert s0.sensitivity["pitch_amplitude"] == pytest.approx(fd, rel=0.1)
    assert fd > 0


def test_an_infeasible_stroke_is_named_with_the_smallest_stroke_any_cycle_needs():
    """Infeasible by the stroke alone: the message names the file's key and the smallest stroke
    under the other limits, and that bound is tight (1% above it solves, 1% below it does not)."""
    problem = PITCH_H.replace(heave_accel_ratio=0.9)
    sol = foilopt.optimize(problem, heave_stroke=0.01, mesh_check=False, rescore=False)
    smallest = sol.smallest_limit["heave_amplitude"]
    assert sol.status == "infeasible" and 0.01 < smallest < 0.1
    assert sol.message == (f"heave_amplitude (max |h|) = 0.01 m is below the smallest peak any "
                           f"admissible cycle needs under the other limits, {smallest:.6g} m")  # fmt: skip
    above = foilopt.optimize(problem, heave_stroke=1.01 * smallest, mesh_check=False, rescore=False)
    assert above.status in ("optimal", "unconfirmed") and above.limits_hold
    below = foilopt.optimize(problem, heave_stroke=0.99 * smallest, mesh_check=False, rescore=False)
    assert below.status == "infeasible"


def test_free_mode_stroke_below_h0():
    p = foilopt.Problem().replace(kinematics="free", heave_accel_ratio=1.0, pitch_accel_ratio=1.5, intervals=60)
    h0 = p.motion.heave_amplitude * p.foil.chord
    sol = foilopt.optimize(p, heave_stroke=0.8 * h0, mesh_check=False, rescore=False)
    assert sol.has_numbers and sol.limits.heave_amplitude == pytest.approx(0.8 * h0)
    assert np.max(np.abs(sol.trajectory.h)) <= 0.8 * h0 * (1 + 1e-7)


@pytest.mark.parametrize(
    "problem, key, value, expected",
    [(HEAVE_H, "heave_stroke", 0.05, "heave is prescribed in heave-harmonic mode (its harmonic motion's amplitude"),
     (PITCH_H, "pitch_amplitude_deg", 30.0, "pitch is prescribed in pitch-harmonic mode (its harmonic motion's "
      "amplitude 37.74")],
)  # fmt: skip
def test_position_limit_on_a_prescribed_channel_is_bad_input(problem, key, value, expected):
    with pytest.raises(ProblemError, match=expected.replace("(", r"\(")):
        foilopt.optimize(problem, **{key: value})


def test_a_limit_at_the_minimum_says_by_how_much_it_is_below():
    """A pitch amplitude limit at the smallest amplitude any cycle needs, to about 1e-8: both print
    0.493995 rad, and the message says the gap (a reviewer's sweep at ratio 1.0 read "0.493995 rad
    is below ... 0.493995 rad")."""
    from foilopt.ocp.solve import _below_smallest

    msg = _below_smallest("pitch_amplitude", 0.4939950, 0.4939950 * (1 + 3e-8))
    assert msg.count("0.493995 rad") == 2 and msg.endswith("0.493995 rad (3e-08 above the limit, relative)")
    assert "above the limit" not in _below_smallest("heave_accel", 1.0, 2.0)  # apart: no gap printed
