"""One interface for independent runs (multi-starts, GA runs over seeds, Pareto chains,
``compare``'s solvers): a :class:`concurrent.futures.Executor`.

* :class:`SerialExecutor`: runs each task at ``submit``, in this process (the default).
* ``--jobs N``: a :class:`~concurrent.futures.ProcessPoolExecutor` of N local processes
  (``spawn``ed: CasADi and the compiled rollouts hold threads that a fork would copy badly).
* ``--dask ADDRESS``: a Dask distributed cluster, through Dask's own client and its
  ``Client.get_executor()`` (a ``concurrent.futures.Executor``); no scheduler is written here.

Interrupts (:mod:`sphere_opt.core.interrupts`): local workers start with SIGINT and SIGTERM
blocked (a terminal's Ctrl-C reaches the whole process group: no worker prints a traceback
from its start-up), then handle them as the command line does. A signal to the parent while :func:`run_all` waits
is passed on to the workers, which stop their task as the serial run would (the GA after its
generation, IPOPT after its iteration) and return their best so far; after :data:`GRACE_S` the
workers still running are killed, and :class:`Interrupted` (a KeyboardInterrupt) carries the
results that came back.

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
import os
import signal
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from contextlib import AbstractContextManager, contextmanager
from typing import Any, ParamSpec, TypeVar

from . import interrupts

P = ParamSpec("P")
T = TypeVar("T")
GRACE_S = 0.6  # how long interrupted workers get to return their best so far [s]


class Interrupted(KeyboardInterrupt):
    """A signal while :func:`run_all` waited: ``results`` holds, in task order, each task's
    result, or None for a task that did not return (not started, killed, or stopped before it
    had anything)."""

    def __init__(self, results: list[Any], why: str = ""):
        super().__init__(why)
        self.results = results


class _NoResult:
    """What a worker's task returns when its KeyboardInterrupt came before it had a result."""


def _worker_init() -> None:
    """In a local worker, once its imports are done: SIGINT and SIGTERM as the command line
    handles them (the first one only: the terminal's and the parent's are the same interrupt),
    then unblocked (a signal that came during the start-up acts now)."""
    interrupts.install_in_worker()
    try:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, interrupts.SIGNALS)
    except KeyboardInterrupt:  # it came during the start-up: still pending, the task stops at once
        pass


def _in_worker(fn: Callable[..., T], *args: Any) -> T | _NoResult:
    """Run a task in a worker; outside tasks (unpickling them, idling) a signal is only recorded."""
    try:
        with interrupts.phase("task"):  # as ``raise``
            interrupts.checkpoint()  # a signal that came before the task
            return fn(*args)
    except KeyboardInterrupt:  # stopped before it had anything: silent, no traceback
        return _NoResult()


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
    # killed workers leave the pool's semaphores to multiprocessing's resource tracker, which would
    # say so on stderr at exit: it reads this (inherited) setting; its clean-up stays as it is
    quiet = "ignore:resource_tracker:UserWarning"
    if quiet not in os.environ.get("PYTHONWARNINGS", ""):
        os.environ["PYTHONWARNINGS"] = ",".join(filter(None, (os.environ.get("PYTHONWARNINGS"), quiet)))
    ex = ProcessPoolExecutor(jobs, mp_context=multiprocessing.get_context("spawn"), initializer=_worker_init)
    try:
        yield ex
    except BaseException:
        _stop_workers(ex)
        raise
    if interrupts.requested():  # the run was interrupted and kept its best so far: waiting for workers is no use
        _stop_workers(ex)
    else:
        ex.shutdown(wait=True)


def _workers(ex: Executor) -> list[Any]:
    """The live local processes of a ProcessPoolExecutor ([] for other executors)."""
    procs = getattr(ex, "_processes", None) or {}  # CPython's ProcessPoolExecutor keeps them there
    return [p for p in list(procs.values()) if p.is_alive()]


def _stop_workers(ex: Executor) -> None:
    """Kill the local workers at once (SIGKILL: silent) and drop the tasks not started."""
    with interrupts.phase("defer"):
        for p in _workers(ex):
            p.kill()
        if isinstance(ex, ProcessPoolExecutor):
            ex.shutdown(wait=False, cancel_futures=True)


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
    if isinstance(ex, SerialExecutor):
        return [ex.submit(fn, *t).result() for t in tasks]
    with _signals_blocked():  # workers start (at submit) with SIGINT and SIGTERM blocked, inherited
        futures = [ex.submit(_in_worker, fn, *t) for t in tasks]
    try:
        with interrupts.phase("workers"):  # behaves as ``raise``: a KeyboardInterrupt here
            out = [f.result() for f in futures]
    except KeyboardInterrupt:
        raise Interrupted(_collect(ex, futures), interrupts.signal_name()) from None
    if any(isinstance(r, _NoResult) for r in out):  # a worker interrupted on its own (its signal, not ours)
        raise Interrupted([None if isinstance(r, _NoResult) else r for r in out], "a worker was interrupted")
    return out  # type: ignore[return-value]


@contextmanager
def _signals_blocked() -> Iterator[None]:
    """SIGINT and SIGTERM blocked in the calling thread in the block: the workers it starts
    inherit the mask through exec and unblock them once their handler is in (:func:`_worker_init`);
    the process still takes them, through its other threads, or when the block ends."""
    old = signal.pthread_sigmask(signal.SIG_BLOCK, interrupts.SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def _collect(ex: Executor, futures: list[Future[Any]]) -> list[Any]:
    """After a signal: pass it on to the workers, give them :data:`GRACE_S` to return their best
    so far, kill the rest; the results that came back (None for the others), in task order."""
    with interrupts.phase("defer"):  # a second Ctrl-C must not break the clean-up
        for p in _workers(ex):
            try:
                os.kill(p.pid, signal.SIGINT)
            except OSError:  # it ended meanwhile
                pass
        deadline = time.monotonic() + GRACE_S
        for f in futures:
            try:
                f.result(timeout=max(0.0, deadline - time.monotonic()))
            except BaseException:  # noqa: BLE001 - not done in time, cancelled or failed: no result
                pass
        for f in futures:
            f.cancel()  # the tasks not started (a Dask cluster's too)
        _stop_workers(ex)
        out = []
        for f in futures:
            ok = f.done() and not f.cancelled() and f.exception() is None
            r = f.result() if ok else None
            out.append(None if isinstance(r, _NoResult) else r)
        return out
