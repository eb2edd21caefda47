"""Closed-loop execution of a plan: tracking controllers, model mismatch, MuJoCo as the plant.

* :mod:`.plan`: the plan read from a result folder (reference states, feedforward torque law).
* :mod:`.errors`: the minimal error coordinates of the full model's state (12, the attitude as a
  world-axes rotation vector) and their CasADi retraction.
* :mod:`.tvlqr`, :mod:`.nmpc`: the controllers (:mod:`.controllers`: the registry, open loop).
* :mod:`.plants`: CVODES with mismatched parameters, MuJoCo with friction and slip.
* :mod:`.run`: the closed loop, its metrics and the ``track/`` folder (:mod:`.figures`).
"""
