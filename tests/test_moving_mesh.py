"""The moving-mesh prototype of ``benchmarks/moving_mesh.py`` (issue 13) against foilopt's own
transcription: with its interval lengths held uniform it is the same NLP written a second way
(node states and one acceleration per interval, the band checked at points and backed off until a
fine grid finds no excess), so its optimum must match foilopt's to the two band treatments'
difference. An error in its continuity, quadrature or force evaluation would show far above it."""

from __future__ import annotations

import argparse
import sys

import numpy as np

import foilopt

from .conftest import ROOT

sys.path.insert(0, str(ROOT / "benchmarks"))
from moving_mesh import MovingMesh  # noqa: E402


def test_uniform_moving_mesh_is_foilopts_nlp():
    N, limit = 24, 3.0  # m/s^2, below paper-st04's harmonic peak of 3.37
    problem = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04.toml").replace(intervals=N, rescore=False)
    sol = foilopt.optimize(problem, mesh_check=False, heave_accel=limit)
    assert sol.status == "optimal"
    args = argparse.Namespace(control="constant", quad=3, checks=4, sigma_min=1.0, sigma_max=1.0)
    mm = MovingMesh(problem, N, args)
    backoff = np.zeros(N)
    for _ in range(8):
        assert mm.solve(limit, backoff, (1e-6, 1e-2))["ok"]
        ct, excess = mm.fine(50)
        if excess.max() <= 1e-10:
            break
        backoff += np.where(excess > 0, 1.1 * excess, 0.0)
    assert excess.max() <= 1e-10  # rad: the band holds on the fine grid
    assert np.allclose(mm.x[4 * N :], np.arange(1, N) / N)  # the nodes stayed uniform
    assert abs(ct - sol.ct) / sol.ct < 2e-4  # its cycle, evaluated on the fine grid
    assert abs(float(mm.ct_fun(mm.x)) - sol.ct) / sol.ct < 2e-4  # its own quadrature: the NLP's CT
