"""The animation: a GIF whose frame count matches duration x fps, read back by imageio; the
planar and full models; clean errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sphere_opt.cli import main
from sphere_opt.io.animate import animate, read_motion
from sphere_opt.io.config import build_problem, load_config, load_problem, solver_options
from sphere_opt.io.result import save_result
from sphere_opt.solvers import solve

PROBLEMS = Path(__file__).resolve().parents[1] / "problems"
iio = pytest.importorskip("imageio.v3")


@pytest.fixture(scope="module")
def full_folder(tmp_path_factory):
    """Fig. 4's forward simulation, shortened to 2 s, saved as a result folder."""
    cfg = load_config(PROBLEMS / "paper_fig4_forward.yaml").model_copy(update={"final_time": 2.0})
    out = tmp_path_factory.mktemp("fig4")
    save_result(solve(build_problem(cfg), "simulate", progress=False), out, figures=False)
    return out


@pytest.fixture(scope="module")
def planar_folder(tmp_path_factory):
    problem, cfg = load_problem(PROBLEMS / "straight_power.yaml")
    _, opts = solver_options(cfg, "collocation")
    out = tmp_path_factory.mktemp("straight")
    save_result(
        solve(problem, "collocation", opts.model_copy(update={"intervals": 15}), progress=False), out, figures=False
    )
    return out


@pytest.mark.parametrize("fps, duration", [(5.0, 1.0), (4.0, 1.5)])
def test_gif_frame_count_matches_duration(full_folder, tmp_path, fps, duration):
    out = animate(full_folder, tmp_path / "a.gif", fps=fps, duration=duration, dpi=40)
    frames = iio.imread(out, index=None)
    assert frames.shape[0] == round(fps * duration)
    assert not np.array_equal(frames[0], frames[-1])  # the robot moved (and the clock)


def test_mp4_frame_count_matches_duration(full_folder, tmp_path):
    """MP4 through matplotlib's ffmpeg writer (the imageio-ffmpeg binary when none is on the PATH)."""
    pytest.importorskip("imageio_ffmpeg")
    import imageio.v2 as iio2

    out = animate(full_folder, tmp_path / "a.mp4", fps=5, duration=2.0, dpi=40)
    assert iio2.get_reader(out, format="ffmpeg").count_frames() == 10


def test_planar_motion_and_attitude(planar_folder, full_folder, tmp_path):
    m = read_motion(planar_folder)
    assert np.allclose(m.R @ np.swapaxes(m.R, 1, 2), np.eye(3), atol=1e-9)
    # planar: the shell turns about y only, and the pendulum's direction stays in the x-z plane
    assert np.allclose(m.R[:, 1, :], [0, 1, 0], atol=1e-9) and np.allclose(m.d[:, 1], 0.0, atol=1e-9)
    # rolling: the shell turns by x / Rs about +y (theta = -phi = x / Rs)
    theta = np.arctan2(m.R[:, 0, 2], m.R[:, 0, 0])
    assert np.allclose(np.unwrap(theta), m.x / m.Rs, atol=1e-6)
    # at rest at the start the pendulum hangs straight down
    assert np.allclose(read_motion(full_folder).d[0], [0, 0, -1], atol=1e-9)
    out = animate(
        planar_folder, tmp_path / "p.gif", fps=4, duration=1.0, dpi=40, problem=PROBLEMS / "straight_power.yaml"
    )
    assert iio.imread(out, index=None).shape[0] == 4


def test_cli_animate(full_folder, tmp_path, capsys):
    out = tmp_path / "cli.gif"
    assert main(["animate", str(full_folder), "--out", str(out), "--fps", "3", "--duration", "1"]) == 0
    assert iio.imread(out, index=None).shape[0] == 3
    # bad input, as plot's: exit 2
    assert main(["animate", str(tmp_path), "--out", str(tmp_path / "x.gif")]) == 2
    assert "not a result folder" in capsys.readouterr().err
    assert main(["animate", str(full_folder), "--out", str(tmp_path / "x.avi")]) == 2
    assert ".gif or .mp4" in capsys.readouterr().err
    assert main(["animate", str(full_folder), "--fps", "1e9"]) == 2
    assert "at most" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:  # argparse: exit 2
        main(["animate", str(full_folder), "--fps", "0"])
    assert exc.value.code == 2
