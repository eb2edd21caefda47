"""Headline figures of the benchmark results files, for the docs' benchmarks page (docs/benchmarks.md).

``paper_tables.py`` writes the section; each function here reads one file of
``benchmarks/results/`` (written by the script of the same name) and returns its headline
figures as ``{label: text}``, every number taken from the file. Ratios are what to quote: the
files were measured on a shared 2-core machine, and each records its load.
"""

from __future__ import annotations


def _f(x: float, digits: int = 3) -> str:
    return f"{x:.{digits}g}"


def rollouts(d: dict) -> dict:
    """RK4 against scipy's solve_ivp at matched end errors (the issue's like-for-like ratio)."""
    out = {}
    for tol, m in sorted(d.get("matched", {}).get("at_error", {}).items(), key=lambda kv: -float(kv[0])):
        rk, sp = m["rk4"], m["scipy_rk45"]
        out[f"end error within {float(tol) * 1000:g} mm of CVODES"] = (
            f"compiled RK4 (dt = {rk['dt']:.4g} s, end error {rk['end_error_m'] * 1000:.2g} mm) does "
            f"{m['ratio_cpu_single_rk4_vs_scipy']:.0f}x the rollouts per CPU second of solve_ivp RK45 (rtol "
            f"{sp['rtol']:.2g}, end error {sp['end_error_m'] * 1000:.2g} mm); batched wall-time ratio "
            f"{m['ratio_batched_rk4_vs_scipy']:.0f}x"
        )
    acc = d.get("accuracy", {})
    if "rk4_compiled_end_error_m" in acc:
        out["RK4 end error at dt = 0.02 s (the GA's step) [m]"] = _f(acc["rk4_compiled_end_error_m"])
    return out


def nlp_builds(d: dict) -> dict:
    """Build and solve of the full-model circles under each NLP build (new process each)."""
    best, out = d.get("best", {}), {}
    for problem in sorted({k.split("/")[0] for k in best}):
        rows = {k.split("/")[1]: v for k, v in best.items() if k.startswith(problem + "/")}
        flagged = {x["run"] for x in d.get("rows", []) if x["problem"] == problem and not x.get("success")}
        parts = [
            f"{b} build {r['build_s']:.2f} s + solve {r['solve_s']:.1f} s ({r['iterations']} iterations)"
            f"{' (flagged)' if b in flagged else ''}"
            for b, r in rows.items()
        ]
        out[problem] = "; ".join(parts)
    for r in d.get("build_cpu", {}).get("rows", []):
        out[f"{r['problem']} {r['build']} build, CPU time [s]"] = _f(r["build_cpu_s"])
    if "pick_by_total" in d:
        out["fastest in total (cold cache)"] = ", ".join(f"{k}: {v}" for k, v in d["pick_by_total"].items())
    return out


def peers(d: dict) -> dict:
    """sphere_opt against CasADi Opti and rockit (as its examples write it, and like for like:
    ``rockit_roots``) on the planar problems: build + first solve, and the re-solve."""
    out = {}
    for r in d.get("rows", []):
        rc = r.get("ratios_cpu", {})
        rw = r.get("ratios", {})
        peers = [p for p in ("opti", "rockit", "rockit_roots") if f"{p}_first_over_sphere_opt" in rw]
        text = [
            f"{peer} {rw.get(f'{peer}_first_over_sphere_opt', float('nan')):.1f}x "
            f"({rc.get(f'{peer}_first_over_sphere_opt', float('nan')):.1f}x CPU)"
            for peer in peers
        ]
        out[f"{r['problem']}, N = {r['N']}: peer time / sphere_opt time, build + first solve"] = ", ".join(text)
        out[f"{r['problem']}, N = {r['N']}: re-solve, peer / sphere_opt (CPU)"] = ", ".join(
            f"{peer} {_f(rc.get(f'{peer}_resolve_over_sphere_opt', float('nan')))}" for peer in peers
        )
    if "acados" in d:
        out["acados"] = str(d["acados"]).split(".")[0]
    return out


