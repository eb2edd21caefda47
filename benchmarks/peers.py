"""The planar problems in sphere_opt and in its peers: rockit, CasADi Opti written plainly, acados.

Same problems (``straight_power``: least peak power, T = 7 s; ``straight_time``: least time
under a power cap), same model equations (the small-angle planar model's ``ode`` Function),
same transcription (Radau collocation, degree 3, N intervals, the torque a state and its rate
the control), same IPOPT tolerances (tol 1e-8, acceptable_tol 1e-6), N = 70 and 140. For each:

* ``first``: build + first solve from a fresh start (sphere_opt's NLP cache cleared; a new Opti /
  Ocp object), wall and CPU time; sphere_opt's default build (``auto``) loads the NLP's compiled
  derivatives from the on-disk cache (``nlp_build``: ``codegen``), which the benchmark fills
  beforehand, untimed, so that every row is measured alike (as a run after one that compiled
  them: ``build: codegen``, or ``auto`` once the NLP's evaluations have cost 0.5 s in a process);
  ``first_local`` (sphere_opt only) is the same with the ``local`` build, what a process with an
  empty cache runs;
* ``resolve``: the same structure with a changed number (straight_power: X(T) = 5.5 m instead of
  5; straight_time: the power cap 7.0 W instead of 6.604), each tool's own way (sphere_opt
  ``solve`` again; Opti and rockit: set a parameter and solve again), from the same initial
  guess as the first solve; ``resolve_warm`` (sphere_opt only) starts from the first solution
  (the unchanged problem's), passed as ``guess``: IPOPT starts from its primal-dual point (the
  collocation solver's exact restart of the same NLP).

``targets`` per row: issue 13's (each re-solve below 0.1 s; build + first solve 3x below rockit's).

sphere_opt's rows also say where its time goes (``breakdown``, from its ``stats``): the NLP build,
the setup (guess, scales, bounds), IPOPT, the CVODES replay (with its method), the checks
(metrics and agreement), and the rest (unscaling, the NLP motion, the Result).

Differences kept on purpose (each tool as its user writes it): the peers use IPOPT's default
options besides the tolerances, and rockit enforces path constraints on its control grid only
(its default), Opti and sphere_opt at the mesh and collocation points; their objectives are
shown side by side. ``rockit_roots`` is rockit like for like: its path constraints also at its
integrator roots (``grid="integrator_roots"``: the collocation points), so that its NLP has the
constraint points of Opti's and sphere_opt's. sphere_opt's times include its CVODES replay and
checks (``solve_s`` is IPOPT alone). acados: not run (see ``ACADOS``). Times are the min of ``--repeats`` runs, side
by side on a shared machine; read the ratios.

    python benchmarks/peers.py [--repeats 3] [--N 70 140]

Writes ``benchmarks/results/peers.json``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time

import casadi as ca
import numpy as np
from meta import RESULTS, ROOT, finish, header

from sphere_opt.io.config import load_problem, solver_options
from sphere_opt.solvers import collocation as colloc

ACADOS = (
    "not run: acados is not installable here from PyPI as a working package. Its official Python "
    "interface (acados_template) is not on PyPI: it is installed from the acados source tree after building "
    "the acados C library with CMake, and it downloads its t_renderer binary at run time, which this machine "
    "cannot fetch. The only PyPI package found (comma-deps-acados, a third-party repackaging) vendors its own "
    "slimmed CasADi, which would replace the CasADi 3.8 that the project and its peers run on in the shared "
    "environment."
)
IPOPT = {"tol": 1e-8, "acceptable_tol": 1e-6, "print_level": 0, "sb": "yes"}
CHANGE = {"straight_power": ("terminal x", 5.5), "straight_time": ("power cap", 7.0)}


def timed(fn):
    """(result, wall s, CPU s) of fn()."""
    w, c = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - w, time.process_time() - c


def changed(problem, name):
    what, val = CHANGE[name]
    if what == "terminal x":
        return dataclasses.replace(problem, terminal={**problem.terminal, "x": val})
    return dataclasses.replace(problem, bounds=dataclasses.replace(problem.bounds, power=val))


PARTS = {
    "build_s": "build_time_s",
    "setup_s": "setup_time_s",
    "ipopt_s": "solve_time_s",
    "replay_s": "replay_time_s",
    "check_s": "check_time_s",
}


def phase(r, wall: float, cpu: float) -> dict:
    """One sphere_opt solve's times, its breakdown (``PARTS``, the rest ``other_s``) and outcome."""
    parts = {k: float(r.stats[v] or 0.0) for k, v in PARTS.items()}
    parts["other_s"] = float(r.stats["wall_time_s"]) - sum(parts.values())
    return {
        "wall_s": wall,
        "cpu_s": cpu,
        "build_s": r.stats["build_time_s"],
        "solve_s": r.stats["solve_time_s"],
        "iterations": r.stats["iterations"],
        "objective": r.metrics["objective"],
        "ok": r.success,
        "rebuilt": r.stats["nlp_built"],
        "nlp_build": r.settings["nlp_build"],
        "breakdown": parts,
        "replay_method": r.settings["replay_integrator"]["scheme"],
    }


