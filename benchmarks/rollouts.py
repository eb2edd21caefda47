"""Rollout throughput of the full 3-D model: CasADi RK4 (VM and compiled, single and batched)
against SciPy's ``solve_ivp`` calling the same model's ``ode`` Function from Python.

The workload is the paper's forward run (Fig. 4, extended): both motors at a constant 2 N m,
from rest, for 30 s, RK4 with dt = 0.02 s (1500 steps). Batches hold 20 rollouts whose torques
are spread over 2 +- 0.1 N m (the cost does not depend on the values). Every time is the best of
k repetitions (machines are noisy); medians are kept in the JSON too.

Also measured: the cost of building the model symbolically (``full_3d()``) and of compiling a
rollout (``RK4Rollout(..., compiled=True)`` with ``SPHERE_OPT_CACHE`` pointed at a fresh empty
directory, so that the C compiler really runs), and the RK4 position error at the end of the
run against CVODES at rtol 1e-10.

At equal accuracy (``matched``): the end position error against that reference is set to 1 cm
and to 1 mm; RK4 takes the largest step that meets it (from the 4th-order error law fitted to a
step sweep, then checked), solve_ivp RK45 the loosest rtol = atol (half-decade grid) that meets
it, and the throughputs are compared there: batched compiled RK4 and single compiled RK4
against solve_ivp (single, like for like). The throughput of batched compiled RK4 against dt,
with its end error, is plotted in ``docs/figures/rollouts_dt.png``.

Run: ``python benchmarks/rollouts.py [--repeats 5] [--strict]``. Writes
``benchmarks/results/rollouts.json`` (next to this file unless ``--out`` says otherwise).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import casadi as ca
import numpy as np
import scipy
from meta import commit, timeit
from scipy.integrate import solve_ivp

import sphere_opt
from sphere_opt.core.torques import Constant, ControlLaw
from sphere_opt.dynamics.compile import find_compiler
from sphere_opt.dynamics.simulate import RK4Rollout, simulate_cvodes
from sphere_opt.models import full_3d

GOAL_BATCH_RATE = 300.0  # rollouts/s, compiled, batched
GOAL_VS_SCIPY = 100.0  # compiled batched throughput / scipy throughput
GOAL_ERROR = 1e-3  # m, RK4 end position against CVODES
MATCHED = (1e-2, 1e-3)  # m, end errors at which RK4 and solve_ivp are compared
RATES = ("batch_rate", "single_rate", "batch_rate_cpu", "single_rate_cpu")
FIGURE = Path(__file__).resolve().parents[1] / "docs" / "figures" / "rollouts_dt.png"


def versions() -> dict[str, str]:
    cc = find_compiler()
    cc_version = "none"
    if cc:
        out = subprocess.run([cc, "--version"], capture_output=True, text=True).stdout
        cc_version = out.splitlines()[0] if out else cc
    return {
        "python": sys.version.split()[0],
        "platform": platform.platform(),
        "machine": platform.machine(),
        "cpus": str(len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()),
        "casadi": ca.__version__,
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "sphere_opt": sphere_opt.__version__,
        "cc": cc_version,
    }


def with_cache(path: str, fn: Callable[[], object]):
    """Call fn with SPHERE_OPT_CACHE set to path, restoring the environment afterwards."""
    old = os.environ.get("SPHERE_OPT_CACHE")
    os.environ["SPHERE_OPT_CACHE"] = path
    try:
        return fn()
    finally:
        if old is None:
            os.environ.pop("SPHERE_OPT_CACHE", None)
        else:
            os.environ["SPHERE_OPT_CACHE"] = old


def measure_rk4(rk: RK4Rollout, x0, p, P, T: float, k: int, n_threads: int) -> dict:
    """Single and batched throughput of one RK4Rollout, through the public API and raw."""
    B = P.shape[1]
    rk(x0, p, T)  # warm-up
    single = timeit(lambda: rk(x0, p, T), k)
    rk.batch(x0, P, T)  # warm-up: builds the mapped Function
    batch = timeit(lambda: rk.batch(x0, P, T), k)
    # the same map called directly (results stay CasADi DMs): isolates the numpy conversion
    F = rk.fn.map(B, "thread", n_threads)
    X0, Tv = np.tile(x0[:, None], (1, B)), np.full((1, B), T)
    F(X0, P, Tv)
    raw = timeit(lambda: F(X0, P, Tv), k)
    return {
        "single_s": single,
        "single_rate": 1.0 / single["best"],
        "single_rate_cpu": 1.0 / single["cpu_best"],
        "batch_s": batch,
        "batch_rate": B / batch["best"],
        "batch_rate_cpu": B / batch["cpu_best"],
        "raw_batch_s": raw,
        "raw_batch_rate": B / raw["best"],
        "function_class": rk.fn.class_name(),
    }


def measure_scipy(model, u, x0, T: float, rtol: float, atol: float, k: int) -> dict:
    """solve_ivp (RK45) with the model's ``ode`` Function evaluated from Python at every RHS call."""
    ode = model.ode

    def rhs(t, x):
        return np.asarray(ode(x, u)).ravel()

    out = {}

    def run():
        out["sol"] = solve_ivp(rhs, (0.0, T), x0, method="RK45", rtol=rtol, atol=atol)

    times = timeit(run, k)
    sol = out["sol"]
    if not sol.success:
        raise RuntimeError(f"solve_ivp failed: {sol.message}")
    return {
        "single_s": times,
        "single_rate": 1.0 / times["best"],
        "single_rate_cpu": 1.0 / times["cpu_best"],
        "nfev": int(sol.nfev),
        "n_steps": int(sol.t.size - 1),
        "rhs_us": 1e6 * times["best"] / sol.nfev,
        "x_end": sol.y[:, -1],
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--T", type=float, default=30.0, help="horizon [s] (default 30)")
    ap.add_argument("--dt", type=float, default=0.02, help="RK4 step [s] (default 0.02)")
    ap.add_argument("--torque", type=float, default=2.0, help="constant torque on both motors [N m]")
    ap.add_argument("--batch", type=int, default=20, help="rollouts per batch (default 20)")
    ap.add_argument("--threads", type=int, default=2, help="threads for batched calls (default 2)")
    ap.add_argument("--repeats", "-k", type=int, default=5, help="best-of-k repetitions (default 5)")
    ap.add_argument("--compile-repeats", type=int, default=3, help="fresh compiles timed (default 3)")
    ap.add_argument("--scipy-repeats", type=int, default=3, help="solve_ivp repetitions (default 3)")
    ap.add_argument("--scipy-rtol", type=float, default=1e-6)
    ap.add_argument("--scipy-atol", type=float, default=1e-6, help="(SciPy's default)")
    ap.add_argument("--no-sweep", action="store_true", help="skip the RK4 error-vs-step sweep")
    ap.add_argument("--out", type=Path, default=Path(__file__).resolve().parent / "results" / "rollouts.json")
    ap.add_argument("--strict", action="store_true", help="exit with status 1 when a goal is missed")
    a = ap.parse_args(argv)

    N = int(round(a.T / a.dt))
    k = a.repeats
    law = ControlLaw((Constant(), Constant()))
    p = np.array([a.torque, a.torque])
    P = np.vstack([np.linspace(a.torque - 0.1, a.torque + 0.1, a.batch)] * 2)
    x0 = np.zeros(13)
    x0[2] = 1.0
    t_start = time.perf_counter()
    res: dict = {
        "commit": commit(),
        "load_start": os.getloadavg(),
        "versions": versions(),
        "config": {
            "model": "full_3d",
            "T": a.T,
            "dt": a.dt,
            "n_steps": N,
            "torques": p.tolist(),
            "batch": a.batch,
            "threads": a.threads,
            "repeats": k,
            "scipy": {"method": "RK45", "rtol": a.scipy_rtol, "atol": a.scipy_atol},
        },
    }
    print(
        f"full_3d, {a.torque:g} N m on both motors, T = {a.T:g} s, RK4 dt = {a.dt:g} s ({N} steps), "
        f"batch {a.batch}, {a.threads} threads, best of {k}"
    )

    # --- building and compiling ---------------------------------------------------------------
    build = timeit(full_3d, k)
    model = full_3d()
    vm_build = timeit(lambda: RK4Rollout(model, law, N, compiled=False), k)
    tmpdirs = [tempfile.TemporaryDirectory(prefix="sphere_opt_bench_") for _ in range(a.compile_repeats)]
    compile_times, rk_c = [], None
    for td in tmpdirs:
        t0 = time.perf_counter()
        rk_c = with_cache(td.name, lambda: RK4Rollout(model, law, N, compiled=True))
        compile_times.append(time.perf_counter() - t0)
        if not list(Path(td.name).glob("*.so")):
            print("WARNING: no shared object was built; the 'compiled' rows are CasADi's VM", file=sys.stderr)
    cached = timeit(lambda: with_cache(tmpdirs[0].name, lambda: RK4Rollout(model, law, N, compiled=True)), k)
    res["build"] = {
        "full_3d_s": build,
        "rk4_vm_construct_s": vm_build,
        "rk4_compile_s": {
            "best": min(compile_times),
            "median": statistics.median(compile_times),
            "k": len(compile_times),
            "all": compile_times,
        },
        "rk4_compiled_cached_load_s": cached,
    }

    # --- throughput --------------------------------------------------------------------------
    rk_vm = RK4Rollout(model, law, N, compiled=False, n_threads=a.threads)
    rk_c.n_threads = a.threads
    res["rk4_vm"] = measure_rk4(rk_vm, x0, p, P, a.T, k, a.threads)
    res["rk4_compiled"] = measure_rk4(rk_c, x0, p, P, a.T, k, a.threads)
    sc = measure_scipy(model, p, x0, a.T, a.scipy_rtol, a.scipy_atol, a.scipy_repeats)
    cv6 = timeit(lambda: simulate_cvodes(model, law, p, a.T, x0, rtol=1e-6, atol=1e-6), k)

    # --- accuracy ----------------------------------------------------------------------------
    t0 = time.perf_counter()
    ref = simulate_cvodes(model, law, p, a.T, x0, dt_out=a.dt, rtol=1e-10, atol=1e-12)
    t_ref = time.perf_counter() - t0
    pos_ref = ref.x[:2, -1]
    tr_c, tr_vm = rk_c(x0, p, a.T), rk_vm(x0, p, a.T)
    err_c = float(np.linalg.norm(tr_c.x[:2, -1] - pos_ref))
    err_vm = float(np.linalg.norm(tr_vm.x[:2, -1] - pos_ref))
    err_sc = float(np.linalg.norm(sc.pop("x_end")[:2] - pos_ref))
    err_cv6 = float(np.linalg.norm(simulate_cvodes(model, law, p, a.T, x0, rtol=1e-6, atol=1e-6).x[:2, -1] - pos_ref))
    res["scipy_rk45"] = {**sc, "end_error_m": err_sc}
    res["cvodes_rtol1e-6"] = {"single_s": cv6, "single_rate": 1.0 / cv6["best"], "end_error_m": err_cv6}
    res["accuracy"] = {
        "reference": "CVODES rtol 1e-10 atol 1e-12",
        "reference_wall_s": t_ref,
        "end_position_ref_m": pos_ref.tolist(),
        "rk4_compiled_end_error_m": err_c,
        "rk4_vm_end_error_m": err_vm,
        "rk4_max_error_along_path_m": float(np.max(np.linalg.norm(tr_c.x[:2] - ref.x[:2], axis=0))),
        "energy_work_residual_ref_J": ref.energy_work_residual(),
    }
    if not a.no_sweep:  # error against the step, to say which step meets the goal
        sweep = {}
        for m in (1, 2, 4):
            tr = RK4Rollout(model, law, m * N, compiled=False)(x0, p, a.T)
            sweep[str(m * N)] = float(np.linalg.norm(tr.x[:2, -1] - pos_ref))
        e = list(sweep.values())
        order = float(np.log2(e[-2] / e[-1]))
        needed = (2 * 2) * N * (e[-1] / GOAL_ERROR) ** (1.0 / 4.0)  # 4th-order extrapolation
        res["accuracy"]["sweep_end_error_m"] = sweep
        res["accuracy"]["observed_order"] = order
        res["accuracy"]["steps_for_goal_estimate"] = int(np.ceil(needed))
        # the same batched, compiled rollout at the step that meets the 1 mm goal
        n_goal = int(np.ceil(needed / 100.0) * 100)
        rk_g = RK4Rollout(model, law, n_goal, compiled=True, n_threads=a.threads)
        err_g = float(np.linalg.norm(rk_g(x0, p, a.T).x[:2, -1] - pos_ref))
        res["rk4_compiled_at_goal_step"] = {
            **measure_rk4(rk_g, x0, p, P, a.T, k, a.threads),
            "n_steps": n_goal,
            "dt": a.T / n_goal,
            "end_error_m": err_g,
        }

    if not a.no_sweep:
        res["matched"] = matched_accuracy(model, law, x0, p, P, a, pos_ref, res["accuracy"]["sweep_end_error_m"])
        plot_dt(res["matched"]["rk4_vs_dt"], FIGURE)

    # --- ratios, goals -----------------------------------------------------------------------
    cb = res["rk4_compiled"]["batch_rate"]
    res["ratios"] = {
        "compiled_batched_vs_scipy": cb / sc["single_rate"],
        "compiled_batched_vs_vm_batched": cb / res["rk4_vm"]["batch_rate"],
        "compiled_batched_vs_vm_single": cb / res["rk4_vm"]["single_rate"],
        "compiled_single_vs_scipy": res["rk4_compiled"]["single_rate"] / sc["single_rate"],
        "compiled_batched_vs_compiled_single": cb / res["rk4_compiled"]["single_rate"],
        "raw_map_vs_api_batch": res["rk4_compiled"]["raw_batch_rate"] / cb,
    }
    res["goals"] = {
        f"batched compiled >= {GOAL_BATCH_RATE:g} rollouts/s": cb >= GOAL_BATCH_RATE,
        f"batched compiled >= {GOAL_VS_SCIPY:g}x scipy": res["ratios"]["compiled_batched_vs_scipy"] >= GOAL_VS_SCIPY,
        f"RK4 end error < {GOAL_ERROR * 1e3:g} mm": err_c < GOAL_ERROR,
    }

    res["summary"] = {
        f"batched compiled RK4, rollouts/s (dt = {a.dt:g} s)": cb,
        "ratio batched compiled / scipy solve_ivp RK45": res["ratios"]["compiled_batched_vs_scipy"],
        "ratio batched compiled / CasADi VM batched": res["ratios"]["compiled_batched_vs_vm_batched"],
        f"RK4 end error vs CVODES at dt = {a.dt:g} s [m]": err_c,
        "build full_3d() [s]": build["best"],
        "compile RK4 rollout with gcc [s]": min(compile_times),
    }
    if "rk4_compiled_at_goal_step" in res:
        g = res["rk4_compiled_at_goal_step"]
        res["summary"][f"batched compiled RK4, rollouts/s at dt = {g['dt']:.4g} s (< 1 mm)"] = g["batch_rate"]
        res["summary"][f"RK4 end error at dt = {g['dt']:.4g} s [m]"] = g["end_error_m"]
        res["goals"][f"RK4 end error < {GOAL_ERROR * 1e3:g} mm at dt = {g['dt']:.4g} s"] = g["end_error_m"] < GOAL_ERROR
    res["wall_time_s"], res["load_end"] = time.perf_counter() - t_start, os.getloadavg()
    print_report(res, a.batch)
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps(res, indent=2) + "\n")
    print(f"\nwrote {a.out}")
    for td in tmpdirs:
        td.cleanup()
    return 1 if a.strict and not all(res["goals"].values()) else 0


