"""Per-iteration reports: the ``callback=`` of :func:`sphere_opt.solve` and the ``--verbose`` table.

A solver calls the user's ``callback(progress)`` with a :class:`Progress` after every IPOPT
iteration or GA generation; a callback returning True stops the solver (its result then has
``status: interrupted``). IPOPT reaches Python through :class:`IpoptIterations`, a CasADi
``Callback`` installed once per NLP as IPOPT's ``iteration_callback``; the solve in progress
names its listener with :meth:`IpoptIterations.listening`.
"""

from __future__ import annotations

import sys
from contextlib import contextmanager
from dataclasses import dataclass, field

import casadi as ca
import numpy as np


@dataclass(frozen=True)
class Progress:
    """One iteration's report.

    solver: the solver's name. iteration: IPOPT iteration (0 = the initial point) or GA
    generation (1-based, counted across runs). objective: the current best objective: IPOPT's
    current iterate's NLP objective (scaled, regularisation included), or the GA's best so far
    (the problem's objective). violation: the largest constraint violation of that point
    (IPOPT: max over constraints of the distance to their bounds, in the NLP's scaled units; GA:
    pymoo's total normalised violation, 0 when feasible). evaluations: rollouts so far (GA) or
    None. data: solver-specific extras (GA: the per-generation history row).
    """

    solver: str
    iteration: int
    objective: float
    violation: float
    evaluations: int | None = None
    data: dict = field(default_factory=dict)


class IpoptIterations(ca.Callback):
    """IPOPT's ``iteration_callback``, the one per NLP: passes each iterate to the listener set
    by :meth:`listening` (none: a no-op), and stops IPOPT when the listener returns True or
    :func:`sphere_opt.core.interrupts.ipopt_should_stop` says so (a signal, an iteration budget)."""

    def __init__(self, nx: int, ng: int, np_: int):
        ca.Callback.__init__(self)
        self.nx, self.ng, self.np_ = nx, ng, np_
        self.listener = None
        self.construct("ipopt_iterations", {})

    def get_n_in(self):
        return ca.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return ca.nlpsol_out(i)

    def get_name_out(self, i):
        return "ret"

    def get_sparsity_in(self, i):
        n = ca.nlpsol_out(i)
        size = {
            "f": 1,
            "x": self.nx,
            "lam_x": self.nx,
            "g": self.ng,
            "lam_g": self.ng,
            "p": self.np_,
            "lam_p": self.np_,
        }.get(n, 0)
        return ca.Sparsity.dense(size, 1) if size else ca.Sparsity(0, 0)

    def eval(self, arg):
        from ..core.interrupts import ipopt_should_stop

        stop = ipopt_should_stop()  # SIGINT/SIGTERM, or call_ipopt's iteration budget
        if self.listener is not None:
            stop = bool(self.listener(dict(zip((ca.nlpsol_out(i) for i in range(ca.nlpsol_n_out())), arg)))) or stop
        return [1 if stop else 0]

    @contextmanager
    def reporting(self, callback, lbg, ubg, live: bool, watch: StallWatch | None = None):
        """For the duration of a solve with constraint bounds ``lbg``, ``ubg`` (ng,): iterates to
        ``callback(Progress)`` (None: nobody), to ``watch`` (a :class:`StallWatch`, which stops a
        stalled solve) and, with ``live``, the iteration count on stderr (:class:`LiveIterations`).
        Yields the callback's listener (``.error``: an exception the callback raised, to re-raise)
        or None."""
        user = ipopt_listener(callback, lbg, ubg)
        shown = LiveIterations(lbg, ubg) if live else None
        try:
            with self.listening(chained(user, watch, shown)):
                yield user
        finally:
            if shown is not None:
                shown.close()

    @contextmanager
    def listening(self, listener):
        """Route iterates to ``listener(outputs)`` (None: nobody) for the duration of a solve."""
        old, self.listener = self.listener, listener
        try:
            yield
        finally:
            self.listener = old


def ipopt_listener(callback, lbg, ubg):
    """A listener of :class:`IpoptIterations` that calls ``callback(Progress)``; None without a
    callback. An exception raised by the callback stops IPOPT and is kept in ``.error``."""
    if callback is None:
        return None
    lbg, ubg = np.asarray(lbg, dtype=float), np.asarray(ubg, dtype=float)

    def listen(out):
        viol = violation(out["g"], lbg, ubg)
        it = listen.iteration
        listen.iteration += 1
        try:
            return bool(callback(Progress("collocation", it, float(out["f"]), viol)))
        except BaseException as exc:  # stop IPOPT cleanly, re-raised by the caller
            listen.error = exc
            return True

    listen.iteration, listen.error = 0, None
    return listen


def violation(g, lbg, ubg) -> float:
    """The largest distance of the constraint values ``g`` to their bounds (0 when all hold)."""
    g = np.asarray(g, dtype=float).ravel()
    return float(np.max(np.maximum(np.maximum(lbg - g, g - ubg), 0.0), initial=0.0))


