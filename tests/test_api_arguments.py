"""The Python API's own arguments (a notebook's mistakes): checked before any work, a wrong type a
TypeError, a wrong value one ProblemError line; NumPy's scalars taken as Python's. Found by a user
trying the API cold."""

import math

import numpy as np
import pytest

import foilopt
from foilopt.io.schema import ProblemError

FAST = {"solver": {"intervals": 30}, "panel": {"rescore": False}, "limits": {"heave_accel_ratio": 0.9}}


@pytest.fixture(scope="module")
def problem():
    return foilopt.Problem.from_dict(FAST)


@pytest.mark.parametrize(
    ("call", "needle"),
    [
        (lambda p: foilopt.optimize("problems/paper-st04.toml"), "foilopt.Problem.from_toml(path)"),
        (lambda p: foilopt.optimize({"motion": {}}), "foilopt.Problem.from_dict(d)"),
        (lambda p: foilopt.pareto(42), "expected a foilopt.Problem"),
        (lambda p: foilopt.evaluate("x.toml", "harmonic"), "expected a foilopt.Problem"),
        (lambda p: foilopt.optimize(p, mesh_check="no"), "mesh_check = 'no': expected True or False"),
        (lambda p: foilopt.optimize(p, rescore=1), "rescore = 1: expected True, False or None"),
        (lambda p: foilopt.optimize(p, mesh_chek=False), "did you mean 'mesh_check'?"),
        (lambda p: foilopt.optimize(p, intervals=60), "unexpected keyword 'intervals'"),
        (lambda p: foilopt.optimize(p, alpha_eff=0.5), "the [limits] key is 'alpha_eff_max_deg', in deg"),
        (lambda p: foilopt.pareto(p, show_progress="yes"), "show_progress = 'yes'"),
        (lambda p: foilopt.sweep(p, mesh_check=None), "mesh_check = None: expected True or False"),
        # a misspelt keyword of any public call: the nearest one and the ones it takes
        (lambda p: foilopt.pareto(p, point=3), "pareto: unexpected keyword 'point' (did you mean 'points'?)"),
        (lambda p: foilopt.sweep(p, job=2), "sweep: unexpected keyword 'job' (did you mean 'jobs'?): expected jobs,"),
        (lambda p: foilopt.evaluate(p, "modified", bta=1.0), "did you mean 'beta'?): expected profile, beta, scale"),
        (lambda p: foilopt.smallest_limit_for(p, 1.0, limt="heave"), "did you mean 'limit'?"),
        (lambda p: foilopt.crosscheck(p, xyz=1), "crosscheck: unexpected keyword 'xyz': expected solution,"),
        (lambda p: foilopt.optimize(p, on_step="print"), "optimize: on_step = 'print': expected a function"),
        (
            lambda p: foilopt.profile_study(p, show_progres=True),
            "profile_study: unexpected keyword 'show_progres' (did you mean 'show_progress'?)",
        ),
    ],
)
def test_a_wrong_type_is_a_type_error_naming_the_call(problem, call, needle):
    with pytest.raises(TypeError) as err:
        call(problem)
    assert needle in str(err.value) and "\n" not in str(err.value), str(err.value)


@pytest.mark.parametrize(
    ("kwargs", "needle"),
    [
        ({"limits": [3.0, 0.0]}, "limits hold 0.0: expected a list of finite numbers > 0 (m/s^2)"),
        ({"limits": [3.0, -1.0]}, "limits hold -1.0"),
        ({"limits": [3.0, float("nan")]}, "limits hold nan"),
        ({"limits": 3.0}, "limits = 3.0: expected a list"),
        ({"limits": ["3.0"]}, "limits hold '3.0'"),
        ({"limits": []}, "limits has 0 values"),
        ({"points": 1}, "points = 1: expected an integer in [2, 10000]"),
        ({"points": 0}, "points = 0"),
        ({"jobs": 0}, "jobs = 0: expected an integer >= 1"),
        ({"jobs": -1}, "jobs = -1"),
        ({"jobs": 1.5}, "jobs = 1.5"),
        ({"limits": [3.0], "panel_every": 0}, "panel_every = 0"),
        ({"limits": [3.0], "panel_every": -5}, "panel_every = -5"),
        ({"channel": "heeve"}, "channel = 'heeve': expected one of heave, pitch"),
        # the acceleration by its [limits] name is the channel (the limits then in its unit, m/s^2)
        ({"channel": "heave_accel", "limits": [3.0, -1.0]}, "limits hold -1.0: expected a list of finite numbers > 0 (m/s^2)"),
        ({"channel": "pitch_accel", "limits": [3.0]}, "a limit the optimiser decides: the pitch is prescribed"),
    ],
)  # fmt: skip
def test_a_front_refuses_bad_arguments_before_any_work(problem, kwargs, needle):
    with pytest.raises(ProblemError) as err:
        foilopt.pareto(problem, mesh_check=False, **kwargs)
    assert needle in str(err.value) and "\n" not in str(err.value), str(err.value)


