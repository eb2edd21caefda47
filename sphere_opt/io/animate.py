"""Animation of a saved result: ``python -m sphere_opt animate FOLDER`` -> GIF or MP4.

Two views side by side. **Top view:** the desired path (when the problem has one) and the
robot's path drawn behind it up to now, the shell's outline, the great circle of the shell's
body x-y plane, two markers on the body x axis and the three body axes (x red, y green, z blue,
from the centre to the shell: turned by the attitude, so the shell's rolling, spinning and
reorientation can be seen), and the pendulum projected onto the ground. **Side view**
(looking along +y, following the robot): the ground, the shell, the same great circle and
markers, and the pendulum's link and mass swinging inside. Parts of the great circle on the far
side of the shell are drawn faint.

It reads the folder's ``trajectory.csv`` (the trusted motion: the replay when there is one) and
``result.json`` (problem name, model, robot parameters); the problem file, when given, adds the
desired path. Frames are written by matplotlib's
animation writers (Pillow for GIF, ffmpeg for MP4), at ``fps`` frames per second for
``duration`` seconds of film: the motion is shown time-lapsed or slowed to fit, one frame per
1 / fps s of film, round(duration * fps) frames in all.
"""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.attitude import QUAT_NAMES
from ..core.errors import ConfigError, one_line
from ..core.params import RobotParams
from ..models import build_model
from ..models.rotations import quat_matrix_np


@dataclass
class Motion:
    """A saved motion: times t (n,) [s], positions x, y (n,) [m], the shell's attitude R (n, 3, 3)
    (body to world), the pendulum's direction from the centre d (n, 3) (unit), and the robot's
    shell radius Rs and arm length l [m]; name, solver, model and the desired path (2, m) or None."""

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    R: np.ndarray
    d: np.ndarray
    Rs: float
    l: float
    name: str
    solver: str
    model: str
    desired: np.ndarray | None = None


MAX_FRAMES = 3000  # a film of 2 minutes at 25 fps; more is a mistake, and minutes of drawing


def _rot(axis: int, a: np.ndarray) -> np.ndarray:
    """Elementary rotations about body axis 0, 1 or 2 by angles a (n,): (n, 3, 3)."""
    c, s = np.cos(a), np.sin(a)
    R = np.zeros((a.size, 3, 3))
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    R[:, axis, axis] = 1.0
    R[:, i, i], R[:, j, j], R[:, i, j], R[:, j, i] = c, c, -s, s
    return R


def read_motion(folder: str | Path) -> Motion:
    """A :class:`Motion` from a result folder's trajectory.csv and result.json. Raises
    ValueError (one line) when the folder is not a result folder."""
    from .files import finite_columns, read_result_json, read_table

    folder = Path(folder)
    meta = read_result_json(folder)  # the checks every reader of a folder makes (ConfigError, one line)
    csv = folder / "trajectory.csv"
    head, data = read_table(csv)
    need = ("t", "x", "y", "phi", "theta", "psi", "lam", "xi")
    if not set(need) <= set(head):
        raise ConfigError(f"{csv}: needs columns {sorted(need)}")
    finite_columns(csv, head, data, need)
    p = meta.get("params_robot", {})
    model = str(meta.get("model", "full_3d"))
    col = {k: data[:, head.index(k)] for k in need}
    try:  # in the full model's terms (a planar motion: theta = -phi, lam = -(alpha - phi))
        full = build_model(model, RobotParams(**p)).to_full_3d(col)
    except (TypeError, ValueError, KeyError) as exc:
        raise ConfigError(f"{folder}/result.json: {one_line(exc)}") from None
    phi, theta, psi, lam, xi = (full[k] for k in ("phi", "theta", "psi", "lam", "xi"))
    R = _rot(0, phi) @ _rot(1, theta) @ _rot(2, psi)  # R_s = Rx(phi) Ry(theta) Rz(psi)
    if all(n in head for n in QUAT_NAMES):  # the quaternion itself: exact through the Euler singularity
        R = np.stack([quat_matrix_np(data[i, [head.index(n) for n in QUAT_NAMES]]) for i in range(len(data))])
    Rp = R @ _rot(1, lam) @ _rot(0, xi)  # R_p = R_s Ry(lam) Rx(xi); the mass along -z7
    d = -Rp[:, :, 2]
    return Motion(
        col["t"],
        col["x"],
        col["y"],
        R,
        d,
        float(p.get("Rs", 0.5)),
        float(p.get("l", 0.4)),
        str(meta.get("problem", folder.name)),
        str(meta.get("solver", "")),
        model,
    )


def desired_path(problem) -> np.ndarray | None:
    """The desired path (2, 600) of a Problem or problem file, or None without a path."""
    if problem is None:
        return None
    if not hasattr(problem, "path"):
        from .config import load_problem

        problem, _ = load_problem(problem)
    if problem.path is None:
        return None
    return np.vstack(problem.path.path.reference(np.linspace(0.0, 1.0, 600), 1.0))


