#!/usr/bin/env python3
"""Time to write, read and reopen H5MD trajectories of many frames.

For trajectories of 100 particles with 2,000 to 20,000 frames (one frame
per step; 15 to 150 MB), prints in seconds:

- write: the run that writes them (H5mdTrajectory, every=1);
- read_trajectory: reading them back with every check of the file;
- h5py alone: reading the same datasets with h5py and no check (the
  reference, measured in the same run);
- append: reopening them with mode="a" (the walk, the checks of the
  appender, and one frame written).

Reading once cost a time that grew with the square of the number of frames
(HDF5 looks each chunk up anew): 2.5 s for 5,000 frames and 40 s for 20,000.

Usage (after the build):
    ./build/cellflow maintainer/benchmarks/trajectory_io.py [--frames 2000,5000,20000] [--dir /tmp]
"""

import argparse
import os
import tempfile
import time


def measure(frames, folder):
    import h5py
    import numpy as np
    import cellflow
    from cellflow.io import ELEMENTS, H5mdTrajectory, read_trajectory
    path = os.path.join(folder, f"trajectory_{frames}.h5")
    system = cellflow.System(box_l=[5.0, 5.0, 5.0], time_step=0.1)
    system.part.add(pos=np.random.default_rng(0).random((100, 3)) * 5)
    t0 = time.perf_counter()
    writer = H5mdTrajectory(system, path, every=1, mode="w")
    system.integrator.run(frames - 1)
    writer.close()
    t1 = time.perf_counter()
    read_trajectory(path)
    t2 = time.perf_counter()
    with h5py.File(path, "r") as f:
        group = f["particles/all"]
        for element in ELEMENTS:
            for name in ("value", "step", "time"):
                group[f"{element}/{name}"][()]
    t3 = time.perf_counter()
    H5mdTrajectory(system, path, every=1, mode="a").close()
    t4 = time.perf_counter()
    size = os.path.getsize(path) / 1e6
    os.remove(path)
    return size, t1 - t0, t2 - t1, t3 - t2, t4 - t3


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", default="2000,5000,20000")
    parser.add_argument("--dir", default=None, help="folder for the files (default: a temporary one)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(dir=args.dir) as folder:
        print(f"{'frames':>7} {'MB':>6} {'write':>7} {'read_trajectory':>16} {'h5py alone':>11}"
              f" {'append':>7}")
        for frames in (int(f) for f in args.frames.split(",")):
            size, write, read, plain, append = measure(frames, folder)
            print(f"{frames:>7} {size:>6.0f} {write:>7.2f} {read:>16.2f} {plain:>11.2f}"
                  f" {append:>7.2f}", flush=True)


if __name__ == "__main__":
    main()
