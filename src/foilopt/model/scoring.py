"""Any periodic motion scored by any of the three force models, with the same friction term.

- ``quasi-steady``: the paper's model (docs/model.md section 4, :mod:`foilopt.model.forces`);
- ``unsteady``: thin-airfoil theory with Wagner's lag and Garrick's suction
  (:mod:`foilopt.model.unsteady`);
- ``panel``: the 2-D unsteady source + doublet panel method on the NACA 00tt section
  (:mod:`foilopt.model.panel`), its pressure loads plus the drag of section 4 (the friction
  and cross-flow drag along the quarter-chord relative flow, the term every model shares).

A motion is given as one cycle on a uniform midpoint grid with its exact derivatives (the
columns ``t, h, hdot, hddot, theta, thetadot, thetaddot`` of a trajectory); the panel method
samples it at its own time steps by cubic Hermite interpolation of each position with its rate
and each rate with its acceleration.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import pandas as pd
from scipy.interpolate import CubicHermiteSpline

from foilopt.io.arguments import check_problem_argument, keyword_hints
from foilopt.io.schema import Problem
from foilopt.model.evaluate import constants_of, cycle_means, efficiency, reference_of
from foilopt.model.forces import drag, relative_flow
from foilopt.model.kinematics import angle_of_attack
from foilopt.model.panel import PanelOptions, simulate

ForceModel = Literal["quasi-steady", "unsteady", "panel"]
MODELS: tuple[str, ...] = ("quasi-steady", "unsteady", "panel")
STATE_COLUMNS = ("h", "hdot", "hddot", "theta", "thetadot", "thetaddot")


@dataclass(frozen=True)
class Score:
    """One motion scored by one force model.

    Attributes
    ----------
    model : {"quasi-steady", "unsteady", "panel"}
        The force model.
    ct, cp, efficiency : float
        Mean thrust and power coefficients and CT/CP where both are positive (-).
    periodic_change : float
        Panel method only: relative change of the mean thrust between its last two simulated
        cycles (-); NaN for the other models, which are periodic by construction.
    run_time : float
        Wall time of the scoring (s).
    loads : DataFrame
        ``t`` (s), ``thrust``, ``lateral`` (N/m), ``moment`` (N m/m), ``power`` (W/m) over the cycle.
    """

    model: str
    ct: float
    cp: float
    efficiency: float
    periodic_change: float = float("nan")
    run_time: float = 0.0
    loads: pd.DataFrame = field(default=None, repr=False)  # type: ignore[assignment]


def panel_options(problem: Problem) -> PanelOptions:
    """The panel method's settings from ``[panel]`` and the section thickness from ``[foil]``."""
    p = problem.panel
    return PanelOptions(panels=p.panels, steps=p.steps, cycles=p.cycles, thickness=problem.foil.thickness,
                        free_wake=p.free_wake)  # fmt: skip


def resample(traj: pd.DataFrame, times: np.ndarray, period: float) -> dict[str, np.ndarray]:
    """The motion at ``times`` (s): each position and rate by a periodic cubic Hermite
    interpolant through its samples and its derivative's samples (so a trajectory's exact
    derivatives are used, not differences of samples)."""
    t = traj.t.to_numpy()
    order = np.argsort(t)
    t = t[order]
    ext = np.concatenate([t[-2:] - period, t, t[:2] + period])  # wrap round: periodic
    out = {}
    pairs = (("h", "hdot"), ("hdot", "hddot"), ("theta", "thetadot"), ("thetadot", "thetaddot"))
    for value, slope in pairs:
        v, dv = traj[value].to_numpy()[order], traj[slope].to_numpy()[order]
        wrap = lambda a: np.concatenate([a[-2:], a, a[:2]])  # noqa: E731
        out[value] = CubicHermiteSpline(ext, wrap(v), wrap(dv))(np.mod(times - t[0], period) + t[0])
    return out


