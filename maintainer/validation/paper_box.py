#!/usr/bin/env python3
"""The paper's own calibration box, resumable across sessions.

The reference sphere (393 nodes, xi = 1.82, 0.4 nN) in the closed 200 um box
(8 million nodes, walls at rest): the terminal-velocity experiment of
cellflow.calibration, run in pieces. Every ``--checkpoint-every`` steps the
state goes to OUT/run.chk and the velocity samples (every 10 us) are appended
to OUT/velocity.dat; a new call continues from the checkpoint, until the
steady-state test of calibration.terminal_velocity (the halves of the last
40 samples agree within 1e-3) holds or ``--hours`` have passed.

Cost here: 70 ms per step on 2 threads, 117 ms on one (ESPResSo 4.2 at
5-7.6 MLUPS: about 1.3 s). The steady-state test held at 1.32 ms (13,200
steps, 36 minutes on 2 threads): v = 0.003443 m/s, -0.22% of Stokes
(doc/coupling.md).

Usage: ./build/cellflow maintainer/validation/paper_box.py --out /work/paper_box [--hours 2.5]
Keep OUT outside the work tree (1.6 GB per checkpoint).
"""

import argparse
import os
import sys
import time

import numpy as np

from cellflow import calibration, checkpoint

SAMPLE_US, WINDOW, TOL = 10.0, 40, 1e-3


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True)
    parser.add_argument("--hours", type=float, default=2.5)
    parser.add_argument("--checkpoint-every", type=int, default=5000, help="steps")
    parser.add_argument("--box", type=float, default=200.0, help="um")
    args = parser.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    chk, data = os.path.join(args.out, "run.chk"), os.path.join(args.out, "velocity.dat")
    setup = calibration.reference_setup(box=args.box, boundary="walls")
    target = 0.4 / setup.drag_coefficient()
    if os.path.exists(chk):
        system = checkpoint.load(chk)
        cell = system.cells[0]
        print(f"resumed at t = {system.time:.0f} us", flush=True)
    else:
        system, lbf, cell, e = setup.build(1.82)
        cell.set_total_force(0.4 * e)
        with open(data, "w") as f:
            f.write(f"# t (us)  v (um/us = m/s); Stokes target {target:.6f}\n")
    steps = int(round(SAMPLE_US / setup.time_step))
    deadline = time.monotonic() + 3600 * args.hours
    since_checkpoint = 0
    while time.monotonic() < deadline:
        system.integrator.run(steps)
        since_checkpoint += steps
        v = float(cell.get_velocity()[setup.axis])
        with open(data, "a") as f:
            f.write(f"{system.time:.1f} {v:.8e}\n")
        series = np.loadtxt(data, ndmin=2)[:, 1]
        print(f"t = {system.time:.0f} us: v = {v:.6f} ({100 * (v / target - 1):+.2f}% of "
              f"Stokes)", flush=True)
        if since_checkpoint >= args.checkpoint_every:
            checkpoint.save(system, chk)
            since_checkpoint = 0
        steady = calibration._steady(list(series), WINDOW, TOL)
        if steady is not None:
            checkpoint.save(system, chk)
            print(f"steady: v = {steady:.6f}, {100 * (steady / target - 1):+.2f}% of Stokes "
                  f"at xi = 1.82 in the {args.box:g} um box")
            return 0
    checkpoint.save(system, chk)
    print("not steady yet: run again to continue")
    return 0


if __name__ == "__main__":
    sys.exit(main())
