"""One executor interface: serial, local processes, a real Dask cluster; same seeds, same bits."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from sphere_opt.core import executors
from sphere_opt.io.config import load_problem, solver_options
from sphere_opt.solvers import shooting

ROOT = Path(__file__).resolve().parents[1]


def _square(x):
    return x * x


def _fail(x):
    raise ValueError(f"bad {x}")


def test_serial_executor_keeps_order_and_exceptions():
    assert executors.run_all(_square, [(3,), (1,), (2,)]) == [9, 1, 4]
    fut = executors.SerialExecutor().submit(_fail, 1)
    with pytest.raises(ValueError, match="bad 1"):
        fut.result()


def test_using_sets_the_current_executor():
    with ThreadPoolExecutor(2) as pool, executors.using(pool):
        assert executors.current() is pool
        assert executors.run_all(_square, [(i,) for i in range(5)]) == [0, 1, 4, 9, 16]
    assert isinstance(executors.current(), executors.SerialExecutor)


def test_bad_arguments_are_one_line_errors():
    with pytest.raises(ValueError, match="either --jobs or --dask"):
        with executors.from_args(jobs=2, dask="tcp://127.0.0.1:1"):
            pass
    with pytest.raises(ValueError, match="at least 1"):
        with executors.from_args(jobs=0):
            pass


def _multistart(executor):
    p, cfg = load_problem(ROOT / "problems" / "straight_power.yaml")
    _, opts = solver_options(cfg, "shooting")
    opts = opts.model_copy(update={"n_starts": 2, "dt": 0.05, "compiled": False, "max_iter": 40})
    with executors.using(executor):
        return shooting.solve(p, opts)


@pytest.mark.slow
def test_dask_local_cluster_multistart_is_bit_identical_to_serial():
    distributed = pytest.importorskip("distributed")
    serial = _multistart(None)
    with (
        distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
        distributed.Client(cluster) as client,
    ):
        remote = _multistart(client.get_executor())
    assert serial.stats["starts"] == [
        {**s, "solve_time_s": r["solve_time_s"]} for s, r in zip(remote.stats["starts"], serial.stats["starts"])
    ]
    np.testing.assert_array_equal(serial.control_params, remote.control_params)
    np.testing.assert_array_equal(serial.trajectory.x, remote.trajectory.x)


def test_ga_runs_over_seeds_through_processes_match_serial():
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    from sphere_opt.solvers import solve

    p, cfg = load_problem(ROOT / "problems" / "straight_power.yaml")
    _, opts = solver_options(cfg, "ga")
    opts = opts.model_copy(update={"pop_size": 6, "n_gen": 3, "n_runs": 2, "repair": "none", "compiled": False})
    serial = solve(p, "ga", opts)
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool, executors.using(pool):
        par = solve(p, "ga", opts)
    np.testing.assert_array_equal(serial.control_params, par.control_params)
    assert serial.stats["evaluations"] == par.stats["evaluations"]
    assert serial.stats["seeds"] == par.stats["seeds"]
