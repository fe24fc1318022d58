"""Honest results: statuses that mean what they say, efficiency only where defined, bad input
caught before any work, files others can read, a baseline wherever one is admissible."""

import json
import math
import os
import stat
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

import foilopt
from foilopt.io.results import write_csv
from foilopt.io.schema import FlowSection, ProblemError
from foilopt.model.evaluate import efficiency
from foilopt.studies.pareto import front_limits

from .conftest import ROOT, run_cli, run_cli_process

FAST = {"solver": {"intervals": 30}, "panel": {"rescore": False}}  # the NLP's honesty; the flow's is test_physics


def write(tmp_path, text: str, name: str = "case.toml"):
    f = tmp_path / name
    f.write_text(text)
    return f


# -- efficiency ----------------------------------------------------------------------------


def test_efficiency_is_nan_where_it_is_not_defined():
    assert math.isnan(efficiency(-0.1, 0.5)) and math.isnan(efficiency(-0.1, -0.2)) and math.isnan(efficiency(0.2, 0))
    assert efficiency(0.2, 0.4) == 0.5
    # a feathering motion makes drag: CT < 0, and so no propulsive efficiency
    p = foilopt.Problem().replace(strouhal=0.05, alpha_max_deg=0.5)
    m = foilopt.evaluate(p, "harmonic")
    assert m.ct < 0 and math.isnan(m.efficiency)


def test_the_efficiency_objective_needs_a_positive_ct_floor():
    with pytest.raises(ProblemError, match="positive CT floor"):
        foilopt.Problem.from_dict({"objective": {"maximize": "efficiency", "min_ct": 0.0}})


def test_the_efficiency_objective_is_verified_on_efficiency():
    p = foilopt.Problem.from_dict(
        {"limits": {"heave_accel_ratio": 0.9}, "objective": {"maximize": "efficiency", "min_ct": 0.9}, **FAST}
    )
    s = foilopt.optimize(p)
    assert s.status == "unverified" and s.objective == "efficiency" and s.converged
    assert s.ct >= 0.9 * (1 - 1e-8)
    assert s.objective_dense == pytest.approx(s.efficiency, rel=1e-4)  # the dense check of efficiency
    data = json.loads(s.to_json())
    assert "d_efficiency" in data and "d_ct" not in data
    # the baseline is the most efficient admissible beta with CT >= the floor, and the gain is in efficiency
    base = foilopt.evaluate(p, "modified", s.baseline_beta)
    assert base.ct >= 0.9 and base.peak_heave_accel <= s.limits.heave_accel * (1 + 1e-9)
    assert s.gain == pytest.approx(s.efficiency / base.efficiency - 1, rel=1e-9)
    thrust = foilopt.optimize(p.replace(maximize="thrust", min_ct=None), mesh_check=False)
    assert s.efficiency >= thrust.efficiency


def test_an_efficiency_floor_above_the_best_says_so():
    p = foilopt.Problem.from_dict(
        {"limits": {"heave_accel_ratio": 0.9}, "objective": {"min_efficiency": 0.999}, **FAST}
    )
    s = foilopt.optimize(p, mesh_check=False)
    assert s.status == "infeasible" and math.isnan(s.ct)
    assert "is above the best efficiency any admissible cycle reaches" in s.message
    best = float(s.message.split("other limits, ")[1].split(" ")[0])
    assert 0.5 < best < 0.999


def test_a_ct_floor_above_the_best_says_so():
    """The efficiency objective's CT floor above the thrust optimum: the message gives that optimum
    (the same thrust NLP, solved here by optimize with its own starts and retries)."""
    p = foilopt.Problem.from_dict({"limits": {"heave_accel_ratio": 0.9}, **FAST})
    thrust = foilopt.optimize(p, mesh_check=False)
    s = foilopt.optimize(p.replace(maximize="efficiency", min_ct=100.0), mesh_check=False)
    assert s.status == "infeasible" and s.message.startswith("min_ct = 100 is above the largest CT"), s.message
    assert float(s.message.rsplit(", ", 1)[1]) == pytest.approx(thrust.ct, rel=1e-3)


def test_a_band_narrower_than_the_mesh_resolves_says_so():
    """alpha_max = 0.01 deg: the NLP finds no cycle at N = 30 (its margins between nodes take the
    band), yet a modified(beta) baseline meets every limit: not infeasible, a failed solve that
    says so and what to change; at N = 400 the NLP finds one."""
    p = foilopt.Problem.from_dict({"motion": {"alpha_max_deg": 0.01}, "limits": {"heave_accel_ratio": 0.9}, **FAST})
    s = foilopt.optimize(p, mesh_check=False)
    assert s.baseline_profile == "modified"
    assert s.status == "failed" and s.message.startswith("not infeasible: the baseline modified(")
    assert "meets every limit" in s.message and "on N = 30 intervals finds no cycle" in s.message
    assert "narrow |alpha| band needs more [solver] intervals" in s.message
    assert foilopt.optimize(p.replace(intervals=400), mesh_check=False).has_numbers


