"""Limits given as ratios of the reference harmonic motion's peak, where that scale fails.

- No pitch: in heave-harmonic mode at a low Strouhal number the heave alone keeps max |alpha|
  below alpha_max, so theta0 = 0 and every pitch peak of the reference is zero. A limit given as a
  ratio of it would be zero: one line says so and what to give instead, where before the solve,
  the front and the sizing divided by zero (a reviewer's finding).
- A peak too small to scale by: paper-st04's harmonic pitch drive delivers a peak of 1.7e-7 W,
  where it passes through zero near St = 0.4.
- Ratios beyond a key's range: 3 theta0 can pass 90 deg (a front's loosest point is capped; a
  sweep's ratio is refused), and a sweep over the heave stroke (another name than its field).
(Findings of two reviewers' runs; each test fails on the code before.)
"""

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
    check_problem(p)  # valid: no ProblemError
    sol = foilopt.optimize(p, mesh_check=False)
    assert sol.status == "unverified" and sol.peak_pitch_accel <= 5.0 * (1 + 1e-6)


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
    with pytest.raises(foilopt.ProblemError, match=rf": channel = '{channel}': expected another limit"):
        foilopt.pareto(foilopt.Problem.from_dict(NO_PITCH), channel=channel, points=3, mesh_check=False)


def test_sizing_a_pitch_limit_gives_the_si_value_and_no_ratio():
    sz = smallest_limit_for(foilopt.Problem.from_dict(NO_PITCH), 0.01, "pitch_accel")
    assert sz.status == "optimal", sz.message
    assert sz.value > 0 and math.isfinite(sz.value) and math.isnan(sz.ratio)


PAPER = ROOT / "problems" / "paper-st04.toml"
HEAVE = ROOT / "problems" / "heave-st04.toml"


def test_a_pitch_power_too_small_to_scale_by_is_refused_as_a_front_s_scale():
    """At St = 0.4 the harmonic pitch drive's peak power passes through zero (a reviewer measured
    4.6e-3 W at St = 0.35, 0.11 W at 0.5): ratios of 1.7e-7 W would span micro-watts."""
    from foilopt.model.baseline import reference_peak
    from foilopt.studies.pareto import front_limits

    p = foilopt.Problem.from_toml(PAPER).replace(intervals=24, rescore=False)
    flow = 0.5 * p.flow.density * p.flow.speed**3 * p.foil.chord * p.foil.span  # 1.92 W
    assert reference_peak(p, "pitch_power") < 1e-6 * flow < reference_peak(p, "heave_power")
    with pytest.raises(foilopt.ProblemError, match=r"channel = 'pitch_power': expected another limit .* too small"):
        front_limits(p, "pitch_power", 3)


def test_a_front_over_the_pitch_amplitude_stays_below_90_deg():
    """heave-st04's theta0 is 37.7 deg: 3 theta0 is 113 deg, which no file takes (the front failed on
    the shipped file, blaming [limits] pitch_amplitude_deg = 113.2). Its loosest point is now just
    below 90 deg, above the harmonic pitch's amplitude: still loose."""
    from foilopt.studies.pareto import front_limits

    p = foilopt.Problem.from_toml(HEAVE).replace(intervals=24, rescore=False)
    theta0 = reference_of(p).theta0
    assert 3 * theta0 > math.pi / 2
    limits, smallest = front_limits(p, "pitch_amplitude", 3)
    assert limits[0] == pytest.approx(math.pi / 2, rel=1e-8) and limits[0] < math.pi / 2
    assert limits[0] > theta0 and limits[-1] > smallest
    table = foilopt.pareto(p, channel="pitch_amplitude", limits=limits, mesh_check=False)
    assert (table.status == "unverified").all()


def test_a_sweep_whose_ratio_passes_the_key_s_range_is_refused_before_it_starts():
    """Before, it started, and died at the first design point whose ratio passed 90 deg."""
    p = foilopt.Problem.from_dict({**NO_PITCH, "motion": {"kinematics": "heave-harmonic"},
                                   "sweep": {"strouhal": [0.3, 0.4], "limit": "pitch_amplitude",
                                             "limit_ratio": [3.0, 1.0]}})  # fmt: skip
    theta0 = reference_of(p.replace(strouhal=0.4)).theta0
    largest = (math.pi / 2) / theta0  # 2.38
    with pytest.raises(foilopt.ProblemError, match=rf"\[sweep\] limit_ratio = \[3.0, 1.0\]: expected ratios up to "
                       rf"{largest:.6g} at the design point St = 0.4"):  # fmt: skip
        check_problem(p)


