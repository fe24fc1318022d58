"""A NumPy-like layer that also accepts CasADi symbols.

The force model (``forces.py``) is written once against these functions, so the
same source serves the NumPy evaluation of given motions and the CasADi NLP of
the optimiser (AeroSandbox's approach, kept to the few functions we need).
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

_CASADI_TYPES = (ca.SX, ca.MX, ca.DM)


def is_casadi(*args: Any) -> bool:
    """True when any argument is a CasADi SX, MX or DM object."""
    return any(isinstance(a, _CASADI_TYPES) for a in args)


def _dispatch(np_fn, ca_fn):
    def fn(*args):
        return ca_fn(*args) if is_casadi(*args) else np_fn(*args)

    fn.__name__ = np_fn.__name__
    fn.__doc__ = f"``{np_fn.__name__}`` for NumPy arrays or CasADi symbols."
    return fn


sin = _dispatch(np.sin, ca.sin)
cos = _dispatch(np.cos, ca.cos)
tan = _dispatch(np.tan, ca.tan)
arctan = _dispatch(np.arctan, ca.atan)
arctan2 = _dispatch(np.arctan2, ca.atan2)
sqrt = _dispatch(np.sqrt, ca.sqrt)
