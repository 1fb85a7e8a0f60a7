"""Why the paper's xi_ref = 1.82 gives too little drag in an unbounded fluid:
the reference sphere's terminal velocity at xi = 1.82 in periodic boxes
(against Stokes with Hasimoto's correction) and in closed boxes (against plain
Stokes, as the paper did in its 200 um box). The closed-box excess drag is
fitted as 1 + k R/(L/2) and extrapolated to the paper's box.

    ./build/cellflow maintainer/validation/friction_boxes.py [--periodic 32,40] [--walls 48,64]

Each run takes ~5 s (32^3) to ~2 min (96^3) on 2 cores. Paste the table into notes.
"""

import argparse

from cellflow import calibration


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--xi", type=float, default=1.82)
    parser.add_argument("--periodic", default="32,40")
    parser.add_argument("--walls", default="48,64")
    parser.add_argument("--paper-box", type=float, default=200.0)
    args = parser.parse_args(argv)
    rows = []
    for boundary, boxes in (("periodic", args.periodic), ("walls", args.walls)):
        for box in [float(b) for b in boxes.split(",") if b]:
            setup = calibration.reference_setup(box=box, boundary=boundary)
            r = calibration.terminal_velocity(setup, force=0.4, friction=args.xi, progress=True)
            rows.append((boundary, box, r))
    print(f"| boundary | box (um) | v_inf (m/s) | target (m/s) | error | converged |")
    print("|---|---|---|---|---|---|")
    for boundary, box, r in rows:
        print(f"| {boundary} | {box:g} | {r.value:.6f} | {r.target:.6f} | "
              f"{100 * r.relative_error:+.2f}% | {r.converged} |")
    periodic = [(box, r.relative_error) for b, box, r in rows if b == "periodic"]
    if periodic:
        # the coupling's own error in an unbounded fluid: from the largest
        # periodic box (Hasimoto's correction leaves a ~1% box dependence)
        unbounded = max(periodic)[1]
        radius = 4.0
        ks = []
        for boundary, box, r in rows:
            if boundary == "walls":
                # v_walls = v_stokes (1 + e_unbounded) / (1 + k R/(L/2))
                k = ((1 + unbounded) / (1 + r.relative_error) - 1) / (radius / (box / 2))
                ks.append(k)
                print(f"box {box:g}: wall coefficient k = {k:.3f}")
        if ks:
            for k in ks:
                e = (1 + unbounded) / (1 + k * radius / (args.paper_box / 2)) - 1
                print(f"extrapolated to the paper's {args.paper_box:g} um box with k = {k:.3f}: "
                      f"{100 * e:+.2f}% at xi = {args.xi}")


if __name__ == "__main__":
    main()
