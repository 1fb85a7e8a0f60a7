"""Run by test_mpi.py on 1 and on 2 ranks (split along z): two cells
pressed together in membrane contact across the rank boundary at z = 12,
and one more cell in each rank's half, too far from the other rank's cells
to be held there as a ghost: each rank evaluates the contacts of its own
cells with the others it holds. Writes every rank's view to <out>_<rank>.npz."""
import sys

import numpy as np

import cellflow
from cellflow.oif import OifCell, OifCellType, meshes

out = sys.argv[1]
system = cellflow.System(box_l=[8.0, 8.0, 24.0], time_step=0.05)
lbf = cellflow.lb.LBFluid(agrid=1.0, tau=0.1, density=1.0, kinematic_viscosity=1.5,
                          node_grid=[1, 1, cellflow.mpi.size])
system.lb = lbf
lbf[:, :, :].velocity = [0.1, 0.0, 0.0]
sphere = OifCellType(system=system, mesh=meshes.sphere(42, 1.5), ks=0.05, kb=0.01, kal=0.05,
                     kag=1.0, kv=1.0)
cells = [OifCell(cell_type=sphere, particle_type=0, origin=[4.0, 4.0, z], particle_mass=1.0)
         for z in (5.0, 10.4, 13.6, 19.0)]
cells[1].set_total_force([0.0, 0.0, 0.5])  # pressed together across z = 12
cells[2].set_total_force([0.0, 0.0, -0.5])
system.non_bonded_inter[0, 0].membrane_contact.set_params(a=1e-3, n=1.2, cutoff=0.5)
system.thermostat.set_lb(LB_fluid=lbf, gamma=1.0)
held = []
for _ in range(4):
    system.integrator.run(50)
    held.append(system.cell_system.local_particles)
p = system.part.all()
np.savez(f"{out}_{cellflow.mpi.rank}.npz", pos=p.pos, v=p.v, f=p.f, held=held,
         contact=system.analysis_energy()["nonbonded"], volume=[c.volume() for c in cells])
