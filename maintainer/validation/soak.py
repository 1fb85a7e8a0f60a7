#!/usr/bin/env python3
"""Soak test: a coupled cell in the paper's shear cell for 10^6 steps.

The paper's Section 9 shear cell (10 x 10 x 12 nodes, agrid 2 um, walls at
-/+ 2 mm/s, 10.7 mPa s) with its reference sphere at the centre (393 nodes,
formula (14) friction): records every 10^4 steps the fluid mass, the total
x momentum of fluid and membrane, the cell's volume, area and height, and
checks the drifts against bounds that follow from the physics:

- fluid mass: bounce-back and Ladd's tangential moving-wall term conserve it
  exactly, so only round-off remains: |dM/M| < 1e-10 over the run;
- x momentum: the walls move at -v0 and +v0 symmetrically and the sphere sits
  on the mid-plane, so the steady total is zero; bound |P_x| < 1e-3 M v0
  (the start-up transient is over by the first record at 10^4 steps = 1 ms,
  several viscous times h^2/nu = 0.04 ms);
- volume and area: held by kv and kag, within 1% of the reference (the
  testsuite's bound);
- height: by symmetry the sphere stays on the mid-plane: |z - h/2| < 0.1 um.

Not part of CI (about 2 minutes on one core); its latest output is
doc/soak.txt. Usage: ./build/cellflow maintainer/validation/soak.py [--steps N]
"""

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "samples"))
import shear_flow  # noqa: E402  (the sample's shear cell and sphere)

BOUNDS = {"mass": 1e-10, "momentum": 1e-3, "volume": 0.01, "area": 0.01, "height": 0.1}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=10 ** 6)
    parser.add_argument("--every", type=int, default=10 ** 4)
    parser.add_argument("--out", default=None, help="also write the table here")
    args = parser.parse_args(argv)
    system, lbf, gap, v0 = shear_flow.build()
    cell = shear_flow.add_sphere(system, lbf)
    z_mid = system.box_l[2] / 2
    mass0, volume0, area0 = lbf.total_mass(), cell.volume(), cell.surface()
    lines = [f"# soak: {args.steps} steps of 0.1 us, shear cell {lbf.shape} nodes, sphere of "
             f"{cell.get_n_nodes()} nodes",
             "# step  dM/M  Px/(M v0)  dV/V  dA/A  z-h/2(um)"]
    worst = dict.fromkeys(BOUNDS, 0.0)
    start = time.perf_counter()
    for done in range(args.every, args.steps + 1, args.every):
        system.integrator.run(args.every)
        px = lbf.total_momentum()[0] + float(np.sum(cell.nodes.mass * cell.nodes.v[:, 0]))
        row = {"mass": lbf.total_mass() / mass0 - 1, "momentum": px / (mass0 * v0),
               "volume": cell.volume() / volume0 - 1, "area": cell.surface() / area0 - 1,
               "height": cell.get_origin()[2] - z_mid}
        for k, v in row.items():
            worst[k] = max(worst[k], abs(v))
        lines.append(f"{done:8d} " + " ".join(f"{row[k]:+.3e}" for k in BOUNDS))
        print(lines[-1], f"({time.perf_counter() - start:.0f} s)", flush=True)
    verdict = {k: worst[k] < BOUNDS[k] for k in BOUNDS}
    lines.append("# largest |value| over the run, bound, within:")
    lines += [f"#   {k:9s} {worst[k]:.3e}  < {BOUNDS[k]:.0e}  {'yes' if verdict[k] else 'NO'}"
              for k in BOUNDS]
    lines.append(f"# {time.perf_counter() - start:.0f} s, {args.steps / (time.perf_counter() - start):.0f} steps/s")
    print("\n".join(lines[-len(BOUNDS) - 2:]))
    if args.out:
        with open(args.out, "w") as f:
            f.write("\n".join(lines) + "\n")
    return 0 if all(verdict.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
