#!/usr/bin/env python3
"""A red blood cell tank-treading in shear flow (the paper's Section 9, Figure 7).

The paper's shear cell: walls 20 um apart moving at +-v0 (gamma_dot = 2 v0/h),
rho = 1045 kg/m^3, eta = 10.7 mPa s, agrid 2 um, time step 0.1 us; the RBC
(here CellFlow's 393-node Evans-Fung mesh, diameter 7.82 um) with the moduli
(18): ks = 6 uN/m, kb = 3e-19 N m, kal = 1 uN/m, kag = 0.5 mN/m,
kv = 0.9 mN/mm^2, and the friction of formula (14) from xi_ref = 9.57 (the
paper's extrapolation of Table 4 to this medium). The cell starts with its
disk in the shear plane; it stretches, turns toward the flow and its membrane
tank-treads. The sample reports the membrane's circular frequency (mean
angular velocity of the nodes about the vorticity axis), the inclination and
the Taylor deformation, against the measurements of Tran-Son-Tay et al.
(1984) (35 mPa s medium; the paper compares with this kind of data).

Node mass 1 pg: xi ~ 8 would break the explicit coupling with 0.25 pg.
Default: gamma_dot = 200 1/s for 6 strain units (30 ms, 3 10^5 steps,
about 2.5 minutes): 0.212 gamma_dot, 13.0 deg. Lower shear rates need more
strain units to settle (100 1/s: 12, giving 0.214 gamma_dot and 12.5 deg);
``--shear-rates 50,100,150,200 --strain 12`` for Figure 7 (long).

Run:  ./build/cellflow samples/rbc_shear.py [--shear-rates 200] [--strain 6] [--xi-factor 1]
"""

import argparse
import os

import numpy as np

import cellflow
from cellflow import friction
from cellflow.oif import OifCell, OifCellType, meshes
from cellflow.units import PAPER as si

GAP = 20.0      # um between the walls
AGRID = 2.0
MODULI = dict(ks=si.stiffness(6e-6), kb=si.bending(3e-19), kal=si.stiffness(1e-6),
              kag=si.stiffness(0.5e-3), kv=si.pressure(0.9e3))   # the paper's (18)
XI_REF = 9.57

# Tran-Son-Tay, Sutera, Rao, Biophys. J. 46:65-72 (1984), Tables I-II (young
# cells): shear rate (1/s), circular frequency f (rad/s), inclination (deg).
TRAN_SON_TAY = np.array([(28.6, 6.22, 12.8), (42.9, 9.42, 13.0), (57.1, 12.7, 13.2),
                         (114.3, 24.6, 12.5), (171.4, 37.4, 12.7)])


def build(shear_rate, xi_factor=1.0, node_mass=1.0):
    """The shear cell with the cell at its centre; shear_rate in 1/s."""
    rho = si.density(1045.0)
    nu = si.dynamic_viscosity(10.7e-3) / rho
    v0 = si.velocity(shear_rate * GAP * 1e-6 / 2)
    box = [20.0, 20.0, GAP + 2 * AGRID]
    system = cellflow.System(box_l=box, time_step=0.1)
    lbf = cellflow.lb.LBFluid(agrid=AGRID, tau=0.1, density=rho, kinematic_viscosity=nu)
    system.lb = lbf
    lbf.add_boundary(cellflow.shapes.Wall(normal=[0, 0, 1], dist=AGRID), velocity=[-v0, 0, 0])
    lbf.add_boundary(cellflow.shapes.Wall(normal=[0, 0, -1], dist=-(box[2] - AGRID)),
                     velocity=[v0, 0, 0])
    cell_type = OifCellType(system=system, mesh=meshes.red_blood_cell(393, 7.82, axis=1),
                            **MODULI)
    cell = OifCell(cell_type=cell_type, particle_type=0, origin=np.array(box) / 2,
                   particle_mass=node_mass)
    xi = xi_factor * friction.friction_for_mesh(XI_REF, cell.get_n_nodes(), cell_type.surface)
    system.thermostat.set_lb(LB_fluid=lbf, gamma=xi)
    return system, cell, xi


def membrane_frequency(cell):
    """Mean angular velocity (rad per time unit) of the nodes about y."""
    r = cell.nodes.pos - cell.get_origin()
    v = cell.nodes.v - cell.get_velocity()
    return float(np.mean(np.cross(r, v)[:, 1] / (r[:, 0] ** 2 + r[:, 2] ** 2)))


def run(shear_rate, strain, xi_factor=1.0, node_mass=1.0, progress=True):
    """Time series (t in ms, f in rad/s, inclination in degrees, D)."""
    system, cell, xi = build(shear_rate, xi_factor, node_mass)
    total_us = strain / shear_rate * 1e6
    chunk = max(1, int(round(0.02 * total_us / system.time_step)))  # 50 samples
    rows = []
    while system.time < total_us - 1e-9:
        system.integrator.run(chunk)
        rows.append((system.time / 1000, membrane_frequency(cell) * 1e6,
                     cell.inclination_angle(0, 2), cell.taylor_deformation(plane=(0, 2))))
        if progress and len(rows) % 10 == 0:
            t, f, angle, d = rows[-1]
            print(f"  shear {shear_rate:g}/s, xi {xi:.2f}: t = {t:.1f} ms, f = {f:.1f} rad/s, "
                  f"inclination {angle:.1f} deg, D {d:.3f}", flush=True)
    return np.array(rows), xi


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shear-rates", default="200", help="1/s, comma-separated")
    parser.add_argument("--strain", type=float, default=6.0, help="run length in strain units")
    parser.add_argument("--xi-factor", type=float, default=1.0,
                        help="multiply the friction of formula (14) (the paper: 0.5, 1, 1.5)")
    parser.add_argument("--node-mass", type=float, default=1.0,
                        help="pg; 2 for --xi-factor 1.5 (the coupling is unstable with 1)")
    parser.add_argument("--out", default="out/rbc_shear")
    parser.add_argument("--no-plot", action="store_true")
    args = parser.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    results = []
    for rate in [float(r) for r in args.shear_rates.split(",")]:
        rows, xi = run(rate, args.strain, args.xi_factor, args.node_mass)
        last = rows[-len(rows) // 5:]  # the last fifth: steady tank-treading
        f, angle, d = last[:, 1].mean(), last[:, 2].mean(), last[:, 3].mean()
        results.append((rate, f, angle, d))
        np.savetxt(os.path.join(args.out, f"series_{rate:g}.dat"), rows,
                   header="t_ms f_rad_per_s inclination_deg taylor_D")
        print(f"shear rate {rate:g} 1/s, xi = {xi:.3f}: f = {f:.1f} rad/s (f/shear rate "
              f"{f / rate:.3f}; Tran-Son-Tay et al.: 0.22), inclination {angle:.1f} deg "
              f"(measured 12.5-13.2), D = {d:.3f}")
    if not args.no_plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(4.8, 3.6))
        ax.plot(TRAN_SON_TAY[:, 0], TRAN_SON_TAY[:, 1], "ks", label="Tran-Son-Tay et al. 1984")
        r = np.array(results)
        ax.plot(r[:, 0], r[:, 1], "o", label=f"CellFlow, xi x {args.xi_factor:g}")
        ax.set_xlabel("shear rate (1/s)")
        ax.set_ylabel("tank-treading frequency (rad/s)")
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(os.path.join(args.out, "figure7.png"), dpi=120)
    return results


if __name__ == "__main__":
    main()
