import numpy as np
import pytest

from foilopt.model.profiles import shape

TAU = (np.arange(4000) + 0.5) / 4000


def test_modified_at_beta_one_is_cosine():
    s, ds, dds = shape("modified", 1.0)(TAU)
    c, dc, ddc = shape("cosine")(TAU)
    np.testing.assert_allclose(s, c, atol=1e-13)
    np.testing.assert_allclose(ds, dc, atol=1e-11)
    np.testing.assert_allclose(dds, ddc, atol=1e-9)


def test_modified_tends_to_square():
    sq = shape("square")(TAU)[0]
    errs = [np.mean(np.abs(shape("modified", b)(TAU)[0] - sq)) for b in (0.4, 0.2, 0.1, 0.05)]
    assert all(b < a for a, b in zip(errs, errs[1:], strict=False))
    assert errs[-1] < 0.02
    # outside the steep zones it is exactly square
    b = 0.2
    outside = (np.abs(TAU - 0.25) > b / 4) & (np.abs(TAU - 0.75) > b / 4)
    np.testing.assert_array_equal(shape("modified", b)(TAU[outside])[0], sq[outside])


@pytest.mark.parametrize("beta", [0.1, 0.5, 0.9])
def test_modified_is_continuous_with_continuous_slope(beta):
    shp = shape("modified", beta)
    for _, jump in shp.jumps():
        assert abs(jump[0]) < 1e-12 and abs(jump[1]) < 1e-9
    assert shp.discontinuous_order() == 2


def test_discontinuity_orders():
    assert shape("square").discontinuous_order() == 0
    assert shape("sawtooth").discontinuous_order() == 1
    assert shape("cosine").discontinuous_order() is None


def test_shape_values_match_definitions():
    s = shape("sawtooth")(np.array([0.0, 0.25, 0.5, 0.75]))[0]
    np.testing.assert_allclose(s, [1.0, 0.0, -1.0, 0.0], atol=1e-15)
    s = shape("square")(np.array([0.1, 0.3, 0.8]))[0]
    np.testing.assert_array_equal(s, [1.0, -1.0, 1.0])