def test_a_sweep_refuses_jobs_0(problem):
    with pytest.raises(ProblemError, match="jobs = 0"):
        foilopt.sweep(problem, jobs=0)


def test_numpy_scalars_are_taken_as_python_ones(problem):
    """A notebook's loop over np.arange gives numpy.int64: an integer all the same (and
    numpy.float64 is no integer)."""
    p = problem.replace(intervals=np.int64(32), rescore=np.bool_(False))
    assert p.solver.intervals == 32 and type(p.solver.intervals) is int and p.panel.rescore is False
    with pytest.raises(ProblemError, match="expected an integer"):
        problem.replace(intervals=np.float64(32.0))
    front = foilopt.pareto(p, limits=np.array([3.0, 2.5]), jobs=np.int64(1), mesh_check=np.bool_(False))
    assert list(front.limit) == [3.0, 2.5] and (front.status == "unverified").all()


def test_a_crosscheck_refuses_another_cases_solution(problem):
    sol = foilopt.optimize(problem, mesh_check=False)
    with pytest.raises(ProblemError) as err:
        foilopt.crosscheck(problem.replace(strouhal=0.3), sol)
    assert "the solution is of another case ([motion] strouhal = 0.4 there, 0.3 here)" in str(err.value)
    with pytest.raises(TypeError, match="expected a foilopt.Solution"):
        foilopt.crosscheck(problem, "solution")


def test_what_was_not_checked_is_said_in_the_notes(problem):
    """An optimal status without the mesh check or the panel re-score says which was skipped, in its
    notes and in its message (a notebook user reading status and message saw nothing amiss): it is
    not verified."""
    sol = foilopt.optimize(problem, mesh_check=False, rescore=False)
    assert sol.status == "unverified" and not sol.success and not sol.verified
    assert sol.message == sol.caveat and sol.message.startswith("not verified: its mesh was not checked"), sol.message
    assert "; not re-scored by the panel method: the gain is the quasi-steady model's alone" in sol.message
    assert any("no mesh check (mesh_check = False)" in n and "N = 30" in n for n in sol.notes), sol.notes
    assert any("not re-scored by the panel method (rescore = False)" in n for n in sol.notes), sol.notes


def test_a_front_says_what_its_limit_is_and_its_plot_reads_it(problem):
    """A front's table names its limit, unit and reference peak (the limit ratio's denominator), and
    the plot takes them from it; a plot labelled with another quantity is refused."""
    from foilopt import plots
    from foilopt.studies.pareto import family_curve

    front = foilopt.pareto(problem, limits=[3.0, 2.5], mesh_check=False)
    assert front.attrs["limit"] == "heave" and front.attrs["limit_unit"] == "m/s^2"
    m = problem.motion  # the harmonic heave's peak acceleration h0 omega^2, omega = 2 pi St U / (2 h0)
    h0 = m.heave_amplitude * problem.foil.chord
    assert front.attrs["reference_peak"] == pytest.approx(h0 * (math.pi * m.strouhal * problem.flow.speed / h0) ** 2)
    assert (front.limit / front.attrs["reference_peak"]).to_numpy() == pytest.approx(
        front.limit_ratio.to_numpy(), rel=1e-12
    )
    curve, named = family_curve(problem, "heave", betas=8)
    assert plots.pareto_front(front, curve, named, problem).axes  # channel and peak from the front
    with pytest.raises(ValueError, match="channel = 'heave_force': the front was traced against 'heave'"):
        plots.pareto_front(front, curve, named, problem, "heave_force", 1.0)


