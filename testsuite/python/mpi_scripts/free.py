"""Run by test_mpi.py on 1 and on 2 ranks: free particles with a Langevin
thermostat, pushed by external forces against two walls (z = 1 and 9) and against each
other by soft spheres, in a box without a fluid (the ranks split it along
z). Each rank owns the particles in its half; a particle's noise depends on
its id, not on where a rank keeps it. Writes every rank's view to
<out>_<rank>.npz."""
import sys

import numpy as np

import cellflow

out = sys.argv[1]
system = cellflow.System(box_l=[10.0, 10.0, 10.0], time_step=0.01)
rng = np.random.default_rng(5)
pos = np.column_stack([rng.uniform(0, 10, 40), rng.uniform(0, 10, 40), rng.uniform(2.5, 7.5, 40)])
push = np.where(pos[:, 2:] < 5.0, -1.0, 1.0) * [0.0, 0.0, 1.0]  # toward the nearer wall
system.part.add(pos=pos, mass=np.ones(40), ext_force=push)
system.constraints.add(shape=cellflow.shapes.Wall(normal=[0, 0, 1], dist=1.0), particle_type=0)
system.constraints.add(shape=cellflow.shapes.Wall(normal=[0, 0, -1], dist=-9.0), particle_type=0)
system.non_bonded_inter[0, 0].soft_sphere.set_params(a=1.0, n=2.0, cutoff=1.0)
system.thermostat.set_langevin(kT=0.01, gamma=1.0, seed=3)
held = []
for _ in range(10):
    system.integrator.run(100)
    held.append(system.cell_system.local_particles)
p = system.part.all()
np.savez(f"{out}_{cellflow.mpi.rank}.npz", pos=p.pos, v=p.v, f=p.f, held=held,
         walls=np.array(system._core.constraint_forces()))
