"""foilopt: thrust-optimal motions (heave and pitch cycles under actuator limits) for flapping foils,
with the evidence of how far each optimum is verified; the paper's alpha profiles are its baselines.

The public API:

- :class:`Problem` -- a validated problem file (``Problem.from_toml``, ``from_dict``, ``replace``);
- :func:`evaluate` -- CT, CP, efficiency, exact peaks and the cycle of a prescribed alpha profile;
- :func:`evaluate_motion` -- any periodic heave and pitch motion, by any of the three force models;
- :func:`optimize` -- the thrust-optimal cycle under actuation limits, verified (:class:`Solution`);
- :func:`pareto` -- the front of optimal CT against one limit (an acceleration or an actuator load);
  :class:`NoFront` where there is none (its ``status``: infeasible or failed);
- :func:`smallest_limit_for` -- the smallest limit that still gives a CT target (the inverse question);
- ``Solution.setpoints`` and ``Solution.fourier`` -- the optimum for a motion controller;
- :func:`sweep` -- optimal CT and gain over a grid of St, h0/c, alpha_max and limit ratio;
- :func:`profile_study` -- the source paper's profile comparison (Figs. 5, 9, 10, Table 1);
- :func:`family_curve` -- the modified(beta) family's CT against its peak acceleration;
- :func:`score_trajectory` -- one cycle scored by the quasi-steady, unsteady or panel model;
- :func:`crosscheck` -- the optimum, its baseline and the paper's profiles by all three models;
- :func:`panel_corrected` -- the best cycle a trust-region loop finds with the panel method as judge;
- :func:`tracking` -- the optimum and its baseline under the same tracking errors of a rig;
- :func:`load_experiments` -- the shipped towing-tank measurements;
- ``foilopt.plots`` -- the figures, from those tables.
"""

from typing import TYPE_CHECKING

from foilopt.io.schema import Problem, ProblemError
from foilopt.model.errors import ModelError
from foilopt.version import __version__

# The rest is imported on first use (PEP 562): CasADi, SciPy and pandas take seconds to load, and
# ``foilopt --help`` needs none of them. A subpackage's modules are imported by name
# (``import foilopt.ocp.solve``), as in any package.
_LAZY = {
    "load_experiments": "foilopt.io.experiments",
    "Metrics": "foilopt.model.evaluate",
    "evaluate": "foilopt.model.evaluate",
    "evaluate_motion": "foilopt.model.motion",
    "score_trajectory": "foilopt.model.scoring",
    "panel_corrected": "foilopt.ocp.correct",
    "smallest_limit_for": "foilopt.ocp.size",
    "Solution": "foilopt.ocp.solution",
    "optimize": "foilopt.ocp.solve",
    "smallest_limit": "foilopt.ocp.solve",
    "crosscheck": "foilopt.studies.crosscheck",
    "profile_study": "foilopt.studies.paper",  # run_profile_study there
    "NoFront": "foilopt.studies.pareto",
    "family_curve": "foilopt.studies.pareto",
    "pareto": "foilopt.studies.pareto",
    "sweep": "foilopt.studies.sweep",
    "Tracking": "foilopt.studies.tracking",
    "tracking": "foilopt.studies.tracking",
}
_RENAMED = {"profile_study": "run_profile_study"}

if TYPE_CHECKING:
    from foilopt.io.experiments import load_experiments
    from foilopt.model.evaluate import Metrics, evaluate
    from foilopt.model.motion import evaluate_motion
    from foilopt.model.scoring import score_trajectory
    from foilopt.ocp.correct import panel_corrected
    from foilopt.ocp.size import smallest_limit_for
    from foilopt.ocp.solution import Solution
    from foilopt.ocp.solve import optimize, smallest_limit
    from foilopt.studies.crosscheck import crosscheck
    from foilopt.studies.paper import run_profile_study as profile_study
    from foilopt.studies.pareto import NoFront, family_curve, pareto
    from foilopt.studies.sweep import sweep
    from foilopt.studies.tracking import Tracking, tracking

__all__ = [
    "Metrics",
    "ModelError",
    "NoFront",
    "Problem",
    "ProblemError",
    "Solution",
    "Tracking",
    "__version__",
    "crosscheck",
    "evaluate",
    "evaluate_motion",
    "family_curve",
    "load_experiments",
    "optimize",
    "panel_corrected",
    "pareto",
    "profile_study",
    "score_trajectory",
    "smallest_limit",
    "smallest_limit_for",
    "sweep",
    "tracking",
]


def __getattr__(name: str):
    import importlib

    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), _RENAMED.get(name, name))
        globals()[name] = value  # once: the next look-up is a plain attribute
        return value
    if name == "plots":  # it pulls in matplotlib
        return importlib.import_module("foilopt.plots")
    raise AttributeError(f"module 'foilopt' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__, "plots"})
