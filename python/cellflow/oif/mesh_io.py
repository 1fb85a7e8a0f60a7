"""Reading, checking and writing membrane meshes.

File format (ESPResSo's object-in-fluid): the nodes file has one ``x y z``
per line, the triangles file one ``i j k`` per line (0-based node indices).
Blank lines and lines starting with ``#`` are skipped. Every problem is
reported with the file and line it comes from.
"""

import os

import numpy as np

from .. import _cellflow
from .._atomic import atomic_write_text
from .._params import ParameterError


class MeshError(ParameterError):
    """A mesh file or array that is not a valid closed surface."""


def _read_rows(path, kind):
    """Rows of 3 numbers and their 1-based line numbers."""
    rows, lines = [], []
    try:
        with open(path, "rb") as f:
            data = f.read()
    except OSError as e:
        raise MeshError(f"cannot read mesh file {path}: {e.strerror}") from None
    try:
        text = data.decode("utf-8").splitlines()
    except UnicodeDecodeError as e:
        line = data.count(b"\n", 0, e.start) + 1
        raise MeshError(f"{path}:{line}: not a text file (byte {data[e.start]:#04x} is not "
                        f"UTF-8)") from None
    for number, line in enumerate(text, start=1):
        stripped = line.strip()
        if not stripped or stripped.startswith("#"):
            continue
        fields = stripped.split()
        if len(fields) != 3:
            raise MeshError(f"{path}:{number}: expected 3 {kind}, found {len(fields)}: {stripped!r}")
        try:
            if kind == "node indices":
                values = [int(x) for x in fields]
            else:
                values = [float(x) for x in fields]
        except ValueError:
            raise MeshError(f"{path}:{number}: expected 3 {kind}: {stripped!r}") from None
        if kind == "node indices" and not all(0 <= v < 2**31 for v in values):
            raise MeshError(f"{path}:{number}: node index out of range: {stripped!r}")
        if kind == "coordinates" and not all(np.isfinite(values)):
            raise MeshError(f"{path}:{number}: non-finite coordinate: {stripped!r}")
        rows.append(values)
        lines.append(number)
    if not rows:
        raise MeshError(f"{path}: the file has no {kind}")
    return rows, lines


def read_mesh(nodes_file, triangles_file):
    """Read a mesh; returns ``(nodes, triangles, node_lines, triangle_lines)``."""
    nodes, node_lines = _read_rows(os.fspath(nodes_file), "coordinates")
    triangles, triangle_lines = _read_rows(os.fspath(triangles_file), "node indices")
    return (np.array(nodes, dtype=float), np.array(triangles, dtype=np.int64),
            node_lines, triangle_lines)


def validate_mesh(nodes, triangles, fix_orientation=True, source=None):
    """Check a mesh and orient it outward.

    A consistently oriented mesh is accepted in either orientation: an inward
    one (ESPResSo's convention for its OIF mesh files) has all its triangles
    flipped. ``fix_orientation`` decides what happens to a mesh whose
    triangles disagree with their neighbours: True repairs it, False rejects
    it. Returns ``(triangles, n_flipped)``. Raises :class:`MeshError` listing
    the first problems (with file and line when ``source`` is
    ``(nodes_file, triangles_file, node_lines, triangle_lines)``).
    """
    nodes = np.ascontiguousarray(nodes, dtype=float)
    raw = np.asarray(triangles)
    if raw.dtype.kind == "f" and not np.all(np.mod(raw, 1) == 0):
        raise MeshError("mesh: 'triangles' must hold integer node indices")
    triangles = np.ascontiguousarray(raw, dtype=np.int64)
    if nodes.ndim != 2 or nodes.shape[1] != 3:
        raise MeshError(f"mesh: 'nodes' must be an (n, 3) array (got shape {nodes.shape})")
    if triangles.ndim != 2 or triangles.shape[1] != 3:
        raise MeshError(f"mesh: 'triangles' must be an (m, 3) array (got shape {triangles.shape})")
    problems = _cellflow.check_mesh(nodes, triangles)
    # p = (message, triangle, node, orientation): the global sign has no triangle
    fatal = [p for p in problems if not p[3] or (p[1] >= 0 and not fix_orientation)]
    if fatal:
        raise MeshError(_describe(fatal, source))
    flipped = 0
    if problems:
        triangles, flipped = _cellflow.orient_outward(nodes, triangles)
    return np.asarray(triangles, dtype=np.int64), flipped


def _describe(problems, source):
    shown = []
    for message, triangle, node, _ in problems[:5]:
        where = "mesh"
        if source is not None:
            nodes_file, triangles_file, node_lines, triangle_lines = source
            if triangle >= 0:
                where = f"{triangles_file}:{triangle_lines[triangle]}"
            elif node >= 0:
                where = f"{nodes_file}:{node_lines[node]}"
            else:
                where = f"{triangles_file}"
        shown.append(f"{where}: {message}")
    more = f"\n  ... and {len(problems) - 5} more" if len(problems) > 5 else ""
    return "invalid mesh:\n  " + "\n  ".join(shown) + more


def write_vtk_polydata(path, points, triangles, point_data=None):
    """Legacy ASCII VTK polydata (ParaView opens it) with optional point data:
    ``point_data`` maps names to (n,) scalars or (n, 3) vectors. Under MPI,
    rank 0 writes (collective, see :mod:`cellflow.mpi`)."""
    from .. import mpi
    mpi.on_root(_write_vtk_polydata, path, points, triangles, point_data)


def _write_vtk_polydata(path, points, triangles, point_data):
    points = np.asarray(points, dtype=float)
    triangles = np.asarray(triangles, dtype=int)
    out = ["# vtk DataFile Version 3.0", "CellFlow membrane", "ASCII", "DATASET POLYDATA",
           f"POINTS {len(points)} double"]
    out += [f"{x:.17g} {y:.17g} {z:.17g}" for x, y, z in points]
    out.append(f"POLYGONS {len(triangles)} {4 * len(triangles)}")
    out += [f"3 {a} {b} {c}" for a, b, c in triangles]
    if point_data:
        out.append(f"POINT_DATA {len(points)}")
        for name, values in point_data.items():
            values = np.asarray(values, dtype=float)
            if values.shape == (len(points), 3):
                out.append(f"VECTORS {name} double")
                out += [f"{x:.17g} {y:.17g} {z:.17g}" for x, y, z in values]
            elif values.shape == (len(points),):
                out += [f"SCALARS {name} double 1", "LOOKUP_TABLE default"]
                out += [f"{x:.17g}" for x in values]
            else:
                raise ParameterError(f"write_vtk: point data {name!r} must have shape "
                                     f"({len(points)},) or ({len(points)}, 3), got {values.shape}")
    atomic_write_text(path, "\n".join(out) + "\n")
