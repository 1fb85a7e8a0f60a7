#!/usr/bin/env python3
"""Cost of the cell side (membranes, coupling, contacts) against the fluid alone.

Every row is measured next to its own reference, the same LB lattice without
cells, in the same run (this machine's timings vary by +-25%, so only ratios
measured together mean something):

- the paper's shear cell (Section 9): 10x10x12 nodes at agrid 2 um, one
  393-node RBC, xi of formula (14) (``samples/rbc_shear.py``);
- the paper's reference sphere (393 nodes, r = 4 um, xi 1.82) coupled in a
  periodic 40^3 box, with the terminal-velocity force (ESPResSo 4.2: 10.7 ms);
- N red blood cells (374 nodes) coupled in a periodic box with soft-sphere
  contacts between cells, on a regular grid of random orientations, the fluid
  driven by a small body force: 100 cells in 60^3 on 1 and 2 threads, and
  25 / 100 / 400 cells at the same concentration (60x60x15, 60^3,
  120x120x60) for the scaling, and 100 cells spread over the 400's lattice
  (whose per-cell cost, against the 400's, separates the number of cells
  from the size of the lattice); "per cell" is (step - fluid) / N;
- blood at tube hematocrit 0.45 (``samples/rbc_suspension.py``: its membrane,
  membrane contact, soft wall, pressure-driven plasma): 12 RBCs in the
  10 um tube (30 um long) and 45 / 150 RBCs in the 20 um tube (30 / 100 um
  long), against the plasma alone in the same tube (``--only dense``; not in
  the default set, since seeding 150 cells takes about 10 minutes: the
  seeded positions are kept in ``build/benchmark_cache/`` for the next run).

Usage (after the build):  ./build/cellflow maintainer/benchmarks/cells.py [--quick]
Each configuration runs in a fresh process (OMP_NUM_THREADS is read when the
OpenMP runtime starts).
"""

import argparse
import json
import os
import sys
import time

import fresh_process

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))


def timed(system, steps, repeats):
    system.integrator.run(5)  # warm up: forces, page faults, caches
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        system.integrator.run(steps)
        best = min(best, time.perf_counter() - start)
    return best / steps


def shear_cell(cells):
    sys.path.insert(0, os.path.join(ROOT, "samples"))
    import rbc_shear
    import cellflow
    if cells:
        return rbc_shear.build(200.0)[0]
    system = cellflow.System(box_l=[20.0, 20.0, 24.0], time_step=0.1)  # the same walls
    lbf = cellflow.lb.LBFluid(agrid=2.0, tau=0.1, density=1.045, kinematic_viscosity=10.2)
    system.lb = lbf
    for normal, dist, v in (([0, 0, 1], 2.0, -2e-3), ([0, 0, -1], -22.0, 2e-3)):
        lbf.add_boundary(cellflow.shapes.Wall(normal=normal, dist=dist), velocity=[v, 0, 0])
    return system


def reference_sphere(cells):
    import cellflow
    from cellflow.oif import OifCell, OifCellType, meshes
    system = cellflow.System(box_l=[40.0] * 3, time_step=0.1)
    lbf = cellflow.lb.LBFluid(agrid=1.0, tau=0.1, density=1.025, kinematic_viscosity=1.5)
    system.lb = lbf
    if cells:
        sphere = OifCellType(system=system, mesh=meshes.sphere(393, 4.0), ks=1.0, kb=0.5,
                             kal=0.2, kag=5.0, kv=10.0)
        cell = OifCell(cell_type=sphere, particle_type=0, origin=[20.0] * 3, particle_mass=0.25)
        cell.set_total_force([0.4, 0.0, 0.0])
        system.thermostat.set_lb(LB_fluid=lbf, gamma=1.82)
    return system


def suspension(cells, n_cells, box_of=None):
    """n_cells RBCs on a grid, in the box of box_of cells (default: n_cells)."""
    import numpy as np
    import cellflow
    from cellflow.oif import OifCell, OifCellType, meshes
    grids = {25: (5, 5, 1), 100: (5, 5, 4), 400: (10, 10, 4)}
    grid = grids[n_cells]
    box = [g * s for g, s in zip(grids[box_of or n_cells], (12.0, 12.0, 15.0))]
    spacing = [b / g for b, g in zip(box, grid)]
    system = cellflow.System(box_l=box, time_step=0.1)
    lbf = cellflow.lb.LBFluid(agrid=1.0, tau=0.1, density=1.025, kinematic_viscosity=1.5,
                              ext_force_density=[1e-5, 0.0, 0.0])
    system.lb = lbf
    if not cells:
        return system
    rbc = OifCellType(system=system, mesh=meshes.red_blood_cell(374, 7.82), ks=0.006,
                      kb=0.008, kal=0.001, kag=0.5, kv=0.9)   # the paper's (17)
    rng = np.random.default_rng(1)
    for i in range(grid[0]):
        for j in range(grid[1]):
            for k in range(grid[2]):
                origin = [(i + 0.5) * spacing[0], (j + 0.5) * spacing[1], (k + 0.5) * spacing[2]]
                OifCell(cell_type=rbc, particle_type=0, origin=origin, particle_mass=1.0,
                        rotate=rng.uniform(0, 2 * np.pi, 3))
    system.non_bonded_inter[0, 0].soft_sphere.set_params(a=1e-4, n=1.2, cutoff=0.6)
    system.thermostat.set_lb(LB_fluid=lbf, gamma=1.56)
    return system


