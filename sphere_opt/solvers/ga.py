"""The `ga` solver: the paper's method. Spline torque profiles searched by pymoo's GA (one
objective) or NSGA-II (several), every candidate a forward RK4 rollout of the model, the whole
population in one batched, compiled call; the chosen profile is replayed with CVODES.

* Decision vector: :mod:`sphere_opt.core.encoding` (three-piece spline per motor for the 3-D model,
  a K-knot cubic spline for planar models, and T when the horizon is free).
* Fitness and constraints: :mod:`sphere_opt.search.fitness` (normalised; feasibility first, or a
  penalty, :mod:`sphere_opt.search.scalar`). Initial population: :mod:`sphere_opt.search.sampling`.
* Runs, history, progress, Ctrl-C: :mod:`sphere_opt.search.runner`; best of ``n_runs`` runs with
  seeds derived from ``seed`` (:func:`sphere_opt.core.seeds.run_seeds`).
* ``two_stage``: the paper's section 11 (:mod:`sphere_opt.search.two_stage`).

Defaults follow the paper: population 20, 100 generations, best of 2 runs. SBX crossover
(prob 0.9, eta 15) and polynomial mutation (prob 0.9, eta 20), pymoo's defaults, since the
paper names no operators. Other defaults: RK4 step 0.02 s (compiled, 2 threads); every
boundary condition an equality within eq_tol = 0.01 in its own unit (m, m/s, rad, rad/s, N m)
and the swept angle within sweep_tol = 0.05 rad; a rollout fails when a rate exceeds 50 rad/s
or a position 1000 m; CVODES replay at rtol 1e-9, atol 1e-11, accepted when every equality stays
within its tolerance and replay_slack = 0.05, and every bound, cap and path tolerance holds.
"""

from __future__ import annotations

import re
import time
from typing import Annotated, Literal

import numpy as np
from pydantic import AfterValidator, ConfigDict, Field, model_validator

from ..core import executors, interrupts
from ..core.encoding import Encoding, EncodingSettings
from ..core.problem import Problem
from ..core.result import Result
from ..core.seeds import run_seeds
from ..core.torques import CubicSpline
from ..nlp.iterations import ga_callback
from ..search.finish import build_result
from ..search.fitness import BatchFitness, FitnessSettings
from .registry import Cost, Interval, ReplayCheckOptions, final_time_bound, values_per_sample

METRICS = (
    "objective",
    "final_time",
    "distance",
    "peak_power_sum",
    "peak_power",
    "effort",
    "path_error",
    "max_path_error",
    "max_path_error_pct",
    "rms_path_error",
    "max_path_error_after_join",
    "boundary_error",
    "constraint_violation",
)


def _metric(name: str) -> str:
    # A motor's peak power is peak_<its power's name> (peak_power1, ...): which motors, and which
    # path metrics, the problem has is checked by the GA's fitness at solve.
    if name in METRICS or re.fullmatch(r"peak_[a-z][a-z0-9_]*", name):
        return name
    raise ValueError(
        f"{name!r} is not a metric: choose from {', '.join(METRICS)} or peak_<motor power>, e.g. peak_power1"
    )


Metric = Annotated[str, AfterValidator(_metric)]
Prob = Annotated[float, Field(ge=0, le=1)]
Eta = Annotated[float, Field(gt=0)]


