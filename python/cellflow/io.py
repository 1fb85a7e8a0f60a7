"""Trajectories (H5MD) and checkpoints (HDF5).

``H5mdTrajectory(system, path, every=100)`` appends positions, velocities and
forces every ``every`` steps during ``system.integrator.run``; the data go
from the C++ particle arrays to the file through the HDF5 library. Read with
h5py::

    with h5py.File("traj.h5", "r") as f:
        x = f["particles/all/position/value"][:]     # (frames, n, 3)
        t = f["particles/all/position/time"][:]      # (frames,)
        cell = f["particles/all/cell"][:]            # (n,) cell id, -1 none
        species = f["particles/all/species"][:]      # (n,) particle type
        box = f["particles/all/box/edges"][:]

Positions are unfolded (cells stay in one piece). Every frame is flushed, so
a crash keeps what was written before it; ``read_trajectory(path)`` returns
the complete frames as numpy arrays.
"""

import os

import numpy as np

from . import _cellflow, mpi
from ._hdf5 import chunk_problem, dataset_index, require_intact, stored_rows, type_problem
from ._params import ParameterError, integer


class H5mdTrajectory:
    """H5MD trajectory of all particles.

    Parameters
    ----------
    system : cellflow.System
    path : str
        The file. Its folder must exist; it is checked (and the file created)
        here, before any run.
    every : int
        Write a frame every ``every`` time steps (at steps that are multiples
        of it), starting with the current state.
    mode : {"x", "w", "a"}
        "x" (default): a new file, an existing one is an error; "w":
        overwrite; "a": append to a trajectory of the same box and particle
        number (frames at or after the current step, e.g. written after the
        checkpoint a run restarts from, are dropped first).
    """

    def __init__(self, system, path, every=100, mode="x"):
        if mode not in ("x", "w", "a"):
            raise ParameterError(f"H5mdTrajectory: 'mode' must be 'x', 'w' or 'a' (got {mode!r})")
        self.every = integer("H5mdTrajectory", "every", every, minimum=1)
        self.path = os.fspath(path)
        self._system = system
        if mode == "a":  # before HDF5 parses it (an error on every rank)
            mpi.on_root(require_intact, self.path, TrajectoryError, "trajectory")
        # rank 0 writes (see cellflow.mpi); None on the others
        self._core = mpi.on_root(_cellflow.H5mdWriter, self.path, system._core, mode == "a",
                                 mode == "w")
        try:
            self.write()  # appending drops frames from the current step on, then writes it
        except BaseException:  # no writer: do not keep the file open until collected
            mpi.on_root(lambda: self._core.close())
            raise
        system._outputs.append(self)

    @property
    def frames(self):
        """Number of frames in the file."""
        return mpi.broadcast_int(mpi.on_root(lambda: self._core.frames))

    def write(self):
        """Append the current state as one frame."""
        self._system.integrator.run(0)  # forces up to date
        self._write()

    def _write(self):
        mpi.on_root(self._write_frame)

    def _write_frame(self):
        try:
            self._core.write(self._system._core)
        except RuntimeError as e:  # HDF5 could not write: a full disk, a quota
            raise OSError(f"H5MD file {self.path}: cannot write a frame ({e}); the frames "
                          f"before it are complete") from None

    def close(self):
        """Close the file; the writer no longer writes during runs."""
        mpi.on_root(lambda: self._core.close())
        if self in self._system._outputs:
            self._system._outputs.remove(self)


class TrajectoryError(ParameterError):
    """A trajectory file that cannot be read (missing, damaged, not H5MD)."""


ELEMENTS = ("position", "velocity", "force")


def _row_readable(dset, row):
    """Whether HDF5 reads entry ``row`` (along the first axis) of ``dset``."""
    try:
        dset[row]
    except OSError:
        return False
    return True