def end_error(traj_x: np.ndarray, pos_ref: np.ndarray) -> float:
    return float(np.linalg.norm(traj_x[:2, -1] - pos_ref))


def matched_accuracy(model, law, x0, p, P, a, pos_ref, sweep: dict) -> dict:
    """RK4 (compiled, batched and single) and solve_ivp RK45 at equal end errors (MATCHED)."""
    n_ref, e_ref = max((int(n), e) for n, e in sweep.items())  # finest sweep point: C n^-4
    out: dict = {"rk4_vs_dt": [], "at_error": {}}
    for dt in (0.005, 0.01, 0.02, 0.04):
        n = int(round(a.T / dt))
        rk = RK4Rollout(model, law, n, compiled=True, n_threads=a.threads)
        m = measure_rk4(rk, x0, p, P, a.T, a.repeats, a.threads)
        out["rk4_vs_dt"].append(
            {"dt": dt, "n_steps": n, **{k: m[k] for k in RATES}, "end_error_m": end_error(rk(x0, p, a.T).x, pos_ref)}
        )
    rtols = [10.0 ** (-k / 2) for k in range(6, 23)]  # 1e-3 .. 1e-11, half decades
    scipy_rows = {}
    for target in MATCHED:
        n = int(np.ceil(n_ref * (e_ref / target) ** 0.25 / 50.0) * 50)
        while True:  # the law is an estimate: refine until the error is met
            rk = RK4Rollout(model, law, n, compiled=True, n_threads=a.threads)
            e = end_error(rk(x0, p, a.T).x, pos_ref)
            if e <= target or n > 100 * n_ref:
                break
            n = int(n * 1.1 / 50 + 1) * 50
        m = measure_rk4(rk, x0, p, P, a.T, a.repeats, a.threads)
        for rt in rtols:
            if rt not in scipy_rows:
                scipy_rows[rt] = measure_scipy(model, p, x0, a.T, rt, rt, a.scipy_repeats)
                scipy_rows[rt]["end_error_m"] = end_error(scipy_rows[rt].pop("x_end")[:, None], pos_ref)
            if scipy_rows[rt]["end_error_m"] <= target:
                break
        sc = scipy_rows[rt]
        out["at_error"][f"{target:g}"] = {
            "rk4": {"n_steps": n, "dt": a.T / n, "end_error_m": e, **{k: m[k] for k in RATES}},
            "scipy_rk45": {
                "rtol": rt,
                "atol": rt,
                "end_error_m": sc["end_error_m"],
                "single_rate": sc["single_rate"],
                "single_rate_cpu": sc["single_rate_cpu"],
                "nfev": sc["nfev"],
            },
            "ratio_batched_rk4_vs_scipy": m["batch_rate"] / sc["single_rate"],
            "ratio_single_rk4_vs_scipy": m["single_rate"] / sc["single_rate"],
            "ratio_cpu_single_rk4_vs_scipy": m["single_rate_cpu"] / sc["single_rate_cpu"],
        }
    out["scipy_sweep"] = {
        f"{rt:.1e}": {k: v[k] for k in ("end_error_m", "single_rate", "nfev")} for rt, v in scipy_rows.items()
    }
    return out


