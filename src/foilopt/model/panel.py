"""2-D unsteady source + doublet panel method for a heaving and pitching NACA 4-digit foil.

Re-scores any periodic heave/pitch motion with an inviscid potential-flow model that carries
what the quasi-steady model of docs/model.md section 4 leaves out: the shed wake (circulatory lag,
wake energy), thickness, and the leading-edge suction (from the pressure). No friction: the
project adds its own friction term to every force model.

The method follows Katz & Plotkin, *Low-Speed Aerodynamics* (2nd ed., 2001): chapter 11 for the
constant-strength source/doublet panels with the internal Dirichlet condition, chapter 13 for
the time stepping, the wake shedding and the unsteady Bernoulli pressure.

Geometry
--------
NACA 4-digit section (closed trailing edge: coefficient -0.1036), cosine spacing
``X = (1 + cos(2 pi i / N))/2``, ``N`` panels numbered from the trailing edge (TE) along the
lower surface to the leading edge (LE) and back along the upper surface: panel ``j`` runs from
node ``j`` to node ``j+1``, unit tangent ``t_j`` along that direction, outward normal
``n_j = (-t_y, t_x)``, collocation point at the panel midpoint. Body coordinates ``(x_b, y_b)``
have their origin at the pivot, ``x_b`` along the chord from LE to TE; in the lab frame the
chord direction is ``e_c = (cos theta, -sin theta)`` and the chord normal
``e_n = (sin theta, cos theta)`` (docs/model.md section 1).

Singularities and sign convention
---------------------------------
A constant doublet of strength ``mu`` on a segment A -> B induces
``phi = mu/(2 pi) * (signed angle from P-A to P-B)``: the potential jumps by
``phi(+n side) - phi(-n side) = +mu`` across it (``+n`` = left of A -> B), and the segment is
equivalent to a point vortex ``+mu`` (counter-clockwise) at B and ``-mu`` at A. A constant
source ``sigma`` per unit length induces ``phi = sigma/(2 pi) int ln r ds``. With the
perturbation potential ``Phi`` (fluid at rest far away; lab-frame velocity
``U e_x + grad Phi``) and the Dirichlet condition ``Phi_inside = 0``, Green's identity gives
``mu = Phi_out - Phi_in``: **the surface perturbation potential is Phi = +mu** in this code's
sign, and ``sigma = dPhi/dn = v_b . n``, with ``v_b`` the body-point velocity relative to the
fluid at rest far away, ``v_b = (0, hdot) + thetadot (-x_b e_n + y_b e_c) - (U, 0)``. At each
collocation point (inner side) ``sum_j D_ij mu_j + sum_j S_ij sigma_j + (wake potential)_i = 0``,
``D_ii = -1/2``.

Kutta condition and wake
------------------------
The near-wake doublet panel runs from the TE to the newest wake node; its strength is the Kutta
value ``mu_w = mu_upper_TE - mu_lower_TE = mu_{N-1} - mu_0``. After each step it is shed: the
wake is a chain of constant-doublet segments, one per step, each carrying the Kutta value of the
step that shed it (equivalently point vortices at the nodes, of strength = difference of
neighbouring segment strengths).

The node that ends the near-wake panel stands for the vorticity shed during the last step,
spread along the material segment from the TE to the point that left the TE one step earlier.
A wake vortex at distance ``d`` behind a sharp TE changes the bound circulation in proportion to
``d^(-1/2)`` (thin-airfoil theory), so vorticity spread uniformly over ``[0, l]`` acts like a
point vortex at ``l/4``: the near-wake node is placed a quarter of the way along that segment
(Katz & Plotkin's 2-D lumped-vortex time stepping, chapter 13, puts the latest shed vortex at
0.2-0.3 of the step's travel for the same reason). Once shed, the node moves to the midpoint of
its material segment (the equivalent point for a smooth kernel) and is convected from there.
With the node at the full step's travel (a plain chain of material points) the lift converges
only like ``dt^(1/2)`` and is 5-10% high at practical step sizes; with this placement the
thin-section validations of ``tests/test_panel.py`` change by well under 1% between 100 and 400
steps per cycle. The potential on the body is computed from the segments (exact, and free of
the branch cuts of point vortices); velocities (free wake only) from the point vortices.

Prescribed wake (default): the nodes move at the free stream ``U``. Free wake (option): each
node moves with ``U`` plus the velocity induced by the body (source panels, and the body
doublets as point vortices at the panel nodes) and the wake, with the algebraic (Krasny) core
``1/(r^2 + delta^2)``, ``delta = core * chord`` (default 0.05 chord; the paper case's CT moves
by 0.2% between cores of 0.02 and 0.1 chord), first-order Euler steps; a node's first step from
the TE is at ``U``.

Linear algebra
--------------
The body matrices ``D`` and ``S`` are constant in the body frame. The near-wake panel's column
changes with its geometry; it enters as a rank-one term ``c(t) (e_{N-1} - e_0)^T``. The matrix
``M0 = D + c0 (e_{N-1} - e_0)^T`` (``c0``: a reference near-wake panel of 1/4 chord along the
TE bisector) is LU-factorised once per geometry (``scipy.linalg.lu_factor``) and every step is
solved exactly by the Sherman-Morrison formula (two triangular solves). Per step only the
right-hand side (source strengths from the kinematics, wake potential) and the near-wake column
change; the wake-on-body influence is vectorised over panels x wake segments and, in a
prescribed wake, copied from one period earlier for all but the oldest period's segments (the
same numbers: see ``_march``).

Pressure
--------
Unsteady Bernoulli in the body frame, ``p_inf - p = rho (|Q|^2/2 - |v_b|^2/2 + dPhi/dt|body)``,
with ``Q = grad Phi - v_b`` the fluid velocity relative to the body point: normal part
``sigma - v_b.n = 0``, tangential part ``dmu/ds - v_b.t`` (``dmu/ds`` by the 3-point non-uniform
finite difference along the surface, one-sided at the TE panels), and ``dPhi/dt|body = dmu/dt``
at the body-fixed collocation point by a backward difference (first order at the second step,
second order (BDF2) from the third; the first step from rest carries a delta-function impulse,
which is left out). Force ``F = sum_j rho q_j n_j L_j`` with ``q = (p_inf - p)/rho``; moment
about the pivot, nose-up positive. Outputs follow docs/model.md section 1: thrust ``Tx = -Fx``
(upstream positive), lateral force ``Fy``, input power ``P = -(Fy hdot + M thetadot)``.

Accuracy and limits
-------------------
Validated in ``tests/test_panel.py`` (figures there). Thickness matters for the unsteady
response with this (Morino) Kutta condition at a finite-angle TE: normalised by its own steady
lift, NACA0012's indicial lift is 8% below Wagner's function at s = 1 semichord, 5% at s = 3 and
2% at s = 10 (240 panels; 480 give 9%, 5%, 2%), a 4% section's 2% at s = 1 and 0.6% at s = 10, a
2% section's within 0.4%; the paper case's CT falls by about 10% from a 4% to a 12% section.
Panel convergence is about first order: the paper case's CT changes by -2.6% from 120 to 240
panels and by -1.0% from 240 to 480. In time steps it is steady to 0.2% from 200 to 800 steps
per cycle at 240 and 480 panels; at 120 panels it creeps up by about 0.4% per doubling beyond
200 steps (the near-wake node then comes within a few TE panel lengths, ``~ c (pi/N)^2``, of
the TE), so refine panels and steps together.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from math import pi

import numpy as np
from scipy.linalg import lu_factor
from scipy.linalg.lapack import dgetrs

__all__ = [
    "PanelOptions",
    "PanelResult",
    "impulsive_start",
    "naca4",
    "simulate",
    "steady_lift_coefficient",
]

_TWO_PI = 2.0 * pi
#: The most memory the wake's columns kept for the next period may take (bytes): :func:`_march`.
_WAKE_COPY_BYTES = 256 * 2**20
# the near-wake node sits this fraction of the way from the TE to the last material point
_NEAR_WAKE = 0.25


@dataclass(frozen=True)
class PanelOptions:
    """Discretisation and geometry of the panel method.

    Attributes
    ----------
    panels : int
        Number of body panels (even, >= 20); default 120.
    steps : int
        Time steps per motion period (>= 8) in :func:`simulate`; in :func:`impulsive_start`
        the number of steps over the whole run; default 200.
    cycles : int
        Motion periods simulated from rest in :func:`simulate`; the last one is returned.
    thickness : float
        Thickness ``t/c`` of the NACA 4-digit section (0 < t/c < 0.4); default 0.12 (NACA0012).
    camber : float
        Maximum camber ``m`` as a fraction of chord (first NACA digit / 100); default 0.
    camber_position : float
        Chordwise position ``p`` of maximum camber (second digit / 10); default 0.4.
    free_wake : bool
        Convect the wake nodes with the local velocity (True) instead of the free stream.
    core : float
        Vortex core radius of the free wake, as a fraction of chord (-); default 0.05.
    """

    panels: int = 120
    steps: int = 200
    cycles: int = 4
    thickness: float = 0.12
    camber: float = 0.0
    camber_position: float = 0.4
    free_wake: bool = False
    core: float = 0.05

    def __post_init__(self) -> None:
        if self.panels < 20 or self.panels % 2:
            raise ValueError(f"panels must be even and >= 20, got {self.panels}")
        if self.steps < 8:
            raise ValueError(f"steps must be >= 8, got {self.steps}")
        if self.cycles < 1:
            raise ValueError(f"cycles must be >= 1, got {self.cycles}")
        if not 0.0 < self.thickness < 0.4:
            raise ValueError(f"thickness must be in (0, 0.4), got {self.thickness}")
        if not (0.0 <= self.camber < 0.1 and 0.0 < self.camber_position < 1.0):
            raise ValueError("camber must be in [0, 0.1) and camber_position in (0, 1)")
        if not self.core > 0.0:
            raise ValueError(f"core must be > 0, got {self.core}")


@dataclass(frozen=True)
class PanelResult:
    """Loads of the last simulated cycle (pressure only, per unit span, SI).

    Attributes
    ----------
    t : ndarray
        Times of the last cycle, ``t_k = k T / steps`` (s).
    thrust : ndarray
        Thrust ``Tx`` (N/m), upstream positive.
    lateral : ndarray
        Lateral force ``Fy`` (N/m), +y.
    moment : ndarray
        Pitching moment about the pivot (N m/m), nose-up positive.
    power : ndarray
        Input power ``P = -(Fy hdot + M thetadot)`` delivered by the actuators (W/m).
    cycle_thrust : ndarray
        Mean thrust of each simulated cycle (N/m), first to last.
    periodic_change : float
        ``|T_last - T_previous| / |T_last|`` of the cycle-mean thrust (-); NaN for one cycle.
    run_time : float
        Wall-clock time of the simulation (s).
    ct : float
        ``mean(thrust) / (0.5 rho U^2 c)`` over the last cycle (-).
    cp : float
        ``mean(power) / (0.5 rho U^3 c)`` over the last cycle (-).
    """

    t: np.ndarray
    thrust: np.ndarray
    lateral: np.ndarray
    moment: np.ndarray
    power: np.ndarray
    cycle_thrust: np.ndarray
    periodic_change: float
    run_time: float
    ct: float
    cp: float


# --------------------------------------------------------------------------- geometry


def naca4(panels: int, thickness: float, camber: float = 0.0, camber_position: float = 0.4):
    """Panel nodes of a NACA 4-digit section with a closed trailing edge, unit chord.

    Parameters
    ----------
    panels : int
        Number of panels N (even).
    thickness, camber, camber_position : float
        ``t/c``, ``m`` and ``p`` of the NACA 4-digit definition.

    Returns
    -------
    x, y : ndarray
        N + 1 nodes (fraction of chord from the leading edge), from the trailing edge along the
        lower surface to the leading edge and back along the upper surface; the last node is
        the first.
    """
    i = np.arange(panels + 1)
    xs = 0.5 * (1.0 + np.cos(_TWO_PI * i / panels))
    yt = 5.0 * thickness * (0.2969 * np.sqrt(xs) - 0.1260 * xs - 0.3516 * xs**2 + 0.2843 * xs**3 - 0.1036 * xs**4)
    yt[[0, -1]] = 0.0
    if camber > 0.0:
        m, p = camber, camber_position
        fore = xs < p
        yc = np.where(fore, m / p**2 * (2 * p * xs - xs**2), m / (1 - p) ** 2 * (1 - 2 * p + 2 * p * xs - xs**2))
        dyc = np.where(fore, 2 * m / p**2 * (p - xs), 2 * m / (1 - p) ** 2 * (p - xs))
    else:
        yc = np.zeros_like(xs)
        dyc = np.zeros_like(xs)
    psi = np.arctan(dyc)
    side = np.where(i < panels // 2, -1.0, 1.0)  # lower, then upper
    x = xs - side * yt * np.sin(psi)
    y = yc + side * yt * np.cos(psi)
    x[-1], y[-1] = x[0], y[0]
    return x, y


def _doublet(px, py, ax, ay, bx, by):
    """Potential of a unit constant doublet on the segment A -> B at P (broadcasting)."""
    dax, day = px - ax, py - ay
    dbx, dby = px - bx, py - by
    return np.arctan2(dax * dby - day * dbx, dax * dbx + day * dby) / _TWO_PI


def _chain_angles(px, py, wx, wy, chunk: int = 256) -> np.ndarray:
    """Potentials at points P of unit constant doublets on a chain of segments, node ``k+1`` ->
    node ``k`` (the wake's): column ``k`` is :func:`_doublet` of segment ``k``, the same
    arithmetic (the same numbers, bit for bit), with the differences ``P - node`` computed once
    for the two segments that share a node and the angles formed a block of columns at a time
    (the block's temporaries stay in cache)."""
    dx = px[:, None] - wx[None, :]
    dy = py[:, None] - wy[None, :]
    n = wx.size - 1
    ang = np.empty((px.size, n))
    for s in range(0, n, chunk):
        e = min(s + chunk, n)
        dax, day, dbx, dby = dx[:, s + 1 : e + 1], dy[:, s + 1 : e + 1], dx[:, s:e], dy[:, s:e]
        cross = dax * dby
        cross -= day * dbx
        dot = dax * dbx
        dot += day * dby
        np.arctan2(cross, dot, out=ang[:, s:e])
    ang /= _TWO_PI
    return ang


def _source(px, py, ax, ay, tx, ty, length):
    """Potential of a unit constant source on the segment from A along t, of given length."""
    dx, dy = px - ax, py - ay
    xl = dx * tx + dy * ty
    zl = -dx * ty + dy * tx
    x2 = xl - length
    r1 = xl**2 + zl**2
    r2 = x2**2 + zl**2
    ang = np.arctan2(zl * xl - zl * x2, xl * x2 + zl * zl)  # angle from (P-A) to (P-B)
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = np.where(r1 > 0, xl * np.log(np.where(r1 > 0, r1, 1.0)), 0.0)
        t2 = np.where(r2 > 0, x2 * np.log(np.where(r2 > 0, r2, 1.0)), 0.0)
    return (0.5 * (t1 - t2) - length + zl * ang) / _TWO_PI


def _derivative_matrix(s: np.ndarray) -> np.ndarray:
    """d/ds at the collocation points (arc lengths s): 3-point non-uniform, one-sided at ends."""
    n = s.size
    g = np.zeros((n, n))
    h1 = s[1:-1] - s[:-2]
    h2 = s[2:] - s[1:-1]
    r = np.arange(1, n - 1)
    g[r, r - 1] = -h2 / (h1 * (h1 + h2))
    g[r, r] = (h2 - h1) / (h1 * h2)
    g[r, r + 1] = h1 / (h2 * (h1 + h2))
    for j, k1, k2 in ((0, 1, 2), (n - 1, n - 2, n - 3)):
        a = s[k1] - s[j]
        b = s[k2] - s[j]
        # f'(s_j) from the quadratic through (0, f_j), (a, f_k1), (b, f_k2)
        g[j, j] = -(a + b) / (a * b)
        g[j, k1] = b / (a * (b - a))
        g[j, k2] = -a / (b * (b - a))
    return g


@dataclass(frozen=True)
class _Geometry:
    """Body-frame panel geometry (m, origin at the pivot, x along the chord LE -> TE)."""

    xn: np.ndarray  # nodes
    yn: np.ndarray
    xc: np.ndarray  # collocation points
    yc: np.ndarray
    tx: np.ndarray
    ty: np.ndarray
    nx: np.ndarray
    ny: np.ndarray
    length: np.ndarray
    src: np.ndarray  # S_ij, source potential influence
    deriv: np.ndarray  # d/ds
    lu: tuple  # LU of M0
    c0: np.ndarray  # reference near-wake column folded into M0

    @property
    def n(self) -> int:
        return self.xc.size


def _geometry(options: PanelOptions, chord: float, pivot: float) -> _Geometry:
    x, y = naca4(options.panels, options.thickness, options.camber, options.camber_position)
    xn = (x - pivot) * chord
    yn = y * chord
    dx, dy = np.diff(xn), np.diff(yn)
    length = np.hypot(dx, dy)
    tx, ty = dx / length, dy / length
    nx, ny = -ty, tx
    xc = 0.5 * (xn[:-1] + xn[1:])
    yc = 0.5 * (yn[:-1] + yn[1:])
    P = (xc[:, None], yc[:, None])
    dmat = _doublet(*P, xn[None, :-1], yn[None, :-1], xn[None, 1:], yn[None, 1:])
    np.fill_diagonal(dmat, -0.5)
    src = _source(*P, xn[None, :-1], yn[None, :-1], tx[None, :], ty[None, :], length[None, :])
    s = np.concatenate(([0.0], np.cumsum(length)))
    deriv = _derivative_matrix(0.5 * (s[:-1] + s[1:]))
    # reference near-wake panel: 1/4 chord along the TE bisector
    bis = np.array([-(tx[0] - tx[-1]), -(ty[0] - ty[-1])])
    bis /= np.hypot(*bis)
    end = (xn[0] + 0.25 * chord * bis[0], yn[0] + 0.25 * chord * bis[1])
    c0 = _doublet(xc, yc, xn[0], yn[0], *end)
    m0 = dmat.copy()
    m0[:, -1] += c0
    m0[:, 0] -= c0
    return _Geometry(xn, yn, xc, yc, tx, ty, nx, ny, length, src, deriv, lu_factor(m0), c0)


def _solve(geom: _Geometry, rhs: np.ndarray, column: np.ndarray) -> np.ndarray:
    """Doublet strengths for the near-wake column ``column``: Sherman-Morrison on ``M0``.

    ``(M0 + u e^T) mu = rhs`` with ``u = column - c0``, ``e = e_{N-1} - e_0``. One right-hand
    side per solve: a two-column solve takes OpenBLAS's threaded path, which on a
    120 x 120 system was 400 times slower here (8 ms against 20 us).
    """
    lu, piv = geom.lu
    # LAPACK's getrs, as lu_solve calls it (the same numbers), without lu_solve's per-call checks
    # (13% of a simulation at 100 steps).
    y, info_y = dgetrs(lu, piv, rhs)
    z, info_z = dgetrs(lu, piv, column - geom.c0)
    if info_y or info_z:
        raise ValueError(f"LAPACK getrs: illegal argument {-(info_y or info_z)}")
    return y - z * ((y[-1] - y[0]) / (1.0 + z[-1] - z[0]))


# --------------------------------------------------------------------------- time stepping


@dataclass
class _Loads:
    thrust: np.ndarray
    lateral: np.ndarray
    moment: np.ndarray


def _vortex_velocity(px, py, vx, vy, gamma, delta2):
    """Velocity at points P induced by point vortices (counter-clockwise gamma), Krasny core."""
    dx = px[:, None] - vx[None, :]
    dy = py[:, None] - vy[None, :]
    f = gamma[None, :] / (_TWO_PI * (dx * dx + dy * dy + delta2))
    return -(dy * f).sum(axis=1), (dx * f).sum(axis=1)


def _source_velocity(px, py, ax, ay, tx, ty, length, sigma):
    """Velocity at points P induced by constant source panels (lab frame)."""
    dx = px[:, None] - ax[None, :]
    dy = py[:, None] - ay[None, :]
    xl = dx * tx + dy * ty
    zl = -dx * ty + dy * tx
    x2 = xl - length
    r1 = xl**2 + zl**2
    r2 = x2**2 + zl**2
    ul = 0.25 / pi * np.log(r1 / r2) * sigma
    wl = np.arctan2(zl * xl - zl * x2, xl * x2 + zl * zl) / _TWO_PI * sigma
    return (ul * tx - wl * ty).sum(axis=1), (ul * ty + wl * tx).sum(axis=1)


def _march(
    geom: _Geometry,
    h: np.ndarray,
    hdot: np.ndarray,
    theta: np.ndarray,
    thetadot: np.ndarray,
    dt: float,
    speed: float,
    density: float,
    free_wake: bool = False,
    core: float = 0.05,
    chord: float = 1.0,
    period_steps: int | None = None,
) -> _Loads:
    """Time-march the panel method from rest through the samples of (h, hdot, theta, thetadot).

    ``period_steps`` (S): the positions repeat with this period (``simulate`` tiles one cycle).
    The wake's influence on the body at step k is the matrix ``ang`` (collocation points x wake
    segments): column j is the potential of segment j (node j+1 -> node j) at unit strength. In
    a prescribed wake, column j at step k equals column j - S at step k - S, bit for bit: the body
    is where it was (it does not move along x, and its pose repeats), and nodes j and j+1 were
    placed by the shedding rule from the same trailing-edge positions and then moved by the same
    additions of U dt. Node 0 is the exception: its "trailing edge a step ago" is clamped to the
    start (``kp = max(k - 1, 0)``). So at each step only the S + 1 oldest columns are computed
    (segments 0 to S: their counterparts one period earlier do not exist or are segment 0), and
    the rest are copied from the step one period earlier: over 4 cycles 2.3x fewer columns (the
    wake's columns were three quarters of a simulation's time). ``tests/test_panel.py`` checks
    the loads equal, bit for bit, those computed without the copy. The copy is used only where
    ``h`` and ``theta`` (and so the trailing edge) are exactly S-periodic, and not in a free wake
    (it moves with its own velocity field). The columns kept for the next period take about
    8 N S^2 (cycles - 1.5) bytes (N panels): 25 MB at 120 panels, 100 steps and 4 cycles; beyond
    :data:`_WAKE_COPY_BYTES` a step keeps none and its successor computes every column.
    """
    nsteps = h.size
    lag = _NEAR_WAKE
    xc, yc = geom.xc, geom.yc
    txb, tyb, nxb, nyb = geom.tx, geom.ty, geom.nx, geom.ny
    wl = geom.length
    mom_arm = xc * nyb - yc * nxb  # z-moment arm of a normal pressure force
    cap = nsteps + 2
    wx = np.empty(cap)  # wake nodes, index 0 = oldest
    wy = np.empty(cap)
    wmu = np.empty(cap)  # segment k joins node k+1 (newer) -> node k (older)
    thrust = np.empty(nsteps)
    lateral = np.empty(nsteps)
    moment = np.empty(nsteps)
    mu_prev = mu_prev2 = None
    delta2 = (core * chord) ** 2

    # TE positions at every step (lab frame)
    te_x = geom.xn[0] * np.cos(theta) + geom.yn[0] * np.sin(theta)
    te_y = h - geom.xn[0] * np.sin(theta) + geom.yn[0] * np.cos(theta)
    # at step k, segment j > S takes its column from segment j - S at step k - S (S = period_steps)
    S = period_steps if (not free_wake and period_steps is not None and 1 <= period_steps < nsteps) else None
    if S is not None and not all(np.array_equal(a[S:], a[:-S]) for a in (h, theta, te_x, te_y)):
        S = None  # positions that are not exactly periodic: every column computed
    previous: dict[int, np.ndarray] = {}  # k mod S -> the wake's columns at step k, for step k + S
    kept = 0  # bytes in ``previous``
    # the first wake node (TE at the previous step := TE at the start)
    wx[0] = te_x[0] + lag * speed * dt
    wy[0] = te_y[0]
    m = 1  # number of wake nodes
    for k in range(nsteps):
        c, s = np.cos(theta[k]), np.sin(theta[k])
        px = xc * c + yc * s
        py = h[k] - xc * s + yc * c
        tex = geom.xn[0] * c + geom.yn[0] * s
        tey = h[k] - geom.xn[0] * s + geom.yn[0] * c
        # body-point velocity relative to the fluid at rest, body components, then along t, n
        vc = -speed * c - hdot[k] * s + thetadot[k] * yc
        vn = -speed * s + hdot[k] * c - thetadot[k] * xc
        vt = vc * txb + vn * tyb
        sigma = vc * nxb + vn * nyb
        rhs = -(geom.src @ sigma)
        if m > 1:
            before = previous.pop(k % S, None) if S is not None else None
            if before is not None:
                kept -= before.nbytes
                ang = np.empty((xc.size, k))
                ang[:, : S + 1] = _chain_angles(px, py, wx[: S + 2], wy[: S + 2])
                ang[:, S + 1 :] = before[:, 1 : k - S]
            else:
                ang = _chain_angles(px, py, wx[:m], wy[:m])
            if S is not None and k + S < nsteps and kept + ang.nbytes <= _WAKE_COPY_BYTES:
                previous[k % S] = ang
                kept += ang.nbytes
            rhs -= ang @ wmu[: m - 1]
        cnw = _doublet(px, py, tex, tey, wx[m - 1], wy[m - 1])
        mu = _solve(geom, rhs, cnw)
        muw = mu[-1] - mu[0]
        # pressure
        if mu_prev is None:
            dmu = 0.0
        elif mu_prev2 is None:
            dmu = (mu - mu_prev) / dt
        else:
            dmu = (3.0 * mu - 4.0 * mu_prev + mu_prev2) / (2.0 * dt)
        qt = geom.deriv @ mu - vt
        q = 0.5 * qt * qt - 0.5 * (vt * vt + sigma * sigma) + dmu
        ql = density * q * wl
        fc = ql @ nxb
        fn = ql @ nyb
        fx = fc * c + fn * s
        fy = -fc * s + fn * c
        thrust[k] = -fx
        lateral[k] = fy
        moment[k] = -(ql @ mom_arm)
        mu_prev2, mu_prev = mu_prev, mu
        # shed the near-wake panel (strength muw); its far node moves to the midpoint of the
        # material segment it represents: from the TE now to the TE a step ago, convected
        kp = max(k - 1, 0)
        wx[m - 1] = 0.5 * (tex + te_x[kp] + speed * dt)
        wy[m - 1] = 0.5 * (tey + te_y[kp])
        if free_wake:
            gw = np.empty(m)
            gw[:-1] = wmu[: m - 1]
            gw[-1] = muw
            gw[1:] -= wmu[: m - 1]
            # body doublets -> vortices at interior nodes; the TE vortex cancels the near-wake one
            gb = mu[:-1] - mu[1:]
            bx = geom.xn[1:-1] * c + geom.yn[1:-1] * s
            by = h[k] - geom.xn[1:-1] * s + geom.yn[1:-1] * c
            ax = geom.xn[:-1] * c + geom.yn[:-1] * s
            ay = h[k] - geom.xn[:-1] * s + geom.yn[:-1] * c
            tlx, tly = txb * c + tyb * s, -txb * s + tyb * c
            qx, qy = wx[:m], wy[:m]
            u1, v1 = _vortex_velocity(
                qx, qy, np.concatenate((qx, bx)), np.concatenate((qy, by)), np.concatenate((gw, gb)), delta2
            )
            u2, v2 = _source_velocity(qx, qy, ax, ay, tlx, tly, wl, sigma)
            wx[:m] += (speed + u1 + u2) * dt
            wy[:m] += (v1 + v2) * dt
        else:
            wx[:m] += speed * dt
        wmu[m - 1] = muw
        # the next near-wake node: a quarter of the way from the next TE position to the
        # material point leaving the TE now
        kn = min(k + 1, nsteps - 1)
        wx[m] = te_x[kn] + lag * (tex + speed * dt - te_x[kn])
        wy[m] = te_y[kn] + lag * (tey - te_y[kn])
        m += 1
    return _Loads(thrust, lateral, moment)


def _check_motion(name: str, a: np.ndarray, steps: int) -> np.ndarray:
    a = np.asarray(a, dtype=float)
    if a.shape != (steps,):
        raise ValueError(f"{name} must have shape ({steps},) = (options.steps,), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite")
    return a


def simulate(
    period: float,
    h: np.ndarray,
    hdot: np.ndarray,
    theta: np.ndarray,
    thetadot: np.ndarray,
    *,
    speed: float,
    chord: float,
    pivot: float,
    density: float,
    options: PanelOptions = PanelOptions(),
) -> PanelResult:
    """Panel-method loads of a periodic heave/pitch motion, started from rest.

    Parameters
    ----------
    period : float
        Motion period T (s).
    h, hdot : ndarray
        Pivot heave (m, +y up) and heave velocity (m/s), sampled at ``t_k = k T / steps``,
        ``k = 0 .. steps-1`` (one period; the solver repeats it).
    theta, thetadot : ndarray
        Pitch (rad, nose-up positive) and pitch rate (rad/s), same samples.
    speed : float
        Free-stream speed U (m/s), along +x.
    chord : float
        Chord c (m).
    pivot : float
        Pivot position x0 as a fraction of chord behind the leading edge (-).
    density : float
        Fluid density rho (kg/m^3).
    options : PanelOptions
        Discretisation (panels, steps per period, cycles) and geometry.

    Returns
    -------
    PanelResult
        The last cycle's loads (pressure only), the mean thrust of each cycle and the relative
        change of the last two.

    Notes
    -----
    The motion starts impulsively at t = 0 (the impulse of the first step is left out). The
    cycle-mean thrust changes by less than 0.5% from one cycle to the next from cycle 2 on for
    small-amplitude motions and from cycle 4 on for the paper's large-amplitude case (0.40%
    between cycles 3 and 4), hence the default of 4 cycles. Beyond that the mean still drifts
    slowly, roughly like 1/cycles (the wake is only ``cycles`` periods long and the far end of
    its momentum jet recedes at U): for the paper case it falls by another 0.5% from cycle 4 to
    cycle 8. Cost grows with the square of the number of steps (wake length x panels per step).
    ``speed`` may be 0 (no free stream).
    """
    t0 = time.perf_counter()
    steps = options.steps
    if not (period > 0 and chord > 0 and density > 0 and speed >= 0):
        raise ValueError("period, chord and density must be > 0 and speed >= 0")
    arrays = [
        _check_motion(nm, a, steps)
        for nm, a in zip(("h", "hdot", "theta", "thetadot"), (h, hdot, theta, thetadot), strict=True)
    ]
    reps = [np.tile(a, options.cycles) for a in arrays]
    geom = _geometry(options, chord, pivot)
    dt = period / steps
    loads = _march(geom, *reps, dt, speed, density, options.free_wake, options.core, chord, period_steps=steps)
    cyc = loads.thrust.reshape(options.cycles, steps).mean(axis=1)
    change = float(abs(cyc[-1] - cyc[-2]) / abs(cyc[-1])) if options.cycles > 1 and cyc[-1] != 0 else float("nan")
    last = slice((options.cycles - 1) * steps, options.cycles * steps)
    thrust, lateral, moment = loads.thrust[last], loads.lateral[last], loads.moment[last]
    power = -(lateral * arrays[1] + moment * arrays[3])
    q = 0.5 * density * speed**2 * chord
    ct = float(thrust.mean() / q) if q > 0 else float("nan")
    cp = float(power.mean() / (q * speed)) if q > 0 else float("nan")
    return PanelResult(
        t=np.arange(steps) * dt,
        thrust=thrust,
        lateral=lateral,
        moment=moment,
        power=power,
        cycle_thrust=cyc,
        periodic_change=change,
        run_time=time.perf_counter() - t0,
        ct=ct,
        cp=cp,
    )


def steady_lift_coefficient(alpha: float, options: PanelOptions = PanelOptions()) -> float:
    """Steady lift coefficient of the section at angle of attack ``alpha`` (rad).

    The same body matrices as :func:`simulate`, with a steady wake: one semi-infinite doublet
    panel from the TE along the free stream (approximated by a straight panel 10^6 chords
    long), strength from the Kutta condition; lift (normal to the free stream) from the
    integrated steady pressure ``Cp = 1 - (Q/U)^2``.

    Parameters
    ----------
    alpha : float
        Angle of attack (rad), nose-up positive.
    options : PanelOptions
        Panels and section (``steps``, ``cycles`` are not used).

    Returns
    -------
    float
        ``CL = Fy / (0.5 rho U^2 c)`` (-).
    """
    geom = _geometry(options, 1.0, 0.25)
    c, s = np.cos(alpha), np.sin(alpha)
    # body frame: the free stream direction (lab +x) is (cos alpha, sin alpha)
    far = 1e6
    cw = _doublet(geom.xc, geom.yc, geom.xn[0], geom.yn[0], geom.xn[0] + far * c, geom.yn[0] + far * s)
    vc = -c * np.ones(geom.n)
    vn = -s * np.ones(geom.n)
    vt = vc * geom.tx + vn * geom.ty
    sigma = vc * geom.nx + vn * geom.ny
    rhs = -(geom.src @ sigma)
    mu = _solve(geom, rhs, cw)
    qt = geom.deriv @ mu - vt
    q = 0.5 * qt**2 - 0.5  # (p_inf - p)/rho with U = 1, rho = 1
    fc = np.sum(q * geom.length * geom.nx)
    fn = np.sum(q * geom.length * geom.ny)
    fy = -fc * s + fn * c
    return float(fy / 0.5)


def impulsive_start(
    alpha: float, semichords: float, options: PanelOptions = PanelOptions()
) -> tuple[np.ndarray, np.ndarray]:
    """Lift history of the section after an impulsive start at angle ``alpha`` (rad).

    The foil (pitch ``alpha``, no heave) is set in motion at U and marched ``options.steps``
    steps of ``ds = semichords / options.steps`` semichords. The first step already sheds the
    vorticity of one step's travel (the wake segment from the TE to one step downstream), so the
    scheme's start is one step before its first solution: ``s_k = (k+1) ds``. (The start is only
    resolved to a step; taking ``s_k = (k + 1/2) ds`` instead, the centre of the first segment,
    fits Wagner's function slightly better at coarse steps: 0.2% instead of 0.9% at s = 1 for
    ds = 0.1, NACA0002, 240 panels.) Compare ``cl / steady_lift_coefficient(alpha)`` with
    Wagner's function (:func:`foilopt.model.classical.wagner`).

    Parameters
    ----------
    alpha : float
        Angle of attack (rad).
    semichords : float
        Distance travelled over the run, in semichords (-).
    options : PanelOptions
        Panels, section, free wake; ``steps`` is the number of steps of the run.

    Returns
    -------
    s, cl : ndarray
        Semichords travelled since the start, and ``CL = Fy / (0.5 rho U^2 c)`` (-).
    """
    n = options.steps
    geom = _geometry(options, 1.0, 0.25)
    ds = semichords / n
    dt = 0.5 * ds  # U = 1, b = 1/2
    zero = np.zeros(n)
    loads = _march(geom, zero, zero, np.full(n, float(alpha)), zero, dt, 1.0, 1.0, options.free_wake, options.core)
    return (np.arange(1, n + 1) * ds, loads.lateral / 0.5)
