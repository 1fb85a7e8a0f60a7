"""Particles, velocity Verlet, Langevin thermostat and short-range repulsion."""

import itertools

import numpy as np
import pytest

import cellflow
from cellflow.oif import OifCell, OifCellType, meshes


def make_system(box=10.0, dt=0.01):
    return cellflow.System(box_l=[box] * 3, time_step=dt)


def test_constant_force_is_integrated_exactly():
    # velocity Verlet is exact for a constant force: x = x0 + v0 t + F t^2 / (2m)
    s = make_system()
    p = s.part.add(pos=[[1, 2, 3], [4, 5, 6]], v=[0.1, 0, -0.2], mass=[2.0, 0.5],
                   ext_force=[0.3, -0.1, 0.2])
    x0, v0 = p.pos, p.v
    s.integrator.run(1000)
    t = 1000 * s.time_step
    a = np.array([0.3, -0.1, 0.2]) / np.array([2.0, 0.5])[:, None]
    assert np.allclose(p.pos, x0 + v0 * t + 0.5 * a * t * t, rtol=1e-12)
    assert np.allclose(p.v, v0 + a * t, rtol=1e-12)
    assert np.allclose(p.f, [0.3, -0.1, 0.2])


@pytest.mark.parametrize("fixed", [False, True])
def test_one_run_of_n_steps_is_n_runs_of_one_step(fixed):
    # Within a run, the last half kick of a step and the first half kick and
    # drift of the next are one pass over the particles; between runs they
    # are two. A coupled cell (forces that change every step), with one
    # fixed coordinate or none (the general loop): bit for bit the same.
    def run(chunks):
        s = cellflow.System(box_l=[12.0] * 3, time_step=0.1)
        lbf = cellflow.lb.LBFluid(agrid=1.0, tau=0.1, density=1.0, kinematic_viscosity=1.0,
                                  ext_force_density=[1e-3, 0, 0])
        s.lb = lbf
        s.thermostat.set_lb(LB_fluid=lbf, gamma=1.0)
        cell_type = OifCellType(system=s, mesh=meshes.sphere(162, 3.0), ks=0.05, kb=0.01,
                                kal=0.01, kag=0.5, kv=0.9)
        cell = OifCell(cell_type=cell_type, particle_type=0, origin=[6.0] * 3,
                       particle_mass=1.0, rotate=[0.3, 0.2, 0.1])
        if fixed:
            s.part.by_ids([0]).fix = [False, True, False]
        for steps in chunks:
            s.integrator.run(steps)
        p = s.part.all()
        return np.concatenate([p.pos, p.v, p.f]), cell

    together, cell = run([20])
    assert np.abs(cell.get_velocity()).max() > 1e-4  # the fluid carries the cell
    alone, _ = run([1] * 20)
    assert np.array_equal(together, alone)


def test_fixed_coordinates_do_not_move():
    s = make_system()
    p = s.part.add(pos=[5, 5, 5], v=[1, 1, 1], ext_force=[1, 1, 1], fix=[True, False, True])
    s.integrator.run(100)
    assert p.pos[0, 0] == 5 and p.pos[0, 2] == 5
    assert p.pos[0, 1] > 5 + 1.0
    assert p.fix.tolist() == [[True, False, True]]


def test_particle_properties_round_trip_and_reject_bad_values():
    s = make_system()
    p = s.part.add(pos=np.zeros((3, 3)))
    p.mass = [1.0, 2.0, 3.0]
    p.type = [0, 1, 2]
    assert p.mass.tolist() == [1.0, 2.0, 3.0] and p.type.tolist() == [0, 1, 2]
    assert p.cell.tolist() == [-1, -1, -1]
    with pytest.raises(ValueError, match="'mass' must be > 0"):
        p.mass = [1.0, -2.0, 3.0]
    with pytest.raises(ValueError, match=r"\(3, 3\) array"):
        p.pos = np.zeros((2, 3))
    with pytest.raises(ValueError, match="finite"):
        p.v = [np.nan, 0, 0]
    with pytest.raises(ValueError, match="'type' must be >= 0"):
        p.type = -1
    with pytest.raises(ValueError, match="particle id in 0..2"):
        s.part.by_ids([5]).pos
    with pytest.raises(ValueError, match="unknown parameter"):
        s.part.add(pos=[0, 0, 0], velocity=[1, 0, 0])
    # a bad value anywhere adds nothing
    for bad in (dict(mass=[1.0, -1.0]), dict(type=[0, -1]), dict(ext_force=[1, 2]),
                dict(fix=[[1, 1]]), dict(type=2 ** 31)):
        with pytest.raises(ValueError):
            s.part.add(pos=[[1, 1, 1], [2, 2, 2]], **bad)
        assert len(s.part) == 3
    with pytest.raises(ValueError, match="'ids' must be integers"):
        s.part.by_ids([0.9])
    with pytest.raises(ValueError, match="'seed' must be <="):
        s.thermostat.set_langevin(kT=1.0, gamma=1.0, seed=2 ** 64)
    with pytest.raises(ValueError, match="'type' must be <="):
        s.non_bonded_inter[0, 2 ** 31]


