"""Named slices of the compiled closed-loop vectors: joint state, parameters, log columns.

The quadrotor closed loop is one joint state advanced by one integrator
(DESIGN principle 2). Its blocks, parameter vector and logged columns are laid
out here once; every other module refers to these names instead of raw indices.
"""

from __future__ import annotations

from .params import PLANT_PARAM_NAMES

# --------------------------------------------------------------------------- joint state
#: Plant block: position (3), velocity (3), attitude (Euler 3 or quaternion 4), body rates (3).
POS = 0
VEL = 3
ATT = 6  # Euler (phi, theta, psi) in 6:9, or quaternion (w, x, y, z) in 6:10
RATE = 10
PLANT_SIZE = 13
#: Tracking differentiator (5.31): X1 (3), X2 (3).
TD = 13
TD_SIZE = 6
#: Inner-loop controller states (at most 12: the L1 controller's x_hat, theta_hat, sigma_hat, u_ad).
CTRL = 19
CTRL_SIZE = 12
#: Observer states (I&I: xi (3); Luenberger: x_hat1, x_hat2 (6)).
OBS = 31
OBS_SIZE = 6
STATE_SIZE = 37

# --------------------------------------------------------------------------- parameters
N_PLANT = len(PLANT_PARAM_NAMES)

_GAIN_FIELDS: tuple[tuple[str, int], ...] = (
    ("plant_true", N_PLANT),  # plant parameters the vehicle really has (before time variation)
    ("plant_nom", N_PLANT),  # parameters the controllers and observers assume
    ("kp", 3),
    ("kd", 3),
    ("mu", 3),
    ("gamma", 3),
    ("Lambda", 3),
    ("Gamma1", 3),
    ("Gamma2", 3),
    ("T", 3),
    ("K_B", 3),
    ("K_F", 3),
    ("Gamma_eta", 3),
    ("adapt_gamma_kr", 3),
    ("adapt_gamma_d", 3),
    ("l1_a", 3),
    ("l1_K_eta", 3),
    ("l1_Gamma", 1),
    ("l1_k", 1),
    ("l1_theta_max", 1),
    ("l1_sigma_max", 1),
    ("l1_eps", 1),
    ("obs_lambda", 3),
    ("obs_l1", 3),
    ("obs_l2", 3),
    ("obs_k_t", 1),
    ("sensor_sigma_pos", 1),
    ("sensor_sigma_att", 1),
    ("sensor_sigma_rate", 1),
    ("sensor_rate", 1),
    ("ref_radius", 1),
    ("ref_omega", 1),
    ("ref_climb", 1),
    ("ref_yaw", 1),
    ("ref_center", 3),
    ("ref_setpoint", 3),
    ("att_ref_offset", 3),
    ("att_ref_amplitude", 3),
    ("att_ref_frequency", 3),
    ("att_ref_phase", 3),
    ("att_ref_thrust", 1),
    ("unc_amplitude", N_PLANT),
    ("unc_frequency", N_PLANT),
    ("unc_phase", N_PLANT),
    ("unc_relative", N_PLANT),
    ("unc_interval", N_PLANT),
    ("unc_tau", N_PLANT),
    ("dist_bound", 3),
    ("dist_hold", 1),
    ("dist_offset", 3),
    ("omega_sign", 1),
    ("omega_iterations", 1),
    ("omega_tolerance", 1),
    ("limit_theta", 1),
    ("limit_pos_err", 1),
    ("limit_rotor_force", 1),
    ("duration", 1),
)


def _offsets(fields: tuple[tuple[str, int], ...]) -> tuple[dict[str, slice], int]:
    out: dict[str, slice] = {}
    i = 0
    for name, size in fields:
        out[name] = slice(i, i + size)
        i += size
    return out, i


PARAM_SLICES, PARAM_SIZE = _offsets(_GAIN_FIELDS)
#: Start index of each parameter field (for compiled code).
P = {name: s.start for name, s in PARAM_SLICES.items()}

# --------------------------------------------------------------------------- integer options
_OPTION_FIELDS = (
    "controller",
    "observer",
    "reference",
    "attitude_reference",
    "attitude_model",
    "disturbance",
    "seed",
    "unc_kind_0",
)
OPT_CONTROLLER = 0
OPT_OBSERVER = 1
OPT_REFERENCE = 2
OPT_ATT_REF = 3
OPT_ATT_MODEL = 4
OPT_DISTURBANCE = 5
OPT_SEED = 6
OPT_UNC_KIND = 7  # N_PLANT entries follow
OPT_TARGET = OPT_UNC_KIND + N_PLANT  # ii-adaptive target: 0 = 3.5A desired acceleration, 1 = rate target
OPT_SIZE = OPT_TARGET + 1