def _at(m: Motion, tq: np.ndarray) -> dict:
    """The motion at times tq (n,), linearly interpolated (the attitude re-orthonormalised)."""
    xs = np.interp(tq, m.t, m.x)
    ys = np.interp(tq, m.t, m.y)
    R = np.stack([np.stack([np.interp(tq, m.t, m.R[:, i, j]) for j in range(3)], -1) for i in range(3)], -2)
    u, _, vt = np.linalg.svd(R)
    d = np.stack([np.interp(tq, m.t, m.d[:, k]) for k in range(3)], -1)
    return {"x": xs, "y": ys, "R": u @ vt, "d": d / np.linalg.norm(d, axis=1, keepdims=True)}


def _ffmpeg_available(plt) -> bool:
    """Whether matplotlib can write MP4: an ffmpeg on the PATH, else the one the imageio-ffmpeg
    wheel ships (the ``animation`` extra), made matplotlib's ``animation.ffmpeg_path``."""
    from matplotlib import animation

    if animation.writers.is_available("ffmpeg"):
        return True
    try:
        import imageio_ffmpeg
    except ImportError:
        return False
    plt.rcParams["animation.ffmpeg_path"] = imageio_ffmpeg.get_ffmpeg_exe()
    return animation.writers.is_available("ffmpeg")


def animate(
    folder: str | Path,
    out: str | Path | None = None,
    fps: float = 15.0,
    duration: float | None = None,
    dpi: int = 80,
    problem=None,
) -> Path:
    """Write an animation of the result in ``folder`` to ``out`` (.gif or .mp4; default
    FOLDER/animation.gif) with round(duration * fps) frames at ``fps`` frames per second;
    ``duration`` [s of film] defaults to the motion's own length, kept within 2-20 s.
    ``problem`` (a Problem or a problem file) adds its desired path. Returns the file written.
    Raises ValueError (one line) on bad input."""
    m = read_motion(folder)  # the folder and the numbers checked before matplotlib's import (~0.5 s)
    m.desired = desired_path(problem)
    out = Path(out) if out is not None else Path(folder) / "animation.gif"
    fmt = out.suffix.lower()
    if fmt not in (".gif", ".mp4"):
        raise ValueError(f"{out}: the animation is written as .gif or .mp4")
    if not (np.isfinite(fps) and fps > 0):
        raise ValueError(f"fps must be positive, got {fps}")
    T = float(m.t[-1] - m.t[0])
    duration = float(np.clip(T, 2.0, 20.0)) if duration is None else float(duration)
    n = int(round(duration * fps)) if np.isfinite(duration) else 0
    if n < 1:
        raise ValueError(f"duration * fps gives no frame ({duration} s at {fps} fps)")
    if n > MAX_FRAMES:
        raise ValueError(f"duration * fps gives {n} frames ({duration:g} s at {fps:g} fps); at most {MAX_FRAMES}")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib import animation

    if fmt == ".mp4" and not _ffmpeg_available(plt):
        raise ValueError(
            "MP4 needs ffmpeg (pip install 'sphere_opt[animation]', which brings imageio-ffmpeg's, "
            "or one on the PATH); write a .gif instead"
        )
    tq = np.linspace(m.t[0], m.t[-1], n)
    s = _at(m, tq)
    fig, (top, side) = plt.subplots(1, 2, figsize=(10, 4.6), gridspec_kw={"width_ratios": [1.25, 1]})
    artists = _setup(fig, top, side, m)

    def frame(k):
        _draw(artists, m, s, k, tq)
        return []

    anim = animation.FuncAnimation(fig, frame, frames=n, interval=1000.0 / fps, blit=False, repeat=False)
    # matplotlib takes any positive fps; its stubs say int
    writer = animation.PillowWriter(fps=fps) if fmt == ".gif" else animation.FFMpegWriter(fps=fps)  # type: ignore[arg-type]
    fd, name = tempfile.mkstemp(dir=out.parent, prefix=f".{out.stem}.", suffix=fmt)  # unique: two animates at once
    os.close(fd)
    tmp = Path(name)
    try:
        anim.save(tmp, writer=writer, dpi=dpi)
        tmp.replace(out)  # the film complete or absent
    finally:
        tmp.unlink(missing_ok=True)
        plt.close(fig)
    return out


