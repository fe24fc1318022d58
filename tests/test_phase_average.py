"""A towing tank's log of several cycles, phase-averaged into one (``phase_average=True``)."""

from __future__ import annotations

import json
import re
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import foilopt
from foilopt.cli import main
from foilopt.model.evaluate import reference_of
from foilopt.model.phase_average import SAME_PHASE, phase_averaged

ROOT = Path(__file__).resolve().parents[1]
PERIOD = 0.9375  # paper-st04: St 0.4, h0 0.075 m, U 0.4 m/s


@pytest.fixture(scope="module")
def case():
    p = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04.toml")
    exact = foilopt.evaluate(p, "harmonic")
    return p, exact


def logged(exact, t, rig=1.0):
    """The exact harmonic cycle as a rig running at ``rig`` x T would log it at times ``t``."""
    tr = exact.trajectory
    return tuple(np.interp(t / rig, tr.t, tr[c], period=PERIOD) for c in ("h", "theta"))


def test_whole_cycles_at_a_rate_that_is_no_multiple_of_the_frequency_average_to_the_cycle(case):
    """3.4 cycles at 487.3 Hz (the cycles' samples interleave): the average is the harmonic cycle,
    whose CT the exact profile gives (a known value), and the part cycle is left out."""
    p, exact = case
    t = np.arange(0.0, 3.4 * PERIOD, 1 / 487.3)
    h, theta = logged(exact, t)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # nothing to doubt
        m = foilopt.evaluate_motion(p, t, h, theta, "quasi-steady", phase_average=True)
    assert m.ct == pytest.approx(exact.ct, rel=1e-5)
    assert m.peak_heave_accel == pytest.approx(exact.peak_heave_accel, rel=1e-3)
    first = int(np.sum(t < PERIOD))
    said = next(n for n in m.notes if n.startswith("phase-averaged"))
    assert f"3 whole cycles of T = 0.9375 s, each read at the first one's {first} sample times" in said
    assert f"the last {int(np.sum(t >= 3 * PERIOD))} samples, a part cycle, left out" in said


def test_averaging_divides_the_noise_by_the_root_of_the_cycles_and_measures_it(case):
    """16 cycles with 20 um of white noise in h, at 512 Hz (480 samples a cycle: every cycle read at
    its own samples): the average's own error is about 20/4 = 5 um rms, the scatter the note gives
    about 20 sqrt(1 - 1/16) um (the statistics of a mean), and the average, smoothed, scores the
    harmonic cycle. (At 500 Hz the spline between samples smooths the noise: the note read 7% low.)"""
    p, exact = case
    t = np.arange(0.0, 16 * PERIOD, 1 / 512)
    h, theta = logged(exact, t)
    sigma, rng = 2e-5, np.random.default_rng(4)
    noisy = h + sigma * rng.standard_normal(t.size)
    t1, h1, theta1, notes, doubts = phase_averaged(PERIOD, t, noisy, theta)
    clean = logged(exact, t1)[0]
    assert np.sqrt(np.mean((h1 - clean) ** 2)) == pytest.approx(sigma / 4, rel=0.15)
    said = float(re.search(r"h: the cycles scatter about their average by (\S+) m rms", " ".join(notes)).group(1))
    assert said == pytest.approx(sigma * np.sqrt(1 - 1 / 16), rel=0.05)
    assert not doubts  # 20 um of a 75 mm amplitude
    smooth = foilopt.evaluate_motion(p, t, noisy, theta, "quasi-steady", harmonics=10, phase_average=True)
    assert smooth.ct == pytest.approx(exact.ct, rel=3e-4)


@pytest.mark.parametrize(("rig", "cycles"), [(0.98, 5), (0.98, 3), (0.998, 5), (0.999, 16)])
def test_a_rig_at_another_period_is_refused_with_its_own_period(case, rig, cycles):
    """A rig running at 0.98 T (or 0.999 T), logged for 5 T: each cycle comes 0.02 T earlier.
    Averaged on T the cycles blur (CT 0.65 for 0.92), and a small slide leaves an average that does
    not close (0.998 T: CT 0.912 for 0.921, silent once smoothed, a cold user found): refused, with
    the rig's period and its Strouhal number, from two cycles on (here 5 T of a 0.98 T rig holds 5)."""
    p, exact = case
    t = np.arange(0.0, cycles * PERIOD, 1 / 500)
    h, theta = logged(exact, t, rig=rig)
    with pytest.raises(ValueError, match=r"each cycle: a rig period of about (\S+) s, not the problem's T = 0.9375 s: "
                                         r"set \[motion\] strouhal = (\S+), the rig's") as err:  # fmt: skip
        foilopt.evaluate_motion(p, t, h, theta, "quasi-steady", phase_average=True, harmonics=10)
    found = re.search(r"a rig period of about (\S+) s.*strouhal = (\S+), the rig's", str(err.value))
    assert float(found.group(1)) == pytest.approx(rig * PERIOD, rel=1e-4)
    assert float(found.group(2)) == pytest.approx(0.4 / rig, rel=1e-4)


