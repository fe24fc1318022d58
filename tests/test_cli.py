"""The command line end to end, as a user runs it."""

import dataclasses
import json
import re

import numpy as np
import pandas as pd
import pytest

from .conftest import ROOT, run_cli, run_cli_process

SMALL = """
name = "small"
[motion]
strouhal = 0.3
[model]
samples = 400
[profiles]
strouhal_min = 0.2
strouhal_max = 0.6
strouhal_points = 3
beta_points = 5
"""


def test_profiles_end_to_end(tmp_path):
    f = tmp_path / "small.toml"
    f.write_text(SMALL)
    proc = run_cli("profiles", str(f), "--out", str(tmp_path / "res"))
    assert proc.returncode == 0, proc.stderr
    folder = tmp_path / "res" / "small"
    for name in ("profiles.csv", "beta_map.csv", "table1.csv", "validation.csv", "fig10.png", "fig9.png", "fig5.png"):
        assert (folder / name).stat().st_size > 0, name
    df = pd.read_csv(folder / "profiles.csv")
    assert sorted(df.profile.unique()) == ["cosine", "harmonic", "modified", "sawtooth", "square"]
    assert len(df) == 3 * 5
    t1 = pd.read_csv(folder / "table1.csv")
    np.testing.assert_allclose(t1.ct_ratio, 0.9, atol=1e-8)  # the largest beta sits on the 10% line
    assert "Table 1 beta" in proc.stderr
    line = next(x for x in proc.stderr.splitlines() if x.startswith("  CT, models vs experiments"))
    assert all(name in line for name in ("quasi-steady (the problem's) +", "unsteady +", "panel (120 panels) +",
                                         "panel (240 panels) +"))  # fmt: skip
    assert not list(folder.rglob("*.tmp"))  # no temporary files left behind


def test_profiles_compares_with_experiments_only_at_their_conditions(tmp_path):
    f = tmp_path / "other.toml"
    f.write_text(SMALL.replace('name = "small"', 'name = "other"\n[foil]\nchord = 0.1').replace(
        "[motion]\n", "[motion]\nheave_amplitude = 1.0\n"))  # fmt: skip
    proc = run_cli("profiles", str(f), "--out", str(tmp_path / "res"))
    assert proc.returncode == 0, proc.stderr
    assert "model vs experiments: not compared" in proc.stderr and "models vs experiments (" not in proc.stderr


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("[flow]\nspeed = -1\n", "[flow] speed = -1: expected"),
        ("[foil]\nchord = 'big'\n", "[foil] chord = 'big'"),
        ("[motion]\nstrouhal = inf\n", "[motion] strouhal = inf"),
        ("[model]\ncolour = 1\n", "[model] unknown key 'colour'"),
        ("name = ", "not valid TOML"),
        (
            "[motion]\nalpha_max_deg = 30.0\n[profiles]\nstrouhal_max = 2.0\nstrouhal_points = 3\n",
            "at St = 1.1: pitch-harmonic mode needs theta0 + alpha_max < 90 deg",
        ),
    ],
)
def test_bad_file_one_line_exit_2_nothing_written(tmp_path, text, needle):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    out = tmp_path / "res"
    proc = run_cli("profiles", str(f), "--out", str(out))
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0] and "Traceback" not in proc.stderr
    assert str(f) in lines[0]
    assert not out.exists()


def test_missing_file(tmp_path):
    proc = run_cli("profiles", str(tmp_path / "nope.toml"))
    assert proc.returncode == 2 and "cannot read" in proc.stderr and "Traceback" not in proc.stderr


def test_keys_lists_every_key():
    proc = run_cli("keys")
    assert proc.returncode == 0
    for key in ("[flow] speed", "[motion] heave_amplitude", "[model] theodorsen", "[profiles] thrust_loss"):
        assert key in proc.stdout


def test_the_clis_spelled_out_limit_names_are_the_fronts():
    """cli.py spells them out so that --help imports no numerical code; they must not drift."""
    from foilopt.cli import SWEPT_ALIAS_NAMES, SWEPT_NAMES
    from foilopt.studies.swept import SWEPT, SWEPT_ALIASES

    assert SWEPT_NAMES == tuple(SWEPT) and SWEPT_ALIAS_NAMES == tuple(SWEPT_ALIASES)
    assert set(SWEPT_ALIASES.values()) <= set(SWEPT)


