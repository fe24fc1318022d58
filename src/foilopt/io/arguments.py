"""The Python API's own arguments, checked before any work (the problem's keys are
:mod:`foilopt.io.schema`'s): a wrong type is a ``TypeError``, a wrong value a one-line
:class:`~foilopt.io.schema.ProblemError` naming the call, the argument, the value and what was
expected. The CLI never passes either (argparse checks its flags): these are for notebooks.
"""

from __future__ import annotations

import difflib
import functools
import inspect
import math
import numbers
import os
import re
from collections.abc import Callable, Iterable
from typing import Any, TypeVar

from foilopt.io.schema import Problem, ProblemError, is_bool

#: Sections that make the case: a solution of a problem that differs in them is another case's (the
#: force model may differ: a cycle is scored by every model whatever it was solved with).
CASE_SECTIONS = ("flow", "foil", "motion")


_F = TypeVar("_F", bound=Callable[..., Any])


def unexpected_keyword(call: str, key: str, names: Iterable[str], expected: str | None = None) -> TypeError:
    """``optimize: unexpected keyword 'mesh_chek' (did you mean 'mesh_check'?): expected ...``: the
    nearest of ``names`` and what the call takes (``expected``, default the names)."""
    names = list(names)
    near = difflib.get_close_matches(key, names, 1)
    return TypeError(f"{call}: unexpected keyword {key!r}" + (f" (did you mean {near[0]!r}?)" if near else "")
                     + f": expected {expected or ', '.join(names)}")  # fmt: skip


def keyword_hints(fn: _F | None = None, *, name: str | None = None) -> Any:
    """A public function whose misspelt keyword says the nearest right one and the ones it takes
    (:func:`unexpected_keyword`; Python 3.11's TypeError names neither). ``name``: the call's public
    name where it is exported under another (``profile_study``)."""

    def decorate(fn: _F) -> _F:
        kinds = (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)
        names = [n for n, par in inspect.signature(fn).parameters.items() if par.kind in kinds and n != "problem"]

        @functools.wraps(fn)
        def checked(*args: Any, **kwargs: Any) -> Any:
            for key in kwargs:
                if key not in names and key != "problem":
                    raise unexpected_keyword(name or fn.__name__, key, names)
            return fn(*args, **kwargs)

        return checked  # type: ignore[return-value]

    return decorate(fn) if fn is not None else decorate


def check_problem_argument(problem: Any, call: str) -> None:
    """``problem`` is a :class:`~foilopt.io.schema.Problem` (a path or a dict is not: say how to make one)."""
    if isinstance(problem, Problem):
        return
    if isinstance(problem, str | os.PathLike):
        hint = ": foilopt.Problem.from_toml(path) reads a problem file"
    elif isinstance(problem, dict):
        hint = ": foilopt.Problem.from_dict(d) takes a dict"
    else:
        hint = ""
    raise TypeError(f"{call}: problem = {problem!r:.60}: expected a foilopt.Problem{hint}")


#: A Dask scheduler's address: [protocol://]host:port (Dask takes tcp where the protocol is left out).
_SCHEDULER_RE = re.compile(r"^([A-Za-z][A-Za-z0-9+]*://)?([^\s/:\[\]]+|\[[0-9a-fA-F:]+\]):\d{1,5}$")


def checked_scheduler(problem: Problem, call: str, scheduler: Any) -> str | None:
    """``scheduler`` (None, or a Dask scheduler's address ``tcp://host:port``), checked before any
    work: the address's form, Dask's ``distributed`` installed, and the scheduler answering
    (within 30 s), each one line. (The run connects again: a probe costs milliseconds where a
    scheduler answers, and saves a traceback after the first solves where none does.)"""
    if scheduler is None:
        return None
    where = f"{problem.source}: {call}: scheduler = {scheduler!r:.80}"
    if not isinstance(scheduler, str) or not _SCHEDULER_RE.match(scheduler):
        raise ProblemError(f"{where}: expected a Dask scheduler's address [protocol://]host:port, e.g. "
                           "tcp://127.0.0.1:8786")  # fmt: skip
    try:
        from distributed import Client
    except ImportError:
        raise ProblemError(f"{where}: Dask's distributed is not installed (pip install 'foilopt[dask]')") from None
    try:
        with Client(scheduler, timeout="30s"):
            pass
    except (OSError, TimeoutError, ValueError) as exc:  # ValueError: an address or protocol Dask cannot use
        cause = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ProblemError(f"{where}: cannot connect to a scheduler there ({cause})") from None
    return scheduler