def test_runaway_particle_stops_the_run_cleanly():
    s = make_system()
    s.non_bonded_inter[0, 0].soft_sphere.set_params(a=1e-3, n=1.0, cutoff=1.0)
    p = s.part.add(pos=[[1, 1, 1], [5, 5, 5]])
    p.pos = [[1e25, 1, 1], [5, 5, 5]]
    with pytest.raises(cellflow.SimulationError, match="particle 0 .* unstable"):
        s.integrator.run(1)
    with pytest.raises(cellflow.SimulationError):  # and again, not a crash
        s.integrator.run(1)


def test_langevin_without_noise_damps_exactly():
    # F = -gamma v(t+dt/2): the half-step velocity shrinks by exactly
    # (1 - gamma dt/m) per step, close to exp(-gamma t/m).
    s = make_system()
    p = s.part.add(pos=[5, 5, 5], v=[1.0, 0, 0], mass=2.0)
    s.thermostat.set_langevin(kT=0.0, gamma=4.0)
    s.integrator.run(1)
    v_half = []
    for _ in range(3):
        s.integrator.run(100)
        v_half.append(p.v[0, 0])
    factor = (1 - 4.0 * 0.01 / 2.0) ** 100
    assert v_half[1] / v_half[0] == pytest.approx(factor, rel=1e-12)
    assert v_half[2] / v_half[1] == pytest.approx(factor, rel=1e-12)
    assert factor == pytest.approx(np.exp(-4.0 * 1.0 / 2.0), rel=0.03)


def test_langevin_gives_equipartition():
    # 2000 free particles, kT = 1.5, m = 2: <m v^2> per coordinate = kT.
    # Samples are taken every 2 relaxation times m/gamma (independent), 40
    # of them: 2000*3*40 values of m v^2/kT (variance 2) give a standard
    # error of 0.3%; the bound of 2% is ~6 standard errors and covers the
    # O(gamma dt/m) = 0.5% discretisation bias of the on-step velocities.
    s = make_system(box=20.0)
    n, m, kT, gamma = 2000, 2.0, 1.5, 2.0
    rng = np.random.default_rng(0)
    p = s.part.add(pos=rng.uniform(0, 20, (n, 3)), mass=m)
    s.thermostat.set_langevin(kT=kT, gamma=gamma, seed=7)
    s.integrator.run(500)
    samples = []
    for _ in range(40):
        s.integrator.run(200)
        samples.append(np.mean(m * p.v ** 2))
    assert np.mean(samples) / kT == pytest.approx(1.0, abs=0.02)


def test_langevin_is_reproducible_and_seeded():
    def run(seed):
        s = make_system()
        p = s.part.add(pos=[[1, 1, 1], [2, 2, 2]])
        s.thermostat.set_langevin(kT=1.0, gamma=1.0, seed=seed)
        s.integrator.run(20)
        s.integrator.run(30)
        return p.pos
    assert np.array_equal(run(3), run(3))
    assert not np.allclose(run(3), run(4))


def test_langevin_rejects_unstable_or_bad_parameters():
    s = make_system(dt=0.1)
    s.part.add(pos=[1, 1, 1], mass=0.25)
    s.thermostat.set_langevin(kT=0.0, gamma=6.0)
    with pytest.raises(ValueError, match=r"gamma \* time_step / mass = 2\.4"):
        s.integrator.run(1)
    with pytest.raises(ValueError, match="'kT' must be >= 0"):
        s.thermostat.set_langevin(kT=-1.0, gamma=1.0)
    with pytest.raises(ValueError, match="'gamma' must be > 0"):
        s.thermostat.set_langevin(kT=1.0, gamma=0.0)


