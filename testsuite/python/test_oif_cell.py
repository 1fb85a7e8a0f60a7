"""OifCellType / OifCell: mesh loading, elastic behaviour of a free cell,
rigid-body motion, several cells, output."""

import math
import os

import numpy as np
import pytest

import cellflow
from cellflow.oif import MeshError, OifCell, OifCellType, meshes

SHARED = os.path.join(os.environ.get("CELLFLOW_SOURCE_DIR", "."), "..", "shared", "meshes")
PAPER = dict(ks=1.0, kb=0.5, kal=0.2, kag=5.0, kv=10.0)  # the paper's reference sphere


def make_cell(mesh=None, box=40.0, mass=0.25, origin=None, **moduli):
    system = cellflow.System(box_l=[box] * 3, time_step=0.1)
    cell_type = OifCellType(system=system, mesh=mesh or meshes.sphere(162, 4.0),
                            **(moduli or PAPER))
    cell = OifCell(cell_type=cell_type, particle_type=0,
                   origin=origin if origin is not None else [box / 2] * 3, particle_mass=mass)
    return system, cell_type, cell


@pytest.mark.skipif(not os.path.isdir(SHARED), reason="../shared/meshes not available")
def test_paper_sphere_loads_and_is_turned_outward():
    system = cellflow.System(box_l=[40] * 3, time_step=0.1)
    ct = OifCellType(system=system, nodes_file=os.path.join(SHARED, "sphere393nodes.dat"),
                     triangles_file=os.path.join(SHARED, "sphere393triangles.dat"), **PAPER)
    # stored inward (README of ../shared/meshes): every triangle is flipped
    assert ct.flipped_triangles == 782
    # surface and volume as documented there (4 significant digits given)
    assert ct.surface == pytest.approx(199.27, abs=0.005)
    assert ct.volume == pytest.approx(263.81, abs=0.005)
    # check_orientation=False (ESPResSo's scripts load these files so) only
    # forbids repairs of single triangles: the consistent mesh is flipped too
    strict = OifCellType(system=system, nodes_file=os.path.join(SHARED, "sphere393nodes.dat"),
                         triangles_file=os.path.join(SHARED, "sphere393triangles.dat"),
                         check_orientation=False, **PAPER)
    assert strict.flipped_triangles == 782
    np.testing.assert_array_equal(strict.mesh_triangles, ct.mesh_triangles)
    assert strict.volume == pytest.approx(263.81, abs=0.005)


def test_resize_and_reference_geometry():
    system = cellflow.System(box_l=[40] * 3, time_step=0.1)
    nodes, triangles = meshes.sphere(162, 1.0)
    ct = OifCellType(system=system, mesh=(nodes, triangles), resize=[2.0, 2.0, 3.0])
    assert np.allclose(ct.mesh_nodes, nodes * [2.0, 2.0, 3.0])
    props = meshes.mesh_properties(nodes * [2, 2, 3], triangles)
    assert ct.volume == pytest.approx(props["volume"], rel=1e-12)
    assert ct.surface == pytest.approx(props["surface"], rel=1e-12)


def test_free_cell_under_uniform_force_moves_rigidly():
    # Newton for the whole cell: M a = F with constant F gives v = F t / M
    # exactly under velocity Verlet; the internal forces cancel (to round-off)
    # and the shape stays the reference shape.
    system, ct, cell = make_cell()
    force = np.array([0.5, -0.2, 0.1])
    cell.set_total_force(force)
    start = cell.get_origin()
    steps = 200
    system.integrator.run(steps)
    t = steps * system.time_step
    mass = 0.25 * cell.get_n_nodes()
    assert np.allclose(cell.get_velocity(), force * t / mass, rtol=1e-12, atol=1e-15)
    assert np.allclose(cell.get_origin() - start, 0.5 * force / mass * t ** 2, rtol=1e-10)
    assert cell.volume() == pytest.approx(ct.volume, rel=1e-12)
    assert np.abs(cell.elastic_forces()).max() < 1e-10


