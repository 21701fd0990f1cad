"""Observer integration (eq1, eq1a): implicit correction vs a fine reference."""

import math

import numpy as np
import pytest

from dlc_ros.core.error_functions import region_error, saturation
from dlc_ros.core.observers import (explicit_euler_observer_step, implicit_correction,
                                    observer_step)

B = A = 0.001
N = 2


@pytest.mark.parametrize('variant', ['region', 'tracking'])
def test_implicit_correction_solves_its_equation(variant):
    rng = np.random.default_rng(0)
    r = rng.normal(size=(200,)) * 10.0 ** rng.uniform(-6, 0, 200)
    for dt, kp, ks in [(0.002, 10.0, 0.001), (0.002, 0.01, 0.001), (0.05, 1000.0, 0.5)]:
        e = implicit_correction(r, dt, kp, ks, variant, B, A, N)
        assert np.all(np.abs(e) <= np.abs(r) + 1e-18)
        assert np.all(e * r >= 0.0)
        if variant == 'tracking':
            xi, s = e, np.sign(e)
            resid = e + dt * kp * xi + dt * ks * s - r
            stuck = e == 0.0                 # sgn set-valued at 0: |r| <= dt ks
            assert np.all(np.abs(r[stuck]) <= dt * ks)
            resid = resid[~stuck]
        else:
            resid = e + dt * kp * region_error(e, B, N) + dt * ks * saturation(e, A) - r
        assert np.max(np.abs(resid)) <= 1e-12 * (1 + np.max(np.abs(r)))


def _reference(e0, v_rel, kp, ks, t_end, sub=2000, dt=0.002, variant='region'):
    """Integrate de/dt = v_rel - kp xi(e) - ks s(e) with tiny explicit Euler substeps."""
    h = dt / sub
    e, out = e0, []
    for _ in range(int(round(t_end / dt))):
        for _ in range(sub):
            if variant == 'region':
                r2 = e * e / (B * B)
                xi = (r2 - 1.0) * e if r2 > 1.0 else 0.0
                s = math.sin(0.5 * math.pi * e / A) if abs(e) < A else math.copysign(1.0, e)
            else:
                xi, s = e, math.copysign(1.0, e) if e != 0.0 else 0.0
            e += h * (v_rel - kp * xi - ks * s)
        out.append(e)
    return np.array(out)


def _run(scheme, e0, v_rel, kp, ks, t_end, dt=0.002, variant='region'):
    """Observer with net velocity 0 watching x moving at v_rel (1 axis used of 3)."""
    x = np.array([e0, 0.0, 0.0])
    x_hat = np.zeros((1, 3))
    out = []
    for _ in range(int(round(t_end / dt))):
        x_new = x + dt * np.array([v_rel, 0.0, 0.0])
        if scheme == 'implicit':
            x_hat, e = observer_step(x_hat, x_new, np.zeros((1, 3)), dt, kp, ks, variant,
                                     B, A, N)
        else:
            x_hat, e = explicit_euler_observer_step(x_hat, x_new, x, np.zeros((1, 3)), dt,
                                                    kp, ks, variant, B, A, N)
        x = x_new
        out.append(e[0, 0])
        if not np.isfinite(e[0, 0]) or abs(e[0, 0]) > 1.0:
            break
    return np.array(out)


def test_region_observer_follows_fine_reference_where_explicit_euler_diverges():
    # Explicit Euler has a period-2 orbit at |e| = b sqrt(2 / (dt kp) + 1) ~ 1.005 cm
    # (kp = 10, dt = 2 ms); from 1.5 cm it diverges.
    e0, v_rel, kp, ks, t_end = 0.015, 0.01, 10.0, 0.001, 0.2
    ref = _reference(e0, v_rel, kp, ks, t_end)
    ours = _run('implicit', e0, v_rel, kp, ks, t_end)
    euler = _run('explicit', e0, v_rel, kp, ks, t_end)
    # First-order scheme: the fast initial transient is smoothed, then it locks on.
    assert np.max(np.abs(ours - ref)) < 0.3 * e0
    assert abs(ours[-1] - ref[-1]) < 1e-6
    assert np.all(np.abs(ours) <= e0 + 0.002 * v_rel)
    # Steady state of the ODE: kp xi(e) + ks = v_rel.
    assert abs(kp * region_error(ours[-1], B, N) + ks - v_rel) < 1e-4
    assert len(euler) < len(ref) or not np.all(np.isfinite(euler)) or \
        np.max(np.abs(euler)) > 1.0


def test_tracking_observer_follows_fine_reference():
    e0, v_rel, kp, ks, t_end = 0.01, 0.005, 10.0, 0.001, 1.0
    ref = _reference(e0, v_rel, kp, ks, t_end, sub=200, variant='tracking')
    ours = _run('implicit', e0, v_rel, kp, ks, t_end, variant='tracking')
    assert np.max(np.abs(ours - ref)) < 2e-4
    assert abs(ours[-1] - (v_rel - ks) / kp) < 1e-6


def test_observer_step_shapes_and_no_correction_when_consistent():
    """A net velocity that explains the motion exactly leaves the error at zero."""
    x_hat = np.tile([0.1, 0.2, 0.3], (2, 1))
    v = np.array([0.05, -0.02, 0.01])
    x_new = x_hat[0] + 0.002 * v
    x_hat_new, e = observer_step(x_hat, x_new, np.tile(v, (2, 1)), 0.002, 10.0, 0.001,
                                 'region', B, A, N)
    assert x_hat_new.shape == e.shape == (2, 3)
    np.testing.assert_allclose(e, 0.0, atol=1e-15)
