"""Ctrl-C and SIGTERM: one handler, its behaviour by phase, and IPOPT's stop callback.

:func:`install` (the command line calls it) handles SIGINT and SIGTERM alike. What a signal
does depends on the phase the run is in (:func:`phase`):

* ``raise`` (the default, and any phase not named below, e.g. ``solve``): a KeyboardInterrupt
  in the main thread, as Python does for Ctrl-C. The GA keeps the best candidate found so far.
  The signal also stays pending until the code that catches the KeyboardInterrupt says it has
  acted on it (:func:`acknowledge`): raised inside CasADi's Python wrappers (a conversion that
  SWIG calls back into Python), a KeyboardInterrupt can be swallowed, and the run would go on
  as if no signal had come. The next :func:`checkpoint` (the GA checks before every
  generation, IPOPT after every iteration) then raises it again.
* ``replay``, ``save``, ``least_squares``, ``figures`` and ``imports`` (the command line's
  start-up imports: inside pydantic_core's a KeyboardInterrupt became a Rust panic): the signal is recorded, and a
  KeyboardInterrupt raised at the next :func:`checkpoint` and at the end of the phase
  (shooting's least squares checks before every residual and Jacobian and keeps its best point
  so far). Raised inside CVODES it would become a CVODES failure (and SUNDIALS' own lines on
  stderr), raised inside CasADi's Python wrappers a stray traceback, raised inside
  matplotlib's font loading a double free that aborts the process (matplotlib#21364), so
  figures check before each figure (:func:`sphere_opt.io.plots.style.one_at_a_time`). A save
  in progress is then abandoned and its temporary folder removed, so the result folder is
  complete or absent.
* ``ipopt``: only a flag is set. IPOPT checks it after every iteration through
  :func:`ipopt_should_stop` (from nlpsol's ``iteration_callback``), whose True stops
  IPOPT with ``User_Requested_Stop`` and the last iterate; raising there instead would end
  IPOPT with ``NonIpopt_Exception_Thrown``. Without :func:`install` (library use) the handler
  is installed for the IPOPT call alone, so Ctrl-C returns the last iterate with status
  ``interrupted`` there too.
* ``build``: building an NLP is one long call into CasADi that runs no Python for seconds, so
  a Python handler would wait for it. CasADi releases the GIL there, so a watchdog thread
  woken through :func:`signal.set_wakeup_fd` ends the process at once with exit status 130:
  nothing of the run exists yet, so nothing is lost and no folder is written (``compare``
  first writes the comparison of the solvers it has finished, :func:`at_build_exit`).
* ``defer``: only a flag is set (cleaning up after an interrupt must not be interrupted).
* ``finish``: only a flag is set, read by the code that runs the phase: the GA's end (its best
  checked on RK4 and replayed by CVODES, :func:`sphere_opt.search.finish.build_result`), which
  then marks its result interrupted and keeps the best of its generations, replayed.
* ``workers``: as ``raise``; :func:`sphere_opt.core.executors.run_all` waiting for local worker
  processes, which it then stops (their best so far kept where they return one).

``SPHERE_OPT_TRACE_PHASES=1`` prints each phase change to stderr (``phase: build``); the
signal tests use it to aim their signals.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
from collections.abc import Iterator
from types import FrameType
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import casadi as ca

EXIT_INTERRUPTED = 130
SIGNALS = (signal.SIGINT, signal.SIGTERM)


class _State:
    phase = "raise"
    signum: int | None = None  # the first signal received, None if none
    pending = False  # a signal received and not yet acted on
    installed = False
    wakeup_fd: int | None = None
    on_build_exit: list[Any] = []  # functions run by the watchdog before it ends a build (:func:`at_build_exit`)
    iterations = 0  # IPOPT iterations of the current call_ipopt
    max_iterations: int | None = None


STATE = _State()


def requested() -> bool:
    """True once SIGINT or SIGTERM has been received (acted on or not)."""
    return STATE.signum is not None


def pending() -> bool:
    """True when a signal has been received and not yet acted on."""
    return STATE.pending


def reset() -> None:
    """Forget received signals (tests, and library users who carry on)."""
    STATE.signum, STATE.pending = None, False


def signal_name() -> str:
    return signal.Signals(STATE.signum).name if STATE.signum is not None else ""


CHECKED = (
    "replay",
    "save",
    "least_squares",
    "figures",
    "imports",
)  # flag only, then a KeyboardInterrupt at checkpoints and at the end
FLAG_ONLY = ("ipopt", "defer", "build", "finish", *CHECKED)  # phases in which the handler only records the signal


def _handler(signum: int, frame: FrameType | None) -> None:
    if STATE.signum is None:
        STATE.signum = signum
    STATE.pending = True
    if STATE.phase not in FLAG_ONLY:
        raise KeyboardInterrupt(signal.Signals(signum).name)


def _watchdog(fd: int) -> None:
    while True:
        try:
            data = os.read(fd, 64)
        except OSError:
            return
        if not data:
            return
        if STATE.phase == "build":
            name = signal.Signals(data[-1]).name
            if STATE.signum is None:
                STATE.signum = data[-1]
            said = "nothing was written"
            for hook in list(STATE.on_build_exit):  # e.g. compare's rows so far, renamed into place
                try:
                    said = hook() or said
                except Exception:  # noqa: BLE001 - the process ends now either way
                    pass
            os.write(2, f"error: interrupted ({name}) while building the NLP; {said}\n".encode())
            os._exit(EXIT_INTERRUPTED)


def install() -> dict[Any, Any] | None:
    """Handle SIGINT and SIGTERM as described in the module docstring (main thread only).
    Returns the handlers replaced, for :func:`uninstall` (None if nothing was installed)."""
    if STATE.installed or threading.current_thread() is not threading.main_thread():
        return None
    prev: dict[Any, Any] = {s: signal.signal(s, _handler) for s in SIGNALS}  # and "wakeup_fd"
    if STATE.wakeup_fd is None:
        rd, wr = os.pipe()
        os.set_blocking(wr, False)
        threading.Thread(target=_watchdog, args=(rd,), daemon=True, name="sphere_opt-signals").start()
        STATE.wakeup_fd = wr
    prev["wakeup_fd"] = signal.set_wakeup_fd(STATE.wakeup_fd, warn_on_full_buffer=False)
    STATE.installed = True
    if os.environ.get("SPHERE_OPT_TRACE_PHASES"):
        print(f"phase: {STATE.phase}", file=sys.stderr, flush=True)
    return prev


def _worker_handler(signum: int, frame: FrameType | None) -> None:
    if STATE.signum is not None:  # the terminal's Ctrl-C and the parent's forward are one interrupt
        return
    _handler(signum, frame)


def install_in_worker() -> None:
    """In a worker process of :mod:`sphere_opt.core.executors`: SIGINT and SIGTERM as :func:`install`
    handles them, the first signal only, in its tasks (the ``task`` phase, as ``raise``; between
    them ``defer``), and no watchdog (a signal during a build waits for it: the parent kills a
    worker that does not answer in time)."""
    for s in SIGNALS:
        signal.signal(s, _worker_handler)
    STATE.installed = True
    STATE.phase = "defer"  # between tasks (unpickling the next one imports modules): recorded only


def uninstall(prev: dict[Any, Any] | None) -> None:
    """Put back what :func:`install` replaced."""
    if prev is None:
        return
    signal.set_wakeup_fd(prev.pop("wakeup_fd"))
    for s, h in prev.items():
        signal.signal(s, h)
    STATE.installed = False


def only_note_signals() -> None:
    """From now on a signal is only recorded (the ``defer`` phase, for good)."""
    STATE.phase = "defer"


@contextlib.contextmanager
def phase(name: str) -> Iterator[None]:
    """Run the block in phase ``name``: ``ipopt``, ``build``, ``defer``, or any other name (``solve``,
    ``replay``, ``save``, ...), which behaves as ``raise``."""
    old = STATE.phase
    STATE.phase = name
    if os.environ.get("SPHERE_OPT_TRACE_PHASES"):
        print(f"phase: {name}", file=sys.stderr, flush=True)
    try:
        if name == "build":  # a signal that came before the build started
            checkpoint()
        yield
        if name in CHECKED:
            checkpoint()
    finally:
        STATE.phase = old


@contextlib.contextmanager
def at_build_exit(hook: Any) -> Iterator[None]:
    """In the block, a signal during a ``build`` runs ``hook()`` (in the watchdog's thread, the
    build still running in the main one) before the process ends; what it returns, a phrase, is
    said in place of "nothing was written". ``compare`` writes the comparison of its finished
    rows with it."""
    STATE.on_build_exit.append(hook)
    try:
        yield
    finally:
        STATE.on_build_exit.remove(hook)


def checkpoint() -> None:
    """Act on a pending signal: raise KeyboardInterrupt (a safe point, e.g. of a ``save``, or
    the next generation of a GA whose KeyboardInterrupt was swallowed)."""
    if STATE.pending:
        STATE.pending = False
        raise KeyboardInterrupt(signal_name())


def acknowledge() -> None:
    """Say that the KeyboardInterrupt of the signals received so far has been caught and acted
    on (e.g. the GA stopped and keeps its best so far): no checkpoint raises for them again."""
    STATE.pending = False


def ipopt_should_stop() -> bool:
    """Called by IPOPT's iteration callback after every iteration
    (:class:`sphere_opt.nlp.iterations.IpoptIterations`): True once a signal has been
    received and not yet acted on, or past the iteration budget of :func:`call_ipopt` (the
    feasibility checks' short solves)."""
    STATE.iterations += 1
    over = STATE.max_iterations is not None and STATE.iterations > STATE.max_iterations
    return bool(STATE.pending or over)


@contextlib.contextmanager
def handled() -> Iterator[None]:
    """Run the block with this module's SIGINT handler. Under :func:`install` (the command line)
    it is already so; for library use it is installed for the outermost such block alone (main
    thread), and a signal received in that block is forgotten at its end (it was this call's,
    not the next one's). Nested blocks (a multi-start's IPOPT or least-squares starts) share
    the outer block's handler, so a signal in one start is seen by the next."""
    own = not STATE.installed and threading.current_thread() is threading.main_thread()
    old = signal.signal(signal.SIGINT, _handler) if own else None
    STATE.installed = STATE.installed or own
    try:
        yield
    finally:
        if own:
            signal.signal(signal.SIGINT, old)
            STATE.installed = False
            reset()


def call_ipopt(solver: ca.Function, max_iterations: int | None = None, **args: Any) -> tuple[dict[str, Any], bool]:
    """``solver(**args)`` in the ``ipopt`` phase (under :func:`handled`); returns (its outputs,
    interrupted?). On an interrupt IPOPT has stopped at its last iterate (``User_Requested_Stop``),
    as it does after ``max_iterations`` iterations (a budget that needs no new solver)."""
    STATE.iterations, STATE.max_iterations = 0, max_iterations
    with handled():
        try:
            with phase("ipopt"):
                out = solver(**args)
        finally:
            STATE.max_iterations = None
        interrupted, STATE.pending = STATE.pending, False
    return out, interrupted