def check_flags(call: str, optional: tuple[str, ...] = (), **flags: Any) -> None:
    """Each flag is True or False (NumPy's too), or None where ``optional`` names it: ``"no"`` is
    not False (it is truthy: taken as a flag it would switch the step on)."""
    for name, value in flags.items():
        if value is None and name in optional:
            continue
        if not is_bool(value):
            either = "True, False or None" if name in optional else "True or False"
            raise TypeError(f"{call}: {name} = {value!r}: expected {either}")


def checked_study(
    problem: Any,
    call: str,
    jobs: Any,
    mesh_check: Any,
    show_progress: Any,
    background_panel: Any,
    background_baselines: Any = None,
) -> tuple[int, bool, bool, bool | None, bool | None]:
    """The arguments a front and a sweep share, checked and as Python's types (NumPy's flags too:
    a cache key reads them): ``jobs, mesh_check, show_progress, background_panel, background_baselines``."""
    check_problem_argument(problem, call)
    check_flags(call, ("background_panel", "background_baselines"), mesh_check=mesh_check,
                show_progress=show_progress, background_panel=background_panel,
                background_baselines=background_baselines)  # fmt: skip
    optional = lambda v: None if v is None else bool(v)  # noqa: E731
    return (checked_count(problem, call, "jobs", jobs), bool(mesh_check), bool(show_progress),
            optional(background_panel), optional(background_baselines))  # fmt: skip


def checked_count(problem: Problem, call: str, name: str, value: Any, lo: int = 1, hi: int | None = None) -> int:
    """An integer in [lo, hi] (NumPy's too), as int."""
    if is_bool(value) or not isinstance(value, numbers.Integral) or value < lo or (hi is not None and value > hi):
        span = f"in [{lo}, {hi}]" if hi is not None else f">= {lo}"
        raise ProblemError(f"{problem.source}: {call}: {name} = {value!r}: expected an integer {span}")
    return int(value)


def checked_limits(problem: Problem, call: str, values: Any, unit: str) -> list[float]:
    """A non-empty sequence of finite positive numbers (the limits of a front, in ``unit``), as floats."""
    expected = f"expected a list of finite numbers > 0 ({unit}), at most 10000"
    if isinstance(values, str | bytes) or not isinstance(values, Iterable):
        raise ProblemError(f"{problem.source}: {call}: limits = {values!r:.60}: {expected}")
    out = list(values)
    if not 0 < len(out) <= 10_000:
        raise ProblemError(f"{problem.source}: {call}: limits has {len(out)} values: {expected}")
    for v in out:
        if is_bool(v) or not isinstance(v, numbers.Real) or not math.isfinite(v) or v <= 0:
            raise ProblemError(f"{problem.source}: {call}: limits hold {v!r}: {expected}")
    return [float(v) for v in out]


def check_same_case(problem: Problem, solved: Problem, call: str) -> None:
    """``solved`` (a solution's problem) is the case ``problem`` describes: the same flow, foil and
    motion (its limits and force model may differ: a solution is scored as it is)."""
    here, there = problem.to_dict(), solved.to_dict()
    for section in CASE_SECTIONS:
        for key, value in here[section].items():
            if there[section].get(key) != value:
                raise ProblemError(
                    f"{problem.source}: {call}: the solution is of another case ([{section}] {key} = "
                    f"{there[section].get(key)!r} there, {value!r} here): expected an optimum of this problem"
                )
