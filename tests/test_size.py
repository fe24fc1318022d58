"""The inverse question: the smallest limit for a thrust target, against forward solves."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

import foilopt
from foilopt.cli import main
from foilopt.model.evaluate import reference_of
from foilopt.ocp.size import smallest_limit_for

ROOT = Path(__file__).parents[1]

P = foilopt.Problem().replace(intervals=60, rescore=False)


def test_size_inverts_a_forward_solve():
    """Size for the CT a forward solve gives at 2.5 m/s^2: the answer is 2.5 m/s^2, and forward
    solves just below and above it fall short of and reach the target."""
    forward = foilopt.optimize(P, heave_accel=2.5)
    assert forward.status == "unverified"
    sz = smallest_limit_for(P, forward.ct, "heave_accel")
    assert sz.status == "optimal", sz.message
    assert sz.value == pytest.approx(2.5, rel=2e-3)
    tol = P.solver.mesh_tol * forward.ct
    assert foilopt.optimize(P, heave_accel=0.98 * sz.value).ct < forward.ct - tol / 10
    assert foilopt.optimize(P, heave_accel=1.02 * sz.value).ct >= forward.ct
    assert sz.ratio == pytest.approx(sz.value / reference_of(P).heave_accel)
    # its forward solve's status is unverified (no panel re-score): its message says why (a tank user saw none)
    assert sz.forward_status == "unverified" and "not re-scored by the panel method" in sz.forward_message


def test_a_target_that_does_not_bind_gives_the_smallest_admissible_peak():
    """CT >= -1 holds for every admissible cycle here: the answer is the smallest peak any cycle
    needs (the minimum-peak NLP's on the same mesh, solved here again from its own start), not a
    limit a smaller one "may" beat."""
    from foilopt.ocp.solve import smallest_limit

    sz = smallest_limit_for(P, -1.0, "heave_accel")
    assert sz.status == "optimal" and sz.message.startswith("CT >= -1 does not bind"), sz.message
    assert sz.value == pytest.approx(smallest_limit(P.replace(intervals=sz.intervals), "heave"), rel=1e-6)  # its mesh
    assert sz.forward_ct > -1.0


def test_size_out_of_reach_reports_the_largest_ct():
    best = foilopt.optimize(P)
    sz = smallest_limit_for(P, best.ct + 0.1, "heave_accel")
    assert sz.status == "unreachable" and sz.best_ct == pytest.approx(best.ct)


def test_size_refuses_an_efficiency_floor():
    with pytest.raises(foilopt.ProblemError, match="min_efficiency = 0.5: expected none"):
        smallest_limit_for(P.replace(min_efficiency=0.5), 1.0, "heave_accel")


def test_size_cli(tmp_path, capsys):
    f = tmp_path / "s.toml"
    f.write_text('name = "s"\n[solver]\nintervals = 60\n[panel]\nrescore = false\n')
    assert main(["size", str(f), "--ct", "5", "--out", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert "out of reach" in err
    # the progress line names each solve as it starts, and the outcome at the end
    assert "size heave_accel: 0solve" in err and "the optimum without heave_accel" in err
    assert re.search(r"1solve \[.*unreachable\]", err), err
    data = json.loads((tmp_path / "s" / "size.json").read_text())
    assert data["status"] == "unreachable" and data["best_ct"] > 1
    assert main(["size", str(f), "--ct", "1", "--limit", "pitch_accel", "--out", str(tmp_path)]) == 2
    assert "prescribed in pitch-harmonic mode" in capsys.readouterr().err


@pytest.mark.parametrize("args", [("--ct", "nan"), ("--ct", "inf"), ("--ct", "1", "--limit", "pitch_accel")])
def test_size_refuses_bad_arguments_before_it_writes_anything(tmp_path, capsys, args):
    """Exit 2 writes nothing: not even the folder's lock file (it used to be made before --ct was read)."""
    f = tmp_path / "s.toml"
    f.write_text('name = "s"\n[solver]\nintervals = 60\n')
    out = tmp_path / "out"
    assert main(["size", str(f), *args, "--out", str(out)]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.startswith("foilopt size: error: ") and ("finite thrust coefficient" in line or "prescribed" in line)
    assert not out.exists()


@pytest.mark.slow  # about 2 min: three solves of a jerk-limited rig at N = 200
def test_a_target_that_does_not_bind_is_sized_where_the_forward_solve_admits_a_cycle():
    """A rig holding a 15 N heave weight: the sizing NLP's answer (CT >= -1 binds nothing) was the
    smallest admissible peak to 1e-7, where the forward solve finds no cycle, and the sizing came
    out unverified with exit 1 (a rig engineer's finding). It is now sized a hair above that peak,
    where the forward solve admits a cycle, and says so."""
    rig = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04-rig.toml").replace(heave_weight=15.0)
    sz = smallest_limit_for(rig, -1.0, "heave_force")
    assert sz.status == "optimal" and sz.message.startswith("CT >= -1 does not bind: "), sz.message
    assert "above the smallest peak any admissible cycle needs" in sz.message
    assert sz.forward_ct > -1.0 and sz.forward_status == "unverified"  # converged, not re-scored
    below = foilopt.optimize(rig.replace(intervals=sz.intervals), heave_force=sz.value * (1 - 2e-4), rescore=False)
    assert below.status == "infeasible"  # no smaller limit (beyond the margin) admits a cycle
