"""Dissipative particle-fluid coupling: momentum, relaxation rate, Galilean
invariance, wrap-around, the ESPResSo side-by-side number, bad input."""

import os

import numpy as np
import pytest

import cellflow
from cellflow.oif import OifCell, OifCellType, meshes

SHARED = os.path.join(os.environ.get("CELLFLOW_SOURCE_DIR", "."), "..", "shared", "meshes")
PAPER = dict(ks=1.0, kb=0.5, kal=0.2, kag=5.0, kv=10.0)


def fluid_system(box, density=1.0, nu=1.5, dt=0.1, ext=(0, 0, 0)):
    s = cellflow.System(box_l=[box] * 3, time_step=dt)
    lbf = cellflow.lb.LBFluid(agrid=1.0, tau=dt, density=density, kinematic_viscosity=nu,
                              ext_force_density=ext)
    s.lb = lbf
    return s, lbf


@pytest.mark.parametrize("scheme, lb_every", [("espresso", 1), ("consistent", 1),
                                              ("espresso", 5)])
def test_momentum_of_fluid_and_particles_is_conserved(scheme, lb_every):
    # Particles with random velocities, some outside the box (unfolded) and
    # crossing its edges. Velocity Verlet gives the particles F dt/2 of the
    # latest coupling force ahead of the fluid, so P(t) + F(t) dt/2 is the
    # conserved quantity; it must hold to round-off right after an LB step
    # (with tau = 5 dt the fluid gets the mean reaction of 5 steps).
    s, lbf = fluid_system(8)
    if lb_every > 1:
        s.time_step = 0.1 / lb_every
    rng = np.random.default_rng(0)
    p = s.part.add(pos=rng.uniform(-8, 16, (20, 3)), v=rng.normal(0, 0.5, (20, 3)))
    s.thermostat.set_lb(LB_fluid=lbf, gamma=2.0, scheme=scheme)

    def conserved():
        return (p.mass[:, None] * p.v).sum(axis=0) + lbf.total_momentum() \
            + 0.5 * s.time_step * p.f.sum(axis=0)
    s.integrator.run(0)
    start = conserved()
    # the LB steps at the steps 0, k, 2k, ... (k = tau/dt) after the force
    # calculation: stop right after one, when no reaction is pending
    s.integrator.run(50 * lb_every + (1 if lb_every > 1 else 0))
    assert np.abs(p.f).max() > 1e-4  # the coupling is doing something
    assert np.allclose(conserved(), start, rtol=0, atol=1e-13)


def test_particle_relaxes_to_the_fluid_velocity_at_rate_xi_over_m():
    # A heavy fluid (density 1000, node mass 1000 x the particle) barely
    # reacts, so v - u decays by exactly (1 - xi dt/m) per step for the
    # explicit scheme (v at the half step): rate xi/m to first order in dt.
    s, lbf = fluid_system(6, density=1000.0)
    u0 = np.array([1e-3, -2e-3, 5e-4])
    lbf[:, :, :].velocity = np.broadcast_to(u0, (6, 6, 6, 3))
    p = s.part.add(pos=[2.3, 3.1, 4.7], mass=1.0)
    xi, dt = 0.5, 0.1
    s.thermostat.set_lb(LB_fluid=lbf, gamma=xi)
    s.integrator.run(1)
    d1 = u0 - p.v[0]
    s.integrator.run(20)
    d2 = u0 - p.v[0]
    # fluid reaction: relative size m/(rho a^3 * ~8 nodes) ~ 1e-4
    assert np.allclose(d2 / d1, (1 - xi * dt / 1.0) ** 20, rtol=1e-3)