def test_a_files_pareto_limit_takes_the_accelerations_limits_names_too(paper):
    """``[pareto] limit`` takes what ``--limit`` takes; a file's alias names the same front."""
    from foilopt.io.schema import ParetoSection
    from foilopt.studies.pareto import default_channel
    from foilopt.studies.swept import SWEPT, SWEPT_ALIASES

    (limit,) = (f for f in dataclasses.fields(ParetoSection) if f.name == "limit")
    assert set(limit.metadata["choices"]) == {"auto", *SWEPT, *SWEPT_ALIASES}
    assert default_channel(paper.replace(**{"pareto.limit": "heave_accel"})) == "heave"
    heave_harmonic = paper.replace(kinematics="heave-harmonic", **{"pareto.limit": "pitch_accel"})
    assert default_channel(heave_harmonic) == "pitch"
    # family_curve, which draws the front's family, takes the same names
    from foilopt.studies.pareto import family_curve

    alias, name = family_curve(paper, "heave_accel", betas=3)[0], family_curve(paper, "heave", betas=3)[0]
    assert alias.equals(name) and (alias.peak > 0).all()
    # by default the front's own: heave here, pitch in heave-harmonic mode (a cold user had to find it)
    assert family_curve(paper, betas=3)[0].equals(name)
    assert family_curve(heave_harmonic, betas=3)[0].equals(family_curve(heave_harmonic, "pitch", betas=3)[0])
    auto = paper.replace(kinematics="heave-harmonic")  # [pareto] limit = "auto": pitch in this mode
    assert auto.pareto.limit == "auto"
    assert family_curve(auto, betas=3)[0].equals(family_curve(auto, "pitch", betas=3)[0])


def test_console_script_help():
    proc = run_cli_process("--help")  # a real process: the entry point itself
    assert proc.returncode == 0 and "profiles" in proc.stdout
    from foilopt.cli import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK

    # the exit statuses the help lists are the ones the command returns
    status = proc.stdout.split("exit status:")[1]
    for code, phrase in ((EXIT_OK, "every result optimal"), (EXIT_FAILED, "a result is not optimal"),
                         (EXIT_BAD_INPUT, "bad input"), (EXIT_INTERRUPTED, "interrupted")):  # fmt: skip
        assert re.search(rf"^  {code} +{phrase}", status, re.M), (code, status)


def _compare_tables(a: pd.DataFrame, b: pd.DataFrame) -> None:
    assert list(a.columns) == list(b.columns) and len(a) == len(b)
    for col in a.columns:
        if col in ("solve_time", "total_time", "run_time"):  # wall times differ run to run
            continue
        if a[col].dtype.kind in "fi":
            np.testing.assert_allclose(a[col], b[col], rtol=1e-9, atol=1e-12, err_msg=col)
        else:  # text (status, message, ...): empty cells are NaN on both sides
            assert (a[col].fillna("").astype(str) == b[col].fillna("").astype(str)).all(), col


@pytest.mark.slow
def test_committed_results_are_reproduced(regenerated):
    """A fresh ``foilopt regenerate`` gives the committed tables under results/."""
    committed = ROOT / "results"
    fresh_csvs = sorted(p.relative_to(regenerated) for p in regenerated.rglob("*.csv"))
    assert fresh_csvs, "regenerate wrote nothing"
    committed_csvs = sorted(p.relative_to(committed) for p in committed.rglob("*.csv") if p.parent != committed)
    assert fresh_csvs == committed_csvs
    for rel in fresh_csvs:
        _compare_tables(pd.read_csv(regenerated / rel), pd.read_csv(committed / rel))
    for rel in fresh_csvs:
        for png in (regenerated / rel).parent.glob("*.png"):
            assert (committed / png.relative_to(regenerated)).exists()
    fresh_json = sorted(p.relative_to(regenerated) for p in regenerated.rglob("*.json"))
    assert fresh_json == sorted(p.relative_to(committed) for p in committed.rglob("*.json") if p.parent != committed)
    timing = {"solve_time", "total_time", "run_time"}
    for rel in fresh_json:
        a = json.loads((regenerated / rel).read_text())
        b = json.loads((committed / rel).read_text())
        assert a.keys() == b.keys()
        for key in a.keys() - timing:
            if isinstance(a[key], float):
                assert a[key] == pytest.approx(b[key], rel=1e-9, abs=1e-12), (rel, key)
            elif key not in ("foilopt_version", "casadi_version"):
                assert a[key] == b[key], (rel, key)


def test_readme_key_table_is_current():
    from foilopt.io.schema import key_table_markdown

    text = (ROOT / "README.md").read_text()
    block = text.split("<!-- keys:begin")[1].split("<!-- keys:end -->")[0]
    assert key_table_markdown() in block


SOLVE = """
name = "tiny"
[panel]
rescore = false
[limits]
heave_accel_ratio = 0.9
[solver]
intervals = 40
"""


