"""LB fluid against analytic flows: Poiseuille (slit and tube), Couette
(transient and steady), shear-wave decay.

Tolerances: the scheme is second-order accurate in space; half-way
bounce-back puts a flat wall half-way between nodes up to a slip set by
Lambda = (1/omega_s - 1/2)(1/omega_odd - 1/2) = 1.5 nu_lu for this MRT (odd
ghost modes relaxed with rate 1); it is exact for Lambda = 3/16. Each tolerance is set well below the error that a wall
misplaced by half a node, a missing half-force correction or a wrong
viscosity conversion would give (each is stated next to the assertion).
"""

import numpy as np
import pytest

import cellflow
from lb_helpers import make_fluid


def slit_poiseuille(nu_lu, height=20, steps=None):
    """Body-force flow along x between walls at z = 1 and z = 1 + height (lattice units)."""
    g = 1e-6
    nz = height + 2
    system, lbf = make_fluid([2, 2, nz], kinematic_viscosity=nu_lu, ext_force_density=[g, 0, 0])
    lbf.add_boundary(cellflow.shapes.Wall(normal=[0, 0, 1], dist=1.0))
    lbf.add_boundary(cellflow.shapes.Wall(normal=[0, 0, -1], dist=-(nz - 1.0)))
    steps = steps or int(2.0 * height ** 2 / nu_lu)  # > 20 diffusion times of the slowest mode
    system.integrator.run(steps)
    z = (np.arange(nz) + 0.5)
    eta = nu_lu * 1.0
    analytic = g / (2 * eta) * (z - 1.0) * (nz - 1.0 - z)
    fluid = slice(1, nz - 1)
    u = lbf[0, 0, :].velocity[:, 0]
    return z[fluid], u[fluid], analytic[fluid]


@pytest.mark.parametrize("nu_lu", [0.125, 0.5, 1.0])
def test_slit_poiseuille_profile_and_flow_rate(nu_lu):
    z, u, exact = slit_poiseuille(nu_lu)
    # The discrete steady state of a TRT-like scheme with bounce-back is the
    # parabola plus a uniform slip g (16 Lambda - 3) / (24 nu) (Ginzburg &
    # d'Humieres 2003), Lambda = 1.5 nu here: zero at nu = 1/8. The profile
    # must match to round-off/convergence level (1e-6 of u_max); a wall shifted
    # by a tenth of a node or an error of 1e-4 in the viscosity would fail.
    g = 1e-6
    slip = g * (16 * 1.5 * nu_lu - 3) / (24 * nu_lu)
    umax = exact.max()
    assert np.max(np.abs(u - (exact + slip))) < 1e-6 * umax
    # flow rate (nodal sum, = g h^3/(12 eta) + g h/(24 eta) for the midpoint
    # rule) plus the slip term: +0.9% at nu = 1/2, +2.6% at nu = 1, 0 at 1/8
    height = len(z)
    q_exact = g * height ** 3 / (12 * nu_lu) + g * height / (24 * nu_lu) + slip * height
    assert u.sum() == pytest.approx(q_exact, rel=1e-6)


def test_tube_poiseuille_profile_and_flow_rate():
    """Flow along z in a tube of radius 8 nodes: u = g (R^2 - r^2) / (4 eta),
    Q = pi g R^4 / (8 eta)."""
    g, nu, radius, n = 1e-6, 1.0 / 6.0, 8.0, 20
    system, lbf = make_fluid([n, n, 2], kinematic_viscosity=nu, ext_force_density=[0, 0, g])
    lbf.add_boundary(cellflow.shapes.Cylinder(center=[n / 2, n / 2, 1], axis=[0, 0, 1],
                                              radius=radius, direction=-1))
    system.integrator.run(int(3 * radius ** 2 / nu))
    u = lbf[:, :, 0].velocity[..., 2]
    solid = lbf[:, :, 0].is_boundary
    x = np.arange(n) + 0.5 - n / 2
    r2 = x[:, None] ** 2 + x[None, :] ** 2
    exact = g / (4 * nu) * (radius ** 2 - r2)
    q = u[~solid].sum()
    # The staircase "circle" of nominal radius 8 has as many fluid nodes as a
    # disc of radius R_A = sqrt(N/pi) = 8.14: Q against the nominal R is off by
    # +5% for this lattice alignment (and -3.6% for R = 12), so compare with
    # R_A. The steps of the staircase lower the hydraulic radius a little
    # further (measured -1.7% on Q for R = 8 and R = 12); we allow 3%. A
    # viscosity or force off by 3%, or a wall moved by a quarter node, fails.
    r_area = np.sqrt((~solid).sum() / np.pi)
    q_exact = np.pi * g * r_area ** 4 / (8 * nu)
    assert abs(q - q_exact) < 0.03 * q_exact
    exact = g / (4 * nu) * (r_area ** 2 - r2)
    centre = (r2 < (radius / 2) ** 2) & ~solid
    assert np.max(np.abs(u[centre] - exact[centre])) < 0.03 * exact.max()
    assert np.all(u[solid] == 0)