def test_a_sweep_map_picks_its_axes_as_the_cli_does():
    """axes=None: [sweep] map_axes, else the first two that vary (here from the committed sweep);
    a table that varies one axis has no map."""
    from pathlib import Path

    import pandas as pd

    from foilopt import plots
    from foilopt.studies.sweep import map_axes

    root = Path(__file__).parents[1]
    spec = foilopt.Problem.from_toml(root / "problems" / "sweep-st-limit.toml").to_dict()
    table = pd.read_csv(root / "results" / "sweep-st-limit" / "sweep.csv")
    for axes in (["heave_accel_ratio", "strouhal"], None):  # the file's, then the first two that vary
        problem = foilopt.Problem.from_dict({**spec, "sweep": {**spec["sweep"], "map_axes": axes}})
        x, y = map_axes(problem, table)
        assert [x, y] == (axes or ["strouhal", "heave_accel_ratio"])
        fig = plots.sweep_map(table, None, problem)
        assert (fig.axes[0].get_xlabel(), fig.axes[0].get_ylabel()) == (x, y)
    one = table[table[y] == table[y].iloc[0]]
    with pytest.raises(ValueError, match="fewer than two"):
        plots.sweep_map(one, None, problem)
    # One axis varies: the gain against it, each line's points the table's gains in %, in its order.
    from foilopt.studies.sweep import varying_axes

    (axis,) = varying_axes(one)
    fig = plots.sweep_line(one, axis, problem)
    drawn = [line for line in fig.axes[0].get_lines() if line.get_linestyle() == "-" and len(line.get_xdata()) > 2]
    ordered = one.sort_values(axis)
    np.testing.assert_allclose(drawn[0].get_xdata(), ordered[axis])
    np.testing.assert_allclose(drawn[0].get_ydata(), 100 * ordered.gain)
    np.testing.assert_allclose(drawn[1].get_ydata(), 100 * ordered.gain_panel)