def _setup(fig, top, side, m: Motion) -> dict:
    """Static parts and the artists updated per frame."""
    from matplotlib.patches import Circle as Disc

    pad = 1.5 * m.Rs
    xs = np.concatenate([m.x] + ([m.desired[0]] if m.desired is not None else []))
    ys = np.concatenate([m.y] + ([m.desired[1]] if m.desired is not None else []))
    top.set(
        xlim=(xs.min() - pad, xs.max() + pad),
        ylim=(ys.min() - pad, ys.max() + pad),
        aspect="equal",
        xlabel="x [m]",
        ylabel="y [m]",
        title="top view",
    )
    if m.desired is not None:
        top.plot(*m.desired, color="0.55", ls=(0, (5, 3)), lw=1.0, label="desired path")
    top.plot(m.x, m.y, color="0.85", lw=1.0, label="whole motion")
    a = {"trail": top.plot([], [], color="#1f77b4", lw=1.6, label="path so far")[0]}
    a["shell_top"] = top.add_patch(Disc((0, 0), m.Rs, fc="#dbe9f6", ec="#1f4e79", lw=1.2, alpha=0.9, zorder=3))
    side.set(
        ylim=(-0.3 * m.Rs, 2.6 * m.Rs),
        aspect="equal",
        xlabel="x [m]",
        ylabel="z [m]",
        title="side view (looking along +y)",
    )
    side.axhline(0.0, color="0.3", lw=1.5)
    a["shell_side"] = side.add_patch(Disc((0, m.Rs), m.Rs, fc="#dbe9f6", ec="#1f4e79", lw=1.2, alpha=0.9, zorder=3))
    for view in ("top", "side"):
        ax = top if view == "top" else side
        a[f"gc_{view}"] = ax.plot([], [], color="#1f4e79", lw=1.3, zorder=4)[0]
        a[f"gc_back_{view}"] = ax.plot([], [], color="#1f4e79", lw=0.8, alpha=0.3, zorder=4)[0]
        a[f"mark_{view}"] = ax.plot([], [], "o", color="darkorange", ms=5, zorder=5, mec="k", mew=0.5)[0]
        a[f"arm_{view}"] = ax.plot([], [], color="0.15", lw=2.0, zorder=6)[0]
        a[f"mass_{view}"] = ax.plot([], [], "o", color="firebrick", ms=8, zorder=7, mec="k", mew=0.6)[0]
        for k, colour in enumerate(AXIS_COLOURS):
            a[f"axis{k}_{view}"] = ax.plot([], [], color=colour, lw=1.6, zorder=5)[0]
    a["side_trail"] = side.plot([], [], color="#1f77b4", lw=1.0, alpha=0.6)[0]
    top.legend(loc="upper left", fontsize=7)
    a["clock"] = fig.suptitle("")
    a["side"] = side
    fig.tight_layout()
    return a


_U = np.linspace(0.0, 2 * np.pi, 73)
GREAT_CIRCLE = np.stack([np.cos(_U), np.sin(_U), np.zeros_like(_U)], -1)  # body x-y plane, unit radius
MARKERS = np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])
AXIS_COLOURS = ("#d62728", "#2ca02c", "#1f3fbf")  # body x, y, z


def _split(P: np.ndarray, front: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(front, back) copies of a polyline P (k, 2) with the other side's points set to NaN."""
    F, B = P.copy(), P.copy()
    F[~front], B[front] = np.nan, np.nan
    return F, B


def _draw(a: dict, m: Motion, s: dict, k: int, tq: np.ndarray) -> None:
    x, y, R, d = s["x"][k], s["y"][k], s["R"][k], s["d"][k]
    O = np.array([x, y, m.Rs])
    gc = O + m.Rs * GREAT_CIRCLE @ R.T
    mk = O + m.Rs * MARKERS @ R.T
    mass = O + m.l * d
    j = np.searchsorted(m.t, tq[k], side="right")
    a["trail"].set_data(np.append(m.x[:j], x), np.append(m.y[:j], y))
    a["side_trail"].set_data(np.append(m.x[:j], x), np.full(j + 1, 0.0))
    a["shell_top"].center = (x, y)
    a["shell_side"].center = (x, m.Rs)
    # top view: seen from +z (front: z above the centre); side view: seen from -y (front: y < centre)
    for view, (h, v), front in (("top", (0, 1), gc[:, 2] >= O[2]), ("side", (0, 2), gc[:, 1] <= O[1])):
        F, B = _split(gc[:, [h, v]], front)
        a[f"gc_{view}"].set_data(F[:, 0], F[:, 1])
        a[f"gc_back_{view}"].set_data(B[:, 0], B[:, 1])
        a[f"mark_{view}"].set_data(mk[:, h], mk[:, v])
        a[f"arm_{view}"].set_data([O[h], mass[h]], [O[v], mass[v]])
        a[f"mass_{view}"].set_data([mass[h]], [mass[v]])
        for k in range(3):  # the body axes, centre to shell
            tip = O + m.Rs * R[:, k]
            a[f"axis{k}_{view}"].set_data([O[h], tip[h]], [O[v], tip[v]])
    a["side"].set_xlim(x - 3 * m.Rs, x + 3 * m.Rs)
    a["clock"].set_text(f"{m.name} · {m.solver} · {m.model}    t = {tq[k]:6.2f} s")
