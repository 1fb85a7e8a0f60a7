"""CellFlow: deformable cells in lattice-Boltzmann flow.

Typical use (ESPResSo style)::

    import cellflow
    system = cellflow.System(box_l=[20, 20, 20], time_step=0.1)
    lbf = cellflow.lb.LBFluid(agrid=1.0, density=1.025, kinematic_viscosity=1.5, tau=0.1)
    system.lb = lbf
    system.integrator.run(1000)
    print(lbf[:, :, 10].velocity.shape)

Units are the user's; :mod:`cellflow.units` converts SI values into the
paper's natural system (um, us, 1e-15 kg).
"""

from ._cellflow import SimulationError, StabilityError
from ._params import ParameterError
from . import mpi, lb, shapes, units, oif, friction, calibration, io, checkpoint
from .system import System

# The extension registers these two without a docstring.
SimulationError.__doc__ = """A run cannot go on (a ``RuntimeError``).

Raised during ``system.integrator.run`` when the fluid becomes unstable (a
node faster than ``max_lattice_velocity``, or a non-positive density), a
position or force becomes non-finite, a particle gets through the soft-sphere
repulsion of a constraint or another cell, or a coupled particle has no fluid
node around it. The message names the particle or node and the step."""
StabilityError.__doc__ = """The explicit time step is unstable (a ``ValueError``).

Checked when a run starts and every ``system.stability_check_interval``
steps: the friction step of each particle (Langevin thermostat or LB
coupling) and the membrane modes of each cell (see :mod:`cellflow.stability`).
The message says what is too large and which node mass or time step would be
stable."""

__all__ = ["System", "mpi", "lb", "shapes", "units", "oif", "friction", "calibration", "io", "checkpoint", "SimulationError",
           "StabilityError", "ParameterError"]
__version__ = "0.1.0"
