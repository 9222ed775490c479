"""Axial ring motion in the groove (kernels/ring_axial.py): statics, free flight and the
damped response to a force step, each against a closed form or an independent root.

The contact force of the reference is Greenwood-Tripp with the exact F_5/2
(scipy's Bessel functions, kernels.contact.f52_exact), not the kernel's table.
"""
import math

import numpy as np
import pytest
from scipy import optimize

from ringsim_ti.kernels import contact
from ringsim_ti.kernels import ring_axial as ax
from ringsim_ti.kernels.contact_constants import composite_modulus, contact_force_scale
from ringsim_ti.runtime import init_taichi

# the EA111 top ring: 73.5 mm mean diameter x 3.0 mm width, 1.2 mm high, steel, 50 um
# side clearance, in an Al-Si groove with the default flank pair (ringsim_ti.case.Piston)
SIDE_AREA = math.pi * 73.5e-3 * 3.0e-3
MASS = 7850.0 * SIDE_AREA * 1.2e-3
CLEARANCE = 50.0e-6
SIGMA = 0.4e-6
SCALE = contact_force_scale(SIDE_AREA, SIGMA, 1.0e10, 1.0e-5,
                            composite_modulus(2.1e11, 0.3, 7.5e10, 0.33))


@pytest.fixture(scope="module", autouse=True)
def _taichi():
    init_taichi("cpu")


def f52(lam):
    return float(contact.f52_exact(np.array([max(lam, 0.0)]))[0])


def contact_force(gap):
    return SCALE * f52(gap / SIGMA)       # the references stay at gaps >= 0


def contact_stiffness(gap):
    """-dF/dgap [N/m] by a central difference of the exact F_5/2."""
    d = 1e-4 * SIGMA
    return -(contact_force(gap + d) - contact_force(gap - d)) / (2 * d)


def static_lift(force_down):
    return optimize.brentq(lambda z: contact_force(z) - contact_force(CLEARANCE - z)
                           - force_down, 0.0, CLEARANCE, xtol=1e-18, rtol=1e-15)


def integrate(force_down, lift0, velocity0, dt, n, zeta=1.0, mass=MASS):
    forces = np.asarray(force_down, dtype=np.float64)
    ring = np.tile([CLEARANCE, mass, SIGMA, SCALE, zeta], (forces.size, 1)).astype(np.float64)
    state = np.column_stack([np.broadcast_to(lift0, forces.shape),
                             np.broadcast_to(velocity0, forces.shape)]).astype(np.float64)
    trace = np.zeros((forces.size, n))
    ax.integrate_constant_force(forces, ring, state, dt, n, contact.f52_table(), trace)
    return state, trace


@pytest.mark.parametrize("force_down", [5.0, 100.0, 2000.0, -300.0])
def test_constant_force_reaches_the_static_position(force_down):
    """From mid-groove at rest the ring flies, lands (down or up) and settles where the
    contact carries the force: the root of the exact Greenwood-Tripp balance."""
    state, trace = integrate([force_down], CLEARANCE / 2, 0.0, 1.0e-6, 20000)
    z_ref = static_lift(force_down)
    assert abs(state[0, 0] - z_ref) < 1e-6 * SIGMA
    assert abs(state[0, 1]) < 1e-9
    # the ring stays inside its groove (never more than a few sigma into the asperities)
    assert trace.min() > -2 * SIGMA and trace.max() < CLEARANCE + 2 * SIGMA
    if force_down > 0:
        assert z_ref < 6 * SIGMA          # seated on the lower flank
    else:
        assert z_ref > CLEARANCE - 6 * SIGMA


def test_free_flight_is_the_constant_acceleration_parabola():
    """No contact reached: backward Euler gives z0 + a t (t + h)/2 exactly, i.e. the
    parabola z0 + a t^2/2 lagging by h/2; the error halves with the step."""
    force = -60.0                          # upwards
    acc = -force / MASS
    t_end = 60e-6                          # travels ~22 um from 5 um: no contact
    errors = []
    for dt in (1e-7, 5e-8):
        n = int(round(t_end / dt))
        _, trace = integrate([force], 5e-6, 0.0, dt, n)
        t = dt * np.arange(1, n + 1)
        np.testing.assert_allclose(trace[0], 5e-6 + 0.5 * acc * t * (t + dt), rtol=1e-9)
        errors.append(np.abs(trace[0] - (5e-6 + 0.5 * acc * t * t)).max())
    assert errors[0] == pytest.approx(2 * errors[1], rel=1e-3)
    assert trace[0, -1] < CLEARANCE - 10 * SIGMA


@pytest.mark.parametrize("zeta", [0.2, 1.0])
def test_step_force_is_the_damped_oscillator(zeta):
    """A seated ring under a force step of 0.1 %: the linearised contact (stiffness k
    from the exact F_5/2, damping c = 2 zeta sqrt(k m), the ring_axial docstring's
    model) is the damped mass m x'' + c x' + k x = -dF, whose closed-form step
    response the motion follows to ~1 % of its amplitude (nonlinearity ~0.1 %, the
    scheme's numerical damping ~0.3 % per period at this step)."""
    f0 = 200.0
    z0 = static_lift(f0)
    k = contact_stiffness(z0)
    omega = math.sqrt(k / MASS)
    df = 1e-3 * f0
    dt = 2e-4 / omega
    n = int(3 * 2 * math.pi / omega / dt)
    _, trace = integrate([f0 + df], z0, 0.0, dt, n, zeta=zeta)
    t = dt * np.arange(1, n + 1)
    x_static = -df / k
    if zeta < 1:
        wd = omega * math.sqrt(1 - zeta * zeta)
        shape = 1 - np.exp(-zeta * omega * t) * (np.cos(wd * t)
                                                 + zeta / math.sqrt(1 - zeta * zeta)
                                                 * np.sin(wd * t))
    else:
        shape = 1 - (1 + omega * t) * np.exp(-omega * t)
    np.testing.assert_allclose(trace[0] - z0, x_static * shape, rtol=0,
                               atol=1e-2 * abs(x_static))
    if zeta < 1:   # the overshoot is there (the test would not tell zeta apart otherwise)
        assert (trace[0] - z0).min() < 1.3 * x_static


def test_held_ring_does_not_move():
    """Zero side clearance: the ring is held (the flank-sealed limit)."""
    forces = np.array([500.0])
    ring = np.array([[0.0, MASS, SIGMA, SCALE, 1.0]])
    state = np.array([[0.0, 0.0]])
    trace = np.zeros((1, 100))
    ax.integrate_constant_force(forces, ring, state, 1e-6, 100, contact.f52_table(), trace)
    assert np.all(trace == 0.0) and state[0, 1] == 0.0
