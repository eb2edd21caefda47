"""MuJoCo cross-check benchmark -> benchmarks/results/crosscheck.json.

    python benchmarks/crosscheck.py              # everything (solves every problems/*.yaml once)
    python benchmarks/crosscheck.py --quick      # settings and agreement only, no problem solves

1. **Settings.** Fig. 4 (2 N m on both motors, 20 s) and a sinusoidal-torque run (20 s), each
   replayed in MuJoCo under the default settings (``MujocoSettings()``) and under one change
   at a time; the largest path difference to CVODES (rtol 1e-10) says which settings matter.
2. **Speed.** MuJoCo's replay time per simulated second beside CVODES's on the same runs, one
   after the other in this process (absolute times are noisy on a shared machine; the ratio
   is the figure to quote).
3. **Agreement** of the planar models' straight rolls (a sine torque, 10 s).
4. **Friction.** Every problems/*.yaml solved once with its file's own solver, and its result
   cross-checked: the friction it needs (mu_req = max |F_t| / N, the model's contact Function
   on the CVODES replay), MuJoCo's, and the path difference.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np
from meta import RESULTS, ROOT, commit

from sphere_opt.core.jsondata import jsonable
from sphere_opt.core.provenance import versions
from sphere_opt.io.config import build_problem, load_problem, solver_options
from sphere_opt.io.result import atomic_write, save_result
from sphere_opt.io.schema import ProblemCfg
from sphere_opt.solvers import solve
from sphere_opt.studies.crosscheck.check import crosscheck
from sphere_opt.studies.crosscheck.mjmodel import MujocoSettings

SINE = {
    "tau1": {"type": "sine", "amplitude": 3.0, "omega": 1.3, "offset": 0.5},
    "tau2": {"type": "sine", "amplitude": 2.0, "omega": 0.7, "phase": 1.0},
}
VARIANTS = {
    "default": {},
    "integrator EULER": {"integrator": "EULER"},
    "integrator IMPLICITFAST": {"integrator": "IMPLICITFAST"},
    "integrator IMPLICIT": {"integrator": "IMPLICIT"},
    "timestep 2 ms": {"timestep": 0.002, "solref": (0.004, 1.0)},
    "timestep 0.5 ms": {"timestep": 0.0005},
    "no no-slip iterations": {"noslip_iterations": 0},
    "5 no-slip iterations": {"noslip_iterations": 5},
    "default contact softness (solref 0.02, solimp 0.9/0.95/0.001)": {
        "solref": (0.02, 1.0),
        "solimp": (0.9, 0.95, 0.001, 0.5, 2.0),
    },
    "pendulum inertia 1e-4 kg m^2": {"pendulum_inertia": 1e-4},
    "pendulum inertia 1e-6 kg m^2": {"pendulum_inertia": 1e-6},
    "no radius correction": {"radius_correction": False},
    "pyramidal cone": {"cone": "pyramidal"},
    "link mass 1e-3 kg": {"link_mass": 1e-3},
}
AGREEMENT_KEYS = (
    "path_diff_max",
    "path_diff_final",
    "lam_diff_max",
    "xi_diff_max",
    "slip_max",
    "energy_work_residual_mujoco",
    "energy_work_residual_result",
    "normal_force_diff_max",
    "tangential_force_diff_max",
    "friction_required_result",
    "friction_required_mujoco",
)


def _simulate(name: str, model: str, torques: dict, T: float, tmp: Path):
    cfg = ProblemCfg.model_validate(
        {
            "kind": "simulate",
            "name": name,
            "model": {"name": model},
            "torques": torques,
            "final_time": T,
            "integrator": {"method": "cvodes", "rtol": 1e-10, "atol": 1e-12},
        }
    )
    t0 = time.perf_counter()
    res = solve(build_problem(cfg), "simulate", {"rtol": 1e-10, "atol": 1e-12})
    wall = time.perf_counter() - t0
    return save_result(res, tmp / name, figures=False), wall


def _fig4(tmp: Path):
    problem, cfg = load_problem(ROOT / "problems" / "paper_fig4_forward.yaml")
    _, opts = solver_options(cfg)
    t0 = time.perf_counter()
    res = solve(problem, "simulate", opts)
    wall = time.perf_counter() - t0
    return save_result(res, tmp / "paper_fig4_forward", figures=False), wall


def _pick(s: dict) -> dict:
    return {k: s.get(k) for k in AGREEMENT_KEYS} | {
        k: s["mujoco"][k] for k in ("wall_time_per_sim_s", "step_wall_time_per_sim_s")
    }


def settings_and_speed(tmp: Path) -> dict:
    out = {}
    for label, (folder, cv_wall) in (("fig4", _fig4(tmp)), ("sine", _simulate("sine", "full_3d", SINE, 20.0, tmp))):
        rows = {}
        for name, change in VARIANTS.items():
            try:
                s, _, _ = crosscheck(folder, MujocoSettings(**change))
                rows[name] = _pick(s)
            except RuntimeError as exc:
                rows[name] = {"error": str(exc)}
            print(f"{label:5s} {name:60s} {rows[name].get('path_diff_max', float('nan')):.3g} m", flush=True)
        d = rows["default"]
        out[label] = {
            "variants": rows,
            "cvodes_wall_time_per_sim_s": cv_wall / 20.0,
            "mujoco_over_cvodes_time": d["wall_time_per_sim_s"] / (cv_wall / 20.0),
        }
    return out


def planar(tmp: Path) -> dict:
    out = {}
    for model, amp in (("planar_exact", 2.0), ("planar_small_angle", 2.0), ("planar_small_angle", 0.3)):
        torques = {"tau1": {"type": "sine", "amplitude": amp, "omega": 1.0, "offset": 1.0 if amp > 1 else 0.0}}
        folder, _ = _simulate(f"{model}_{amp:g}", model, torques, 10.0, tmp)
        s, res, _ = crosscheck(folder)
        out[f"{model}, sine {amp:g} N m"] = _pick(s) | {"max_abs_alpha": float(np.max(np.abs(res.columns["alpha"])))}
    return out


def problems(tmp: Path) -> dict:
    out = {}
    for path in sorted((ROOT / "problems").glob("*.yaml")):
        problem, cfg = load_problem(path)
        name, opts = solver_options(cfg)
        t0 = time.perf_counter()
        res = solve(problem, name, opts)
        wall = time.perf_counter() - t0
        folder = save_result(res, tmp / path.stem, figures=False)
        m = res.replay_metrics or res.metrics
        row = {
            "solver": name,
            "success": bool(res.success),
            "solve_wall_time_s": wall,
            "friction_required": m.get("friction_required"),
            "normal_force_min": m.get("normal_force_min"),
            "normal_force_max": m.get("normal_force_max"),
            "tangential_force_max": m.get("tangential_force_max"),
        }
        try:
            s, _, _ = crosscheck(folder)
            row["crosscheck"] = _pick(s)
        except RuntimeError as exc:
            row["crosscheck"] = {"error": str(exc)}
        out[path.stem] = row
        print(
            f"{path.stem:28s} {name:12s} ok={res.success} mu_req={row['friction_required']:.4g} "
            f"MuJoCo path diff {row['crosscheck'].get('path_diff_max', float('nan')):.3g} m",
            flush=True,
        )
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="settings, speed and planar agreement only")
    args = ap.parse_args()
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="crosscheck_") as d:
        tmp = Path(d)
        res = {
            "defaults": MujocoSettings().__dict__,
            "settings_and_speed": settings_and_speed(tmp),
            "planar": planar(tmp),
        }
        if not args.quick:
            res["problems"] = problems(tmp)
    res.update(
        {
            "versions": versions() | {"mujoco": __import__("mujoco").__version__},
            "commit": commit(),
            "wall_time_s": time.perf_counter() - t0,
            "note": "times measured one after the other in one process on a shared 2-core machine: quote ratios",
        }
    )
    RESULTS.mkdir(parents=True, exist_ok=True)
    atomic_write(RESULTS / "crosscheck.json", json.dumps(jsonable(res), indent=1, default=_clean) + "\n")
    print(f"written {RESULTS / 'crosscheck.json'} in {res['wall_time_s']:.0f} s")


def _clean(o):
    if isinstance(o, tuple):
        return list(o)
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    raise TypeError(type(o).__name__)


if __name__ == "__main__":
    main()