def couette_exact(zeta, t, nu, height, u_wall, modes=200):
    """Start-up Couette flow, u(0) = 0, wall at zeta = 1 moving with u_wall."""
    n = np.arange(1, modes + 1)[:, None]
    series = (2 / (n * np.pi)) * (-1.0) ** n * np.sin(n * np.pi * zeta) * np.exp(
        -(n * np.pi / height) ** 2 * nu * t)
    return u_wall * (zeta + series.sum(axis=0))


def test_couette_transient_and_steady():
    nu, height, u_wall = 1.0 / 6.0, 16, 0.01
    nz = height + 2
    system, lbf = make_fluid([2, 2, nz], kinematic_viscosity=nu)
    lbf.add_boundary(cellflow.shapes.Wall(normal=[0, 0, 1], dist=1.0))
    top = lbf.add_boundary(cellflow.shapes.Wall(normal=[0, 0, -1], dist=-(nz - 1.0)),
                           velocity=[u_wall, 0, 0])
    z = np.arange(nz) + 0.5
    zeta = (z[1:-1] - 1.0) / height
    t1 = 150
    system.integrator.run(t1)
    u = lbf[0, 0, 1:-1].velocity[:, 0]
    exact = couette_exact(zeta, t1, nu, height, u_wall)
    # transient: O(dt) start-up and O(dx^2) errors, measured ~0.3% of u_wall;
    # a 10% error in the viscosity moves the profile by ~3% of u_wall.
    assert np.max(np.abs(u - exact)) < 0.01 * u_wall
    system.integrator.run(int(4 * height ** 2 / nu))
    u = lbf[0, 0, 1:-1].velocity[:, 0]
    # the linear profile is an exact solution of the discrete scheme
    assert np.max(np.abs(u - u_wall * zeta)) < 1e-6 * u_wall
    # wall shear stress eta u_wall / h on the 2x2 wall area, against -x on the moving wall
    stress = nu * 1.0 * u_wall / height
    assert top.get_force()[0] == pytest.approx(-stress * 4, rel=1e-4)


@pytest.mark.parametrize("nu", [0.05, 1.0 / 6.0, 0.4])
def test_shear_wave_decay_gives_input_viscosity(nu):
    """u_x = A sin(k z) decays as exp(-nu k^2 t): fit nu from the amplitude."""
    n = 32
    system, lbf = make_fluid([1, 1, n], kinematic_viscosity=nu)
    k = 2 * np.pi / n
    z = np.arange(n) + 0.5
    lbf[0, 0, :].velocity = np.stack([1e-3 * np.sin(k * z), 0 * z, 0 * z], axis=1)
    amplitudes, times = [], []
    for _ in range(10):
        system.integrator.run(20)
        ux = lbf[0, 0, :].velocity[:, 0]
        amplitudes.append(2 / n * np.sum(ux * np.sin(k * z)))
        times.append(system.time)
    slope = np.polyfit(times, np.log(amplitudes), 1)[0]
    nu_measured = -slope / k ** 2
    # lattice corrections are O(k^2) for k = 2 pi/32 plus the transient of the
    # initial (equilibrium) stress: measured +0.16%, -0.0003%, +0.64% for
    # nu = 0.05, 1/6, 0.4. A wrong gamma_shear mapping changes nu by O(10%).
    assert nu_measured == pytest.approx(nu, rel=0.01)


def test_force_on_obstacle_balances_body_force():
    """Steady flow through a periodic array of spheres: the momentum-exchange
    force on the sphere equals the total body force on the fluid (the box
    gains no momentum), and it points along the flow."""
    n, g, radius = 12, 1e-5, 3.0
    system, lbf = make_fluid([n, n, n], kinematic_viscosity=1.0 / 6.0,
                             ext_force_density=[g, 0, 0])
    sphere = lbf.add_boundary(cellflow.shapes.Sphere(center=[n / 2] * 3, radius=radius))
    system.integrator.run(2000)  # the transient decays as exp(-t/70): < 1e-12 after 2000
    fluid_nodes = (~lbf[:, :, :].is_boundary).sum()
    driving = g * fluid_nodes
    force = sphere.get_force()
    # at steady state the balance is exact; measured 7e-13 relative after 2000
    # steps. A link counted twice or a missing rest-density term fails by O(1).
    assert force[0] == pytest.approx(driving, rel=1e-9)
    assert np.abs(force[1:]).max() < 1e-9 * driving


def test_poiseuille_with_wall_across_the_periodic_edge():
    """One solid layer at z = 0: the channel closes across the periodic
    boundary, so half of the bounce-back links pull through the ghost layer.
    Same exact discrete solution as the slit test (parabola + TRT slip)."""
    g, nu, nz = 1e-6, 0.5, 21
    system, lbf = make_fluid([2, 1, nz], kinematic_viscosity=nu, ext_force_density=[g, 0, 0])
    lbf.add_boundary(cellflow.shapes.Wall(normal=[0, 0, 1], dist=1.0))
    system.integrator.run(int(2.0 * nz ** 2 / nu))
    z = np.arange(1, nz) + 0.5
    height = nz - 1
    exact = g / (2 * nu) * (z - 1.0) * (height + 1.0 - z)
    slip = g * (16 * 1.5 * nu - 3) / (24 * nu)
    u = lbf[1, 0, 1:].velocity[:, 0]
    assert np.max(np.abs(u - (exact + slip))) < 1e-6 * exact.max()