class Options(ReplayCheckOptions):
    """The GA solver's options, the problem file's ``ga:`` section: budget and seeds, operators
    and sampling, the torque encoding, objectives and stages, constraints and repair, rollouts,
    the algorithm (GA or CMA-ES), polish and replay. Each option is described in its field
    (``sphere-opt schema``, or the docs' problem-file reference)."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    pop_size: Annotated[int, Field(ge=4, strict=True)] = Field(20, description="population size [-]")
    n_gen: Annotated[int, Field(ge=1, strict=True)] = Field(100, description="generations per run [-]")
    n_runs: Annotated[int, Field(ge=1, strict=True)] = Field(2, description="independent runs, best kept [-]")
    seed: Annotated[int, Field(ge=0, strict=True)] = Field(
        1,
        description="root seed; the runs' seeds derive from it (numpy SeedSequence.spawn), so runs of "
        "different seeds never share a stream",
    )
    crossover_prob: Prob = Field(0.9, description="SBX crossover probability per mating [-]")
    crossover_prob_var: Prob = Field(0.5, description="SBX crossover probability per variable [-]")
    crossover_eta: Eta = Field(15.0, description="SBX distribution index [-]")
    mutation_prob: Prob = Field(0.9, description="polynomial mutation probability per individual [-]")
    mutation_prob_var: Prob | None = Field(
        None, description="polynomial mutation probability per variable [-] (null: 1/n_var)"
    )
    mutation_eta: Eta = Field(20.0, description="polynomial mutation distribution index [-]")
    sampling: Literal["random", "lhs", "reference"] = Field(
        "random",
        description="initial population: uniform random or Latin hypercube over the gene box, or "
        "reference: the spline fitted to the model's reference motion plus draws within "
        "sampling_radius about it (sphere_opt.search.sampling; CMA-ES: its x0)",
    )
    sampling_radius: Annotated[float, Field(gt=0, le=1)] = Field(
        0.1,
        description="reference sampling: half-width of the box of draws about the reference genes, as a "
        "fraction of the gene box's half-widths [-]",
    )
    profile: Literal["auto", "three_piece", "cubic_spline"] = Field(
        "auto",
        description="torque profile per motor (auto: the model's torque_profile, three_piece on the 3-D "
        "model, cubic_spline on planar ones)",
    )
    n_knots: Annotated[int, Field(ge=2, le=40, strict=True)] = Field(8, description="cubic-spline knots K [-]")
    knot_encoding: Literal["fractions", "sorted"] = Field(
        "fractions", description="three_piece knot-time genes: gap-respecting fractions, or the paper's sorted times"
    )
    min_knot_gap: Annotated[float, Field(gt=0)] = Field(0.5, description="least gap between knot times [s]")
    tau_bounds: Interval | None = Field(
        None, description="gene bounds of torque values [N m] (null: the problem's torque bounds)"
    )
    knot_time_bounds: Interval | None = Field(
        None, description="gene bounds of t1, t2 for the sorted encoding [s] (null: [0, T])"
    )
    pin_torque_conditions: bool = Field(
        True, description="write, not search, the profile values fixed by torque boundary conditions"
    )
    keep_in_bounds: bool = Field(
        False,
        description="shrink every decoded profile toward its mid-bound anchor so "
        "that it stays within the problem's torque bounds over the "
        "whole horizon (in-bounds profiles unchanged, pins kept; "
        "sphere_opt.search.torque_range)",
    )
    objectives: list[Metric] | None = Field(
        None, description="null: minimise the problem's objective; two or more metric names: NSGA-II on them"
    )
    two_stage: bool = Field(
        False,
        description="the paper's section 11: stage 1 minimises the path error (with algorithm, sampling "
        "and constraint_handling), stage 2 runs NSGA-II on stage2_objectives from stage 1's population",
    )
    stage2_objectives: list[Metric] = Field(["peak_power1", "peak_power2"], description="stage 2's objectives")
    stage2_n_gen: Annotated[int, Field(ge=1, strict=True)] | None = Field(
        None, description="stage 2's generations [-] (null: n_gen)"
    )
    repair: Literal["none", "terminal"] = Field(
        "none", description="terminal: Gauss-Newton steps bring each new candidate onto the terminal conditions"
    )
    repair_iters: Annotated[int, Field(ge=1, le=20, strict=True)] = Field(
        3, description="Gauss-Newton steps of the repair [-]"
    )
    repair_jacobian: Literal["each", "shared"] = Field(
        "each", description="the repair's Jacobian: one per candidate, or one per batch"
    )
    eq_tol: Annotated[float, Field(gt=0)] = Field(
        0.01, description="tolerance of every boundary condition [each quantity's unit: m, m/s, rad, rad/s, N m]"
    )
    bc_tol: dict[str, Annotated[float, Field(gt=0)]] = Field(
        {}, description="per-quantity boundary tolerances [the quantity's unit]"
    )
    sweep_tol: Annotated[float, Field(gt=0)] = Field(0.05, description="tolerance of the swept angle [rad]")
    dt: Annotated[float, Field(gt=0, le=0.5)] = Field(0.02, description="RK4 step of the rollouts [s]")
    compiled: bool = Field(True, description="compile the rollouts with the system C compiler")
    n_threads: Annotated[int, Field(ge=1, strict=True)] = Field(2, description="rollout threads [-]")
    max_rate: Annotated[float, Field(gt=0)] = Field(
        50.0, description="a rollout fails when a rate exceeds this [rad/s]"
    )
    max_position: Annotated[float, Field(gt=0)] = Field(
        1000.0, description="a rollout fails when a position exceeds this [m]"
    )
    output_dt: Annotated[float, Field(gt=0)] = Field(0.02, description="replay output step [s]")
    algorithm: Literal["ga", "cmaes"] = Field(
        "ga", description="ga: pymoo's GA (SBX, polynomial mutation); cmaes: pymoo's CMAES over the cma package"
    )
    sigma: Annotated[float, Field(gt=0, le=1)] = Field(
        0.25, description="CMA-ES initial step, as a fraction of each gene's range [-]"
    )
    restarts: Annotated[int, Field(ge=0, strict=True)] = Field(
        0, description="CMA-ES restarts (IPOP: each doubles the population) [-]"
    )
    bipop: bool = Field(False, description="CMA-ES: BIPOP restarts (alternating large and small populations)")
    constraint_handling: Literal["feasibility_first", "penalty"] = Field(
        "feasibility_first",
        description="one objective: feasibility first (pymoo's GA; CMA-ES: Deb's order as a "
        "scalar), or penalty: minimise objective + penalty_weight x total "
        "normalised violation (sphere_opt.search.scalar)",
    )
    penalty_weight: Annotated[float, Field(gt=0)] = Field(
        0.01, description="penalty: weight of the total normalised constraint violation [objective unit]"
    )
    polish: Literal["none", "shooting"] = Field(
        "none", description="shooting: polish the best candidate by gradient search over the same profile (memetic)"
    )
    polish_options: dict = Field({}, description="options of the polishing shooting solve (its Options fields)")

    @model_validator(mode="after")
    def _check(self):
        if self.objectives is not None and len(self.objectives) == 0:
            raise ValueError("objectives must name at least one metric (or be omitted)")
        if self.two_stage and len(self.stage2_objectives) < 2:
            raise ValueError("stage2_objectives needs at least two metrics")
        # two_stage: stage 1 has one objective (algorithm and constraint_handling apply to it);
        # stage 2 is always NSGA-II with feasibility first
        multi = self.objectives is not None and len(self.objectives) > 1
        if self.algorithm == "cmaes" and multi:
            raise ValueError("algorithm cmaes minimises one objective: drop objectives")
        if self.constraint_handling == "penalty" and multi:
            raise ValueError("constraint_handling penalty takes one objective: drop objectives")
        return self


PAPER_BUDGET = {"pop_size": 20, "n_gen": 100, "n_runs": 2}
LARGE_BUDGET = {"pop_size": 40, "n_gen": 150, "n_runs": 2}  # 3x the paper's evaluations


def ga_budget(budget: dict, n_runs: int, stages: int = 1) -> dict:
    """The GA options that spend ``budget`` (pop_size x n_gen x n_runs rollouts: the paper's 20 x
    100 x 2) at its population size over a problem file's own ``n_runs`` independent runs: the
    generations are the budget's rollouts shared among the file's runs (rounded down, at least 1),
    so a file that runs once (e.g. one CMA-ES run of 200 generations) gets the same 4,000 rollouts
    as the paper's two runs of 100; a file with the budget's runs gets the budget unchanged. With
    ``stages`` = 2 (two_stage) the rollouts are shared between the stages too (n_gen and
    stage2_n_gen each half): the whole run, both stages, spends the budget."""
    total = budget["pop_size"] * budget["n_gen"] * budget["n_runs"]
    n_gen = max(1, total // (budget["pop_size"] * n_runs * stages))
    out = {"pop_size": budget["pop_size"], "n_runs": n_runs, "n_gen": n_gen}
    if stages > 1:
        out["stage2_n_gen"] = n_gen
    return out


def compare_runs(problem: Problem, large: dict | None = None) -> list[tuple[str, dict]]:
    """``compare``'s two GA runs: the paper's budget and a larger one (:func:`ga_budget`)."""
    from . import options_for

    o = options_for(problem, "ga", None)
    runs, stages = o.n_runs, 2 if o.two_stage else 1
    return [
        ("ga_paper", ga_budget(PAPER_BUDGET, runs, stages)),
        ("ga_large", ga_budget(large or LARGE_BUDGET, runs, stages)),
    ]


def costs(problem: Problem, options: Options) -> list[Cost]:
    """A population's RK4 grids, held at once, and the RK4 steps of every generation and run."""
    T, per = final_time_bound(problem), values_per_sample(problem.model)
    steps, pop = max(1.0, T / options.dt), float(options.pop_size)
    gens = options.n_gen + (options.stage2_n_gen or options.n_gen if options.two_stage else 0)
    rollouts = pop * (gens + 1) * options.n_runs
    # a rollout batch holds states, torques, work and report arrays, each float64, ~3 copies
    return [
        Cost(
            f"population {pop:.3g} x {steps:.3g} RK4 steps (T = {T:g} s / dt = {options.dt:g} s) x {per} values",
            values=pop * (steps + 1) * per,
            bytes_per_value=24.0,
        ),
        Cost(
            f"{pop:.3g} x {gens + 1:.3g} generations x {options.n_runs} runs x {steps:.3g} RK4 steps",
            steps=rollouts * steps,
        ),
    ]


