"""Setpoints for a motion controller and the Fourier series of the optimum."""

from __future__ import annotations

import json
import math
import re
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import foilopt
from foilopt.cli import main
from foilopt.model.evaluate import reference_of
from foilopt.model.fourier import FourierSeries
from foilopt.model.motion import evaluate_motion
from foilopt.ocp.setpoints import one_cycle

PROBLEM = foilopt.Problem().replace(intervals=60, mass=2.0, inertia=0.01)


@pytest.fixture(scope="module")
def sol():
    s = foilopt.optimize(PROBLEM, heave_accel_ratio=0.9, mesh_check=False, rescore=False)
    assert s.has_numbers
    return s


def test_setpoints_rescored_give_the_reported_ct(sol):
    sp = sol.setpoints(rate=1000.0, cycles=1)
    tb = sp.table
    m = evaluate_motion(PROBLEM, tb.t, tb.h, tb.theta, "quasi-steady")
    assert m.ct == pytest.approx(sol.ct, rel=1e-4)


def test_setpoints_are_exactly_periodic_from_zero(sol):
    sp = sol.setpoints(rate=700.0, cycles=3)
    n, tb = sp.samples_per_cycle, sp.table
    period = reference_of(PROBLEM).period
    assert len(tb) == 3 * n and tb.t.iloc[0] == 0.0
    assert n == round(700.0 * period) and sp.rate == pytest.approx(n / period)
    # the next sample after the table would be t = 3 T: the last is not the next cycle's first
    assert tb.t.iloc[-1] + 1 / sp.rate == pytest.approx(3 * period, rel=1e-12)
    cycle = tb.drop(columns="t").to_numpy()
    np.testing.assert_array_equal(cycle[:n], cycle[n : 2 * n])
    np.testing.assert_array_equal(cycle[:n], cycle[2 * n :])
    assert list(tb.columns) == ["t", "h", "hdot", "hddot", "theta", "thetadot", "thetaddot", "heave_force",
                                "pitch_torque"]  # fmt: skip


def test_samples_at_interval_starts_are_the_nlp_states(sol):
    """N samples per cycle fall on the mesh's interval starts: the NLP's own start states."""
    _, st = one_cycle(sol, sol.intervals)
    res = sol.nlp_result
    from foilopt.ocp.nlp import CycleNLP

    nlp = CycleNLP(sol.problem, intervals=sol.intervals)
    s0, s1, s2 = nlp.scales["heave"]
    np.testing.assert_allclose(st["h"], res.w[nlp.x_index[0]] * s0, rtol=0, atol=1e-12 * s0)
    np.testing.assert_allclose(st["hdot"], res.w[nlp.x_index[1]] * s1, rtol=0, atol=1e-12 * s1)
    np.testing.assert_allclose(st["hddot"], res.w[nlp.u_index[0]] * s2, rtol=0, atol=1e-12 * s2)


def test_fourier_series_recovers_a_known_series_and_its_derivatives():
    period = 0.8
    t = np.arange(256) / 256 * period
    w = 2 * np.pi / period
    x = 0.3 + 0.5 * np.cos(w * t) - 0.2 * np.sin(3 * w * t)
    s = FourierSeries.fit(x, period, 4)
    np.testing.assert_allclose(s.cos, [0.5, 0, 0, 0], atol=1e-14)
    np.testing.assert_allclose(s.sin, [0, 0, -0.2, 0], atol=1e-14)
    tt = np.linspace(0, period, 37)
    np.testing.assert_allclose(s(tt, 2), -0.5 * w**2 * np.cos(w * tt) + 0.2 * 9 * w**2 * np.sin(3 * w * tt), atol=1e-11)


def test_truncation_of_the_optimum(sol):
    """The prescribed pitch is one harmonic of amplitude theta0; the heave needs many, and the
    truncated motion's CT approaches the optimum's as harmonics are added."""
    one, many = sol.fourier(1), sol.fourier(20)
    theta0 = reference_of(PROBLEM).theta0
    assert math.hypot(one.pitch.cos[0], one.pitch.sin[0]) == pytest.approx(theta0, rel=1e-9)
    assert np.max(np.abs(many.pitch.cos[1:])) < 1e-12 * theta0
    assert abs(many.ct_change) < abs(one.ct_change)
    assert abs(many.ct_change) < 1e-4
    # a series cannot follow an acceleration that jumps: its peak overshoots the limit (Gibbs)
    assert many.excess["heave_accel"] > 0.01
    # every limit's quantity is reported, the actuators' among them (their peaks near the optimum's)
    assert many.peaks["heave_force"] == pytest.approx(sol.actuators["peak_heave_force"], rel=0.1)
    assert set(many.peaks) >= {"heave_jerk", "pitch_amplitude", "pitch_torque", "heave_power", "alpha"}


