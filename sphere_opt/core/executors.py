"""One interface for independent runs (multi-starts, GA runs over seeds, Pareto chains,
``compare``'s solvers): a :class:`concurrent.futures.Executor`.

* :class:`SerialExecutor`: runs each task at ``submit``, in this process (the default).
* ``--jobs N``: a :class:`~concurrent.futures.ProcessPoolExecutor` of N local processes
  (``spawn``ed: CasADi and the compiled rollouts hold threads that a fork would copy badly).
* ``--dask ADDRESS``: a Dask distributed cluster, through Dask's own client and its
  ``Client.get_executor()`` (a ``concurrent.futures.Executor``); no scheduler is written here.

Tasks carry only picklable data (a :class:`~sphere_opt.core.problem.Problem` pickles, with its CasADi
Functions) and return plain data; their order of completion never changes a result, since
:func:`run_all` collects results in submission order. Code that runs tasks asks
:func:`current` for the executor, which :func:`using` sets for a ``with`` block, so solver
signatures stay as they are::

    with executors.from_args(jobs=2) as ex, executors.using(ex):
        result = sphere_opt.solve(problem, "shooting")   # starts run on two processes
"""

from __future__ import annotations

import argparse
import contextvars
import multiprocessing
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from contextlib import AbstractContextManager, contextmanager
from typing import Any, ParamSpec, TypeVar

P = ParamSpec("P")
T = TypeVar("T")

_CURRENT: contextvars.ContextVar[Executor | None] = contextvars.ContextVar("sphere_opt_executor", default=None)


class SerialExecutor(Executor):
    """Runs every task at ``submit`` in the calling process; a task's exception is kept in its
    future (raised by ``result()``), a KeyboardInterrupt propagates at once."""

    def submit(self, fn: Callable[P, T], /, *args: P.args, **kwargs: P.kwargs) -> Future[T]:
        fut: Future[T] = Future()
        try:
            fut.set_result(fn(*args, **kwargs))
        except Exception as exc:  # noqa: BLE001 - handed to the caller through the future
            fut.set_exception(exc)
        return fut


def current() -> Executor:
    """The executor set by :func:`using`, else a :class:`SerialExecutor`."""
    return _CURRENT.get() or SerialExecutor()


@contextmanager
def using(executor: Executor | None) -> Iterator[Executor | None]:
    """Make ``executor`` the :func:`current` one inside the ``with`` block (None: serial)."""
    token = _CURRENT.set(executor)
    try:
        yield executor
    finally:
        _CURRENT.reset(token)


@contextmanager
def from_args(jobs: int | None = None, dask: str | None = None) -> Iterator[Executor]:
    """The executor for ``--jobs N`` / ``--dask ADDRESS`` (neither, or jobs <= 1: serial), shut
    down on leaving the block. Raises ValueError with a one-line message on bad arguments."""
    if dask is not None and jobs not in (None, 1):
        raise ValueError("give either --jobs or --dask, not both")
    if dask is not None:
        try:
            from distributed import Client
        except ImportError:
            raise ValueError("--dask needs the 'distributed' package (pip install sphere_opt[dask])") from None
        try:
            client = Client(dask, timeout="10s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise ValueError(f"cannot connect to the Dask scheduler at {dask}: {exc}") from None
        try:
            yield client.get_executor()
        finally:
            client.close()
        return
    if jobs is not None and jobs < 1:
        raise ValueError(f"--jobs must be at least 1, got {jobs}")
    if jobs is None or jobs == 1:
        yield SerialExecutor()
        return
    with ProcessPoolExecutor(jobs, mp_context=multiprocessing.get_context("spawn")) as ex:
        yield ex


def for_command(args: argparse.Namespace) -> AbstractContextManager[Executor]:
    """The executor context of a parsed command line (see :func:`add_arguments`), made current."""
    return _current_from(getattr(args, "jobs", None), getattr(args, "dask", None))


@contextmanager
def _current_from(jobs: int | None, dask: str | None) -> Iterator[Executor]:
    with from_args(jobs, dask) as ex, using(ex):
        yield ex


def run_all(fn: Callable[..., T], tasks: Sequence[tuple[Any, ...]], executor: Executor | None = None) -> list[T]:
    """``[fn(*t) for t in tasks]`` through ``executor`` (default :func:`current`), in task order."""
    ex = executor or current()
    futures = [ex.submit(fn, *t) for t in tasks]
    return [f.result() for f in futures]
