"""Physics that survives: the unsteady model against the classical theory it comes from, the
three models against each other on the paper's cycles, and gains judged by the panel method."""

import math

import numpy as np
import pandas as pd
import pytest

import foilopt
from foilopt.model.classical import garrick_plunge_thrust, theodorsen, theodorsen_lift, theodorsen_moment
from foilopt.model.evaluate import reference_of
from foilopt.model.scoring import score_trajectory
from foilopt.model.unsteady import JONES_A, JONES_B, periodic_lag

from .conftest import ROOT

U, C = 0.4, 0.1


def harmonic_case(k: float, h0c: float = 0.0, theta_deg: float = 0.0, pivot: float = 1 / 3, samples: int = 2000):
    """A problem whose period gives reduced frequency k, and a small harmonic heave and pitch on
    its uniform midpoint grid, with exact derivatives (no drag: theory's inviscid flat plate)."""
    f = k * U / (math.pi * C)
    p = foilopt.Problem.from_dict({"flow": {"speed": U}, "foil": {"chord": C, "pivot": pivot, "cd_friction": 0.0},
                                   "motion": {"heave_amplitude": 0.75, "strouhal": 2 * 0.75 * C * f / U},
                                   "model": {"samples": samples}})  # fmt: skip
    period = reference_of(p).period
    t = (np.arange(samples) + 0.5) * period / samples
    w = 2 * math.pi / period
    h0, th0 = h0c * C, math.radians(theta_deg)
    traj = pd.DataFrame({"t": t, "h": h0 * np.sin(w * t), "hdot": h0 * w * np.cos(w * t),
                         "hddot": -h0 * w**2 * np.sin(w * t), "theta": th0 * np.cos(w * t),
                         "thetadot": -th0 * w * np.sin(w * t), "thetaddot": -th0 * w**2 * np.cos(w * t)})  # fmt: skip
    return p, traj, w, h0, th0


def first_harmonic(t, values, w):
    """Complex amplitude A with values ~ Re(A e^{i w t})."""
    return 2 * np.mean(values * np.exp(-1j * w * t))


# -- the unsteady model against the theory it comes from ----------------------------------------


def test_the_lag_state_solves_its_ode_exactly_in_the_harmonic_case():
    T, n, lam = 2.0, 4000, 0.7
    t = (np.arange(n) + 0.5) * T / n
    om = 2 * np.pi / T
    exact = lam * (lam * np.cos(om * t) + om * np.sin(om * t)) / (lam**2 + om**2)
    np.testing.assert_allclose(periodic_lag(t, np.cos(om * t), T, lam), exact, atol=1e-7)


def jones(k: float) -> complex:
    """R. T. Jones' fit of Theodorsen's function: what the two lag states give for harmonic w."""
    return 1 - sum(a * 1j * k / (b + 1j * k) for a, b in zip(JONES_A, JONES_B, strict=True))


@pytest.mark.parametrize("k", [0.1, 0.5, 1.0, 2.0])
def test_jones_two_states_follow_theodorsen(k):
    """Jones' fit is within 2.1% of |C(k)| and 1.3 deg of its phase for k <= 3 (measured over
    k = 0.01-3: 2.08% and 1.31 deg)."""
    assert abs(abs(jones(k)) / abs(theodorsen(k)) - 1) < 0.021
    assert abs(np.angle(jones(k) / theodorsen(k), deg=True)) < 1.31


@pytest.mark.parametrize("k", [0.3, 0.8, 1.5])
def test_unsteady_lift_and_moment_of_a_small_plunge_are_theodorsens(k):
    p, traj, w, h0, _ = harmonic_case(k, h0c=0.01)
    s = score_trajectory(p, traj, "unsteady")
    lift = first_harmonic(traj.t, s.loads.lateral.to_numpy(), w)
    mom = first_harmonic(traj.t, s.loads.moment.to_numpy(), w)
    args = {"speed": U, "chord": C, "pivot": p.foil.pivot, "density": p.flow.density}
    lt, mt = theodorsen_lift(w, -1j * h0, 0.0, **args), theodorsen_moment(w, -1j * h0, 0.0, **args)
    fit = abs(jones(k) / theodorsen(k) - 1)  # what Jones' fit itself costs
    assert abs(lift / lt - 1) < fit + 0.005 and abs(mom / mt - 1) < fit + 0.005