def test_a_limit_a_cycle_meets_is_never_called_infeasible():
    """paper-st04 at N = 24 under a heave force 2.3237 N, just above the smallest any cycle needs
    (2.3214 N at the nodes): Ipopt finds no cycle, from either start, its back-off between nodes
    taking the last of the room. But the minimum-peak cycle of the heave acceleration keeps the
    force limit on the dense grid: a cycle meets every limit, so the solve failed; it is not
    infeasible. (A reviewer's finding: it was reported infeasible beside a smaller smallest_limit.)"""
    from foilopt.model.channels import HEAVE
    from foilopt.ocp.quality import dense_grid_check
    from foilopt.ocp.solve import Optimizer

    p = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04.toml").replace(intervals=24, rescore=False)
    s = foilopt.optimize(p, heave_force=2.3237, mesh_check=False)
    assert s.status == "failed" and s.message.startswith("not infeasible: the minimum-peak cycle of heave_accel")
    assert s.smallest_limit["heave_force"] < 2.3237
    floored = foilopt.optimize(p.replace(min_efficiency=0.0), heave_force=2.3237, mesh_check=False)
    assert floored.status == "failed" and "meets every limit and min_efficiency = 0" in floored.message
    too_high = foilopt.optimize(p.replace(min_efficiency=0.9), heave_force=2.3237, mesh_check=False)
    assert too_high.status == "infeasible" and "min_efficiency = 0.9" in too_high.message  # the floor's own line
    import foilopt.plots as fp

    with pytest.raises(ValueError, match="plots.cycle: the solution is infeasible"):  # Ipopt ran: an iterate, no cycle
        fp.cycle(too_high, {})
    opt = Optimizer(p.replace(heave_force=2.3237), mesh_check=False)  # the witness, checked here on its own
    _, res, tr = opt.min_peak_cycle(HEAVE, opt.limits)
    check = dense_grid_check(tr.nlp, res.w, opt.limits)
    assert res.success and check.limits_hold and check.peaks["heave_accel"] <= opt.limits.heave_accel


def _first_solve_fails(monkeypatch, status: str) -> list[bool]:
    """Ipopt's first verdict on the main NLP replaced by ``status`` (its iterate the start itself): the
    retries after it then run for real. A test double for the false verdicts Ipopt gives near a
    limit's edge, which no small case here reproduces on demand."""
    import foilopt.ocp.solve as solve_mod
    from foilopt.ocp.ipopt import NLPResult

    real, calls = solve_mod._solve_with_backoff, []

    def once(tr, limits, w0, *args, **kwargs):
        calls.append(kwargs.get("robust", False))
        if len(calls) == 1:
            n_g = tr.nlp.lbg.size
            return NLPResult(np.asarray(w0), np.zeros(tr.nlp.n_w), np.zeros(n_g), math.nan, status, False, 7, 0.0), {}
        return real(tr, limits, w0, *args, **kwargs)

    monkeypatch.setattr(solve_mod, "_solve_with_backoff", once)
    return calls


def test_a_failed_cold_start_is_retried_from_the_harmonic_motion_and_says_so(monkeypatch):
    """The last retry (the harmonic motion, Ipopt's robust options) succeeds: the point is optimal,
    its warm_start names the start that produced it, not the baseline that failed, and the
    failed attempt's iterations count."""
    p = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04.toml").replace(intervals=30, rescore=False)
    calls = _first_solve_fails(monkeypatch, "Maximum_Iterations_Exceeded")
    s = foilopt.optimize(p, mesh_check=False)
    assert s.status == "unverified", s.message
    assert calls[:2] == [False, True]  # the retry with Ipopt's robust options, and only then
    assert s.warm_start == "reference harmonic motion (robust retry: the cold start failed)"
    assert any("cold start failed (Maximum_Iterations_Exceeded); retry from the harmonic motion" in n for n in s.notes)
    assert s.iterations > 7
    reference = foilopt.optimize(p, mesh_check=False)  # a local optimum of a convex-in-heave NLP: the same one
    assert s.ct == pytest.approx(reference.ct, rel=1e-6)


def test_a_false_infeasible_verdict_is_refuted_and_solved_from_the_witness(monkeypatch):
    """Ipopt calls the main NLP infeasible, but the minimum-peak cycle of the heave acceleration meets
    every limit: the solve starts again from it and succeeds, and warm_start says so."""
    p = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04.toml").replace(intervals=30, rescore=False)
    _first_solve_fails(monkeypatch, "Infeasible_Problem_Detected")
    s = foilopt.optimize(p, mesh_check=False)
    assert s.status == "unverified", s.message
    assert s.warm_start == "minimum-peak cycle of heave_accel (Ipopt found no cycle from the first start)"
    assert any(n.startswith("Ipopt found no cycle (Infeasible_Problem_Detected), but the minimum-peak cycle of "
                            "heave_accel meets every limit") for n in s.notes)  # fmt: skip
    reference = foilopt.optimize(p, mesh_check=False)
    assert s.ct == pytest.approx(reference.ct, rel=1e-6)


def test_no_cycle_and_no_baseline_is_infeasible_in_one_line():
    """alpha_max = 1e-38 deg in free mode: no baseline, and no NLP finds a cycle (bounds crossed
    by round-off inside the minimum-peak NLP once raised a CasADi exception of five lines)."""
    p = foilopt.Problem.from_dict({"motion": {"kinematics": "free", "strouhal": 0.001, "alpha_max_deg": 1.175494351e-38},
                                   "foil": {"chord": 100.0}, "model": {"forces": "unsteady"},
                                   "solver": {"intervals": 12}, "limits": {"heave_accel_ratio": 0.3,
                                                                           "pitch_accel_ratio": 0.9}})  # fmt: skip
    s = foilopt.optimize(p, mesh_check=False, rescore=False)
    assert s.status == "infeasible" and s.baseline_profile == ""
    assert "\n" not in s.message and "error" not in s.message and "Crossed_Bounds (Ipopt not run)" in s.message


