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
  120x120x60) for the scaling; "per cell" is (step - fluid) / N.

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


def suspension(cells, n_cells):
    import numpy as np
    import cellflow
    from cellflow.oif import OifCell, OifCellType, meshes
    grid = {25: (5, 5, 1), 100: (5, 5, 4), 400: (10, 10, 4)}[n_cells]
    spacing = (12.0, 12.0, 15.0)
    box = [g * s for g, s in zip(grid, spacing)]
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


def measure(config):
    from cellflow import _cellflow
    kind, cells = config["kind"], config["cells"]
    if kind == "shear":
        system = shear_cell(cells)
    elif kind == "sphere":
        system = reference_sphere(cells)
    else:
        system = suspension(cells, config["n_cells"])
    step = timed(system, config["steps"], config["repeats"])
    return {"step": step, "threads": _cellflow.omp_max_threads()}


def run(config, threads):
    return fresh_process.run(__file__, config, threads)["step"]


def row(label, config, threads, fluid_cache):
    """One line: step with cells, fluid alone (same lattice, same threads), ratio."""
    key = (json.dumps({k: v for k, v in config.items() if k != "steps"}), threads)
    if key not in fluid_cache:
        fluid_cache[key] = run(dict(config, cells=False, steps=config["steps"] * 4), threads)
    fluid = fluid_cache[key]
    step = run(dict(config, cells=True), threads)
    n = config.get("n_cells", 1)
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


if __name__ == "__main__":
    main()