def compile_nlp(problem, opts) -> None:
    """Put the NLP's compiled derivatives in the disk cache (untimed; a no-op when there)."""
    colloc.CACHE.get_or_build(problem, opts.model_copy(update={"build": "codegen"}))
    colloc.CACHE.clear()


def run_sphere_opt(problem, opts, name) -> dict:
    colloc.CACHE.clear()
    r0, w0, c0 = timed(lambda: colloc.solve(problem, opts.model_copy(update={"build": "local"})))
    colloc.CACHE.clear()
    r1, w1, c1 = timed(lambda: colloc.solve(problem, opts))
    p2 = changed(problem, name)
    r2, w2, c2 = timed(lambda: colloc.solve(p2, opts))
    r3, w3, c3 = timed(lambda: colloc.solve(p2, opts, guess=r1))
    return {
        "first_local": phase(r0, w0, c0),
        "first": phase(r1, w1, c1),
        "resolve": phase(r2, w2, c2),
        "resolve_warm": phase(r3, w3, c3),
    }


class PlainOpti:
    """Radau collocation written by hand in CasADi Opti, as its documentation teaches."""

    def __init__(self, problem, N: int, d: int = 3):
        m, b = problem.model, problem.bounds
        Rs = m.params.Rs
        opti = ca.Opti()
        tau = ca.collocation_points(d, "radau")
        C, D, _ = ca.collocation_coeff(tau)
        X = opti.variable(5, N + 1)  # phi, alpha, phi_dot, alpha_dot, M
        Xc = opti.variable(5, N * d)
        U = opti.variable(1, N)  # dM/dt
        free = problem.horizon.free
        T = opti.variable() if free else problem.horizon.T
        self.target, self.cap = opti.parameter(), opti.parameter()
        h = T / N

        def f(x, u):
            return ca.vertcat(m.ode(x[:4], x[4]), u)

        def power(x):
            return x[4] * (x[3] - x[2])

        E = opti.variable() if not free else None
        for k in range(N):
            Z = [X[:, k]] + [Xc[:, k * d + j] for j in range(d)]
            for j in range(d):
                xp = sum(C[r, j] * Z[r] for r in range(d + 1))
                opti.subject_to(xp == h * f(Z[j + 1], U[k]))
            opti.subject_to(X[:, k + 1] == sum(D[r] * Z[r] for r in range(d + 1)))
        pts = [X[:, k] for k in range(N + 1)] + [Xc[:, i] for i in range(N * d)]
        for x in pts:
            opti.subject_to(opti.bounded(b.tau[0], x[4], b.tau[1]))
            if E is not None:
                opti.subject_to(opti.bounded(-E, power(x), E))
            else:
                opti.subject_to(opti.bounded(-self.cap, power(x), self.cap))
        opti.subject_to(opti.bounded(-b.tau_rate, U, b.tau_rate))
        opti.subject_to(X[:, 0] == 0)
        xT = X[:, N]
        opti.subject_to(-Rs * xT[0] == self.target)
        opti.subject_to(-Rs * xT[2] == problem.terminal["v"])
        opti.subject_to(xT[1] == 0)
        opti.subject_to(xT[3] == 0)
        opti.subject_to(xT[4] == 0)
        if free:
            opti.subject_to(opti.bounded(problem.horizon.T_min, T, problem.horizon.T_max))
            opti.set_initial(T, problem.horizon.T)
            opti.minimize(T)
        else:
            opti.minimize(E)
        s = np.linspace(0, 1, N + 1)
        opti.set_initial(X[0, :], -problem.terminal["x"] / Rs * s)  # a straight-line guess
        opti.set_value(self.target, problem.terminal["x"])
        opti.set_value(self.cap, b.power if b.power is not None else 0.0)
        opti.solver("ipopt", {"print_time": False, "expand": True}, IPOPT)
        self.opti, self.objective = opti, (T if free else E)

    def solve(self, target=None, cap=None):
        if target is not None:
            self.opti.set_value(self.target, target)
        if cap is not None:
            self.opti.set_value(self.cap, cap)
        sol = self.opti.solve()
        return float(sol.value(self.objective)), int(sol.stats()["iter_count"])