def phase_times(res: Result) -> dict:
    """build_s (the rollout's compile, or its load from the disk cache, and the fitness set-up),
    solve_s (the search) and replay_s (the final CVODES replay) [s]."""
    st = res.stats
    return {
        "build_s": st.get("compile_and_setup_time_s"),
        "solve_s": st.get("ga_time_s"),
        "replay_s": st.get("replay_time_s"),
    }


def encoding_for(problem: Problem, opts: Options) -> Encoding:
    profile = opts.profile if opts.profile != "auto" else problem.model.torque_profile
    return Encoding(
        problem,
        EncodingSettings(
            profile,
            opts.n_knots,
            opts.knot_encoding,
            opts.min_knot_gap,
            opts.tau_bounds,
            opts.knot_time_bounds,
            opts.pin_torque_conditions,
            opts.keep_in_bounds,
        ),
    )


def fitness_settings(opts: Options) -> FitnessSettings:
    return FitnessSettings(
        opts.dt,
        opts.compiled,
        opts.n_threads,
        opts.eq_tol,
        dict(opts.bc_tol),
        opts.sweep_tol,
        opts.max_rate,
        opts.max_position,
    )


def guess_genes(guess, enc: Encoding) -> np.ndarray | None:
    """Genes from a guess: a previous Result with the same control-law layout gives its own
    parameters; any other Result or Trajectory gives the profile through its torques at the
    profile's knots (:func:`sampled_params`). None without a guess."""
    if guess is None:
        return None
    p = getattr(guess, "control_params", None)
    traj = guess.best if isinstance(guess, Result) else guess
    T = float(traj.t[-1]) if enc.free_T else None
    if p is None or np.size(p) != enc.law.n_params:
        p = sampled_params(enc, traj, T if T is not None else float(enc.problem.horizon.T))
    return enc.encode(np.asarray(p, dtype=float)[None, :], None if T is None else [T])


