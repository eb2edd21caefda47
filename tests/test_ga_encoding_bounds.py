"""GA encoding option keep_in_bounds: every decoded spline within the torque bounds on [0, T] (issue #12)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sphere_opt.cli import main
from sphere_opt.io.config import load_problem, solver_options
from sphere_opt.solvers import ga
from sphere_opt.solvers.ga import encoding_for

ROOT = Path(__file__).resolve().parents[1]
# the range is exact (piecewise polynomials' extrema), so no grid allowance: rounding only [N m]
TOL = 1e-12
# three_piece: sorted knots under [0, 6] (paper), fractions under +-6, pins at the bound tau = 0
# under [0, 6] (circle_4p5_power_paper); cubic_spline with pinned end knots (straight_power)
CASES = ["circle_3p5_paper", "circle_3p5", "circle_4p5_power_paper", "straight_power"]


def _encodings(name):
    p, cfg = load_problem(ROOT / "problems" / f"{name}.yaml")
    _, opts = solver_options(cfg, "ga")
    off, on = (encoding_for(p, opts.model_copy(update={"keep_in_bounds": k})) for k in (False, True))
    return p, opts, off, on


def _genes(enc, n=16, seed=0):
    rng = np.random.default_rng(seed)
    return enc.lower + rng.random((n, enc.n_var)) * (enc.upper - enc.lower)


def _grid_range(enc, dt, P, T):
    """(min, max) of each row's torques on a grid 10x finer than the RK4 stages (dt / 20) [N m]."""
    out, maps = [], {}
    for p, Tb in zip(P, T):
        t = np.linspace(0.0, Tb, int(round(Tb / (dt / 20))) + 1)
        if t.size not in maps:
            maps[t.size] = enc.law.function().map(t.size)
        U = np.asarray(maps[t.size](t[None, :], p, Tb))
        out.append((U.min(), U.max()))
    return np.array(out)


@pytest.mark.parametrize("name", CASES)
def test_decoded_profiles_stay_within_the_torque_bounds(name):
    p, opts, off, on = _encodings(name)
    lo, hi = p.bounds.tau
    Z = _genes(off)
    P_off, T_off = off.decode(Z)
    P_on, T_on = on.decode(Z)
    r_off, r_on = _grid_range(off, opts.dt, P_off, T_off), _grid_range(on, opts.dt, P_on, T_on)
    # without the option some splines overshoot between knots (the test can fail)
    assert np.any((r_off[:, 0] < lo - 1e-3) | (r_off[:, 1] > hi + 1e-3))
    assert np.all(r_on[:, 0] >= lo - TOL) and np.all(r_on[:, 1] <= hi + TOL), (r_on.min(), r_on.max())
    # a shrunk profile reaches the bound it left (s is the largest in bounds, not just some s)
    shrunk = ~np.all(P_on == P_off, axis=1)
    assert np.any(shrunk)
    gap = np.minimum(hi - r_on[shrunk, 1], r_on[shrunk, 0] - lo)
    assert np.all(gap < 1e-3), gap.max()
    # pins never move, the knot times are the decoded ones
    for i, v in off.pins.items():
        assert np.all(P_on[:, i] == v)
    assert np.array_equal(T_on, T_off)
    for k, pr in enumerate(on.law.profiles):
        if pr.kind == "three_piece":
            start = k * pr.n_params
            assert np.array_equal(P_on[:, [start + 1, start + 3]], P_off[:, [start + 1, start + 3]])


@pytest.mark.parametrize("name", CASES)
def test_a_profile_within_bounds_decodes_unchanged(name):
    p, opts, off, on = _encodings(name)
    lo, hi = p.bounds.tau
    c = 0.5 * (lo + hi)
    Z = _genes(off, n=24, seed=1)
    # pull the torque genes toward the mid-bound so that many candidates start within bounds
    values = np.array([not n.endswith(("t1", "t2", "_frac")) and n != "T" for n in off.gene_names])
    Z[:, values] = c + 0.2 * (Z[:, values] - c)
    P_off, T_off = off.decode(Z)
    r = _grid_range(off, opts.dt, P_off, T_off)
    inside = (r[:, 0] >= (lo if off.pins else lo + 1e-6)) & (r[:, 1] <= hi - 1e-6)  # a pin may sit on lo
    assert np.sum(inside) >= 3
    P_on, _ = on.decode(Z[inside])
    assert np.array_equal(P_on, P_off[inside])


@pytest.mark.parametrize("name", CASES)
def test_the_option_off_is_the_plain_decode(name):
    """Off (the default), the knot values are the genes themselves, out of bounds or not."""
    p, opts, off, _ = _encodings(name)
    assert ga.Options().keep_in_bounds is False and off.settings.keep_in_bounds is False
    Z = _genes(off, seed=2)
    P, _ = off.decode(Z)
    ng = len(off._param_of_gene)
    values = np.array([not n.endswith(("t1", "t2", "_frac", "t1_frac", "t2_frac")) for n in off.gene_names[:ng]])
    assert np.array_equal(P[:, off._param_of_gene[values]], Z[:, :ng][:, values])
    assert "keep_in_bounds" in off.describe() and off.describe()["keep_in_bounds"] is None


@pytest.mark.parametrize("bad, fragment", [("ga.keep_in_bounds=maybe", "keep_in_bounds")])
def test_bad_keep_in_bounds_is_a_one_line_error(bad, fragment, capsys):
    assert main(["validate", str(ROOT / "problems" / "circle_3p5_paper.yaml"), "--set", bad]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and fragment in err, err