def test_solve_end_to_end(tmp_path):
    f = tmp_path / "tiny.toml"
    f.write_text(SOLVE)
    proc = run_cli("solve", str(f), "--out", str(tmp_path))
    assert proc.returncode == 1 and "solve: unverified: not verified: not re-scored by the panel method" in proc.stderr
    for phase in ("build", "baseline", "solve", "verify"):
        assert f"solve: {phase}" in proc.stderr
    folder = tmp_path / "tiny"
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["status"] == "unverified" and summary["problem"]["solver"]["intervals"] == 40
    assert summary["casadi_version"] and summary["foilopt_version"]
    for key in ("ct", "cp", "efficiency", "intervals", "achieved_strouhal", "baseline_beta", "baseline_scale",
                "baseline_ct", "gain", "max_violation", "objective_dense", "mesh_change", "converged", "d_ct",
                "checks", "iterations", "solve_time"):  # fmt: skip
        assert key in summary, key
    tr = pd.read_csv(folder / "trajectory.csv")
    assert list(tr.columns) == ["t", "h", "hdot", "hddot", "theta", "thetadot", "thetaddot", "alpha",
                                "thrust", "lateral", "moment", "power", "heave_force", "pitch_torque",
                                "heave_power", "pitch_power"]  # fmt: skip
    assert set(summary["trajectory_units"]) == set(tr.columns)
    assert summary["actuators"]["peak_heave_force"] > 0 and summary["baseline_actuators"]["mean_thrust"] > 0
    assert (folder / "forces.png").stat().st_size > 10_000
    assert len(tr) == summary["intervals"] * 20 and summary["intervals"] >= 40
    assert (folder / "cycle.png").stat().st_size > 10_000
    # optimal but not re-scored: the first line says so, once; the panel line says it did not run
    assert "solve: unverified: not verified: not re-scored by the panel method" in proc.stderr
    assert proc.stderr.count("not re-scored") == 1 and "panel method: not run ([panel] rescore = false)" in proc.stderr
    # a thrust gain can cost efficiency (a researcher found it only in summary.json): the line gives both
    line = next(x for x in proc.stderr.splitlines() if x.startswith("solve: unverified"))
    assert f"{summary['efficiency']:.4f}" in line and f"{summary['baseline_efficiency']:.4f}" in line, line
    assert summary["efficiency"] != summary["baseline_efficiency"]


def test_a_solve_gives_the_drives_peaks_with_the_panel_methods_loads(tmp_path):
    """Re-scored by the panel method, a solve's summary and console give the drives' peaks with its
    fluid loads, the optimum's and the baseline's, beside the NLP model's (a towing-tank user found
    only the model's 12.3 N where the panel method's loads give 16.8 N). With no moving parts the
    heave drive carries the fluid's lateral force alone: its peak is the span times the panel
    method's largest |lateral|, sampled at four times its steps (a second route: the peak between
    steps by the spline, against the samples; PANEL_LOAD_TOL's resolution)."""
    from foilopt import Problem
    from foilopt.model.scoring import score_trajectory

    f = tmp_path / "tiny.toml"
    f.write_text(SOLVE.replace("rescore = false", "rescore = true"))
    proc = run_cli("solve", str(f), "--out", str(tmp_path))
    summary = json.loads((tmp_path / "tiny" / "summary.json").read_text())
    peaks, base = summary["load_peaks_panel"], summary["baseline_load_peaks_panel"]
    assert summary["load_peaks_panel_units"] == {"heave_force": "N", "pitch_torque": "N m", "heave_power": "W",
                                                 "pitch_power": "W"}  # fmt: skip
    problem = Problem.from_toml(f)
    tr = pd.read_csv(tmp_path / "tiny" / "trajectory.csv")
    lateral = score_trajectory(problem.replace(steps=4 * problem.panel.steps), tr, "panel").loads["lateral"]
    assert peaks["heave_force"] == pytest.approx(problem.foil.span * float(np.max(np.abs(lateral))), rel=0.01)
    assert peaks["heave_force"] != pytest.approx(summary["actuators"]["peak_heave_force"], rel=0.01)  # another model
    line = next(x for x in proc.stderr.splitlines() if x.startswith("  with the panel method's fluid loads"))
    assert f"peak heave force {peaks['heave_force']:.4g} N (baseline {base['heave_force']:.4g} N)" in line, line
    line = next(x for x in proc.stderr.splitlines() if x.startswith("  actuators"))
    assert "by the quasi-steady model's fluid loads" in line and "(baseline " in line, line
    # the headroom (time_at_limits, tested against a harmonic's arcsine share): the written cycle's, at
    # the limit the file gives, with the baseline's beside it
    from foilopt.model.evaluate import reference_of
    from foilopt.model.limit_check import time_at_limits
    from foilopt.model.limits import resolve_limits

    limits = resolve_limits(problem, reference_of(problem))
    on, near = time_at_limits(tr, limits)["heave_accel"]
    line = next(x for x in proc.stderr.splitlines() if x.startswith("  time on the limits"))
    assert f"heave_accel ({limits.heave_accel:.4g} m/s^2) {on:.0%} / {near:.0%} (baseline " in line, line
    assert on > 0.2  # an optimum under an acceleration limit rides it