@pytest.mark.parametrize("k", [0.3, 0.8, 1.5])
def test_unsteady_moment_of_a_small_pitch_is_theodorsens(k):
    """Pitch about x0 = 1/3: checks the non-circulatory pitch damping -(pi/2) rho b^3 U thetadot,
    which the quasi-steady model of section 4 does not have."""
    p, traj, w, _, th0 = harmonic_case(k, theta_deg=1.0)
    s = score_trajectory(p, traj, "unsteady")
    mom = first_harmonic(traj.t, s.loads.moment.to_numpy(), w)
    lift = first_harmonic(traj.t, s.loads.lateral.to_numpy(), w)
    args = {"speed": U, "chord": C, "pivot": p.foil.pivot, "density": p.flow.density}
    lt, mt = theodorsen_lift(w, 0.0, th0, **args), theodorsen_moment(w, 0.0, th0, **args)
    fit = abs(jones(k) / theodorsen(k) - 1)
    assert abs(lift / lt - 1) < fit + 0.005 and abs(mom / mt - 1) < fit + 0.005


@pytest.mark.parametrize("k", [0.1, 0.5, 1.0, 2.0])
def test_unsteady_thrust_of_a_small_plunge_is_garricks(k):
    """Mean thrust of pure plunge is Garrick's leading-edge suction, 4 pi k^2 (h0/c)^2 |C(k)|^2:
    with Jones' C to 0.5% (the suction itself), with Theodorsen's to what the fit costs (|C|^2)."""
    p, traj, *_ = harmonic_case(k, h0c=0.01)
    ct = score_trajectory(p, traj, "unsteady").ct
    garrick = garrick_plunge_thrust(k, 0.01)
    fit = abs(jones(k)) ** 2 / abs(theodorsen(k)) ** 2
    assert ct / (garrick * fit) == pytest.approx(1, abs=0.005)
    assert ct / garrick == pytest.approx(1, abs=0.045)


# -- the three models on the paper's cycles ----------------------------------------------------


@pytest.fixture(scope="module")
def paper_scores():
    """The paper case's prescribed profiles by the three models (NACA0012 for the panel method)."""
    p = foilopt.Problem()
    out = {}
    for name, beta in (("harmonic", None), ("square", None), ("cosine", None), ("sawtooth", None),
                       ("modified", 0.637)):  # fmt: skip
        tr = foilopt.evaluate(p, name, beta).trajectory
        out[name] = {m: score_trajectory(p, tr, m).ct for m in ("quasi-steady", "unsteady", "panel")}
    return out


def test_the_unsteady_model_is_closer_to_the_panel_method_than_the_quasi_steady_one(paper_scores):
    for name, s in paper_scores.items():
        assert abs(s["unsteady"] / s["panel"] - 1) < abs(s["quasi-steady"] / s["panel"] - 1), name
        assert abs(s["unsteady"] / s["panel"] - 1) < 0.2, name
    # measured here: unsteady over panel 1.087 / 1.081 / 1.109 / 1.185 / 1.076 (NACA0012: the panel
    # method's thickness lowers CT; against a 6% section the two agree within 5%)


def test_the_three_models_rank_the_profiles_alike(paper_scores):
    order = {m: sorted(paper_scores, key=lambda n: paper_scores[n][m]) for m in ("quasi-steady", "unsteady", "panel")}
    assert order["unsteady"] == order["panel"] == order["quasi-steady"]
    assert order["panel"][-1] == "square" and order["panel"][0] == "sawtooth"


def test_the_panel_method_against_the_experiments():
    """Reported, not tuned: the harmonic motion's CT and efficiency by each model at the measured
    St = 0.4 (MIT towing tank: CT 0.588, efficiency 0.552)."""
    p = foilopt.Problem()
    tr = foilopt.evaluate(p, "harmonic").trajectory
    qs, un, pa = (score_trajectory(p, tr, m) for m in ("quasi-steady", "unsteady", "panel"))
    assert qs.ct > un.ct > pa.ct > 0.588  # every inviscid model over-predicts; the panel method the least
    assert qs.efficiency > un.efficiency > pa.efficiency
    assert abs(pa.efficiency - 0.552) < 0.03 and abs(qs.efficiency - 0.552) > 0.3


