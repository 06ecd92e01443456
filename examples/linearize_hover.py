"""python-control interop: linearise the quadrotor at hover, design an LQR, fly the nonlinear plant.

The linearisation of the plant (docs/model.md#quadrotor-plant) at hover has a closed-form
spectrum: six integrators, the translational drag poles −k_t/m and the rotational drag poles
−k_r/I (docs/tutorial.md, section 6).
"""

import control
import numpy as np

from iicontrol.interop.control import PLANT_STATES, THRUST_INPUTS, hover_equilibrium, plant_system


def main(duration: float = 5.0):
    """Return the hover spectrum, the LQR gain and the nonlinear closed-loop response."""
    plant = plant_system()
    x_eq, u_eq = hover_equilibrium(position=(0.0, 0.0, 1.0))
    lin = control.linearize(plant, x_eq, u_eq)
    spectrum = np.sort(np.linalg.eigvals(lin.A).real)
    K, _, _ = control.lqr(lin, np.diag([10.0] * 3 + [1.0] * 9), np.diag([1.0, 100.0, 100.0, 100.0]))

    def law(t, x, u, params):  # static state feedback u = u* − K (x − x*)
        return u_eq - K @ (u - x_eq)

    lqr = control.NonlinearIOSystem(None, law, inputs=PLANT_STATES, outputs=THRUST_INPUTS, name="lqr")
    loop = control.interconnect([plant, lqr], inplist=[], outlist=list(PLANT_STATES))
    x0 = x_eq + np.array([0.5, -0.3, 0.2, 0, 0, 0, 0.1, -0.1, 0.3, 0, 0, 0])
    times = np.linspace(0.0, duration, 501)
    resp = control.input_output_response(loop, times, 0.0, x0, solve_ivp_kwargs={"rtol": 1e-8})
    return spectrum, K, resp


if __name__ == "__main__":
    spectrum, K, resp = main()
    print("hover spectrum:", np.array2string(spectrum, precision=4))
    error = resp.outputs[:, -1] - hover_equilibrium(position=(0.0, 0.0, 1.0))[0]
    print("state error after 5 s:", np.array2string(error, precision=2))