@pytest.mark.parametrize("command", ["pareto", "sweep"])
def test_fronts_and_sweeps_refuse_the_efficiency_objective(tmp_path, command):
    f = write(tmp_path, '[objective]\nmaximize = "efficiency"\nmin_ct = 0.5\n[sweep]\nheave_accel_ratio = [1.0]\n')
    proc = run_cli(command, str(f), "--out", str(tmp_path / "res"))
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1 and 'expected "thrust"' in lines[0]


# -- bad input, caught before any work ----------------------------------------------------


def test_a_limit_on_the_prescribed_channel_is_bad_input(tmp_path):
    f = write(tmp_path, "[limits]\npitch_accel = 20.0\nheave_accel_ratio = 0.9\n")
    proc = run_cli("check", str(f))
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1
    assert "[limits] pitch_accel = 20.0" in lines[0] and "prescribed in pitch-harmonic mode" in lines[0]
    assert "29.5871 rad/s^2" in lines[0]  # the prescribed motion's own peak, theta0 omega^2
    with pytest.raises(ProblemError, match="prescribed"):
        foilopt.optimize(foilopt.Problem.from_toml(f))
    hh = write(tmp_path, '[motion]\nkinematics = "heave-harmonic"\n[limits]\nheave_accel_ratio = 0.9\n', "hh.toml")
    assert run_cli("check", str(hh)).returncode == 2


def test_the_api_refuses_an_si_limit_and_its_ratio_together():
    with pytest.raises(ProblemError, match="heave_accel_ratio = 0.5: expected no ratio when heave_accel = 6"):
        foilopt.optimize(foilopt.Problem(), heave_accel=6, heave_accel_ratio=0.5)


@pytest.mark.parametrize(
    ("sweep", "needle"),
    [
        ("heave_accel_ratio = [1.0]\npitch_accel_ratio = [1.0]", "one swept limit, not both"),
        ("pitch_accel_ratio = [1.0, 2.0]", "the pitch is prescribed in pitch-harmonic mode"),
        ("strouhal = [0.4, 1.9]\nheave_accel_ratio = [1.0]", "[sweep] at St = 1.9"),
        ("strouhal = [0.3, 0.3]\nheave_accel_ratio = [1.0]", "[sweep] strouhal = [0.3, 0.3]: expected distinct values"),
        ("heave_accel_ratio = [0.9, 1.0, 0.9]", "[sweep] heave_accel_ratio = [0.9, 1.0, 0.9]: expected distinct"),
    ],
)
def test_check_rejects_what_sweep_rejects(tmp_path, sweep, needle):
    f = write(tmp_path, f"[sweep]\n{sweep}\n")
    for command in (("check",), ("sweep", "--out", str(tmp_path / "res"))):
        proc = run_cli(command[0], str(f), *command[1:])
        lines = proc.stderr.strip().splitlines()
        assert proc.returncode == 2 and len(lines) == 1 and needle in lines[0], (command, proc.stderr)
    assert not (tmp_path / "res").exists()


def test_check_rejects_what_pareto_rejects(tmp_path):
    """[pareto] limit on the prescribed channel: check refuses it as pareto does, both naming the
    file's key (pareto blamed a --limit flag nobody gave: a cold user's find)."""
    f = write(tmp_path, '[pareto]\nlimit = "pitch"\n')
    for command in (("check",), ("pareto", "--out", str(tmp_path / "res"))):
        proc = run_cli(command[0], str(f), *command[1:])
        lines = proc.stderr.strip().splitlines()
        assert proc.returncode == 2 and len(lines) == 1, (command, proc.stderr)
        assert (
            "[pareto] limit = 'pitch': expected a limit the optimiser decides" in lines[0] and "--limit" not in lines[0]
        )
    proc = run_cli(
        "pareto", str(ROOT / "problems" / "paper-st04.toml"), "--limit", "pitch", "--out", str(tmp_path / "r")
    )
    assert proc.returncode == 2 and "(--limit on the command line) = 'pitch'" in proc.stderr
    assert not (tmp_path / "res").exists() and not (tmp_path / "r").exists()


@pytest.mark.parametrize(
    ("address", "needle"),
    [("foo", "expected a Dask scheduler's address [protocol://]host:port"),
     ("tcp://127.0.0.1", "expected a Dask scheduler's address"),
     pytest.param("tcp://127.0.0.1:1", "cannot connect to a scheduler there", marks=pytest.mark.slow)],  # 30 s
)  # fmt: skip
def test_a_bad_scheduler_is_one_line_before_any_work(tmp_path, address, needle):
    """--scheduler that is no address, or where nothing listens: one line, exit 2 (was a traceback
    after the front's first solves)."""
    if "cannot connect" in needle:  # the form is checked without Dask; a connection needs it
        pytest.importorskip("distributed", reason="the test extras install distributed")
    f = write(tmp_path, '[solver]\nintervals = 30\n[pareto]\npoints = 2\n[sweep]\nstrouhal = [0.3, 0.4]\n'
              "heave_accel_ratio = [1.0]\n")  # fmt: skip
    for command in ("pareto", "sweep"):
        proc = run_cli(command, str(f), "--scheduler", address, "--out", str(tmp_path / "res"), "--quiet")
        lines = proc.stderr.strip().splitlines()
        assert proc.returncode == 2 and len(lines) == 1 and needle in lines[0], (command, proc.stderr)
        assert f"{command}: scheduler = {address!r}" in lines[0]
    assert not (tmp_path / "res").exists()