# -- gains judged by the panel method --------------------------------------------------------


def test_the_quasi_steady_optimum_is_not_confirmed_by_the_panel_method():
    """The committed paper-st04 optimum (quasi-steady NLP) is worse than its baseline there."""
    summary = pd.read_json(ROOT / "results" / "paper-st04" / "summary.json", typ="series")
    assert summary["forces"] == "quasi-steady" and summary["gain"] > 0.15
    assert summary["gain_panel"] < 0 and summary["status"] == "unconfirmed" and summary["confirmed"] is False


def test_the_unsteady_optimum_is_confirmed_by_the_panel_method():
    p = foilopt.Problem.from_dict({"limits": {"heave_accel_ratio": 0.9}, "model": {"forces": "unsteady"},
                                   "solver": {"intervals": 40, "mesh_tol": 0.5}})  # fmt: skip
    s = foilopt.optimize(p, mesh_check=False)
    assert s.status == "unverified" and s.confirmed
    # confirmed, but its mesh not checked here, and beyond the measured angles: not verified, and why
    assert s.max_alpha_eff_deg > 31.0
    assert not s.verified and s.message.startswith("not verified: its mesh was not checked")
    assert s.message.endswith(f"; confirmed by the inviscid panel method alone: effective angle "
                              f"{s.max_alpha_eff_deg:.1f} deg, beyond the measured motions' 30.7 deg")  # fmt: skip
    # capped inside the measured angles, only the mesh is left unverified
    capped = foilopt.optimize(p.replace(alpha_eff_max_deg=30.7), mesh_check=False)
    assert capped.status == "unverified" and capped.confirmed and capped.max_alpha_eff_deg <= 30.7 + 1e-6
    assert capped.message.startswith("not verified: its mesh was not checked") and ";" not in capped.message
    assert s.gain > 0 and s.gain_panel > 0  # the same sign: a few percent, not tens
    assert s.gain < 0.15 and s.gain_panel < 0.1
    assert s.ct_panel == pytest.approx(score_trajectory(p, s.trajectory, "panel").ct, rel=1e-12)


def test_the_effective_angle_limit_holds_and_binds():
    p = foilopt.Problem.from_dict({"limits": {"heave_accel_ratio": 1.2, "alpha_eff_max_deg": 27.0},
                                   "model": {"forces": "unsteady"}, "solver": {"intervals": 40},
                                   "panel": {"rescore": False}})  # fmt: skip
    s = foilopt.optimize(p, mesh_check=False)
    assert s.status == "unverified" and s.limits_hold
    tr = s.trajectory
    arm = (0.75 - p.foil.pivot) * p.foil.chord
    vn = U * np.sin(tr.theta) - tr.hdot * np.cos(tr.theta) + arm * tr.thetadot  # MODEL.md section 4, written out
    vt = U * np.cos(tr.theta) + tr.hdot * np.sin(tr.theta)
    peak = np.degrees(np.max(np.abs(np.arctan2(vn, vt))))
    assert peak <= 27.0 * (1 + 1e-6) and peak == pytest.approx(27.0, rel=1e-4)
    free = foilopt.optimize(p.replace(alpha_eff_max_deg=None), mesh_check=False)
    assert free.max_alpha_eff_deg > 27.0 and free.ct > s.ct


@pytest.mark.parametrize("profile", ["harmonic", "cosine"])
def test_a_pivot_at_the_three_quarter_chord_has_alpha_eff_equal_to_alpha(profile):
    """With no arm the pitch rate adds no downwash there: the effective angle is the geometric
    one, so its peak is the profile's alpha_max (15 deg); a pivot 1e-6 chord away agrees to the
    arm's order. Found by the property test: the zero arm raised KeyError."""
    p = foilopt.Problem.from_dict({"foil": {"pivot": 0.75}, "motion": {"alpha_max_deg": 15.0}})
    m = foilopt.evaluate(p, profile)
    assert m.max_alpha_eff_deg == pytest.approx(15.0, rel=1e-9)
    near = foilopt.evaluate(p.replace(pivot=0.75 - 1e-6), profile)
    assert near.max_alpha_eff_deg == pytest.approx(15.0, abs=1e-4)


