"""The baseline: the modified(beta) profile that respects the limits with the best objective.

Peak accelerations and rates are the exact ones of :meth:`ProfileMotion.peak`. A
:class:`BetaFamily` caches peaks and cycle means per (beta, scale): they do not depend on the
limits, so a sweep over limits pays for the family once.

For given limits the search first scans a beta grid at the nominal amplitude, locates each
feasibility boundary with Brent's method and refines the best point of each feasible
interval with a bounded scalar search: the answer is not a grid value. Where no beta is
feasible at the nominal amplitude (tight actuators: where an optimiser matters most), the
family is searched at a reduced amplitude of the free channel too: the heave of modified(beta)
times ``s`` in pitch-harmonic mode (the pitch stays the prescribed one), the pitch times ``s``
in heave-harmonic mode, for ``s`` in (0, 1]. Peaks, rates and |h| scale exactly with ``s``, so
for each beta the largest feasible ``s`` is the smallest ratio of a limit to its peak; the
scaled motion's alpha is no longer the profile's, so it must still keep |alpha| <= alpha_max
(exact peak). Then the best beta. Its ``scale`` is reported with it. Every such member is a
motion the optimiser could choose too: the gain over it is never negative.

The actuators' loads do not scale with ``s``, and need not even grow with it: with little heave a
pitching foil meets the flow at a large angle, and its lateral force (so the heave actuator's
force) can first fall as the heave grows, before the inertia makes it rise. Under a load limit the
admissible scales can then be a window well inside (0, 1): the largest admissible ``s`` is found
by a scan of the scales, not a single root (:meth:`BetaFamily._largest_load_scale`).

In ``free`` mode both prescribed families are candidates (each must also keep |h| <= h0).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from foilopt.io.schema import Problem
from foilopt.model.actuators import LOADS
from foilopt.model.channels import CHANNELS
from foilopt.model.evaluate import (
    Metrics,
    efficiency,
    evaluate,
    motion_of,
    piecewise_means,
    profile_ct_cp,
    profile_heave_amplitude,
    reference_of,
    sampled_load_peaks,
)
from foilopt.model.kinematics import ProfileMotion, angle_of_attack
from foilopt.model.limits import Limits
from foilopt.model.profiles import family

BETA_MIN = 1e-3
#: Feasibility slack on the limits (relative): peaks are exact, this only absorbs round-off.
_REL = 1e-12
#: The smallest amplitude scale searched under actuator load limits.
_SCALE_MIN = 1e-3
#: Scales scanned, from the top one down to _SCALE_MIN, for the largest that meets the load limits.
_LOAD_SCAN = 129
#: What the scalar search over beta sees where no member is admissible (it cannot take inf).
_NO_VALUE = 1e6
#: The sampled quantity each limit bounds.
_PEAK_KEYS = {
    **{ch.accel_limit: ch.accel for ch in CHANNELS.values()},
    **{ch.rate_limit: ch.rate for ch in CHANNELS.values()},
    "pitch_amplitude": "theta",
}


@dataclass(frozen=True)
class Baseline:
    """The best admissible modified(beta) profile, or none.

    Attributes
    ----------
    beta : float or None
        Slope factor (-); None when no member of the family meets the limits.
    scale : float
        Amplitude scale s of the recipe (1 = the nominal heave amplitude h0; NaN without a baseline).
    mode : str or None
        Kinematic mode of the family it was found in.
    ct, efficiency : float
        Its mean thrust coefficient and efficiency (-); NaN without a baseline.
    problem : Problem or None
        The problem in that mode, to evaluate the profile on demand.
    """

    beta: float | None
    scale: float = math.nan
    mode: str | None = None
    ct: float = math.nan
    efficiency: float = math.nan
    problem: Problem | None = None
    profile: str = "modified"

    @property
    def exists(self) -> bool:
        """Whether an admissible member was found."""
        return self.problem is not None

    @property
    def name(self) -> str:
        """``modified(0.637)``, ``modified(0.5) x 0.8`` (a reduced amplitude), ``harmonic``, ``none``:
        :func:`baseline_label`."""
        return baseline_label(self.profile if self.exists else None, self.beta, self.scale)

    @property
    def metrics(self) -> Metrics | None:
        """Its full evaluation (peaks, trajectory), computed when asked for: a warm-started
        sweep needs only the objective."""
        if not self.exists:
            return None
        return evaluate(self.problem, self.profile, self.beta, self.scale)

    def value(self, objective: str) -> float:
        """Its CT (``objective = "ct"``) or efficiency."""
        return self.ct if objective == "ct" else self.efficiency


NO_BASELINE = Baseline(None)


def baseline_label(profile: str | None, beta: float | None, scale: float = 1.0) -> str:
    """How a baseline is named wherever it is shown (messages, console, plots, an export's sidecar):
    ``modified(0.637)``, ``modified(0.5) x 0.8`` (its free channel at 0.8 of its amplitude),
    ``harmonic``, or ``none`` where ``profile`` is None or empty (no admissible baseline)."""
    if not profile:
        return "none"
    base = family(profile).label(beta, ".4g")
    if scale == 1.0:
        return base
    digits = 4
    while f"{scale:.{digits}g}" == "1" and digits < 17:  # a reduced amplitude never reads "x 1"
        digits += 2
    return f"{base} x {scale:.{digits}g}"


def jerk_peak(motion, ch) -> float:
    """max |d(accel)/dt| of channel ``ch`` over a profile's cycle (SI), infinite where its
    acceleration jumps at a breakpoint (or is itself unbounded). Within each smooth piece the
    acceleration is differenced on 2048 cells (the peak to ~1e-6 relative for smooth pieces)."""
    if ch.accel in motion.infinite_peaks():
        return math.inf
    period, best, scale = motion.ref.period, 0.0, 1.0
    for i in range(motion.n_pieces):
        a, b = motion.piece_bounds(i)
        if b <= a:
            continue
        tau = np.linspace(a, b, 2049)
        acc = motion.states(tau, piece=i)[ch.accel]
        scale = max(scale, float(np.max(np.abs(acc))))
        best = max(best, float(np.max(np.abs(np.diff(acc)))) / ((b - a) / 2048 * period))
    if motion.shape is not None:  # a jump of the acceleration at a breakpoint: an infinite jerk
        for i in range(motion.n_pieces):
            _, b = motion.piece_bounds(i)
            left = motion.states(np.array([b]), piece=i)[ch.accel][0]
            right = motion.states(np.array([b % 1.0]), piece=(i + 1) % motion.n_pieces)[ch.accel][0]
            if abs(left - right) > 1e-9 * scale:
                return math.inf
    return best


def reference_peak(problem: Problem, limit: str) -> float:
    """The reference harmonic motion's peak of a limited quantity (SI): ``heave_accel`` h0 omega^2,
    ``pitch_accel`` theta0 omega^2, the jerks h0 omega^3 and theta0 omega^3, the amplitudes h0 and
    theta0, or an actuator load (evaluated in a prescribed mode: in free
    mode, pitch-harmonic). The unit of every ``*_ratio`` and ``limit_ratio``."""
    ref = reference_of(problem)
    for ch in CHANNELS.values():
        if limit == ch.accel_limit:
            return ch.reference_peak(ref)
        if limit == ch.jerk_limit:
            return ch.reference_peak(ref) * ref.omega
    if limit in ("heave_amplitude", "pitch_amplitude"):
        return ref.h0 if limit == "heave_amplitude" else ref.theta0
    if limit not in LOADS:
        raise ValueError(f"limit {limit!r}: expected an acceleration, jerk, amplitude or actuator load limit")
    p = problem.replace(kinematics="pitch-harmonic") if problem.motion.kinematics == "free" else problem
    return load_peaks(p, "harmonic", None, 1.0)[limit]


def _load_limits(limits: Limits) -> list[str]:
    """The actuator load limits that are set (finite)."""
    return [n for n in LOADS if math.isfinite(getattr(limits, n))]


def load_peaks(problem: Problem, profile: str, beta: float | None, scale: float) -> dict[str, float]:
    """Peak actuator force and torque (magnitudes) and delivered powers of a profile, from its
    cycle sampled on the ``[model] samples`` grid (a jump of the acceleration is seen within a cell);
    infinite where the profile's acceleration is (an impulse: added mass and inertia need one too)."""
    motion = motion_of(problem, profile, beta, scale)
    if {"hddot", "thetaddot"} & motion.infinite_peaks():
        return dict.fromkeys(LOADS, math.inf)
    return sampled_load_peaks(problem, motion)  # type: ignore[return-value]


class BetaFamily:
    """modified(beta) in one prescribed mode, with its peaks and cycle means cached per (beta, scale).

    Parameters
    ----------
    problem : Problem
        The case, in ``pitch-harmonic`` or ``heave-harmonic`` mode.
    grid : int
        Beta values scanned in [1e-3, 1] before refinement.
    """

    def __init__(self, problem: Problem, grid: int = 41) -> None:
        self.problem = problem
        self.betas = np.linspace(BETA_MIN, 1.0, grid)
        self.alpha_max = reference_of(problem).alpha_max
        # Peaks of the nominal profile: those of the scaled free channel are s times them.
        self.peak = cache(lambda beta, name: motion_of(problem, "modified", beta).peak(_PEAK_KEYS[name]))
        self.alpha_peak = cache(lambda beta, s: motion_of(problem, "modified", beta, s).peak("alpha"))
        # For the search over scales: the unscaled states on a fine grid, per beta (alpha of any
        # scale follows from them in a vectorised line; the chosen member is checked exactly).
        grid = (np.arange(4096) + 0.5) / 4096
        self.samples = cache(lambda beta: motion_of(problem, "modified", beta).states(grid))
        self.alpha_eff_peak = cache(lambda beta, s: motion_of(problem, "modified", beta, s).peak("alpha_eff"))
        # The actuators' loads are not states of a profile: their peaks come from its sampled cycle.
        self.load_peaks_at = cache(lambda beta, s: load_peaks(problem, "modified", beta, s))
        # Cycle means and heave amplitude per beta, each alone (a long sweep visits many betas).
        self.means = cache(lambda beta, s=1.0: profile_ct_cp(problem, "modified", beta, s))
        self.amplitude = cache(lambda beta: profile_heave_amplitude(problem, "modified", beta))
        self.coarse = problem.replace(samples=max(8, min(problem.model.samples, 400)))
        # The search over scales (_best_scaled) visits each beta at many scales: its states on the
        # coarse grid are computed once per beta.
        self.coarse_motion = cache(lambda beta: motion_of(self.coarse, "modified", beta).memoized())
        free = "heave" if problem.motion.kinematics == "pitch-harmonic" else "pitch"
        #: The limits that scale with the free channel's amplitude (the others do not move).
        self.scaling = (
            {n for n in _PEAK_KEYS if n.startswith(free)}
            | {f"{free}_jerk"}
            | ({"heave_amplitude"} if free == "heave" else set())
        )
        self.jerk = cache(lambda beta, name: jerk_peak(motion_of(problem, "modified", beta), CHANNELS[name]))

    def value(self, beta: float, objective: str, s: float = 1.0) -> float:
        """CT or efficiency of modified(beta) at scale s."""
        ct, cp = self.means(float(beta), s)
        return ct if objective == "ct" else efficiency(ct, cp)

    def _peaks(self, beta: float, limits: Limits) -> dict[str, float]:
        """The nominal profile's peak of every finite limit (SI)."""
        out = {n: self.peak(beta, n) for n in _PEAK_KEYS if math.isfinite(getattr(limits, n))}
        out.update({ch.jerk_limit: self.jerk(beta, ch.name) for ch in CHANNELS.values()
                    if math.isfinite(limits.jerk(ch))})  # fmt: skip
        if math.isfinite(limits.alpha_eff):
            out["alpha_eff"] = self.alpha_eff_peak(beta, 1.0)
        if math.isfinite(limits.heave_amplitude):
            out["heave_amplitude"] = self.amplitude(beta) * self.problem.foil.chord
        return out

    def _alpha_sampled(self, beta: float, s: float) -> float:
        """max |alpha| of modified(beta) with its free channel scaled by s, on the fine sample grid."""
        st = self.samples(beta)
        if self.problem.motion.kinematics == "pitch-harmonic":
            alpha = angle_of_attack(st["theta"], s * st["hdot"], self.problem.flow.speed)
        else:
            alpha = angle_of_attack(s * st["theta"], st["hdot"], self.problem.flow.speed)
        return float(np.max(np.abs(alpha)))

    def _load_margins(self, beta: float | None, limits: Limits, s: float, profile: str = "modified") -> list[float]:
        """1 - peak/limit of every finite actuator limit, at scale s (sampled peaks)."""
        names = _load_limits(limits)
        if profile == "harmonic":
            peaks = load_peaks(self.problem, "harmonic", None, s) if names else {}
            return [1.0 - peaks[n] / getattr(limits, n) for n in names]
        return [1.0 - self.load_peaks_at(beta, s)[n] / getattr(limits, n) for n in names]

    def worst_margin(
        self, beta: float, limits: Limits, s: float = 1.0, min_ct: float | None = None, sampled: bool = False
    ) -> float:
        """min over the finite limits (and a CT floor, and alpha_max where s < 1) of
        ``1 - peak/limit`` (>= 0 when feasible)."""
        beta = float(beta)
        margins = [
            1.0 - (s if n in self.scaling else 1.0) * peak / getattr(limits, n)
            for n, peak in self._peaks(beta, limits).items()
            if n != "alpha_eff"
        ]
        if s != 1.0:
            margins.append(
                1.0 - (self._alpha_sampled(beta, s) if sampled else self.alpha_peak(beta, s)) / self.alpha_max
            )
        if math.isfinite(limits.alpha_eff):  # not linear in s: its own exact peak at this scale
            margins.append(1.0 - self.alpha_eff_peak(beta, s) / limits.alpha_eff)
        if min_ct is not None:
            margins.append(self.means(beta, s)[0] / min_ct - 1.0)
        margins += self._load_margins(beta, limits, s)
        return min(margins, default=1.0)

    def best(self, limits: Limits, objective: str = "ct", min_ct: float | None = None) -> Baseline:
        """The best admissible member for ``limits``: modified(beta) at the nominal amplitude,
        else at a reduced amplitude, else the harmonic motion (nominal or reduced)."""
        for search in (self._best_nominal, self._best_scaled, self._harmonic):
            found = search(limits, objective, min_ct)
            if found.exists:
                return found
        return NO_BASELINE

    def _harmonic(self, limits: Limits, objective: str, min_ct: float | None) -> Baseline:
        """The harmonic reference motion, its free channel scaled to the limits (the paper's
        own profile: where no modified(beta) is admissible it may still be)."""
        motion = motion_of(self.problem, "harmonic")
        peaks = {n: motion.peak(_PEAK_KEYS[n]) for n in _PEAK_KEYS if math.isfinite(getattr(limits, n))}
        ref = reference_of(self.problem)
        peaks.update({ch.jerk_limit: ch.reference_peak(ref) * ref.omega for ch in CHANNELS.values()
                      if math.isfinite(limits.jerk(ch))})  # fmt: skip
        if math.isfinite(limits.heave_amplitude):
            peaks["heave_amplitude"] = profile_heave_amplitude(self.problem, "harmonic") * self.problem.foil.chord
        if any(p > getattr(limits, n) * (1 + _REL) for n, p in peaks.items() if n not in self.scaling):
            return NO_BASELINE
        if math.isfinite(limits.alpha_eff) and motion.peak("alpha_eff") > limits.alpha_eff * (1 + _REL):
            return NO_BASELINE
        s = min([1.0, *(getattr(limits, n) / p for n, p in peaks.items() if n in self.scaling and p > 0)])
        s = s * (1 - 1e-12) if s < 1.0 else 1.0
        if s <= 0:
            return NO_BASELINE
        load = lambda x: min(self._load_margins(None, limits, x, "harmonic"), default=1.0)
        if load(s) < -_REL:
            s = self._largest_load_scale(motion_of(self.coarse, "harmonic"), limits, s, load)
            if s is None:
                return NO_BASELINE
        if s < 1.0 and motion_of(self.problem, "harmonic", scale=s).peak("alpha") > self.alpha_max * (1 + _REL):
            return NO_BASELINE
        ct, cp = profile_ct_cp(self.problem, "harmonic", None, s)
        if min_ct is not None and ct < min_ct:
            return NO_BASELINE
        return Baseline(None, s, self.problem.motion.kinematics, ct, efficiency(ct, cp), self.problem, "harmonic")

    def _baseline(self, beta: float, s: float) -> Baseline:
        ct, cp = self.means(beta, s)
        return Baseline(beta, s, self.problem.motion.kinematics, ct, efficiency(ct, cp), self.problem)

    def _best_nominal(self, limits: Limits, objective: str, min_ct: float | None) -> Baseline:
        margin = lambda b: self.worst_margin(b, limits, 1.0, min_ct)
        value = lambda b: self.value(b, objective)
        betas = self.betas
        ok = np.array([margin(b) >= -_REL for b in betas])
        if not ok.any():
            return NO_BASELINE
        best_beta, best_value = None, -math.inf
        i, n = 0, betas.size
        while i < n:
            if not ok[i]:
                i += 1
                continue
            j = i
            while j + 1 < n and ok[j + 1]:
                j += 1
            lo = float(betas[i]) if i == 0 else brentq(margin, betas[i - 1], betas[i], xtol=1e-12)
            hi = float(betas[j]) if j == n - 1 else brentq(margin, betas[j], betas[j + 1], xtol=1e-12)
            points = sorted({lo, hi, *(float(b) for b in betas[i : j + 1])})
            vals = [value(b) for b in points]
            k = int(np.nanargmax(vals)) if np.isfinite(vals).any() else 0
            candidates = [points[k]]
            if 0 < k < len(points) - 1:  # interior maximum: refine between its neighbours
                res = minimize_scalar(lambda b: -value(float(b)), bounds=(points[k - 1], points[k + 1]),
                                      method="bounded", options={"xatol": 1e-8})  # fmt: skip
                candidates.append(float(res.x))
            for b in candidates:
                if margin(b) >= -_REL and value(b) > best_value:
                    best_beta, best_value = b, value(b)
            i = j + 1
        return NO_BASELINE if best_beta is None else self._baseline(best_beta, 1.0)

    def _largest_scale(self, beta: float, limits: Limits, min_ct: float | None, sampled: bool = False) -> float | None:
        """The largest s in (0, 1] at which modified(beta) is admissible (None if none): the
        smallest ratio of a scaling limit to its peak, if the others, alpha and a CT floor hold there
        (alpha on the fine sample grid when ``sampled``, else exact). The actuator loads are not
        proportional to s: where one is exceeded there, s is lowered to the largest scale at which
        they hold (:meth:`_largest_load_scale`)."""
        peaks = self._peaks(beta, limits)
        ratios = [getattr(limits, n) / p for n, p in peaks.items() if n in self.scaling and p > 0]
        s = min([1.0, *ratios]) * (1 - 1e-12)
        has_loads = bool(_load_limits(limits))
        if not (ratios or has_loads) or s <= 0 or not math.isfinite(s):
            return None
        load = lambda x: min(self._load_margins(beta, limits, x), default=1.0)
        if has_loads and load(s) < -_REL:
            s = self._largest_load_scale(self.coarse_motion(beta), limits, s, load)
            if s is None:
                return None
        return s if self.worst_margin(beta, limits, s, min_ct, sampled) >= -_REL else None

    def _largest_load_scale(
        self, coarse: ProfileMotion, limits: Limits, top: float, load: Callable[[float], float]
    ) -> float | None:
        """The largest scale below ``top`` at which a profile meets the actuator load limits.

        The load margin need not fall as the scale grows (see the module's docstring), so the
        scales from ``top`` down to ``_SCALE_MIN`` are scanned on the coarse sample grid (in one
        vectorised pass), and the first one the problem's own grid admits too is walked up to the
        last admissible scan point; the edge above it is then refined by Brent's method. A window
        of admissible scales narrower than the scan's spacing, ``(top - _SCALE_MIN) / 128``, can
        be missed.

        Parameters
        ----------
        coarse : ProfileMotion
            The profile's motion at scale 1, for the coarse sample grid.
        limits : Limits
            The limits; at least one actuator load limit is finite.
        top : float
            The largest scale the other limits allow (-), where ``load`` is negative.
        load : callable
            The smallest load margin ``1 - peak/limit`` at a scale, on the problem's own grid.

        Returns
        -------
        float or None
            The scale (-), or None where no scanned scale is admissible.
        """
        if top <= _SCALE_MIN:
            return None
        names = _load_limits(limits)
        grid = np.linspace(top, _SCALE_MIN, _LOAD_SCAN)
        peaks = sampled_load_peaks(self.coarse, coarse, grid)
        coarse_margin = np.min([1.0 - peaks[n] / getattr(limits, n) for n in names], axis=0)
        for j in np.flatnonzero(coarse_margin >= 0):  # admissible on the coarse grid, largest first
            if j == 0 or load(grid[j]) < 0:  # the problem's grid may see a little more
                continue
            while load(grid[j - 1]) >= 0:  # the problem's grid admits more than the coarse one
                j -= 1  # (stops at 1: load(top) < 0)
            edge = brentq(load, float(grid[j]), float(grid[j - 1]), xtol=1e-14)
            return edge * (1 - 1e-9) if load(edge * (1 - 1e-9)) >= 0 else float(grid[j])
        return None

    def _best_scaled(self, limits: Limits, objective: str, min_ct: float | None) -> Baseline:
        # The scale differs at every limit, so nothing is reused from one point to the next: the
        # search ranks betas on a coarser grid of the cycle means (their error, ~1e-4 of CT, is
        # smooth in beta), and the chosen one is evaluated on the problem's own grid.
        def minus(b: float) -> float:
            s = self._largest_scale(float(b), limits, min_ct, sampled=True)
            if s is None:
                return _NO_VALUE
            ct, cp, _ = piecewise_means(
                self.coarse, self.coarse_motion(float(b)).with_scale(s), self.coarse.model.samples
            )
            value = ct if objective == "ct" else efficiency(ct, cp)
            return -value if math.isfinite(value) else _NO_VALUE

        betas = np.linspace(0.05, 1.0, 20)
        vals = np.array([minus(b) for b in betas])
        if not (vals < _NO_VALUE).any():
            return NO_BASELINE
        k = int(np.argmin(vals))
        beta = float(betas[k])
        lo, hi = float(betas[max(k - 1, 0)]), float(betas[min(k + 1, betas.size - 1)])
        res = minimize_scalar(minus, bounds=(lo, hi), method="bounded", options={"xatol": 1e-4})
        if res.fun < vals[k]:
            beta = float(res.x)
        s = self._largest_scale(beta, limits, min_ct)  # the chosen member, checked with exact peaks
        if s is None:  # the sampled alpha missed the exact peak by a hair: the best sampled grid point
            feasible = [(v, float(b)) for v, b in zip(vals, betas, strict=True) if v < _NO_VALUE]
            for _, b in sorted(feasible):
                s = self._largest_scale(b, limits, min_ct)
                if s is not None:
                    return self._baseline(b, s)
            return NO_BASELINE
        return self._baseline(beta, s)


class Baselines:
    """The beta families a problem's baseline is chosen from (both prescribed ones in ``free`` mode)."""

    def __init__(self, problem: Problem) -> None:
        modes = ("pitch-harmonic", "heave-harmonic") if problem.motion.kinematics == "free" else (None,)
        self.families = [BetaFamily(problem if m is None else problem.replace(kinematics=m)) for m in modes]

    def best(self, limits: Limits, objective: str = "ct", min_ct: float | None = None) -> Baseline:
        """The best admissible member over the families, searched in the order of
        :meth:`BetaFamily.best` (a nominal modified(beta) is preferred to any reduced one)."""
        for search in ("_best_nominal", "_best_scaled", "_harmonic"):
            found = [b for b in (getattr(f, search)(limits, objective, min_ct) for f in self.families) if b.exists]
            found = [b for b in found if math.isfinite(b.value(objective))]
            if found:
                return max(found, key=lambda b: b.value(objective))
        return NO_BASELINE


def best_beta(problem: Problem, limits: Limits, objective: str = "ct", min_ct: float | None = None) -> Baseline:
    """Best admissible modified(beta) profile for ``limits`` in the problem's mode."""
    return Baselines(problem).best(limits, objective, min_ct)