def test_export_cli(tmp_path):
    f = tmp_path / "ex.toml"
    f.write_text('name = "ex"\n[limits]\nheave_accel_ratio = 0.9\n[solver]\nintervals = 40\n[panel]\nrescore = false\n')
    code = main(["export", str(f), "--out", str(tmp_path), "--quiet", "--cycles", "2", "--harmonics", "3"])
    assert code == 1  # exported, and the optimum said unverified: not re-scored
    folder = tmp_path / "ex"
    meta = json.loads((folder / "setpoints.meta.json").read_text())
    tb = pd.read_csv(folder / "setpoints.csv")
    assert len(tb) == 2 * meta["samples_per_cycle"] and meta["units"]["heave_force"] == "N"
    assert set(meta["units"]) == set(tb.columns) and meta["fourier"]["harmonics"] == 3
    assert pd.read_csv(folder / "fourier.csv").shape[0] == 4
    # the sidecar says what the rig should know besides the numbers: no panel verdict here (rescore off, and
    # the notes say so), and the cycle's effective angle, which the setpoints themselves give again
    assert meta["confirmed"] is None and meta["ct_panel"] is None and any("panel" in n for n in meta["notes"])
    assert meta["verified"] is False and meta["status"] == "unverified"
    # ... that the first sample is in motion, and that, without a jerk limit, the acceleration steps
    assert "in motion" in meta["start"] and tb.hdot.iloc[0] != 0
    step = meta["acceleration_steps"]["hddot"]
    assert step["largest_step"] > 0.05 * step["peak"] and step["peak"] == pytest.approx(tb.hddot.abs().max())
    # ... the limits it meets in SI (0.9 of the harmonic motion's peak here), what its gain is over, and the
    # conventions a controller needs
    ref = reference_of(foilopt.Problem.from_toml(f))
    assert (
        meta["limits_si"]["heave_accel"] == pytest.approx(0.9 * ref.heave_accel)
        and meta["limit_units"]["heave_accel"] == "m/s^2"
    )
    # the baseline named is the one scored: evaluated afresh at its beta (as shown, 4 digits), its CT
    beta = float(re.fullmatch(r"modified\(([0-9.]+)\)", meta["baseline"]).group(1))
    fresh = foilopt.evaluate(foilopt.Problem.from_toml(f), "modified", beta).ct
    assert meta["baseline_ct"] == pytest.approx(fresh, rel=1e-3)
    assert meta["gain"] == pytest.approx(meta["ct"] / fresh - 1, abs=2e-3)
    # and its efficiency beside its thrust (a cold user found only the gain in CT): the baseline's afresh
    base = foilopt.evaluate(foilopt.Problem.from_toml(f), "modified", beta)
    assert meta["baseline_efficiency"] == pytest.approx(base.efficiency, rel=1e-3) and 0 < meta["efficiency"] < 1
    assert meta["efficiency_panel"] is None  # not re-scored here
    assert "+y up" in meta["conventions"]["h"] and "nose-up" in meta["conventions"]["theta"]
    assert meta["cycle"].startswith("the NLP optimum (not a panel-corrected cycle")
    arm = (0.75 - 1 / 3) * 0.1
    alpha_eff = np.arctan2(0.4 * np.sin(tb.theta) - tb.hdot * np.cos(tb.theta) + arm * tb.thetadot,
                           0.4 * np.cos(tb.theta) + tb.hdot * np.sin(tb.theta))  # fmt: skip
    assert meta["max_alpha_eff_deg"] == pytest.approx(np.degrees(np.abs(alpha_eff).max()), abs=0.05)
    assert main(["export", str(f), "--out", str(tmp_path), "--rate", "0"]) == 2
    code = main(["export", str(f), "--out", str(tmp_path / "j"), "--quiet", "--format", "json"])
    data = json.loads((tmp_path / "j" / "ex" / "setpoints.json").read_text())
    assert code == 1 and len(data["data"]["t"]) == data["samples_per_cycle"]


def test_an_export_says_what_makes_the_rate_asked_for_exact(tmp_path, capsys):
    """At 1 kHz paper-st04's 0.9375 s cycle takes 938 samples at 1000.53 Hz; played at exactly
    1 kHz they take 0.938 s (a tank user's controller runs at its own rate). The line gives the St
    and the speed of that cycle; either re-export plays at exactly 1 kHz."""
    f = tmp_path / "ex.toml"
    f.write_text('name = "ex"\n[limits]\nheave_accel_ratio = 0.9\n[solver]\nintervals = 40\n[panel]\nrescore = false\n')
    assert main(["export", str(f), "--out", str(tmp_path)]) == 1  # unverified: not re-scored
    line = next(x for x in capsys.readouterr().err.splitlines() if "played at exactly" in x)
    assert "played at exactly 1000 Hz these 938 samples a cycle take 0.938 s, not T = 0.9375 s (+5.3e-04)" in line
    st, speed = (
        float(x) for x in re.search(r"the St of that cycle is ([0-9.]+);.*speed = ([0-9.]+) m/s", line).groups()
    )
    for key, value in (("motion.strouhal", st), ("flow.speed", speed)):
        assert main(["export", str(f), "--out", str(tmp_path / key), "--set", f"{key}={value!r}"]) == 1
        meta = json.loads((tmp_path / key / "ex" / "setpoints.meta.json").read_text())
        assert meta["samples_per_cycle"] == 938 and meta["rate"] == pytest.approx(1000.0, rel=1e-8), key
        assert "played at exactly" not in capsys.readouterr().err
    # a rate raised to the fewest samples is another design, not a rounding: said as raised, no St offered
    assert main(["export", str(f), "--out", str(tmp_path / "low"), "--rate", "5"]) == 1
    err = capsys.readouterr().err
    assert "the rate is raised to" in err and "played at exactly" not in err, err
    # ...and not the controller's rate: exit 1 even for a cycle that is optimal (a controls user's --rate
    # 2 exited 0), the reason on the one line that --quiet leaves
    verified = Path(__file__).parents[1] / "problems" / "paper-st02.toml"  # optimal: T = 1.875 s
    assert main(["export", str(verified), "--out", str(tmp_path / "v"), "--rate", "5", "--quiet"]) == 0  # 9.4 a cycle
    assert main(["export", str(verified), "--out", str(tmp_path / "v"), "--rate", "2", "--quiet"]) == 1
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line == f"{verified}: the rate is raised to 4.26667 Hz from 2; exported to {tmp_path / 'v' / 'paper-st02'}/"


def test_an_export_in_the_other_format_replaces_the_earlier_one_and_says_so(tmp_path, capsys):
    """One export, one set: a JSON export where a CSV one was removes its files (and the series
    that export had), and names them."""
    f = tmp_path / "ex.toml"
    f.write_text('name = "ex"\n[limits]\nheave_accel_ratio = 0.9\n[solver]\nintervals = 40\n[panel]\nrescore = false\n')
    assert main(["export", str(f), "--out", str(tmp_path), "--quiet", "--harmonics", "3"]) == 1  # unverified
    folder = tmp_path / "ex"
    assert {p.name for p in folder.iterdir() if p.is_file()} == {"setpoints.csv", "setpoints.meta.json", "fourier.csv"}
    capsys.readouterr()
    assert main(["export", str(f), "--out", str(tmp_path), "--format", "json"]) == 1
    assert {p.name for p in folder.iterdir() if p.is_file()} == {"setpoints.json"}
    err = capsys.readouterr().err
    assert "removed an earlier export's fourier.csv, setpoints.csv, setpoints.meta.json" in err, err
    assert main(["export", str(f), "--out", str(tmp_path), "--format", "json"]) == 1
    assert "removed" not in capsys.readouterr().err  # nothing of another set to remove