def run_seed(problem: Problem, options: Options, seed: int, seeds) -> tuple:
    """One run with its own rollouts (a task for an executor): (RunOutput, (evaluations,
    failed rollouts, repair rollouts))."""
    from ..search.runner import run_once  # pymoo, imported on first use: validation does without it

    fit = BatchFitness(
        problem, encoding_for(problem, options), fitness_settings(options), tuple(options.objectives or ["objective"])
    )
    out = run_once(fit, options, seed, options.n_gen, seeds)
    return out, (fit.n_evals, fit.n_failed, fit.n_repair_rollouts)


def sampled_params(enc: Encoding, traj, T: float) -> np.ndarray:
    """Profile parameters through a motion's torques (one row of ``traj.u`` per motor): a cubic
    spline's knot values; a three-piece spline's M0, M1, M2, Mf at t = 0, T/3, 2T/3, T."""
    out = []
    for k, prof in enumerate(enc.law.profiles):
        row = np.asarray(traj.u[k], dtype=float)

        def tau(t, row=row):
            return np.interp(t, traj.t, row)

        if isinstance(prof, CubicSpline):
            out.extend(tau(np.linspace(0.0, T, prof.n_knots)))
        else:  # ThreePieceSpline
            t1, t2 = T / 3, 2 * T / 3
            out.extend([tau(0.0), t1, tau(t1), t2, tau(t2), tau(T)])
    return np.asarray(out, dtype=float)