class PlainRockit:
    """The same problem in rockit's DirectCollocation (Radau), as its examples write it: path
    constraints on the control grid (``roots``: also at the integrator roots, like for like)."""

    roots = False

    def __init__(self, problem, N: int, d: int = 3):
        from rockit import DirectCollocation, FreeTime, Ocp

        m, b = problem.model, problem.bounds
        Rs = m.params.Rs
        free = problem.horizon.free
        ocp = Ocp(T=FreeTime(problem.horizon.T) if free else problem.horizon.T)
        q = [ocp.state() for _ in range(4)]  # phi, alpha, phi_dot, alpha_dot
        x = ca.vertcat(*q)
        M = ocp.state()
        Md = ocp.control()
        xdot = m.ode(x, M)
        for i in range(4):
            ocp.set_der(q[i], xdot[i])
        ocp.set_der(M, Md)
        self.target, self.cap = ocp.parameter(), ocp.parameter()
        P = M * (x[3] - x[2])

        def path(c):
            ocp.subject_to(c)
            if self.roots:
                ocp.subject_to(c, grid="integrator_roots")

        path(b.tau[0] <= (M <= b.tau[1]))
        ocp.subject_to(-b.tau_rate <= (Md <= b.tau_rate))
        ocp.subject_to(ocp.at_t0(x) == 0)
        ocp.subject_to(ocp.at_t0(M) == 0)
        ocp.subject_to(-Rs * ocp.at_tf(x[0]) == self.target)
        ocp.subject_to(-Rs * ocp.at_tf(x[2]) == problem.terminal["v"])
        ocp.subject_to(ocp.at_tf(x[1]) == 0)
        ocp.subject_to(ocp.at_tf(x[3]) == 0)
        ocp.subject_to(ocp.at_tf(M) == 0)
        if free:
            path(-self.cap <= (P <= self.cap))
            ocp.subject_to(problem.horizon.T_min <= (ocp.T <= problem.horizon.T_max))
            ocp.add_objective(ocp.T)
            self.objective = ocp.T
        else:
            E = ocp.variable()
            path(-E <= (P <= E))
            ocp.add_objective(E)
            self.objective = E
        ocp.set_initial(q[0], -problem.terminal["x"] / Rs * ocp.t / problem.horizon.T)
        ocp.set_value(self.target, problem.terminal["x"])
        ocp.set_value(self.cap, b.power if b.power is not None else 0.0)
        ocp.solver("ipopt", {"print_time": False, "expand": True, "ipopt": IPOPT})
        ocp.method(DirectCollocation(N=N, M=1, degree=d, scheme="radau"))
        self.ocp = ocp

    def solve(self, target=None, cap=None):
        if target is not None:
            self.ocp.set_value(self.target, target)
        if cap is not None:
            self.ocp.set_value(self.cap, cap)
        sol = self.ocp.solve()
        return float(sol.value(self.objective)), int(sol.stats["iter_count"])


class RootsRockit(PlainRockit):
    """rockit like for like: the path constraints also at the collocation points."""

    roots = True


PEERS = {"opti": PlainOpti, "rockit": PlainRockit, "rockit_roots": RootsRockit}


def run_peer(cls, problem, N, name) -> dict:
    def first():
        peer = cls(problem, N)
        return peer, peer.solve()

    (peer, (obj1, it1)), w1, c1 = timed(first)
    what, val = CHANGE[name]
    kw = {"target": val} if what == "terminal x" else {"cap": val}
    (obj2, it2), w2, c2 = timed(lambda: peer.solve(**kw))
    return {
        "first": {"wall_s": w1, "cpu_s": c1, "iterations": it1, "objective": obj1},
        "resolve": {"wall_s": w2, "cpu_s": c2, "iterations": it2, "objective": obj2},
    }


def best(runs: list[dict]) -> dict:
    """Per phase, the run with the least wall time (the min over repeats), with all walls."""
    out = {}
    for ph in runs[0]:
        r = min((x[ph] for x in runs), key=lambda z: z["wall_s"])
        out[ph] = {**r, "wall_all_s": [x[ph]["wall_s"] for x in runs], "cpu_min_s": min(x[ph]["cpu_s"] for x in runs)}
    return out


RESOLVE_TARGET_S, FIRST_RATIO_TARGET = 0.1, 3.0  # issue 13: re-solve < 0.1 s; first solve 3x below rockit's