def dense_blood(cells, diameter, length):
    """The blood-in-a-tube sample at Ht 0.45 after seeding (seed 1)."""
    import numpy as np
    sys.path.insert(0, os.path.join(ROOT, "samples"))
    import rbc_suspension
    from cellflow.oif import OifCell, seed_cells
    system, _, tube, rbc = rbc_suspension.build(diameter, length, 3.0, cells=cells)
    if not cells:
        return system
    cache = os.path.join(ROOT, "build", "benchmark_cache",
                         f"blood_D{diameter:g}_L{length:g}_Ht0.45.npy")
    if os.path.exists(cache):
        for pos in np.load(cache):
            OifCell(cell_type=rbc, particle_type=0, origin=[0.0, 0.0, 0.0]).nodes.pos = pos
    else:
        seeded = seed_cells(system, rbc, region=tube, hematocrit=0.45, seed=1, grow=True)
        os.makedirs(os.path.dirname(cache), exist_ok=True)
        np.save(cache, np.array([c.nodes.pos for c in seeded]))
    return system


def measure(config):
    from cellflow import _cellflow
    kind, cells = config["kind"], config["cells"]
    if kind == "shear":
        system = shear_cell(cells)
    elif kind == "sphere":
        system = reference_sphere(cells)
    elif kind == "dense":
        system = dense_blood(cells, config["diameter"], config["length"])
    else:
        system = suspension(cells, config["n_cells"], config.get("box_of"))
    step = timed(system, config["steps"], config["repeats"])
    return {"step": step, "threads": _cellflow.omp_max_threads(), "cells": len(system.cells)}


def run(config, threads):
    return fresh_process.run(__file__, config, threads)


def row(label, config, threads, fluid_cache):
    """One line: step with cells, fluid alone (same lattice, same threads), ratio."""
    key = (json.dumps({k: v for k, v in config.items() if k != "steps"}), threads)
    if key not in fluid_cache:
        fluid_cache[key] = run(dict(config, cells=False, steps=config["steps"] * 4),
                               threads)["step"]
    fluid = fluid_cache[key]
    result = run(dict(config, cells=True), threads)
    step, n = result["step"], result["cells"]
    label = label.format(n=n)  # "{n}": the number of cells
    print(f"{label:<34} {threads:>2} {1e3 * step:>10.3f} {1e3 * fluid:>9.3f} {step / fluid:>6.1f}x"
          f" {1e6 * (step - fluid) / n:>10.0f} {1 / step:>9.0f}", flush=True)
    return step


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer steps (noisier)")
    parser.add_argument("--only", default="shear,sphere,suspension,scaling")
    parser.add_argument("--worker", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if fresh_process.serve(args.worker, measure):
        return
    scale = 0.25 if args.quick else 1.0
    repeats = 2 if args.quick else 3
    only = args.only.split(",")
    cache = {}
    print(f"{'case':<34} {'th':>2} {'step ms':>10} {'fluid ms':>9} {'ratio':>7}"
          f" {'us/cell':>10} {'steps/s':>9}")
    if "shear" in only:
        row("shear cell, 393-node RBC", {"kind": "shear", "steps": int(4000 * scale),
                                         "repeats": repeats}, 1, cache)
    if "sphere" in only:
        row("reference sphere in 40^3", {"kind": "sphere", "steps": int(400 * scale),
                                         "repeats": repeats}, 1, cache)
    if "suspension" in only:
        for threads in (1, 2):
            row("100 RBCs in 60^3", {"kind": "suspension", "n_cells": 100,
                                     "steps": int(60 * scale) or 10, "repeats": repeats},
                threads, cache)
    if "scaling" in only:
        for n in (25, 100, 400):
            row(f"{n} RBCs, same concentration", {"kind": "suspension", "n_cells": n,
                                                   "steps": max(5, int(6000 * scale / n)),
                                                   "repeats": repeats}, 1, cache)
        # the same lattice as the 400: the cost per cell at a fixed lattice
        row("100 RBCs in the 400's 120x120x60", {"kind": "suspension", "n_cells": 100,
                                                 "box_of": 400, "steps": max(5, int(60 * scale)),
                                                 "repeats": repeats}, 1, cache)
    if "dense" in only:
        for diameter, length in ((10.0, 30.0), (20.0, 30.0), (20.0, 100.0)):
            row(f"blood 0.45, {diameter:g}x{length:g} um, {{n}} RBCs",
                {"kind": "dense", "diameter": diameter, "length": length,
                 "steps": max(5, int(200 * scale * 30 / length)), "repeats": repeats}, 1, cache)


if __name__ == "__main__":
    main()
