"""ESPResSo 4.2's ``object_in_fluid.oif_classes`` on CellFlow's cells.

``OifCellType`` and ``OifCell`` are CellFlow's :mod:`cellflow.oif` classes
with ESPResSo's signatures and extras. The membrane forces are CellFlow's
core ones (the same formulas as ESPResSo's C++ core). ``mesh`` is ESPResSo's
view of the mesh: points, edges, triangles (in ESPResSo's orientation, the
normal of (A, B, C) pointing inward) and bending angles, which
``elastic_forces`` and the output methods use.

Differences (see ``doc/espresso.md``): in ESPResSo the cell's particle type
is also its molecule id, and the global area and volume are summed per
molecule id, so cells sharing a type act as one; here every cell is its own
object whatever its type.
"""

import numpy as np

from cellflow import oif as _cf
from cellflow import mpi
from cellflow._atomic import atomic_write_text
from .oif_utils import (angle_btw_triangles, area_triangle, custom_str, get_triangle_normal, norm,
                        oif_calc_bending_force, oif_calc_global_area_force,
                        oif_calc_local_area_force, oif_calc_stretching_force,
                        oif_calc_volume_force, polydata_text, vec_distance)


class FixedPoint:
    """A node of a template mesh."""

    def __init__(self, pos, id):
        self.x, self.y, self.z = (float(c) for c in pos)
        self.id = int(id)

    def get_pos(self):
        return np.array([self.x, self.y, self.z])

    def get_id(self):
        return self.id


class PartPoint:
    """A node of a cell: ``part`` is its particle (``part_id`` its id), ``id``
    its index in the mesh."""

    def __init__(self, part, id, part_id):
        self.part = part
        self.id = int(id)
        self.part_id = int(part_id)

    def get_pos(self):
        return self.part.pos

    def get_vel(self):
        return self.part.v

    def get_mass(self):
        return self.part.mass

    def get_type(self):
        return self.part.type

    def get_force(self):
        return self.part.f

    def set_pos(self, pos):
        self.part.pos = pos

    def set_vel(self, vel):
        self.part.v = vel

    def set_force(self, force):
        self.part.ext_force = force

    def kill_motion(self):
        self.part.fix = [True, True, True]

    def unkill_motion(self):
        self.part.fix = [False, False, False]


class Edge:
    def __init__(self, A, B):
        self.A, self.B = A, B

    def length(self):
        return vec_distance(self.A.get_pos(), self.B.get_pos())


class Triangle:
    def __init__(self, A, B, C):
        self.A, self.B, self.C = A, B, C

    def area(self):
        return area_triangle(self.A.get_pos(), self.B.get_pos(), self.C.get_pos())


class Angle:
    """The bending hinge of edge B-C between triangles (B, A, C) and (B, C, D)."""

    def __init__(self, A, B, C, D):
        self.A, self.B, self.C, self.D = A, B, C, D

    def size(self):
        return angle_btw_triangles(self.A.get_pos(), self.B.get_pos(), self.C.get_pos(),
                                   self.D.get_pos())


class ThreeNeighbors:
    """ESPResSo's three neighbours of a node for its outward normal. The layer
    does not choose them (ESPResSo needs them for membrane_collision, which
    CellFlow does not have); ``outer_normal`` says so instead of returning
    the zero vector of ESPResSo's placeholder (A, A, A)."""

    def __init__(self, A, B, C):
        self.A, self.B, self.C = A, B, C

    def outer_normal(self):
        from espressomd._features import unsupported
        raise unsupported("ThreeNeighbors.outer_normal", "CellFlow's meshes are oriented "
                          "outward; use the triangles' normals")


