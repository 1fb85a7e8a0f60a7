#!/usr/bin/env python3
"""LB throughput against the memory-bandwidth roofline.

Prints MLUPS (million lattice-node updates per second) of a periodic D3Q19
box (with a body force) for 32^3, 64^3 and 128^3 nodes on 1 and 2 OpenMP
threads, the bandwidth of a STREAM triad measured in the same run, and the
fraction of the roofline: a D3Q19 update in double precision moves at least
2 x 19 x 8 = 304 bytes (read and write each population once), so
roofline = triad bandwidth / 304 B. Then the per-step cost of a small
system (10^3 nodes, the paper's shear-flow lattice) in steps per second.

Usage (after the build):  ./build/cellflow maintainer/benchmarks/lb.py [--quick]
Each configuration runs in a fresh process because OMP_NUM_THREADS is read
when the OpenMP runtime starts.
"""

import argparse

import fresh_process

BYTES_PER_UPDATE = 2 * 19 * 8


def measure(config):
    import time
    import cellflow
    from cellflow import _cellflow
    if config["kind"] == "triad":
        return {"bandwidth": _cellflow.stream_triad_bandwidth(config["n"], config["repeats"]),
                "threads": _cellflow.omp_max_threads()}
    n = config["n"]
    system = cellflow.System(box_l=[n, n, n], time_step=1.0)
    lbf = cellflow.lb.LBFluid(agrid=1.0, tau=1.0, density=1.0, kinematic_viscosity=1 / 6,
                              ext_force_density=[1e-6, 0, 0])
    system.lb = lbf
    system.integrator.run(3)  # warm up (page faults, caches)
    steps = max(10, int(config["updates"] / n ** 3))
    best = float("inf")
    for _ in range(config["repeats"]):
        start = time.perf_counter()
        system.integrator.run(steps)
        best = min(best, time.perf_counter() - start)
    return {"mlups": n ** 3 * steps / best / 1e6, "steps_per_s": steps / best,
            "threads": _cellflow.omp_max_threads()}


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
    repeats = 2 if args.quick else 3
    print(f"{'threads':>7} {'triad GB/s':>10} {'roofline MLUPS':>14}")
    roofline = {}
    for threads in (1, 2):
        bw = run({"kind": "triad", "n": 2 ** 25, "repeats": 5}, threads)["bandwidth"]
        roofline[threads] = bw / BYTES_PER_UPDATE / 1e6
        print(f"{threads:>7} {bw / 1e9:>10.1f} {roofline[threads]:>14.0f}")
    print()
    print(f"{'box':>6} {'threads':>7} {'MLUPS':>7} {'of roofline':>11}")
    for n in (32, 64, 128):
        for threads in (1, 2):
            r = run({"kind": "lb", "n": n, "updates": updates, "repeats": repeats}, threads)
            frac = r["mlups"] / roofline[threads]
            print(f"{n:>4}^3 {threads:>7} {r['mlups']:>7.1f} {100 * frac:>10.0f}%", flush=True)
    print()
    r = run({"kind": "lb", "n": 10, "updates": updates / 10, "repeats": repeats}, 1)
    print(f"10^3 nodes, 1 thread: {r['steps_per_s']:.0f} steps/s "
          f"({1e6 / r['steps_per_s']:.1f} us per step)")


if __name__ == "__main__":
    main()
