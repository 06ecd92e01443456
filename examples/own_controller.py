"""Your own attitude controller against the documented interface (docs/tutorial.md, section 5).

An Euler-angle PID by computed torque on the corrected model (4.5), (4.14): with e = η2 − η2d it
imposes  ë + k_d ė + k_p e + k_i ∫e dt = 0  exactly (default gains: triple pole at −10 rad/s).
The integral ∫e dt is the controller's state: ``derivative`` returns its rate, ``output`` τ.
"""

import numpy as np

from iicontrol.api import make_config, simulate
from iicontrol.quadrotor import model
from iicontrol.quadrotor.params import QuadrotorParams
from iicontrol.quadrotor.python_loop import simulate_python


class EulerPID:
    """τ = I_M ν̇2,des + ν2 × I_M ν2 + I_R (ν2 × e3) Ω + k_r ν2, with ν̇2,des from the PID target."""

    state_names = ("int_e_phi", "int_e_theta", "int_e_psi")

    def __init__(self, kp=300.0, kd=30.0, ki=1000.0, params=None):
        self.kp, self.kd, self.ki = kp, kd, ki
        self.p = params or QuadrotorParams()  # the parameters the controller assumes

    def initial_state(self, x0):
        """∫e dt = 0 at t = 0."""
        return np.zeros(3)

    def derivative(self, t, xc, y, ref):
        """d/dt ∫e dt = e."""
        return np.subtract(y.eta, ref.eta_d)

    def output(self, t, xc, y, ref):
        """Body torque τ, N·m (ν̇2,des = J2⁻¹(a_des − J̇2 ν2), as in docs/model.md#euler-coordinate-ii-law)."""
        p, (phi, theta, _), nu = self.p, y.eta, np.asarray(y.nu)
        eta_dot = np.array(model.euler_rates(phi, theta, *nu))  # η̇2 = J2(η2) ν2
        e, e_dot = np.subtract(y.eta, ref.eta_d), eta_dot - ref.rate
        a_des = np.asarray(ref.acceleration) - self.kd * e_dot - self.kp * e - self.ki * xc
        jdot_nu = model.euler_rate_matrix_dot_times(phi, theta, eta_dot[0], eta_dot[1], *nu)
        nu_dot = model.body_rates_from_euler_rates(phi, theta, *(a_des - np.asarray(jdot_nu)))
        comp = model.torque_compensation(*nu, y.Omega, p.I_x, p.I_y, p.I_z, p.I_R, p.k_r)
        return np.array([p.I_x, p.I_y, p.I_z]) * nu_dot + comp


if __name__ == "__main__":
    cfg = make_config("ch5-nominal", "ii", sim__duration=3.0)
    for name, res in (("EulerPID", simulate_python(cfg, EulerPID())), ("ii", simulate(cfg))):
        pos, att = res.metrics["pos_err_rms"], res.metrics["att_err_rms"]
        print(f"{name:9s} {res.status}: pos_err_rms = {pos:.4e} m, att_err_rms = {att:.4e} rad")