# --- repulsion -------------------------------------------------------------------

def test_wall_holds_a_pushed_particle_at_the_force_balance_distance():
    # A particle pushed against a wall by F settles where the soft-sphere
    # force n a d^-(n+1) equals F: d = (n a / F)^(1/(n+1)).
    s = make_system()
    wall = s.constraints.add(shape=cellflow.shapes.Wall(normal=[0, 0, 1], dist=1.0),
                             particle_type=5)
    s.non_bonded_inter[0, 5].soft_sphere.set_params(a=1e-3, n=1.5, cutoff=1.0, offset=0.1)
    p = s.part.add(pos=[5, 5, 1.9], ext_force=[0, 0, -0.05])
    s.thermostat.set_langevin(kT=0.0, gamma=2.0)
    s.integrator.run(10000)  # converged to 1e-11 (measured)
    d = (1.5 * 1e-3 / 0.05) ** (1 / 2.5)
    assert p.pos[0, 2] == pytest.approx(1.0 + 0.1 + d, rel=1e-9)
    # Newton's third law: the wall feels the push
    assert np.allclose(wall.total_force(), [0, 0, -0.05], rtol=1e-8)


def test_particle_inside_a_wall_stops_the_run():
    s = make_system()
    s.constraints.add(shape=cellflow.shapes.Wall(normal=[0, 0, 1], dist=1.0), particle_type=5)
    s.non_bonded_inter[0, 5].soft_sphere.set_params(a=1e-3, n=1.5, cutoff=1.0)
    s.part.add(pos=[5, 5, 0.5])
    with pytest.raises(cellflow.SimulationError, match="particle 0 .* inside constraint 0"):
        s.integrator.run(1)


def test_pair_repulsion_across_the_periodic_edge():
    # two particles pressed together across the box edge by opposite forces
    s = make_system()
    s.non_bonded_inter[0, 0].soft_sphere.set_params(a=1e-2, n=2.0, cutoff=1.5)
    p = s.part.add(pos=[[0.3, 5, 5], [9.5, 5, 5]], ext_force=[[-0.1, 0, 0], [0.1, 0, 0]])
    s.thermostat.set_langevin(kT=0.0, gamma=2.0)
    s.integrator.run(5000)
    gap = (p.pos[0, 0] + 10.0) - p.pos[1, 0]
    assert gap == pytest.approx((2.0 * 1e-2 / 0.1) ** (1 / 3), rel=1e-9)


@pytest.mark.parametrize("box, cutoff", [(10.0, 1.2), (10.0, 4.0), (7.0, 3.4)])
def test_cell_list_finds_every_pair(box, cutoff):
    # energy against a brute-force minimum-image sum (also with fewer than
    # three cells per direction, where neighbour cells repeat)
    s = make_system(box=box)
    rng = np.random.default_rng(3)
    n = 300
    pos = rng.uniform(-box, 2 * box, (n, 3))  # unfolded on purpose
    types = rng.integers(0, 2, n)
    s.part.add(pos=pos, type=types)
    params = {(0, 0): (1e-3, 1.0, cutoff, 0.0), (0, 1): (2e-3, 2.0, 0.7 * cutoff, 0.0)}
    for (t1, t2), (a, nn, rc, off) in params.items():
        s.non_bonded_inter[t1, t2].soft_sphere.set_params(a=a, n=nn, cutoff=rc, offset=off)
    expected = 0.0
    for i, j in itertools.combinations(range(n), 2):
        key = tuple(sorted((types[i], types[j])))
        if key not in params:
            continue
        a, nn, rc, off = params[key]
        d = pos[i] - pos[j]
        d -= box * np.round(d / box)
        r = np.linalg.norm(d)
        if r < rc:
            expected += a * r ** -nn
    assert s.analysis_energy()["nonbonded"] == pytest.approx(expected, rel=1e-12)


def test_soft_sphere_rejects_bad_parameters():
    s = make_system()
    with pytest.raises(ValueError, match="'n' must be > 0"):
        s.non_bonded_inter[0, 0].soft_sphere.set_params(a=1.0, n=0.0, cutoff=1.0)
    with pytest.raises(ValueError, match="half the smallest box length"):
        s.non_bonded_inter[0, 0].soft_sphere.set_params(a=1.0, n=1.0, cutoff=6.0)
    with pytest.raises(ValueError, match="missing required parameter"):
        s.non_bonded_inter[0, 0].soft_sphere.set_params(a=1.0, n=1.0)
    assert s.non_bonded_inter[0, 0].soft_sphere.get_params() is None


