"""Stability of the explicit step of coupled membranes (cellflow.stability)."""

import os
import warnings

import numpy as np
import pytest

import cellflow
from cellflow import stability
from cellflow.oif import OifCell, OifCellType, meshes

SHARED = os.path.join(os.environ.get("CELLFLOW_SOURCE_DIR", "."), "..", "shared", "meshes")
PAPER = dict(ks=1.0, kb=0.5, kal=0.2, kag=5.0, kv=10.0)  # the paper's reference sphere


def test_membrane_stiffness_of_linear_springs_is_exact():
    # At rest length the Hessian of sum kslin (L - L0)^2 / 2 over the edges
    # is sum kslin (n n^T) (x) (e_i - e_j)(e_i - e_j)^T: its largest
    # eigenvalue must come out to the Lanczos tolerance (1e-4).
    nodes, tri = meshes.sphere(42, 1.0)
    system = cellflow.System(box_l=[10.0] * 3, time_step=0.1)
    cell = OifCell(cell_type=OifCellType(system=system, mesh=(nodes, tri), kslin=2.0),
                   particle_type=0, origin=[5.0] * 3)
    edges = np.unique(np.sort(np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]]),
                              axis=1), axis=0)
    H = np.zeros((3 * len(nodes), 3 * len(nodes)))
    for i, j in edges:
        n = nodes[i] - nodes[j]
        block = 2.0 * np.outer(n, n) / n.dot(n)
        for a, b, sign in ((i, i, 1), (j, j, 1), (i, j, -1), (j, i, -1)):
            H[3 * a:3 * a + 3, 3 * b:3 * b + 3] += sign * block
    lam, _ = stability.membrane_stiffness(cell)
    assert lam == pytest.approx(np.linalg.eigvalsh(H)[-1], rel=1e-4)


def test_fluid_share_of_single_and_crowded_particles():
    # lambda(W^T Xi W) of one particle is xi sum_i w_i^2: 1 at a lattice
    # node, 1/8 at the centre of a lattice cell; two particles on one node
    # push it together: 2 xi.
    shape = (4, 4, 4)
    assert stability.fluid_share([[1.5, 1.5, 1.5]], [3.0], 1.0, shape) == pytest.approx(3.0)
    assert stability.fluid_share([[2.0, 2.0, 2.0]], [3.0], 1.0, shape) == pytest.approx(3 / 8)
    assert stability.fluid_share([[1.5] * 3, [1.5] * 3], [3.0, 3.0], 1.0, shape) == \
        pytest.approx(6.0)


def paper_sphere(mass, xi=3.37):
    """The reliability issue's case: the paper's 393-node sphere, ESPResSo
    scheme, dt = tau = 0.1 us, periodic 40 um box, 0.4 nN on the cell."""
    system = cellflow.System(box_l=[40.0] * 3, time_step=0.1)
    lbf = cellflow.lb.LBFluid(agrid=1.0, tau=0.1, density=1.025, kinematic_viscosity=1.5,
                              ext_force_density=[-0.4 / 40 ** 3, 0, 0])
    system.lb = lbf
    cell_type = OifCellType(system=system, nodes_file=os.path.join(SHARED, "sphere393nodes.dat"),
                            triangles_file=os.path.join(SHARED, "sphere393triangles.dat"), **PAPER)
    cell = OifCell(cell_type=cell_type, particle_type=0, origin=[20.3, 20.1, 20.7],
                   particle_mass=mass)
    cell.set_force([0.4 / 393, 0, 0])
    system.thermostat.set_lb(LB_fluid=lbf, gamma=xi)
    return system, lbf, cell