def test_derivatives_are_exact():
    shp = shape("modified", 0.6)
    tau = np.linspace(0.11, 0.33, 50)  # inside the first steep zone
    eps = 1e-6
    s, ds, dds = shp(tau)
    fd1 = (shp(tau + eps)[0] - shp(tau - eps)[0]) / (2 * eps)
    fd2 = (shp(tau + eps)[1] - shp(tau - eps)[1]) / (2 * eps)
    np.testing.assert_allclose(ds, fd1, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(dds, fd2, rtol=1e-6, atol=1e-5)


@pytest.mark.parametrize("bad", [0.0, -0.1, 1.5, float("nan"), None])
def test_modified_rejects_bad_beta(bad):
    with pytest.raises(ValueError, match="beta"):
        shape("modified", bad)


def test_unknown_and_misused():
    with pytest.raises(ValueError, match="unknown profile"):
        shape("triangle")
    with pytest.raises(ValueError, match="modified"):
        shape("square", 0.5)


def test_a_profile_s_metrics_say_which_limits_it_breaks():
    """paper-st04 limits the heave acceleration to 0.9 of the harmonic motion's peak: the harmonic
    profile breaks it by exactly 1/0.9 (its peak is exact), the square profile's is unbounded, and
    the baseline the optimiser starts from (the best admissible beta) breaks none."""
    import pickle
    from pathlib import Path

    import foilopt
    from foilopt.model.baseline import best_beta
    from foilopt.ocp.solve import Optimizer

    problem = foilopt.Problem.from_toml(Path(__file__).parents[1] / "problems" / "paper-st04.toml")
    harmonic = foilopt.evaluate(problem, "harmonic")
    rows = harmonic.limit_check().set_index("limit")
    assert rows.loc["heave_accel", "ratio"] == pytest.approx(1 / 0.9, rel=1e-12)
    assert not rows.loc["heave_accel", "within"] and rows.loc["alpha", "within"]
    assert not rows.loc["heave_accel", "sampled"]  # the profile's exact peak, not a spline's
    (line,) = harmonic.broken_limits()
    assert "heave_accel_ratio = 0.9" in line and "11.1% above" in line
    assert "unbounded" in foilopt.evaluate(problem, "square").broken_limits()[0]
    base = best_beta(problem, Optimizer(problem, mesh_check=False).limits)
    assert base.metrics.broken_limits() == []
    assert pickle.loads(pickle.dumps(harmonic)).broken_limits() == [line]  # workers hand metrics back


def test_a_sampled_motion_just_over_a_limit_says_its_spline_can_read_over():
    """An exported optimum at its angle limit, scored back from its samples, read 15.02 deg for 15
    with no word of why (a cold experimentalist); an acceleration's line says a step's overshoot."""
    from foilopt.model.limit_check import broken_limits

    row = {"within": False, "peak": np.radians(15.02), "ratio": 15.02 / 15, "unit": "rad", "sampled": True,
           "limit": "alpha", "splines": True, "key": "[motion] alpha_max_deg", "given": "15 deg"}  # fmt: skip
    (line,) = broken_limits([row])
    assert line.endswith("0.1% above (a spline's peak: a motion at its limit, sampled, can read this little over it)")
    (line,) = broken_limits([{**row, "ratio": 1.05, "peak": np.radians(15.75)}])  # 5% over: no excuse offered
    assert line.endswith("5.0% above")
    (line,) = broken_limits([{**row, "sampled": False}])  # a profile's exact peak
    assert line.endswith("0.1% above")


def test_the_profile_names_are_one_list():
    """The type hint, the CLI's --profile choices and the shapes: a name added to one and not the
    others would be refused, or (before) built silently as modified(beta)."""
    from typing import get_args

    from foilopt.cli import build_parser
    from foilopt.model.profiles import PARAMETRIC, PROFILES, SHAPED_PROFILES, ProfileName

    assert get_args(ProfileName) == PROFILES
    action = next(a for a in build_parser()._subparsers._group_actions[0].choices["evaluate"]._actions
                  if a.dest == "profile")  # fmt: skip
    assert tuple(action.choices) == PROFILES
    for name in SHAPED_PROFILES:
        assert shape(name, 0.5 if name in PARAMETRIC else None).name.startswith(name)


def test_a_family_added_to_the_registry_is_a_profile_everywhere_it_is_named(monkeypatch):
    """docs/extending.md's claim: one entry in FAMILIES makes a profile that evaluate, its checks
    and a baseline's label accept. The added families are the cosine's and modified's own pieces
    under new names, so each must score exactly as the original does."""
    from pathlib import Path

    import foilopt
    import foilopt.model.profiles as profiles
    from foilopt.io.schema import ProblemError
    from foilopt.model.baseline import baseline_label

    added = {
        "cosine2": profiles.Family("cosine2", profiles.FAMILIES["cosine"].pieces),
        "smooth": profiles.Family("smooth", profiles.FAMILIES["modified"].pieces, "slope factor", (0.0, 1.0)),
    }
    for name, fam in added.items():
        monkeypatch.setitem(profiles.FAMILIES, name, fam)
    problem = foilopt.Problem.from_toml(Path(__file__).parents[1] / "problems" / "paper-st04.toml")
    assert foilopt.evaluate(problem, "cosine2").ct == foilopt.evaluate(problem, "cosine").ct
    assert foilopt.evaluate(problem, "smooth", 0.4).ct == foilopt.evaluate(problem, "modified", 0.4).ct
    assert shape("smooth", 0.4).name == "smooth(0.4)" and baseline_label("smooth", 0.41234, 1.0) == "smooth(0.4123)"
    with pytest.raises(ProblemError, match=r"beta = 1.5: expected the smooth profile's slope factor, in \(0, 1\]"):
        foilopt.evaluate(problem, "smooth", 1.5)
    with pytest.raises(
        ProblemError,
        match=r"beta = 0.4: expected unset for the cosine2 profile \(only modified and smooth take a beta\)",
    ):
        foilopt.evaluate(problem, "cosine2", 0.4)


def test_a_family_s_parameter_range_is_open_below_and_closed_above():
    fam = profiles_module().FAMILIES["modified"]
    assert fam.admits(1.0) and fam.admits(1e-9) and fam.admits(np.float64(0.5))
    for bad in (0.0, 1.0 + 1e-12, -0.5, float("nan"), float("inf"), True, "0.5", None):
        assert not fam.admits(bad), bad
    square = profiles_module().FAMILIES["square"]
    assert square.admits(None) and not square.admits(0.5)


def test_parameter_of_drops_a_table_s_nan_beta_for_a_profile_without_one():
    from foilopt.model.profiles import parameter_of

    assert parameter_of("harmonic", float("nan")) is None and parameter_of("modified", 0.3) == 0.3
    with pytest.raises(ValueError, match="unknown profile 'tri'"):
        parameter_of("tri", None)


def profiles_module():
    import foilopt.model.profiles as profiles

    return profiles