def test_cells_repel_each_other_but_not_themselves():
    # Two spheres (radius 2, 162 nodes, edge ~0.55) pushed together by 0.05:
    # nodes of the same cell are closer than the cutoff 0.8 and must not repel
    # each other (the relaxed cell stays force free), nodes of different cells
    # must: at rest the contact force balances the push (measured within 3%;
    # bound 10%, the cells still rock slightly) and the cells stay apart.
    # (With a mesh coarser than the cutoff, nodes slip through the gaps of
    # the other mesh: 42 nodes and cutoff 1.0 let the cells pass.)
    s = cellflow.System(box_l=[20.0] * 3, time_step=0.05)
    ct = OifCellType(system=s, mesh=meshes.sphere(162, 2.0), ks=0.5, kb=0.1, kal=0.1,
                     kag=1.0, kv=2.0)
    left = OifCell(cell_type=ct, particle_type=0, origin=[7.6, 10, 10])
    right = OifCell(cell_type=ct, particle_type=0, origin=[12.4, 10, 10])
    s.non_bonded_inter[0, 0].soft_sphere.set_params(a=1e-3, n=1.2, cutoff=0.8)
    s.integrator.run(0)  # computes the forces
    assert np.abs(left.nodes.f).max() < 1e-12  # 0.8 apart: no contact yet, no self force
    left.set_total_force([0.05, 0, 0])
    right.set_total_force([-0.05, 0, 0])
    s.thermostat.set_langevin(kT=0.0, gamma=0.05)
    s.integrator.run(8000)
    gap = right.pos_bounds()[0] - left.pos_bounds()[1]
    assert gap > 0.2
    # contact forces: total force minus the external push (the membrane
    # forces of a cell sum to zero), without the thermostat
    s.thermostat.turn_off()
    s.integrator.run(0)
    contact_left = left.nodes.f.sum(axis=0) - [0.05, 0, 0]
    contact_right = right.nodes.f.sum(axis=0) - [-0.05, 0, 0]
    assert contact_left[0] == pytest.approx(-0.05, rel=0.1)
    assert np.allclose(contact_left, -contact_right, atol=1e-12)


def test_clear_removes_particles_and_cells_and_runs_go_on():
    # After clear() a coupled run must see only the new particles: the same
    # run in a fresh system gives the same velocities (to rounding), and it
    # relaxes toward the flow, v -> u (1 - exp(-gamma t / m)) within the 1%
    # of the discrete friction step (gamma dt / m = 0.025).
    def dragged(system, lbf):
        lbf[:, :, :].density = 1.0
        lbf[:, :, :].velocity = np.broadcast_to([0.01, 0, 0], (5, 5, 5, 3))
        p = system.part.add(pos=[1.2, 2.3, 3.4], mass=2.0)
        system.thermostat.set_lb(LB_fluid=lbf, gamma=0.5)
        system.integrator.run(10)
        return p

    def fresh():
        system = cellflow.System(box_l=[5.0] * 3, time_step=0.1)
        system.lb = cellflow.lb.LBFluid(agrid=1.0, tau=0.1, density=1.0, kinematic_viscosity=1.0)
        return system, system.lb

    system, lbf = fresh()
    cell_type = OifCellType(system=system, mesh=meshes.sphere(42, 1.0), ks=0.1)
    cell = OifCell(cell_type=cell_type, particle_type=0, origin=[2.5] * 3)
    system.thermostat.set_lb(LB_fluid=lbf, gamma=0.5)
    system.integrator.run(6)
    system.part.clear()
    assert len(system.part) == 0 and system.cells == []
    with pytest.raises(RuntimeError, match="removed by system.part.clear"):
        cell.get_origin()
    p = dragged(system, lbf)
    assert list(p.id) == [0]
    reference = dragged(*fresh())
    np.testing.assert_allclose(p.v, reference.v, rtol=1e-12)
    assert p.v[0, 0] == pytest.approx(0.01 * (1 - np.exp(-0.5 * 1.0 / 2.0)), rel=0.01)