def scaling(d: dict) -> dict:
    out = {}
    for problem, rows in d.get("problems", {}).items():
        out[problem] = "; ".join(
            f"N = {r['N']}: build {r['build_s']:.2f} s, solve {r['solve_s']:.1f} s ({r['iterations']} it.)"
            for r in rows
        )
    return out


def crosscheck(d: dict) -> dict:
    """MuJoCo against the Kane model, and the friction each problem's plan needs."""
    out = {}
    for run, v in d.get("settings_and_speed", {}).items():
        base = v.get("variants", {}).get("default")
        if base:
            out[f"{run}: largest path difference, MuJoCo vs CVODES [m]"] = _f(base["path_diff_max"], 2)
            out[f"{run}: MuJoCo wall time per simulated second [s]"] = _f(base["wall_time_per_sim_s"], 2)
    for name, p in d.get("problems", {}).items():
        flag = "" if p.get("success") else " (FLAGGED run)"
        out[f"{name}: friction needed mu_req ({p.get('solver')}){flag}"] = _f(p["friction_required"], 3)
    return out


def spline_ceiling(d: dict) -> dict:
    """GA over the spline, shooting over the same spline, collocation over free torques."""
    out = {}
    for name, p in d.get("results", {}).items():
        cells = []
        for r in p.get("rows", []):
            val = r.get("objective")
            mark = "" if r.get("success") else " (flagged)"
            cells.append(f"{r['solver']} {'—' if val is None else _f(val, 4)}{mark}")
        out[name] = "; ".join(cells)
    return out


def ga_hot_path(d: dict) -> dict:
    """The paper's GA budget on a circle: wall and CPU time, and the CPU's split."""
    out = {}
    for run in d.get("paper_budget", []):
        parts = ", ".join(f"{k.replace('_', ' ')} {v['cpu_s'] / run['cpu_s']:.0%}" for k, v in run["parts"].items())
        out[f"paper budget ({run['rollouts']} rollouts), {run['n_threads']} thread(s)"] = (
            f"{run['wall_s']:.1f} s wall, {run['cpu_s']:.1f} s CPU ({parts})"
        )
    return out


def ipopt_breakdown(d: dict) -> dict:
    """IPOPT's time split (its timing statistics): MUMPS, function evaluations, the rest."""
    out = {}
    for r in d.get("circles", []):
        order = ", MUMPS' automatic ordering" if r.get("ordering") == "automatic" else ""
        out[f"{r['problem']} ({r.get('build', 'local')} build{order})"] = (
            f"IPOPT {r['ipopt_s']:.1f} s, MUMPS {r['linear_solver_s'] / r['ipopt_s']:.0%} of it; "
            f"without MUMPS {r['without_linear_solver_s']:.1f} s{'' if r.get('success') else ' (flagged)'}"
        )
    for r in d.get("planar", []):
        for kind in ("resolve", "resolve_warm"):
            b = r[kind]
            out[f"{r['problem']}, N = {r['N']}, {kind.replace('_', ' ')}"] = (
                f"{b['solve_wall_s']:.3f} s, IPOPT {b['ipopt_wall_s']:.3f} s ({b['iterations']} iterations, MUMPS "
                f"{b['linear_solver_s'] / b['ipopt_wall_s']:.0%}); without MUMPS {b['floor_s']:.3f} s"
                f"{'' if b.get('success') else ' (flagged)'}"
            )
    return out


def new_tasks(d: dict) -> dict:
    """A user's own problems, first try, with the defaults only."""
    s = d.get("summary", {})
    if not s:
        return {}
    rate = s.get("success_rate")
    out = {
        "first try": f"{s['succeeded']} of {s['tasks'] - s['proven_infeasible']} tasks succeed"
        f"{f' ({100 * rate:.0f} %)' if rate is not None else ''}, replay agreeing; {s['proven_infeasible']} proven "
        f"infeasible; median wall time {s['median_wall_time_s']:.1f} s (limit {d.get('timeout_s', 0):g} s per task)",
        "by kind": ", ".join(f"{k} {v}" for k, v in s.get("by_kind", {}).items()),
    }
    return out