def targets(row: dict) -> dict:
    """Issue 13's planar targets on one row: each sphere_opt re-solve below ``RESOLVE_TARGET_S``
    (wall, the min over repeats, and CPU), and build + first solve ``FIRST_RATIO_TARGET`` times
    below rockit's (wall and CPU)."""
    so, rk = row["sphere_opt"], row["rockit"]
    out = {
        f"{ph}_below_{RESOLVE_TARGET_S}_s": {
            "wall": so[ph]["wall_s"] < RESOLVE_TARGET_S,
            "cpu": so[ph]["cpu_min_s"] < RESOLVE_TARGET_S,
        }
        for ph in ("resolve", "resolve_warm")
    }
    for ph in ("first", "first_local"):
        out[f"{ph}_{FIRST_RATIO_TARGET:g}x_below_rockit"] = {
            "wall": rk["first"]["wall_s"] >= FIRST_RATIO_TARGET * so[ph]["wall_s"],
            "cpu": rk["first"]["cpu_min_s"] >= FIRST_RATIO_TARGET * so[ph]["cpu_min_s"],
        }
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--N", type=int, nargs="*", default=[70, 140])
    ap.add_argument("--only", nargs="*", default=list(CHANGE))
    a = ap.parse_args()
    t0 = time.perf_counter()
    out = {
        **header(),
        "description": __doc__.split("\n\n")[0],
        "repeats": a.repeats,
        "ipopt": IPOPT,
        "acados": ACADOS,
        "changes": {k: f"{w} -> {v}" for k, (w, v) in CHANGE.items()},
        "rows": [],
    }
    for name in a.only:
        problem, cfg = load_problem(ROOT / "problems" / f"{name}.yaml")
        _, opts = solver_options(cfg, "collocation")
        for N in a.N:
            o = opts.model_copy(update={"intervals": N})
            compile_nlp(problem, o)
            runs = {"sphere_opt": [], **{peer: [] for peer in PEERS}}
            for _ in range(a.repeats):  # interleaved, so that a load spike hits every tool alike
                runs["sphere_opt"].append(run_sphere_opt(problem, o, name))
                for peer, cls in PEERS.items():
                    runs[peer].append(run_peer(cls, problem, N, name))
            row = {"problem": name, "N": N, **{k: best(v) for k, v in runs.items()}}
            so = row["sphere_opt"]
            row["ratios"] = {
                f"{peer}_{ph}_over_sphere_opt": row[peer][ph]["wall_s"] / so[ph]["wall_s"]
                for peer in PEERS
                for ph in ("first", "resolve")
            }
            row["ratios"].update(
                {
                    f"{peer}_resolve_over_sphere_opt_warm": row[peer]["resolve"]["wall_s"]
                    / so["resolve_warm"]["wall_s"]
                    for peer in PEERS
                }
            )
            row["ratios"].update(
                {
                    f"{peer}_first_over_sphere_opt_first_local": row[peer]["first"]["wall_s"]
                    / so["first_local"]["wall_s"]
                    for peer in PEERS
                }
            )
            row["ratios_cpu"] = {
                f"{peer}_{ph}_over_sphere_opt": row[peer][ph]["cpu_min_s"] / so[ph]["cpu_min_s"]
                for peer in PEERS
                for ph in ("first", "resolve")
            }
            row["ratios_cpu"].update(
                {
                    f"{peer}_first_over_sphere_opt_first_local": row[peer]["first"]["cpu_min_s"]
                    / so["first_local"]["cpu_min_s"]
                    for peer in PEERS
                }
            )
            row["targets"] = targets(row)
            out["rows"].append(row)
            print(
                f"{name} N={N}: "
                + "  ".join(
                    f"{t}: first {row[t]['first']['wall_s']:.2f} s, resolve {row[t]['resolve']['wall_s']:.3f} s, "
                    f"obj {row[t]['first']['objective']:.6g}"
                    for t in runs
                )
                + f"  sphere_opt warm resolve {so['resolve_warm']['wall_s']:.3f} s ("
                + ", ".join(f"{k[:-2]} {v:.3f}" for k, v in so["resolve_warm"]["breakdown"].items())
                + ")",
                flush=True,
            )
    finish(out, time.perf_counter() - t0)
    (RESULTS / "peers.json").write_text(json.dumps(out, indent=2) + "\n")
    print(f"wrote {(RESULTS / 'peers.json').relative_to(ROOT)}")


if __name__ == "__main__":
    main()
