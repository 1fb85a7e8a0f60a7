#!/usr/bin/env python3
"""Friction against fluid viscosity (the paper's Section 7, Table 4).

For the three plasma-like fluids of Table 4 (eta = 1.5375, 1.3, 1.0 mPa s,
rho = 1025 kg/m^3) the reference sphere runs the terminal-velocity
experiment at the paper's calibrated xi and at xi scaled with eta from the
first row, and, with ``--calibrate``, CellFlow calibrates xi itself. The
paper's values are nearly proportional to eta (xi/eta = 1.18 um in all
three rows): if the coupling's drag depends on xi/eta only, every row misses
its target by the same relative error.

Default: periodic 32 um box (about 30 s; ``--calibrate`` a few minutes).

Run:  ./build/cellflow samples/viscosity.py [--box 32] [--calibrate]
"""

import argparse
import os

from cellflow import calibration, friction
from cellflow.units import PAPER as si


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--box", type=float, default=32.0)
    parser.add_argument("--calibrate", action="store_true")
    parser.add_argument("--out", default="out/viscosity")
    args = parser.parse_args(argv)
    force = si.force(0.4e-9)
    rows = []
    for eta_mpas, xi_paper in reversed(friction.TABLE4):
        setup = calibration.reference_setup(box=args.box, dynamic_viscosity=eta_mpas * 1e-3)
        r = calibration.terminal_velocity(setup, force=force, friction=xi_paper, progress=True)
        xi_cal = float("nan")
        if args.calibrate:
            xi_cal = calibration.calibrate_friction(setup, "terminal_velocity", (0.5, 3.0),
                                                    force=force).friction
        rows.append((eta_mpas, xi_paper, r.relative_error, xi_cal))
    lines = ["| eta (mPa s) | xi paper (nN s/m) | xi/eta (um) | terminal velocity error at xi paper | "
             "xi calibrated here |", "|---|---|---|---|---|"]
    for eta, xi, err, cal in rows:
        lines.append(f"| {eta} | {xi} | {xi / eta:.4f} | {100 * err:+.2f}% | {cal:.4g} |")
    table = "\n".join(lines)
    print(table)
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "table4.md"), "w") as f:
        f.write(table + "\n")
    return rows


if __name__ == "__main__":
    main()