def plot_dt(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    dt = [r["dt"] for r in rows]
    ax.loglog(dt, [r["batch_rate"] for r in rows], "o-", label="batched compiled RK4 [rollouts/s]")
    ax.loglog(dt, [r["single_rate"] for r in rows], "s--", label="single compiled RK4 [rollouts/s]")
    ax.loglog(dt, [r["single_rate_cpu"] for r in rows], "d:", label="compiled RK4 [rollouts per CPU s]")
    ax.set_xlabel("RK4 step dt [s]")
    ax.set_ylabel("throughput, 30 s rollouts per s")
    ax2 = ax.twinx()
    ax2.loglog(dt, [r["end_error_m"] for r in rows], "^:", color="C3", label="end error [m]")
    ax2.set_ylabel("end position error vs CVODES [m]", color="C3")
    fig.legend(loc="upper center", fontsize=7, ncol=2)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout(rect=(0, 0, 1, 0.9))
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)


def print_report(res: dict, B: int) -> None:
    """The human-readable table."""
    ms = lambda d: 1e3 * d["best"]  # noqa: E731
    print(f"\n{'method':<34}{'single ms':>11}{'single /s':>11}{f'batch-{B} ms':>13}{'batch /s':>11}{'end err m':>11}")
    print("-" * 91)
    acc = res["accuracy"]
    for key, label, err in (
        ("rk4_vm", "CasADi RK4, VM", acc["rk4_vm_end_error_m"]),
        ("rk4_compiled", "CasADi RK4, compiled", acc["rk4_compiled_end_error_m"]),
    ):
        r = res[key]
        print(
            f"{label:<34}{ms(r['single_s']):>11.2f}{r['single_rate']:>11.1f}"
            f"{ms(r['batch_s']):>13.2f}{r['batch_rate']:>11.1f}{err:>11.2e}"
        )
        print(
            f"{'  same map, raw call (DM out)':<34}{'':>11}{'':>11}"
            f"{ms(r['raw_batch_s']):>13.2f}{r['raw_batch_rate']:>11.1f}"
        )
    sc = res["scipy_rk45"]
    print(
        f"{'scipy solve_ivp RK45':<34}{ms(sc['single_s']):>11.1f}{sc['single_rate']:>11.2f}"
        f"{'-':>13}{'-':>11}{sc['end_error_m']:>11.2e}"
    )
    cv = res["cvodes_rtol1e-6"]
    print(
        f"{'CVODES rtol 1e-6 (reference row)':<34}{ms(cv['single_s']):>11.1f}{cv['single_rate']:>11.2f}"
        f"{'-':>13}{'-':>11}{cv['end_error_m']:>11.2e}"
    )
    print(f"\nscipy: {sc['nfev']} RHS calls, {sc['n_steps']} steps, {sc['rhs_us']:.0f} us per call")
    b = res["build"]
    print(
        f"build full_3d(): {ms(b['full_3d_s']):.1f} ms;  RK4Rollout VM: {ms(b['rk4_vm_construct_s']):.1f} ms;  "
        f"compiled (fresh cache): {ms(b['rk4_compile_s']):.0f} ms;  compiled (cache hit): "
        f"{ms(b['rk4_compiled_cached_load_s']):.1f} ms"
    )
    print("ratios: " + ", ".join(f"{k} {v:.1f}x" for k, v in res["ratios"].items()))
    print(
        f"accuracy vs {acc['reference']}: RK4 end error {acc['rk4_compiled_end_error_m'] * 1e3:.2f} mm, "
        f"max along path {acc['rk4_max_error_along_path_m'] * 1e3:.2f} mm"
    )
    if "sweep_end_error_m" in acc:
        print(
            "  error vs steps: "
            + ", ".join(f"N={n}: {e:.2e} m" for n, e in acc["sweep_end_error_m"].items())
            + f"; observed order {acc['observed_order']:.2f}; ~{acc['steps_for_goal_estimate']} steps for 1 mm"
        )
    for tgt, r in res.get("matched", {}).get("at_error", {}).items():
        print(
            f"at end error {tgt} m: RK4 dt = {r['rk4']['dt']:.4g} s ({r['rk4']['end_error_m']:.2e} m), "
            f"solve_ivp rtol {r['scipy_rk45']['rtol']:.1e} ({r['scipy_rk45']['end_error_m']:.2e} m): "
            f"batched RK4 / scipy {r['ratio_batched_rk4_vs_scipy']:.0f}x, single RK4 / scipy {r['ratio_single_rk4_vs_scipy']:.0f}x"
            f" (per CPU second {r['ratio_cpu_single_rk4_vs_scipy']:.0f}x)"
        )
    for g, ok in res["goals"].items():
        print(f"  goal {g}: {'PASS' if ok else 'FAIL'}")


if __name__ == "__main__":
    raise SystemExit(main())