def read_trajectory(path):
    """The complete frames of a trajectory written by :class:`H5mdTrajectory`.

    Returns a dict of numpy arrays: ``step`` and ``time`` (frames,),
    ``position``, ``velocity`` and ``force`` (frames, n, 3), ``species`` and
    ``cell`` (n,), ``box`` (3,). A writer killed in the middle of a frame can
    leave the datasets with different lengths: only the frames that every
    dataset holds are returned (appending with ``mode="a"`` drops the rest).
    Raises :class:`TrajectoryError` naming the file if it cannot be read.
    """
    import h5py
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise TrajectoryError(f"trajectory {path}: no such file")
    # before HDF5 parses it; the chunks it finds spare HDF5's lookups below
    indexes = require_intact(path, TrajectoryError, "trajectory")
    try:
        with h5py.File(path, "r") as f:
            group = f["particles/all"]
            datasets = {(e, d): group[f"{e}/{d}"] for e in ELEMENTS for d in ("value", "step", "time")}
            # before anything is read: HDF5 misreads (or crashes on) damaged types
            named = {f"{e}/{d}": dset for (e, d), dset in datasets.items()}
            named.update((name, group[name]) for name in ("species", "cell", "box/edges"))
            for name, dset in named.items():
                problem = type_problem(dset)
                # (a float's class byte damaged into an integer's reads its bits as integers)
                stored = np.dtype("i8" if name.endswith("step") else
                                  "i4" if name in ("species", "cell") else "f8")
                if problem is None and dset.dtype != stored:
                    problem = f"{dset.dtype} values, where the writer stores {stored}"
                if problem is not None:
                    raise TrajectoryError(f"trajectory {path}: damaged ({name}: {problem})")
            frames = min(d.shape[0] for d in datasets.values())
            n = group["species"].shape[0]
            if frames * n * 72 > os.path.getsize(path):  # 3 x n x 3 doubles per frame
                raise TrajectoryError(f"trajectory {path}: claims {frames} frames of {n} "
                                      f"particles, more than the file holds (damaged?)")
            # shapes (of a frame, for the per-frame datasets) as the writer made them
            shapes = {f"{e}/{d}": (dset.shape[1:], (n, 3) if d == "value" else ())
                      for (e, d), dset in datasets.items()}
            shapes["cell"] = (group["cell"].shape, (n,))
            shapes["box/edges"] = (group["box/edges"].shape, (3,))
            for name, (shape, expected) in shapes.items():
                if shape != expected:
                    raise TrajectoryError(f"trajectory {path}: damaged ({name}: shape {shape}, "
                                          f"not {expected})")
            # a writer killed within a frame leaves it unfinished: its
            # chunks are missing at the end of some datasets
            for (e, d), dset in datasets.items():
                stored, hole = stored_rows(dset, frames, dataset_index(indexes, dset))
                if hole:
                    raise TrajectoryError(f"trajectory {path}: damaged ({e}/{d}: a chunk is "
                                          "missing before stored ones)")
                frames = min(frames, stored)
            # A writer killed while HDF5 flushed a frame can leave that frame's
            # chunks past the end of allocation that the superblock records:
            # HDF5 refuses to read them ("addr overflow"). That frame is
            # unfinished as well (the appender drops it too). An earlier frame
            # that cannot be read is damage (the reads below raise).
            if frames > 0 and not all(_row_readable(d, frames - 1) for d in datasets.values()):
                frames -= 1
            for (e, d), dset in datasets.items():
                problem = chunk_problem(dset, os.path.getsize(path), rows=frames,
                                        index=dataset_index(indexes, dset))
                if problem is not None:
                    raise TrajectoryError(f"trajectory {path}: damaged ({e}/{d}: {problem})")
            for name in ("species", "cell", "box/edges"):  # chunked since checksums came in
                dset = group[name]
                problem = chunk_problem(dset, os.path.getsize(path),
                                        index=dataset_index(indexes, dset)) if dset.chunks else None
                if problem is None and dset.chunks and not dset.fletcher32:
                    problem = "stored without its checksum"
                if problem is not None:
                    raise TrajectoryError(f"trajectory {path}: damaged ({name}: {problem})")
            out = {"step": datasets["position", "step"][:frames],
                   "time": datasets["position", "time"][:frames],
                   "species": group["species"][()], "cell": group["cell"][()],
                   "box": group["box/edges"][()]}
            for e in ELEMENTS:
                out[e] = datasets[e, "value"][:frames]
    except TrajectoryError:
        raise
    except (OSError, KeyError, ValueError, TypeError, IndexError, AttributeError,
            RuntimeError) as e:
        raise TrajectoryError(f"trajectory {path}: not a readable CellFlow H5MD file "
                              f"(damaged or truncated?): {e}") from None
    # A writer killed within its last frame can leave that frame at the fill
    # value (the lowest step, NaN) even where its chunks are stored (a chunk
    # that holds several frames, or one allocated before its data reached the
    # disk): that frame is unfinished too, as for the appender. Elsewhere, a
    # frame that a damaged index cannot find reads as the fill value: damage.
    if frames > 0 and (out["step"][-1] == np.iinfo(np.int64).min
                       or not np.isfinite(out["time"][-1])
                       or not all(np.all(np.isfinite(out[e][-1])) for e in ELEMENTS)):
        frames -= 1
        for key in ("step", "time") + ELEMENTS:
            out[key] = out[key][:frames]
    steps = out["step"]
    if np.any(steps < 0) or np.any(np.diff(steps) < 0) or not np.all(np.isfinite(out["time"])) \
            or not all(np.all(np.isfinite(out[e])) for e in ELEMENTS):
        raise TrajectoryError(f"trajectory {path}: damaged (a frame holds non-finite values or "
                              f"steps that decrease)")
    # (types are >= 0, cell ids >= -1: a run of 0xff bytes over the end of
    # the species chunk and its Fletcher-32 checksum passes the checksum,
    # which cannot tell 0x0000 from 0xffff: test_fuzz, seeds 39, 56 and 68)
    if np.any(out["species"] < 0) or np.any(out["cell"] < -1):
        raise TrajectoryError(f"trajectory {path}: damaged (a particle type below 0 or a cell "
                              f"id below -1)")
    if any(out[e].shape != (frames, n, 3) for e in ELEMENTS):
        raise TrajectoryError(f"trajectory {path}: the datasets do not hold {n} particles "
                              f"x 3 components per frame (damaged?)")
    return out


