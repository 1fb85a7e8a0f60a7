#!/usr/bin/env python3
"""Strong scaling over MPI ranks (Debian's Open MPI) on this machine.

Prints, on 1 rank (without mpiexec) and on 2 ranks (mpiexec, one OpenMP
thread each), with the speedup, and with 1 rank on 2 OpenMP threads as the
reference measured in the same run (the same two cores without messages):

- MLUPS of a periodic D3Q19 box with a body force, 128^3 and 256 x 128 x 128
  nodes, and of the paper's reference sphere (393 nodes, r = 4 um, xi 1.82,
  driven by a force) coupled in a periodic 96^3 box;
- the time per step of cells.py's 100 RBCs coupled in 60^3, and of its blood
  in the 20 um x 30 um tube at H_T 0.45 (46 cells, bound by the membrane
  contacts; the first run seeds the cells and keeps them for the next).

The particles are decomposed during a run: each rank works on its own
cells and on ghost copies of those within reach (doc/lb.md). ESPResSo 4.2 runs 64^3 at 7.6 MLUPS on one rank and 13.2 on two
here (the brief's yardstick).

Usage (after the build):
    ./build/cellflow maintainer/benchmarks/mpi.py [--quick] [--only lb,sphere,suspension,dense]
"""

import argparse

import fresh_process


def measure(config):
    import time
    import cellflow
    nx, ny, nz = config["shape"]
    if config["kind"] == "suspension":  # cells.py's 100 RBCs in 60^3
        import cells
        system = cells.suspension(True, 100)
        lbf = system.lb
    elif config["kind"] == "dense":  # cells.py's blood at H_T 0.45 (contact-bound)
        import cells
        system = cells.dense_blood(True, *config["tube"])
        lbf = system.lb
    elif config["kind"] == "sphere":  # as cells.py's reference sphere, in a larger box
        from cellflow.oif import OifCell, OifCellType, meshes
        system = cellflow.System(box_l=[nx, ny, nz], time_step=0.1)
        lbf = cellflow.lb.LBFluid(agrid=1.0, tau=0.1, density=1.025, kinematic_viscosity=1.5)
        system.lb = lbf
        sphere = OifCellType(system=system, mesh=meshes.sphere(393, 4.0), ks=1.0, kb=0.5,
                             kal=0.2, kag=5.0, kv=10.0)
        cell = OifCell(cell_type=sphere, particle_type=0, origin=[nx / 2, ny / 2, nz / 2],
                       particle_mass=0.25)
        cell.set_total_force([0.4, 0.0, 0.0])
        system.thermostat.set_lb(LB_fluid=lbf, gamma=1.82)
    else:
        system = cellflow.System(box_l=[nx, ny, nz], time_step=1.0)
        lbf = cellflow.lb.LBFluid(agrid=1.0, tau=1.0, density=1.0, kinematic_viscosity=1 / 6,
                                  ext_force_density=[1e-6, 0, 0])
        system.lb = lbf
    system.integrator.run(3)  # warm up (page faults, caches)
    nodes = nx * ny * nz
    steps = config.get("steps") or max(5, int(config["updates"] / nodes))
    best = float("inf")
    for _ in range(config["repeats"]):
        lbf._core.total_mass()  # a collective: the ranks start together
        start = time.perf_counter()
        system.integrator.run(steps)
        lbf._core.total_mass()  # and the slowest one sets the time
        best = min(best, time.perf_counter() - start)
    return {"mlups": nodes * steps / best / 1e6, "ms": 1e3 * best / steps,
            "grid": [int(g) for g in lbf._core.rank_grid]}


def run(config, ranks, threads):
    return fresh_process.run(__file__, config, threads, ranks)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer updates (noisier)")
    parser.add_argument("--only", default="lb,sphere,suspension,dense",
                        help="comma-separated cases (default: all)")
    parser.add_argument("--worker", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if fresh_process.serve(args.worker, measure):
        return
    updates = 5e7 if args.quick else 2e8
    repeats = 3 if args.quick else 5
    print(f"{'case':>30} {'1 rank':>8} {'2 ranks':>8} {'speedup':>7} {'grid':>9}"
          f" {'1 rank, 2 threads':>17}")
    cases = (("lb", [128, 128, 128], None), ("lb", [256, 128, 128], None),
             ("sphere", [96, 96, 96], None), ("suspension", [60, 60, 60], 100 // (1 + args.quick)),
             ("dense", [1, 1, 1], 60 // (1 + args.quick)))
    for kind, shape, steps in cases:
        if kind not in args.only.split(","):
            continue
        config = {"kind": kind, "shape": shape, "updates": updates, "repeats": repeats,
                  "steps": steps, "tube": [20.0, 30.0]}
        one = run(config, 1, 1)  # first: a dense run seeds the cells and keeps them
        two = run(config, 2, 1)
        threads = run(config, 1, 2)
        grid = "x".join(map(str, two["grid"]))
        if steps:  # cells: ms per step
            name = {"suspension": "100 RBCs in 60^3", "dense": "blood 20x30 um, H_T 0.45"}[kind]
            print(f"{name + ' (ms)':>30} {one['ms']:>8.1f} {two['ms']:>8.1f}"
                  f" {one['ms'] / two['ms']:>7.2f} {grid:>9} {threads['ms']:>17.1f}", flush=True)
        else:
            box = ("sphere " if kind == "sphere" else "") + "x".join(map(str, shape))
            print(f"{box + ' (MLUPS)':>30} {one['mlups']:>8.1f} {two['mlups']:>8.1f}"
                  f" {two['mlups'] / one['mlups']:>7.2f} {grid:>9} {threads['mlups']:>17.1f}",
                  flush=True)


if __name__ == "__main__":
    main()