def test_solve_infeasible_exits_1_with_reason(tmp_path):
    f = tmp_path / "tight.toml"
    f.write_text(SOLVE.replace("0.9", "0.1").replace('"tiny"', '"tight"'))
    proc = run_cli("solve", str(f), "--out", str(tmp_path), "--quiet")
    assert proc.returncode == 1
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "infeasible" in lines[0] and "below the smallest" in lines[0]
    assert json.loads((tmp_path / "tight" / "summary.json").read_text())["status"] == "infeasible"
    assert not (tmp_path / "tight" / "trajectory.csv").exists()


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        (
            '[motion]\nkinematics = "free"\n[limits]\nheave_accel = 3.0\n',
            "[limits] pitch_accel = unset: expected a pitch",
        ),
        (
            "[limits]\nheave_accel = 3.0\nheave_accel_ratio = 0.9\n",
            "[limits] heave_accel_ratio = 0.9: expected no ratio",
        ),
        ('[solver]\nscheme = "gauss"\n', "[solver] scheme = 'gauss'"),
        ("[solver]\nintervals = 2\n", "[solver] intervals = 2"),
        ('[objective]\nmaximize = "efficiency"\n', "[objective] min_ct = unset: expected a CT floor"),
        ("[limits]\nheave_accel = -1.0\n", "[limits] heave_accel = -1.0"),
        (  # the panel correction starts from the panel's scores
            "[limits]\nheave_accel_ratio = 0.9\n[panel]\nrescore = false\ncorrect = 3\n",
            "[panel] correct = 3: expected 0 where [panel] rescore = false",
        ),
    ],
)
def test_solve_bad_file(tmp_path, text, needle):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    proc = run_cli("solve", str(f), "--out", str(tmp_path / "res"))
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0] and str(f) in lines[0]
    assert not (tmp_path / "res").exists()


def test_readme_results_table_is_current():
    """The README's results table is what ``foilopt report`` prints for the committed results."""
    from foilopt.studies.report import results_table

    text = (ROOT / "README.md").read_text()
    block = text.split("<!-- results:begin")[1].split("<!-- results:end -->")[0]
    assert results_table(ROOT / "results") in block


def test_readme_sweeps_table_is_current():
    """The README's sweeps table is what ``foilopt report`` prints for the committed sweeps, and
    its sentence below counts the points the panel method confirms (``confirmed`` in sweep.csv)."""
    from foilopt.studies.report import sweeps_table

    text = (ROOT / "README.md").read_text()
    block = text.split("<!-- sweeps:begin")[1].split("<!-- sweeps:end -->")[0]
    assert sweeps_table(ROOT / "results") in block
    confirmed = [int(pd.read_csv(ROOT / "results" / name / "sweep.csv").confirmed.sum())
                 for name in ("sweep-st-limit", "sweep-st-limit-unsteady")]  # fmt: skip
    assert f"confirms a gain at {confirmed[0]} of the 30" in text and f"unsteady model, at {confirmed[1]}." in text
    for name in ("sweep-st-limit", "sweep-st-limit-unsteady"):  # "larger than the panel method's median"
        table = pd.read_csv(ROOT / "results" / name / "sweep.csv")
        assert table.gain.median() > table.gain_panel.median()


def test_the_sweeps_table_counts_each_status_and_takes_medians(tmp_path):
    from foilopt.studies.report import sweeps_table

    assert sweeps_table(tmp_path) == ""
    (tmp_path / "s").mkdir()
    pd.DataFrame({"status": ["optimal", "unconfirmed", "unconfirmed", "infeasible", "unconverged"],
                  "gain": [0.1, 0.2, 0.3, float("nan"), 0.5],
                  "gain_panel": [0.05, -0.1, float("nan"), float("nan"), float("nan")]}).to_csv(tmp_path / "s" / "sweep.csv")  # fmt: skip
    (row,) = [line for line in sweeps_table(tmp_path).splitlines() if line.startswith("| `s`")]
    assert row == "| `s` | - | 5 | 1 | 0 | 2 | 2 | +20.0% | -2.5% (2) |"  # the unconverged 0.5 left out


def test_every_committed_optimum_buys_its_thrust_with_efficiency_as_the_readme_says():
    """The README says so below its results table; a regenerate that changed it must change the README."""
    rows = [json.loads(p.read_text()) for p in sorted((ROOT / "results").glob("*/summary.json"))]
    scored = [
        d for d in rows if d.get("efficiency_panel") is not None and d.get("baseline_efficiency_panel") is not None
    ]
    assert len(scored) == len(rows) >= 10
    assert all(d["efficiency_panel"] < d["baseline_efficiency_panel"] for d in scored)


def test_readme_validation_table_is_current():
    """The README's table of the force models against the measurements is what ``foilopt report``
    prints from the committed profile study at the experiments' conditions."""
    from foilopt.studies.report import validation_table

    table = validation_table(ROOT / "results")
    assert table.count("| CT |") == 5 and table.count("| efficiency |") == 5
    # each model's mean error (what `foilopt profiles` and fig5.png quote) is the mean of its rows' errors
    for q in ("CT", "efficiency"):
        rows = [line for line in table.splitlines() if line.startswith(f"| {q} |")]
        each = np.array([[float(x) for x in re.findall(r"\(([+-][0-9.]+)%\)", line)] for line in rows])
        mean = re.search(rf"\| {q}: mean error over the digitised points \|[ |]*(.*) \|$", table, re.M).group(1)
        assert np.allclose([float(x.rstrip("%")) for x in mean.split(" | ")], each.mean(axis=0), atol=0.06)
    block = (ROOT / "README.md").read_text().split("<!-- validation:begin")[1].split("<!-- validation:end -->")[0]
    assert table in block


