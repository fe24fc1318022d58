"""Every error path of the problem schema: one line naming file, key, value and expectation."""

import dataclasses

import pytest

import foilopt
from foilopt.io.schema import KEY_SECTION, SECTIONS, Problem, ProblemError, key_table

from .conftest import ROOT


def err(data) -> str:
    with pytest.raises(ProblemError) as exc:
        Problem.from_dict(data, source="case.toml")
    msg = str(exc.value)
    assert "\n" not in msg and msg.startswith("case.toml: ")
    return msg


def test_defaults_are_the_paper_case():
    p = Problem()
    assert (p.flow.speed, p.foil.chord, p.motion.strouhal, p.motion.heave_amplitude) == (0.4, 0.1, 0.4, 0.75)
    assert p.foil.pivot == pytest.approx(1 / 3)
    assert Problem.from_dict({}) == p


def test_shipped_files_are_valid():
    files = sorted((ROOT / "problems").glob("*.toml"))
    assert files
    for f in files:
        p = Problem.from_toml(f)
        assert p.name == f.stem


def test_roundtrip_and_replace():
    p = Problem.from_toml(ROOT / "problems" / "paper-st04.toml")
    assert Problem.from_dict(p.to_dict()) == p
    q = p.replace(strouhal=0.3, name="other")
    assert (q.motion.strouhal, q.name, p.motion.strouhal) == (0.3, "other", 0.4)
    with pytest.raises(ProblemError, match="strouhal = -1"):
        p.replace(strouhal=-1)
    with pytest.raises(ProblemError, match="unknown key 'nope'"):
        p.replace(nope=1)
    with pytest.raises(ProblemError, match=r"unknown key 'strouhl' in replace\(\) \(did you mean 'strouhal'\?\)"):
        p.replace(strouhl=0.3)


def test_key_names_are_unique_and_documented():
    """Every key is reachable as section.key; bare names are unique outside [sweep]."""
    n_fields = sum(len(dataclasses.fields(c)) for c in SECTIONS.values())
    assert len([k for k in KEY_SECTION if "." in k]) == n_fields
    bare = [f.name for sec, c in SECTIONS.items() if sec != "sweep" for f in dataclasses.fields(c)]
    assert len(bare) == len(set(bare))
    for row in key_table():
        assert row["unit"] and row["meaning"] and row["accepts"]


@pytest.mark.parametrize(
    ("data", "needle"),
    [
        ({"flow": {"speed": "fast"}}, "[flow] speed = 'fast': expected a finite number in [0.001, 100] (m/s)"),
        ({"foil": {"mass": "2 kg"}}, "[foil] mass = '2 kg': expected a finite number in [0, 1e+06] (kg)"),
        ({"motion": {"strouhal": "x"}}, "[motion] strouhal = 'x': expected a finite number in [0.001, 2]"),
        ({"flow": {"speed": 0.0}}, "[flow] speed = 0.0: expected a finite number in [0.001, 100]"),
        ({"flow": {"speed": -2}}, "[flow] speed = -2"),
        ({"flow": {"speed": float("nan")}}, "[flow] speed = nan"),
        ({"flow": {"density": float("inf")}}, "[flow] density = inf"),
        ({"flow": {"speed": True}}, "[flow] speed = True"),
        ({"flow": {"sped": 0.4}}, "[flow] unknown key 'sped': expected one of speed, density"),
        ({"flwo": {"speed": 0.4}}, "unknown section [flwo]"),
        ({"colour": "red"}, "unknown key 'colour'"),
        ({"flow": 3}, "flow = 3: expected a section [flow]"),
        ({"motion": {"kinematics": "wiggle"}}, "[motion] kinematics = 'wiggle': expected one of \"pitch-harmonic\""),
        ({"motion": {"alpha_max_deg": 90.0}}, "[motion] alpha_max_deg = 90.0: expected a finite number in (0, 90)"),
        ({"motion": {"alpha_max_deg": 0}}, "alpha_max_deg = 0"),
        ({"foil": {"pivot": 1.5}}, "[foil] pivot = 1.5: expected a finite number in [0, 1]"),
        ({"model": {"theodorsen": "exact"}}, "[model] theodorsen = 'exact'"),
        ({"model": {"samples": 1001}}, "[model] samples = 1001: expected an integer in [8, 2e+06], a multiple of 4"),
        (
            {"model": {"samples": 400.0}},
            "[model] samples = 400.0: expected an integer in [8, 2e+06], a multiple of 4 (cells): write 400, not 400.0",
        ),
        ({"model": {"samples": 400.5}}, "[model] samples = 400.5: expected an integer in [8, 2e+06], a multiple of 4"),
        ({"profiles": {"strouhal_min": 0.5, "strouhal_max": 0.4}}, "[profiles] strouhal_max = 0.4"),
        ({"name": "../evil"}, "name = '../evil'"),
        ({"name": 7}, "name = 7"),
        ({"studies": ["everything"]}, "studies = ['everything']"),
        ({"studies": "profiles"}, "studies = 'profiles'"),
        ({"sweep": {"strouhal": [0.3, 0.4], "map_axes": ["strouhal", "strouhal"]}}, "two different axis names"),
        (
            {"sweep": {"strouhal": [0.3, 0.4], "alpha_max_deg": [20.0], "map_axes": ["strouhal", "alpha_max_deg"]}},
            "(alpha_max_deg takes one; those that vary: strouhal)",
        ),
        (
            {"sweep": {"strouhal": [0.3, 0.3], "map_axes": ["strouhal", "heave_amplitude"]}},
            "(strouhal takes one; those that vary: none)",
        ),
    ],
)
def test_schema_errors(data, needle):
    assert needle in err(data)