@pytest.mark.skipif(not os.path.isdir(SHARED), reason="../shared/meshes not available")
def test_the_silently_wrong_sphere_is_refused_and_a_heavier_one_is_right():
    # With 0.25 pg nodes this case used to run without error, and the
    # cell's velocity relative to the fluid came out at -3.4e-4 instead of
    # 2.49e-3 (measured after 2000 steps). Membrane criterion: 3.37 dt / m + 53.35 dt^2 / (2 m) = 2.41.
    # Measured boundary: 0.29 pg unstable, 0.31 pg stable; predicted 0.302.
    system, _, _ = paper_sphere(0.25)
    with pytest.raises(cellflow.StabilityError,
                       match=r"cell 0 .*at step 0.*= 2\.41 >= 2.*stable above 0\.302\); "
                             r"use nodes of at least 0\.335"):
        system.integrator.run(2000)
    # 0.35 pg runs, and gives the velocity of 1 pg nodes (2.4880e-3 after
    # 2000 steps, measured) within 0.1%: the node mass no longer matters.
    system, lbf, cell = paper_sphere(0.35)
    system.integrator.run(2000)
    v = cell.get_velocity()[0] - (lbf.total_momentum() / lbf.total_mass())[0]
    assert v == pytest.approx(2.4880e-3, rel=1e-3)


@pytest.mark.skipif(not os.path.isdir(SHARED), reason="../shared/meshes not available")
def test_positions_set_by_hand_are_checked_at_the_next_run():
    # Shrinking the sphere by 0.8 raises its stiffness from 53.35 to 78.79
    # (bending, the largest part, scales as 1/0.8^2): with 0.35 pg nodes the
    # criterion goes from 1.73 to 2.09, seen when the next run starts.
    system, _, cell = paper_sphere(0.35)
    system.integrator.run(200)
    center = cell.get_origin()
    cell.nodes.pos = center + 0.8 * (cell.nodes.pos - center)
    with pytest.raises(cellflow.StabilityError, match=r"cell 0 .*at step 200.*= 2\.09 >= 2"):
        system.integrator.run(1000)


def test_the_check_runs_at_the_start_and_every_interval(monkeypatch):
    # The shape changes during a run, so the check repeats every
    # stability_check_interval steps (at the start of a chunk), and when a
    # run starts with other settings (here: masses, then types) or positions
    # set by hand; not when a run starts with nothing changed, or with only
    # velocities and external forces set (a check of 100 RBCs takes 0.4 s).
    system = cellflow.System(box_l=[10.0] * 3, time_step=0.1)
    OifCell(cell_type=OifCellType(system=system, mesh=meshes.sphere(42, 1.0), kslin=1.0),
            particle_type=0, origin=[5.0] * 3)
    system.thermostat.set_langevin(kT=0.0, gamma=1.0)
    steps = []
    real_check = stability.check
    monkeypatch.setattr(stability, "check",
                        lambda s: (steps.append(s._core.steps), real_check(s))[1])
    system.stability_check_interval = 500
    system.integrator.run(1200, chunk=100)
    system.integrator.run(100)
    system.part.all().mass = 2.0
    system.integrator.run(100)
    system.part.all().pos = system.part.all().pos
    system.integrator.run(100)
    system.part.all().v = system.part.all().v
    system.part.all().ext_force = [0.0, 0.0, 0.0]
    system.integrator.run(100)
    system.part.all().type = 1
    system.integrator.run(100)
    assert steps == [0, 500, 1000, 1300, 1400, 1600]
    with pytest.raises(ValueError, match="'stability_check_interval'"):
        system.stability_check_interval = 0


def test_stable_node_mass_with_the_membrane():
    # own rule: 1 / (2 / (xi dt) - (8/27) / rho) = 0.1771 pg; the membrane's:
    # (xi dt + lambda_K dt^2 / 2) / 2 = (0.337 + 0.26675) / 2 = 0.301875 pg
    from cellflow import friction
    assert friction.stable_node_mass(3.37, 0.1, 1.025, 1.0) == pytest.approx(
        1 / (2 / 0.337 - 8 / 27 / 1.025), rel=1e-12)
    assert friction.stable_node_mass(3.37, 0.1, 1.025, 1.0, membrane_stiffness=53.35) == \
        pytest.approx(0.301875, rel=1e-12)
    with pytest.raises(ValueError, match="'membrane_stiffness' must be >= 0"):
        friction.stable_node_mass(3.37, 0.1, 1.025, 1.0, membrane_stiffness=-1.0)