def test_readme_python_blocks_run(tmp_path, monkeypatch):
    """Every ```python block of the README runs, in order, from the repository root."""
    import re

    import matplotlib

    matplotlib.use("Agg")
    text = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert len(blocks) >= 2
    monkeypatch.chdir(ROOT)
    namespace: dict = {}
    for block in blocks:
        exec(compile(block, "README.md", "exec"), namespace)  # noqa: S102
    # the rig at 8 N: the quasi-steady model's loads meet it, the panel method's break it (14.75 N)
    sol = namespace["sol"]
    assert sol.status == "unconfirmed" and sol.message.startswith("the panel method's loads break heave_force = 8 N")
    assert sol.confirmed is False and sol.gain_panel > 0  # the gain holds; the loads do not


def test_no_admissible_cycle_is_a_status_for_solve_and_pareto(tmp_path):
    """A heave-rate limit no cycle can meet: one line, exit 1, no traceback, for both commands."""
    f = tmp_path / "z.toml"
    f.write_text(
        'name = "z"\n[limits]\nheave_accel_ratio = 1.0\nheave_rate = 0.001\n[solver]\nintervals = 30\n'
    )  # no cycle
    for command in ("solve", "pareto"):
        proc = run_cli(command, str(f), "--out", str(tmp_path / "res"), "--quiet")
        lines = proc.stderr.strip().splitlines()
        assert proc.returncode == 1 and len(lines) == 1 and "no admissible cycle" in lines[0], (command, proc.stderr)
    assert not (tmp_path / "res" / "z" / "pareto.csv").exists()
    assert json.loads((tmp_path / "res" / "z" / "pareto.json").read_text())["status"] == "infeasible"


def test_a_front_whose_minimum_peak_nlp_fails_is_failed_not_infeasible(tmp_path):
    """The minimum-peak NLP stopped by max_iter says nothing about the limits (a cold user's find:
    the front was called infeasible where its smallest limit is 0.82 m/s^2): status failed, Ipopt's
    status in the message."""
    proc = run_cli("pareto", str(ROOT / "problems" / "paper-st04.toml"), "--points", "2", "--set",
                   "solver.intervals=40", "--set", "solver.max_iter=2", "--set", "name=maxit2", "--out",
                   str(tmp_path), "--quiet")  # fmt: skip
    assert proc.returncode == 1 and len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    meta = json.loads((tmp_path / "maxit2" / "pareto.json").read_text())
    assert meta["status"] == "failed" and "Maximum_Iterations_Exceeded" in meta["message"]
    assert "no admissible cycle" not in meta["message"]
    # solve, where its start needs that NLP (no baseline meets a limit this tight): the same verdict
    proc = run_cli("solve", str(ROOT / "problems" / "paper-st04.toml"), "--set", "solver.intervals=30", "--set",
                   "solver.max_iter=3", "--set", "limits.heave_accel_ratio=0.2", "--set", "name=maxit3", "--out",
                   str(tmp_path), "--quiet")  # fmt: skip
    summary = json.loads((tmp_path / "maxit3" / "summary.json").read_text())
    assert proc.returncode == 1 and summary["status"] == "failed", proc.stderr
    assert "failed: the smallest limit is unknown" in summary["message"] and "no admissible" not in summary["message"]


def test_every_committed_table_has_its_units_beside_it():
    """Each study's JSON names the unit of every column of its CSVs (a cold user found pareto.json
    with the swept limit's unit alone): the committed files, as regenerate writes them."""
    from foilopt.studies.units import units_of

    tables = {"pareto.json": ["pareto.csv"], "sweep.json": ["sweep.csv"], "evaluate.json": ["evaluate.csv"],
              "crosscheck.json": ["crosscheck.csv"]}  # fmt: skip
    seen = 0
    for folder in sorted((ROOT / "results").iterdir()):
        for meta_name, csvs in tables.items():
            if not (folder / meta_name).exists():
                continue
            meta = json.loads((folder / meta_name).read_text())
            for name in csvs:
                columns = list(pd.read_csv(folder / name, nrows=0).columns)
                assert list(meta["units"]) == columns, (folder.name, name)
                seen += 1
            if "limit_unit" in meta:
                assert meta["units"]["limit"] == meta["limit_unit"] and meta["limit_unit"] in meta["units"]["slope"]
        if (folder / "profiles.json").exists():
            units = json.loads((folder / "profiles.json").read_text())["units"]
            for name, declared in units.items():
                assert list(declared) == list(pd.read_csv(folder / name, nrows=0).columns), (folder.name, name)
                seen += 1
        if (folder / "corrected.json").exists():
            declared = json.loads((folder / "corrected.json").read_text())["trajectory_units"]
            assert list(declared) == list(pd.read_csv(folder / "corrected.csv", nrows=0).columns)
            seen += 1
    assert seen >= 20
    # every column a front, a sweep or a crosscheck can have, whether or not a shipped file has it
    from foilopt.io.schema import SWEEP_AXES
    from foilopt.studies.chains import FRONT_COLUMNS
    from foilopt.studies.crosscheck import COLUMNS

    units_of(pd.DataFrame(columns=[*FRONT_COLUMNS, "smallest_limit", *SWEEP_AXES, "swept_limit", *COLUMNS]), "N")
    with pytest.raises(KeyError, match="no unit declared for the columns \\['furlongs'\\]"):
        units_of(pd.DataFrame({"ct": [1.0], "furlongs": [2.0]}))


