"""foilopt init (a commented template) and --set section.key=value."""

from __future__ import annotations

import dataclasses
import re

import pytest

import foilopt
from foilopt.cli import main
from foilopt.io.schema import SECTIONS, ProblemError, parse_assignment, template


def test_template_is_the_defaults_and_names_every_key(tmp_path):
    text = template("demo")
    path = tmp_path / "demo.toml"
    path.write_text(text)
    expected = foilopt.Problem(name="demo").replace(heave_accel_ratio=0.9)
    assert foilopt.Problem.from_toml(path) == expected
    for sec, cls in SECTIONS.items():
        for f in dataclasses.fields(cls):
            assert re.search(rf"^# {f.name}( \[.*\])?: ", text, re.M), f"[{sec}] {f.name}"
    # uncommented, every default line is valid TOML and gives the same problem
    opened = re.sub(r"^# (\w+ = (?!<unset>).*)$", r"\1", text, flags=re.M)
    opened = opened.replace("studies = [", "# studies = [")
    (tmp_path / "open.toml").write_text(opened)
    assert foilopt.Problem.from_toml(tmp_path / "open.toml") == dataclasses.replace(expected, source="x")


def test_init_writes_once(tmp_path, capsys):
    assert main(["init", "rig", "--dir", str(tmp_path)]) == 0
    assert main(["check", str(tmp_path / "rig.toml")]) == 0
    assert main(["init", "rig", "--dir", str(tmp_path)]) == 2
    assert "exists" in capsys.readouterr().err
    assert main(["init", "bad name", "--dir", str(tmp_path)]) == 2


@pytest.mark.parametrize(
    "text, key, value",
    [("motion.strouhal=0.3", "motion.strouhal", 0.3), ("motion.kinematics=free", "motion.kinematics", "free"),
     ("sweep.strouhal=[0.2, 0.4]", "sweep.strouhal", [0.2, 0.4]), ("panel.rescore=false", "panel.rescore", False),
     ("solver.intervals = 40", "solver.intervals", 40), ('name="x"', "name", "x"),
     ("motion.strouhal=.3", "motion.strouhal", 0.3), ("motion.strouhal=3.", "motion.strouhal", 3.0),
     ("flow.speed=-.5e-1", "flow.speed", -0.05), ("name=1.2.3", "name", "1.2.3"), ("name=3.", "name", "3."),
     ("sweep.strouhal=[.3,.4]", "sweep.strouhal", [0.3, 0.4]), ("sweep.strouhal=[.3, 4e-1]", "sweep.strouhal", [0.3, 0.4]),
     ("sweep.strouhal=[.3, x]", "sweep.strouhal", [0.3, "x"]), ("sweep.strouhal=[.3,.4,]", "sweep.strouhal", [0.3, 0.4])],
)  # fmt: skip
def test_parse_assignment(text, key, value):
    assert parse_assignment(text) == (key, value)


def test_set_overrides_the_file_and_is_validated(tmp_path, capsys):
    path = tmp_path / "p.toml"
    path.write_text("[motion]\nstrouhal = 0.4\n")
    p = foilopt.Problem.from_toml(path, {"motion.strouhal": 0.3, "limits.heave_accel": 6.0})
    assert p.motion.strouhal == 0.3 and p.limits.heave_accel == 6.0
    with pytest.raises(ProblemError, match=r"strouhal = 5: expected a finite number in \[0.001, 2\]"):
        foilopt.Problem.from_toml(path, {"motion.strouhal": 5})
    with pytest.raises(ProblemError, match="unknown key 'speeed' in \\[flow\\]"):
        foilopt.Problem.from_toml(path, {"flow.speeed": 1})
    # in the API's terms, not a --set the notebook user never typed
    with pytest.raises(ProblemError, match=r"p.toml: overrides\['limit.heave_accel'\]: expected section.key") as err:
        foilopt.Problem.from_toml(path, {"limit.heave_accel": 3.0})
    assert "--set" not in str(err.value)
    with pytest.raises(ProblemError, match=r"\(given by overrides\['limits.heave_accel_ratio'\]\)$"):
        foilopt.Problem.from_toml(path, {"limits.heave_accel_ratio": -1})
    capsys.readouterr()
    assert main(["check", str(path), "--set", "motion.strouhal=abc"]) == 2
    err = capsys.readouterr().err
    assert (
        err.count("\n") == 1 and "strouhal = 'abc'" in err and err.strip().endswith("(given by --set motion.strouhal)")
    )
    assert main(["check", str(path), "--set", "name="]) == 2  # no value: says so, and how to drop a key
    assert "--set name=: no value after '='" in capsys.readouterr().err
    assert main(["check", str(path), "--set", "limits.heave_accel_ratio=0.8"]) == 0
    assert "heave_accel = " in capsys.readouterr().out
    assert main(["solve", str(path), "--set", "nosuch", "--out", str(tmp_path)]) == 2


def test_unset_drops_a_key_of_the_file(tmp_path, capsys):
    """A ratio in the file and a limit in SI on the command line are exclusive: --unset drops the
    file's ratio (its default, unset, applies), so the SI limit can be given; an unknown key is one
    line naming --unset. The sentinel survives pickling (workers get the overrides)."""
    import pickle

    from foilopt.io.schema import UNSET

    path = tmp_path / "p.toml"
    path.write_text("[limits]\nheave_accel_ratio = 0.9\n")
    assert main(["check", str(path), "--set", "limits.heave_accel=2.5"]) == 2
    assert "expected no ratio" in capsys.readouterr().err
    assert main(["check", str(path), "--unset", "limits.heave_accel_ratio", "--set", "limits.heave_accel=2.5"]) == 0
    assert "heave_accel = 2.5 m/s^2" in capsys.readouterr().out
    p = foilopt.Problem.from_toml(path, {"limits.heave_accel_ratio": UNSET})
    assert p.limits.heave_accel_ratio is None and p.limits.heave_accel is None
    assert pickle.loads(pickle.dumps(UNSET)) is UNSET
    assert main(["check", str(path), "--unset", "limits.nope"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--unset limits.nope: unknown key 'nope'" in err