def test_crowded_nodes_warn_about_the_collective_mode():
    # 8 heavy particles on one lattice node, xi = 3: each one's own step is
    # tiny (xi dt / m = 0.003), but together they push the node with
    # dt * 8 xi / (rho a^3) = 2.4: 2.403 >= 2 warns (it does not refuse).
    system = cellflow.System(box_l=[4.0] * 3, time_step=0.1)
    lbf = cellflow.lb.LBFluid(agrid=1.0, tau=0.1, density=1.0, kinematic_viscosity=1.0)
    system.lb = lbf
    system.part.add(pos=[[1.5, 1.5, 1.5]] * 8, mass=100.0)
    system.thermostat.set_lb(LB_fluid=lbf, gamma=3.0)
    with pytest.warns(stability.CollectiveModeWarning, match=r"= 2\.4 >= 2"):
        system.integrator.run(1)
    system.part.all().pos = [[1.5, 1.5, 1.5], [2.5, 2.5, 2.5]] * 4   # 4 per node: 1.2
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        system.integrator.run(1)


def test_crowded_nodes_warn_with_the_consistent_scheme_too():
    # The consistent scheme is implicit in each particle's own share only:
    # g = xi / (1 + xi dt / 2) = 3 / 1.15 for a particle on a node, and the 8
    # push the node together at dt g (8 + 1/m) = 2.0896 >= 2 (before, this
    # scheme was not checked). 4 per node: dt g (4 + 1/m) = 1.046.
    system = cellflow.System(box_l=[4.0] * 3, time_step=0.1)
    lbf = cellflow.lb.LBFluid(agrid=1.0, tau=0.1, density=1.0, kinematic_viscosity=1.0)
    system.lb = lbf
    system.part.add(pos=[[1.5, 1.5, 1.5]] * 8, mass=100.0)
    system.thermostat.set_lb(LB_fluid=lbf, gamma=3.0, scheme="consistent")
    with pytest.warns(stability.CollectiveModeWarning, match=r"consistent scheme.* is 2\.09 >= 2"):
        system.integrator.run(1)
    assert stability.consistent_ratio([[1.5] * 3] * 8, [3.0] * 8, [100.0] * 8, 0.1, 1.0,
                                      (4, 4, 4), 1.0) == pytest.approx(0.1 * 3 / 1.15 * 8.01)
    system.part.all().pos = [[1.5, 1.5, 1.5], [2.5, 2.5, 2.5]] * 4
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        system.integrator.run(1)
    # one particle: below 2 whenever xi dt / m < 2, whatever the fluid's share
    # (xi dt / m = 0.01, the share xi dt / (rho a^3) = 100: (0.01 + 100) / 51)
    ratio = stability.consistent_ratio([[1.5] * 3], [1000.0], [1e4], 0.1, 1.0, (4, 4, 4), 1.0)
    assert ratio == pytest.approx((0.01 + 100) / 51) and ratio < 2


def test_a_degenerated_mesh_is_named_in_the_error():
    # One node pulled almost onto the opposite edge of its triangle: a sliver
    # (smallest angle 0.62 degrees, about 40 relaxed). lambda_K goes from 103
    # to 5.6e5: with 1 pg nodes and no friction the criterion goes from 0.52
    # (the relaxed mesh runs) to 2800.
    nodes, tri = meshes.sphere(42, 1.0)
    system = cellflow.System(box_l=[10.0] * 3, time_step=0.1)
    cell = OifCell(cell_type=OifCellType(system=system, mesh=(nodes, tri), kslin=1.0, kb=1.0,
                                         kal=1.0), particle_type=0, origin=[5.0] * 3,
                   particle_mass=1.0)
    system.integrator.run(1)
    a, b, c = tri[0]
    pos = cell.nodes.pos
    middle = 0.5 * (pos[b] + pos[c])
    pos[a] = middle + 0.005 * (pos[a] - middle)
    cell.nodes.pos = pos
    assert stability.smallest_angle(pos, tri) < 1.0
    with pytest.raises(cellflow.StabilityError, match="The mesh has degenerated: its smallest "
                       r"triangle angle is 0\.\d+ degrees \(4\d relaxed\)"):
        system.integrator.run(1)
    system.stability_check = False
    system.integrator.run(1)   # on regardless, as the message says