CONTROLLERS = {"ideal": 0, "ii": 1, "ii-literal": 2, "backstepping": 3, "ii-adaptive": 4, "l1-adaptive": 5}
OBSERVERS = {"none": 0, "ii": 1, "luenberger": 2}
REFERENCES = {"helix": 0, "setpoint": 1}
ATTITUDE_REFERENCES = {"differentiator": 0, "analytic": 1}
ATTITUDE_MODELS = {"euler": 0, "quaternion": 1}
DISTURBANCES = {"none": 0, "uniform": 1, "constant": 2}
UNCERTAINTY_KINDS = {"none": 0, "sine": 1, "gauss": 2, "offset": 3}

# --------------------------------------------------------------------------- logged columns
BASE_COLUMNS: tuple[str, ...] = (
    "t",
    "x", "y", "z", "vx", "vy", "vz", "phi", "theta", "psi", "p", "q", "r",
    "x_ref", "y_ref", "z_ref", "vx_ref", "vy_ref", "vz_ref", "phi_ref", "theta_ref", "psi_ref",
    "thrust", "tau_p", "tau_q", "tau_r",
    "omega1", "omega2", "omega3", "omega4", "f1", "f2", "f3", "f4", "Omega",
    "X1_phi", "X1_theta", "X1_psi", "X2_phi", "X2_theta", "X2_psi",
    "x_hat", "y_hat", "z_hat", "vx_hat", "vy_hat", "vz_hat",
    "x_meas", "y_meas", "z_meas",
    "d_p", "d_q", "d_r",
)  # fmt: skip
N_CTRL_LOG = 12
CTRL_LOG_COLUMNS = tuple(f"ctrl{i}" for i in range(N_CTRL_LOG))
TRUE_COLUMNS = tuple(f"{name}_true" for name in PLANT_PARAM_NAMES)
COLUMNS: tuple[str, ...] = BASE_COLUMNS + CTRL_LOG_COLUMNS + TRUE_COLUMNS + ("u3_prime", "clipped")
C = {name: i for i, name in enumerate(COLUMNS)}
LOG_SIZE = len(COLUMNS)
L_CTRL = C["ctrl0"]
L_TRUE = C[TRUE_COLUMNS[0]]

#: Names of the controller log slots, per controller (unlisted slots are dropped).
CONTROLLER_LOG_NAMES: dict[str, tuple[str, ...]] = {
    "ii": ("z_phi", "z_theta", "z_psi"),
    "ii-literal": ("x1_phi", "x1_theta", "x1_psi", "x1d_phi", "x1d_theta", "x1d_psi"),
    "backstepping": ("nu2d_p", "nu2d_q", "nu2d_r", "eps_phi", "eps_theta", "eps_psi"),
    "ii-adaptive": (
        "theta_kr_p_hat", "theta_kr_q_hat", "theta_kr_r_hat", "theta_d_p_hat", "theta_d_q_hat", "theta_d_r_hat",
        "k_r_p_hat", "k_r_q_hat", "k_r_r_hat", "d_p_hat", "d_q_hat", "d_r_hat",
    ),
    "l1-adaptive": (
        "pred_err_p", "pred_err_q", "pred_err_r", "theta_p_hat", "theta_q_hat", "theta_r_hat",
        "sigma_p_hat", "sigma_q_hat", "sigma_r_hat", "rate_ref_p", "rate_ref_q", "rate_ref_r",
    ),
    "ideal": (),
}  # fmt: skip

# --------------------------------------------------------------------------- in-loop metrics
_METRIC_FIELDS = (
    "pos_err_sq_int",
    "pos_err_sq_int_after_10",
    "pos_err_max_20_30",
    "att_err_sq_int",
    "effort_tau",
    "effort_thrust",
    "tv_tau",
    "rotor_force_min",
    "rotor_force_max",
    "clipped_steps",
    "vel_n",
    "vel_mean_x", "vel_mean_y", "vel_mean_z",
    "vel_m2_x", "vel_m2_y", "vel_m2_z",
    "pos_err_max_last_10",
    "att_err_max_last_10",
    "pos_err_max",
    "t_end",
    "status",
    "diverged_at",
    "steps",
    "rows",
    "att_err_max",
)  # fmt: skip
M = {name: i for i, name in enumerate(_METRIC_FIELDS)}
METRIC_SIZE = len(_METRIC_FIELDS)

STATUS_REASONS = {
    0: None,
    1: "non-finite state",
    2: "pitch |theta| >= limit (Euler singularity)",
    3: "position error exceeds limit",
    4: "rotor force exceeds limit",
    5: "commanded U'3 <= 0 (thrust direction cannot be extracted, (5.41))",
}

# Integer constants for compiled code (numba cannot read dicts): P_<field>, C_<column>, M_<metric>.
for _name, _slice in PARAM_SLICES.items():
    globals()[f"P_{_name}"] = _slice.start
for _name, _i in C.items():
    globals()[f"C_{_name}"] = _i
for _name, _i in M.items():
    globals()[f"M_{_name}"] = _i
del _name, _slice, _i
