"""A reference harmonic motion without pitch: in heave-harmonic mode at a low Strouhal number the
heave alone keeps max |alpha| below alpha_max, so theta0 = 0 and every pitch peak of the
reference is zero. A limit given as a ratio of it would be zero: one line says so and what to give
instead, where before the solve, the front and the sizing divided by zero (a reviewer's finding)."""

from __future__ import annotations

import math
import subprocess
import sys

import pytest

import foilopt
from foilopt.model.evaluate import reference_of
from foilopt.model.preconditions import check_problem
from foilopt.ocp.size import smallest_limit_for

from .conftest import ROOT

NO_PITCH = {"motion": {"kinematics": "heave-harmonic", "strouhal": 0.05}, "solver": {"intervals": 24},
            "panel": {"rescore": False}}  # fmt: skip


def test_the_reference_has_no_pitch_here():
    ref = reference_of(foilopt.Problem.from_dict(NO_PITCH))
    assert ref.theta0 == 0.0 and "theta0 = 0" in ref.note
    # pure heave: max |alpha| = atan(max |hdot| / U) = atan(pi St), St = 2 f h0 / U: 8.93 deg < 15
    assert ref.alpha_max_achieved == pytest.approx(math.atan(math.pi * 0.05), rel=1e-9)


def test_a_pitch_ratio_is_refused_with_one_line_naming_the_key(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text('name = "p"\n[motion]\nkinematics = "heave-harmonic"\nstrouhal = 0.05\n'
                 "[limits]\npitch_accel_ratio = 1.5\n")  # fmt: skip
    run = subprocess.run([sys.executable, "-m", "foilopt.cli", "check", str(f)], capture_output=True, text=True,
                         cwd=ROOT)  # fmt: skip
    assert run.returncode == 2
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in run.stderr, run.stderr
    assert "[limits] pitch_accel_ratio = 1.5: expected pitch_accel in rad/s^2 instead" in lines[0]
    assert "theta0 = 0" in lines[0]


def test_the_absolute_limit_the_message_asks_for_solves():
    p = foilopt.Problem.from_dict({**NO_PITCH, "limits": {"pitch_accel": 5.0}})
    assert check_problem(p) is not None  # valid
    sol = foilopt.optimize(p, mesh_check=False)
    assert sol.status == "optimal" and sol.peak_pitch_accel <= 5.0 * (1 + 1e-6)


def test_a_sweep_through_such_a_point_names_it():
    p = foilopt.Problem.from_dict({**NO_PITCH, "sweep": {"strouhal": [0.4, 0.05], "pitch_accel_ratio": [1.0, 0.8]}})
    with pytest.raises(foilopt.ProblemError, match=r"\[sweep\] pitch_accel_ratio = \[1.0, 0.8\]: expected a grid "
                       r"without the design point St = 0.05, h0/c = 0.75, alpha_max = 15 deg"):  # fmt: skip
        check_problem(p)
    pitching = {**NO_PITCH, "sweep": {"strouhal": [0.4, 0.3], "pitch_accel_ratio": [1.0, 0.8]}}
    check_problem(foilopt.Problem.from_dict(pitching))  # both points have a pitch: valid


@pytest.mark.parametrize("channel", ["pitch", "pitch_jerk"])
def test_a_front_over_a_pitch_limit_is_refused(channel):
    """A front spans ratios of the reference peak (3x down to 2%): of zero, nothing. Before, the
    front over pitch divided by zero, and over pitch_jerk blamed a limit of 0 the user never set."""
    with pytest.raises(foilopt.ProblemError, match=rf"channel = '{channel}': expected another channel"):
        foilopt.pareto(foilopt.Problem.from_dict(NO_PITCH), channel=channel, points=3, mesh_check=False)


def test_sizing_a_pitch_limit_gives_the_si_value_and_no_ratio():
    sz = smallest_limit_for(foilopt.Problem.from_dict(NO_PITCH), 0.01, "pitch_accel")
    assert sz.status == "optimal", sz.message
    assert sz.value > 0 and math.isfinite(sz.value) and math.isnan(sz.ratio)