def test_a_sweep_of_one_axis_draws_a_line_and_of_one_point_nothing(tmp_path):
    """sweep.png was silently missing where one axis varies (a cold user's find): the gain against
    it; a single grid point draws nothing and says so, and only without --quiet."""
    base = 'name = "{}"\n[solver]\nintervals = 30\n[panel]\nrescore = false\n[limits]\nheave_accel_ratio = 1.0\n'
    f = tmp_path / "line.toml"
    f.write_text(base.format("line") + "[sweep]\nstrouhal = [0.3, 0.4]\n")
    proc = run_cli("sweep", str(f), "--out", str(tmp_path), "--no-mesh-check", "--quiet")
    assert proc.returncode == 1 and (tmp_path / "line" / "sweep.png").stat().st_size > 10_000, proc.stderr
    f = tmp_path / "dot.toml"
    f.write_text(base.format("dot") + "[sweep]\nstrouhal = [0.3]\n")
    loud = run_cli("sweep", str(f), "--out", str(tmp_path), "--no-mesh-check")
    assert loud.returncode == 1 and "one grid point: no sweep.png drawn" in loud.stderr  # 1: unverified
    assert not (tmp_path / "dot" / "sweep.png").exists()
    quiet = run_cli("sweep", str(f), "--out", str(tmp_path), "--no-mesh-check", "--quiet")
    assert quiet.returncode == 1 and "no sweep.png drawn" not in quiet.stderr
    assert quiet.stderr.strip().startswith("sweep: 1 points: 1 unverified")  # exit 1 always says why


def test_the_summary_line_counts_the_backward_pass():
    from foilopt.cli import backward_counts

    table = pd.DataFrame({"restarted_from": [np.nan, 2.6, 2.5, np.nan], "beaten_by": [2.4, np.nan, np.nan, np.nan]})
    assert backward_counts(table) == ("; 2 re-solved from a tighter point's cycle (restarted_from)"
                                      "; 1 beaten by a tighter point (beaten_by)")  # fmt: skip
    assert backward_counts(table.iloc[3:]) == ""


def test_the_summary_line_gives_the_gain_in_ct_and_the_panel_s_verdicts():
    """The largest gain is the largest in CT (a relative one is huge over a baseline near CT = 0),
    among converged optima only (optimal and unverified), with its status, and the line counts what
    the panel method confirmed."""
    from foilopt.cli import front_gains

    table = pd.DataFrame({"status": ["optimal", "unverified", "unverified", "unconfirmed"], "limit": [3.0, 2.0, 1.0, 0.5],
                          "ct": [1.2, 0.60, -0.2, 0.9], "baseline_ct": [1.0, 0.001, np.nan, 0.1],
                          "gain": [0.2, 599.0, np.nan, 8.0], "confirmed": [True, np.nan, np.nan, False],
                          "max_alpha_eff_deg": [25.0, 40.0, 40.0, 40.0]})  # fmt: skip
    assert front_gains(table, "m/s^2") == (
        "largest gain over beta (optimal and unverified points) CT +0.5990, absolute (0.0010 to 0.6000), at 2 m/s^2 "
        "(unverified: the model's alone: not re-scored); the panel method confirmed 1 of 3 optimal and unverified "
        "points (2 not re-scored or without a baseline)"
    )
    table.loc[1, "confirmed"] = True  # the same point, re-scored and confirmed: the headline says so
    assert (
        "CT +0.5990, absolute (0.0010 to 0.6000), at 2 m/s^2 (unverified: confirmed by the panel method)"
        in front_gains(table, "m/s^2")
    )
    # ... and how many confirmations lie beyond the measured effective angles (the panel method's alone)
    assert (
        "confirmed 2 of 3 optimal and unverified points, 1 of them at effective angles beyond the measured motions' 30.7 deg (1 "
        in (front_gains(table, "m/s^2"))
    )
    assert "beyond" not in front_gains(table.drop(columns="max_alpha_eff_deg"), "m/s^2")  # a table of before it
    assert front_gains(table.iloc[2:3], "N") == "no optimal or unverified point with a baseline"