def test_evaluate_a_motion_against_the_optimum(tmp_path):
    """The exported setpoints, evaluated as a measured motion, score as the optimum does."""
    f = tmp_path / "m.toml"
    f.write_text('name = "m"\n[limits]\nheave_accel_ratio = 0.9\n[solver]\nintervals = 40\n[panel]\nrescore = false\n')
    assert main(["export", str(f), "--out", str(tmp_path), "--quiet"]) == 1  # unverified: not re-scored
    sp = pd.read_csv(tmp_path / "m" / "setpoints.csv")
    sp[["t", "h", "theta"]].to_csv(tmp_path / "motion.csv", index=False)
    code = main(["evaluate", str(f), "--motion", str(tmp_path / "motion.csv"), "--optimum", "--model", "quasi-steady",
                 "--out", str(tmp_path), "--quiet"])  # fmt: skip
    assert code == 1  # the optimum is unverified: not re-scored
    table = pd.read_csv(tmp_path / "m" / "evaluate.csv")
    assert len(table) == 3 and table.motion.iloc[1].startswith("optimum")
    assert table.ct.iloc[0] == pytest.approx(table.ct.iloc[1], rel=1e-4)
    # the row is the solve's own baseline (its wiring: one path scores both), below the optimum
    sol = foilopt.optimize(foilopt.Problem.from_toml(f), mesh_check=False)
    assert table.motion.iloc[2] == f"baseline modified({sol.baseline_beta:.4g})"
    assert table.ct.iloc[2] == pytest.approx(sol.baseline_ct, rel=1e-9)
    assert table.ct.iloc[1] > table.ct.iloc[2]
    assert (tmp_path / "m" / "evaluate.png").stat().st_size > 10_000


def test_evaluate_exits_1_where_the_optimum_is_not_optimal(tmp_path, capsys):
    """The quasi-steady optimum of the paper case, re-scored by the panel method, is unconfirmed:
    the table still has it, but the exit status is 1, and evaluate.json says why (exit 0 only when
    every result is optimal; a cold user found 0)."""
    f = tmp_path / "m.toml"
    f.write_text('name = "m"\n[limits]\nheave_accel_ratio = 0.9\n[solver]\nintervals = 30\n')
    code = main(["evaluate", str(f), "--optimum", "--model", "quasi-steady", "--out", str(tmp_path), "--quiet"])
    meta = json.loads((tmp_path / "m" / "evaluate.json").read_text())
    assert code == 1 and meta["optimum_status"] == "unconfirmed" and meta["optimum_message"]
    err = capsys.readouterr().err.strip().splitlines()
    # the harmonic motion scored beside it has h0 omega^2, above the limit 0.9 h0 omega^2
    assert len(err) == 2 and "harmonic: warning: breaks [limits] heave_accel_ratio = 0.9 (" in err[0], err
    assert err[0].endswith(", 11.1% above") and "the optimum is unconfirmed: " in err[1], err
    table = pd.read_csv(tmp_path / "m" / "evaluate.csv")
    assert table.motion.iloc[1] == "optimum [unconfirmed]" and table.motion.iloc[2].startswith("baseline modified(")
    assert list(meta["units"]) == list(table.columns) and meta["units"]["peak_heave_accel"] == "m/s^2"


def test_a_motion_and_a_profile_together_are_bad_input(tmp_path, capsys):
    f = tmp_path / "m.toml"
    f.write_text('name = "m"\n')
    pd.DataFrame({"t": [0.0, 0.2, 0.4, 0.6], "h": [0.0, 0.01, 0.0, -0.01], "theta": [0.0] * 4}).to_csv(
        tmp_path / "m.csv", index=False
    )
    for flag in (["--profile", "square"], ["--beta", "0.5"]):
        args = ["evaluate", str(f), "--motion", str(tmp_path / "m.csv"), *flag, "--out", str(tmp_path), "--quiet"]
        assert main(args) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and f"and {flag[0]}: expected one of a motion file and a profile" in err[0], err
    assert not (tmp_path / "m").exists()