class Mesh:
    """ESPResSo's mesh structure over ``points`` (FixedPoints or PartPoints)
    and triangles given as node indices in ESPResSo's orientation. Edges and
    angles are built in ESPResSo's order."""

    def __init__(self, points, triangles, system=None):
        self.system = system
        self.points = list(points)
        self.triangles = [Triangle(*(self.points[i] for i in t)) for t in triangles]
        self.edges, seen = [], set()
        for a, b, c in triangles:
            for i, j in ((a, b), (b, c), (a, c)):
                if (i, j) not in seen and (j, i) not in seen:
                    seen.add((i, j))
                    self.edges.append((i, j))
        by_node = {}
        for k, t in enumerate(triangles):
            for i in t:
                by_node.setdefault(int(i), []).append(k)
        self.angles = []
        for pa, pb in self.edges:
            first, second = [k for k in by_node[pa] if pb in triangles[k]][:2]
            pc = [i for i in triangles[first] if i not in (pa, pb)][0]
            pd = [i for i in triangles[second] if i not in (pa, pb)][0]
            t = list(triangles[first])
            if t[(t.index(pa) + 1) % 3] == pb:   # the first runs pa -> pb -> pc
                pc, pd = pd, pc
            self.angles.append(Angle(*(self.points[i] for i in (pc, pa, pb, pd))))
        self.edges = [Edge(self.points[i], self.points[j]) for i, j in self.edges]
        self.neighbors = [ThreeNeighbors(p, p, p) for p in self.points]

    def get_n_nodes(self):
        return len(self.points)

    def get_n_triangles(self):
        return len(self.triangles)

    def get_n_edges(self):
        return len(self.edges)

    def surface(self):
        return sum(t.area() for t in self.triangles)

    def volume(self):
        """ESPResSo's formula: positive for inward normals."""
        v = 0.0
        for t in self.triangles:
            a, b, c = t.A.get_pos(), t.B.get_pos(), t.C.get_pos()
            n = get_triangle_normal(a, b, c)
            v -= 0.5 * n[2] * (a[2] + b[2] + c[2]) / 3.0
        return v

    def output_mesh_triangles(self, triangles_file=None):
        if triangles_file is None:
            raise ValueError("output_mesh_triangles: give 'triangles_file'")
        atomic_write_text(triangles_file, "".join(f"{t.A.id} {t.B.id} {t.C.id}\n"
                                                  for t in self.triangles))
        return 0


def _espresso_triangles(cellflow_triangles):
    """CellFlow keeps triangles outward; ESPResSo's files and views run inward."""
    return np.asarray(cellflow_triangles)[:, [0, 2, 1]].tolist()


class OifCellType(_cf.OifCellType):
    """``OifCellType(nodes_file=, triangles_file=, system=, resize=, ks=, kslin=,
    kb=, kal=, kag=, kv=, kvisc=, normal=, check_orientation=)``.

    The mesh files are read in ESPResSo's convention (normals inward, as in
    its ``sphere393*.dat`` and ``rbc374*.dat``); a consistent mesh of either
    orientation is accepted, ``check_orientation`` decides whether single
    inconsistent triangles are repaired (True) or rejected (False).
    """

    def __init__(self, nodes_file="", triangles_file="", system=None, resize=(1.0, 1.0, 1.0),
                 ks=0.0, kslin=0.0, kb=0.0, kal=0.0, kag=0.0, kv=0.0, kvisc=0.0, normal=False,
                 check_orientation=True):
        if ks != 0.0 and kslin != 0.0:
            raise ValueError("OifCellType: Cannot use linear and nonlinear stretching at the "
                             "same time ('ks' and 'kslin')")
        super().__init__(system=system, nodes_file=nodes_file, triangles_file=triangles_file,
                         resize=resize, ks=ks, kslin=kslin, kb=kb, kal=kal, kag=kag, kv=kv,
                         kvisc=kvisc, normal=normal, check_orientation=check_orientation)
        self.nodes_file, self.triangles_file = nodes_file, triangles_file
        self.resize, self.normal = resize, normal
        self.ks, self.kslin, self.kb, self.kal = ks, kslin, kb, kal
        self.kag, self.kv, self.kvisc = kag, kv, kvisc
        self.mesh = Mesh([FixedPoint(p, i) for i, p in enumerate(self.mesh_nodes)],
                         _espresso_triangles(self.mesh_triangles), system)

    def print_info(self):
        print("\nThe following OifCellType was created: ")
        print("\t nodes_file: " + self.nodes_file)
        print("\t triangles_file: " + self.triangles_file)
        print("\t n_nodes: " + str(self.mesh.get_n_nodes()))
        print("\t n_triangles: " + str(self.mesh.get_n_triangles()))
        print("\t n_edges: " + str(self.mesh.get_n_edges()))
        for name in ("ks", "kslin", "kb", "kal", "kag", "kv", "kvisc"):
            print(f"\t {name}: " + custom_str(getattr(self, name)))
        print("\t normal: " + str(self.normal))
        print("\t resize: " + str(self.resize))
        print(" ")


