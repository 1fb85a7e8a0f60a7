"""Run by test_mpi.py on 1 and on several ranks: a coupled spherical cell
carried by a periodic flow across the rank boundaries several times (it
moves from rank to rank, with ghost copies where it comes near another
rank's block; the fluid is decomposed), with an LB step every
second MD step; then fluid velocities set while a coupling force is pending.
Writes every rank's view to <out>_<rank>.npz."""
import json
import sys

import numpy as np

import cellflow
from cellflow.oif import OifCell, OifCellType, meshes

out, grid = sys.argv[1], json.loads(sys.argv[2])
system = cellflow.System(box_l=[16.0, 8.0, 8.0], time_step=0.05)
lbf = cellflow.lb.LBFluid(agrid=1.0, tau=0.1, density=1.0, kinematic_viscosity=1.5,
                          ext_force_density=[0.0, 0.0, 0.0], node_grid=grid)
system.lb = lbf
lbf[:, :, :].velocity = [0.5, 0.0, 0.3]  # carries the cell 1.5 boxes along x, 2 along z
cell_type = OifCellType(system=system, mesh=meshes.sphere(42, 2.0), ks=0.05, kb=0.01, kal=0.05,
                        kag=1.0, kv=1.0)
cell = OifCell(cell_type=cell_type, particle_type=0, origin=[7.0, 4.2, 3.9], particle_mass=1.0)
system.thermostat.set_lb(LB_fluid=lbf, gamma=1.0)


def conserved():
    # P(t) + F(t) dt/2: velocity Verlet gives the particles half a step of
    # the coupling force ahead of the fluid (test_lb_coupling.py)
    p = system.part.all()
    return (lbf._core.total_momentum() + (p.mass[:, None] * p.v).sum(axis=0)
            + 0.5 * system.time_step * p.f.sum(axis=0))


# with an LB step every second MD step (steps 0, 2, 4, ... after the force
# calculation), the balance holds right after one: at steps 1, 101, 201, ...
system.integrator.run(1)
momentum = [conserved()]
held = [system.cell_system.local_particles]
for _ in range(10):
    for _ in range(5):  # (runs in parts give the run in one)
        system.integrator.run(20)
        held.append(system.cell_system.local_particles)
    momentum.append(conserved())
system.integrator.run(1)  # a coupling force is pending for the next LB step
lbf[:, :, 3:5].velocity = [0.1, 0.2, -0.1]  # needs it on every rank (j = rho u - F/2)
system.integrator.run(21)
p = system.part.all()
np.savez(f"{out}_{cellflow.mpi.rank}.npz", pos=p.pos, v=p.v, f=p.f,
         velocity=lbf[:, :, :].velocity, momentum=np.array(momentum),
         volume=cell.volume(), origin=cell.get_origin(), held=held,
         distributions=system.cell_system.distributions)