def test_any_motion_scored_by_any_model_matches_evaluate():
    """Non-uniform samples of the harmonic motion, through evaluate_motion's splines, give the
    exact motion's figures by every model."""
    p = foilopt.Problem()
    ref = reference_of(p)
    rng = np.random.default_rng(1)
    t = np.sort(rng.uniform(0, ref.period, 500))
    h, th = ref.h0 * np.sin(ref.omega * t), ref.theta0 * np.cos(ref.omega * t)
    exact = foilopt.evaluate(p, "harmonic").trajectory
    for model in ("quasi-steady", "unsteady", "panel"):
        m = foilopt.evaluate_motion(p, t, h, th, model)
        assert m.ct == pytest.approx(score_trajectory(p, exact, model).ct, rel=2e-4), model
    assert m.peak_heave_accel == pytest.approx(ref.heave_accel, rel=1e-3)


def test_the_correction_loop_only_accepts_what_the_panel_method_confirms():
    from foilopt.ocp.correct import panel_corrected

    p = foilopt.Problem.from_dict({"limits": {"heave_accel_ratio": 0.9}, "solver": {"intervals": 30}})
    c = panel_corrected(p, iterations=4)
    accepted = c.history[c.history.accepted]
    assert (np.diff([c.baseline_ct_panel, *accepted.ct_panel]) > 0).all()  # every accepted step improves
    assert c.ct_panel >= max(c.baseline_ct_panel, c.model_ct_panel) - 1e-12
    # the baseline it reports is the problem's best admissible one, scored by the panel method afresh
    from foilopt.model.baseline import best_beta
    from foilopt.model.evaluate import reference_of
    from foilopt.model.limits import resolve_limits

    base = best_beta(p, resolve_limits(p, reference_of(p)))
    assert c.baseline_ct_panel == pytest.approx(score_trajectory(p, base.metrics.trajectory, "panel").ct, rel=1e-9)
    # the finer panelling's scores are another panelling's (not a copy), and near the default's
    assert c.ct_panel_fine != c.ct_panel and c.ct_panel_fine == pytest.approx(c.ct_panel, rel=0.05)
    assert c.baseline_ct_panel_fine == pytest.approx(c.baseline_ct_panel, rel=0.05)
    # with no candidate to try, the model optimum is kept, and with it its own numbers (not a re-packing's)
    unsteady = p.replace(forces="unsteady")  # (its optimum beats the baseline by the panel method: kept)
    sol = foilopt.optimize(unsteady.replace(intervals=60))
    kept = panel_corrected(unsteady, iterations=0, model_optimum=sol)
    assert kept.start == "the model optimum (kept)" and (kept.ct, kept.ct_panel) == (sol.ct, sol.ct_panel)


def test_no_candidate_of_the_correction_loop_is_its_own_start():
    """No candidate is the cycle its step started from. The panel method scores the motion only;
    with the correction's gradient along the band's tangent-point variables (free where their row
    is slack) the loop predicted a gain for moving them and scored its own start again: a
    researcher's St 0.3 loop 8 times of 11; at N = 30 once (to 7e-11 in CT)."""
    from foilopt.ocp.correct import panel_corrected

    p = foilopt.Problem.from_dict({"motion": {"strouhal": 0.3}, "model": {"forces": "unsteady"},
                                   "limits": {"heave_accel_ratio": 0.9}, "solver": {"intervals": 30}})  # fmt: skip
    c = panel_corrected(p, iterations=8)
    scored = c.history.dropna(subset=["ct_panel"])
    assert len(scored) >= 2
    best = c.baseline_ct_panel  # the cycle each step starts from: the best the panel method confirmed so far
    for row in scored.itertuples():
        assert abs(row.ct_panel - best) > 1e-7 * best, f"the candidate at radius {row.radius} is its start again"
        best = row.ct_panel if row.accepted else best
    assert c.ct_panel > c.baseline_ct_panel