def test_a_motion_with_theta_in_degrees_is_bad_input(tmp_path, capsys):
    """theta is in radians: a pitch of 90 deg or more (degrees typed as radians) is one line, exit 2."""
    f = tmp_path / "m.toml"
    f.write_text('name = "m"\n')
    t = np.linspace(0.0, 0.9, 10)  # s, within the period 0.9375 s
    pd.DataFrame({"t": t, "h": 0.01 * np.sin(t), "theta": 30.0 * np.sin(2 * np.pi * t)}).to_csv(
        tmp_path / "deg.csv", index=False
    )
    assert main(["evaluate", str(f), "--motion", str(tmp_path / "deg.csv"), "--out", str(tmp_path), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "max |theta| = " in err[0] and "degrees typed as radians?" in err[0], err
    assert not (tmp_path / "m" / "evaluate.csv").exists()


ROOT = Path(__file__).parents[1]


def _cycle(n: int = 50):
    """paper-st04's period T = 0.9375 s sampled n times, a harmonic heave (m) and pitch (rad)."""
    period = 0.9375
    t = np.linspace(0.0, period, n, endpoint=False)
    return t, 0.075 * np.sin(2 * np.pi * t / period), 0.3 * np.cos(2 * np.pi * t / period)


def test_a_measured_motion_that_may_not_be_meant_is_noted_not_refused():
    """A drifting log, a dropout of a fifth of the cycle, a heave in chords: each scores (it can be a
    real motion) with a note saying what looks wrong; a clean cycle has none."""
    from foilopt.model.motion import suspicious_motion

    p = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04.toml")
    t, h, theta = _cycle()
    assert suspicious_motion(p, t, h, theta) == []
    drift = suspicious_motion(p, t, h + 0.1 * t, theta)
    assert len(drift) == 1 and drift[0].startswith("h at the last sample differs from the first by 0.08")
    cut = suspicious_motion(p, t[:40], h[:40], theta[:40])  # samples 40-49 of 50 lost: a gap of 11/50 of T
    assert len(cut) == 1 and "22% of the period" in cut[0], cut
    chords = suspicious_motion(p, t, h / 0.1, theta)  # h/c where h was meant: 10 times h0 = 0.075 m
    assert chords == ["h's amplitude (half its stroke) = 0.7485 m, 9.98 times the problem's heave amplitude h0 = "
                      "0.075 m: h given in chords, not metres?"]  # fmt: skip
    assert suspicious_motion(p, t, h + 0.5, theta) == []  # a log about another origin: the same motion
    with pytest.warns(UserWarning, match="evaluate_motion: h at the last sample differs") as caught:
        m = foilopt.evaluate_motion(p, t, h + 0.1 * t, theta, "quasi-steady")
    assert drift[0] in m.notes and np.isfinite(m.ct) and any(drift[0] in str(w.message) for w in caught)  # said too


def test_a_cycle_of_another_period_is_refused_where_a_dropout_is_scored():
    """A cold user's rig cycle of 0.95 T placed on the problem's T scored CT 0.787 (0.851 at its
    own St) with a peak heave acceleration of 48.9 m/s^2 (3.7 really): the periodic spline brakes
    the motion across the missing 0.05 T. Periods 0.99 to 0.8 T are refused with the motion's own;
    a dropout of a real cycle (a harmonic's; random samples of a modified profile's and of the
    square profile's, whose rate jumps) is not."""
    p = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04.toml")
    period, rng = 0.9375, np.random.default_rng(3)
    for share in (0.99, 0.95, 0.9, 0.8):
        t = np.linspace(0.0, share * period, 200, endpoint=False)
        phase = 2 * np.pi * t / (share * period)
        own = f"{share * period:.4g}".rstrip("0")  # the message's estimate: the span plus a step
        with pytest.raises(ValueError, match=rf"times the acceleration of h anywhere else: not one cycle of the "
                                             rf"problem's period \(a cycle of about {own}\d* s\?"):  # fmt: skip
            foilopt.evaluate_motion(p, t, 0.075 * np.sin(phase), 0.3 * np.cos(phase), "quasi-steady")
    t, h, theta = _cycle(400)
    for lost in ((t > 0.3) & (t < 0.5), t > 0.75):  # a fifth of the cycle lost inside it, and at its end
        keep = ~lost
        m = foilopt.evaluate_motion(p, t[keep], h[keep], theta[keep], "quasi-steady")
        whole = foilopt.evaluate_motion(p, t, h, theta, "quasi-steady")
        assert m.ct == pytest.approx(whole.ct, rel=2e-3)  # the spline bridges a harmonic's dropout well
    for tr in (foilopt.evaluate(p, "modified", 0.3).trajectory, foilopt.evaluate(p, "square").trajectory):
        for _ in range(20):  # random samples, 20 to 300 of them: gaps everywhere, none bridged by braking
            idx = np.sort(rng.choice(len(tr), int(rng.integers(20, 300)), replace=False))
            foilopt.evaluate_motion(p, tr.t.to_numpy()[idx], tr.h.to_numpy()[idx], tr.theta.to_numpy()[idx],
                                    "quasi-steady")  # fmt: skip


def test_a_motion_at_angles_no_model_holds_is_said():
    """The cold user's pitch of the wrong sign scored CT 2.23 at 89 deg of alpha, three times the
    right motion's, without a word: a warning (and a note) name the conventions."""
    p = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04.toml")
    t, h, theta = _cycle(200)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the right motion: no warning
        right = foilopt.evaluate_motion(p, t, h, theta, "quasi-steady")
    with pytest.warns(UserWarning, match=r"max \|alpha\| = \d+(\.\d)? deg, beyond 45 deg: .* theta or h of the "
                                         r"other sign \(theta nose-up positive"):  # fmt: skip
        flipped = foilopt.evaluate_motion(p, t, h, -theta, "quasi-steady")
    assert right.max_alpha_deg < 45 < flipped.max_alpha_deg
    assert any("theta or h of the other sign" in n for n in flipped.notes)


def test_a_motion_that_is_not_one_cycle_in_metres_is_refused():
    """Half a cycle, another period's cycle (St 0.6's 0.625 s for St 0.4's 0.9375 s) and a heave in
    millimetres cannot be what was meant: one line each, nothing scored (a cold user found them
    scored with exit 0)."""
    p = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04.toml")
    t, h, theta = _cycle()
    with pytest.raises(ValueError, match=r"a gap of 0.4875 s, 52% of the problem's period T = 0.9375 s: expected "
                                         r"one whole cycle"):  # fmt: skip
        foilopt.evaluate_motion(p, t[:25], h[:25], theta[:25], "quasi-steady")
    short = t * 0.625 / 0.9375  # one whole cycle of period 0.625 s: the wrap leaves 0.3125 s + a step out
    with pytest.raises(ValueError, match=r"a gap of 0.325 s, 35% of the problem's period"):
        foilopt.evaluate_motion(p, short, h, theta, "quasi-steady")
    # St = 2 f h0 / U of the motion's own amplitude: 0.4 x 998 for h in mm; the schema's bound is 2
    with pytest.raises(ValueError, match=r"h's amplitude \(half its stroke\) = 74.85 m, 998 times .* Strouhal number "
                                         r"2 f h0 / U = 399, beyond the 2 .* \(given in millimetres\?\)"):  # fmt: skip
        foilopt.evaluate_motion(p, t, h * 1000, theta, "quasi-steady")
    assert foilopt.evaluate_motion(p, t, h + 0.5, theta, "quasi-steady").ct > 0  # metres about another origin
    assert foilopt.evaluate_motion(p, t[:40], h[:40], theta[:40], "quasi-steady").ct > 0  # 22%: noted, scored


def test_one_cycle_of_a_rig_clocks_period_is_named_as_such():
    """938 samples at exactly 1 kHz of a 0.938 s harmonic cycle, scored on paper-st04's T = 0.9375 s
    (a tank user played an export at the controller's rate): the spline closes it with a jump, and
    the warning names the cycle's own period and the St that gives it (St 0.4 x 0.9375 / 0.938).
    A noisy log of a T-periodic cycle at 500 Hz, whose last step is 0.75 of the others too, is
    warned of as noise, not as another clock."""
    p = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04.toml")
    exact = foilopt.evaluate(p, "harmonic")
    t = np.arange(938) / 1000.0
    h, theta = (np.interp(t * 0.9375 / 0.938, exact.trajectory.t, exact.trajectory[c], period=0.9375)
                for c in ("h", "theta"))  # fmt: skip
    with pytest.warns(UserWarning) as said:
        foilopt.evaluate_motion(p, t, h, theta, "quasi-steady")
    hint = (
        "the samples may be a whole cycle of 0.938 s, not the problem's T = 0.9375 s, closed by the spline with a "
        "jump: they are 0.001 s apart, and the last is 0.0005 s before the first one period on (a rig's clock? its "
        f"St is {0.4 * 0.9375 / 0.938:.6g}"
    )
    assert sum(hint in str(w.message) for w in said) == 1, [str(w.message) for w in said]  # once, for both channels
    rng = np.random.default_rng(7)
    t = np.arange(0.0, 0.9375, 1 / 500)
    h, theta = (np.interp(t, exact.trajectory.t, exact.trajectory[c], period=0.9375) for c in ("h", "theta"))
    with pytest.warns(UserWarning, match="noise in the samples") as said:
        foilopt.evaluate_motion(p, t, h + 2e-5 * rng.standard_normal(t.size), theta, "quasi-steady")
    assert not any("whole cycle of" in str(w.message) for w in said)


def test_evaluate_warns_on_such_a_motion_and_keeps_the_warning(tmp_path, capsys):
    f = tmp_path / "m.toml"
    f.write_text('name = "m"\n')
    t, h, theta = _cycle()
    pd.DataFrame({"t": t, "h": h + 0.1 * t, "theta": theta}).to_csv(tmp_path / "drift.csv", index=False)
    args = ["evaluate", str(f), "--motion", str(tmp_path / "drift.csv"), "--out", str(tmp_path), "--quiet"]
    assert main([*args, "--model", "quasi-steady"]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 4 and "drift.csv: warning: h at the last sample differs" in err[0], err
    assert "drift.csv: warning: h's spline acceleration peaks at " in err[1], err  # the spline joins the ends
    assert "drift.csv: warning: max |alpha| = 103 deg, beyond 45 deg" in err[2], err  # ... steeply
    assert "drift.csv: warning: breaks [motion] alpha_max_deg = 15 deg: its peak is " in err[3], err  # a real excess
    meta = json.loads((tmp_path / "m" / "evaluate.json").read_text())
    assert meta["warnings"] == [line.split("warning: ")[1] for line in err[:3]]
    assert [(r["limit"], r["within"]) for r in meta["limits"]] == [("alpha", False)]


def test_a_setpoint_table_too_long_to_write_is_refused_before_any_work(tmp_path, capsys, monkeypatch):
    """1 GHz (Hz typed for something else) ran 80 s, then a MemoryError; now one line, at once."""
    import foilopt.ocp.solve
    from foilopt.ocp.setpoints import MAX_ROWS, samples_per_cycle

    def no_solve(*args, **kwargs):
        raise AssertionError("export solved before refusing the rate")

    p = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04.toml")  # T = 0.9375 s
    assert samples_per_cycle(p, 1000.0, 1) == 938 and samples_per_cycle(p, 1.0, 1) == 8  # at least 8
    assert samples_per_cycle(p, MAX_ROWS / 0.9375 / 2, 2) * 2 <= MAX_ROWS
    with pytest.raises(ValueError, match=r"rate = 1e\+09 Hz over 1 cycle\(s\) of 0.9375 s is 937500000 samples"):
        samples_per_cycle(p, 1e9, 1)
    f = tmp_path / "ex.toml"
    f.write_text('name = "ex"\n[limits]\nheave_accel_ratio = 0.9\n[solver]\nintervals = 40\n')
    monkeypatch.setattr(foilopt.ocp.solve, "optimize", no_solve)
    code = main(["export", str(f), "--out", str(tmp_path), "--rate", "9e6", "--cycles", "10000"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "expected at most 10000000" in err[0], err
    assert not (tmp_path / "ex").exists() or not any((tmp_path / "ex").glob("setpoints*"))


def test_the_limit_check_of_the_harmonic_motion_gives_its_known_peaks():
    """h = h0 sin(omega t), theta = theta0 sin(omega t + phase): max |hdot| = h0 omega, max |hddot| =
    h0 omega^2, max |dhddot/dt| = h0 omega^3, max |theta| = theta0; each limit set at half its peak
    (the acceleration at 0.9 of it) is broken by that ratio, the angle of attack is met; the same
    from the motion's samples, and a square profile's acceleration and jerk are unbounded."""
    from foilopt.model.evaluate import motion_of
    from foilopt.model.limit_check import broken_limits, limit_check

    base = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04.toml")
    ref = reference_of(base)
    omega, h0 = 2 * np.pi / ref.period, base.motion.heave_amplitude * base.foil.chord
    p = base.replace(heave_rate=0.5 * h0 * omega, heave_jerk=0.5 * h0 * omega**3,
                     pitch_amplitude_deg=0.5 * math.degrees(ref.theta0))  # fmt: skip
    want = {"alpha": 1.0, "heave_accel": 1 / 0.9, "heave_rate": 2.0, "heave_jerk": 2.0, "pitch_amplitude": 2.0}
    exact = limit_check(p, foilopt.evaluate(p, "harmonic"), motion_of(p, "harmonic"))
    assert {r["limit"]: r["ratio"] for r in exact} == pytest.approx(want, rel=1e-5)
    assert [r["limit"] for r in exact if r["within"]] == ["alpha"]
    t = np.linspace(0.0, ref.period, 400, endpoint=False)
    tr = foilopt.evaluate(p, "harmonic").trajectory
    h, theta = (np.interp(t, tr.t, tr[k], period=ref.period) for k in ("h", "theta"))
    sampled = limit_check(p, foilopt.evaluate_motion(p, t, h, theta, "quasi-steady"))
    assert {r["limit"]: r["ratio"] for r in sampled} == pytest.approx(want, rel=2e-3)
    lines = broken_limits(limit_check(p, foilopt.evaluate(p, "square"), motion_of(p, "square")))
    assert "breaks [limits] heave_accel_ratio = 0.9 (3.032 m/s^2): its peak is unbounded" in lines
    jerk = [line for line in lines if line.startswith("breaks [limits] heave_jerk = ")]
    assert len(jerk) == 1 and jerk[0].endswith("its peak is unbounded"), lines
    loose = p.replace(heave_rate=2 * h0 * omega, heave_jerk=2 * h0 * omega**3, heave_accel_ratio=1.5,
                      pitch_amplitude_deg=2 * math.degrees(ref.theta0))  # fmt: skip
    assert all(
        r["within"] for r in limit_check(loose, foilopt.evaluate(loose, "harmonic"), motion_of(loose, "harmonic"))
    )


def test_evaluate_says_which_limits_a_profile_breaks(tmp_path, capsys):
    f = tmp_path / "m.toml"
    f.write_text('name = "m"\n[limits]\nheave_accel_ratio = 0.9\n')
    assert main(["evaluate", str(f), "--profile", "square", "--model", "quasi-steady", "--out", str(tmp_path),
                 "--quiet"]) == 0  # fmt: skip
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["square: warning: breaks [limits] heave_accel_ratio = 0.9 (3.032 m/s^2): its peak is unbounded"], err
    meta = json.loads((tmp_path / "m" / "evaluate.json").read_text())
    accel = [r for r in meta["limits"] if r["limit"] == "heave_accel"][0]
    assert accel["within"] is False and accel["peak"] is None and accel["unit"] == "m/s^2"  # JSON null: unbounded


def test_the_limit_check_of_a_sampled_motion_judges_its_splines_and_the_problem_s_own_loads():
    """A cycle at its alpha limit, sampled 50 times, is not called a break for its spline's 2e-5; its
    loads are those of the problem's own model (the unsteady one here), as with the profile's exact
    path; a free-mode amplitude names [motion] heave_amplitude in chords, with h0 in metres."""
    from foilopt.model.evaluate import motion_of
    from foilopt.model.limit_check import broken_limits, limit_check

    p = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04-unsteady.toml")
    exact = foilopt.evaluate(p, "harmonic")
    limit = 0.95 * exact.trajectory.heave_force.abs().max()
    p = p.replace(heave_force=float(limit))
    ref = reference_of(p)
    t = np.linspace(0.0, ref.period, 50, endpoint=False)
    h, theta = (np.interp(t, exact.trajectory.t, exact.trajectory[k], period=ref.period) for k in ("h", "theta"))
    sampled = {r["limit"]: r for r in limit_check(p, foilopt.evaluate_motion(p, t, h, theta))}
    profile = {r["limit"]: r for r in limit_check(p, foilopt.evaluate(p, "harmonic"), motion_of(p, "harmonic"))}
    assert sampled["alpha"]["within"] and 1 < sampled["alpha"]["ratio"] < 1 + 1e-3  # the spline's overshoot
    assert sampled["heave_force"]["ratio"] == pytest.approx(profile["heave_force"]["ratio"], rel=2e-3)
    assert not sampled["heave_force"]["within"] and sampled["heave_force"]["ratio"] == pytest.approx(1 / 0.95, rel=2e-3)
    lines = broken_limits(list(sampled.values()))  # the harmonic heave breaks heave_accel_ratio = 0.9 too
    force = [line for line in lines if "heave_force" in line]
    assert len(lines) == 2 and force[0].startswith(f"breaks [limits] heave_force = {limit:.4g} N: its peak is ")
    assert "spline" not in force[0] and "spline" in lines[0]  # a spline's overshoot is the accelerations' question
    free = foilopt.Problem.from_dict({"motion": {"kinematics": "free"},
                                      "limits": {"heave_accel_ratio": 1.0, "pitch_accel_ratio": 1.0}})  # fmt: skip
    rows = {r["limit"]: r for r in limit_check(free, foilopt.evaluate_motion(free, t, h, theta))}
    assert rows["heave_amplitude"]["key"] == "[motion] heave_amplitude"
    assert rows["heave_amplitude"]["given"] == "0.75 (h0 = 0.075 m, max |h| in free mode)"


def test_a_series_that_breaks_a_limit_exits_1_even_from_an_optimal_cycle(sol, tmp_path, monkeypatch, capsys):
    """--harmonics M writes a motion a rig may run: where it breaks a limit (20 harmonics overshoot
    the heave acceleration's steps, Gibbs) the export is not a clean one. An optimal cycle stands
    in for a verified solve (the solve itself is tested elsewhere): exported with exit 0 alone,
    exit 1 with the series, and the one line says which limit it breaks."""
    import dataclasses

    import foilopt.ocp.solve as solve_module

    optimal = dataclasses.replace(sol, status="optimal", message="")
    monkeypatch.setattr(solve_module, "optimize", lambda problem: optimal)
    f = tmp_path / "ex.toml"
    f.write_text('name = "ex"\n[solver]\nintervals = 60\n[foil]\nmass = 2.0\ninertia = 0.01\n')
    assert main(["export", str(f), "--out", str(tmp_path), "--quiet"]) == 0
    assert main(["export", str(f), "--out", str(tmp_path), "--quiet", "--harmonics", "1"]) == 1
    assert main(["export", str(f), "--out", str(tmp_path), "--quiet", "--harmonics", "20"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and "the 20-harmonic series breaks heave_accel by +" in err[-1], err
    coefficients = pd.read_csv(tmp_path / "ex" / "fourier.csv")
    assert list(coefficients.columns[:2]) == ["harmonic", "frequency [Hz]"]
    assert coefficients["frequency [Hz]"].iloc[1] == pytest.approx(1 / reference_of(PROBLEM).period)
    meta = json.loads((tmp_path / "ex" / "setpoints.meta.json").read_text())
    assert "cos(2 pi f_m t)" in meta["fourier"]["series"]


def test_a_least_squares_fit_of_harmonics_recovers_a_known_series_from_any_samples():
    rng = np.random.default_rng(5)
    period = 0.9375
    t = np.sort(rng.uniform(0.0, period, 60))  # random times, not a uniform grid: no FFT
    w = 2 * np.pi / period
    x = 0.01 + 0.3 * np.cos(w * t) - 0.2 * np.sin(3 * w * t)
    fit = FourierSeries.fit_samples(t, x, period, 4)
    np.testing.assert_allclose([fit.mean, *fit.cos, *fit.sin], [0.01, 0.3, 0, 0, 0, 0, 0, -0.2, 0], atol=1e-12)
    with pytest.raises(ValueError, match=r"harmonics = 30: expected 1 to 29 for 60 samples"):
        FourierSeries.fit_samples(t, x, period, 30)


def test_a_noisy_log_is_said_and_smoothing_scores_the_motion_under_the_noise():
    """A cold experimentalist's harmonic cycle at 500 Hz with 20 um and 0.02 deg of noise scored
    peak accelerations 28 times the motion's and, at 200 um, max |alpha| = 71 deg with a hint at the
    sign conventions: the splines' second derivatives amplify the noise. It is now said, and the
    fit of the first harmonics scores the motion underneath (the harmonic profile's own CT: a known
    value from the exact profile)."""
    p = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04.toml")
    exact = foilopt.evaluate(p, "harmonic")
    period, rng = 0.9375, np.random.default_rng(7)
    t = np.arange(0.0, period, 1 / 500)
    h, theta = (np.interp(t, exact.trajectory.t, exact.trajectory[c], period=period) for c in ("h", "theta"))
    noisy_h, noisy_theta = (
        h + 2e-5 * rng.standard_normal(t.size),
        theta + np.radians(0.02) * rng.standard_normal(t.size),
    )
    with pytest.warns(UserWarning, match=r"h's spline acceleration peaks at .* times that of the samples' first 20 "
                                         r"harmonics: noise in the samples"):  # fmt: skip
        raw = foilopt.evaluate_motion(p, t, noisy_h, noisy_theta, "quasi-steady")
    assert raw.peak_heave_accel > 10 * exact.peak_heave_accel
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # smoothed: nothing to doubt
        smooth = foilopt.evaluate_motion(p, t, noisy_h, noisy_theta, "quasi-steady", harmonics=10)
        clean = foilopt.evaluate_motion(p, t, h, theta, "quasi-steady")  # the clean log: no doubt either
    assert smooth.ct == pytest.approx(exact.ct, rel=1e-3) and smooth.efficiency == pytest.approx(
        exact.efficiency, rel=1e-3
    )
    assert smooth.peak_heave_accel == pytest.approx(exact.peak_heave_accel, rel=2e-2)
    assert clean.ct == pytest.approx(exact.ct, rel=1e-4)
    # the one-harmonic fit of the exact harmonic cycle is that cycle: CT to the grid's accuracy
    one = foilopt.evaluate_motion(p, t, h, theta, "quasi-steady", harmonics=1)
    assert one.ct == pytest.approx(exact.ct, rel=1e-6)
    assert [n for n in one.notes if n.startswith("smoothed:")]


def test_a_smoothed_log_of_another_period_or_with_a_dropout_logged_as_zeros_is_said():
    p = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04.toml")
    exact = foilopt.evaluate(p, "harmonic").trajectory
    period, rng = 0.9375, np.random.default_rng(11)
    t = np.arange(0.0, 0.95 * period, 1 / 500)  # a whole cycle of 0.95 T: noise defeats the splines' bridge check
    h = np.interp(t / 0.95, exact.t, exact.h, period=period) + 2e-5 * rng.standard_normal(t.size)
    theta = np.interp(t / 0.95, exact.t, exact.theta, period=period)
    with pytest.warns(UserWarning, match=r"h: a fit of period 0.89\d* s leaves .* against .* for the problem's T = "
                                         r"0.9375 s: a whole cycle of 0.89\d* s\?"):  # fmt: skip
        foilopt.evaluate_motion(p, t, h, theta, "quasi-steady", harmonics=10)
    t = np.arange(0.0, 0.8 * period, 1 / 500)  # a real cycle with its last fifth lost: not that doubt
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        foilopt.evaluate_motion(p, t, np.interp(t, exact.t, exact.h, period=period),
                                np.interp(t, exact.t, exact.theta, period=period), "quasi-steady", harmonics=10)  # fmt: skip
    assert caught and not any("a fit of period" in str(w.message) for w in caught)  # (the gap is noted)
    t = np.arange(0.0, period, 1 / 500)
    h = np.interp(t, exact.t, exact.h, period=period)
    h[(t > 0.3) & (t < 0.38)] = 0.0  # a dropout logged as zeros
    with pytest.warns(UserWarning, match=r"leave \d+\.\d% of h's amplitude unexplained .* a dropout logged as values"):
        foilopt.evaluate_motion(p, t, h, np.interp(t, exact.t, exact.theta, period=period), "quasi-steady",
                                harmonics=10)  # fmt: skip


def test_evaluate_smooth_on_the_command_line(tmp_path, capsys):
    f = tmp_path / "m.toml"
    f.write_text('name = "m"\n')
    t, h, theta = _cycle(200)
    rng = np.random.default_rng(2)
    pd.DataFrame({"t": t, "h": h + 2e-5 * rng.standard_normal(t.size), "theta": theta}).to_csv(tmp_path / "log.csv",
                                                                                              index=False)  # fmt: skip
    args = [
        "evaluate",
        str(f),
        "--motion",
        str(tmp_path / "log.csv"),
        "--out",
        str(tmp_path),
        "--model",
        "quasi-steady",
    ]
    assert main([*args, "--quiet"]) == 0
    assert "noise in the samples" in capsys.readouterr().err
    assert main([*args, "--quiet", "--smooth", "8"]) == 0
    assert "noise" not in capsys.readouterr().err
    meta = json.loads((tmp_path / "m" / "evaluate.json").read_text())
    assert meta["motion"].endswith("log.csv (first 8 harmonics)")
    assert main([*args, "--smooth", "0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--smooth = 0: expected a number of harmonics >= 1" in err[0], err
    assert main([*args, "--smooth", "150"]) == 2  # more than 200 samples can fit
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "harmonics = 150: expected 1 to 99 for 200 samples" in err[0], err


def test_an_export_without_the_moving_parts_says_its_loads_are_the_fluids(tmp_path, capsys):
    """[foil] mass and inertia default to 0: heave_force is then the fluid's alone (7.9 N where a rig's
    drive also accelerates its carriage); only the sidecar's conventions said so (a cold user)."""
    text = 'name = "ex"\n[limits]\nheave_accel_ratio = 0.9\n[solver]\nintervals = 40\n[panel]\nrescore = false\n'
    for foil, said in (
        ("", True),
        ("[foil]\nmass = 2.0\ninertia = 0.01\n", False),
        ("[foil]\nheave_weight = 15.0\n", False),
    ):  # a weight alone: the drive holds it (a reviewer)
        f = tmp_path / "ex.toml"
        f.write_text(text + foil)
        assert main(["export", str(f), "--out", str(tmp_path)]) == 1  # unverified: not re-scored
        assert ("heave_force and pitch_torque are the fluid's loads alone" in capsys.readouterr().err) is said


@pytest.mark.parametrize(("text", "needle"), [
    ("t;h;theta\n0;0;0\n0.3;0.05;0.2\n0.6;-0.05;-0.2\n0.9;0;0\n", "(separated by ';'? expected commas)"),
    ("t,h,theta\n0,0,0\n300,0.05,0.2\n600,-0.05,-0.2\n936,0,0\n", "t spans 936 s: expected one period of the problem, "
                                                                   "less than T = 0.9375 s (t in milliseconds?)"),
    ("t,h,theta\n0,0,0\n0.3,nan,0.2\n0.6,-0.05,-0.2\n0.9,0,0\n", "h is empty or NaN (a short row, or a sensor's dropout?)"),
])  # fmt: skip
def test_a_motion_file_a_logger_wrote_differently_is_one_line_that_says_how(tmp_path, capsys, text, needle):
    f = tmp_path / "m.toml"
    f.write_text('name = "m"\n')
    (tmp_path / "log.csv").write_text(text)
    assert main(["evaluate", str(f), "--motion", str(tmp_path / "log.csv"), "--out", str(tmp_path), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0], err


def test_a_smoothed_fit_that_swings_across_a_gap_is_refused_and_few_samples_are_not_a_gap():
    """Nothing holds a series inside a gap: a reviewer's 10% dropout fitted by 40 harmonics scored
    CT 31.9 for 0.916 (and 20 harmonics over a 20% gap raised a 'degrees?' error). Fewer harmonics
    follow the cycle; and 5 to 7 random samples of a real cycle were refused as another period."""
    p = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04.toml")
    exact = foilopt.evaluate(p, "harmonic")
    period, rng = 0.9375, np.random.default_rng(13)
    t = np.arange(0.0, 0.9 * period, 1 / 500)
    h = np.interp(t, exact.trajectory.t, exact.trajectory.h, period=period) + 2e-5 * rng.standard_normal(t.size)
    theta = np.interp(t, exact.trajectory.t, exact.trajectory.theta, period=period)
    with pytest.raises(ValueError, match=r"the fit of 40 harmonics swings .* beyond the samples' range of .* across "
                                         r"the samples' gap of 0.09\d* s: fewer harmonics"):  # fmt: skip
        foilopt.evaluate_motion(p, t, h, theta, "quasi-steady", harmonics=40)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # (the gap is noted)
        few = foilopt.evaluate_motion(p, t, h, theta, "quasi-steady", harmonics=3)
    assert few.ct == pytest.approx(exact.ct, rel=2e-3)
    # noise is still said where a fifth of the cycle is lost inside it (the fit is judged at the samples)
    t = np.arange(0.0, period, 1 / 500)
    keep = (t < 0.3) | (t > 0.5)
    h = np.interp(t, exact.trajectory.t, exact.trajectory.h, period=period) + 2e-5 * rng.standard_normal(t.size)
    theta = np.interp(t, exact.trajectory.t, exact.trajectory.theta, period=period)
    with pytest.warns(UserWarning, match=r"h's spline acceleration peaks at .* noise in the samples"):
        foilopt.evaluate_motion(p, t[keep], h[keep], theta[keep], "quasi-steady")
    for n in (4, 5, 6, 12):  # a sparse log misses the crests, not a swing: one harmonic gives the cycle exactly
        s = (np.arange(n) + 0.37) * period / n
        sparse = foilopt.evaluate_motion(p, s, np.interp(s, exact.trajectory.t, exact.trajectory.h, period=period),
                                         np.interp(s, exact.trajectory.t, exact.trajectory.theta, period=period),
                                         "quasi-steady", harmonics=1)  # fmt: skip
        assert sparse.ct == pytest.approx(exact.ct, rel=1e-6), n
    for n in (5, 6, 7):  # too few samples to tell a gap from the sampling: scored
        for _ in range(40):
            s = (np.arange(n) + rng.uniform(0.05, 0.95, n)) * period / n  # one in each n-th: no gap over T/4
            foilopt.evaluate_motion(p, s, np.interp(s, exact.trajectory.t, exact.trajectory.h, period=period),
                                    np.interp(s, exact.trajectory.t, exact.trajectory.theta, period=period),
                                    "quasi-steady")  # fmt: skip


def test_a_smoothed_motions_limit_lines_name_the_series_overshoot():
    p = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04.toml")  # the harmonic motion breaks 0.9 h0 w^2
    tr = foilopt.evaluate(p, "harmonic").trajectory
    smooth = foilopt.evaluate_motion(p, tr.t, tr.h, tr.theta, "quasi-steady", harmonics=3)
    spline = foilopt.evaluate_motion(p, tr.t, tr.h, tr.theta, "quasi-steady")
    (line,) = [b for b in smooth.broken_limits() if "heave_accel" in b]
    assert "(a truncated series' peak: if the motion's acceleration steps" in line
    assert "(a spline's peak:" in next(b for b in spline.broken_limits() if "heave_accel" in b)
    assert smooth.peak_heave_accel == pytest.approx(spline.peak_heave_accel, rel=1e-3)  # the same motion: 1 harmonic


def test_a_rate_too_low_for_a_cycle_is_raised_and_said_in_python_too(sol):
    """A rate in kHz typed as Hz (a cold controls engineer: the CLI said so, Python did not)."""
    with pytest.warns(UserWarning, match=r"setpoints: rate = 1 Hz gives 0.938 samples a cycle of 0.9375 s: raised to "
                                         r"8.53333 Hz, 8 samples a cycle"):  # fmt: skip
        sp = sol.setpoints(rate=1.0)
    assert sp.samples_per_cycle == 8 and sp.rate == pytest.approx(8 / 0.9375)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sol.setpoints(rate=1000.0)  # rounded, not raised: nothing to say


def test_the_sidecar_gives_the_drives_peaks_by_the_model_and_with_the_panel_methods_loads(tmp_path, capsys):
    """A cold controls engineer found the drives' peaks only in summary.json, and the panel method's
    never: the sidecar has both, the model's those of the exported table (a second sampling)."""
    f = tmp_path / "ex.toml"
    f.write_text('name = "ex"\n[foil]\nmass = 2.0\ninertia = 0.01\n[model]\nforces = "unsteady"\n[limits]\n'
                 "heave_accel_ratio = 0.9\n[solver]\nintervals = 40\n")  # fmt: skip
    main(["export", str(f), "--out", str(tmp_path)])
    err = capsys.readouterr().err
    meta = json.loads((tmp_path / "ex" / "setpoints.meta.json").read_text())
    table = pd.read_csv(tmp_path / "ex" / "setpoints.csv")
    # the table samples at 1 kHz a force that steps with the acceleration (constant controls): its
    # peak is a little below the summary's, which takes both sides of each step (0.5% here)
    sampled = table.heave_force.abs().max()
    assert sampled <= meta["actuators"]["peak_heave_force"] * (1 + 1e-9)
    assert meta["actuators"]["peak_heave_force"] == pytest.approx(sampled, rel=1e-2)
    assert meta["actuator_units"]["peak_heave_force"] == "N" and meta["load_peaks_panel_units"]["heave_force"] == "N"
    panel = meta["load_peaks_panel"]
    assert panel["heave_force"] > 0 and abs(panel["heave_force"] / meta["actuators"]["peak_heave_force"] - 1) > 1e-3
    assert f"with the panel method's fluid loads {panel['heave_force']:.4g} N" in err
    f.write_text(f.read_text() + "[panel]\nrescore = false\n")
    main(["export", str(f), "--out", str(tmp_path), "--quiet"])
    assert json.loads((tmp_path / "ex" / "setpoints.meta.json").read_text())["load_peaks_panel"] is None


def test_evaluate_judges_the_load_limits_with_the_panel_methods_loads_too(tmp_path, capsys):
    """The limit check of `evaluate` is by the problem's own model; the drives would see the
    panel method's loads. modified(0.7) on the rig: 11.5 N by the quasi-steady model, 9.21 N with
    the panel method's (a warning only where that peak is over the limit by more than 1%)."""
    from foilopt.ocp.panel_check import PANEL_LOAD_TOL

    rig = str(Path(__file__).resolve().parents[1] / "problems" / "paper-st04-rig.toml")
    peaks = {}
    for limit in (8.5, 9.5):
        out = tmp_path / str(limit)
        args = ["evaluate", rig, "--profile", "modified", "--beta", "0.7", "--model", "panel",
                "--set", f"limits.heave_force={limit}", "--out", str(out), "--quiet"]  # fmt: skip
        assert main(args) == 0
        err = capsys.readouterr().err
        meta = json.loads((out / "paper-st04-rig" / "evaluate.json").read_text())
        peak = peaks[limit] = meta["load_peaks_panel"]["heave_force"]
        model_peak = next(r for r in meta["limits"] if r["limit"] == "heave_force")["peak"]
        assert model_peak > 1.2 * peak  # the quasi-steady model's lateral force is not the panel method's
        warned = "with the panel method's fluid loads it breaks heave_force" in err
        assert warned == (peak > (1 + PANEL_LOAD_TOL) * limit), err
    assert peaks[8.5] == pytest.approx(peaks[9.5], rel=1e-12) and 8.5 < peaks[8.5] < 9.5