def test_a_rig_within_the_tolerance_is_averaged_on_its_own_period(case):
    """0.9999 T over 16 cycles (below the 5e-4 refused): averaged on the rig's own period, the
    cycles do not blur, and the average is the harmonic cycle (CT of the exact profile)."""
    p, exact = case
    t = np.arange(0.0, 16 * PERIOD, 1 / 500)
    h, theta = logged(exact, t, rig=0.9999)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # nothing to doubt
        m = foilopt.evaluate_motion(p, t, h, theta, "quasi-steady", phase_average=True)
    assert m.ct == pytest.approx(exact.ct, rel=1e-5)  # (folded on T: -5e-4 and a spline acceleration 11 x the motion's)
    said = float(re.search(r"the rig's period (\S+) s", " ".join(m.notes)).group(1))
    assert said == pytest.approx(0.9999 * PERIOD, rel=1e-6)


def test_a_drifting_mean_is_removed_and_said(case):
    """The heave's mean creeping 1 mm/s (15 mm over 16 cycles): removed before averaging, the cycle
    is the harmonic one; kept, the average's wrap-round would step by the drift of one period."""
    p, exact = case
    t = np.arange(0.0, 16 * PERIOD, 1 / 500)
    h, theta = logged(exact, t)
    with pytest.warns(UserWarning, match=r"h's mean drifts by 0.001 m/s, 0.015 m over the log \(20.0% of its "
                                         r"amplitude\), removed before averaging"):  # fmt: skip
        m = foilopt.evaluate_motion(p, t, h + 1e-3 * t, theta, "quasi-steady", phase_average=True)
    assert m.ct == pytest.approx(exact.ct, rel=1e-5)


def test_a_dropout_in_one_cycle_and_a_gap_in_the_log_are_said(case):
    """50 ms of a 10-cycle log logged as held values (CT +0.4%, silent once smoothed, a cold user
    found), or missing: the cycle and the gap are named."""
    p, exact = case
    t = np.arange(0.0, 10 * PERIOD, 1 / 500)
    h, theta = logged(exact, t)
    h = h + 2e-5 * np.random.default_rng(3).standard_normal(t.size)
    out = (t > 3.1) & (t < 3.15)
    held = h.copy()
    held[out] = h[np.flatnonzero(out)[0] - 1]
    with pytest.warns(UserWarning, match=r"h: cycle 4 of 10 deviates from the others by .* times the median cycle's"):
        foilopt.evaluate_motion(p, t, held, theta, "quasi-steady", phase_average=True, harmonics=10)
    with pytest.warns(UserWarning, match=r"the log leaves a gap of 0.05 s after t = 3.1 s"):
        m = foilopt.evaluate_motion(p, t[~out], h[~out], theta[~out], "quasi-steady", phase_average=True, harmonics=10)
    assert m.ct == pytest.approx(exact.ct, rel=1e-3)


