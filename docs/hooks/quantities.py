"""Units and meanings of the models' report quantities and of result.json's metrics, for the
generated reference pages (the models carry units for their states and controls only).
tests/test_docs.py checks that every report quantity of every registered model, and every
metric a solve reports, is listed here."""

REPORT = {
    "t": ("s", "time"),
    "x": ("m", "shell centre's ground position, world x (planar: along the line)"),
    "y": ("m", "shell centre's ground position, world y (planar: 0)"),
    "phi": (
        "rad",
        "full model: shell attitude, X-Y-Z Euler angle about x (unwrapped); planar: the shell's "
        "rolling angle, x = -Rs phi",
    ),
    "theta": ("rad", "shell attitude, X-Y-Z Euler angle about y (planar: 0)"),
    "psi": ("rad", "shell attitude, X-Y-Z Euler angle about z, unwrapped (planar: 0)"),
    "lam": ("rad", "motor 1 joint angle (planar: alpha - phi)"),
    "xi": ("rad", "motor 2 joint angle (planar: 0)"),
    "lam_dot": ("rad/s", "motor 1 joint rate"),
    "xi_dot": ("rad/s", "motor 2 joint rate"),
    "tau1": ("N m", "motor 1 torque (planar: M)"),
    "tau2": ("N m", "motor 2 torque (planar: 0)"),
    "power1": ("W", "motor 1 mechanical power tau1 lam_dot (planar: M (alpha_dot - phi_dot))"),
    "power2": ("W", "motor 2 mechanical power tau2 xi_dot"),
    "wx": ("rad/s", "shell angular velocity, world x"),
    "wy": ("rad/s", "shell angular velocity, world y"),
    "wz": ("rad/s", "shell angular velocity, world z"),
    "vx": ("m/s", "shell centre velocity, world x"),
    "vy": ("m/s", "shell centre velocity, world y"),
    "v": ("m/s", "shell centre speed (planar: signed, along the line)"),
    "energy": ("J", "total mechanical energy (potential zero at the shell centre)"),
    "quat_norm": ("-", "norm of the integrated attitude quaternion (1 up to integration error)"),
    "pend_dx": ("m", "pendulum mass offset from below the shell centre, world x"),
    "pend_dy": ("m", "pendulum mass offset from below the shell centre, world y"),
    "pend_wx": ("rad/s", "pendulum angular velocity, world x"),
    "pend_wy": ("rad/s", "pendulum angular velocity, world y"),
    "pend_wz": ("rad/s", "pendulum angular velocity, world z"),
    "alpha": ("rad", "pendulum angle from the vertical, counter-clockwise seen with x right, z up"),
    "alpha_dot": ("rad/s", "pendulum rate"),
    "a_shell": ("m/s^2", "shell centre acceleration along the line"),
    "contact_N": ("N", "normal force the ground supplies"),
    "contact_Fx": ("N", "tangential (friction) force the ground supplies, world x"),
    "contact_Fy": ("N", "tangential (friction) force the ground supplies, world y"),
    "qw": ("-", "the shell's unit attitude quaternion (w, x, y, z), body to world: w"),
    "qx": ("-", "the shell's unit attitude quaternion: x"),
    "qy": ("-", "the shell's unit attitude quaternion: y"),
    "qz": ("-", "the shell's unit attitude quaternion: z"),
}

METRICS = {
    "final_time": ("s", "the horizon T (a decision for a free horizon)"),
    "final_position": ("m", "(x, y) of the shell centre at T"),
    "distance": ("m", "length of the centre's ground path"),
    "position_error": ("m", "distance of the centre at T from the terminal x, y"),
    "final_attitude": ("-", "the shell's unit attitude quaternion (w, x, y, z) at T"),
    "attitude_error": ("rad", "geodesic angle from the shell's attitude at T to the terminal one"),
    "peak_power1": ("W", "max over t of |power1|"),
    "peak_power2": ("W", "max over t of |power2|"),
    "peak_power_sum": ("W", "max over t of |power1| + |power2|"),
    "peak_power": ("W", "the peak_power objective term (peak_power_mode: each or sum)"),
    "effort": ("N^2 m^2 s", "int (tau1^2 + tau2^2) dt"),
    "energy": ("J", "int (|P1| + |P2|) dt, braking not recovered"),
    "path_error": ("m", "the path_error objective term: max or RMS of the path error (path_measure)"),
    "max_path_error": (
        "m",
        "largest path error over [0, T]: radial distance (error: radial) or distance to the "
        "timed reference point (error: reference)",
    ),
    "max_path_error_pct": (
        "%",
        "max_path_error in % of the path's length scale: a circle's radius, a "
        "figure-eight's half-width a, a polyline's or spline's length",
    ),
    "rms_path_error": ("m", "RMS over time of the path error"),
    "swept_angle": ("rad", "polar angle swept about a circle's centre (sweep: true)"),
    "join_time": (
        "s",
        "first time after which the path error stays within the tolerance (0.05 m without "
        "path.tolerance) to the end; null: never",
    ),
    "max_path_error_after_join": ("m", "largest path error after join_time; null: never joined"),
    "normal_force_min": ("N", "least normal contact force"),
    "normal_force_max": ("N", "largest normal contact force"),
    "tangential_force_max": ("N", "largest tangential contact force |F_t|"),
    "friction_required": ("-", "mu_req = max |F_t| / N: the least ground friction coefficient the motion needs"),
    "boundary_error": ("each condition's unit", "largest boundary-condition violation"),
    "constraint_violation": ("normalised", "largest normalised constraint violation (0: feasible)"),
    "worst_constraint": ("—", "name of the most violated constraint, or none"),
    "objective": ("the objective's unit", "the weighted objective, sum of weight x term"),
    "energy_work_residual": ("J", "max |E - E0 - W| over the motion, energy balance check of the integration"),
}
