"""LB user API: parameter checks, node and slice access, boundaries, VTK."""

import os

import numpy as np
import pytest

import cellflow
from cellflow.lb import LBFluid
from lb_helpers import make_fluid

GOOD = dict(agrid=1.0, tau=0.1, density=1.025, kinematic_viscosity=1.5)


@pytest.mark.parametrize("name, value", [
    ("tau", 0.0), ("tau", -0.1), ("agrid", -1.0), ("density", 0.0),
    ("kinematic_viscosity", 0.0), ("kinematic_viscosity", -1.5),
    ("kinematic_viscosity", 1e-5),  # nu tau / agrid^2 = 1e-6: relaxation rate ~2
    ("kinematic_viscosity", 1e9),   # nu tau / agrid^2 = 1e8: relaxation time 3e8 steps
    ("tau", float("nan")), ("bulk_viscosity", -1.0), ("max_lattice_velocity", 2.0),
    ("ext_force_density", [1.0, 2.0]), ("ext_force_density", [np.inf, 0, 0]),
])
def test_bad_lb_parameter_names_the_parameter(name, value):
    kwargs = dict(GOOD, **{name: value})
    with pytest.raises(ValueError, match=f"'{name}'"):
        LBFluid(**kwargs)


def test_unknown_and_missing_keywords():
    with pytest.raises(ValueError, match="unknown parameter.*'visc'"):
        LBFluid(visc=1.0, **GOOD)
    with pytest.raises(ValueError, match="missing.*'tau'"):
        LBFluid(agrid=1.0, density=1.0, kinematic_viscosity=1.0)


def test_box_not_multiple_of_agrid():
    system = cellflow.System(box_l=[10.0, 10.0, 10.5], time_step=0.1)
    with pytest.raises(ValueError, match="'box_l'"):
        system.lb = LBFluid(**GOOD)
    assert system.lb is None


def test_tau_not_multiple_of_time_step():
    system = cellflow.System(box_l=[4.0, 4.0, 4.0], time_step=0.03)
    with pytest.raises(ValueError, match="'tau'.*time_step"):
        system.lb = LBFluid(**GOOD)
    with pytest.raises(ValueError, match="'time_step'"):
        cellflow.System(box_l=[4, 4, 4], time_step=0.0)
    with pytest.raises(ValueError, match="'box_l'"):
        cellflow.System(box_l=[4, -4, 4], time_step=0.1)


def test_lb_every_tau_over_dt_steps():
    system = cellflow.System(box_l=[4.0, 4.0, 4.0], time_step=0.025)
    lbf = LBFluid(**GOOD)
    system.lb = lbf
    system.integrator.run(40)
    assert lbf.steps == 10
    assert system.time == pytest.approx(1.0)


def test_instability_is_reported_with_step_and_node():
    system, lbf = make_fluid([4, 4, 4], ext_force_density=[0.05, 0, 0])
    with pytest.raises(cellflow.SimulationError, match=r"step \d+, node \(\d+, \d+, \d+\)"):
        system.integrator.run(100)


def test_nan_is_reported():
    system, lbf = make_fluid([4, 4, 4])
    pop = lbf[1, 1, 1].population
    with pytest.raises(ValueError, match="'population'"):
        lbf[1, 1, 1].population = np.full(19, np.nan)
    np.testing.assert_array_equal(lbf[1, 1, 1].population, pop)


def test_node_and_slice_access_shapes_and_round_trip():
    system, lbf = make_fluid([6, 5, 4], agrid=0.5, tau=0.01, kinematic_viscosity=1.0)
    assert lbf.shape == (12, 10, 8)
    assert lbf[1, 2, 3].velocity.shape == (3,)
    assert np.isscalar(lbf[1, 2, 3].density) or lbf[1, 2, 3].density.shape == ()
    assert lbf[:, :, 5].velocity.shape == (12, 10, 3)
    assert lbf[::2, 3, :].density.shape == (6, 8)
    assert lbf[-1, -1, -1].population.shape == (19,)
    u = np.zeros((12, 10, 3))
    u[..., 0] = np.linspace(-1, 1, 12)[:, None]
    lbf[:, :, 5].velocity = u
    np.testing.assert_allclose(lbf[:, :, 5].velocity, u, atol=1e-14)
    lbf[2, 2, 2].density = 1.1
    assert lbf[2, 2, 2].density == pytest.approx(1.1, rel=1e-14)
    assert lbf[2, 2, 2].population.sum() == pytest.approx(1.1, rel=1e-14)
    with pytest.raises(IndexError):
        lbf[12, 0, 0].velocity
    with pytest.raises(IndexError):
        lbf[0, 0].velocity
    with pytest.raises(ValueError, match="velocity"):
        lbf[0, 0, 0].velocity = [100.0, 0, 0]  # 1 lattice unit: above the Mach limit


