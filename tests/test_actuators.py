"""Actuator loads: Newton's law for the drives, checked by limits and invariants."""

from __future__ import annotations

import math

import numpy as np
import pytest

import foilopt
from foilopt.model.evaluate import evaluate, reference_of
from foilopt.ocp.quality import continuous_excess
from foilopt.ocp.setpoints import solution_nlp

PAPER = foilopt.Problem().replace(mass=2.0, inertia=0.01)


def test_mean_actuator_power_is_the_power_into_the_fluid():
    """Over a periodic cycle m hddot hdot and I thetaddot thetadot average to zero: the drives'
    mean powers add up to the power the foil puts into the fluid (span x CP x q U)."""
    m = evaluate(PAPER, "harmonic")
    tr = m.trajectory
    fluid = PAPER.foil.span * m.cp * 0.5 * PAPER.flow.density * PAPER.flow.speed**3 * PAPER.foil.chord
    total = float(np.mean(tr.heave_power + tr.pitch_power))
    assert total == pytest.approx(fluid, rel=1e-9)
    # ... while the inertial parts alone are not small: the test would see a wrong sign on m or I
    assert np.max(np.abs(PAPER.foil.mass * tr.hddot * tr.hdot)) > 0.5 * abs(fluid)


def test_in_a_near_vacuum_the_drives_only_accelerate_their_masses():
    """With the fluid 1e6 times lighter the force and torque peaks are m h0 w^2 and I theta0 w^2."""
    p = PAPER.replace(density=1e-3)
    ref = reference_of(p)
    tr = evaluate(p, "harmonic").trajectory
    n = len(tr)
    # the midpoint grid misses the peak by at most half a cell: cos(pi / n)
    tol = 1 - math.cos(math.pi / n) + 1e-5
    assert np.max(np.abs(tr.heave_force)) == pytest.approx(2.0 * ref.h0 * ref.omega**2, rel=tol)
    assert np.max(np.abs(tr.pitch_torque)) == pytest.approx(0.01 * ref.theta0 * ref.omega**2, rel=tol)


def test_force_and_torque_oppose_the_fluid_on_a_massless_foil():
    """m = I = 0: the actuators hold exactly what the fluid applies to the whole span, opposite."""
    p = foilopt.Problem()
    tr = evaluate(p, "square").trajectory
    np.testing.assert_allclose(tr.heave_force, -p.foil.span * tr.lateral, rtol=0, atol=1e-12)
    np.testing.assert_allclose(tr.pitch_torque, -p.foil.span * tr.moment, rtol=0, atol=1e-12)


def test_a_solution_reports_its_drives():
    sol = foilopt.optimize(PAPER.replace(intervals=40), heave_accel_ratio=0.9, mesh_check=False, rescore=False)
    a = sol.actuators
    tr = sol.trajectory
    # Newton's law on the foil, from the trajectory's own motion and fluid force (not its load columns)
    newton = PAPER.foil.mass * tr.hddot - PAPER.foil.span * tr.lateral
    assert PAPER.foil.mass > 0 and a["peak_heave_force"] == pytest.approx(float(np.max(np.abs(newton))), rel=1e-12)
    # mean thrust in newtons: CT of the NLP times q c s (the dense grid agrees to its CT check)
    q = 0.5 * PAPER.flow.density * PAPER.flow.speed**2 * PAPER.foil.chord
    assert a["mean_thrust"] == pytest.approx(sol.ct * q * PAPER.foil.span, rel=1e-4)
    # the heave drive's peak force is at most m a_max plus the span's largest lateral force (the
    # triangle inequality on the mass's force and the lateral force, with this foil's m = 2 kg)
    assert a["peak_heave_force"] <= 2.0 * sol.peak_heave_accel + PAPER.foil.span * np.max(np.abs(tr.lateral)) + 1e-9
    # the drives' mean power is the NLP's CP (its own quadrature) times q U s
    assert a["mean_power"] == pytest.approx(sol.cp * q * PAPER.flow.speed * PAPER.foil.span, rel=1e-4)


