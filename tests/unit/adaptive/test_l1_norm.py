"""L1-norm design tools: F16 closed form against impulse responses, (8.29), docs/model.md, Quadrotor condition."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
import scipy.signal as sg
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from iicontrol.adaptive.l1_norm import filter_l1_norm, first_order_l1_norm, l1_norm_numeric
from iicontrol.drilling.l1_condition import THESIS_835_VALUE, drilling_l1_condition
from iicontrol.errors import ConfigError
from iicontrol.quadrotor.l1_condition import quadrotor_l1_condition, quadrotor_lipschitz


@pytest.mark.parametrize(("a", "c", "value"), [(20, 145, 0.010046), (20, 290, 0.0057), (20, 155, 0.0095)])
def test_f16_values(a, c, value):
    assert first_order_l1_norm(a, c) == pytest.approx(value, abs=5e-5 if value < 0.01 else 1e-6)


@pytest.mark.parametrize(("a", "c"), [(20.0, 145.0), (2.0, 20.0), (2.0, 356.0), (5.0, 5.0), (3.0, 1.0)])
def test_f16_closed_form_against_numerical_impulse_response(a, c):
    num, den = [-1.0, 0.0], np.polymul([1.0, a], [1.0, c])
    closed = first_order_l1_norm(a, c)
    assert l1_norm_numeric((num, den)) == pytest.approx(closed, rel=1e-10)
    # independent quadrature of |g|, split at the zero crossing t*
    g = (lambda t: t * math.exp(-a * t) * -a + math.exp(-a * t)) if a == c else (
        lambda t: (c * math.exp(-c * t) - a * math.exp(-a * t)) / (c - a)
    )
    t_star = 1.0 / a if a == c else math.log(c / a) / (c - a)
    total = quad(lambda t: abs(g(t)), 0, t_star)[0] + quad(lambda t: abs(g(t)), t_star, np.inf)[0]
    assert total == pytest.approx(closed, rel=1e-9)


def test_transfer_function_inputs_agree():
    a, c = 2.0, 20.0
    closed = first_order_l1_norm(a, c)
    assert filter_l1_norm(a, ([c], [1.0, c])) == pytest.approx(closed, rel=1e-10)
    assert filter_l1_norm(a, control.tf([c], [1.0, c])) == pytest.approx(closed, rel=1e-10)
    assert filter_l1_norm(a, sg.lti([c], [1.0, c])) == pytest.approx(closed, rel=1e-10)
    assert l1_norm_numeric(control.tf([-1.0, 0.0], [1.0, a + c, a * c])) == pytest.approx(closed, rel=1e-10)


def test_second_order_filter_against_quadrature():
    a, w = 2.0, 30.0
    C = ([w * w], [1.0, 2 * w, w * w])  # (w/(s+w))^2
    num, den = np.polysub(C[0], C[1]), np.polymul([1.0, a], C[1])
    _, _, cs, _ = sg.tf2ss(num, den)
    t = np.linspace(0, 20, 400001)
    _, g = sg.impulse((num, den), T=t)
    kinks = t[np.nonzero(np.diff(np.sign(g)))[0]]
    ref = quad(lambda tt: abs(np.interp(tt, t, g)), 0, 20, limit=2000, points=kinks)[0]
    assert filter_l1_norm(a, C) == pytest.approx(ref, rel=1e-5)
    assert cs.shape[1] == 3


def test_feedthrough_counts_as_an_impulse():
    # G = (s + 2)/(s + 1) = 1 + 1/(s + 1): ‖G‖ = 1 + 1
    assert l1_norm_numeric(([1.0, 2.0], [1.0, 1.0])) == pytest.approx(2.0, rel=1e-6)


@pytest.mark.parametrize(
    ("call", "pattern"),
    [
        (lambda: first_order_l1_norm(0.0, 10.0), r"a: must be a finite number > 0"),
        (lambda: first_order_l1_norm(2.0, -1.0), r"c: must be a finite number > 0"),
        (lambda: drilling_l1_condition(k=0.0), r"k: must be a finite number > 0"),
        (lambda: drilling_l1_condition(a_m=-2.0), r"a_m: must be a finite number > 0"),
        (lambda: quadrotor_l1_condition(k=-2.0), r"k: must be a finite number > 0"),
        (lambda: quadrotor_l1_condition(a=0.0), r"a: must be a finite number > 0"),
        (lambda: quadrotor_l1_condition(rho=0.0), r"rho: must be a finite number > 0"),
        (lambda: l1_norm_numeric(([1.0], [1.0, -1.0])), r"not asymptotically stable"),
        (lambda: l1_norm_numeric(([1.0, 0, 0], [1.0, 1.0])), r"must be proper"),
        (lambda: filter_l1_norm(2.0, ([2.0], [1.0, 1.0])), r"C\(0\) must be 1"),
        (lambda: drilling_l1_condition(omega_range=[2.0, 1.0]), r"omega_range: need 0 < omega_l <= omega_u"),
        (lambda: drilling_l1_condition(cf_formula="exact"), r"plant.cf_formula: unknown reading 'exact'"),
    ],
)
def test_bad_input_is_a_config_error(call, pattern):
    with pytest.raises(ConfigError, match=pattern):
        call()


def test_drilling_condition_as_documented_binds_it():
    cond = drilling_l1_condition()
    assert cond["omega_range"] == pytest.approx([1.0, 17.8])
    assert cond["omega_at_max"] == pytest.approx(1.0)  # the norm falls with the bandwidth omega k
    assert cond["norm_max"] == pytest.approx(first_order_l1_norm(2.0, 20.0))
    from iicontrol.drilling.model import l1_parameters

    # θmax,i: the largest |θ_i| of (8.20) over the box K_anis ∈ [1, 10], WOB ∈ [5e4, 8.9e4] N, on a grid that
    # holds the corners (where the maxima are)
    box = [l1_parameters(k, w, 2.0)[:3] for k in np.linspace(1.0, 10.0, 91) for w in np.linspace(5e4, 8.9e4, 40)]
    assert cond["theta_max"] == pytest.approx(np.abs(box).max(axis=0), rel=1e-12)
    assert sum(cond["theta_max"]) == pytest.approx(4.13, abs=5e-3)  # docs/model.md, Drilling condition
    assert cond["product"] == pytest.approx(0.319, abs=5e-4)  # docs/model.md, Drilling condition
    assert cond["satisfied"] is True
    # the thesis's 9.0181e-17 (8.35) would need a filter bandwidth of about 1e17 rad/m
    assert cond["thesis_value"] == THESIS_835_VALUE
    assert cond["filter_bandwidth_for_thesis_value"] > 1e16
    assert cond["product"] / THESIS_835_VALUE > 1e15


def test_literal_reading_fails_the_condition():
    cond = drilling_l1_condition(cf_formula="literal")
    assert cond["singular"] is True and math.isinf(cond["product"]) and cond["satisfied"] is False
    # away from the pole (K_anis in [2, 10]) it is finite but far above 1
    cond2 = drilling_l1_condition(cf_formula="literal", K_anis_range=(2.0, 10.0))
    assert cond2["singular"] is False and cond2["product"] > 1.0


def test_explicit_theta_max_and_omega_range():
    cond = drilling_l1_condition(theta_max=[1.0, 1.0, 1.0], omega_range=[2.0, 3.0])
    assert cond["product"] == pytest.approx(3.0 * first_order_l1_norm(2.0, 40.0))


def test_quadrotor_condition_numbers():
    cond = quadrotor_l1_condition()
    # docs/model.md, Quadrotor condition (F16 closed form, a = 20, c = 290 roll/pitch, 155 yaw)
    assert cond["norms"]["p"] == pytest.approx(0.00566, abs=5e-6)
    assert cond["norms"]["r"] == pytest.approx(0.00952, abs=5e-6)
    ix, iz = 0.0069, 0.0129
    row_p = abs(20 - 0.105 / ix) + 2 * abs(ix - iz) / ix * 3.0 + 3.36e-5 * 400 / ix
    assert cond["L"] == pytest.approx(row_p)
    assert cond["product"] == pytest.approx(cond["norm"] * cond["L"])
    assert cond["satisfied"] is True


def _f(nu, Omega, a=20.0, inertia=(0.0069, 0.0069, 0.0129), k_r=0.105, I_R=3.36e-5):
    I = np.array(inertia)
    gyro = -I_R * np.cross(nu, [0.0, 0.0, 1.0]) * Omega
    return (-np.cross(nu, I * nu) + gyro - k_r * nu) / I + a * nu


@settings(max_examples=300, deadline=None)
@given(
    x=st.lists(st.floats(-3, 3), min_size=3, max_size=3),
    y=st.lists(st.floats(-3, 3), min_size=3, max_size=3),
    Omega=st.floats(-400, 400),
)
def test_quadrotor_lipschitz_bound_holds(x, y, Omega):
    L = quadrotor_lipschitz(rho=3.0, Omega_max=400.0)["L"]
    x, y = np.array(x), np.array(y)
    lhs = np.max(np.abs(_f(x, Omega) - _f(y, Omega)))
    assert lhs <= L * np.max(np.abs(x - y)) + 1e-9
