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
- an exception that no rank catches ends the whole run (``MPI_Abort``) after
  printing its traceback with the rank that raised it, so that a failure on
  one rank never leaves the others waiting;
- a run started without ``mpiexec`` is one rank and never starts MPI.

Not decomposed yet: the particle coupling to the fluid, LB checkpoints and
the fluid's VTK/HDF5 output run on one rank only and refuse with a
``ValueError`` on more. Particles without a fluid run on every rank alike.
"""

import os
import sys
import traceback

from . import _cellflow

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


if size > 1:
    sys.excepthook = _abort_on_uncaught
    if not is_root:
        sys.stdout = open(os.devnull, "w")
