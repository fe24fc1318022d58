"""Would the gain survive the rig? The optimum and its baseline under the same tracking errors."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import foilopt
from foilopt.cli import main
from foilopt.model.evaluate import reference_of
from foilopt.model.measured import largest_measured_alpha_eff_deg
from foilopt.model.motion import kinematics_table, midpoint_grid
from foilopt.model.scoring import score_trajectory
from foilopt.studies.tracking import _verdict, error_cases, tracked, tracking

ROOT = Path(__file__).resolve().parents[1]
PROBLEM = foilopt.Problem().replace(intervals=40, forces="unsteady", rescore=False, heave_accel_ratio=0.9)


def harmonic(problem, heave_gain=1.0, pitch_gain=1.0, lag=0.0, theta0=0.5, psi=math.pi / 2):
    """h = g_h h0 sin(w t), theta = g_p theta0 sin(w (t - lag) + psi), with exact derivatives."""
    t = midpoint_grid(problem)
    w = 2 * math.pi / reference_of(problem).period
    h0 = problem.motion.heave_amplitude * problem.foil.chord
    a, b = heave_gain * h0, pitch_gain * theta0
    phase = w * (t - lag) + psi
    cols = {"h": a * np.sin(w * t), "hdot": a * w * np.cos(w * t), "hddot": -a * w**2 * np.sin(w * t),
            "theta": b * np.sin(phase), "thetadot": b * w * np.cos(phase), "thetaddot": -b * w**2 * np.sin(phase)}  # fmt: skip
    return kinematics_table(problem, t, cols)


@pytest.mark.parametrize(("lag", "hg", "pg"), [(0.01, 1.0, 1.0), (-0.03, 0.97, 1.02), (0.0, 1.05, 0.9)])
def test_a_tracked_cycle_is_the_motion_built_with_the_error(lag, hg, pg):
    """The rig's cycle, from the setpoints by interpolation and scaling, against the same harmonic
    motion built with its lag and strokes in its formula (a second construction)."""
    p = foilopt.Problem()
    got = tracked(p, harmonic(p), lag, hg, pg)
    want = harmonic(p, hg, pg, lag)
    for col in ("h", "hdot", "hddot", "theta", "thetadot", "thetaddot", "alpha"):
        scale = float(np.max(np.abs(want[col])))
        np.testing.assert_allclose(got[col], want[col], atol=1e-5 * scale, err_msg=col)
    for model in ("quasi-steady", "unsteady"):
        assert score_trajectory(p, got, model).ct == pytest.approx(score_trajectory(p, want, model).ct, rel=1e-5)


def test_the_error_box_is_each_error_alone_and_every_corner():
    assert error_cases(0.0, 0.0, 0.0) == [("setpoints", 0.0, 1.0, 1.0)]
    one = error_cases(0.0, 0.02, 0.0)
    assert [c[2] for c in one] == [1.0, 0.98, 1.02] and {c[1] for c in one} == {0.0}
    three = error_cases(0.008, 0.02, 0.03)
    assert len(three) == 1 + 6 + 8 and len({c[0] for c in three}) == 15
    corners = {(c[1], c[2], c[3]) for c in three[7:]}
    assert corners == {(lag, hg, pg) for lag in (-0.008, 0.008) for hg in (0.98, 1.02) for pg in (0.97, 1.03)}
    assert three[1][0] == "pitch 8 ms ahead" and three[2][0] == "pitch 8 ms behind"


def test_the_verdict_counts_every_case_where_the_optimum_does_not_beat_its_baseline_or_makes_drag():
    table = pd.DataFrame({"case": ["setpoints", "a", "b"], "ct_optimum": [0.70, 0.60, 0.65],
                          "ct_baseline": [0.68, 0.61, 0.60], "max_alpha_eff_deg_optimum": [20.0, 21.0, 22.0]})  # fmt: skip
    table["gain"] = table.ct_optimum / table.ct_baseline - 1
    ok, message = _verdict(table, "panel", "modified(0.5)")
    assert (
        not ok
        and "falls to or below its baseline modified(0.5) in 1 of 3 cases by the panel method (gain -1.64% to +8.33%)"
        in message
    )
    assert message.endswith("the smallest gain: a")
    ok, message = _verdict(table.iloc[[0, 2]], "unsteady", "modified(0.5)")
    assert ok and message.startswith("the optimum makes thrust and beats its baseline modified(0.5) in all 2 cases "
                                     "(the setpoints and 1 tracking error) by the unsteady model (gain +2.94% to "
                                     "+8.33%)")  # fmt: skip
    # a reviewer: both in drag, the optimum less so, was a success
    drag = pd.DataFrame({"case": ["setpoints", "a"], "ct_optimum": [0.1, -0.01], "ct_baseline": [0.05, -0.02],
                         "gain": [1.0, float("nan")], "max_alpha_eff_deg_optimum": [20.0, 21.0]})  # fmt: skip
    ok, message = _verdict(drag, "panel", "harmonic")
    assert not ok and "makes drag in 1 of 2 cases" in message and "1 cases over a baseline in drag" in message
    assert message.endswith("the smallest margin in CT: a (+0.01)")
    # a cycle on the angle cap leaves the measured range at an overshoot (a tank user's 36 deg): said, still a success
    top = largest_measured_alpha_eff_deg()
    table["max_alpha_eff_deg_optimum"] = [top - 0.01, top + 0.8, top - 1]
    ok, message = _verdict(table.iloc[[0, 2, 1]].reset_index(drop=True), "panel", "modified(0.5)")
    assert not ok and message.endswith(f"the optimum's effective angle goes beyond the measured motions' {top:.1f} deg "
                                       f"in 1 of 3 cases, to {top + 0.8:.1f} deg (a): no measurement checks the panel "
                                       "method there")  # fmt: skip
    ok, message = _verdict(table.iloc[[0, 2, 1]].reset_index(drop=True), "unsteady", "modified(0.5)")
    assert message.endswith("no measurement checks the unsteady model there")  # the model that scored them
    ok, message = _verdict(table.iloc[[0, 2]], "panel", "modified(0.5)")
    assert ok and "beyond" not in message


@pytest.fixture(scope="module")
def sol():
    s = foilopt.optimize(PROBLEM, mesh_check=False)
    assert s.has_numbers and s.baseline is not None
    return s


def test_the_setpoints_row_is_the_optimum_and_baseline_as_solved(sol):
    """Without an error the rows score what the solve reported, by the NLP's own model: the NLP's CT
    (its collocation) against the dense grid's scoring differs by the mesh's error at N = 40 (6.5e-6)."""
    r = tracking(sol, model="unsteady")
    assert len(r.table) == 1 and r.success
    row = r.table.iloc[0]
    assert row.ct_optimum == pytest.approx(sol.ct, rel=1e-4)
    assert row.ct_baseline == pytest.approx(sol.baseline_ct, rel=1e-6)
    # the setpoints' effective angle is the solve's own, from its dense grid (a second route to the peak)
    assert row.max_alpha_eff_deg_optimum == pytest.approx(sol.max_alpha_eff_deg, rel=1e-3)
    assert row.max_alpha_eff_deg_baseline == pytest.approx(sol.baseline.metrics.max_alpha_eff_deg, rel=1e-3)
    r = tracking(sol, pitch_lag=0.01, heave_error=0.02, model="unsteady")
    assert len(r.table) == 9
    # a 2% shorter heave stroke loses thrust for both (CT grows with the heave velocity)
    short = r.table[r.table.case == "heave x 0.98"].iloc[0]
    assert short.ct_optimum < row.ct_optimum and short.ct_baseline < row.ct_baseline


def test_a_drive_with_room_to_spare_changes_nothing_and_a_weaker_one_is_scored(sol):
    """With a cap every case is scored as commanded and through the drive. A drive capped above
    every case's peak (the heave x 1.02 case's is 1.02 times the optimum's) delivers the commands:
    its rows score exactly what the commanded rows do, at its cap 0%, no error. At 0.95 of the
    optimum's peak (its acceleration limit) the drive is at its cap for over the 49% of the cycle
    the optimum spends within 1% of it, strays and overshoots the angle limit; at 0.9 with a 10 Hz
    loop it slips by about half a cycle (measured 98% of the stroke): lost, left out of the gains,
    and not a success."""
    peak = float(sol.trajectory.hddot.abs().max())
    free = tracking(sol, heave_error=0.02, model="unsteady")
    roomy = tracking(sol, heave_error=0.02, model="unsteady", heave_accel_cap=1.03 * peak)
    cmd, drv = roomy.table[~roomy.table.through_drive], roomy.table[roomy.table.through_drive]
    pd.testing.assert_frame_equal(cmd.reset_index(drop=True), free.table)
    for col in ("ct_optimum", "ct_baseline", "gain", "max_alpha_deg_optimum"):
        np.testing.assert_array_equal(drv[col].to_numpy(), cmd[col].to_numpy(), err_msg=col)
    assert list(drv.case) == [f"{c}, through the drive" for c in cmd.case]
    assert (drv[["at_cap_optimum", "drive_error_optimum", "drive_rate_error_baseline"]] == 0).all().all()
    assert free.drive == "" and roomy.drive == f"a heave drive capped at {1.03 * peak:.4g} m/s^2 (10 Hz loop)"
    weak = tracking(sol, model="unsteady", heave_accel_cap=0.95 * peak)
    row = weak.table.iloc[1]
    assert row.through_drive and 0.49 < row.at_cap_optimum < 1 and 0 < row.drive_error_optimum < 0.1
    assert row.max_alpha_deg_optimum > 1.01 * PROBLEM.motion.alpha_max_deg and not row.lost
    assert (
        weak.success
        and f"the gain at the setpoints is {row.gain:+.2%} against {weak.table.gain[0]:+.2%}" in weak.message
    )
    assert "but the delivered cycles break alpha_max = 15 deg" in weak.message
    lost = tracking(sol, model="unsteady", heave_accel_cap=0.9 * peak)
    assert lost.table.drive_error_optimum[1] > 0.5 and lost.table.lost.tolist() == [False, True]
    assert not lost.success and lost.message.startswith("the optimum loses 1 of its 1 cases through the drive")
    assert f"(gain {lost.table.gain[0]:+.2%} to {lost.table.gain[0]:+.2%})" in lost.message  # the lost row left out
    with pytest.raises(ValueError, match=r"heave_accel_cap = 0: expected a positive number \(m/s\^2\)"):
        tracking(sol, heave_accel_cap=0)
    with pytest.raises(ValueError, match="drive_bandwidth = 5: expected with heave_accel_cap or pitch_accel_cap"):
        tracking(sol, drive_bandwidth=5)
    # both drives capped with room to spare (the prescribed pitch has its own peak): the commanded cycles again
    pitch_peak = float(sol.trajectory.thetaddot.abs().max())
    both = tracking(sol, model="unsteady", heave_accel_cap=1.01 * peak, pitch_accel_cap=1.01 * pitch_peak)
    assert both.table.ct_optimum[1] == both.table.ct_optimum[0] and both.drive.endswith("(10 Hz loops)")
    assert both.loop.as_dict() == {"heave_accel_cap": 1.01 * peak, "pitch_accel_cap": 1.01 * pitch_peak,
                                   "drive_bandwidth": 10.0}  # fmt: skip


def test_the_verdict_through_a_drive_counts_its_own_cases():
    """Three errors, each as commanded and through the drive; the drive loses one, and another's
    baseline is in drag (no relative gain): the counts are over each set, the lost row is left out
    of the gains and the smallest one, and a NaN gain is said in words, never "+nan%"."""
    from foilopt.studies.drive import DriveLoop

    nan = float("nan")
    table = pd.DataFrame({
        "case": ["setpoints", "a", "b", "setpoints, through the drive", "a, through the drive", "b, through the drive"],
        "through_drive": [False] * 3 + [True] * 3, "ct_optimum": [0.7, 0.6, 0.65, 0.72, 0.3, 0.66],
        "ct_baseline": [0.68, 0.58, 0.64, -0.01, 0.6, 0.61], "max_alpha_eff_deg_optimum": [20.0] * 6,
        "max_alpha_deg_optimum": [15.0] * 6, "max_alpha_deg_baseline": [15.0] * 6,
        "at_cap_optimum": [nan] * 3 + [0.5] * 3, "at_cap_baseline": [nan] * 3 + [0.4] * 3,
        "drive_error_optimum": [nan] * 3 + [0.01, 0.9, 0.02], "drive_error_baseline": [nan] * 3 + [0.01] * 3,
        "drive_rate_error_optimum": [nan] * 3 + [0.1] * 3, "drive_rate_error_baseline": [nan] * 3 + [0.1] * 3,
        "periodic_change_optimum": [nan] * 3 + [0.0] * 3, "periodic_change_baseline": [nan] * 3 + [0.0] * 3,
        "lost": [False, False, False, False, True, False]})  # fmt: skip
    table["gain"] = [0.7 / 0.68 - 1, 0.6 / 0.58 - 1, 0.65 / 0.64 - 1, nan, 0.3 / 0.6 - 1, 0.66 / 0.61 - 1]
    ok, message = _verdict(table, "panel", "modified(0.5)", DriveLoop(2.9), alpha_max_deg=15.0)
    assert not ok and message.startswith("the optimum loses 1 of its 3 cases through the drive by the panel method")
    assert "the gain at the setpoints is no relative gain (the baseline in drag) against +2.94% as commanded" in message
    assert (
        "the drive loses the optimum's cycle in 1 of 3 cases (it strays by more than 25% of the stroke in 1)" in message
    )
    assert "gain +1.56% to +8.20%; 1 cases over a baseline in drag" in message and "nan%" not in message
    assert "the smallest gain" not in message and "the smallest margin in CT: b (+0.01)" in message
    # the same rows without the drive's: a plain success, whatever the drive argument says
    ok, message = _verdict(table.iloc[:3], "panel", "modified(0.5)", DriveLoop(2.9), alpha_max_deg=15.0)
    assert ok and "through" not in message


def test_bad_tolerances_are_refused_in_one_line(sol):
    for kwargs, said in (({"pitch_lag": -0.01}, "pitch_lag = -0.01: expected a number from 0 to below 0.46875 s"),
                         ({"heave_error": 0.5}, "heave_error = 0.5: expected a number from 0 to below 0.5 (relative)"),
                         ({"pitch_error": True}, "pitch_error = True: expected a number"),
                         ({"model": "cfd"}, "model = 'cfd': expected one of")):  # fmt: skip
        with pytest.raises(ValueError, match=said.replace("(", r"\(").replace(")", r"\)")):
            tracking(sol, **kwargs)
    with pytest.raises(TypeError, match="expected a foilopt.Solution"):
        tracking(PROBLEM)


def test_tracking_on_the_command_line(tmp_path, capsys):
    f = tmp_path / "t.toml"
    f.write_text('name = "t"\n[limits]\nheave_accel_ratio = 0.9\n[model]\nforces = "unsteady"\n[solver]\n'
                 'intervals = 30\n[panel]\nrescore = false\n')  # fmt: skip
    args = ["tracking", str(f), "--out", str(tmp_path), "--quiet"]
    assert main([*args, "--heave-error", "0.7"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["foilopt tracking: error: --heave-error = 0.7: expected a number from 0 to below 0.5 (relative)"]
    assert main([*args, "--heave-accel-cap", "2", "--drive-bandwidth", "-3"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["foilopt tracking: error: --drive-bandwidth = -3.0: expected a positive number (Hz)"]
    assert main([*args, "--drive-bandwidth", "5"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[0].startswith("foilopt tracking: error: --drive-bandwidth = 5.0: expected with --heave-accel-cap or")
    assert not (tmp_path / "t").exists()  # refused before any solve or file
    # unverified (not re-scored by the panel method): the table is written, exit 1 says why
    assert main([*args, "--pitch-lag", "0.005", "--model", "unsteady"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert (
        err[0].startswith("tracking: the optimum makes thrust and beats its baseline modified(")
        and "the optimum is unverified" in err[1]
    )
    table = pd.read_csv(tmp_path / "t" / "tracking.csv")
    assert list(table.case) == ["setpoints", "pitch 5 ms ahead", "pitch 5 ms behind"]
    meta = json.loads((tmp_path / "t" / "tracking.json").read_text())
    assert meta["tolerances"] == {"pitch_lag": 0.005, "heave_error": 0.0, "pitch_error": 0.0}
    assert meta["drive"] is None  # no capped drive: every channel followed its commands
    assert meta["drive_units"]["heave_accel_cap"] == "m/s^2"
    assert meta["units"]["pitch_lag"].startswith("s") and meta["optimum_status"] == "unverified"
    assert meta["success"] is True and meta["model"] == "unsteady"
    assert (tmp_path / "t" / "tracking.png").stat().st_size > 10_000


@pytest.mark.slow
def test_the_in_range_optimum_keeps_its_panel_gain_under_a_rigs_errors(tmp_path, capsys):
    """paper-st04-unsteady-in-range, the cycle for a towing tank: by the panel method its +3.7% over
    the baseline holds with the pitch 4 ms either way and either stroke 2% off (a rig's errors)."""
    code = main(["tracking", str(ROOT / "problems" / "paper-st04-unsteady-in-range.toml"), "--pitch-lag", "0.004",
                 "--heave-error", "0.02", "--pitch-error", "0.02", "--out", str(tmp_path), "--quiet"])  # fmt: skip
    err = capsys.readouterr().err
    assert code == 0, err
    table = pd.read_csv(tmp_path / "paper-st04-unsteady-in-range" / "tracking.csv")
    assert len(table) == 15 and (table.ct_optimum > table.ct_baseline).all()
    assert table.gain.iloc[0] == pytest.approx(0.0368, abs=5e-4)  # the README's +3.7%
    assert table.gain.min() > 0.03