def test_direct_construction_and_replace_validate():
    with pytest.raises(ProblemError, match=r"\[flow\] speed = -0.4: expected"):
        FlowSection(speed=-0.4)
    with pytest.raises(ProblemError, match="strouhal = -1"):
        foilopt.Problem().replace(strouhal=-1)
    with pytest.raises(ProblemError, match="name"):
        foilopt.Problem(name="../up")


def test_an_output_folder_that_cannot_be_written_is_bad_input(tmp_path):
    f = write(tmp_path, "[limits]\nheave_accel_ratio = 0.9\n[solver]\nintervals = 20\n")
    blocker = tmp_path / "afile"
    blocker.write_text("not a folder")
    proc = run_cli("solve", str(f), "--out", str(blocker))
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1 and "cannot write results" in lines[0]
    assert "solve: solve" not in proc.stderr  # refused before any work
    assert blocker.read_text() == "not a folder"


def test_a_byte_order_mark_is_accepted(tmp_path):
    f = tmp_path / "bom.toml"
    f.write_bytes("\ufeff[motion]\nstrouhal = 0.3\n".encode())
    assert foilopt.Problem.from_toml(f).motion.strouhal == 0.3


@pytest.mark.parametrize(("text", "needle"), [("[motion]\nalpha_max_deg = 0.3\n", "radians typed as degrees"),
                                              ("[foil]\nchord = 3.0\n", "over 2 m"),
                                              ("[motion]\nphase_deg = 1.57\n", "phase_deg = 1.57 deg: radians typed"),
                                              ("[limits]\nalpha_eff_max_deg = 0.5\n", "alpha_eff_max_deg = 0.5 deg is below"),
                                              ("[sweep]\nalpha_max_deg = [15.0, 0.26]\nheave_accel_ratio = [1.0]\n", "[sweep] alpha_max_deg value 2 = 0.26 deg"),
                                              ("[motion]\nkinematics = \"heave-harmonic\"\n[limits]\npitch_amplitude_deg = 0.6\n",
                                               "pitch_amplitude_deg = 0.6 deg is below 1 deg"),
                                              ("[foil]\nmass = 2.0\ninertia = 0.01\nstatic_moment = 0.2\n",
                                               "static_moment = 0.2 kg m: its square is more than mass x inertia"),
                                              ("[foil]\nmass = 2.0\ninertia = 0.01\nstatic_moment = 0.1\nheave_weight = 15.0\n",
                                               "but no weight_moment: the pitching parts' weight torque"),
                                              # h0 omega^2 = 3.37 m/s^2 at the default case: mm/s^2 typed as m/s^2
                                              ("[limits]\nheave_accel = 3000.0\n",
                                               "heave_accel = 3000 m/s^2 is 891 times the harmonic motion's peak 3.369"),
                                              ("[limits]\nheave_stroke = 75.0\n",
                                               "heave_stroke = 75 m is 1e+03 times the harmonic motion's peak 0.075 m")])  # fmt: skip
def test_suspicious_values_get_a_warning_line(tmp_path, text, needle):
    proc = run_cli("check", str(write(tmp_path, text)))
    assert proc.returncode == 0 and needle in proc.stderr and proc.stderr.count("\n") == 1
    if "[foil]" in text and "mass" in text:  # the line echoes the moving parts it was given, with units
        assert "moving parts: mass 2 kg, inertia 0.01 kg m^2, static_moment 0." in proc.stdout, proc.stdout


def test_evaluate_refuses_a_beta_the_profile_does_not_take():
    with pytest.raises(ValueError, match="beta"):
        foilopt.evaluate(foilopt.Problem(), "harmonic", beta=0.5)


# -- statuses and exit codes -----------------------------------------------------------------


def test_solve_exits_0_only_on_optimal(tmp_path):
    f = write(tmp_path, 'name = "u"\n[limits]\nheave_accel_ratio = 0.9\n'
                        "[solver]\nintervals = 12\nmax_intervals = 24\nmesh_tol = 1e-6\n[panel]\nrescore = false\n")  # fmt: skip
    proc = run_cli("solve", str(f), "--out", str(tmp_path))
    assert proc.returncode == 1 and "solve: unconverged" in proc.stderr
    summary = json.loads((tmp_path / "u" / "summary.json").read_text())
    assert summary["status"] == "unconverged" and summary["converged"] is False and summary["ct"] > 0
    assert (tmp_path / "u" / "trajectory.csv").exists()  # its numbers are still reported


def test_a_front_without_the_mesh_check_leaves_convergence_unknown(tmp_path):
    f = write(
        tmp_path, 'name = "n"\n[limits]\nheave_accel_ratio = 0.9\n[solver]\nintervals = 24\n[panel]\nrescore = false\n'
    )
    proc = run_cli("pareto", str(f), "--out", str(tmp_path), "--points", "3", "--no-mesh-check", "--quiet")
    assert proc.returncode == 1, proc.stderr  # no point verified
    front = pd.read_csv(tmp_path / "n" / "pareto.csv")
    assert front.converged.isna().all() and (front.status == "unverified").all()
    assert front.message.str.startswith("not verified: its mesh was not checked").all()
    # The limits read back to the bit (the CSV with a float converter, which older pandas needs,
    # and pareto.json), so that pareto(problem, limits=...) retraces the chain.
    traced, _ = front_limits(foilopt.Problem.from_toml(f), "heave", 3)
    exact = pd.read_csv(tmp_path / "n" / "pareto.csv", converters={"limit": float})
    assert exact.limit.tolist() == list(traced)
    assert json.loads((tmp_path / "n" / "pareto.json").read_text())["limits"] == list(traced)
    assert json.loads((tmp_path / "n" / "pareto.json").read_text())["limit_unit"] == "m/s^2"
    # quiet, and no point verified (no mesh check, no re-score): one line says so
    assert proc.stderr.startswith("pareto: 3 points: 3 unverified") and len(proc.stderr.splitlines()) == 1
    # Re-scored by the panel method, the quasi-steady optimum is not confirmed everywhere: exit 1,
    # and --quiet still says why on one line.
    proc = run_cli("pareto", str(f), "--out", str(tmp_path), "--points", "3", "--no-mesh-check", "--quiet",
                   "--set", "panel.rescore=true")  # fmt: skip
    lines = proc.stderr.strip().splitlines()
    # the summary on one line, after the warning that this run replaces the file's own front
    assert proc.returncode == 1 and len(lines) == 2 and "unconfirmed" in lines[1], proc.stderr
    assert lines[0].startswith("warning: --set/--unset change the problem but not its name")