def test_drag_is_galilean_invariant():
    # A sphere pulled by a constant force through fluid at rest, and through
    # fluid streaming at U: the velocity relative to the mean fluid velocity
    # is the same. LB is Galilean invariant up to O(u^2) lattice terms; with
    # U = 0.05 agrid/tau the relative difference measured is ~1e-4, bound 2e-3
    # (a coupling that forgot the fluid velocity would be off by U/v ~ 10x).
    results = []
    for U in (0.0, 0.5):  # physical; 0.05 in lattice units
        s, lbf = fluid_system(16, ext=(-0.05 / 16 ** 3, 0, 0))
        lbf[:, :, :].velocity = np.broadcast_to([0, U, 0], (16, 16, 16, 3))
        ct = OifCellType(system=s, mesh=meshes.sphere(42, 2.5), **PAPER)
        cell = OifCell(cell_type=ct, particle_type=0, origin=[8, 8, 8], particle_mass=1.0)
        cell.set_velocity([0, U, 0])
        cell.set_total_force([0.05, 0, 0])
        s.thermostat.set_lb(LB_fluid=lbf, gamma=1.0)
        s.integrator.run(1500)
        u_mean = lbf.total_momentum() / lbf.total_mass()
        results.append(cell.get_velocity() - u_mean)
    assert results[0][0] > 1e-3
    assert abs(results[1][0] / results[0][0] - 1) < 2e-3
    assert abs(results[1][1]) < 2e-3 * results[0][0]


def test_uniform_flow_gives_the_same_force_everywhere_also_across_the_edge():
    # A particle at rest in a uniform flow feels xi u wherever it is: inside,
    # on a node, on the periodic edge, and far outside the box (unfolded).
    s, lbf = fluid_system(5)
    u0 = np.array([0.02, 0.01, -0.03])
    lbf[:, :, :].velocity = np.broadcast_to(u0, (5, 5, 5, 3))
    p = s.part.add(pos=[[2.2, 2.7, 1.1], [0.5, 0.5, 0.5], [4.9, 0.1, 0.05], [-13.3, 27.8, 9.9]])
    s.thermostat.set_lb(LB_fluid=lbf, gamma=3.0)
    s.integrator.run(0)
    assert np.allclose(p.f, 3.0 * u0, rtol=1e-12)


def test_friction_per_particle_type():
    s, lbf = fluid_system(5)
    lbf[:, :, :].velocity = np.broadcast_to([0.01, 0, 0], (5, 5, 5, 3))
    p = s.part.add(pos=[[1, 1, 1], [3, 3, 3], [2, 2, 2]], type=[0, 1, 2])
    s.thermostat.set_lb(LB_fluid=lbf, gamma=1.0)
    s.thermostat.set_lb_friction(particle_type=1, gamma=4.0)
    s.thermostat.set_lb_friction(particle_type=2, gamma=0.0)
    s.integrator.run(0)
    assert np.allclose(p.f[:, 0], [0.01, 0.04, 0.0], rtol=1e-12)
    assert s.thermostat.lb_friction(1) == 4.0


@pytest.mark.skipif(not os.path.isdir(SHARED), reason="../shared/meshes not available")
def test_paper_sphere_matches_espresso_side_by_side():
    # ESPResSo 4.2 (../shared/reference/oif_model.md): the 393-node sphere in a
    # periodic 40^3 box, gamma 1.5, total force 0.5 spread over the nodes and
    # -0.5/40^3 on the fluid: 3.6666e-3 relative to the mean fluid velocity
    # (steady to 1e-4). CellFlow's ESPResSo scheme must agree within 0.2%;
    # the consistent scheme gives 0.5% more and an interpolation error (e.g.
    # node centres at i instead of i + 1/2) several %, so both would fail.
    s, lbf = fluid_system(40, ext=(-0.5 / 40 ** 3, 0, 0))
    ct = OifCellType(system=s, nodes_file=os.path.join(SHARED, "sphere393nodes.dat"),
                     triangles_file=os.path.join(SHARED, "sphere393triangles.dat"), **PAPER)
    cell = OifCell(cell_type=ct, particle_type=0, origin=[20] * 3, particle_mass=0.25)
    cell.set_force([0.5 / 393, 0, 0])
    s.thermostat.set_lb(LB_fluid=lbf, gamma=1.5)
    s.integrator.run(2500)
    u_mean = lbf.total_momentum() / lbf.total_mass()
    v = cell.get_velocity()[0] - u_mean[0]
    assert v == pytest.approx(3.6666e-3, rel=2e-3)