def test_a_solve_s_files_are_one_set(tmp_path, monkeypatch):
    """A solve replaces its whole set of files or none: an earlier run's file it does not write
    goes (a panel correction's), an interrupt before the last file is written leaves the earlier
    set as it was, and a file that cannot be written is one line, exit 2, nothing replaced."""
    from foilopt import plots

    f = tmp_path / "tiny.toml"
    f.write_text(SOLVE)
    folder = tmp_path / "tiny"
    folder.mkdir()
    (folder / "corrected.json").write_text("{}")  # an earlier run's panel correction
    assert run_cli("solve", str(f), "--out", str(tmp_path), "--quiet").returncode == 1  # unverified: not re-scored
    assert not (folder / "corrected.json").exists()
    names = ("summary.json", "trajectory.csv", "cycle.png", "forces.png")
    before = {n: (folder / n).read_bytes() for n in names}

    def interrupted(*args, **kwargs):  # Ctrl-C while the last figure renders
        raise KeyboardInterrupt

    monkeypatch.setattr(plots, "forces", interrupted)
    proc = run_cli("solve", str(f), "--out", str(tmp_path), "--quiet", "--set", "motion.strouhal=0.35")
    assert proc.returncode == 130 and "interrupted" in proc.stderr
    # a changed problem under the file's own name replaces that file's results: said, even with --quiet
    assert "warning: --set/--unset change the problem but not its name" in proc.stderr
    assert {n: (folder / n).read_bytes() for n in names} == before
    monkeypatch.undo()

    (folder / "trajectory.csv").unlink()
    (folder / "trajectory.csv").mkdir()  # a folder in the way of one file
    proc = run_cli(
        "solve", str(f), "--out", str(tmp_path), "--quiet", "--set", "motion.strouhal=0.35", "--set", "name=tiny"
    )  # named: no warning that it replaces the file's own
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1 and "trajectory.csv: cannot write it" in lines[0], proc.stderr
    assert {n: (folder / n).read_bytes() for n in names if n != "trajectory.csv"} == {
        n: v for n, v in before.items() if n != "trajectory.csv"
    }
    assert not list(folder.glob(".*.tmp"))


def test_an_interrupt_while_a_result_set_is_renamed_waits_for_the_last_file(tmp_path, monkeypatch):
    """The renames of a set are not cut short: the interrupt is raised after the last one."""
    import pandas as pd

    from foilopt import interrupt
    from foilopt.io import results

    files = results.ResultFiles(tmp_path, ("a.csv", "b.json", "c.json"))
    files.csv("a.csv", pd.DataFrame({"x": [1.0]}))
    files.json("b.json", {"y": 2})
    real = results.os.replace
    calls = []

    def replace(src, dst):
        calls.append(dst)
        if len(calls) == 1:
            interrupt.request()  # a signal arriving between the renames
        real(src, dst)

    monkeypatch.setattr(results.os, "replace", replace)
    monkeypatch.setattr(interrupt, "_requested", False)  # the request below is this test's alone
    (tmp_path / "c.json").write_text("{}")  # the study's, not written this time: removed
    with interrupt.handled(), pytest.raises(KeyboardInterrupt):
        files.commit()
    assert len(calls) == 2 and (tmp_path / "a.csv").exists() and (tmp_path / "b.json").read_text().startswith("{")
    assert not (tmp_path / "c.json").exists() and not list(tmp_path.glob(".*.tmp"))
    with pytest.raises(ValueError, match="not one of this study's files"):
        files.json("d.json", {})


def test_crosscheck_exits_1_when_its_optimum_is_not_verified(tmp_path):
    """paper-st04's quasi-steady optimum is worse than its baseline by the panel method (MODEL.md
    section 7): the crosscheck's own panel rows say so, its status is unconfirmed, and the exit
    status is 1 with that line, as for every command whose result is not optimal."""
    f = tmp_path / "cc.toml"
    f.write_text(SOLVE.replace('"tiny"', '"cc"').replace("rescore = false", "rescore = true"))
    proc = run_cli("solve", str(f), "--out", str(tmp_path), "--quiet")  # quiet, yet exit 1 says why
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 1 and len(lines) == 1 and lines[0].startswith(f"{f}: unconfirmed: the panel method")
    proc = run_cli("crosscheck", str(f), "--out", str(tmp_path), "--quiet")
    table = pd.read_csv(tmp_path / "cc" / "crosscheck.csv")
    panel = table[table.model == "panel"].set_index("kind").ct
    assert panel["optimum"] < panel["baseline"]
    # square outranks the optimum by every model, but its accelerations are unbounded; the harmonic
    # motion's peak is 1/0.9 of the limit (heave_accel_ratio = 0.9): the table says both break it
    within = table.groupby("motion").within_limits.all()
    kind = table.groupby("motion").kind.first()
    assert within[kind == "optimum"].all() and within[kind == "baseline"].all()
    assert not within["square"] and not within["harmonic"]
    assert proc.returncode == 1, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("crosscheck: the optimum is unconfirmed: the panel method"), lines


