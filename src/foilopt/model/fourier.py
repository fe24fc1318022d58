"""Truncated Fourier series of a periodic motion: what a rig driven by a few harmonics flaps.

A controller that takes h(t) and theta(t) as a handful of harmonics (a function generator, a
cam, a CPG) cannot follow a piecewise-polynomial optimum exactly. :class:`FourierSeries` fits
the first M harmonics of one channel, and :func:`truncated_motion` evaluates both series with
their exact derivatives on the problem's grid, so that the truncated motion is scored and its
peaks checked like any other (:func:`foilopt.model.motion.evaluate_trajectory`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from foilopt.io.schema import Problem
from foilopt.model.motion import kinematics_table, midpoint_grid

#: How a table of :meth:`FourierSeries.table` reads (its rows m = 0..M, f_m their frequencies).
SERIES_FORM = "x(t) = sum over m of x_cos[m] cos(2 pi f_m t) + x_sin[m] sin(2 pi f_m t), t in s from the cycle's start"


@dataclass(frozen=True)
class FourierSeries:
    """``x(t) = mean + sum_m cos[m] cos(m w t) + sin[m] sin(m w t)``, m = 1..M, w = 2 pi / period.

    Attributes
    ----------
    period : float
        The period T (s).
    mean : float
        The constant term (the channel's unit: m or rad).
    cos, sin : ndarray, shape (M,)
        Coefficients of harmonics 1..M (the channel's unit).
    """

    period: float
    mean: float
    cos: np.ndarray
    sin: np.ndarray

    @classmethod
    def fit(cls, values: np.ndarray, period: float, harmonics: int) -> FourierSeries:
        """The first ``harmonics`` harmonics of ``values``, uniform samples over one period from
        t = 0 (the discrete Fourier transform: exact for a series of at most ``len(values) / 2 - 1``
        harmonics, and the least-squares fit of M harmonics to the samples)."""
        values = np.asarray(values, dtype=float)
        n = values.size
        if not 1 <= harmonics < n / 2:
            raise ValueError(f"harmonics = {harmonics}: expected 1 to {int(np.ceil(n / 2)) - 1} for {n} samples")
        spec = np.fft.rfft(values) / n
        m = np.arange(1, harmonics + 1)
        return cls(period, float(spec[0].real), 2 * spec[m].real, -2 * spec[m].imag)

    @classmethod
    def fit_samples(cls, t: np.ndarray, values: np.ndarray, period: float, harmonics: int) -> FourierSeries:
        """The least-squares fit of the first ``harmonics`` harmonics of period ``period`` (s) to
        samples at any times ``t`` (s, within one period): a measured log's smooth motion, its
        noise (broadband) left out. Needs more samples than coefficients, 2 M + 1."""
        t, values = np.asarray(t, dtype=float), np.asarray(values, dtype=float)
        if not 1 <= harmonics or 2 * harmonics + 1 >= t.size:
            raise ValueError(f"harmonics = {harmonics}: expected 1 to {(t.size - 2) // 2} for {t.size} samples "
                             "(more samples than the 2 M + 1 coefficients)")  # fmt: skip
        phase = np.outer(t, 2 * np.pi / period * np.arange(1, harmonics + 1))
        basis = np.hstack([np.ones((t.size, 1)), np.cos(phase), np.sin(phase)])
        coef, *_ = np.linalg.lstsq(basis, values, rcond=None)
        return cls(period, float(coef[0]), coef[1 : harmonics + 1], coef[harmonics + 1 :])

    @property
    def harmonics(self) -> int:
        return int(self.cos.size)

    def __call__(self, t: np.ndarray, derivative: int = 0) -> np.ndarray:
        """The series (or its ``derivative``-th time derivative) at times ``t`` (s)."""
        t = np.asarray(t, dtype=float)
        w = 2 * np.pi / self.period * np.arange(1, self.harmonics + 1)
        phase = np.outer(t, w)
        # d/dt of (c cos + s sin) turns (c, s) into w (s, -c)
        c, s = self.cos.copy(), self.sin.copy()
        for _ in range(derivative):
            c, s = w * s, -w * c
        out = np.cos(phase) @ c + np.sin(phase) @ s
        return out + (self.mean if derivative == 0 else 0.0)

    def table(self, name: str, unit: str) -> pd.DataFrame:
        """Rows ``harmonic, frequency [Hz], <name>_cos [unit], <name>_sin [unit]``, the mean as harmonic 0
        (:data:`SERIES_FORM`)."""
        m = np.arange(self.harmonics + 1)
        return pd.DataFrame(
            {
                "harmonic": m,
                "frequency [Hz]": m / self.period,
                f"{name}_cos [{unit}]": np.append(self.mean, self.cos),
                f"{name}_sin [{unit}]": np.append(0.0, self.sin),
            }
        )


def truncated_motion(problem: Problem, h: FourierSeries, theta: FourierSeries) -> pd.DataFrame:
    """The motion of two series on the problem's midpoint grid, with exact derivatives."""
    t = midpoint_grid(problem)
    cols = {}
    for name, series in (("h", h), ("theta", theta)):
        cols[name], cols[f"{name}dot"], cols[f"{name}ddot"] = (series(t, k) for k in range(3))
    return kinematics_table(problem, t, cols)