def test_set_force_is_per_node_as_in_espresso():
    system, ct, cell = make_cell()
    cell.set_force([1e-3, 0, 0])
    assert np.allclose(cell.nodes.ext_force.sum(axis=0), [1e-3 * cell.get_n_nodes(), 0, 0])
    cell.set_total_force([1e-3, 0, 0])
    assert np.allclose(cell.nodes.ext_force.sum(axis=0), [1e-3, 0, 0])


def test_deformed_cell_has_no_net_elastic_force_or_torque():
    system, ct, cell = make_cell()
    rng = np.random.default_rng(1)
    cell.nodes.pos = cell.nodes.pos * [1.2, 0.9, 1.0] + rng.normal(0, 0.1, (cell.get_n_nodes(), 3))
    f = cell.elastic_forces()
    r = cell.nodes.pos - cell.get_origin()
    scale = np.abs(f).sum()
    assert scale > 1.0
    # sums of O(scale) terms: round-off 1e-12 relative (lever arm ~4 for the torque)
    assert np.linalg.norm(f.sum(axis=0)) < 1e-12 * scale
    assert np.linalg.norm(np.cross(r, f).sum(axis=0)) < 4e-12 * scale


def test_cells_computed_in_batches_get_each_cells_own_forces():
    # The system computes runs of eight cells of one type together, one per
    # vector lane (kernels.hpp); each lane must give the forces that the cell
    # alone gets (cell.elastic_forces(), the one-cell loop) bit for bit. Runs:
    # 11 cells of one type (a batch and three alone), 9 of another (a batch
    # and one), then 8 of the first (a batch), with every term on: kvisc
    # reads the velocities, and the second type has the gradient area forces
    # and the linear springs.
    system = cellflow.System(box_l=[200.0] * 3, time_step=0.1)
    rbc = OifCellType(system=system, mesh=meshes.red_blood_cell(374, 7.82), ks=0.006, kb=0.008,
                      kal=0.001, kag=0.5, kv=0.9, kvisc=0.3)
    sphere = OifCellType(system=system, mesh=meshes.sphere(162, 3.0), kslin=0.02, kb=0.01,
                         kal=0.05, kag=1.0, kv=1.0, area_forces="gradient")
    rng = np.random.default_rng(5)
    types = [rbc] * 11 + [sphere] * 9 + [rbc] * 8
    cells = [OifCell(cell_type=t, particle_type=0, particle_mass=1.0,
                     origin=[10.0 + 9.0 * (i % 20), 20.0 + 10 * (i // 20), 100.0],
                     rotate=rng.uniform(0, 6.28, 3)) for i, t in enumerate(types)]
    p = system.part.all()
    p.pos = p.pos + rng.normal(0, 0.1, (len(p), 3))
    p.v = rng.normal(0, 0.05, (len(p), 3))
    system.integrator.run(0)
    forces = p.f
    start = 0
    for cell in cells:
        own = cell.elastic_forces()
        assert np.abs(own).max() > 1e-3  # every cell is deformed
        np.testing.assert_array_equal(forces[start:start + len(own)], own)
        start += len(own)


@pytest.mark.parametrize("stretch", [(1.25, 0.9, 0.9), (0.8, 1.1, 1.1)])
def test_stretched_or_squashed_cell_relaxes_to_its_reference_shape(stretch):
    # Damped relaxation (Langevin, kT = 0) from an affine deformation of 10-25%.
    # The elastic energy has its minimum at the reference shape (up to rigid
    # motion), so every node must come back: we compare the distances of the
    # nodes from the centre with the reference ones. Measured: the largest
    # deviation is 1e-3 after 1000 steps and decays by ~0.6% per step (1e-13
    # after 5000), so after 3000 steps it is ~1e-8; the bound is 1e-6 radii.
    system, ct, cell = make_cell(mass=1.0)
    cell.nodes.pos = (cell.nodes.pos - 20.0) * stretch + 20.0
    v_deformed = cell.volume()
    assert abs(v_deformed / ct.volume - 1) > 0.01
    system.thermostat.set_langevin(kT=0.0, gamma=1.0)
    system.integrator.run(3000)
    ref = np.linalg.norm(ct.mesh_nodes - ct.mesh_nodes.mean(axis=0), axis=1)
    now = np.linalg.norm(cell.nodes.pos - cell.get_origin(), axis=1)
    assert np.abs(now - ref).max() < 1e-6 * 4.0
    assert cell.volume() == pytest.approx(ct.volume, rel=1e-6)
    assert cell.surface() == pytest.approx(ct.surface, rel=1e-6)


def test_squeezed_cell_keeps_volume_and_surface():
    # Forces of 0.05 (paper units: 50 pN) pull 10 nodes at each pole apart:
    # the cell stretches by ~11% (length/width - 1) while kv = 10 and kag = 5
    # hold volume and surface. Measured: dV/V0 = 4.1e-5, dS/S0 = 1.76e-3
    # (the surface must grow a little, a prolate shape of the same volume has
    # more surface). Bounds: dV/V0 < 5e-4 and dS/S0 < 5e-3, and the cell must
    # really be deformed (elongation > 5%).
    system, ct, cell = make_cell(mass=1.0)
    x = cell.nodes.pos[:, 0] - 20.0
    order = np.argsort(x)
    ext = np.zeros((cell.get_n_nodes(), 3))
    ext[order[:10], 0] = -0.05
    ext[order[-10:], 0] = 0.05
    cell.nodes.ext_force = ext
    system.thermostat.set_langevin(kT=0.0, gamma=1.0)
    system.integrator.run(5000)
    b = cell.pos_bounds()
    elongation = (b[1] - b[0]) / (b[3] - b[2]) - 1.0
    dv = cell.volume() / ct.volume - 1.0
    ds = cell.surface() / ct.surface - 1.0
    assert elongation > 0.05, elongation
    assert abs(dv) < 5e-4, f"volume change {dv:.2e}, surface change {ds:.2e}"
    assert 0 < ds < 5e-3, f"volume change {dv:.2e}, surface change {ds:.2e}"


def test_several_cells_of_several_types_share_a_particle_type():
    system = cellflow.System(box_l=[60] * 3, time_step=0.1)
    sphere = OifCellType(system=system, mesh=meshes.sphere(42, 3.0), ks=1.0)
    rbc = OifCellType(system=system, mesh=meshes.red_blood_cell(141), ks=1.0, kv=10.0)
    cells = [OifCell(cell_type=t, particle_type=0, origin=o)
             for t, o in ((sphere, [10, 10, 10]), (rbc, [30, 30, 30]), (sphere, [50, 50, 50]))]
    assert [c.cell_id for c in cells] == [0, 1, 2]
    assert system.cells == cells
    ids = np.concatenate([c.nodes.id for c in cells])
    assert len(np.unique(ids)) == 42 + 141 + 42 == len(system.part)
    for c in cells:
        assert np.all(c.nodes.cell == c.cell_id)
        assert np.all(c.nodes.type == 0)
    assert np.allclose(cells[1].nodes.pos, rbc.mesh_nodes + 30.0, rtol=0, atol=1e-12)


def test_rotation_turns_the_mesh():
    system = cellflow.System(box_l=[40] * 3, time_step=0.1)
    ct = OifCellType(system=system, mesh=meshes.ellipsoid((6.0, 3.0, 2.0), 200))
    plain = OifCell(cell_type=ct, particle_type=0, origin=[20] * 3)
    turned = OifCell(cell_type=ct, particle_type=0, origin=[20] * 3, rotate=[0, 0, math.pi / 2])
    # a quarter turn about z maps (x, y, z) to (-y, x, z)
    rel = plain.nodes.pos - 20.0
    assert np.allclose(turned.nodes.pos - 20.0, np.column_stack([-rel[:, 1], rel[:, 0], rel[:, 2]]),
                       atol=1e-12)
    # rotations about x, then y, then z (ESPResSo's order): Rz Ry Rx
    both = OifCell(cell_type=ct, particle_type=0, origin=[20] * 3, rotate=[math.pi / 2, 0, math.pi / 2])
    # Rx(90): (x, y, z) -> (x, -z, y); then Rz(90): -> (z, x, y)
    assert np.allclose(both.nodes.pos - 20.0, np.column_stack([rel[:, 2], rel[:, 0], rel[:, 1]]),
                       atol=1e-12)


def test_kill_and_unkill_motion():
    system, ct, cell = make_cell()
    cell.set_total_force([1.0, 0, 0])
    cell.kill_motion()
    before = cell.nodes.pos
    system.integrator.run(50)
    assert np.array_equal(cell.nodes.pos, before)
    cell.unkill_motion()
    system.integrator.run(50)
    assert cell.get_origin()[0] > before[:, 0].mean() + 1e-3


def test_diameter_surface_volume_of_a_sphere_mesh():
    system, ct, cell = make_cell(mesh=meshes.sphere(393, 4.0))
    assert cell.diameter() == pytest.approx(8.0, rel=2e-3)
    # inscribed polyhedron: a little below 4 pi r^2 and 4/3 pi r^3
    assert 0.98 < cell.surface() / (4 * math.pi * 16) < 1.0
    assert 0.97 < cell.volume() / (4 / 3 * math.pi * 64) < 1.0


def test_vtk_output_opens_in_vtk(tmp_path):
    vtk = pytest.importorskip("vtk")
    system, ct, cell = make_cell(origin=[45.0, 20.0, 20.0])
    path = tmp_path / "cell.vtk"
    cell.output_vtk_pos(path, point_data={"force": cell.elastic_forces(),
                                          "strain": cell.local_strain()})
    reader = vtk.vtkPolyDataReader()
    reader.SetFileName(str(path))
    reader.Update()
    poly = reader.GetOutput()
    assert poly.GetNumberOfPoints() == cell.get_n_nodes()
    assert poly.GetNumberOfCells() == len(ct.mesh_triangles)
    assert poly.GetPointData().GetArray("strain").GetNumberOfTuples() == cell.get_n_nodes()
    p0 = np.array(poly.GetPoint(0))
    assert np.allclose(p0, cell.nodes.pos[0])
    cell.output_vtk_pos_folded(tmp_path / "folded.vtk")
    reader.SetFileName(str(tmp_path / "folded.vtk"))
    reader.Update()
    assert 0 < reader.GetOutput().GetPoint(0)[0] < 40
    with pytest.raises(ValueError, match="point data"):
        cell.output_vtk_pos(path, point_data={"bad": np.zeros(3)})
    # the failed write left the earlier file intact
    reader.SetFileName(str(path))
    reader.Update()
    assert reader.GetOutput().GetNumberOfPoints() == cell.get_n_nodes()


# --- bad input ---------------------------------------------------------------------

def _write(path, rows):
    path.write_text("\n".join(" ".join(str(x) for x in r) for r in rows) + "\n")
    return path


@pytest.fixture
def tetra_files(tmp_path):
    # octahedron: nodes +x, -x, +y, -y, +z, -z; triangles outward
    nodes = [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)]
    tris = []
    for x in (0, 1):
        for y in (2, 3):
            for z in (4, 5):
                odd = (x + y + z) % 2 == 1  # an odd number of negative axes
                tris.append((x, z, y) if odd else (x, y, z))
    return tmp_path, nodes, tris


@pytest.mark.parametrize("change, message", [
    (lambda n, t: (n, t[:7]), r"triangles.dat:\d+: the surface is open"),
    (lambda n, t: (n, t[:2] + [(0, 1, 9)] + t[3:]), r"triangles.dat:3: triangle 2 .* out of range"),
    (lambda n, t: (n, t + [t[1]]), r"triangles.dat:9: triangle 8 .* duplicates triangle 1"),
    (lambda n, t: (n, t[:1] + [(0, 0, 1)] + t[2:]), r"triangles.dat:2: .* repeats a node"),
    (lambda n, t: (n + [(5, 5, 5)], t), r"nodes.dat:7: node 6 belongs to no triangle"),
    (lambda n, t: (n[:2] + [(1, 0, 0)] + n[3:], t),
     r"nodes.dat:3: node 2 is at the position of node 0 \(duplicate node\)"),
    (lambda n, t: (n[:4] + [(0.5, 0.5, 0.005)] + n[5:], t),
     r"triangles.dat:\d+: triangle \d+ .* has an angle of 0\.4\d+ degrees .* a sliver"),
    (lambda n, t: ([(1, 1)] + n[1:], t), r"nodes.dat:1: expected 3 coordinates, found 2"),
    (lambda n, t: (n, [("a", 1, 2)] + t[1:]), r"triangles.dat:1: expected 3 node indices"),
    (lambda n, t: (n, [(0.5, 1, 2)] + t[1:]), r"triangles.dat:1: expected 3 node indices"),
    (lambda n, t: ([("nan", 1, 1)] + n[1:], t), r"nodes.dat:1: non-finite"),
])
def test_broken_mesh_files_name_file_line_and_problem(tetra_files, change, message):
    tmp, nodes, tris = tetra_files
    n, t = change(list(nodes), list(tris))
    system = cellflow.System(box_l=[10] * 3, time_step=0.1)
    with pytest.raises(MeshError, match=message):
        OifCellType(system=system, nodes_file=_write(tmp / "nodes.dat", n),
                    triangles_file=_write(tmp / "triangles.dat", t))


def test_orientation_is_repaired_or_rejected(tetra_files):
    tmp, nodes, tris = tetra_files
    tris = [tris[0], tris[1][::-1]] + tris[2:]  # second triangle flipped
    system = cellflow.System(box_l=[10] * 3, time_step=0.1)
    files = dict(nodes_file=_write(tmp / "nodes.dat", nodes),
                 triangles_file=_write(tmp / "triangles.dat", tris))
    ct = OifCellType(system=system, **files)
    assert ct.flipped_triangles == 1 and ct.volume > 0
    with pytest.raises(MeshError, match="triangles.dat:2: inconsistent orientation"):
        OifCellType(system=system, check_orientation=False, **files)


def test_missing_and_empty_files(tmp_path):
    system = cellflow.System(box_l=[10] * 3, time_step=0.1)
    with pytest.raises(MeshError, match="cannot read mesh file .*nope.dat"):
        OifCellType(system=system, nodes_file=tmp_path / "nope.dat",
                    triangles_file=tmp_path / "nope2.dat")
    (tmp_path / "empty.dat").write_text("\n# nothing\n")
    with pytest.raises(MeshError, match="empty.dat: the file has no coordinates"):
        OifCellType(system=system, nodes_file=tmp_path / "empty.dat",
                    triangles_file=tmp_path / "empty.dat")


@pytest.mark.parametrize("kwargs, message", [
    (dict(ks=1.0, kslin=1.0), "'kslin' must be 0 when ks > 0"),
    (dict(kb=-1.0), "'kb' must be >= 0"),
    (dict(kv=float("nan")), "'kv' must be finite"),
    (dict(resize=-1.0), "'resize' must be one or three numbers > 0"),
    (dict(kss=1.0), "unknown parameter"),
    (dict(normal=1), "must be True or False"),
])
def test_cell_type_rejects_bad_parameters(kwargs, message):
    system = cellflow.System(box_l=[10] * 3, time_step=0.1)
    with pytest.raises(ValueError, match=message):
        OifCellType(system=system, mesh=meshes.sphere(42, 1.0), **kwargs)


@pytest.mark.parametrize("kwargs, message", [
    (dict(particle_mass=0.0), "'particle_mass' must be > 0"),
    (dict(particle_type=-1), "'particle_type' must be >= 0"),
    (dict(rotate=[1, 2]), "'rotate' must be three numbers"),
    (dict(origin=[1, 2, float("inf")]), "'origin' must be finite"),
])
def test_cell_rejects_bad_parameters(kwargs, message):
    system = cellflow.System(box_l=[10] * 3, time_step=0.1)
    ct = OifCellType(system=system, mesh=meshes.sphere(42, 1.0))
    args = dict(cell_type=ct, particle_type=0, origin=[5, 5, 5])
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        OifCell(**args)
    assert len(system.part) == 0 and system.cells == []


@pytest.mark.parametrize("mesh", [
    lambda: meshes.sphere(393, 4.0), lambda: meshes.spheroid(4, 1, n_nodes=130),
    lambda: meshes.spheroid(6, 10.5, n_nodes=986), lambda: meshes.red_blood_cell(374),
    lambda: meshes.ellipsoid((3.0, 2.0, 1.0), 300)])
def test_generated_meshes_pass_the_core_mesh_check(mesh):
    nodes, triangles = mesh()
    assert cellflow._cellflow.check_mesh(nodes, triangles) == []