def solve(problem: Problem, options: Options, guess=None, progress: bool = False, callback=None) -> Result:
    """Solve an ``optimize`` problem with the GA; see :class:`Options`. ``callback(Progress)`` is
    called after every generation (True stops the GA)."""
    return run(problem, options, guess=guess, progress=progress, callback=ga_callback(callback))


def run(problem: Problem, options: Options, guess=None, progress: bool = False, callback=None) -> Result:
    """:func:`solve`, plus ``callback(algorithm, history)`` called after every generation (a
    KeyboardInterrupt raised there acts as a Ctrl-C)."""
    if problem.law is not None:
        raise ValueError(f"problem {problem.name!r} prescribes its torques: use the simulate solver")
    from ..search.runner import CHOSEN_RULE, choose_from_front, pick_best, progress_bar, run_once

    t_start = time.perf_counter()
    enc = encoding_for(problem, options)
    if options.two_stage:
        from ..search.two_stage import solve_two_stage

        return solve_two_stage(
            problem, options, enc, fitness_settings(options), guess_genes(guess, enc), progress, callback, t_start
        )
    objectives = tuple(options.objectives or ["objective"])
    fitness = BatchFitness(problem, enc, fitness_settings(options), objectives)
    seeds = guess_genes(guess, enc)
    multi = len(objectives) > 1
    algorithm = "NSGA-II" if multi else ("CMA-ES" if options.algorithm == "cmaes" else "GA")
    bar = progress_bar(options.n_runs * options.n_gen, progress, f"{problem.name} {algorithm}")
    runs = []
    t_ga = time.perf_counter()
    ex = executors.current()
    stopped = False
    if options.n_runs > 1 and callback is None and not isinstance(ex, executors.SerialExecutor):
        # the runs (seeds from run_seeds) as independent tasks, each with its own rollouts;
        # a run's history then counts that run's evaluations only
        try:
            outs = executors.run_all(
                run_seed, [(problem, options, s, seeds) for s in run_seeds(options.seed, options.n_runs)], ex
            )
        except executors.Interrupted as stop:  # the runs that came back, each its best so far
            outs = [o for o in stop.results if o is not None]
            if not outs:
                raise
            interrupts.acknowledge()
            outs[-1][0].interrupted = stopped = True
        runs = [o for o, _ in outs]
        for _, (n_ev, n_fail, n_rep) in outs:
            fitness.n_evals, fitness.n_failed = fitness.n_evals + n_ev, fitness.n_failed + n_fail
            fitness.n_repair_rollouts += n_rep
    try:
        for r, seed_r in [] if stopped else list(enumerate(run_seeds(options.seed, options.n_runs)))[len(runs) :]:
            out = run_once(
                fitness, options, seed_r, options.n_gen, seeds, bar, f"run {r + 1}/{options.n_runs}", callback
            )
            runs.append(out)
            if out.interrupted:
                break
    except KeyboardInterrupt:  # before any population of a later run was evaluated
        if not runs:
            raise
        interrupts.acknowledge()
        runs[-1].interrupted = True
    finally:
        bar.close()
    t_ga = time.perf_counter() - t_ga
    interrupted = any(r.interrupted for r in runs)
    extra: dict = {}
    if not multi:
        best = pick_best(runs)
        z = runs[best].X[0]
    else:
        z, best, pareto = choose_from_front(fitness, runs)
        extra["pareto"] = pareto
        extra["chosen_rule"] = CHOSEN_RULE
    hist = {
        **runs[best].history,
        "objective_name": objectives[0] if not multi else "objective",
        "best_run": best,
        "runs": [r.history for r in runs],
    }
    res = build_result(
        problem,
        options,
        fitness,
        z,
        t_start=t_start,
        t_ga=t_ga,
        generations=sum(r.generations for r in runs),
        runs=runs,
        best_run=best,
        interrupted=interrupted,
        history=hist,
        algorithm=algorithm,
        extra=extra,
    )
    if options.polish == "shooting" and not interrupted:
        from .polish import polish_with_shooting

        return polish_with_shooting(problem, options, res)
    return res