def test_a_cache_dir_that_cannot_be_a_folder_is_one_line_before_any_work(problem, tmp_path):
    in_the_way = tmp_path / "cache"
    in_the_way.write_text("not a folder")
    with pytest.raises(ProblemError) as err:
        foilopt.pareto(problem, limits=[3.0], mesh_check=False, cache_dir=str(in_the_way))
    assert str(err.value) == (
        f"cache_dir = {str(in_the_way)!r}: expected a folder that can be made and written "
        "(a file of that name is in the way)"
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cache"]


@pytest.mark.parametrize(
    ("args", "kwargs", "needle"),
    [
        (("sqare",), {}, "evaluate: profile = 'sqare': expected one of harmonic, square"),
        (("modified",), {}, "evaluate: beta = unset: expected the modified profile's slope factor, in (0, 1]"),
        (("modified",), {"beta": 2}, "evaluate: beta = 2: expected the modified profile's slope factor"),
        (("modified",), {"beta": float("nan")}, "evaluate: beta = nan: expected"),
        (("square",), {"beta": 0.5}, "evaluate: beta = 0.5: expected unset for the square profile"),
    ],
)
def test_evaluate_refuses_a_bad_profile_or_beta_in_one_line(problem, args, kwargs, needle):
    with pytest.raises(ProblemError) as err:
        foilopt.evaluate(problem, *args, **kwargs)
    assert needle in str(err.value) and "\n" not in str(err.value), str(err.value)


def test_the_correction_loop_refuses_a_start_it_cannot_use(problem):
    """A reviewer passed the optimum of St = 0.3 to the St = 0.4 loop: it reported a panel gain of
    +54% where its own start gives +2%. Another case's, another model's, other limits' or an
    un-re-scored optimum is one ProblemError line before any work; a wrong type a TypeError."""
    other = foilopt.optimize(problem.replace(strouhal=0.3), mesh_check=False)
    with pytest.raises(ProblemError, match=r"the solution is of another case \(\[motion\] strouhal = 0.3 there"):
        foilopt.panel_corrected(problem, model_optimum=other)
    looser = foilopt.optimize(problem, mesh_check=False, rescore=True, heave_accel_ratio=1.2)
    with pytest.raises(ProblemError, match="model_optimum is solved with other limits than these"):
        foilopt.panel_corrected(problem, model_optimum=looser)
    unsteady = foilopt.optimize(problem.replace(forces="unsteady"), mesh_check=False, rescore=True)
    with pytest.raises(ProblemError, match=r"\[model\] forces = 'unsteady' there, 'quasi-steady' here"):
        foilopt.panel_corrected(problem, model_optimum=unsteady)
    coarse = foilopt.optimize(problem.replace(panels=40), mesh_check=False, rescore=True)
    with pytest.raises(ProblemError, match=r"re-scored with \[panel\] panels = 40 there, 120 here"):
        foilopt.panel_corrected(problem, model_optimum=coarse)
    plain = foilopt.optimize(problem, mesh_check=False)  # FAST: rescore = false
    with pytest.raises(ProblemError, match="model_optimum is not re-scored by the panel method"):
        foilopt.panel_corrected(problem, model_optimum=plain)
    with pytest.raises(TypeError, match=r"limits = \{'heave_accel': 3.0\}: expected a solution's .limits or None"):
        foilopt.panel_corrected(problem, limits={"heave_accel": 3.0})
    for kw, needle in (({"radius": -1.0}, "radius = -1.0: expected a finite number > 0"),
                       ({"iterations": -1}, "iterations = -1: expected an integer >= 0"),
                       ({"min_radius": 0.5}, "min_radius = 0.5: expected at most radius = 0.2")):  # fmt: skip
        with pytest.raises(ProblemError, match=needle):
            foilopt.panel_corrected(problem, **kw)


def test_a_cycle_plot_of_a_solution_without_a_cycle_says_so(problem):
    """An infeasible solution has no trajectory: its plots and set-points refuse it in one line
    naming the status (a reviewer's finding: AttributeError on None)."""
    import foilopt.plots as fp

    inf = foilopt.optimize(problem, heave_accel_ratio=0.1, mesh_check=False)
    assert inf.status == "infeasible"
    for call, needle in ((lambda: fp.cycle(inf, {}), "plots.cycle: the solution is infeasible"),
                         (lambda: fp.forces(inf), "plots.forces: the solution is infeasible"),
                         (inf.setpoints, "the solution is infeasible and has no cycle to export")):  # fmt: skip
        with pytest.raises(ValueError, match=needle) as err:
            call()
        assert "\n" not in str(err.value)


@pytest.mark.parametrize(
    ("overrides", "si", "ratio"),
    [
        ({"heave_accel": None, "heave_accel_ratio": 0.5}, None, 0.5),
        ({"heave_accel": 2.0, "heave_accel_ratio": None}, 2.0, None),
        ({"heave_accel_ratio": None, "heave_accel": 2.0}, 2.0, None),
        ({"heave_accel": 2.0}, 2.0, None),
        ({"heave_accel_ratio": None}, None, None),
        ({"heave_accel": None}, None, None),  # the problem's ratio goes too: None removes the limit
    ],
)
def test_an_override_with_none_for_the_other_of_a_pair_is_taken(problem, overrides, si, ratio):
    """None removes a limit; beside its pair's value it is no conflict (a reviewer's 'expected no
    ratio when heave_accel = None is given'), and it never removes the value given with it."""
    from foilopt.model.limits import with_limits

    lim = with_limits(problem, **overrides).limits
    assert (lim.heave_accel, lim.heave_accel_ratio) == (si, ratio)


def test_evaluate_refuses_a_bad_scale_in_one_line(problem):
    for scale in ("1", 0, 1.5, float("nan"), True):
        with pytest.raises(ProblemError, match=r"evaluate: scale = .*: expected a number in \(0, 1\]"):
            foilopt.evaluate(problem, "harmonic", scale=scale)


def test_a_front_takes_the_files_pareto_section():
    """foilopt.pareto() draws the front [pareto] asks for, as `foilopt pareto` does (a reviewer's
    finding: 40 points of heave acceleration for a rig file's 20 of heave force); arguments win."""
    from .conftest import ROOT

    rig = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04-rig.toml")
    assert (rig.pareto.points, rig.pareto.limit) == (20, "heave_force")
    rig = rig.replace(intervals=24, rescore=False, points=3)
    front = foilopt.pareto(rig, mesh_check=False)
    assert len(front) == 3 and front.attrs["limit"] == "heave_force" and front.attrs["limit_unit"] == "N"
    front = foilopt.pareto(rig, mesh_check=False, points=2, channel="heave")
    assert len(front) == 2 and front.attrs["limit"] == "heave"


@pytest.mark.parametrize(("kwargs", "needle"), [
    ({"channel": "heave_acel"}, "channel = 'heave_acel': expected one of heave, pitch"),  # heave_accel is heave
    ({"channel": 3}, "channel = 3: expected one of heave, pitch"),
    ({"channel": "heave", "betas": 0}, "betas = 0: expected an integer in [2, 10000]"),
    ({"channel": "heave", "betas": 2.5}, "betas = 2.5: expected an integer in [2, 10000]"),
])  # fmt: skip
def test_a_family_curve_refuses_a_bad_channel_or_betas(problem, kwargs, needle):
    """Any unknown name once drew theta0 as an acceleration peak (a reviewer's finding)."""
    with pytest.raises(ProblemError) as err:
        foilopt.family_curve(problem, **kwargs)
    assert needle in str(err.value) and "\n" not in str(err.value)


def test_a_bad_value_given_by_a_call_is_blamed_on_the_call_not_the_file():
    """optimize(p, heave_accel=-1.0) said '<file>: [limits] heave_accel = -1.0', a value the file does
    not hold; replace() the same; and the ratio that excludes an SI limit now says how to drop it."""
    from pathlib import Path

    p = foilopt.Problem.from_toml(Path(__file__).parents[1] / "problems" / "paper-st04-unsteady.toml")
    with pytest.raises(ProblemError, match=r"heave_accel = -1.0: expected .* \(given as heave_accel=-1.0\)$"):
        foilopt.optimize(p, heave_accel=-1.0)
    with pytest.raises(ProblemError, match=r"strouhal = 9: expected .* \(given by replace\(strouhal=9\)\)$"):
        p.replace(strouhal=9)
    with pytest.raises(
        ProblemError, match=r"keep one of the two: .* heave_accel_ratio=None or heave_accel=None in repl"
    ):
        p.replace(heave_accel=3.0)
    assert p.replace(heave_accel=3.0, heave_accel_ratio=None).limits.heave_accel == 3.0
    from foilopt.model.limits import with_limits

    with pytest.raises(ProblemError, match=r"\(given as pitch_amplitude=-1.0\)$"):  # in rad, as given: not its deg
        with_limits(p, pitch_amplitude=-1.0)


def test_a_ratio_set_over_a_files_si_limit_is_told_how_to_drop_the_files_one(tmp_path):
    """A user's file holds heave_accel = 3.0; --set limits.heave_accel_ratio=0.8 was refused with
    'drop the ratio: --unset limits.heave_accel_ratio', the key they had just set, and following it
    was refused again. The line names both; the one that keeps their ratio works."""
    from pathlib import Path

    from foilopt.io.schema import UNSET

    src = (Path(__file__).parents[1] / "problems" / "paper-st04-unsteady.toml").read_text()
    lines = [ln for ln in src.splitlines() if not ln.startswith("heave_accel_ratio")]
    path = tmp_path / "auv.toml"
    path.write_text("\n".join(lines).replace("[limits]", "[limits]\nheave_accel = 3.0") + "\n")
    assert foilopt.Problem.from_toml(path).limits.heave_accel == 3.0
    with pytest.raises(ProblemError) as info:
        foilopt.Problem.from_toml(path, {"limits.heave_accel_ratio": 0.8}, cli=True)
    assert "--unset limits.heave_accel;" in str(info.value) and "\n" not in str(info.value)
    kept = foilopt.Problem.from_toml(path, {"limits.heave_accel": UNSET, "limits.heave_accel_ratio": 0.8}, cli=True)
    assert (kept.limits.heave_accel, kept.limits.heave_accel_ratio) == (None, 0.8)


def test_smallest_limit_takes_a_channel_or_its_limit_and_refuses_the_rest_in_one_line():
    """It raised ValueError "goal 'min-pitch-accel': ..." (an internal name) for a prescribed channel,
    and took 'heave' but not 'heave_accel', the name smallest_limit_for takes."""
    p = foilopt.Problem.from_dict({"solver": {"intervals": 30}})  # pitch-harmonic: the pitch is prescribed
    assert foilopt.smallest_limit(p, "heave_accel") == pytest.approx(foilopt.smallest_limit(p, "heave"), rel=1e-12)
    with pytest.raises(ProblemError, match=r"channel_name = 'pitch': expected a channel the optimiser decides: the "
                       "pitch is prescribed in pitch-harmonic mode"):  # fmt: skip
        foilopt.smallest_limit(p, "pitch")
    with pytest.raises(ProblemError, match=r"channel_name = 'heave_acel': expected 'heave' or 'pitch'"):
        foilopt.smallest_limit(p, "heave_acel")
    with pytest.raises(TypeError, match="got int"):
        foilopt.smallest_limit(p, 3)


def test_pareto_refuses_points_with_limits_and_exports_nofront():
    """points was dropped without a word where limits were given; NoFront, in pareto's Raises, was not
    reachable as foilopt.NoFront."""
    p = foilopt.Problem.from_dict({"solver": {"intervals": 20}, "panel": {"rescore": False}})
    with pytest.raises(ProblemError, match=r"pareto: points = 5 and limits: expected one of the two"):
        foilopt.pareto(p, limits=[3.0, 2.0], points=5, mesh_check=False)
    assert issubclass(foilopt.NoFront, RuntimeError) and foilopt.NoFront.__module__ == "foilopt.studies.pareto"


def test_sizing_takes_an_acceleration_by_a_fronts_name_too(problem):
    """``limit="heave"`` (as a front's channel) is heave_accel: past the name check to the next one."""
    for name in ("heave", "heave_accel"):
        with pytest.raises(ProblemError, match=r"ct = 'x': expected a finite thrust coefficient"):
            foilopt.smallest_limit_for(problem, ct="x", limit=name)
    with pytest.raises(ProblemError, match=r"limit = 'heave_jerk': expected one of heave_accel, pitch_accel, "):
        foilopt.smallest_limit_for(problem, ct=1.0, limit="heave_jerk")


def test_evaluate_motion_refuses_a_model_name_before_it_looks_at_the_samples():
    """A user's evaluate_motion(p, t, h, theta, model="Panel") on raw noisy samples gave the
    samples' warnings first, then the ValueError; now the error alone, and the right name scores."""
    import warnings

    problem = foilopt.Problem.from_dict({"panel": {"rescore": False}})
    period = 1.0 / (
        problem.motion.strouhal * problem.flow.speed / (2 * problem.motion.heave_amplitude * problem.foil.chord)
    )
    t = np.linspace(0.0, period, 400, endpoint=False)
    rng = np.random.default_rng(0)
    h = 0.75 * problem.foil.chord * np.sin(2 * np.pi * t / period) + 5e-5 * rng.standard_normal(t.size)
    theta = 0.5 * np.sin(2 * np.pi * t / period + np.pi / 2)
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        with pytest.raises(ValueError, match=r"^model = 'Panel': expected one of quasi-steady, unsteady, panel"):
            foilopt.evaluate_motion(problem, t, h, theta, model="Panel")
    assert not seen
    with pytest.warns(UserWarning):  # the same samples are noisy enough to be noted, and scored
        assert np.isfinite(foilopt.evaluate_motion(problem, t, h, theta, model="unsteady").ct)
