#!/usr/bin/env python3
"""A red blood cell in Poiseuille flow through a narrow tube: the parachute (Section 8, Figure 4).

The paper's set-up: tube of radius 5 um and length 50 um, fluid with
rho = 1000 kg/m^3 and eta = 1.5 mPa s, flow rate 0.054 nl/s (the paper
prints ul/s, see FLOW_RATE); RBC with 374
nodes, diameter 7.82 um, moduli (17) ks = 0.006, kb = 0.008, kal = 0.001,
kag = 0.5, kv = 0.9, friction 1.56 (formula 14), initially with its disk
facing the flow ("transversal"). agrid 1 um, time step 0.1 us. The flow is
driven by the body force of the Poiseuille profile with that flow rate; a
soft-sphere repulsion keeps the membrane off the tube wall.

The cell accelerates and its rim falls behind its centre: the parachute. The
sample prints the cell's velocity and the parachute depth (mean axial
position of the centre nodes minus that of the rim nodes) and writes the
membrane as VTK at 0, 1, 2, 3 ms and a cross-section plot like Figure 4.

Default: the paper's 3 ms (3 10^4 steps, ~15 s); ``--flow-rate`` in nl/s.

Run:  ./build/cellflow samples/rbc_tube.py [--time 1.0] [--out out/rbc_tube]
"""

import argparse
import math
import os

import numpy as np

import cellflow
from cellflow.oif import OifCell, OifCellType, meshes
from cellflow.units import PAPER as si

RADIUS = 5.0          # um
LENGTH = 50.0         # um
# The paper prints 0.054 ul/s: mean flow 0.69 m/s, capillary number
# eta u / ks ~ 170, which crushes the cell into a bullet and breaks the run.
# 0.054 nl/s gives 0.69 mm/s (capillary number 0.17), the capillary regime in
# which RBCs form parachutes within milliseconds, as in the paper's Figure 4.
FLOW_RATE = 0.054e-12  # m^3/s = 0.054 nl/s
MODULI = dict(ks=0.006, kb=0.008, kal=0.001, kag=0.5, kv=0.9)  # the paper's (17)
FRICTION = 1.56


def build(friction=FRICTION, length=LENGTH, flow_rate=FLOW_RATE):
    """System, fluid, cell and the mean flow velocity (um/us) of the tube."""
    rho = si.density(1000.0)
    eta = si.dynamic_viscosity(1.5e-3)
    side = 2 * RADIUS + 2.0  # one solid layer around the tube
    system = cellflow.System(box_l=[length, side, side], time_step=0.1)
    q = si.flow_rate(flow_rate)
    u_mean = q / (math.pi * RADIUS ** 2)
    # Poiseuille: u_mean = f R^2 / (8 eta)
    force = 8 * eta * u_mean / RADIUS ** 2
    lbf = cellflow.lb.LBFluid(agrid=1.0, tau=0.1, density=rho, kinematic_viscosity=eta / rho,
                              ext_force_density=[force, 0, 0])
    system.lb = lbf
    tube = cellflow.shapes.Cylinder(center=[length / 2, side / 2, side / 2], axis=[1, 0, 0],
                                    radius=RADIUS, length=float("inf"), direction=-1)
    lbf.add_boundary(tube)
    cell_type = OifCellType(system=system, mesh=meshes.red_blood_cell(374, 7.82, axis=0),
                            **MODULI)
    cell = OifCell(cell_type=cell_type, particle_type=0, origin=[10.0, side / 2, side / 2],
                   particle_mass=0.25)
    system.constraints.add(shape=tube, particle_type=10)
    system.non_bonded_inter[0, 10].soft_sphere.set_params(a=1e-4, n=1.2, cutoff=0.6)
    system.thermostat.set_lb(LB_fluid=lbf, gamma=friction)
    return system, lbf, cell, u_mean


def parachute_depth(cell, center):
    """Mean axial position of the nodes near the axis minus that of the rim
    nodes (> 0: the rim trails behind, a parachute)."""
    pos = cell.nodes.pos
    r = np.hypot(pos[:, 1] - center[1], pos[:, 2] - center[2])
    inner, rim = r < 0.3 * r.max(), r > 0.8 * r.max()
    return float(pos[inner, 0].mean() - pos[rim, 0].mean())


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--time", type=float, default=3.0, help="simulated time in ms")
    parser.add_argument("--flow-rate", type=float, default=FLOW_RATE * 1e12, help="nl/s")
    parser.add_argument("--friction", type=float, default=FRICTION)
    parser.add_argument("--out", default="out/rbc_tube")
    parser.add_argument("--no-plot", action="store_true")
    args = parser.parse_args(argv)
    system, lbf, cell, u_mean = build(args.friction, flow_rate=args.flow_rate * 1e-12)
    center = system.box_l / 2
    os.makedirs(args.out, exist_ok=True)
    print(f"tube R = {RADIUS} um, mean flow {1e3 * u_mean:.3f} mm/s (max {2e3 * u_mean:.3f}), "
          f"friction {args.friction}, {cell.get_n_nodes()} nodes")
    snapshots = []
    steps_per_ms = int(round(1000 / system.time_step))
    total = int(round(args.time * steps_per_ms))
    marks = sorted({0, *range(steps_per_ms // 2, total + 1, steps_per_ms // 2)})
    done = 0
    for mark in marks:
        system.integrator.run(mark - done, progress=True)
        done = mark
        t_ms = system.time / 1000
        depth = parachute_depth(cell, center)
        v = cell.get_velocity()[0]
        print(f"t = {t_ms:.2f} ms: cell velocity {1e3 * v:.4f} mm/s ({v / u_mean:.2f} u_mean), "
              f"parachute depth {depth:+.2f} um, volume {cell.volume() / cell.cell_type.volume:.4f}"
              " V0")
        if abs(t_ms - round(t_ms)) < 1e-9:
            cell.output_vtk_pos_folded(os.path.join(args.out, f"cell_{round(t_ms)}ms.vtk"))
            snapshots.append((t_ms, cell.nodes.pos.copy()))
    if not args.no_plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(8, 3))
        for t_ms, pos in snapshots:
            sel = np.abs(pos[:, 1] - center[1]) < 0.6  # a slice through the axis
            x = pos[sel, 0] - pos[:, 0].mean()
            ax.plot(x + 10 * t_ms, pos[sel, 2] - center[2], ".", ms=3, label=f"{t_ms:.0f} ms")
        ax.axhline(RADIUS, color="k")
        ax.axhline(-RADIUS, color="k")
        ax.set_aspect("equal")
        ax.set_xlabel("x - cell centre + 10 um/ms t (um)")
        ax.set_ylabel("z (um)")
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(os.path.join(args.out, "cross_section.png"), dpi=120)
    return parachute_depth(cell, center), cell.get_velocity()[0] / u_mean


if __name__ == "__main__":
    main()