def test_cycles_that_differ_without_a_drift_are_said_not_refused(case):
    """Each cycle's stroke 5% larger or smaller at random: the cycles scatter, with no drift in phase."""
    p, exact = case
    t = np.arange(0.0, 6 * PERIOD, 1 / 500)
    h, theta = logged(exact, t)
    gain = 1 + 0.05 * np.random.default_rng(8).choice([-1.0, 1.0], 6)
    h = h * gain[np.minimum((t // PERIOD).astype(int), 5)]
    with pytest.warns(UserWarning, match=r"h: the 6 cycles scatter about their average by \d\.\d% of its amplitude "
                                         r".* which the average blurs"):  # fmt: skip
        m = foilopt.evaluate_motion(p, t, h, theta, "quasi-steady", phase_average=True)
    assert np.isfinite(m.ct)


def test_what_is_not_a_log_of_whole_cycles_is_refused_in_one_line(case):
    p, exact = case
    t = np.arange(0.0, 3 * PERIOD, 1 / 500)
    h, theta = logged(exact, t)
    with pytest.raises(ValueError, match=r"\(3 cycles\? phase-average them into one: evaluate_motion\(\.\.\., "
                                         r"phase_average=True\), or --phase-average\)"):  # fmt: skip
        foilopt.evaluate_motion(p, t, h, theta, "quasi-steady")
    short = t < 1.5 * PERIOD
    with pytest.raises(ValueError, match=r"1.5 periods of T = 0.9375 s: phase averaging needs at least two whole"):
        foilopt.evaluate_motion(p, t[short], h[short], theta[short], "quasi-steady", phase_average=True)
    for flag in (True, False):  # t in milliseconds, a log of cycles
        with pytest.raises(ValueError, match=r"\(t in milliseconds\?\)"):
            foilopt.evaluate_motion(p, 1e3 * t, h, theta, "quasi-steady", phase_average=flag)
    with pytest.raises(ValueError, match=r"phase_average = 'yes': expected True or False"):
        foilopt.evaluate_motion(p, t, h, theta, "quasi-steady", phase_average="yes")
    # a log closed by the next cycle's first sample, at exactly 3 T: that sample is left out
    closed = np.append(t, 3 * PERIOD)
    hc, thc = logged(exact, closed)
    m = foilopt.evaluate_motion(p, closed, hc, thc, "quasi-steady", phase_average=True)
    assert any("3 whole cycles" in n and "the last 1 samples, a part cycle, left out" in n for n in m.notes)
    assert m.ct == pytest.approx(exact.ct, rel=1e-5)


def test_phase_average_on_the_command_line(case, tmp_path, capsys):
    _, exact = case
    t = np.arange(0.0, 2.5 * PERIOD, 1 / 400)
    h, theta = logged(exact, t)
    pd.DataFrame({"t": t, "h": h, "theta": theta}).to_csv(tmp_path / "log.csv", index=False)
    args = ["evaluate", str(ROOT / "problems" / "paper-st04.toml"), "--motion", str(tmp_path / "log.csv"),
            "--out", str(tmp_path), "--model", "quasi-steady", "--quiet"]  # fmt: skip
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "log.csv: t spans" in err[0] and "or --phase-average)" in err[0], err
    assert main([*args, "--phase-average"]) == 0
    meta = json.loads((tmp_path / "paper-st04" / "evaluate.json").read_text())
    assert meta["motion"].endswith("log.csv (phase-averaged)")
    assert any(n.startswith("phase-averaged: 2 whole cycles") for n in meta["notes"])
    assert meta["rows"][0]["ct"] == pytest.approx(exact.ct, rel=1e-5)
    assert main([*args[:2], "--phase-average", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1] == "foilopt evaluate: error: --phase-average: expected with --motion (it averages a log's cycles)"


def test_a_log_on_a_clock_whose_period_is_a_hair_off_the_problems_is_averaged(case):
    """8 cycles at exactly 1 kHz of a problem whose speed was rounded to make T = 0.938 s: T comes
    out 9e-10 long, so the sample at t = 0.938 s is the next cycle's first, not one of the first
    cycle's (a towing-tank user: refused as "t spans exactly one period"). The average is the
    harmonic cycle, whose CT the exact profile gives."""
    p = case[0].replace(speed=0.4 * PERIOD / (0.938 * (1 + 9e-10)))
    exact = foilopt.evaluate(p, "harmonic")
    period = reference_of(p).period
    assert 0 < period - 0.938 < SAME_PHASE * period  # (the case: one period on is 0.938 s to SAME_PHASE)
    t = np.arange(8 * 938 + 1) / 1000.0
    tr = exact.trajectory
    h, theta = (np.interp(t, tr.t, tr[c], period=period) for c in ("h", "theta"))
    m = foilopt.evaluate_motion(p, t, h, theta, "quasi-steady", phase_average=True)
    said = next(n for n in m.notes if n.startswith("phase-averaged"))
    assert "8 whole cycles" in said and "first one's 938 sample times" in said, said
    assert m.ct == pytest.approx(exact.ct, rel=1e-4)


@pytest.mark.parametrize("rig", [1.0, 1.0001, 1.0004, 0.9996])
def test_two_whole_cycles_of_a_rig_within_the_tolerance_either_way(case, rig):
    """Exactly two cycles (2000 samples at T/1000), the rig a little slower or faster than T (a
    reviewer: a slower rig left one cycle to fit a line through, and a traceback-like error): two
    cycles averaged on the rig's period, the harmonic cycle's CT."""
    p, exact = case
    t = np.arange(2000) * PERIOD / 1000
    h, theta = logged(exact, t, rig=rig)
    m = foilopt.evaluate_motion(p, t, h, theta, "quasi-steady", phase_average=True)
    assert any(n.startswith("phase-averaged: 2 whole cycles") for n in m.notes)
    assert m.ct == pytest.approx(exact.ct, rel=1e-5)


def test_a_pitch_only_log_with_a_noisy_heave_sensor_finds_its_period_by_the_pitch(case):
    """The heave sensor logs 20 um of noise, the pitch moves (a reviewer: the heave's noise was
    taken for the lag and the log refused as a rig of 0.62 s): the pitch, whose fundamental is
    clear, gives the period, and nothing is refused."""
    p, _ = case
    for cycles, seed in ((2, 0), (3, 1), (5, 2)):
        t = np.arange(0.0, cycles * PERIOD, 1 / 500)
        h = 2e-5 * np.random.default_rng(seed).standard_normal(t.size)
        theta = 0.5 * np.sin(2 * np.pi * t / PERIOD)
        t1, h1, theta1, notes, _ = phase_averaged(PERIOD, t, h, theta, 0.4)
        assert notes[0].startswith(f"phase-averaged: {cycles} whole cycles of T = 0.9375 s"), notes[0]
        np.testing.assert_allclose(theta1, 0.5 * np.sin(2 * np.pi * t1 / PERIOD), atol=1e-9)
    # neither channel with a clear fundamental: folded on T, and said
    t = np.arange(0.0, 3 * PERIOD, 1 / 500)
    noise = np.random.default_rng(9).standard_normal((2, t.size))
    notes = phase_averaged(PERIOD, t, 1e-5 * noise[0], 1e-5 * noise[1])[3]
    assert "neither channel has a clear fundamental" in notes[0]
