#!/usr/bin/env python3
"""A measured model of the LB fluid and the cells on many MPI ranks (weak and
strong scaling on paper).

What a rank does per LB step, from the code (core/lb/LBFluid.cpp):
- updates its block of b_x b_y b_z nodes (t_node per node, measured here on
  one rank);
- one ghost refresh: per split axis and side, one message of the 5
  populations that cross that face, (b_u + 2)(b_v + 2) nodes of 8 B each
  (fill_ghosts or fold_ghosts, alternating with the AA step);
- one reduction of one int (the stability flag), plus one of 19 doubles per
  boundary when there are walls (their forces);
- with cells (the last part): the cell work of its own cells and of ghost
  copies of the other ranks' cells within reach (core/particles/
  Decomposition.hpp), two point-to-point exchanges of the ghosts' forces
  (24 B per ghost particle each) with the ranks that hold them, and four
  reductions of one int (the agreement on errors and on distributing the
  particles again).
Measured here: t_node (1 rank, 128 x 128 x 64; a 16^3 block, in cache, is
shown too: its cost per node is lower, loop overheads included, so t_node
is pessimistic for the small blocks of strong scaling), and the cost of the
halo on this machine's shared memory (2 ranks with the same block each, the
split along z, against one rank alone). Assumed for a cluster (stated, not
measured): a network of 12.5 GB/s per rank pair and 2 us per message
(100 Gb/s InfiniBand), an allreduce of 2 log2(P) latencies, and no overlap
of communication with the update (the code does not overlap yet).

The cells: cells.py's 100 RBCs in 60^3 (37,400 particles), moved by SHIFT
along z so that cells straddle the rank boundaries, with and without the
cells, on 1 and 2 ranks (split along z). W is the cell work of
one rank (the step with cells less the fluid alone). On 2 ranks each does
half of it for its own cells plus G_2 = (cells less fluid on 2 ranks) - W/2
for its ghosts (their stencils, integration and force checks) and the
exchanges, measured in the same run with the number of ghost particles of
rank 0: G_2 per ghost particle is the model's cost of a ghost. The ghosts
on 2 ranks are the cells within a depth h of the block's two faces, which
gives h; weak scaling puts 100 cells and 60^3 nodes on each rank of a
cubic grid, with (60 + 2h)^3/60^3 - 1 ghosts per own particle, each
costing what one costs here, plus its forces over the network (48 B per
ghost particle), 2 x 26 messages and 4 allreduces per step. The cost of a
ghost measured here includes this machine's exchange, so the network is
counted twice: a pessimistic model.

Usage (after the build):  ./build/cellflow maintainer/benchmarks/mpi_model.py [--quick]
"""

import argparse
import math

import fresh_process

BANDWIDTH = 12.5e9  # B/s per message stream, assumed (100 Gb/s InfiniBand)
LATENCY = 2e-6  # s per message, assumed
CROSSING = 5  # populations of D3Q19 that cross a face
# cells.py's suspension has its cells in layers that happen not to reach
# across the split along z of 2 ranks (no ghosts); moved by 7.5 um along z
# they straddle both boundaries, as cells in a large box do at every face
SHIFT = 7.5


def measure(config):
    import time
    import cellflow
    if config.get("kind") == "suspension":  # cells.py's 100 RBCs in 60^3, or its fluid
        import cells
        system = cells.suspension(config["cells"], 100)
        if config["cells"]:  # the layers of cells moved onto the rank boundaries
            p = system.part.all()
            p.pos = p.pos + [0.0, 0.0, SHIFT]
        system.lb._core.total_mass()  # a collective: the ranks start together
        return {"step": cells.timed(system, config["steps"], config["repeats"]),
                "held": system.cell_system.local_particles}
    nx, ny, nz = config["shape"]
    system = cellflow.System(box_l=[nx, ny, nz], time_step=1.0)
    lbf = cellflow.lb.LBFluid(agrid=1.0, tau=1.0, density=1.0, kinematic_viscosity=1 / 6,
                              ext_force_density=[1e-6, 0, 0], node_grid=config["grid"])
    system.lb = lbf
    system.integrator.run(4)
    steps, best = config["steps"], float("inf")
    for _ in range(config["repeats"]):
        lbf._core.total_mass()  # the ranks start together
        start = time.perf_counter()
        system.integrator.run(steps)
        lbf._core.total_mass()
        best = min(best, time.perf_counter() - start)
    return {"step": best / steps}


def run(config, ranks):
    return fresh_process.run(__file__, config, 1, ranks)


def halo_bytes(block, grid):
    """Bytes one rank sends per LB step: one message per split axis and side."""
    total = 0
    for axis in range(3):
        if grid[axis] > 1:
            u, v = (block[a] + 2 for a in range(3) if a != axis)
            total += 2 * CROSSING * u * v * 8
    return total


def messages(grid):
    return sum(2 for g in grid if g > 1)


def predict(block, grid, t_node):
    """Seconds per LB step on the cluster assumed above, and the parts."""
    ranks = grid[0] * grid[1] * grid[2]
    update = block[0] * block[1] * block[2] * t_node
    halo = halo_bytes(block, grid) / BANDWIDTH + messages(grid) * LATENCY
    reduce = 2 * math.log2(ranks) * LATENCY if ranks > 1 else 0.0
    return update + halo + reduce, update, halo, reduce


