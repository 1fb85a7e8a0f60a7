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
from . import lb, shapes, units, oif, friction, calibration, io, checkpoint
from .system import System

__all__ = ["System", "lb", "shapes", "units", "oif", "friction", "calibration", "io", "checkpoint", "SimulationError",
           "StabilityError", "ParameterError"]
__version__ = "0.1.0"