def test_exact_columns_read_back_to_the_bit_and_the_others_keep_twelve_digits(tmp_path):
    # 10.106474906715503 is one of the values pandas 2.x reads 1 ulp off without a converter
    v = np.array([10.106474906715503, 1 / 3, math.nan, math.inf])
    write_csv(tmp_path / "t.csv", pd.DataFrame({"limit": v, "ct": v}), exact="limit")
    back = pd.read_csv(tmp_path / "t.csv", converters={"limit": lambda t: float(t) if t else math.nan})
    assert back.limit[:2].tolist() == v[:2].tolist() and math.isnan(back.limit[2]) and back.limit[3] == math.inf
    assert back.ct[0] != v[0] and back.ct[0] == pytest.approx(v[0], rel=1e-11) and math.isnan(back.ct[2])


# -- files -----------------------------------------------------------------------------------


def test_files_follow_the_umask_and_json_has_null_for_nan(tmp_path):
    f = write(
        tmp_path, 'name = "t"\n[limits]\nheave_accel_ratio = 0.1\n[solver]\nintervals = 20\n[panel]\nrescore = false\n'
    )
    proc = run_cli_process("solve", str(f), "--out", str(tmp_path), "--quiet", preexec_fn=lambda: os.umask(0o022))
    assert proc.returncode == 1  # infeasible
    summary = tmp_path / "t" / "summary.json"
    assert stat.S_IMODE(summary.stat().st_mode) == 0o644
    text = summary.read_text()
    assert '"ct": null' in text and "NaN" not in text and '"nan"' not in text
    assert json.loads(text)["status"] == "infeasible"


def test_a_second_run_on_the_same_folder_is_refused(tmp_path):
    from foilopt.io.results import folder_lock

    f = write(
        tmp_path, 'name = "l"\n[limits]\nheave_accel_ratio = 0.9\n[solver]\nintervals = 20\n[panel]\nrescore = false\n'
    )
    with folder_lock(tmp_path / "l", "solve"):
        proc = run_cli("solve", str(f), "--out", str(tmp_path))
        lines = proc.stderr.strip().splitlines()
        assert proc.returncode == 2 and len(lines) == 1 and "another foilopt solve run" in lines[0]
    assert (
        run_cli("solve", str(f), "--out", str(tmp_path), "--quiet").returncode == 1
    )  # released (unverified: not re-scored)


def test_the_stale_file_sweep_spares_a_running_jobs_file(tmp_path):
    from foilopt.io.results import remove_stale_temporaries

    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    mine = tmp_path / f".p.npz.{os.getpid()}.abc.tmp"
    theirs = tmp_path / f".p.npz.{int(dead.stdout)}.abc.tmp"
    for p in (mine, theirs):
        p.write_text("x")
    remove_stale_temporaries(tmp_path)
    assert mine.exists() and not theirs.exists()


def test_the_interrupt_message_of_solve_promises_no_cache(monkeypatch, capsys, tmp_path):
    from foilopt import cli

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setitem(cli.STUDY_COMMANDS, "solve", interrupted)
    f = write(tmp_path, "[limits]\nheave_accel_ratio = 0.9\n")
    assert cli.main(["solve", str(f), "--out", str(tmp_path), "--quiet"]) == 130
    err = capsys.readouterr().err
    assert "interrupted" in err and "cache" not in err


def test_the_cache_key_covers_numpy_scipy_and_casadi(monkeypatch):
    from foilopt.io import cache

    key = cache.cache_key({"a": 1})
    cache.code_fingerprint.cache_clear()
    monkeypatch.setattr(np, "__version__", "0.0.1")
    try:
        assert cache.cache_key({"a": 1}) != key
    finally:
        cache.code_fingerprint.cache_clear()


def test_cache_report_and_clear(tmp_path):
    f = write(
        tmp_path, 'name = "c"\n[limits]\nheave_accel_ratio = 0.9\n[solver]\nintervals = 20\n[panel]\nrescore = false\n'
    )
    assert (
        run_cli("pareto", str(f), "--out", str(tmp_path), "--points", "3", "--no-mesh-check", "--quiet").returncode == 1
    )
    report = run_cli("cache", "--out", str(tmp_path))
    assert report.returncode == 0 and "3 cached points" in report.stdout
    assert "deleted" in run_cli("cache", "--out", str(tmp_path), "--clear").stdout
    assert "0 cached points" in run_cli("cache", "--out", str(tmp_path)).stdout


