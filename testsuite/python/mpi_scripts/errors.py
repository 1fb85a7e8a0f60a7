"""Run by test_mpi.py on 2 ranks: what each rank sees of errors."""
import json
import sys

import cellflow

out, case = sys.argv[1], sys.argv[2]
result = {}
system = cellflow.System(box_l=[8.0, 4.0, 1.0], time_step=1.0)
grid = json.loads(sys.argv[3]) if case == "grid" else [2, 1, 1]
lbf = cellflow.lb.LBFluid(agrid=1.0, tau=1.0, density=1.0, kinematic_viscosity=1 / 6,
                          node_grid=grid)
try:
    system.lb = lbf
except ValueError as e:
    result["error"] = str(e)
if case == "unstable":
    # rank 1's half (x >= 4) just below the Mach guard, pushed over it by a
    # force that acts there only: only rank 1 sees the fluid break
    lbf[4:8, :, :].velocity = [0.29, 0, 0]
    for x in range(4, 8):
        for y in range(4):
            lbf._core.add_node_force_density([x, y, 0], [0.2, 0, 0])
    try:
        system.integrator.run(1)
    except cellflow.SimulationError as e:
        result["error"] = str(e)
elif case == "writers":
    # rank 0 writes the trajectory; a second writer in mode "x" finds the
    # file there, and both ranks raise that
    path = sys.argv[3]
    system.part.add(pos=[[1.0, 1.0, 0.5], [5.0, 2.0, 0.5]], v=[[0.01, 0, 0], [0, 0.02, 0]])
    system.thermostat.set_lb(LB_fluid=lbf, gamma=1.0)
    trajectory = cellflow.io.H5mdTrajectory(system, path, every=10)
    system.integrator.run(30)
    result["frames"] = trajectory.frames
    trajectory.close()
    try:
        cellflow.io.H5mdTrajectory(system, path)
    except ValueError as e:
        result["error"] = str(e)
elif case == "checkpoint":
    # saved by all (rank 0 writes); then rank 1 alone looks for another file,
    # which is not there: both ranks raise, neither waits for ever
    folder = sys.argv[3]
    system.part.add(pos=[[1.0, 1.0, 0.5]])
    cellflow.checkpoint.save(system, f"{folder}/run.chk")
    path = f"{folder}/run.chk" if cellflow.mpi.rank == 0 else f"{folder}/missing.chk"
    try:
        cellflow.checkpoint.load(path)
    except cellflow.checkpoint.CheckpointError as e:
        result["error"] = str(e)
elif case == "lattice":
    # a fluid state whose size rank 0 refuses (the others pass none): both
    # ranks raise its error, neither waits for its block
    import numpy as np
    pop = np.zeros(5 if cellflow.mpi.rank == 0 else 0)
    try:
        lbf._core.set_lattice_state(pop, np.zeros(0), False, True, 0)
    except ValueError as e:
        result["error"] = str(e)
elif case in ("crossing", "crossings"):
    # six pairs of cells in contact (0.2 apart, within range) along z, split
    # over the ranks, and then two that overlap by 0.4: rank 1 owns them, and
    # rank 0 holds no ghost of them; "crossings": the first pair overlaps
    # too, which rank 0 owns
    from cellflow.oif import OifCell, OifCellType, meshes
    cells = cellflow.System(box_l=[10.0, 10.0, 80.0], time_step=0.01)
    sphere = OifCellType(system=cells, mesh=meshes.sphere(42, 1.5), ks=0.05, kb=0.01, kal=0.05,
                         kag=1.0, kv=1.0)
    second = 4.6 if case == "crossings" else 5.2
    for x in (2.0, second, 12.0, 15.2, 22.0, 25.2, 32.0, 35.2, 42.0, 45.2, 52.0, 55.2, 65.0, 67.6):
        OifCell(cell_type=sphere, particle_type=0, origin=[5.0, 5.0, x], particle_mass=1.0)
    cells.non_bonded_inter[0, 0].membrane_contact.set_params(a=1e-3, n=1.2, cutoff=0.5)
    try:
        cells.integrator.run(1)
    except cellflow.SimulationError as e:
        result["error"] = str(e)
elif case == "solid":
    # a coupled particle inside a boundary of rank 1's half: only rank 1
    # builds its stencil (it does not touch rank 0's block), both raise
    lbf.add_boundary(cellflow.shapes.Wall(normal=[-1, 0, 0], dist=-5.5))  # x > 5.5
    system.part.add(pos=[[2.0, 2.0, 0.5], [7.0, 2.0, 0.5]])
    system.thermostat.set_lb(LB_fluid=lbf, gamma=1.0)
    try:
        system.integrator.run(1)
    except cellflow.SimulationError as e:
        result["error"] = str(e)
elif case == "uncaught":
    if cellflow.mpi.rank == 1:
        raise RuntimeError("an error on rank 1 only")
    lbf[:, :, :].velocity  # a collective: rank 0 would wait here for ever
with open(f"{out}_{cellflow.mpi.rank}.json", "w") as f:
    json.dump(result, f)