def test_a_rejected_step_shrinks_the_box_below_the_step_itself():
    """A box the rejected step did not fill would only give the same candidate again: the next box
    is half the smaller of the two (the paper case at N = 30: a step of 0.011 in a box of 0.2)."""
    from foilopt.ocp.correct import panel_corrected

    p = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04-unsteady.toml").replace(intervals=30)
    h = panel_corrected(p, iterations=4).history
    rejected = [i for i in range(len(h) - 1) if not h.accepted[i] and np.isfinite(h.step[i])]
    assert rejected, h
    for i in rejected:
        assert h.step[i] < h.radius[i] / 4  # the case: a step well inside its box
        assert h.radius[i + 1] <= min(h.radius[i], h.step[i]) / 2 * (1 + 1e-12), h
    assert (h.step <= h.radius * (1 + 1e-6)).all()  # every candidate inside its box


def test_the_experiments_are_compared_only_at_their_own_case():
    """The measurements are at h0/c 0.75, alpha_max 15 deg, phase 90 deg and a pivot at c/3: a
    problem pivoting at mid-chord is another case, not compared (a user found it compared)."""
    import foilopt

    p = foilopt.Problem.from_dict({"profiles": {"strouhal_points": 3, "beta_points": 5}})
    own, other = foilopt.profile_study(p), foilopt.profile_study(p.replace(pivot=0.5))
    assert own.matches_experiment and not other.matches_experiment
    # the table has the measurements either way, but no relative error for another case's motion
    assert own.validation.rel_error.notna().all() and other.validation.rel_error.isna().all()
    assert other.validation.measured.equals(own.validation.measured)


def test_a_trajectory_that_is_not_one_cycle_of_the_problem_is_refused():
    """score_trajectory scored these silently and wrongly (a cold notebook user's findings): another
    case's cycle (CT 0.7282 for 0.7169), a cycle with a part cut out (0.8071), theta in degrees
    (0.2643); malformed tables raised KeyError, IndexError or ZeroDivisionError."""
    p = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04-unsteady.toml")
    tr = foilopt.evaluate(p, "harmonic").trajectory
    assert np.isfinite(score_trajectory(p, tr, "unsteady").ct)
    cases = [
        (p.replace(strouhal=0.5), tr, ValueError, r"not a uniform grid of one cycle: .* \(T = 0.75 s"),
        (p, tr.iloc[np.r_[0:1000, 1500 : len(tr)]], ValueError, r"steps from 0.000234375 to 0.117422 s"),
        (p, tr.assign(theta=np.degrees(tr.theta)), ValueError, r"max \|theta\| = 37.74.* rad: expected radians"),
        (p, tr.drop(columns=["thetaddot"]), ValueError, "no column thetaddot: expected t, h, hdot"),
        (p, tr.to_numpy(), TypeError, "expected a pandas DataFrame"),
        (p, tr.iloc[:0], ValueError, "0 rows"),
        (p, tr.assign(h=np.nan), ValueError, "not finite"),
    ]
    for problem, traj, kind, needle in cases:
        with pytest.raises(kind, match=needle):
            score_trajectory(problem, traj, "unsteady")


def test_a_motion_whose_last_sample_repeats_the_first_says_so():
    """t from 0 to T inclusive: the message said 't spans 0.9375 s: expected ... less than T = 0.9375 s',
    two numbers that read the same; it names the repeated sample now. Half a period less is scored."""
    p = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04.toml")  # T = 0.9375 s
    t = np.linspace(0.0, 0.9375, 51)
    h, theta = 0.075 * np.sin(2 * np.pi * t / 0.9375), 0.3 * np.cos(2 * np.pi * t / 0.9375)
    with pytest.raises(ValueError, match=r"t spans exactly one period T = 0.9375 s: its last sample repeats the first"):
        foilopt.evaluate_motion(p, t, h, theta, "quasi-steady")
    assert np.isfinite(foilopt.evaluate_motion(p, t[:-1], h[:-1], theta[:-1], "quasi-steady").ct)