def test_a_sweep_over_the_heave_stroke_checks_and_runs():
    """Its name (heave_stroke) is not its field's (heave_amplitude): check raised ValueError."""
    spec = {"motion": {"kinematics": "free"}, "limits": {"heave_accel_ratio": 1.0, "pitch_accel_ratio": 1.5},
            "sweep": {"heave_amplitude": [0.5], "limit": "heave_stroke", "limit_ratio": [1.0, 0.8]},
            "solver": {"intervals": 24}, "panel": {"rescore": False}}  # fmt: skip
    p = foilopt.Problem.from_dict(spec)
    check_problem(p)
    table = foilopt.sweep(p, mesh_check=False)
    # the stroke's reference is the heave amplitude h0 = 0.5 c
    assert sorted(table.limit) == pytest.approx([0.8 * 0.5 * p.foil.chord, 0.5 * p.foil.chord], rel=1e-12)


def test_a_file_s_front_over_a_pitch_limit_is_refused_by_check_naming_its_key():
    """[pareto] limit = "pitch" with no reference pitch: check refuses it as pareto would, naming the
    file's key (not a --limit flag), before any folder is made."""
    from foilopt.model.preconditions import check_problem

    p = foilopt.Problem.from_dict({**NO_PITCH, "pareto": {"limit": "pitch"}})
    with pytest.raises(foilopt.ProblemError, match=r"\[pareto\] limit = 'pitch': expected another limit instead"):
        check_problem(p, studies=("solve",))


@pytest.mark.parametrize("limit", ["heave_accel", "pitch_accel"])
def test_sizing_an_acceleration_in_free_mode_is_refused_naming_it(limit):
    """Free mode needs both acceleration limits: dropping one to size it failed, blaming a key that is set."""
    p = foilopt.Problem.from_dict({"motion": {"kinematics": "free"},
                                   "limits": {"heave_accel_ratio": 1.0, "pitch_accel_ratio": 1.5}})  # fmt: skip
    with pytest.raises(foilopt.ProblemError, match=rf": limit = '{limit}': expected "
                       "an actuator load"):  # fmt: skip
        smallest_limit_for(p, 0.8, limit)


def test_a_front_with_given_limits_needs_the_scale_too():
    """Its table's limit_ratio column divides by the reference peak: given limits divided by zero."""
    with pytest.raises(foilopt.ProblemError, match=r": channel = 'pitch': expected another limit"):
        foilopt.pareto(foilopt.Problem.from_dict(NO_PITCH), channel="pitch", limits=[5.0, 3.0], mesh_check=False)


def test_a_fixed_limit_ratio_needs_its_scale_at_every_design_point():
    """pitch_accel_ratio in [limits], St swept down to 0.05 (theta0 = 0 there): refused before the
    sweep starts, naming that design point (before, its chain stopped mid-run)."""
    p = foilopt.Problem.from_dict({**NO_PITCH, "motion": {"kinematics": "heave-harmonic"},
                                   "limits": {"pitch_accel_ratio": 1.5},
                                   "sweep": {"strouhal": [0.4, 0.05], "limit": "heave_force",
                                             "limit_ratio": [1.0, 0.8]}})  # fmt: skip
    with pytest.raises(foilopt.ProblemError, match=r"\[limits\] pitch_accel_ratio = 1.5: expected pitch_accel in "
                       r"rad/s\^2 \(at the design point St = 0.05"):  # fmt: skip
        check_problem(p)


def test_an_acceleration_sweep_has_no_range_cap():
    """A chain sets an acceleration in its Limits directly, never through the file's key: a ratio
    whose limit passes [limits] heave_accel's range still sweeps (a reviewer's fast rig)."""
    p = foilopt.Problem.from_dict({"flow": {"speed": 10.0}, "foil": {"chord": 1.0},
                                   "sweep": {"heave_accel_ratio": [5000.0, 1.0]}})  # fmt: skip
    assert 5000 * reference_of(p).heave_accel > 1e6  # past [limits] heave_accel's largest value
    check_problem(p)
