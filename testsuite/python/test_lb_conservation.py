"""Mass and momentum conservation of the LB fluid in a periodic box."""

import numpy as np
import pytest

from lb_helpers import make_fluid


def perturbed(force):
    system, lbf = make_fluid([6, 5, 7], agrid=0.5, tau=0.02, density=1.025,
                             kinematic_viscosity=1.5, ext_force_density=force)
    rng = np.random.default_rng(42)
    shape = lbf.shape
    lbf[:, :, :].velocity = rng.uniform(-1, 1, size=shape + (3,)) * 0.5
    lbf[:, :, :].density = 1.025 * (1 + 0.01 * rng.uniform(-1, 1, size=shape))
    return system, lbf


def test_mass_and_momentum_conserved_without_force():
    system, lbf = perturbed([0, 0, 0])
    m0, p0 = lbf.total_mass(), lbf.total_momentum()
    system.integrator.run(100)
    # round-off: ~1e-16 relative per node update, 420 nodes, 100 steps
    assert lbf.total_mass() == pytest.approx(m0, rel=1e-12)
    assert np.max(np.abs(lbf.total_momentum() - p0)) < 1e-12 * np.abs(p0).max() + 1e-15


def test_uniform_force_adds_momentum_f_v_t():
    g = np.array([0.3, -0.1, 0.2])
    system, lbf = perturbed(g)
    m0, p0 = lbf.total_mass(), lbf.total_momentum()
    volume = np.prod(system.box_l)
    system.integrator.run(100)
    expected = p0 + g * volume * system.time
    assert lbf.total_mass() == pytest.approx(m0, rel=1e-12)
    np.testing.assert_allclose(lbf.total_momentum(), expected, rtol=1e-10, atol=1e-12)


def test_fluid_starts_at_rest_with_a_force():
    """With the half-step definition u = (j + F/2)/rho the fluid starts at
    u = 0 and after n steps moves at exactly n tau F / rho."""
    g = 0.01
    system, lbf = make_fluid([4, 4, 4], ext_force_density=[g, 0, 0])
    np.testing.assert_allclose(lbf[:, :, :].velocity, 0.0, atol=1e-14 * g)
    system.integrator.run(10)
    np.testing.assert_allclose(lbf[:, :, :].velocity[..., 0], 10 * g / 1.0, rtol=1e-12)