def cube_grid(ranks):
    side = round(ranks ** (1 / 3))
    assert side ** 3 == ranks
    return [side] * 3


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer steps (noisier)")
    parser.add_argument("--worker", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if fresh_process.serve(args.worker, measure):
        return
    steps, repeats = (20, 3) if args.quick else (50, 5)
    block = [128, 128, 64]
    one = run({"shape": block, "grid": [1, 1, 1], "steps": steps, "repeats": repeats}, 1)
    two = run({"shape": [128, 128, 128], "grid": [1, 1, 2], "steps": steps,
               "repeats": repeats}, 2)
    t_node = one["step"] / (block[0] * block[1] * block[2])
    small = run({"shape": [16, 16, 16], "grid": [1, 1, 1], "steps": 50 * steps,
                 "repeats": repeats}, 1)

    sent = halo_bytes(block, [1, 1, 2])
    extra = two["step"] - one["step"]
    print(f"measured: {1e9 * t_node:.2f} ns per node update on one rank "
          f"({1e-6 / t_node:.0f} MLUPS); a 128x128x64 block per rank takes "
          f"{1e3 * one['step']:.2f} ms per step alone and {1e3 * two['step']:.2f} ms on 2 "
          f"ranks (split along z); a 16^3 block takes {1e6 * small['step']:.1f} us "
          f"({1e9 * small['step'] / 16 ** 3:.2f} ns per node)")
    print(f"  the halo there: {sent / 1e6:.2f} MB per rank and step in 2 messages, "
          f"{1e3 * extra:+.2f} ms per step: an upper bound of its cost here, since the two "
          f"ranks also share one memory bus for their updates")
    print(f"assumed cluster: {BANDWIDTH / 1e9:.1f} GB/s and {1e6 * LATENCY:.0f} us per message, "
          f"allreduce 2 log2(P) latencies, no overlap")
    print()
    print("weak scaling, b^3 nodes per rank, cubic grids of ranks (ms per step, efficiency):")
    print(f"{'ranks':>6} {'b = 64':>16} {'b = 128':>16}")
    for ranks in (1, 8, 64, 512, 4096):
        grid = cube_grid(ranks)
        row = []
        for b in (64, 128):
            t, update, _, _ = predict([b, b, b], grid, t_node)
            row.append(f"{1e3 * t:7.2f} {update / t:7.0%}")
        print(f"{ranks:>6} {row[0]:>16} {row[1]:>16}")
    print()
    n = 200  # the paper's closed calibration box: 200 um at agrid 1 um, 8e6 nodes
    print("strong scaling, the paper's 200^3 box (ms per step, speedup; small blocks run in "
          "cache, faster than t_node, which the model does not credit):")
    single = n ** 3 * t_node
    for ranks in (1, 8, 64, 512, 4096):
        grid = cube_grid(ranks)
        b = [math.ceil(n / g) for g in grid]
        t, _, halo, reduce = predict(b, grid, t_node)
        print(f"{ranks:>6} {1e3 * t:9.3f} {single / t:8.1f}   (halo {1e3 * halo:.3f}, "
              f"reductions {1e3 * reduce:.3f} ms)")
    print()
    cells_model(steps, repeats)


def cells_model(steps, repeats):
    """The cell part of the model (see the module docstring)."""
    def suspension(cells, ranks):
        return run({"kind": "suspension", "cells": cells, "steps": max(10, steps),
                    "repeats": repeats}, ranks)
    fluid1, cells1 = suspension(False, 1)["step"], suspension(True, 1)["step"]
    fluid2, two = suspension(False, 2)["step"], suspension(True, 2)
    cells2, held = two["step"], two["held"]
    particles, side = 37400, 60
    work = cells1 - fluid1
    ghosts2 = max(1, held - particles // 2)  # rank 0's ghost particles
    overhead = max(0.0, (cells2 - fluid2) - work / 2)
    per_ghost = overhead / ghosts2
    depth = ghosts2 / (2 * particles / side)  # two faces of 60 x 60
    print(f"measured, 100 RBCs in 60^3 ({particles} particles): {1e3 * cells1:.2f} ms per step "
          f"on 1 rank ({1e3 * fluid1:.2f} the fluid alone), {1e3 * cells2:.2f} on 2 "
          f"({1e3 * fluid2:.2f}): cell work W = {1e3 * work:.2f} ms; rank 0 holds {held} "
          f"particles, {ghosts2} of them ghosts (a layer {depth:.1f} deep at each face), "
          f"which with the exchanges cost G_2 = {1e3 * overhead:.2f} ms "
          f"({1e9 * per_ghost:.0f} ns per ghost particle)")
    print("weak scaling with cells, 100 RBCs and 60^3 nodes per rank, cubic grids "
          "(ms per step, efficiency):")
    print(f"{'ranks':>6} {'ghosts':>8} {'step':>8} {'efficiency':>10}")
    block = [side, side, side]
    for ranks in (1, 8, 64, 512, 4096):
        grid = cube_grid(ranks)
        _, _, halo, reduce = predict(block, grid, 0.0)  # the messages of the fluid
        ideal = fluid1 + work
        ghosts = 0
        step = ideal
        if ranks > 1:
            ghosts = round(particles * ((side + 2 * depth) ** 3 / side ** 3 - 1))
            sent = 48 * ghosts / BANDWIDTH + 2 * 26 * LATENCY
            agree = 4 * 2 * math.log2(ranks) * LATENCY
            step = ideal + halo + reduce + per_ghost * ghosts + sent + agree
        print(f"{ranks:>6} {ghosts:>8} {1e3 * step:8.2f} {ideal / step:10.0%}")

if __name__ == "__main__":
    main()