def test_an_integer_written_as_a_float_is_told_how_to_write_it_only_where_it_would_pass():
    assert err({"model": {"samples": 400.0}}).endswith("write 400, not 400.0 (a number with a point or exponent is "
                                                       "not an integer)")  # fmt: skip
    assert err({"model": {"samples": 1001.0}}).endswith("a multiple of 4 (cells)")  # 1001 is wrong too: no hint


def test_not_a_table():
    with pytest.raises(ProblemError, match="expected a table"):
        Problem.from_dict([1, 2])  # type: ignore[arg-type]


def test_toml_errors(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("name = \n")
    with pytest.raises(ProblemError, match="bad.toml: not valid TOML"):
        Problem.from_toml(bad)
    with pytest.raises(ProblemError, match="missing.toml: cannot read"):
        Problem.from_toml(tmp_path / "missing.toml")
    nan = tmp_path / "nan.toml"
    nan.write_text("[motion]\nstrouhal = nan\n")
    with pytest.raises(ProblemError, match=r"nan.toml: \[motion\] strouhal = nan: expected a finite number"):
        Problem.from_toml(nan)


def test_public_api_names():
    for name in ("Problem", "evaluate", "ProblemError"):
        assert hasattr(foilopt, name)


def test_public_api_is_documented():
    """help(foilopt.X) is enough: every public function documents its parameters (with units)."""
    import inspect

    for name in foilopt.__all__:
        obj = getattr(foilopt, name)
        if name.startswith("__"):
            continue
        doc = inspect.getdoc(obj) or ""
        assert len(doc) > 40, name
        if inspect.isfunction(obj):
            assert "Parameters" in doc and "Returns" in doc, name
    assert "m/s^2" in inspect.getdoc(foilopt.optimize)


def test_a_file_without_a_name_takes_its_own(tmp_path):
    """A file without ``name`` wrote into results/paper-st04/, over the shipped results (a cold
    user's find): it takes the file's name; a file name that is no folder name is one line."""
    (tmp_path / "mine.toml").write_text("[limits]\nheave_accel_ratio = 0.9\n")
    assert foilopt.Problem.from_toml(tmp_path / "mine.toml").name == "mine"
    assert foilopt.Problem.from_toml(tmp_path / "mine.toml", {"name": "other"}).name == "other"
    (tmp_path / "my rig.toml").write_text("")
    with pytest.raises(ProblemError, match=r"my rig.toml: name = unset: expected a name for the results folder"):
        foilopt.Problem.from_toml(tmp_path / "my rig.toml")
    assert foilopt.Problem.from_dict({}).name == "paper-st04"  # a dict has no file name: the paper case's
