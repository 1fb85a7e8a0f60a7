"""The ranks of a run: CellFlow scripts are SPMD, as in LAMMPS or HOOMD-blue.

``mpiexec -n N ./build/cellflow script.py`` starts N copies of the script;
each is a rank. Every rank runs the whole script with the same arguments:

- the LB fluid is split into blocks over a grid of ranks
  (``LBFluid(..., node_grid=[gx, gy, gz])``, chosen as evenly as possible by
  default); each rank updates its block and exchanges the ghost layer with
  its neighbours by messages;
- getters (``lbf[...].velocity``, totals, wall forces) return the same numpy
  arrays on every rank, and setters are collective: every rank must call
  them, with the same values;
- standard output is printed by rank 0 only (the others write to
  ``os.devnull``); standard error stays open on every rank;
- CellFlow's writers (H5MD trajectories, cell observables, LB snapshots and
  VTK files, membrane VTK files) write on rank 0 only, and an error there (a file that
  exists, a full disk) is raised on every rank. A script's own files should
  be written on rank 0 too: ``if cellflow.mpi.is_root: ...``;
- an exception that no rank catches ends the whole run (``MPI_Abort``) after
  printing its traceback with the rank that raised it, so that a failure on
  one rank never leaves the others waiting;
- a run started without ``mpiexec`` is one rank and never starts MPI.

Between runs every rank holds every particle. During a run
(``system.integrator.run``) the particles are decomposed: a rank owns the
cells whose centroid its block holds (and the free particles in it),
computes their forces, and holds ghost copies of the other ranks' cells
within reach of its own or of its lattice nodes, whose forces come from
their owners; each coupling force is computed by the rank that owns the
particle's stencil (its lowest node). The particles are distributed again
when one has moved by more than half a lattice spacing, and joined on every
rank at the end of the run. A run gives the one-rank trajectory bit for
bit. Queries that need the shared work, such as
``system.analysis_energy()``, are collective. A checkpoint written on N
ranks restarts on N or on any other number (``cellflow.checkpoint``). Rank
0 alone gathers and writes the fluid of checkpoints, LB snapshots and VTK
images, and alone reads it back from a checkpoint, sending every rank its
block: the other ranks never hold more than their block of the lattice.
"""

import builtins
import os
import sys
import traceback

from . import _cellflow
from ._params import ParameterError

#: this process's rank, 0 .. size - 1
rank = _cellflow.mpi_rank()
#: the number of ranks of the run
size = _cellflow.mpi_size()
#: True on rank 0, the rank that prints
is_root = rank == 0


def _abort_on_uncaught(kind, value, tb):
    sys.__stderr__.write(
        f"[cellflow rank {rank} of {size}] uncaught exception, ending all ranks:\n")
    sys.__stderr__.write("".join(traceback.format_exception(kind, value, tb)))
    sys.__stderr__.flush()
    _cellflow.mpi_abort(1)


_inside_root = False  # on rank 0, within on_root(): nested calls run directly


def _exception_classes():
    """The exception classes another rank can be told about, by name."""
    from .checkpoint import CheckpointError
    from .io import TrajectoryError
    known = {c.__name__: c for c in (ParameterError, CheckpointError, TrajectoryError,
                                     _cellflow.SimulationError, _cellflow.StabilityError)}
    return known


def _exception_class(names):
    """The first of ``names`` (an exception's class and its bases) known here."""
    known = _exception_classes()
    for name in names:
        kind = known.get(name, getattr(builtins, name, None))
        if isinstance(kind, type) and issubclass(kind, Exception):
            return kind
    return RuntimeError


def on_root(fn, *args, **kwargs):
    """``fn(*args, **kwargs)`` on rank 0 only (files are written once); its
    result there, None on the other ranks. An exception on rank 0 is raised
    on every rank, as the same class (or its nearest base among CellFlow's
    and Python's built-in exceptions). Collective: every rank calls it; a
    call made within ``fn`` runs directly."""
    global _inside_root
    if size == 1 or _inside_root:
        return fn(*args, **kwargs)
    result, error, failure = None, "", None
    if is_root:
        _inside_root = True
        try:
            result = fn(*args, **kwargs)
        except Exception as e:  # noqa: BLE001 -- reported on every rank below
            names = ",".join(c.__name__ for c in type(e).__mro__)
            failure, error = e, f"{names}\0{e}"
        finally:
            _inside_root = False
    error = _cellflow.mpi_broadcast(error, 0)
    if failure is not None:
        raise failure
    if error:
        names, message = error.split("\0", 1)
        raise _exception_class(names.split(","))(f"{message} [raised on rank 0]")
    return result


def any_rank(flag):
    """Whether ``flag`` is true on any rank (collective)."""
    return bool(_cellflow.mpi_any(bool(flag))) if size > 1 else bool(flag)


def broadcast_int(value):
    """Rank 0's integer on every rank (collective)."""
    return int(_cellflow.mpi_broadcast(str(value) if is_root else "", 0)) if size > 1 else value


if size > 1:
    sys.excepthook = _abort_on_uncaught
    if not is_root:
        sys.stdout = open(os.devnull, "w")