def test_bad_coupling_input():
    s, lbf = fluid_system(5)
    other = cellflow.lb.LBFluid(agrid=1.0, tau=0.1, density=1.0, kinematic_viscosity=1.0)
    with pytest.raises(ValueError, match="'LB_fluid' must be the system's fluid"):
        s.thermostat.set_lb(LB_fluid=other, gamma=1.0)
    with pytest.raises(ValueError, match="'scheme' must be 'espresso' or 'consistent'"):
        s.thermostat.set_lb(LB_fluid=lbf, gamma=1.0, scheme="implicit")
    with pytest.raises(ValueError, match="'gamma' must be > 0"):
        s.thermostat.set_lb(LB_fluid=lbf, gamma=-1.0)
    with pytest.raises(ValueError, match="call thermostat.set_lb"):
        s.thermostat.set_lb_friction(particle_type=0, gamma=1.0)
    s.part.add(pos=[1, 1, 1], mass=0.25)
    s.thermostat.set_lb(LB_fluid=lbf, gamma=6.0)
    # ESPResSo crashes here ("Overflow in the image box count"); we refuse to start
    # 6 * 0.1 * (1/0.25 + (8/27)/1) = 2.5778
    with pytest.raises(ValueError, match=r"gamma \* time_step \* \(1/mass \+ \(8/27\)/\(rho agrid\^3\)\) "
                                         r"= 2\.577.*gamma 6.*time_step 0\.1.*mass 0\.25"):
        s.integrator.run(1)
    s.thermostat.set_lb(LB_fluid=lbf, gamma=3.0)  # 1.5: runs (as in ESPResSo)
    s.integrator.run(10)


def test_momentum_next_to_walls_goes_to_fluid_or_wall():
    # Particles within one lattice spacing of two no-slip walls: their
    # stencils include boundary nodes, which are left out of interpolation and
    # spreading. No momentum may vanish into the solid: particles + fluid +
    # the impulse the walls took (momentum exchange) is conserved to round-off.
    s = cellflow.System(box_l=[8, 8, 10], time_step=0.1)
    lbf = cellflow.lb.LBFluid(agrid=1, tau=0.1, density=1.0, kinematic_viscosity=1.0)
    s.lb = lbf
    walls = [lbf.add_boundary(cellflow.shapes.Wall(normal=[0, 0, 1], dist=1.0)),
             lbf.add_boundary(cellflow.shapes.Wall(normal=[0, 0, -1], dist=-9.0))]
    rng = np.random.default_rng(1)
    z = np.r_[rng.uniform(1.05, 1.6, 10), rng.uniform(8.4, 8.95, 10)]
    p = s.part.add(pos=np.column_stack([rng.uniform(0, 8, 20), rng.uniform(0, 8, 20), z]),
                   v=rng.normal(0, 0.3, (20, 3)) * [1, 1, 0])
    s.thermostat.set_lb(LB_fluid=lbf, gamma=2.0)

    def conserved():
        return (p.mass[:, None] * p.v).sum(axis=0) + lbf.total_momentum() \
            + 0.5 * s.time_step * p.f.sum(axis=0)
    s.integrator.run(0)
    start = conserved()
    impulse = np.zeros(3)
    for _ in range(50):
        s.integrator.run(1)
        impulse += sum(w.get_force() for w in walls) * lbf.tau
    assert np.abs(impulse).max() > 0.1  # the walls really take momentum
    assert np.allclose(conserved() + impulse, start, rtol=0, atol=1e-12)
