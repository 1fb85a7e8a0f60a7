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
a crash keeps what was written before it.
"""

import os

from . import _cellflow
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
    mode : "x" (default: new file, an existing one is an error), "w"
        (overwrite) or "a" (append to a trajectory of the same box and
        particle number).
    """

    def __init__(self, system, path, every=100, mode="x"):
        if mode not in ("x", "w", "a"):
            raise ParameterError(f"H5mdTrajectory: 'mode' must be 'x', 'w' or 'a' (got {mode!r})")
        self.every = integer("H5mdTrajectory", "every", every, minimum=1)
        self.path = os.fspath(path)
        self._system = system
        self._core = _cellflow.H5mdWriter(self.path, system._core, mode == "a", mode == "w")
        if mode != "a" or self._core.frames == 0:
            self.write()
        system._outputs.append(self)

    @property
    def frames(self):
        return self._core.frames

    def write(self):
        """Append the current state as one frame."""
        self._system.integrator.run(0)  # forces up to date
        self._core.write(self._system._core)

    def _due(self, step):
        return step % self.every == 0

    def close(self):
        self._core.close()
        if self in self._system._outputs:
            self._system._outputs.remove(self)
