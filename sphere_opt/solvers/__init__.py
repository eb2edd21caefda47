"""Solvers: each turns a :class:`~sphere_opt.core.problem.Problem` into a :class:`~sphere_opt.io.result.Result`.

The solvers are listed once, in :mod:`sphere_opt.solvers.registry`. :func:`solve` is the one
entry point, in the manner of scipy's ``solve_ivp(method=...)``::

    problem, _ = sphere_opt.load_problem("problems/straight_power.yaml")
    result = sphere_opt.solve(problem)          # the file's solver and settings
    result = sphere_opt.solve(problem, "ga")    # the file's ga section
"""

from __future__ import annotations

from pydantic import BaseModel, ValidationError

from ..core.errors import ConfigError
from ..nlp.iterations import Progress, verbose_table
from . import registry


def available() -> list[str]:
    """The registered solvers' names."""
    return list(registry.names())


def options_for(problem, name: str, options=None):
    """The Options solver ``name`` runs ``problem`` with: ``options`` when it is that solver's
    ``Options``; the problem's own (its file's section, else the defaults) updated by ``options``
    when it is a mapping or None. TypeError for anything else, or another solver's Options."""
    spec = registry.get(name)
    if isinstance(options, spec.Options):
        return options
    if isinstance(options, BaseModel):
        owner = next(
            (f"{s.module.__name__.rsplit('.', 1)[-1]}.Options" for s in registry.specs() if type(options) is s.Options),
            type(options).__name__,
        )
        raise TypeError(
            f"options: got {owner}, but solver {name!r} takes "
            f"{spec.module.__name__.rsplit('.', 1)[-1]}.Options, a dict of its fields, or None"
        )
    if options is not None and not isinstance(options, dict):
        raise TypeError(f"options: expected None, a dict or solver {name!r}'s Options, not {type(options).__name__}")
    base = problem.solver_options.get(name)
    if not options:
        return base if base is not None else spec.Options()
    data = {} if base is None else base.model_dump(exclude_unset=True)
    try:
        return spec.Options.model_validate({**data, **options})
    except ValidationError as exc:
        err = exc.errors()[0]
        raise ConfigError(f"options: {'.'.join(map(str, err['loc']))}: {err['msg']}") from None


def default_solver(problem) -> str:
    """The solver :func:`solve` uses when none is named: the problem file's ``solver``, else
    ``simulate`` for prescribed torques, else ``collocation``."""
    return problem.solver or registry.default_name("simulate" if problem.law is not None else "optimize")


def applicable_solver(problem, solver: str | None = None) -> str:
    """``solver`` (default :func:`default_solver`) after checking that it is registered and
    applies to ``problem``; ValueError otherwise."""
    name = solver or default_solver(problem)
    if not registry.get(name).applies(problem):
        fits = [s.name for s in registry.specs() if s.applies(problem)]
        raise ValueError(f"solver {name!r} does not apply to problem {problem.name!r}; its solvers: {', '.join(fits)}")
    return name


def _check_arguments(problem, solver, guess, callback) -> str:
    """The solver's name; TypeError or ValueError naming a misused argument."""
    from ..core.problem import Problem
    from ..core.result import Result
    from ..core.trajectory import Trajectory

    if not isinstance(problem, Problem):
        hint = " (to solve a file: problem, _ = sphere_opt.load_problem(path))" if isinstance(problem, str) else ""
        raise TypeError(f"problem: expected a sphere_opt.Problem, not {type(problem).__name__}{hint}")
    if solver is not None and not isinstance(solver, str):
        raise TypeError(
            f"solver: expected one solver name ({', '.join(registry.names())}), not "
            f"{type(solver).__name__}; to run several, call solve() once each or use compare"
        )
    name = solver or default_solver(problem)
    spec = registry.get(name)
    if guess is not None and not isinstance(guess, (Result, Trajectory)):
        raise TypeError(f"guess: expected a Result, a Trajectory or None, not {type(guess).__name__}")
    if guess is not None and not spec.warm_start:
        raise ValueError(f"guess: solver {name!r} takes no guess (it is not an iterative search)")
    if callback is not None and not callable(callback):
        raise TypeError(f"callback: expected a function callback(progress) or None, not {type(callback).__name__}")
    if callback is not None and not spec.callback:
        raise ValueError(f"callback: solver {name!r} has no iterations to report")
    return name


def solve(
    problem,
    solver: str | None = None,
    options=None,
    guess=None,
    progress: bool = False,
    callback=None,
    verbose: bool = False,
):
    """Solve ``problem`` with ``solver``.

    Args:
        problem: a :class:`~sphere_opt.core.problem.Problem` (``load_problem(path)[0]``, or built in
            Python).
        solver: a registered name (``sphere_opt.solvers.registry.names()``); default: the
            problem file's ``solver``, else ``simulate`` for prescribed torques, else
            ``collocation``.
        options: None for the problem's own settings for that solver (its file's section, else
            the defaults); a dict of changes to them; or the solver's ``Options`` (used as is).
        guess: a Result or Trajectory to warm-start from (iterative solvers only).
        progress: print progress lines / a progress bar.
        callback: ``callback(progress)`` with a :class:`~sphere_opt.nlp.iterations.Progress`
            after every IPOPT iteration or GA generation; returning True stops the solver, which
            then reports ``status: interrupted`` with the best found so far.
        verbose: IPOPT's own log (solvers with ``ipopt`` options), else a table row per
            iteration or generation.
    """
    name = _check_arguments(problem, solver, guess, callback)
    spec = registry.get(name)
    opts = options_for(problem, name, options)
    if verbose and "ipopt" in spec.Options.model_fields:
        opts = opts.model_copy(update={"ipopt": {**opts.ipopt, "print_level": 5}})
    elif verbose and spec.callback:  # the table replaces the progress bar
        callback, progress = verbose_table(callback), False
    kwargs = {"callback": callback} if spec.callback else {}
    return spec.solve(problem, opts, guess=guess, progress=progress, **kwargs)


__all__ = ["Progress", "applicable_solver", "available", "default_solver", "options_for", "registry", "solve"]