def test_boundary_flags_and_wall_velocity_limit():
    system, lbf = make_fluid([6, 6, 6])
    wall = cellflow.shapes.Wall(normal=[0, 0, 1], dist=2.0)
    b = lbf.add_boundary(wall, velocity=[0.1, 0, 0])
    flags = lbf[0, 0, :].is_boundary
    np.testing.assert_array_equal(flags, [True, True, False, False, False, False])
    np.testing.assert_allclose(lbf[0, 0, 0].velocity, [0.1, 0, 0])
    with pytest.raises(ValueError, match="'velocity'"):
        lbf.add_boundary(wall, velocity=[0.3, 0, 0])
    assert b.get_force().shape == (3,)
    with pytest.raises(ValueError, match="'shape'"):
        cellflow.lb.LBBoundary(shape="wall")


def test_union_and_inverted_shapes_as_boundaries():
    system, lbf = make_fluid([10, 10, 2])
    posts = cellflow.shapes.Union(shapes=[
        cellflow.shapes.Cylinder(center=[2.5, 5, 1], axis=[0, 0, 1], radius=1.5),
        cellflow.shapes.Cylinder(center=[7.5, 5, 1], axis=[0, 0, 1], radius=1.5)])
    lbf.add_boundary(posts)
    flags = lbf[:, 5, 0].is_boundary
    np.testing.assert_array_equal(np.nonzero(flags)[0], [1, 2, 3, 6, 7, 8])
    system2, lbf2 = make_fluid([10, 10, 2])
    lbf2.add_boundary(cellflow.shapes.Inverted(shape=posts))
    np.testing.assert_array_equal(lbf2[:, 5, 0].is_boundary, ~flags)


def test_moving_box_faces_drive_uniform_flow():
    """All six faces of a closed box moving with v0: the fluid inside ends at v0
    (the balancing-force set-up of the paper)."""
    n, v0 = 10, 0.01
    system, lbf = make_fluid([n, n, n])
    box = cellflow.shapes.Rhomboid(corner=[1, 1, 1], a=[n - 2, 0, 0], b=[0, n - 2, 0],
                                   c=[0, 0, n - 2], direction=-1)
    lbf.add_boundary(box, velocity=[v0, 0, 0])
    system.integrator.run(2000)
    inner = lbf[2:-2, 2:-2, 2:-2].velocity
    # uniform flow is an exact solution; a normal inflow/outflow face adds a
    # small compressibility (density) gradient, O(v0^2): 1% of v0
    assert np.max(np.abs(inner[..., 0] - v0)) < 0.01 * v0
    assert np.max(np.abs(inner[..., 1:])) < 0.01 * v0


def test_vtk_output_is_readable(tmp_path):
    vtk = pytest.importorskip("vtk")
    system, lbf = make_fluid([4, 3, 2], ext_force_density=[1e-3, 0, 0])
    system.integrator.run(5)
    path = tmp_path / "flow.vti"
    lbf.write_vtk(path)
    assert not os.path.exists(str(path) + ".tmp")
    reader = vtk.vtkXMLImageDataReader()
    reader.SetFileName(str(path))
    reader.Update()
    data = reader.GetOutput()
    assert data.GetDimensions() == (4, 3, 2)
    from vtk.util.numpy_support import vtk_to_numpy
    vel = vtk_to_numpy(data.GetPointData().GetArray("velocity"))
    # VTK orders points x fastest
    np.testing.assert_allclose(vel[1 + 4 * 2 + 12 * 1], lbf[1, 2, 1].velocity)
    with pytest.raises(RuntimeError, match="cannot write"):
        lbf.write_vtk(tmp_path / "missing_dir" / "flow.vti")


def test_block_setter_skips_boundary_nodes():
    system, lbf = make_fluid([4, 4, 6])
    lbf.add_boundary(cellflow.shapes.Wall(normal=[0, 0, 1], dist=1.0), velocity=[0.05, 0, 0])
    lbf[:, :, :].velocity = [0.0, 0.02, 0.0]
    np.testing.assert_allclose(lbf[1, 1, 3].velocity, [0, 0.02, 0], atol=1e-15)
    np.testing.assert_allclose(lbf[1, 1, 0].velocity, [0.05, 0, 0])  # the wall keeps its own
    with pytest.raises(ValueError, match="fluid node"):
        lbf[1, 1, 0].velocity = [0.0, 0.02, 0.0]


