"""foilopt: thrust-optimal angle-of-attack profiles for heaving and pitching foils."""

from foilopt.io.schema import Problem, ProblemError
from foilopt.model.evaluate import Metrics, evaluate
from foilopt.model.kinematics import ModelError

__version__ = "0.1.0"

from foilopt.ocp.solve import Solution, optimize  # noqa: E402  (needs __version__)

__all__ = ["Metrics", "ModelError", "Problem", "ProblemError", "Solution", "evaluate", "optimize", "__version__"]
