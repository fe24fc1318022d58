"""Theodorsen's lift-deficiency function C(k)."""

from __future__ import annotations

from typing import Literal

import numpy as np
from scipy.special import hankel2

TheodorsenOption = Literal["abs", "real", "none"]


def theodorsen(k: float | np.ndarray) -> complex | np.ndarray:
    """Theodorsen function ``C(k) = H1(k) / (H1(k) + i H0(k))``, Hn the Hankel functions of the second kind.

    Parameters
    ----------
    k : float or array
        Reduced frequency ``pi f c / U`` (dimensionless, >= 0).

    Returns
    -------
    complex or array of complex
        ``C(k)``, with the quasi-steady limit ``C(0) = 1``.
    """
    k_arr = np.asarray(k, dtype=float)
    if np.any(k_arr < 0) or not np.all(np.isfinite(k_arr)):
        raise ValueError(f"reduced frequency must be finite and >= 0, got {k!r}")
    out = np.ones(k_arr.shape, dtype=complex)
    pos = k_arr > 0
    h1 = hankel2(1, k_arr[pos])
    h0 = hankel2(0, k_arr[pos])
    out[pos] = h1 / (h1 + 1j * h0)
    return complex(out) if out.ndim == 0 else out


def lift_factor(k: float, option: TheodorsenOption) -> float:
    """The real factor ``F(k)`` applied to the circulatory lift (docs/model.md section 4).

    Parameters
    ----------
    k : float
        Reduced frequency (dimensionless).
    option : {"abs", "real", "none"}
        ``|C(k)|``, ``Re C(k)`` or 1.
    """
    if option == "none":
        return 1.0
    c = theodorsen(k)
    if option == "abs":
        return float(abs(c))
    if option == "real":
        return float(c.real)
    raise ValueError(f"theodorsen option must be 'abs', 'real' or 'none', got {option!r}")