def test_interpolated_velocity_is_exact_for_a_linear_field():
    # Trilinear interpolation reproduces a linear field exactly; the field is
    # not periodic, so the points stay between the first and the last node.
    system, lbf = make_fluid([8, 8, 8], agrid=1.0, tau=0.1, kinematic_viscosity=1.0)
    x = (np.arange(8) + 0.5)[:, None, None]
    y = (np.arange(8) + 0.5)[None, :, None]
    z = (np.arange(8) + 0.5)[None, None, :]
    u = np.zeros((8, 8, 8, 3))
    u[..., 0] = 0.01 * z + 0.002 * y + 0 * x
    u[..., 2] = -0.003 * x + 0 * y * z
    lbf[:, :, :].velocity = u
    pos = np.random.default_rng(1).uniform(0.5, 7.5, size=(20, 3))
    expected = np.zeros((20, 3))
    expected[:, 0] = 0.01 * pos[:, 2] + 0.002 * pos[:, 1]
    expected[:, 2] = -0.003 * pos[:, 0]
    np.testing.assert_allclose(lbf.get_interpolated_velocity(pos), expected, atol=1e-15)
    np.testing.assert_allclose(lbf.get_interpolated_velocity(pos[3]), expected[3], atol=1e-15)
    with pytest.raises(ValueError, match="'pos' must be a 3-vector"):
        lbf.get_interpolated_velocity([1.0, 2.0])


def test_interpolation_of_many_points_is_that_of_each_point_alone():
    # The stencils of eight particles at a time are built one per vector lane
    # when all eight lie in the box and have all-fluid stencils, and one by
    # one otherwise (a single point always is). A random field, so that every
    # node's weight shows: the whole array must give each point's own value,
    # bit for bit, for blocks of eight inside the box, next to a wall, at the
    # periodic edges and outside the box (periodic images).
    system, lbf = make_fluid([8, 8, 10], agrid=1.0, tau=0.1, kinematic_viscosity=1.0)
    lbf.add_boundary(cellflow.shapes.Wall(normal=[0, 0, 1], dist=1.0))
    rng = np.random.default_rng(7)
    fluid = ~np.array([[[lbf[i, j, k].is_boundary for k in range(10)] for j in range(8)]
                       for i in range(8)])
    u = rng.uniform(-0.01, 0.01, size=(8, 8, 10, 3)) * fluid[..., None]
    lbf[:, :, :].velocity = u
    inside = rng.uniform([0, 0, 3], [8, 8, 9], size=(16, 3))
    wall = rng.uniform([0, 0, 1.2], [8, 8, 2.0], size=(8, 3))
    edges = rng.uniform([7.6, 7.6, 9.6], [8.0, 8.0, 10.0], size=(8, 3))
    outside = inside[:8] + [[-8.0, 16.0, 40.0]]
    pos = np.concatenate([inside, wall, edges, outside, inside[:3]])
    together = lbf.get_interpolated_velocity(pos)
    alone = np.array([lbf.get_interpolated_velocity(x) for x in pos])
    assert np.array_equal(together, alone)
    # the images, to the rounding of the shifted positions
    np.testing.assert_allclose(together[32:40], together[:8], rtol=0, atol=1e-15)
    assert np.abs(together[:16]).min() > 0.  # every point moves
    # The moments of the touched nodes come in runs of up to eight padded
    # indices, a lane each (the edge points reach the last interior node):
    # against the trilinear sum of the node velocities, its weights
    # renormalised over the fluid nodes, in both states of the in-place
    # streaming (each reads the arrays at other offsets). 1e-17 of an 0.01
    # velocity: the two sum in different orders.
    shape = np.array([8, 8, 10])
    for _ in range(2):
        node_u = np.asarray(lbf[:, :, :].velocity)
        low = np.floor(pos - 0.5).astype(int)
        frac = pos - 0.5 - low
        expected, total = np.zeros_like(pos), np.zeros(len(pos))
        for corner in np.ndindex(2, 2, 2):
            node = tuple(((low + corner) % shape).T)
            weight = np.prod(np.where(corner, frac, 1 - frac), axis=1) * fluid[node]
            expected += weight[:, None] * node_u[node]
            total += weight
        expected /= total[:, None]
        np.testing.assert_allclose(lbf.get_interpolated_velocity(pos), expected, rtol=0,
                                   atol=1e-17)
        system.integrator.run(1)


def test_parameters_near_the_limits_of_the_scheme_warn():
    import warnings
    from cellflow.lb import LBAccuracyWarning
    with pytest.warns(LBAccuracyWarning, match=r"= 0.0005 < 1e-3.*relaxation time 3 nu_lu \+ 1/2 = 0.5015"):
        cellflow.lb.LBFluid(agrid=1.0, tau=1.0, density=1.0, kinematic_viscosity=5e-4)
    # u_max = 0.3 lattice units is reached after 0.3 rho / (f tau) = 30 steps
    with pytest.warns(LBAccuracyWarning, match="after 30 steps"):
        cellflow.lb.LBFluid(agrid=1.0, tau=1.0, density=1.0, kinematic_viscosity=0.1,
                            ext_force_density=[0.01, 0, 0])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the ordinary range is quiet
        cellflow.lb.LBFluid(agrid=1.0, tau=1.0, density=1.0, kinematic_viscosity=1e-3,
                            ext_force_density=[0.003, 0, 0])  # 100 steps