class StallWatch:
    """A listener of :class:`IpoptIterations` that stops a stalled solve: one whose infeasibility
    (:func:`violation`, the largest distance of a constraint to its bounds) is still above
    ``floor`` and whose best since its peak has not fallen by ``factor`` in the last ``window``
    iterations. After the solve, :attr:`stalled` says whether it stopped it and :meth:`describe` how.

    Why since the peak: from a nearly feasible guess IPOPT's first steps often trade feasibility
    for the objective (a rest-to-rest task went from 0.23 at its guess to 175, then fell tenfold in
    120 iterations and converged); the clock starts when the infeasibility is at its highest. Why
    the best: the infeasibility rises and falls between iterates (a barrier update, a restoration
    phase); a best that stays put for ``window`` iterations is crawling, not converging."""

    def __init__(self, lbg, ubg, window: int, factor: float, floor: float):
        self.lbg, self.ubg = np.asarray(lbg, dtype=float), np.asarray(ubg, dtype=float)
        self.window, self.factor, self.floor = window, factor, floor
        self.peak = -np.inf
        self.best: list[float] = []  # best infeasibility since the peak, at each iterate since it
        self.stalled = False

    def __call__(self, out) -> bool:
        v = violation(out["g"], self.lbg, self.ubg)
        if v > self.peak:  # a new highest: the clock starts again
            self.peak, self.best = v, [v]
        else:
            self.best.append(min(v, self.best[-1]))
        k = len(self.best) - 1  # iterations since the peak
        if k >= self.window and self.best[-1] > self.floor and self.best[-1] > self.best[k - self.window] / self.factor:
            self.stalled = True
        return self.stalled

    def describe(self) -> str:
        """One line: the infeasibility the stalled solve stopped at and the rule that stopped it."""
        k = len(self.best) - 1
        return (
            f"its infeasibility (best {self.best[-1]:.3g}, {self.best[k - self.window]:.3g} "
            f"{self.window} iterations earlier) did not fall by a factor {self.factor:g} in {self.window} iterations"
        )


class LiveIterations:
    """A listener of :class:`IpoptIterations` showing IPOPT's progress on stderr: one rewritten
    line (``IPOPT iteration k, objective f, infeasibility g``) on a terminal, a line every
    ``EVERY`` iterations otherwise (a log file). It never stops the solve; ``k`` counts the
    iterates seen (iteration 0, the start, included)."""

    EVERY = 25

    def __init__(self, lbg, ubg):
        self.lbg, self.ubg = np.asarray(lbg, dtype=float), np.asarray(ubg, dtype=float)
        self.k, self.tty = 0, sys.stderr.isatty()

    def __call__(self, out) -> bool:
        self.k += 1
        line = (
            f"IPOPT iteration {self.k}, objective {float(out['f']):.6g}, "
            f"infeasibility {violation(out['g'], self.lbg, self.ubg):.2e}"
        )
        if self.tty:
            print("\r" + line, end="", file=sys.stderr, flush=True)
        elif self.k % self.EVERY == 0:
            print(line, file=sys.stderr, flush=True)
        return False

    def close(self) -> None:
        if self.k and self.tty:
            print(file=sys.stderr, flush=True)  # end the rewritten line


def chained(*listeners):
    """One listener calling each of ``listeners`` in turn (None skipped); it stops IPOPT when any
    of them asks to. None when there are none."""
    ls = [f for f in listeners if f is not None]
    if len(ls) <= 1:
        return ls[0] if ls else None

    def each(out):
        stops = [bool(f(out)) for f in ls]
        return any(stops)

    return each


def ga_callback(callback):
    """The GA runner's ``callback(algorithm, history)`` made from ``callback(Progress)`` (True
    from it stops the GA as a Ctrl-C does); None without a callback."""
    if callback is None:
        return None
    count = {"gen": 0}

    def on_generation(algorithm, h):
        count["gen"] += 1
        row = {k: v[-1] for k, v in h.items() if v}
        if callback(
            Progress("ga", count["gen"], float(h["best"][-1]), float(h["best_cv"][-1]), int(h["n_evals"][-1]), row)
        ):
            raise KeyboardInterrupt

    return on_generation


def verbose_table(callback=None):
    """A callback printing one pymoo-style table row per iteration (then calling ``callback``)."""
    state = {"header": False}

    def show(p: Progress):
        if not state["header"]:
            print(f"{'iter':>6} | {'n_eval':>8} | {'best':>13} | {'violation':>11} | {'feasible':>8}", flush=True)
            print("=" * 58, flush=True)
            state["header"] = True
        feas = p.data.get("feasible_fraction")
        print(
            f"{p.iteration:>6} | {p.evaluations if p.evaluations is not None else '-':>8} | {p.objective:>13.6e} | "
            f"{p.violation:>11.4e} | {'-' if feas is None else f'{feas:.0%}':>8}",
            flush=True,
        )
        return callback(p) if callback is not None else False

    return show