class CellObservables:
    """Time series of cell observables in an HDF5 file, every ``every`` steps:
    /cells/<id>/{step, time, center, velocity, volume, surface, semi_axes,
    taylor_deformation, inclination_angle} (one row per frame). The shear plane
    for D and the inclination is (``flow_axis``, ``gradient_axis``).
    ``mode`` as :class:`H5mdTrajectory`; each frame is flushed."""

    FIELDS = (("step", ()), ("time", ()), ("center", (3,)), ("velocity", (3,)), ("volume", ()),
              ("surface", ()), ("semi_axes", (3,)), ("taylor_deformation", ()),
              ("inclination_angle", ()))

    def __init__(self, system, path, every=100, mode="x", flow_axis=0, gradient_axis=2):
        import h5py
        if mode not in ("x", "w", "a"):
            raise ParameterError(f"CellObservables: 'mode' must be 'x', 'w' or 'a' (got {mode!r})")
        self.every = integer("CellObservables", "every", every, minimum=1)
        self.path = os.fspath(path)
        axes = (integer("CellObservables", "flow_axis", flow_axis, minimum=0, maximum=2),
                integer("CellObservables", "gradient_axis", gradient_axis, minimum=0, maximum=2))
        if axes[0] == axes[1]:
            raise ParameterError("CellObservables: 'flow_axis' and 'gradient_axis' must differ")
        self._system = system
        self._axes = axes

        def open_file():
            folder = os.path.dirname(os.path.abspath(self.path))
            if not os.path.isdir(folder):
                raise ParameterError(f"CellObservables: the folder {folder} of {self.path} "
                                     "does not exist")
            if mode == "x" and os.path.exists(self.path):
                raise ParameterError(f"CellObservables: {self.path} exists already (use "
                                     "mode='w' or 'a')")
            if mode == "a":
                require_intact(self.path, ParameterError, "CellObservables: file")
            try:
                file = h5py.File(self.path, {"x": "w", "w": "w", "a": "a"}[mode])
            except OSError as e:
                raise ParameterError(f"CellObservables: cannot open {self.path}: {e}") from None
            steps = file.get("cells/0/step")
            written = steps is not None and len(steps) > 0 and steps[-1] >= system._core.steps
            return file, written

        # rank 0 writes (see cellflow.mpi); None on the others
        self._file, written = mpi.on_root(open_file) or (None, False)
        self._write(skip=written)
        system._outputs.append(self)  # only once it has written successfully

    def _write(self, skip=False):
        mpi.on_root(lambda: None if skip else self._write_frame())

    def _write_frame(self):
        for cell in self._system.cells:
            g = self._file.require_group(f"cells/{cell.cell_id}")
            values = {"step": self._system._core.steps, "time": self._system.time,
                      "center": cell.get_origin(), "velocity": cell.get_velocity(),
                      "volume": cell.volume(), "surface": cell.surface(),
                      "semi_axes": cell.principal_axes()[0],
                      "taylor_deformation": cell.taylor_deformation(plane=self._axes),
                      "inclination_angle": cell.inclination_angle(*self._axes)}
            for name, shape in self.FIELDS:
                if name not in g:
                    g.create_dataset(name, shape=(0,) + shape, maxshape=(None,) + shape,
                                     dtype="i8" if name == "step" else "f8", chunks=True)
                d = g[name]
                d.resize(d.shape[0] + 1, axis=0)
                d[-1] = values[name]
        self._file.flush()

    def close(self):
        """Close the file; the writer no longer writes during runs."""
        mpi.on_root(lambda: self._file.close())
        if self in self._system._outputs:
            self._system._outputs.remove(self)


def write_lb_snapshot(fluid, path, name=None):
    """Append the fluid's velocity (nx, ny, nz, 3) and density (nx, ny, nz)
    fields as group ``name`` (default ``step_<n>``) of the HDF5 file ``path``
    (created if needed); ``lbf.write_vtk`` writes the same for ParaView."""
    core = fluid._require_core()
    name = name or f"step_{core.steps}"
    # collective: rank 0 gathers the fields (the others hold their blocks
    # only) and writes them
    velocity, density = core.fields_on_root()
    fields = {"velocity": velocity, "density": density}
    mpi.on_root(_write_snapshot, fluid, fields, path, name)


def _write_snapshot(fluid, fields, path, name):
    import h5py
    require_intact(path, ParameterError, "write_lb_snapshot: file")
    with h5py.File(os.fspath(path), "a") as f:
        if name in f:
            raise ParameterError(f"write_lb_snapshot: {path} has a snapshot {name!r} already")
        g = f.create_group(name)
        for key, value in fields.items():
            g[key] = value
        g.attrs["agrid"] = fluid.agrid
