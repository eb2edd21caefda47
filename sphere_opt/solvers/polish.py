"""Memetic GA + gradient: the shooting solver polishes the GA's best (``polish: shooting``).

The GA's best parameters are the shooting solver's start (its only one unless
``polish_options`` asks for ``n_starts``), over the same family (profile, knots, knot gap,
torque-gene bounds, pins and RK4 step come from the GA's Options). The Result is the shooting
Result, under the solver name ``ga``, with the GA's figures kept in ``extra.ga`` and the
rollouts of both counted in ``stats.rollouts_by_kind``.
"""

from __future__ import annotations

import numpy as np

from ..core.problem import Problem
from ..core.result import Result
from . import shooting

FAMILY = ("n_knots", "min_knot_gap", "tau_bounds", "pin_torque_conditions", "dt")


def polish_with_shooting(problem: Problem, opts, ga_res: Result) -> Result:
    profile = ga_res.settings.get("encoding", {}).get("profile", "auto")
    section = {
        "profile": profile,
        **{k: getattr(opts, k) for k in FAMILY},
        "n_starts": 0,
        "seed": opts.seed,
        "output_dt": opts.output_dt,
        **opts.polish_options,
    }
    sopts = shooting.Options.model_validate(section)
    res = shooting.solve(problem, sopts, guess=ga_res)
    ga_stats = ga_res.stats
    kinds = {"ga_" + k: v for k, v in ga_stats.get("rollouts_by_kind", {}).items()}
    kinds.update({"shooting_" + k: v for k, v in res.stats["rollouts_by_kind"].items()})
    res.stats.update(
        {
            "rollouts_by_kind": kinds,
            "rollouts": int(sum(kinds.values())),
            "evaluations": ga_stats.get("evaluations"),
            "ga_wall_time_s": ga_stats.get("wall_time_s"),
            "shooting_wall_time_s": res.stats["wall_time_s"],
            "wall_time_s": (ga_stats.get("wall_time_s") or 0.0) + res.stats["wall_time_s"],
        }
    )
    res.settings = {**ga_res.settings, "polish": {"solver": "shooting", **res.settings}}
    res.extra["ga"] = {
        "status": ga_res.status,
        "message": ga_res.message,
        "params": [float(v) for v in np.ravel(np.asarray(ga_res.control_params, dtype=float))],
        "metrics_replayed": ga_res.replay_metrics,
        "stats": ga_stats.to_dict(),
    }
    res.history = ga_res.history
    res.solver = "ga"
    res.message = f"GA ({ga_res.status}) polished by shooting: {res.message}"
    return res
