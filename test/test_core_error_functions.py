"""Region error eq17, saturation eq19, potentials eq11 / eq9ab, k_p ramp (Section 4)."""

import numpy as np

from dlc_ros.core.error_functions import (kp_ramp, region_error, region_error_derivative,
                                          region_potential, saturation, tracking_potential)

B, A = 0.001, 0.001


def test_region_error_zero_inside_and_gradient_of_potential():
    # P as written in eq11 has gradient xi / b^2 (the paper says xi; the factor is constant).
    rng = np.random.default_rng(0)
    for N in (2, 3):
        dx = rng.uniform(-0.01, 0.01, (50, 3))
        inside = np.abs(dx) < B
        assert np.all(region_error(dx, B, N)[inside] == 0.0)
        h = 1e-9
        for i in range(3):
            step = np.zeros(3)
            step[i] = h
            fd = (region_potential(dx + step, B, N) - region_potential(dx - step, B, N)) / (2 * h)
            np.testing.assert_allclose(region_error(dx, B, N)[:, i], B * B * fd, rtol=1e-5,
                                       atol=1e-9)


def test_region_error_derivative_matches_finite_differences():
    dx = np.linspace(-0.01, 0.01, 401)
    dx = dx[np.abs(np.abs(dx) - B) > 1e-6]          # away from the kink at |dx| = b
    for N in (2, 3, 4):
        h = 1e-10
        fd = (region_error(dx + h, B, N) - region_error(dx - h, B, N)) / (2 * h)
        np.testing.assert_allclose(region_error_derivative(dx, B, N), fd, rtol=1e-5, atol=1e-6)


def test_saturation_continuous_bounded_odd():
    dx = np.linspace(-3 * A, 3 * A, 2001)
    s = saturation(dx, A)
    assert np.all(np.abs(s) <= 1.0)
    np.testing.assert_allclose(saturation(-dx, A), -s)
    assert np.max(np.abs(np.diff(s))) < 0.01          # no jump at |dx| = a
    assert saturation(np.array([2 * A]), A)[0] == 1.0


def test_tracking_potential():
    assert tracking_potential(np.array([3.0, 4.0, 0.0])) == 12.5


def test_kp_ramp_endpoints_and_monotone():
    ts = np.linspace(-1.0, 25.0, 500)
    k = np.array([kp_ramp(t, 0.01, 10.0, 20.0) for t in ts])
    assert k[0] == 0.01 and k[-1] == 10.0
    assert np.all(np.diff(k) >= 0.0)
    assert abs(kp_ramp(10.0, 0.01, 10.0, 20.0) - 5.005) < 1e-12
    assert kp_ramp(3.0, 10.0, 10.0, 20.0) == 10.0


def test_robust_sign_is_sgn_at_phi_0_and_eq19_inside_a_layer():
    from dlc_ros.core.error_functions import robust_sign, robust_sign_of_floats, sign
    dx = np.linspace(-0.01, 0.01, 2001)
    np.testing.assert_array_equal(robust_sign(dx, 0.0), sign(dx))
    np.testing.assert_array_equal(robust_sign_of_floats(dx.tolist(), 0.0), sign(dx))
    phi = 0.002
    s = robust_sign(dx, phi)
    np.testing.assert_array_equal(s, saturation(dx, phi))
    np.testing.assert_allclose(robust_sign_of_floats(dx.tolist(), phi), s, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(s[np.abs(dx) >= phi], np.sign(dx[np.abs(dx) >= phi]))
    # eqS1 is continuous: neighbouring errors 10 um apart give S within pi/2 * 10/2000;
    # sgn jumps by 1 at 0
    assert np.max(np.abs(np.diff(s))) <= 0.5 * np.pi * 1e-5 / phi + 1e-12
    assert np.max(np.abs(np.diff(sign(dx)))) == 1.0
    # Delta x^T S >= ||Delta x||_1 - 0.167 phi per axis (the bound of control_law, eqS1)
    assert np.all(dx * s >= np.abs(dx) - 0.1672 * phi)


def test_layer_width_eqS2():
    from dlc_ros.core.config import ControllerConfig
    from dlc_ros.core.control_law import layer_width
    c = ControllerConfig.tracking(ks=0.03, robust_boundary_layer=0.0002, robust_layer_steps=8.0)
    assert layer_width(c, 0.002) == 0.03 * 8.0 * 0.002           # 0.48 mm at 500 Hz
    assert layer_width(c, 1.0 / 60.0) == 0.03 * 8.0 / 60.0       # 4 mm at a 60 Hz pose
    assert layer_width(c, 1e-4) == 0.0002                        # the floor phi_0
    assert layer_width(ControllerConfig.tracking(), 0.002) == 0.0   # the paper's sgn
