# Run with the build of commit c34b8e9 (before the in-place LB, checkpoint format 1):
#   PYTHONPATH=<that build>/python /usr/bin/python3 make_checkpoint_v1.py checkpoint_v1.h5 checkpoint_v1_after7.npz
"""Writes a version-1 checkpoint (two-grid layout) with the CellFlow build before
the in-place LB, and the state 7 steps after it, as test data."""
import sys
import numpy as np
import cellflow
from cellflow import checkpoint
from cellflow.oif import OifCell, OifCellType, meshes
s = cellflow.System(box_l=[8.0, 6.0, 7.0], time_step=0.1)
lbf = cellflow.lb.LBFluid(agrid=1.0, tau=0.1, density=1.0, kinematic_viscosity=1.5,
                          ext_force_density=[2e-4, 0, 0])
s.lb = lbf
lbf.add_boundary(cellflow.shapes.Wall(normal=[0, 0, 1], dist=1.0), velocity=[0.05, 0, 0])
lbf.add_boundary(cellflow.shapes.Wall(normal=[0, 0, -1], dist=-6.0))
p = s.part.add(pos=[[3.3, 2.9, 3.4], [4.6, 3.1, 2.7]], v=[[0.01, 0, 0], [0, -0.01, 0]])
s.thermostat.set_lb(LB_fluid=lbf, gamma=1.0)
s.integrator.run(13)   # odd: the fluid has stepped 13 times
checkpoint.save(s, sys.argv[1])
s.integrator.run(7)
np.savez(sys.argv[2], velocity=lbf[:, :, :].velocity, density=lbf[:, :, :].density,
         pos=s.part.all().pos, v=s.part.all().v, f=s.part.all().f,
         wall_force=lbf._core.boundary_force(0))