def test_a_result_set_never_removes_a_folder(tmp_path):
    """A folder named like one of the study's files this run does not write is not the study's: it stays."""
    from foilopt.io import results

    (tmp_path / "b.json").mkdir()
    files = results.ResultFiles(tmp_path, ("a.json", "b.json"))
    files.json("a.json", {"x": 1})
    files.commit()
    assert (tmp_path / "a.json").is_file() and (tmp_path / "b.json").is_dir()


def test_a_rename_that_fails_midway_puts_the_earlier_set_back(tmp_path, monkeypatch):
    """An immutable file (say) stops the renames at the last one: the two before it are undone (an
    earlier version back, a file new in this set removed), one line says so, and no temporary
    file or second name is left."""
    from foilopt.io import results

    for name, text in (("a.json", "old a"), ("c.json", "old c")):
        (tmp_path / name).write_text(text)
    real = results.os.replace

    def replace(src, dst):
        if str(dst).endswith("c.json") and ".old." not in str(src):
            raise PermissionError(1, "Operation not permitted")
        real(src, dst)

    monkeypatch.setattr(results.os, "replace", replace)
    files = results.ResultFiles(tmp_path, ("a.json", "b.json", "c.json"))
    for name in ("a.json", "b.json", "c.json"):
        files.json(name, {"new": name})
    with pytest.raises(results.ResultsNotWritten, match=r"c.json: cannot replace it .*no result file was replaced"):
        files.commit()
    assert (tmp_path / "a.json").read_text() == "old a" and (tmp_path / "c.json").read_text() == "old c"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.json", "c.json"]


def test_an_interrupt_that_a_c_callback_turned_into_a_system_error_is_still_an_interrupt():
    """A signal landing while NumPy converts a CasADi matrix (CI saw it once, after a solve) comes
    back as a SystemError caused by the handler's KeyboardInterrupt: it is an interrupt (exit 130,
    one line), and a SystemError of another cause stays one."""
    from foilopt import interrupt

    with pytest.raises(KeyboardInterrupt), interrupt.handled():
        try:
            interrupt.request()  # outside a solve: raises at once
        except KeyboardInterrupt as exc:
            raise SystemError("<function DM.__array__> returned a result with an exception set") from exc
    with pytest.raises(SystemError), interrupt.handled():
        raise SystemError("not ours")


def test_a_front_without_the_mesh_check_says_so_on_its_summary_line(tmp_path):
    """Its points could pass every check but the mesh's: the line says the mesh error is not
    estimated (the table's ``converged`` is empty); with the check, the line does not say it."""
    f = tmp_path / "f.toml"
    f.write_text('name = "f"\n[solver]\nintervals = 24\n[panel]\nrescore = false\n')
    lines = {}
    for extra in ([], ["--no-mesh-check"]):
        proc = run_cli("pareto", str(f), "--points", "3", "--out", str(tmp_path / "out"), *extra)
        assert proc.returncode == 1, proc.stderr  # not re-scored: no point optimal
        lines[bool(extra)] = [line for line in proc.stderr.splitlines() if line.startswith("pareto: ")][-1]
    assert "no mesh check (--no-mesh-check): no point's mesh error is estimated" in lines[True]
    assert "mesh check" not in lines[False]
    table = pd.read_csv(tmp_path / "out" / "f" / "pareto.csv")
    assert table.converged.isna().all()


def test_a_report_of_a_folder_without_solve_results_says_its_table_is_empty(tmp_path):
    (tmp_path / "a-front").mkdir()  # a pareto run's folder: no summary.json
    proc = run_cli("report", "--out", str(tmp_path))
    assert proc.returncode == 0
    assert f"report: no solve results under {tmp_path}" in proc.stderr
    assert proc.stdout.count("\n| ") == 1  # the header row only


@pytest.mark.parametrize(
    "args, says",
    [
        (("export", "problems/paper-st04.toml", "--rate", "abc"), "argument --rate: invalid float value: 'abc'"),
        (("pareto", "problems/paper-st04.toml", "--points", "x"), "argument --points: invalid int value: 'x'"),
        (("solve",), "the following arguments are required: file"),
        (("bogus",), "invalid choice: 'bogus'"),
    ],
)
def test_a_malformed_command_line_is_one_line_and_exit_2(args, says, tmp_path):
    """Like every other bad input: one line naming what was wrong and where the usage is, no
    usage block, exit 2, and nothing written."""
    proc = run_cli(*args, "--out", str(tmp_path)) if args[0] != "bogus" else run_cli(*args)
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1, proc.stderr
    assert says in lines[0] and lines[0].endswith("-h)") and "usage:" not in proc.stderr
    assert not any(tmp_path.iterdir())
