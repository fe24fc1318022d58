"""Reference harmonic motion and the prescribed kinematic modes (docs/model.md section 2).

Everything is a function of the cycle phase ``tau = t/T``. A :class:`ProfileMotion`
returns the exact states and derivatives of one alpha profile in one mode; the heave
``h`` of the pitch-harmonic mode is an integral and is computed in
:mod:`foilopt.model.evaluate`.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from math import atan, pi
from typing import Literal

import casadi as ca
import numpy as np
from scipy.optimize import brentq, minimize_scalar

from foilopt.model import backend as bk
from foilopt.model.errors import ModelError
from foilopt.model.profiles import Shape

Mode = Literal["pitch-harmonic", "heave-harmonic", "free"]
MODES: tuple[str, ...] = ("pitch-harmonic", "heave-harmonic", "free")


def angle_of_attack(theta, hdot, speed: float):
    """Kinematic angle of attack ``alpha = theta - atan(hdot/U)`` (rad), the one every profile
    and every ``|alpha| <= alpha_max`` limit refers to.

    Parameters
    ----------
    theta : array or CasADi symbol
        Pitch angle (rad), nose-up positive.
    hdot : array or CasADi symbol
        Heave velocity of the pivot (m/s), +y up.
    speed : float
        Free-stream speed U (m/s).
    """
    ratio = hdot / speed
    if bk.is_casadi(theta) and not bk.is_casadi(ratio):
        ratio = ca.DM(ratio)  # one backend for the whole expression: the same bits either way round
    return theta - bk.arctan(ratio)


def effective_angle_of_attack(theta, thetadot, hdot, speed: float, arm: float):
    """The effective angle of attack at the three-quarter chord, pitch-rate downwash included (rad):
    ``atan2(U sin(theta) - hdot cos(theta) + arm thetadot, U cos(theta) + hdot sin(theta))``, the
    angle of the relative flow to the chord there (docs/model.md section 4's ``alpha_e``).

    Parameters
    ----------
    theta, thetadot, hdot : array or CasADi symbol
        Pitch (rad), pitch rate (rad/s), heave velocity (m/s).
    speed : float
        Free-stream speed U (m/s).
    arm : float
        Distance from the pivot to the three-quarter chord, ``(3/4 - x0) c`` (m).
    """
    s, c = bk.sin(theta), bk.cos(theta)
    return bk.arctan2(speed * s - hdot * c + arm * thetadot, speed * c + hdot * s)


@dataclass(frozen=True)
class Reference:
    """The reference harmonic motion of a problem and its cycle constants.

    Attributes
    ----------
    speed : float
        Free-stream speed U (m/s).
    h0 : float
        Nominal heave amplitude (m).
    strouhal : float
        Strouhal number 2 h0 f / U (-).
    frequency : float
        Flapping frequency f = St U / (2 h0) (Hz).
    theta0 : float
        Pitch amplitude of the reference motion (rad).
    phase : float
        Pitch-heave phase psi (rad); theta = theta0 sin(omega t + psi).
    alpha_max : float
        Angle-of-attack amplitude (rad).
    alpha_max_achieved : float
        max |alpha| of the reference motion (rad); equals ``alpha_max`` unless
        no theta0 reaches it (see ``note``).
    note : str
        Empty when the theta0 root exists, else which end was taken and why.
    """

    speed: float
    h0: float
    strouhal: float
    frequency: float
    theta0: float
    phase: float
    alpha_max: float
    alpha_max_achieved: float
    note: str = ""

    @property
    def omega(self) -> float:
        """Angular frequency (rad/s)."""
        return 2 * pi * self.frequency

    @property
    def period(self) -> float:
        """Cycle period T (s)."""
        return 1.0 / self.frequency

    @property
    def heave_accel(self) -> float:
        """Peak heave acceleration of the reference motion, h0 omega^2 (m/s^2)."""
        return self.h0 * self.omega**2

    @property
    def pitch_accel(self) -> float:
        """Peak pitch acceleration of the reference motion, theta0 omega^2 (rad/s^2)."""
        return self.theta0 * self.omega**2

    def heave(self, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The reference heave h0 sin(omega t): h (m), hdot (m/s), hddot (m/s^2) at phases tau."""
        wt, w = 2 * pi * np.asarray(tau, dtype=float), self.omega
        return self.h0 * np.sin(wt), self.h0 * w * np.cos(wt), -self.h0 * w**2 * np.sin(wt)

    def pitch(self, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The reference pitch theta0 sin(omega t + psi): theta (rad), rate (rad/s), accel (rad/s^2)."""
        arg, w = 2 * pi * np.asarray(tau, dtype=float) + self.phase, self.omega
        return self.theta0 * np.sin(arg), self.theta0 * w * np.cos(arg), -self.theta0 * w**2 * np.sin(arg)


def _harmonic_alpha(tau: np.ndarray, theta0: float, pi_st: float, phase: float) -> np.ndarray:
    # With h = h0 sin(omega t): hdot / U = pi St cos(omega t).
    return angle_of_attack(theta0 * np.sin(2 * pi * tau + phase), pi_st * np.cos(2 * pi * tau), 1.0)


def max_abs_harmonic_alpha(theta0: float, strouhal: float, phase: float) -> float:
    """max over a cycle of |alpha| for the harmonic motion (rad), refined to machine precision."""
    pi_st = pi * strouhal
    tau = np.linspace(0.0, 1.0, 2049)
    vals = np.abs(_harmonic_alpha(tau, theta0, pi_st, phase))
    j = int(np.argmax(vals))
    res = minimize_scalar(
        lambda t: -abs(_harmonic_alpha(np.array(t), theta0, pi_st, phase)),
        bounds=(tau[j] - 1 / 2048, tau[j] + 1 / 2048),
        method="bounded",
        options={"xatol": 1e-13},
    )
    return float(max(vals[j], -res.fun))


def reference(speed: float, h0: float, strouhal: float, alpha_max: float, phase: float = pi / 2) -> Reference:
    """Solve for the reference harmonic motion's pitch amplitude theta0.

    Parameters
    ----------
    speed : float
        Free-stream speed U (m/s).
    h0 : float
        Heave amplitude (m).
    strouhal : float
        St = 2 h0 f / U (-).
    alpha_max : float
        Target max |alpha| (rad).
    phase : float
        Pitch lead psi (rad).
    """
    frequency = strouhal * speed / (2 * h0)
    upper = atan(pi * strouhal)

    def excess(theta0: float) -> float:
        return max_abs_harmonic_alpha(theta0, strouhal, phase) - alpha_max

    lo, hi = excess(0.0), excess(upper)
    note = ""
    if lo <= 0:
        theta0 = 0.0
        if lo < 0:
            note = "pure heave keeps max|alpha| below alpha_max: theta0 = 0"
    elif hi > 0:
        theta0 = upper
        note = "max|alpha| stays above alpha_max up to theta0 = atan(pi St): took that end"
    else:
        theta0 = brentq(excess, 0.0, upper, xtol=1e-14, rtol=1e-14)
    achieved = max_abs_harmonic_alpha(theta0, strouhal, phase)
    return Reference(speed, h0, strouhal, frequency, theta0, phase, alpha_max, achieved, note)


#: The states a motion's ``scale`` multiplies in each mode: the free channel's (in ``free`` mode,
#: where only the harmonic reference is a motion, its pitch).
SCALED_STATES: dict[str, tuple[str, ...]] = {
    "pitch-harmonic": ("hdot", "hddot", "h"),
    "heave-harmonic": ("theta", "thetadot", "thetaddot"),
    "free": ("theta", "thetadot", "thetaddot"),
}


@dataclass(frozen=True)
class ProfileMotion:
    """Exact kinematics of one alpha profile in one prescribed mode.

    ``shape=None`` is the harmonic profile: the reference motion itself. ``scale`` multiplies
    the motion of the free channel (the heave in pitch-harmonic mode, the pitch in
    heave-harmonic mode) while the prescribed one stays as it is: the profile's motion at a
    reduced amplitude, whose alpha is no longer the profile's (it is recomputed).
    """

    ref: Reference
    mode: Mode
    shape: Shape | None
    scale: float = 1.0
    arm: float = 0.0  # pivot to three-quarter chord, (3/4 - x0) c (m): for alpha_eff
    #: The unscaled states per sample grid, once computed (:meth:`memoized`); None: not kept. Keyed
    #: by the grid alone: only :meth:`with_scale` copies may share it (another reference, mode or
    #: shape has other states).
    memo: dict[tuple[bytes, int | None], dict[str, np.ndarray]] | None = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        if self.mode == "free" and self.shape is not None:
            raise ModelError(
                "kinematics 'free' prescribes no motion: evaluate a shaped profile in "
                "'pitch-harmonic' or 'heave-harmonic' mode"
            )
        if not 0.0 < self.scale <= 1.0:
            raise ValueError(f"scale = {self.scale!r}: expected a number in (0, 1]")
        if self.mode == "pitch-harmonic" and self.ref.theta0 + self.ref.alpha_max >= pi / 2:
            raise ModelError(
                f"at St = {self.ref.strouhal:g}: pitch-harmonic mode needs theta0 + alpha_max < 90 deg, got "
                f"{np.degrees(self.ref.theta0):.4g} + {np.degrees(self.ref.alpha_max):.4g} deg"
            )

    def memoized(self) -> ProfileMotion:
        """This motion, keeping the unscaled states of every sample grid it is evaluated on (and
        sharing them with its :meth:`with_scale` copies): a search over scales evaluates each grid
        once. The states are those computed without the memo, to the bit."""
        return replace(self, memo={})

    def with_scale(self, scale: float) -> ProfileMotion:
        """This motion with its free channel scaled by ``scale`` (the memo, if any, shared: the
        unscaled states do not depend on the scale)."""
        return replace(self, scale=scale)

    @property
    def n_pieces(self) -> int:
        """Number of smooth pieces of the motion over one cycle."""
        return 1 if self.shape is None else len(self.shape.pieces)

    def piece_bounds(self, i: int) -> tuple[float, float]:
        """Closed tau interval of smooth piece ``i``."""
        if self.shape is None:
            return 0.0, 1.0
        p = self.shape.pieces[i]
        return p.start, p.end

    def states(
        self, tau: np.ndarray, piece: int | np.ndarray | None = None, alpha_eff: bool = True
    ) -> dict[str, np.ndarray]:
        """States and derivatives at phases ``tau`` (without ``h`` in pitch-harmonic mode), the
        free channel scaled by ``scale``; ``alpha_eff`` too when the motion has an ``arm`` (and
        ``alpha_eff`` is not False: it costs a third of the call).

        ``piece`` evaluates with that smooth piece's formula (one-sided limits at its ends), one
        index for all of ``tau`` or one per sample."""
        out = self._unscaled_kept(tau, piece)
        if self.scale != 1.0:
            for k in SCALED_STATES[self.mode]:
                if k in out:
                    out[k] = self.scale * out[k]
            out["alpha"] = angle_of_attack(out["theta"], out["hdot"], self.ref.speed)
        if self.arm and alpha_eff:
            out["alpha_eff"] = effective_angle_of_attack(
                out["theta"], out["thetadot"], out["hdot"], self.ref.speed, self.arm
            )
        return out

    def _unscaled_kept(self, tau: np.ndarray, piece: int | np.ndarray | None) -> dict[str, np.ndarray]:
        """:meth:`_unscaled`, from the memo where there is one (a new dict: the caller rescales it)."""
        if self.memo is None or isinstance(piece, np.ndarray):
            return self._unscaled(tau, piece)
        tau = np.atleast_1d(np.asarray(tau, dtype=float))
        key = (tau.tobytes(), piece)
        if key not in self.memo:
            self.memo[key] = self._unscaled(tau, piece)
        return dict(self.memo[key])

    def _unscaled(self, tau: np.ndarray, piece: int | np.ndarray | None = None) -> dict[str, np.ndarray]:
        """States and derivatives at phases ``tau`` (without ``h`` in pitch-harmonic mode).

        Parameters
        ----------
        tau : array
            Cycle phase t/T (-).
        piece : int or array of int, optional
            Evaluate with this smooth piece's formula (one-sided limits at its ends), one for
            all of ``tau`` or one per sample; by default the piece holding each tau,
            right-continuous.

        Returns
        -------
        dict
            ``hdot`` (m/s), ``hddot`` (m/s^2), ``theta`` (rad), ``thetadot`` (rad/s),
            ``thetaddot`` (rad/s^2), ``alpha`` (rad), and ``h`` (m) where it is explicit.
        """
        ref = self.ref
        tau = np.atleast_1d(np.asarray(tau, dtype=float))
        w, U = ref.omega, ref.speed
        wt = 2 * pi * tau
        th_harm = dict(zip(("theta", "thetadot", "thetaddot"), ref.pitch(tau), strict=True))
        # the reference heave is a part of the motion in heave-harmonic mode and of the harmonic motion only
        h_harm = (
            dict(zip(("h", "hdot", "hddot"), ref.heave(tau), strict=True))
            if self.shape is None or self.mode != "pitch-harmonic" else {}
        )  # fmt: skip
        if self.shape is None:
            out = {**h_harm, **th_harm}
            out["alpha"] = angle_of_attack(out["theta"], out["hdot"], U)
            return out

        if isinstance(piece, np.ndarray):  # one formula per sample: each piece on its own samples
            s, ds, dds = (np.empty_like(tau) for _ in range(3))
            for i in np.unique(piece):
                sel = piece == i
                for arr, val in zip((s, ds, dds), self.shape.pieces[int(i)].fn(tau[sel]), strict=True):
                    arr[sel] = val
        elif piece is None:
            s, ds, dds = self.shape(tau)
        else:
            s, ds, dds = self.shape.pieces[piece].fn(tau)
        T = ref.period
        alpha = -ref.alpha_max * s
        alpha_dot = -ref.alpha_max * ds / T
        alpha_ddot = -ref.alpha_max * dds / T**2

        if self.mode == "pitch-harmonic":
            g = th_harm["theta"] - alpha
            tg = np.tan(g)
            hdot = U * tg
            hddot = U * (1 + tg**2) * (th_harm["thetadot"] - alpha_dot)
            return {"hdot": hdot, "hddot": hddot, **th_harm, "alpha": alpha}

        # heave-harmonic: theta = alpha + atan(hdot/U)
        q = h_harm["hdot"] / U
        qd = h_harm["hddot"] / U
        qdd = -ref.h0 * w**3 * np.cos(wt) / U
        one_q2 = 1 + q**2
        theta = alpha + np.arctan(q)
        thetadot = alpha_dot + qd / one_q2
        thetaddot = alpha_ddot + qdd / one_q2 - 2 * q * qd**2 / one_q2**2
        return {**h_harm, "theta": theta, "thetadot": thetadot, "thetaddot": thetaddot, "alpha": alpha}

    def infinite_peaks(self) -> set[str]:
        """Which of ``hddot``, ``thetaddot`` (and rates) are unbounded (a profile jump)."""
        order = None if self.shape is None else self.shape.discontinuous_order()
        if order is None:
            return set()
        if self.mode == "pitch-harmonic":
            # hdot follows alpha: a jump in S makes hddot impulsive.
            return {"hddot"} if order == 0 else set()
        # heave-harmonic: theta follows alpha.
        if order == 0:
            return {"thetadot", "thetaddot"}
        return {"thetaddot"} if order == 1 else set()

    def unbounded_at(self, key: str) -> tuple[float, ...]:
        """Phases t/T of the breakpoints where ``key`` is unbounded (an impulse at a jump)."""
        if key not in self.infinite_peaks() or self.shape is None:
            return ()
        order = {"hddot": 0, "thetadot": 0, "thetaddot": 1 if self.mode == "heave-harmonic" else 0}[key]
        return tuple(float(t) for t, jump in self.shape.jumps() if np.any(np.abs(jump[: order + 1]) > 1e-9))

    def peak(self, key: str) -> float:
        """Exact max |key| over the cycle (inf where the profile makes it unbounded).

        Each smooth piece is sampled on its closed interval (so breakpoints give both
        one-sided limits); the largest sample of each is then refined by zooming on the exact
        derivative (three rounds of 65 points, to ~1e-7 of the piece in tau: the value is then
        exact to round-off, as the peak is a smooth maximum there). Every piece is evaluated in
        the same call, round by round.
        """
        if key == "alpha_eff" and not self.arm:  # the pivot at the three-quarter chord: alpha_eff is alpha
            key = "alpha"
        if key in self.infinite_peaks():
            return float("inf")
        work = [(i, np.linspace(a, b, 513)) for i in range(self.n_pieces) for a, b in [self.piece_bounds(i)] if b > a]
        best = 0.0
        for _ in range(4):
            tau = np.concatenate([g for _, g in work])
            idx = np.concatenate([np.full(g.size, i) for i, g in work]) if self.shape is not None else None
            vals = np.abs(self.states(tau, piece=idx, alpha_eff=key == "alpha_eff")[key])
            nxt, start = [], 0
            for i, g in work:
                v = vals[start : start + g.size]
                start += g.size
                j = int(np.argmax(v))
                best = max(best, float(v[j]))
                lo, hi = g[max(j - 1, 0)], g[min(j + 1, g.size - 1)]
                if hi > lo:
                    nxt.append((i, np.linspace(lo, hi, 65)))
            if not nxt:
                break
            work = nxt
        return best