def fatrop_ratios(d: dict) -> dict[str, float]:
    """Per problem of ``fatrop.json``: fatrop's re-solve time over IPOPT's on the same stage-ordered NLP,
    where both solved."""
    out = {}
    for name, row in d.get("problems", {}).items():
        ip, fa = row.get("ipopt_staged", {}).get("second"), row.get("fatrop", {}).get("second")
        if ip and fa:
            out[name] = fa["solve_s"] / max(1e-9, ip["solve_s"])
    return out


def fatrop(d: dict) -> dict:
    """fatrop beside IPOPT (issue #30): per problem, the re-solve's iterations and NLP solve time of
    fatrop over IPOPT's on the same stage-ordered NLP, and the objectives' gap."""
    out, ratios = {}, fatrop_ratios(d)
    for name, row in d.get("problems", {}).items():
        ip, fa = row.get("ipopt_staged", {}).get("second"), row.get("fatrop", {}).get("second")
        if not ip or not fa:
            out[name] = "fatrop: " + str(row.get("fatrop", {}).get("error", "no result"))[:120]
            continue
        gap = (fa["objective"] - ip["objective"]) / max(1e-12, abs(ip["objective"]))
        out[name] = (
            f"fatrop {fa['iterations']} it., {fa['solve_s']:.2f} s ({fa['status']}); IPOPT {ip['iterations']} it., "
            f"{ip['solve_s']:.2f} s; solve ratio fatrop / IPOPT {ratios[name]:.2f}; "
            f"objective gap {gap:.1e}"
        )
    for method, r in d.get("rockit_fatrop", {}).items():
        out[f"rockit + fatrop ({method})"] = r.get("error", "")[:120] or f"{r['resolve_s']:.3f} s re-solve"
    return out


def tracking(d: dict) -> dict:
    """Closed-loop tracking of a saved plan (issue #31): the criterion's largest path errors against the open
    loop's under the same mismatch, and the NMPC step times."""
    out = {}
    for name, c in d.get("criterion", {}).items():
        out[f"{name}, {d.get('plant', '?')}"] = (
            f"largest path error {1e3 * c['max_path_error']:.2f} mm; open loop {1e3 * c['open_loop_max_path_error']:.0f} "
            f"mm ({c['open_loop_error_ratio']:.0f}x): `{c['command']}`"
        )
    for mode, st in d.get("nmpc_step_times", {}).items():
        out[f"NMPC step ({mode})"] = (
            f"wall median {1e3 * st['step_time_median']:.0f} ms, p99 {1e3 * st['step_time_p99']:.0f} ms; CPU p99 "
            f"{1e3 * st['step_cpu_time_p99']:.0f} ms; {st['deadline_misses']} deadline misses of {st['deadline']:g} s"
        )
    return out


def refusals(d: dict) -> dict:
    """Bad input refused (exit 2): wall and CPU time per refusal, and the ratio against a reference checkout."""
    r = d.get("refusals", {})
    if not r:
        return {}
    out = {k: ", ".join(f"{m} {_f(float(v))}" for m, v in r[k].items()) for k in r if isinstance(r[k], dict)}
    if d.get("paired"):
        out["against the reference"] = f"ratio of medians {d['paired']['ratio_of_medians']:.2f} over {d['paired']['n']}"
    return out


SUMMARIES = {
    "fatrop": fatrop,
    "tracking": tracking,
    "refusals": refusals,
    "rollouts": rollouts,
    "nlp_builds": nlp_builds,
    "peers": peers,
    "scaling": scaling,
    "crosscheck": crosscheck,
    "spline_ceiling": spline_ceiling,
    "ga_hot_path": ga_hot_path,
    "ipopt_breakdown": ipopt_breakdown,
    "new_tasks": new_tasks,
}


def summarise(stem: str, data: dict) -> dict | None:
    """The headline figures of results file ``stem``, or None where this module has none."""
    fn = SUMMARIES.get(stem)
    return (fn(data) or None) if fn else None
