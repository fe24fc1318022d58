"""Stroke and pitch-amplitude limits: they hold on the dense grid, bind where tightest, and their
sensitivities are the derivative of the optimum (a finite difference of re-solves)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import foilopt
from foilopt.io.schema import ProblemError
from foilopt.model.limits import with_limits
from foilopt.ocp.solve import Optimizer

from .conftest import ROOT

PITCH_H = foilopt.Problem().replace(intervals=60)
HEAVE_H = foilopt.Problem().replace(kinematics="heave-harmonic", intervals=60)


def _fd_check(problem, key, value, si_name, step):
    """The solution at the limit, and two central differences of re-solves at limit +- step:
    of the reported CT (every solve its own back-off), and of the NLP's optimum (the penalised
    objective, whose multipliers the sensitivity sums) on the reported mesh with its back-off held."""
    opt = Optimizer(with_limits(problem, **{key: value}), mesh_check=False)
    s0 = opt.solve(rescore=False, settle=False)
    assert s0.status in ("optimal", "unconfirmed") and s0.limits_hold
    at = getattr(opt.limits, si_name)
    up = opt.solve(limits=opt.limits.with_(**{si_name: at + step}), rescore=False, settle=False)
    down = opt.solve(limits=opt.limits.with_(**{si_name: at - step}), rescore=False, settle=False)
    fd = (up.ct - down.ct) / (2 * step)
    tr, r, held = opt.transcribed(s0.intervals), s0.nlp_result, s0.meshes[s0.intervals].backoff
    ends = [tr.ipopt.solve(opt.limits.with_(**{si_name: at + dv}), r.w, r.lam_x, r.lam_g, backoff=held)
            for dv in (step, -step)]  # fmt: skip
    assert all(e.success for e in ends)
    return s0, fd, -(ends[0].objective - ends[1].objective) / (2 * step)


def test_heave_stroke_binds_and_its_sensitivity_is_the_derivative():
    free = foilopt.optimize(PITCH_H, heave_accel_ratio=1.5, mesh_check=False, rescore=False)
    stroke = 0.9 * free.heave_amplitude * PITCH_H.foil.chord  # tighter than the unlimited optimum's
    s0, fd, fd_nlp = _fd_check(PITCH_H.replace(heave_accel_ratio=1.5), "heave_stroke", stroke, "heave_amplitude", 1e-5)
    peak = float(np.max(np.abs(s0.trajectory.h)))
    assert peak <= stroke * (1 + 1e-7) and peak >= stroke * (1 - 1e-4)  # holds, and binds
    assert s0.ct < free.ct
    assert s0.sensitivity["heave_amplitude"] == pytest.approx(fd_nlp, rel=1e-3)  # the envelope theorem
    assert s0.sensitivity["heave_amplitude"] == pytest.approx(fd, rel=0.02)
    assert fd > 0


def test_pitch_amplitude_binds_and_its_sensitivity_is_the_derivative():
    """In heave-harmonic mode the alpha band bounds theta too: the multiplier must be the limit's."""
    free = foilopt.optimize(HEAVE_H, pitch_accel_ratio=1.5, mesh_check=False, rescore=False)
    amp = 36.8  # deg: below the unlimited optimum's, above the smallest |theta| the band allows
    assert math.degrees(np.max(np.abs(free.trajectory.theta))) > amp
    s0, fd, fd_nlp = _fd_check(HEAVE_H.replace(pitch_accel_ratio=1.5), "pitch_amplitude_deg", amp, "pitch_amplitude",
                               1e-5)  # fmt: skip
    peak = math.degrees(float(np.max(np.abs(s0.trajectory.theta))))
    assert peak <= amp * (1 + 1e-7) and peak >= amp * (1 - 1e-4)
    assert s0.sensitivity["pitch_amplitude"] == pytest.approx(fd_nlp, rel=1e-3)  # the envelope theorem
    # The reported CT's own difference is 4.5% larger (measured at steps of 1e-4 to 1e-6 rad). With
    # the back-off held, the NLP's CT changes 2.2% less than its penalised objective (the
    # anti-chattering penalty's own derivative); but each re-solve backs its alpha band off anew
    # (by up to 3e-5 rad, 1.8e-7 rad differently at limit + and - 1e-5), and that adds 7%.
    assert s0.sensitivity["pitch_amplitude"] == pytest.approx(fd, rel=0.06)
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
    assert above.status == "unverified" and above.limits_hold  # not re-scored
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

    p = foilopt.Problem()
    msg = _below_smallest("pitch_amplitude", 0.4939950, 0.4939950 * (1 + 3e-8), p)
    assert msg.count("0.493995 rad") == 2 and msg.endswith("0.493995 rad (3e-08 above the limit, relative)")
    assert "above the limit" not in _below_smallest("heave_accel", 1.0, 2.0, p)  # apart: no gap printed


def test_an_effective_angle_limit_has_its_sensitivity():
    """[limits] alpha_eff_max_deg = 31 binds on paper-st04 (CT 1.10 without it): its multipliers
    are the derivative of the optimum per rad (a reviewer's finding: it was left out of
    ``sensitivity``, beside the heave acceleration's)."""
    p = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04.toml").replace(intervals=60)
    s0, fd, fd_nlp = _fd_check(p, "alpha_eff_max_deg", 31.0, "alpha_eff", 1e-5)
    assert s0.max_alpha_eff_deg == pytest.approx(31.0, rel=1e-4)  # it binds
    assert s0.sensitivity["alpha_eff"] == pytest.approx(fd_nlp, rel=1e-3)  # the envelope theorem
    assert s0.sensitivity["alpha_eff"] == pytest.approx(fd, rel=1e-3) and fd > 0
