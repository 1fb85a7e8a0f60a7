#!/usr/bin/env python3
"""LB throughput against the memory-bandwidth roofline.

Prints MLUPS (million lattice-node updates per second) of a periodic D3Q19
box (with a body force) for 32^3, 64^3, 128^3 and 192^3 nodes on 1 and 2
OpenMP threads, with two references measured in the same run:

- the STREAM triad: a D3Q19 update in double precision moves at least
  2 x 19 x 8 = 304 bytes (read and write each population once), so
  roofline = triad bandwidth / 304 B. STREAM counts 24 B per triad element
  while the bus moves 32 (the write-allocate of a), so an in-place kernel,
  which moves no write-allocate, can in principle reach 1.33 of it;
- an in-place update a = s a + t of one array (16 B per element, no
  write-allocate): the access pattern of the in-place LB step, so
  in-place = update bandwidth / 304 B is the ceiling that pattern meets here.

64^3 (40 MB of populations) and smaller fit in this machine's 300 MB L3
cache: they measure the cache, not memory; 128^3 and 192^3 (1.1 GB) do not.
Then the kernel with and without its software prefetch, alternating in one
process (the choice between them is made by the size of the populations).
Also the resident memory of each fluid, and the per-step cost of small
systems: 10^3 nodes, and the paper's shear-flow lattice (10 x 10 x 12 nodes
with two moving walls).

The memory bandwidth of this (shared, virtual) machine drifts by up to 2x
within minutes, so each LB repeat is paired with a triad measured in the same
process just before it: "of roofline" is the median over repeats of MLUPS over
that repeat's own roofline, and MLUPS is the best repeat.

Usage (after the build):  ./build/cellflow maintainer/benchmarks/lb.py [--quick]
Each configuration runs in a fresh process because OMP_NUM_THREADS is read
when the OpenMP runtime starts.
"""

import argparse

import fresh_process

BYTES_PER_UPDATE = 2 * 19 * 8


def measure(config):
    import resource
    import time
    import cellflow
    from cellflow import _cellflow
    if config["kind"] == "bandwidth":
        return {"triad": _cellflow.stream_triad_bandwidth(config["n"], config["repeats"]),
                "update": _cellflow.stream_update_bandwidth(3 * config["n"], config["repeats"])}
    n = config["n"]
    if config["kind"] == "shear":
        system = cellflow.System(box_l=[20.0, 20.0, 24.0], time_step=0.1)
        lbf = cellflow.lb.LBFluid(agrid=2.0, tau=0.1, density=1.045, kinematic_viscosity=10.2)
        system.lb = lbf
        for normal, dist, v in (([0, 0, 1], 2.0, -2e-3), ([0, 0, -1], -22.0, 2e-3)):
            lbf.add_boundary(cellflow.shapes.Wall(normal=normal, dist=dist), velocity=[v, 0, 0])
        nodes = 10 * 10 * 12
    else:
        system = cellflow.System(box_l=[n, n, n], time_step=1.0)
        lbf = cellflow.lb.LBFluid(agrid=1.0, tau=1.0, density=1.0, kinematic_viscosity=1 / 6,
                                  ext_force_density=[1e-6, 0, 0])
        system.lb = lbf
        nodes = n ** 3
    system.integrator.run(3)  # warm up (page faults, caches)
    # the resident memory of the fluid, before the triads' arrays add theirs
    rss_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    steps = max(10, int(config["updates"] / nodes))
    if config["kind"] == "kernels":  # the kernel with and without prefetch, alternating
        best = {"plain": float("inf"), "prefetch": float("inf")}
        for _ in range(config["repeats"]):
            for kernel in best:
                lbf._core.set_prefetch(kernel == "prefetch")
                start = time.perf_counter()
                system.integrator.run(steps)
                best[kernel] = min(best[kernel], time.perf_counter() - start)
        return {kernel: nodes * steps / t / 1e6 for kernel, t in best.items()}
    best, ratios = float("inf"), []
    for _ in range(config["repeats"]):
        # the roofline of this repeat, measured just before it (the machine's
        # bandwidth drifts on the scale of minutes)
        roofline = _cellflow.stream_triad_bandwidth(2 ** 25, 3) / BYTES_PER_UPDATE / 1e6
        start = time.perf_counter()
        system.integrator.run(steps)
        elapsed = time.perf_counter() - start
        best = min(best, elapsed)
        ratios.append(nodes * steps / elapsed / 1e6 / roofline)
    return {"mlups": nodes * steps / best / 1e6, "steps_per_s": steps / best,
            "of_roofline": sorted(ratios)[len(ratios) // 2], "rss_mb": rss_mb}


def run(config, threads):
    return fresh_process.run(__file__, config, threads)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer updates (noisier)")
    parser.add_argument("--worker", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if fresh_process.serve(args.worker, measure):
        return
    updates = 2e7 if args.quick else 1e8
    repeats = 3 if args.quick else 5
    print(f"{'threads':>7} {'triad GB/s':>10} {'roofline MLUPS':>14} {'in-place GB/s':>13}"
          f" {'in-place MLUPS':>14}")
    inplace = {}
    for threads in (1, 2):
        bw = run({"kind": "bandwidth", "n": 2 ** 25, "repeats": 5}, threads)
        inplace[threads] = bw["update"] / BYTES_PER_UPDATE / 1e6
        print(f"{threads:>7} {bw['triad'] / 1e9:>10.1f} {bw['triad'] / BYTES_PER_UPDATE / 1e6:>14.0f}"
              f" {bw['update'] / 1e9:>13.1f} {inplace[threads]:>14.0f}", flush=True)
    print()
    print(f"{'box':>6} {'threads':>7} {'MLUPS':>7} {'of roofline':>11} {'of in-place':>11}"
          f" {'RSS MB':>7}")
    for n in (32, 64, 128, 192):
        for threads in (1, 2):
            r = run({"kind": "lb", "n": n, "updates": updates * (2 if n == 192 else 1),
                     "repeats": repeats}, threads)
            note = "  (in cache)" if n <= 64 else ""
            print(f"{n:>4}^3 {threads:>7} {r['mlups']:>7.1f} {r['of_roofline']:>11.2f}"
                  f" {r['mlups'] / inplace[threads]:>11.2f} {r['rss_mb']:>7.0f}{note}", flush=True)
    print()
    print("the kernel's software prefetch (LBFluid.cpp: on above 24 MB of populations), "
          "1 thread, MLUPS:")
    print(f"{'box':>6} {'plain':>7} {'prefetch':>8}")
    for n in (32, 48, 64, 128):
        r = run({"kind": "kernels", "n": n, "updates": updates, "repeats": repeats}, 1)
        print(f"{n:>4}^3 {r['plain']:>7.1f} {r['prefetch']:>8.1f}", flush=True)
    print()
    r = run({"kind": "lb", "n": 10, "updates": updates / 10, "repeats": repeats}, 1)
    print(f"10^3 nodes, 1 thread: {r['steps_per_s']:.0f} steps/s "
          f"({1e6 / r['steps_per_s']:.1f} us per step)")
    r = run({"kind": "shear", "n": 0, "updates": updates / 10, "repeats": repeats}, 1)
    print(f"shear cell (10x10x12, two moving walls), 1 thread: {r['steps_per_s']:.0f} steps/s "
          f"({1e6 / r['steps_per_s']:.1f} us per step)")


if __name__ == "__main__":
    main()