def test_cache_of_a_missing_folder_is_one_line_and_exit_2(tmp_path):
    """A mistyped --out is not a folder with no caches (which ends 0): one line, exit 2."""
    r = run_cli("cache", "--out", str(tmp_path / "nowhere"))
    assert r.returncode == 2 and "no such folder" in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


# -- a baseline wherever one is admissible -------------------------------------------------------


def test_the_rig_case_has_a_baseline_at_a_reduced_amplitude():
    """A researcher's rig (issue 10): no modified(beta) meets 6 m/s^2 at the nominal amplitude."""
    p = foilopt.Problem.from_dict({"flow": {"speed": 0.8}, "foil": {"chord": 0.05, "span": 0.25},
                                   "motion": {"strouhal": 0.3, "heave_amplitude": 1.0, "alpha_max_deg": 20.0},
                                   "limits": {"heave_accel": 6.0}, **FAST})  # fmt: skip
    s = foilopt.optimize(p, mesh_check=False)
    assert s.status == "unverified" and np.isfinite(s.gain) and s.gain >= 0
    assert 0 < s.baseline_scale < 1
    base = foilopt.evaluate(p, s.baseline_profile, s.baseline_beta, s.baseline_scale)
    assert base.peak_heave_accel <= 6.0 * (1 + 1e-9) and base.max_alpha_deg <= 20 * (1 + 1e-9)
    f = p.motion.strouhal * p.flow.speed / (2 * p.motion.heave_amplitude * p.foil.chord)
    assert s.achieved_strouhal == pytest.approx(2 * np.max(np.abs(s.trajectory.h)) * f / p.flow.speed, rel=1e-3)


def test_a_baseline_refutes_a_minimum_peak_nlp_that_finds_no_cycle(monkeypatch):
    """Where the minimum-peak NLP of the heave acceleration finds no cycle under the limit (here made
    to fail), but a reduced-amplitude baseline meets every limit, the solve starts from the baseline,
    is not called infeasible, and reports no smallest limit that the baseline refutes."""
    from foilopt.ocp.ipopt import NLPResult
    from foilopt.ocp.solve import Optimizer

    p = foilopt.Problem.from_dict({"flow": {"speed": 0.8}, "foil": {"chord": 0.05, "span": 0.25},
                                   "motion": {"strouhal": 0.3, "heave_amplitude": 1.0, "alpha_max_deg": 20.0},
                                   "limits": {"heave_accel": 6.0}, **FAST})  # fmt: skip
    real = Optimizer.min_peak_cycle

    def no_cycle(self, ch, limits=None):
        smallest, res, tr = real(self, ch, limits)
        failed = NLPResult(res.w, res.lam_x, res.lam_g, math.nan, "Restoration_Failed", False, res.iterations, 0.0)
        return math.nan, failed, tr

    monkeypatch.setattr(Optimizer, "min_peak_cycle", no_cycle)
    s = foilopt.optimize(p, mesh_check=False)
    assert s.status == "unverified", s.message
    assert 0 < s.baseline_scale < 1 and s.warm_start.endswith(" baseline, pitch-harmonic")
    assert f"x {s.baseline_scale:.4g}" in s.warm_start  # the reduced-amplitude one
    assert "heave_accel" not in s.smallest_limit
    assert any(n.startswith("the minimum-peak NLP of heave_accel found no cycle (Restoration_Failed), but the "
                            "baseline") for n in s.notes)  # fmt: skip


#: A zero reference pitch (alpha_max above the heave's own angle): no modified(beta) meets the heave
#: limit at the nominal amplitude, and the minimum-peak cycle the solve starts from is no motion at
#: all, a stationary point of CT (even in the heave) that Ipopt stops at. A user found it reported
#: optimal at CT = -0.02, 103% below its admissible baseline.
STILL_START = {"motion": {"strouhal": 0.2, "alpha_max_deg": 40.0}, "limits": {"heave_accel_ratio": 0.9},
               "solver": {"intervals": 40}, "panel": {"rescore": False}}  # fmt: skip


def test_a_solve_that_ends_below_its_baseline_is_re_solved_from_it():
    p = foilopt.Problem.from_dict(STILL_START)
    s = foilopt.optimize(p, mesh_check=False)
    assert 0 < s.baseline_scale < 1  # the baseline is a reduced modified(beta): admissible, thrust-making
    assert s.status == "unverified" and s.ct > s.baseline_ct > 0 and s.gain > 0
    assert any("below its baseline" in n and "re-solved from the baseline" in n for n in s.notes), s.notes
    check = next(c for c in s.checks if c.name == "baseline")
    assert check.passed and check.value < 0  # above the baseline


def test_an_optimum_below_its_own_baseline_is_not_optimal(monkeypatch):
    """Without the re-solve, the check alone: the stationary point is reported, not as optimal."""
    from foilopt.ocp.solve import Optimizer

    monkeypatch.setattr(Optimizer, "_not_below_baseline", lambda self, f, limits, baseline, mesh: (mesh, False))
    s = foilopt.optimize(foilopt.Problem.from_dict(STILL_START), mesh_check=False)
    assert s.ct < 0 < s.baseline_ct  # no heave: the friction drag alone
    assert s.status == "unconverged" and not s.success
    assert "below its own admissible baseline" in s.message, s.message
    check = next(c for c in s.checks if c.name == "baseline")
    assert check.passed is False and check.value > 1  # more than 100% below


