"""The moving-mesh prototype of ``benchmarks/moving_mesh.py`` (issue 13) against foilopt's own
transcription: with its interval lengths held uniform it is the same NLP written a second way
(node states and one acceleration per interval, the band checked at points and backed off until a
fine grid finds no excess), so its optimum must match foilopt's to the two band treatments'
difference. An error in its continuity, quadrature or force evaluation would show far above it.
With the lengths unequal, its CT is checked against a plain mean over a uniform grid in time (and
its cycle split onto 2N intervals against itself), and its exact band rows (``--band exact``)
against a grid 400x finer."""

from __future__ import annotations

import argparse
import sys

import numpy as np

import foilopt

from .conftest import ROOT

sys.path.insert(0, str(ROOT / "benchmarks"))
from moving_mesh import MovingMesh  # noqa: E402

from foilopt.model.evaluate import constants_of, reference_of  # noqa: E402
from foilopt.model.forces import loads  # noqa: E402


def test_uniform_moving_mesh_is_foilopts_nlp():
    N, limit = 24, 3.0  # m/s^2, below paper-st04's harmonic peak of 3.37
    problem = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04.toml").replace(intervals=N, rescore=False)
    sol = foilopt.optimize(problem, mesh_check=False, heave_accel=limit)
    assert sol.status == "unverified"
    args = argparse.Namespace(control="constant", quad=3, checks=4, sigma_min=1.0, sigma_max=1.0, band="backoff")
    mm = MovingMesh(problem, N, args)
    backoff = np.zeros(N)
    for _ in range(8):
        assert mm.solve(limit, backoff, (1e-6, 1e-2))["ok"]
        ct, excess = mm.fine(50)
        if excess.max() <= 1e-10:
            break
        backoff += np.where(excess > 0, 1.1 * excess, 0.0)
    assert excess.max() <= 1e-10  # rad: the band holds on the fine grid
    assert abs(ct - sol.ct) / sol.ct < 2e-4  # its cycle, evaluated on the fine grid
    assert abs(float(mm.ct_fun(mm.x)) - sol.ct) / sol.ct < 2e-4  # its own quadrature: the NLP's CT


def test_moving_mesh_ct_on_unequal_intervals():
    """On unequal intervals with linear controls, the NLP's CT (its symbolic quadrature at the
    node-phase variables) and the fine grid's equal a plain mean over a uniform grid in time,
    each instant found in its interval by its phase: the lengths, the node phases, the control
    layout and both control ends all enter."""
    N = 12
    problem = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04.toml").replace(intervals=N, rescore=False)
    args = argparse.Namespace(control="linear", quad=3, checks=4, sigma_min=0.1, sigma_max=4.0, band="backoff")
    mm = MovingMesh(problem, N, args)
    k = np.arange(N)
    sig = 1.0 + 0.6 * np.sin(2 * np.pi * k / N + 0.3)
    sig *= N / sig.sum()
    start = np.concatenate([[0.0], np.cumsum(sig)[:-1]]) / N  # node phases
    # continuous at the nodes (so the grid's midpoint rule sees kinks, not steps), varied within
    u0 = -np.sin(2 * np.pi * start) + 0.3 * np.cos(3 * k)
    u1 = np.roll(u0, -1)
    D = 2 * np.pi * sig / N
    r = 0.9 + np.concatenate([[0.0], np.cumsum(D * (u0 + u1) / 2)[:-1]])  # rate continuous
    mm.x = np.concatenate([np.zeros(N), r, np.column_stack([u0, u1]).ravel(), sig, start[1:]])
    # a uniform grid in time, each instant located by its phase
    ref, fc = reference_of(problem), constants_of(problem)
    tau = (np.arange(200_000) + 0.5) / 200_000
    j = np.searchsorted(start, tau, side="right") - 1
    s = (tau - start[j]) / (sig[j] / N)
    rate = r[j] + D[j] * (u0[j] * s + (u1[j] - u0[j]) * s**2 / 2)
    accel = u0[j] + (u1[j] - u0[j]) * s
    th, thd, thdd = ref.pitch(tau)
    thrust = loads(fc, th, thd, thdd, ref.h0 * ref.omega * rate, ref.h0 * ref.omega**2 * accel).thrust
    ct_grid = float(np.mean(thrust)) / (0.5 * fc.density * fc.speed**2 * fc.chord)
    assert abs(mm.fine(50)[0] - ct_grid) < 1e-7 * abs(ct_grid)
    assert abs(float(mm.ct_fun(mm.x)) - ct_grid) < 1e-5 * abs(ct_grid)  # 3 Gauss points an interval
    # the same cycle on twice the intervals (the mesh check's start): the same fine-grid points
    doubled = MovingMesh(problem, 2 * N, args)
    doubled.x = mm.split()
    assert abs(doubled.fine(25)[0] - mm.fine(50)[0]) < 1e-12
    assert np.allclose(doubled.fine(25)[1].reshape(N, 2).max(axis=1), mm.fine(50)[1], rtol=0, atol=1e-12)


def test_exact_band_rows_hold_between_checks():
    """``--band exact``: the margin on each check bounds how far the gap to either edge can dip
    between checks, so after a solve no point of a grid 400x finer exceeds alpha_max, on moving
    intervals with linear controls; the rows are active (the optimum rides the band)."""
    N = 24
    problem = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04.toml").replace(intervals=N, rescore=False)
    args = argparse.Namespace(control="linear", quad=3, checks=4, sigma_min=0.1, sigma_max=4.0, band="exact")
    mm = MovingMesh(problem, N, args)
    for limit in (6.0, 3.0, 2.0):  # m/s^2: loose to tight, warm-started
        assert mm.solve(limit, np.zeros(N), (1e-6, 1e-2))["ok"]
        _, excess = mm.fine(400)
        assert excess.max() <= 0.0  # rad
        assert excess.max() > -1e-3  # touching (the margins cost 1.4e-4 rad here): not vacuously slack