@pytest.mark.parametrize("weight", [3.0, -3.0])
def test_a_heave_weight_shifts_the_force_by_itself_and_its_peak_by_its_size(weight):
    """[foil] heave_weight W: F_h = m hddot - s L + W. The paper case's harmonic motion is odd
    over half a cycle (its force at t + T/2 is minus that at t, on a grid that has both), so
    max |F_h| grows by |W| exactly, whichever sign W has; the weight's power W hdot averages to
    zero over the cycle, and the torque does not see it."""
    plain = evaluate(PAPER, "harmonic").trajectory
    heavy = evaluate(PAPER.replace(heave_weight=weight), "harmonic").trajectory
    f = plain.heave_force.to_numpy()
    n = f.size
    np.testing.assert_allclose(f[n // 2 :], -f[: n // 2], rtol=0, atol=1e-12 * np.max(np.abs(f)))  # the premise
    np.testing.assert_allclose(heavy.heave_force - plain.heave_force, weight, rtol=0, atol=1e-12)
    peak0 = float(np.max(np.abs(f)))
    assert float(np.max(np.abs(heavy.heave_force))) == pytest.approx(peak0 + abs(weight), rel=1e-12)
    assert float(np.mean(heavy.heave_power)) == pytest.approx(float(np.mean(plain.heave_power)), rel=1e-9)
    # ... while its power is not small: a weight entered with the wrong sign or not at all is seen
    assert float(np.max(heavy.heave_power)) != pytest.approx(float(np.max(plain.heave_power)), rel=1e-3)
    np.testing.assert_array_equal(heavy.pitch_torque, plain.pitch_torque)


def test_an_optimum_under_a_force_limit_holds_it_with_the_weight():
    """The NLP's force rows and the NumPy path share one Newton's law: with W = 2 N, the optimum at
    a force limit meets it by Newton recomputed from its own motion and fluid force, binds, and
    gives less thrust than the weightless foil at the same limit (the weight uses up force)."""
    rig = PAPER.replace(intervals=40, heave_accel_ratio=1.5)
    free = foilopt.optimize(rig, mesh_check=False, rescore=False)
    limit = 0.9 * float(np.max(np.abs(free.trajectory.heave_force)))
    light = foilopt.optimize(rig, heave_force=limit, mesh_check=False, rescore=False)
    heavy = foilopt.optimize(rig.replace(heave_weight=2.0), heave_force=limit, mesh_check=False, rescore=False)
    assert light.has_numbers and heavy.has_numbers and heavy.limits_hold
    tr = heavy.trajectory
    newton = 2.0 * tr.hddot - rig.foil.span * tr.lateral + 2.0
    assert float(np.max(np.abs(newton))) <= limit * (1 + 1e-7)
    # it binds: on closed intervals (both one-sided ends of each, where the acceleration jumps)
    nlp, w = solution_nlp(heavy)
    assert continuous_excess(nlp, w, heavy.limits, 80)["heave_force"] > -1e-4 * limit
    assert heavy.ct < light.ct - 1e-4


COUPLED = PAPER.replace(mass=2.0, inertia=0.01, static_moment=0.02, heave_weight=15.0, weight_moment=0.15)


def test_an_off_pivot_centre_of_mass_is_newton_for_the_centre_of_mass():
    """All the heaving mass pitching (m = m_p = 2 kg), its centre of mass x_cg = S / m_p = 1 cm aft
    of the pivot, in a near vacuum: the heave drive accelerates that centre, at height
    y = h - x_cg sin(theta), and holds the weight: F_h = m_p y'' + W. y'' here is the periodic
    second difference of y's samples (a second method: no derivative of the tool's)."""
    p = COUPLED.replace(density=1e-3)
    tr = evaluate(p, "harmonic").trajectory
    dt = float(tr.t.iloc[1] - tr.t.iloc[0])
    y = tr.h.to_numpy() - 0.01 * np.sin(tr.theta.to_numpy())
    ydd = (np.roll(y, -1) - 2 * y + np.roll(y, 1)) / dt**2
    newton = 2.0 * ydd + 15.0
    scale = float(np.max(np.abs(newton - 15.0)))
    np.testing.assert_allclose(tr.heave_force, newton, rtol=0, atol=1e-4 * scale)
    # ... and the coupling is not small beside the pivot's own heave: a sign slip would be seen
    assert float(np.max(np.abs(2.0 * tr.hddot + 15.0 - newton))) > 1e-2 * scale


def test_with_a_coupled_heavy_foil_the_mean_power_is_still_the_power_into_the_fluid():
    """The static moment's and the weights' terms are the time derivative of the moving parts'
    kinetic energy (1/2 m hdot^2 + 1/2 I thetadot^2 - S hdot thetadot cos(theta)) and potential
    energy (W h - G sin(theta)), periodic: the mean of the two drives' powers is the fluid's power
    still, in every mode. Each term alone would not average out."""
    for mode in ("pitch-harmonic", "heave-harmonic"):
        p = COUPLED.replace(kinematics=mode)
        m = evaluate(p, "modified", 0.6)
        tr = m.trajectory
        fluid = p.foil.span * m.cp * 0.5 * p.flow.density * p.flow.speed**3 * p.foil.chord
        total = float(np.mean(tr.heave_power + tr.pitch_power))
        assert total == pytest.approx(fluid, rel=1e-6)
        coupling = 0.02 * tr.hddot * np.cos(tr.theta) * tr.thetadot  # one of the S terms' powers
        assert float(np.max(np.abs(coupling))) > 0.05 * abs(fluid)


@pytest.fixture(scope="module")
def coupled_rig():
    """A rig whose static moment is large (S = 0.2 kg m), and its optimum without load limits."""
    rig = COUPLED.replace(intervals=40, heave_accel_ratio=1.5, static_moment=0.2, inertia=0.05)
    return rig, foilopt.optimize(rig, mesh_check=False, rescore=False)


def test_a_torque_limit_binds_the_heave_through_the_static_moment(coupled_rig):
    """In pitch-harmonic mode the pitch is prescribed: the heave moves the torque through the fluid's
    moment and, here mostly, the static moment's -S hddot cos(theta). A limit below the unlimited
    optimum's peak holds, recomputed from the optimum's own motion and fluid moment by Euler's
    law with every term, binds, and costs thrust."""
    rig, free = coupled_rig
    limit = 0.97 * float(np.max(np.abs(free.trajectory.pitch_torque)))
    sol = foilopt.optimize(rig, pitch_torque=limit, mesh_check=False, rescore=False)
    assert sol.has_numbers and sol.limits_hold, sol.message
    tr = sol.trajectory
    euler = (
        0.05 * tr.thetaddot - 0.2 * tr.hddot * np.cos(tr.theta) - rig.foil.span * tr.moment - 0.15 * np.cos(tr.theta)
    )
    assert float(np.max(np.abs(euler))) <= limit * (1 + 1e-7)
    nlp, w = solution_nlp(sol)
    assert continuous_excess(nlp, w, sol.limits, 80)["pitch_torque"] > -1e-4 * limit  # it binds
    assert sol.ct < free.ct


def test_a_force_limit_holds_with_the_static_moment_coupling_the_pitch_into_it(coupled_rig):
    """The heave force's coupling terms in the NLP rows: with S = 0.2 kg m the pitch's own
    acceleration and rate enter F_h. A limit of 0.95 of the unlimited optimum's peak holds by
    Newton written out here from the optimum's motion and fluid force (a reviewer's mutant that
    swapped thetadot and thetaddot in the rows broke it by 7%), and binds."""
    rig, free = coupled_rig
    limit = 0.95 * float(np.max(np.abs(free.trajectory.heave_force)))
    sol = foilopt.optimize(rig, heave_force=limit, mesh_check=False, rescore=False)
    assert sol.has_numbers and sol.limits_hold, sol.message
    tr = sol.trajectory
    coupling = 0.2 * (tr.thetaddot * np.cos(tr.theta) - tr.thetadot**2 * np.sin(tr.theta))
    newton = 2.0 * tr.hddot - coupling - rig.foil.span * tr.lateral + 15.0
    assert float(np.max(np.abs(coupling))) > 0.1 * limit  # the coupling is not small here
    assert float(np.max(np.abs(newton))) <= limit * (1 + 1e-7)
    nlp, w = solution_nlp(sol)
    assert continuous_excess(nlp, w, sol.limits, 80)["heave_force"] > -1e-4 * limit


def test_the_nlp_load_rows_are_the_numpy_drive_at_any_state():
    """The NLP's actuator function (force, torque and their powers, from the symbolic state
    theta, thetadot, thetaddot, hdot, hddot) against the NumPy path (the columns the tests above
    verify by a second difference and the energy) at random states, most with large theta: the
    wiring of every state into every term, which a front's binding points (often at theta ~ 0,
    where the heave acceleration peaks) cannot show."""
    from foilopt.model.actuators import Drive, actuator_columns
    from foilopt.model.evaluate import model_loads
    from foilopt.ocp.solve import Transcribed

    rig = COUPLED.replace(intervals=20, heave_accel_ratio=1.5)
    nlp = Transcribed.build(rig.replace(heave_force=50.0, pitch_torque=5.0)).nlp
    fn = nlp._load_function()
    rng = np.random.default_rng(7)
    st = {"theta": rng.uniform(-1.2, 1.2, 50), "thetadot": rng.uniform(-5, 5, 50),
          "thetaddot": rng.uniform(-40, 40, 50), "hdot": rng.uniform(-0.5, 0.5, 50),
          "hddot": rng.uniform(-5, 5, 50)}  # fmt: skip
    ld = model_loads(rig, st)
    cols = actuator_columns(Drive.of(rig), {**st, "lateral": ld.lateral, "moment": ld.moment})
    keys = ("theta", "thetadot", "thetaddot", "hdot", "hddot")
    rows = np.array(fn(np.vstack([st[k] for k in keys])))
    for i, name in enumerate(("heave_force", "pitch_torque", "heave_power", "pitch_power")):
        np.testing.assert_allclose(rows[i], cols[name], rtol=1e-12, atol=1e-12, err_msg=name)