@keyword_hints
def score_trajectory(problem: Problem, traj: pd.DataFrame, model: ForceModel) -> Score:
    """Score one cycle by ``model``.

    Parameters
    ----------
    problem : Problem
        The case (flow, foil, ``[panel]`` settings); its ``[model] forces`` is not used: ``model`` says.
    traj : DataFrame
        One cycle on a uniform midpoint grid with columns ``t, h, hdot, hddot, theta, thetadot,
        thetaddot`` (SI, rad), e.g. ``Solution.trajectory`` or ``Metrics.trajectory``: one cycle
        of the problem's period, checked (:func:`check_trajectory`).
    model : {"quasi-steady", "unsteady", "panel"}
        The force model.

    Returns
    -------
    Score
        CT, CP, efficiency and the loads over the cycle.

    Raises
    ------
    TypeError, ValueError
        A trajectory that is not one cycle of the problem's (:func:`check_trajectory`), or an
        unknown model.
    """
    check_problem_argument(problem, "score_trajectory")
    if model not in MODELS:
        raise ValueError(f"model = {model!r}: expected one of {', '.join(MODELS)}")
    check_trajectory(problem, traj)
    t0 = time.perf_counter()
    if model != "panel":
        p = problem.replace(forces=model)
        st = {k: traj[k].to_numpy() for k in STATE_COLUMNS}
        st["alpha"] = angle_of_attack(st["theta"], st["hdot"], problem.flow.speed)
        ct, cp, _, table = cycle_means(p, traj.t.to_numpy(), st)
        loads = table[["t", "thrust", "lateral", "moment", "power"]]
        return Score(model, ct, cp, efficiency(ct, cp), run_time=time.perf_counter() - t0, loads=loads)

    ref, fc, opts = reference_of(problem), constants_of(problem), panel_options(problem)
    times = np.arange(opts.steps) * ref.period / opts.steps
    m = resample(traj, times, ref.period)
    res = simulate(ref.period, m["h"], m["hdot"], m["theta"], m["thetadot"], speed=fc.speed, chord=fc.chord,
                   pivot=fc.pivot, density=fc.density, options=opts)  # fmt: skip
    ct, cp, loads = panel_with_drag(problem, res, m)
    return Score("panel", ct, cp, efficiency(ct, cp), res.periodic_change, time.perf_counter() - t0, loads)


def check_trajectory(problem: Problem, traj) -> None:
    """Refuse, in one line, what :func:`score_trajectory` would score wrongly without a word: not a
    table, a missing column, non-finite values, samples that are not one cycle of the problem's
    period T on a uniform grid (another case's cycle, a part of one), or a pitch in degrees.

    Raises
    ------
    TypeError
        ``traj`` is not a pandas DataFrame.
    ValueError
        One line: what is wrong with the trajectory, and what is expected.
    """
    if not isinstance(traj, pd.DataFrame):
        raise TypeError(f"traj: expected a pandas DataFrame (a Solution's or Metrics' trajectory), got "
                        f"{type(traj).__name__}")  # fmt: skip
    missing = [c for c in ("t", *STATE_COLUMNS) if c not in traj.columns]
    if missing:
        raise ValueError(f"traj: no column {', '.join(missing)}: expected t, {', '.join(STATE_COLUMNS)} (SI, rad; "
                         "foilopt.evaluate_motion takes t, h and theta alone)")  # fmt: skip
    if len(traj) < 8:
        raise ValueError(f"traj: {len(traj)} rows: expected one cycle on a uniform grid of at least 8")
    values = traj[["t", *STATE_COLUMNS]].to_numpy(dtype=float)
    if not np.all(np.isfinite(values)):
        raise ValueError("traj: values that are not finite: expected finite t, h, ... thetaddot")
    t, period = values[:, 0], reference_of(problem).period
    step = np.diff(t)
    spacing = period / len(t)
    if np.any(np.abs(step - spacing) > 1e-6 * spacing):
        raise ValueError(f"traj: t is not a uniform grid of one cycle: steps from {step.min():.6g} to {step.max():.6g} "
                         f"s, expected T/{len(t)} = {spacing:.6g} s for its {len(t)} samples (T = {period:.10g} s, the "
                         "problem's period: another case's cycle, or a part of one?)")  # fmt: skip
    if (peak := float(np.max(np.abs(traj["theta"])))) >= np.pi / 2:
        raise ValueError(f"traj: max |theta| = {peak:.6g} rad: expected radians below pi/2 (degrees?)")


def panel_with_drag(problem: Problem, res, m: dict[str, np.ndarray]) -> tuple[float, float, pd.DataFrame]:
    """The panel method's pressure loads plus the drag every model shares (docs/model.md section 4),
    at its time steps: CT, CP and the loads table.

    Parameters
    ----------
    problem : Problem
        The case (flow, foil, drag coefficients).
    res : PanelResult
        :func:`foilopt.model.panel.simulate`'s last cycle.
    m : dict
        ``hdot, theta, thetadot`` at the panel's time steps (SI, rad).
    """
    fc = constants_of(problem)
    times = res.t
    flow = relative_flow(fc, m["theta"], m["thetadot"], m["hdot"])
    d = drag(fc, flow)
    thrust = res.thrust - d * flow.wx / flow.w_abs
    lateral = res.lateral + d * flow.wy / flow.w_abs
    moment = res.moment + (fc.pivot - 0.25) * fc.chord * d * flow.vn_quarter / flow.w_abs
    power = -(lateral * m["hdot"] + moment * m["thetadot"])
    q = fc.force_scale
    ct, cp = float(thrust.mean() / q), float(power.mean() / (q * fc.speed))
    return ct, cp, pd.DataFrame({"t": times, "thrust": thrust, "lateral": lateral, "moment": moment, "power": power})