@pytest.mark.parametrize(("mode", "channel"), [("pitch-harmonic", "heave"), ("heave-harmonic", "pitch")])
def test_the_smallest_limit_is_global_in_the_prescribed_modes(mode, channel):
    """With one channel prescribed, |alpha| <= alpha_max is a convex band on the other (the heave
    rate in pitch-harmonic mode, the pitch in heave-harmonic mode) and the dynamics are linear:
    the minimum-peak NLP is convex, so every start finds the same minimum."""
    from foilopt.model.channels import channel as channel_named
    from foilopt.model.evaluate import reference_of
    from foilopt.model.limits import resolve_limits
    from foilopt.ocp.nlp import peak_goal
    from foilopt.ocp.solve import Transcribed, _solve_with_backoff

    p = foilopt.Problem.from_dict({"motion": {"kinematics": mode}, "solver": {"intervals": 24}, **FAST})
    ch = channel_named(channel)
    reference = foilopt.smallest_limit(p, channel)
    tr = Transcribed.build(p, goal=peak_goal(ch))
    limits = resolve_limits(p, reference_of(p))
    rng = np.random.default_rng(7)
    found = []
    for _ in range(4):
        w0 = rng.normal(scale=0.5, size=tr.nlp.n_w)
        w0[tr.nlp.slack_index] = 2.0
        res, _ = _solve_with_backoff(tr, limits, w0, None)
        assert res.success
        found.append(tr.nlp.slack_value(res.w))
    np.testing.assert_allclose(found, reference, rtol=1e-6)


# -- figures ------------------------------------------------------------------------------------


def test_the_cycle_plot_draws_the_limited_accelerations_and_marks_unbounded_ones():
    p = foilopt.Problem.from_dict({"motion": {"kinematics": "heave-harmonic"}, "limits": {"pitch_accel_ratio": 2.0},
                                   **FAST})  # fmt: skip
    s = foilopt.optimize(p, mesh_check=False)
    square = foilopt.evaluate(p, "square")
    fig = foilopt.plots.cycle(s, {"square": square})
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert any("pitch accel" in label for label in labels) and not any("heave accel" in label for label in labels)
    pitch_ax = next(ax for ax in fig.axes if "pitch accel" in ax.get_ylabel())
    marked = [t.get_text() for t in pitch_ax.texts]
    assert marked.count("inf") == len(square.unbounded["thetaddot"]) == 2


def test_an_unconfirmed_message_over_a_baseline_in_drag_gives_no_nan_percent():
    """At St = 0.001 both cycles drag by either model: no relative gain exists on either side, and
    the message compares the values (it said 'against +nan% under the quasi-steady model')."""
    p = foilopt.Problem.from_dict({"motion": {"strouhal": 0.001}, "limits": {"heave_accel_ratio": 0.9},
                                   "solver": {"intervals": 40}})  # fmt: skip
    s = foilopt.optimize(p, mesh_check=False)
    assert s.baseline_ct < 0 and math.isnan(s.gain)
    assert s.status == "unconfirmed" and "nan" not in s.message and "nan" not in s.notes[-1], (s.message, s.notes)
    assert s.message.endswith(f"where the quasi-steady model gives CT {s.ct:.5g} against the baseline's "
                              f"{s.baseline_ct:.5g}")  # fmt: skip


def test_an_optimal_cycle_in_drag_says_it_makes_no_thrust():
    """A researcher's St 0.3 front had a point of CT -0.087, `optimal` with no message: verified as
    the least drag those limits allow, and citable as a thrust optimum."""
    p = foilopt.Problem.from_dict({"motion": {"strouhal": 0.3}, "model": {"forces": "unsteady"},
                                   "limits": {"heave_accel_ratio": 0.267}, "solver": {"intervals": 40}})  # fmt: skip
    s = foilopt.optimize(p)
    assert s.status == "optimal" and s.ct < 0 and s.ct_panel < 0 and s.ct_panel > s.baseline_ct_panel
    assert s.message.startswith("drag: ") and "no thrust" in s.message, s.message
    assert f"{s.ct:.4g}" in s.message and f"{s.ct_panel:.4g}" in s.message  # both models' CT, both negative
    # over the baseline in drag the panel check shows the margin its pass rests on (it showed NaN, passed)
    check = next(c for c in s.checks if c.name == "panel")
    assert check.passed and check.value == pytest.approx(s.ct_panel - s.baseline_ct_panel) and check.value > 0
    assert "CT minus the baseline's" in check.note
    thrust = foilopt.optimize(p.replace(heave_accel_ratio=0.9))  # a thruster's optimum has no message
    assert thrust.status == "optimal" and thrust.ct > 0 and thrust.message == ""


def test_a_confirmed_cycle_whose_thrust_the_models_disagree_on_says_so():
    """A vehicle engineer's pitch-harmonic optimum: confirmed over its baseline (in drag), with
    half the unsteady model's thrust by the panel method, and nothing said; a cycle the models
    score within a few per cent says nothing."""
    from foilopt.ocp.panel_check import THRUST_DISAGREE

    vehicle = foilopt.Problem.from_dict({"flow": {"speed": 0.5}, "foil": {"chord": 0.08, "span": 0.3},
                                         "motion": {"strouhal": 0.35}, "model": {"forces": "unsteady"},
                                         "limits": {"heave_accel": 2.5}, "solver": {"intervals": 40}})  # fmt: skip
    near = vehicle.replace(heave_accel=None, heave_accel_ratio=0.9, strouhal=0.3, speed=0.4, chord=0.1)
    offs = []
    for p in (vehicle, near):
        s = foilopt.optimize(p, mesh_check=False)
        off = s.ct_panel / s.ct - 1
        offs.append(off)
        said = [n for n in s.notes if n.startswith("the panel method's CT")]
        assert s.confirmed and bool(said) == (abs(off) > THRUST_DISAGREE), (off, said)
        if said:
            assert f"{s.ct_panel:.4g} is {off:+.0%} on the unsteady model's {s.ct:.4g}" in said[0]
    assert offs[0] < -0.4 and abs(offs[1]) < 0.05  # half the thrust in the first; agreement in the second