class OifCell(_cf.OifCell):
    """``OifCell(cell_type=, origin=, particle_type=, particle_mass=1.0, rotate=None)``;
    ``rotate`` are ESPResSo's angles about x, then y, then z."""

    def __init__(self, cell_type=None, origin=None, particle_type=None, particle_mass=1.0,
                 rotate=None):
        super().__init__(cell_type=cell_type, origin=origin, particle_type=particle_type,
                         particle_mass=particle_mass, rotate=rotate)
        system = cell_type.system
        system.max_oif_objects += 1
        self.particle_mass, self.particle_type = particle_mass, particle_type
        self.origin, self.rotate = origin, rotate
        self.nodes.mol_id = particle_type   # ESPResSo's mol_id is the particle type
        points = [PartPoint(system.part.by_id(pid), k, pid) for k, pid in enumerate(self.nodes.id)]
        self.mesh = Mesh(points, _espresso_triangles(self.mesh_triangles), system)

    def get_approx_origin(self):
        ids = [0]
        pos = self.cell_type.mesh_nodes
        for axis in range(3):
            ids += [int(np.argmin(pos[:, axis])), int(np.argmax(pos[:, axis]))]
        return self.nodes.pos[ids[1:] + [0]].mean(axis=0)

    def set_origin(self, new_origin=(0.0, 0.0, 0.0)):
        super().set_origin(new_origin)

    def set_velocity(self, new_velocity=(0.0, 0.0, 0.0)):
        super().set_velocity(new_velocity)

    def set_force(self, new_force=(0.0, 0.0, 0.0)):
        super().set_force(new_force)

    # --- output in ESPResSo's formats -------------------------------------------
    def _vtk(self, file_name, pos):
        if file_name is None:
            raise ValueError("OifCell: give 'file_name'")
        cells = [(t.A.id, t.B.id, t.C.id) for t in self.mesh.triangles]
        atomic_write_text(file_name, polydata_text(pos, "TRIANGLE_STRIPS", cells, custom_str))

    def output_vtk_pos(self, file_name=None):
        self._vtk(file_name, self.nodes.pos)

    def output_vtk_pos_folded(self, file_name=None):
        box = self.system.box_l
        self._vtk(file_name, self.nodes.pos - np.floor(self.get_origin() / box) * box)

    def append_point_data_to_vtk(self, file_name=None, data_name=None, data=None,
                                 first_append=None):
        if file_name is None or data_name is None or data is None or first_append is None:
            raise ValueError("append_point_data_to_vtk: give 'file_name', 'data_name', "
                             "'data' and 'first_append'")
        if len(data) != self.get_n_nodes():
            raise ValueError(f"append_point_data_to_vtk: 'data' must have one value per node "
                             f"({self.get_n_nodes()}, got {len(data)})")
        text = (f"POINT_DATA {self.get_n_nodes()}\n" if first_append else "") + \
            f"SCALARS {data_name} float 1\nLOOKUP_TABLE default\n" + \
            "".join(f"{data[p.id]}\n" for p in self.mesh.points)

        def append():
            with open(file_name, "a") as f:
                f.write(text)
        mpi.on_root(append)  # rank 0 writes (see cellflow.mpi)

    def output_raw_data(self, file_name=None, data=None):
        if file_name is None or data is None:
            raise ValueError("output_raw_data: give 'file_name' and 'data'")
        atomic_write_text(file_name, "".join(" ".join(map(str, np.atleast_1d(data[p.id])))
                                             + "\n" for p in self.mesh.points))

    def output_mesh_points(self, file_name=None):
        if file_name is None:
            raise ValueError("output_mesh_points: give 'file_name'")
        rel = self.nodes.pos - self.get_origin()
        atomic_write_text(file_name, "".join(" ".join(custom_str(c) for c in p) + "\n"
                                             for p in rel))

    def set_mesh_points(self, file_name=None):
        if file_name is None:
            raise ValueError("set_mesh_points: give 'file_name'")
        rel = np.loadtxt(file_name, ndmin=2)
        if rel.shape != (self.get_n_nodes(), 3):
            raise ValueError(f"set_mesh_points: {file_name} must hold {self.get_n_nodes()} "
                             f"lines of 'x y z' (got shape {rel.shape})")
        self.nodes.pos = rel + self.get_origin()

    def print_info(self):
        print("\nThe following OifCell was created: ")
        print("\t particle_mass: " + custom_str(self.particle_mass))
        print("\t particle_type: " + str(self.particle_type))
        print("\t rotate: " + str(self.rotate))
        print("\t origin: " + " ".join(str(c) for c in self.get_origin()))

    # --- ESPResSo's elastic-force diagnostics ---------------------------------------
    def elastic_forces(self, el_forces=(0, 0, 0, 0, 0, 0), f_metric=(0, 0, 0, 0, 0, 0),
                       vtk_file=None, raw_data_file=None):
        """ESPResSo's diagnostics, in its order (ks, kb, kal, kag, kv, total):
        per node, the forces of its Python formulas (``oif_utils``) against
        the template's geometry; ``f_metric[i] = 1`` returns sum_nodes |F_i|.
        ``el_forces[i] = 1`` writes |F_i| per node to ``vtk_file`` or the
        vectors to ``raw_data_file`` (one force only). Returns the six
        metrics (0 where not asked), or 0 if no metric is asked."""
        for name, flags in (("el_forces", el_forces), ("f_metric", f_metric)):
            if len(flags) != 6 or any(f not in (0, 1) for f in flags):
                raise ValueError(f"OifCell.elastic_forces: '{name}' must be six 0s and 1s "
                                 f"(ks, kb, kal, kag, kv, total)")
        if vtk_file is not None and sum(el_forces) == 0:
            raise ValueError("OifCell.elastic_forces: the option el_forces was not used; "
                             "nothing to write to vtk_file")
        if raw_data_file is not None and sum(el_forces) != 1:
            raise ValueError("OifCell.elastic_forces: exactly one el_force can be written to "
                             "raw_data_file")
        want = [bool(el_forces[i] or f_metric[i] or el_forces[5] or f_metric[5])
                for i in range(5)]
        n = self.get_n_nodes()
        forces = [np.zeros((n, 3)) for _ in range(5)]
        ref = self.cell_type.mesh.points
        ct = self.cell_type
        mesh = self.mesh
        if want[0]:
            for e in mesh.edges:
                f = oif_calc_stretching_force(
                    ct.ks, e.A.get_pos(), e.B.get_pos(),
                    vec_distance(ref[e.A.id].get_pos(), ref[e.B.id].get_pos()), e.length())
                forces[0][e.A.id] += f
                forces[0][e.B.id] -= f
        if want[1]:
            for a in mesh.angles:
                phi0 = angle_btw_triangles(*(ref[p.id].get_pos() for p in (a.A, a.B, a.C, a.D)))
                f = oif_calc_bending_force(ct.kb, a.A.get_pos(), a.B.get_pos(), a.C.get_pos(),
                                           a.D.get_pos(), phi0, a.size())
                f1, f2 = np.array(f[:3]), np.array(f[3:])
                forces[1][a.A.id] += f1
                forces[1][a.B.id] -= 0.5 * f1 + 0.5 * f2
                forces[1][a.C.id] -= 0.5 * f1 + 0.5 * f2
                forces[1][a.D.id] += f2
        if want[2]:
            for t in mesh.triangles:
                a0 = area_triangle(*(ref[p.id].get_pos() for p in (t.A, t.B, t.C)))
                f = oif_calc_local_area_force(ct.kal, t.A.get_pos(), t.B.get_pos(),
                                              t.C.get_pos(), a0, t.area())
                for k, p in enumerate((t.A, t.B, t.C)):
                    forces[2][p.id] += f[3 * k:3 * k + 3]
        if want[3]:
            s, s0 = mesh.surface(), ct.mesh.surface()
            for t in mesh.triangles:
                f = oif_calc_global_area_force(ct.kag, t.A.get_pos(), t.B.get_pos(),
                                               t.C.get_pos(), s0, s)
                for k, p in enumerate((t.A, t.B, t.C)):
                    forces[3][p.id] += f[3 * k:3 * k + 3]
        if want[4]:
            v, v0 = mesh.volume(), ct.mesh.volume()
            for t in mesh.triangles:
                f = oif_calc_volume_force(ct.kv, t.A.get_pos(), t.B.get_pos(), t.C.get_pos(),
                                          v0, v)
                for p in (t.A, t.B, t.C):
                    forces[4][p.id] += f
        forces.append(sum(forces))
        norms = [np.linalg.norm(f, axis=1) for f in forces]
        if vtk_file is not None:
            self.output_vtk_pos_folded(vtk_file)
            first = True
            for i, name in enumerate(("ks", "kb", "kal", "kag", "kav", "total")):
                if el_forces[i]:
                    self.append_point_data_to_vtk(vtk_file, f"{name}_f_metric", norms[i], first)
                    first = False
        if raw_data_file is not None:
            self.output_raw_data(raw_data_file, forces[list(el_forces).index(1)])
        if sum(f_metric) == 0:
            return 0
        return [float(norms[i].sum()) if f_metric[i] else 0.0 for i in range(6)]
