"""Cross-check of results against an independent physics engine, MuJoCo (``sphere_opt[mujoco]``).

* :mod:`.mjmodel`: the robot as a MuJoCo model, built in code from RobotParams; its settings.
* :mod:`.replay`: a result's torques replayed open loop in MuJoCo.
* :mod:`.folder`: the pieces of a result folder the cross-check reads.
* :mod:`.check`: the comparison with the result's CVODES replay (path, lam, xi, energy).
* :mod:`.figures`: overlay figures, and the contact-force figure of every result.
* :mod:`.command`: the ``crosscheck`` command.

MuJoCo is imported only when a MuJoCo model is built.
"""