def test_every_shipped_optimal_result_is_verified_and_every_unverified_one_says_why():
    """``optimal`` means verified in every shipped solve, front and sweep: the mesh converged, the
    panel method confirmed the gain (with a relative gain to set against the model's), inside the measured effective
    angles, and the message is empty (or, for a cycle in drag, says so); an ``unverified`` result says what was not verified. (A
    cold user filtered a front on ``status == "optimal"`` and kept a +371% point the panel method
    ranks above a baseline in drag.)"""
    from foilopt.model.measured import largest_measured_alpha_eff_deg

    top = largest_measured_alpha_eff_deg()
    rows = []
    for folder in sorted((ROOT / "results").iterdir()):
        summary = folder / "summary.json"
        if summary.exists():
            d = json.loads(summary.read_text())
            rows.append({k: d.get(k) for k in ("status", "message", "converged", "confirmed", "gain", "gain_panel",
                                                "ct", "ct_panel", "max_alpha_eff_deg", "verified")}
                        | {"where": str(summary)})  # fmt: skip
        for name in ("pareto.csv", "sweep.csv"):
            if (folder / name).exists():
                table = pd.read_csv(folder / name, keep_default_na=False, na_values=[""])
                for r in table.to_dict("records"):
                    rows.append(r | {"where": f"{folder.name}/{name}", "verified": None})
    statuses = {r["status"] for r in rows}
    assert {"optimal", "unverified"} <= statuses  # the invariant is tested on both
    for r in rows:
        message = "" if r["message"] is None or r["message"] != r["message"] else r["message"]
        if r["status"] == "optimal":  # no message, but what a least-drag cycle is (a fact, not a caveat)
            in_drag = float(r["ct"]) <= 0 and float(r["ct_panel"]) <= 0
            assert message.startswith("drag: ") if in_drag else not message, r
            assert r["converged"] in (True, "True") and r["confirmed"] in (True, "True"), r
            # a relative gain by the model has one by the panel method to set against it
            assert math.isfinite(float(r["gain_panel"])) or not math.isfinite(float(r.get("gain", math.nan))), r
            assert float(r["max_alpha_eff_deg"]) <= top + 1e-6, r
            assert r["verified"] in (None, True), r
        elif r["status"] == "unverified":
            assert message.startswith("not verified: ") or "; not verified: " in message, r
            assert r["verified"] in (None, False), r


def test_every_shipped_front_and_sweep_point_notes_what_its_status_cannot_say():
    """Two ways, over the committed tables: a point's ``notes`` say that its stroke's St is far from
    the nominal if and only if it is (a map's St axis is the nominal one), and that the panel method
    disagrees on the thrust of a confirmed cycle if and only if it does (a map user read ``ct`` as
    the point's thrust where the panel method gave 25-58% less)."""
    from foilopt.ocp.panel_check import THRUST_DISAGREE
    from foilopt.ocp.solve import STROUHAL_NOTE

    seen = {"st": 0, "thrust": 0}
    for folder in sorted((ROOT / "results").iterdir()):
        for name in ("pareto.csv", "sweep.csv"):
            if not (folder / name).exists():
                continue
            table = pd.read_csv(folder / name, keep_default_na=False, na_values=[""])
            nominal = foilopt.Problem.from_toml(ROOT / "problems" / f"{folder.name}.toml").motion.strouhal
            for r in table.to_dict("records"):
                notes = r["notes"] if isinstance(r["notes"], str) else ""
                st = r.get("strouhal", nominal)
                far = math.isfinite(r["achieved_strouhal"]) and abs(r["achieved_strouhal"] / st - 1) > STROUHAL_NOTE
                assert far == ("not the nominal" in notes), (folder.name, name, r["limit"], notes)
                apart = (r["confirmed"] in (True, "True") and r["ct"] > 0
                         and abs(r["ct_panel"] / r["ct"] - 1) > THRUST_DISAGREE)  # fmt: skip
                assert apart == ("disagree on its thrust" in notes), (folder.name, name, r["limit"], notes)
                seen["st"] += far
                seen["thrust"] += apart
    assert seen["st"] and seen["thrust"]  # the invariant is tested on both notes


def test_a_correction_without_the_panel_is_refused_only_where_it_would_run():
    """Only a solve runs the panel correction: a front of a problem made with ``replace(rescore=False)``
    from a file asking for one was refused for it (a cold user), and the error hid their own."""
    from foilopt.model.preconditions import check_problem

    p = foilopt.Problem.from_dict({"limits": {"heave_accel_ratio": 0.9}, "panel": {"correct": 3, "rescore": False}})
    with pytest.raises(foilopt.ProblemError, match=r"\[panel\] correct = 3: expected 0 where \[panel\] rescore"):
        check_problem(p, studies=("solve",))
    check_problem(p, studies=("pareto",))  # no ProblemError
    check_problem(p, studies=("sweep",))
    # and the studies themselves take it (a reviewer: they build an Optimizer, which checked it again)
    q = p.replace(intervals=30)
    assert len(foilopt.pareto(q, points=2, mesh_check=False)) == 2
    assert foilopt.optimize(q, mesh_check=False).has_numbers
