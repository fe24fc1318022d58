"""The measured thrust and efficiency shipped with foilopt (``data/experiments.csv``)."""

from __future__ import annotations

from importlib import resources

import pandas as pd

#: Conditions of the experiments (from the file's header): compare only like with like.
EXPERIMENT_CONDITIONS = {"heave_amplitude": 0.75, "alpha_max_deg": 15.0, "phase_deg": 90.0}
#: The foil's conditions of the measurements: the pivot (from the leading edge, chords) moves the
#: pitch-heave coupling, so a problem pivoting elsewhere is not the experiments' case either.
EXPERIMENT_FOIL = {"pivot": 1.0 / 3.0}


def load_experiments() -> pd.DataFrame:
    """Measured CT and efficiency against St (MIT towing tank, digitised).

    Parameters
    ----------
    None
        The data ship with the package (``foilopt/data/experiments.csv``): h0/c = 0.75,
        alpha_max = 15 deg, phase 90 deg, pivot at c/3, NACA0012 (the source paper's case).

    Returns
    -------
    pandas.DataFrame
        Columns ``quantity`` ("CT" or "eta"), ``St``, ``value`` (-), ``source``
        ("digitised" points read off a figure, +-0.02; "point": a quoted operating point).
    """
    with resources.files("foilopt").joinpath("data/experiments.csv").open("r", encoding="utf-8") as fh:
        return pd.read_csv(fh, comment="#")
