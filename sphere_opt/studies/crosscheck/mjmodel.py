"""The robot as a MuJoCo model, built in code from :class:`~sphere_opt.core.params.RobotParams`.

Bodies (``mujoco.MjSpec``, nothing read from a file):

* ``shell``: a free joint; mass Ms, isotropic inertia Is about its centre; one sphere geom, the
  only one that collides, against the ground plane z = 0.
* ``link``: child of the shell at its centre; a hinge ``lam`` about the shell's y axis; mass
  ``link_mass`` (MuJoCo rejects massless bodies).
* ``pendulum``: child of the link at the centre; a hinge ``xi`` about the link's x axis; the
  point mass Mp at (0, 0, -l) in its own frame, with the tiny isotropic inertia
  ``pendulum_inertia``.
* Motors ``tau1`` on ``lam`` and ``tau2`` on ``xi``: direct torque (gear 1, no limits), so +tau
  acts on the child and -tau on the parent, as in :mod:`sphere_opt.models.full_3d`.

Joint angles and the free joint's quaternion are those of the Kane model: R_link = R_s Ry(lam),
R_p = R_link Rx(xi). MuJoCo's free-joint angular velocity is in shell axes (the Kane model's is
in world axes): :mod:`.replay` converts.

Contact: condim 3 (sliding friction, no torsional or rolling friction, as the Kane model's
point contact), friction ``mu`` on both geoms. The settings that matter for agreement are
measured by ``benchmarks/crosscheck.py`` (see the README); the defaults are its choice.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ...core.params import RobotParams


@dataclass(frozen=True)
class MujocoSettings:
    """Simulation settings.

    Attributes:
        integrator: ``RK4``, ``EULER``, ``IMPLICIT`` or ``IMPLICITFAST`` (MuJoCo's mjtIntegrator).
        timestep: step [s].
        cone: ``elliptic`` or ``pyramidal`` friction cone.
        noslip_iterations: MuJoCo's post-solve no-slip iterations (0: none).
        solref: contact (timeconst [s], dampratio); a timeconst below 2 timesteps is raised to
            it by MuJoCo.
        solimp: contact impedance (dmin, dmax, width [m], midpoint, power).
        radius_correction: set the sphere geom's radius so that the contact point lies Rs from
            the centre at the static penetration (measured by settling the robot at rest).
        mu: friction coefficient of the ground contact.
        pendulum_inertia: isotropic inertia of the point mass about itself [kg m^2].
        link_mass: mass of the massless link [kg] (its inertia: link_mass * 1e-3 m^2).
        solver_iterations, solver_tolerance: main constraint solver (Newton).
    """

    integrator: str = "RK4"
    timestep: float = 0.001
    cone: str = "elliptic"
    noslip_iterations: int = 20
    solref: tuple[float, float] = (0.002, 1.0)
    solimp: tuple[float, float, float, float, float] = (0.99, 0.999, 0.0001, 0.5, 2.0)
    radius_correction: bool = True
    mu: float = 1.0
    pendulum_inertia: float = 1e-9
    link_mass: float = 1e-7
    solver_iterations: int = 100
    solver_tolerance: float = 1e-12

    def with_changes(self, **changes) -> MujocoSettings:
        return replace(self, **changes)


def _spec(p: RobotParams, s: MujocoSettings, radius: float):
    import mujoco

    spec = mujoco.MjSpec()
    spec.modelname = "sphere_robot"
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    o = spec.option
    o.timestep = s.timestep
    o.gravity = [0.0, 0.0, -p.g]
    o.integrator = getattr(mujoco.mjtIntegrator, f"mjINT_{s.integrator.upper()}")
    o.cone = getattr(mujoco.mjtCone, f"mjCONE_{s.cone.upper()}")
    o.noslip_iterations = s.noslip_iterations
    o.noslip_tolerance = 1e-12
    o.iterations = s.solver_iterations
    o.tolerance = s.solver_tolerance
    o.enableflags |= int(mujoco.mjtEnableBit.mjENBL_ENERGY)
    contact = dict(condim=3, friction=[s.mu, 0.0, 0.0], solref=list(s.solref), solimp=list(s.solimp), margin=0.0)
    spec.worldbody.add_geom(name="ground", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 1], **contact)
    shell = spec.worldbody.add_body(
        name="shell", pos=[0, 0, 0], ipos=[0, 0, 0], mass=p.Ms, inertia=[p.Is] * 3, explicitinertial=True
    )
    shell.add_freejoint(name="free")
    shell.add_geom(name="shell", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[radius, 0, 0], **contact)
    link = shell.add_body(
        name="link", ipos=[0, 0, 0], mass=s.link_mass, inertia=[s.link_mass * 1e-3] * 3, explicitinertial=True
    )
    link.add_joint(name="lam", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 1, 0])
    pend = link.add_body(
        name="pendulum", mass=p.Mp, ipos=[0, 0, -p.l], inertia=[s.pendulum_inertia] * 3, explicitinertial=True
    )
    pend.add_joint(name="xi", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[1, 0, 0])
    for name in ("lam", "xi"):
        spec.add_actuator(
            name=f"tau{1 if name == 'lam' else 2}",
            target=name,
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
            gear=[1, 0, 0, 0, 0, 0],
        )
    return spec


def static_penetration(p: RobotParams, s: MujocoSettings, radius: float) -> float:
    """Penetration [m] of the sphere into the ground with the robot at rest, after settling."""
    import mujoco

    model = _spec(p, s, radius).compile()
    data = mujoco.MjData(model)
    data.qpos[2] = radius  # touching, then let it sink to rest
    for _ in range(max(200, int(round(0.5 / s.timestep)))):
        mujoco.mj_step(model, data)
    mujoco.mj_forward(model, data)
    return float(-data.contact[0].dist) if data.ncon else 0.0


def build_model(p: RobotParams, s: MujocoSettings | None = None):
    """(mujoco.MjModel, info) of the robot. ``info['radius']`` is the sphere geom's radius [m];
    with ``radius_correction`` it is Rs + pen/2 (the contact point sits mid-penetration, so the
    rolling radius is Rs) and ``info['penetration']`` is the static penetration [m]."""
    s = s or MujocoSettings()
    radius, pen = p.Rs, 0.0
    if s.radius_correction:
        for _ in range(2):  # the penetration barely depends on the radius: two passes settle it
            pen = static_penetration(p, s, radius)
            radius = p.Rs + pen / 2
    model = _spec(p, s, radius).compile()
    return model, {"radius": radius, "penetration": pen, "centre_height": radius - pen}


def joint_addresses(model) -> dict[str, tuple[int, int]]:
    """(qpos address, qvel address) of the free joint and the two hinges."""
    import mujoco

    out = {}
    for name in ("free", "lam", "xi"):
        j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        out[name] = (int(model.jnt_qposadr[j]), int(model.jnt_dofadr[j]))
    return out


def mujoco_quat_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrix (3, 3) of the quaternion q (w, x, y, z), normalised first, by MuJoCo's own
    ``mju_quat2Mat``: the states set into and read out of MuJoCo follow the engine's arithmetic
    (it differs from :func:`sphere_opt.models.rotations.quat_matrix_np` by up to 1 ulp, so
    using that one would move the cross-check's numbers in their last digits)."""
    import mujoco

    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, np.asarray(q, dtype=float) / np.linalg.norm(q))
    return R.reshape(3, 3)
