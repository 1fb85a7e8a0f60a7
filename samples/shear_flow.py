#!/usr/bin/env python3
"""Shear flow between two walls moving with +v0 and -v0 (the paper's Section 9 cell, Figure 6).

The paper's set-up in SI units: a 20 um gap, suspending medium with
rho = 1045 kg/m^3 and eta = 10.7 mPa s, lattice spacing 2 um, time step
0.1 us, wall speeds up to 0.002 m/s (shear rates 0-200 1/s, gamma_dot = 2 v0 / h).
This sample builds that shear cell, runs it to steady state, compares the
measured shear rate with 2 v0 / h and the start-up with the analytic series
solution, and writes the profile (PNG), the field (VTK) and a table. With
``--sphere`` the paper's reference sphere (393 nodes, radius 4 um, stiff
moduli, friction of formula (14) with the paper's xi_ref = 9.57 for this
medium) sits at the centre: a torque-free sphere in shear flow spins at
gamma_dot / 2 (Jeffery 1922), a little less between close walls; the sample
prints its membrane's angular velocity. (The tank-treading red blood cell of
Figure 7 needs ~10^6 steps per shear rate and is not a sample yet.)

Run:  ./build/cellflow samples/shear_flow.py [--v0 0.002] [--steps 4000] [--sphere] [--out out/shear]
"""

import argparse
import os

import numpy as np

import cellflow
from cellflow.analysis import membrane_angular_velocity
from cellflow.units import PAPER as si


def build(v0_si=0.002, gap_um=20.0, agrid=2.0, tau=0.1, width_um=20.0, viscosity=10.7e-3):
    """The shear cell (also samples/rbc_shear.py's): walls at -v0_si and +v0_si
    (m/s), gap and width in um, viscosity in Pa s, tau (the LB and the MD time
    step) in us. Returns (system, lbf, gap, v0) in simulation units (um, us, pg)."""
    rho = si.density(1045.0)
    nu = si.dynamic_viscosity(viscosity) / rho
    v0 = si.velocity(v0_si)
    box = [width_um, width_um, gap_um + 2 * agrid]  # one solid layer per wall
    system = cellflow.System(box_l=box, time_step=tau)
    lbf = cellflow.lb.LBFluid(agrid=agrid, tau=tau, density=rho, kinematic_viscosity=nu)
    system.lb = lbf
    lbf.add_boundary(cellflow.shapes.Wall(normal=[0, 0, 1], dist=agrid), velocity=[-v0, 0, 0])
    lbf.add_boundary(cellflow.shapes.Wall(normal=[0, 0, -1], dist=-(box[2] - agrid)),
                     velocity=[v0, 0, 0])
    return system, lbf, gap_um, v0


def add_sphere(system, lbf, xi_ref=9.57, node_mass=1.0):
    """The reference sphere at the box centre, coupled with formula (14).

    Node mass 1 pg: xi = 9.57 with the paper's 0.25 pg would break the explicit
    coupling's stability limit (the spin does not depend on the mass)."""
    from cellflow import calibration, friction
    from cellflow.oif import OifCell, OifCellType, meshes
    cell_type = OifCellType(system=system, mesh=meshes.sphere(friction.N_REF, friction.R_REF),
                            **calibration.REFERENCE_MODULI)
    cell = OifCell(cell_type=cell_type, particle_type=0, origin=system.box_l / 2,
                   particle_mass=node_mass)
    system.thermostat.set_lb(LB_fluid=lbf, gamma=friction.friction_for_mesh(
        xi_ref, cell.get_n_nodes(), friction.S_REF))
    return cell


def couette_startup(zeta, t, nu, gap, v0, modes=200):
    """u(zeta, t) for walls at zeta = 0, 1 started impulsively at -v0, +v0."""
    n = np.arange(1, modes + 1)[:, None]
    # the antisymmetric problem is the superposition of two one-wall problems
    series = sum(s * (2 / (n * np.pi)) * (-1.0) ** n * np.sin(n * np.pi * z) *
                 np.exp(-(n * np.pi / gap) ** 2 * nu * t)
                 for s, z in ((1.0, zeta), (-1.0, 1 - zeta)))
    return v0 * (2 * zeta - 1) + v0 * series.sum(axis=0)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--v0", type=float, default=0.002, help="wall speed in m/s")
    parser.add_argument("--steps", type=int, default=4000, help="time steps of 0.1 us")
    parser.add_argument("--out", default="out/shear_flow", help="output folder")
    parser.add_argument("--no-plot", action="store_true")
    parser.add_argument("--sphere", action="store_true", help="add the reference sphere")
    args = parser.parse_args(argv)

    system, lbf, gap, v0 = build(v0_si=args.v0)
    cell = add_sphere(system, lbf) if args.sphere else None
    nu = lbf.kinematic_viscosity
    print(f"shear cell: gap {gap} um, nodes {lbf.shape}, nu = {nu:.3f} um^2/us, "
          f"v0 = {args.v0} m/s, target shear rate {2 * args.v0 / (gap * 1e-6):.1f} 1/s")
    system.integrator.run(args.steps, progress=True)

    nz = lbf.shape[2]
    z = (np.arange(nz) + 0.5) * lbf.agrid
    inner = slice(1, nz - 1)
    u = lbf[:, :, :].velocity[..., 0].mean(axis=(0, 1))[inner]
    zeta = (z[inner] - lbf.agrid) / gap
    exact = couette_startup(zeta, system.time, nu, gap, v0)
    rate = np.polyfit(z[inner], u, 1)[0] * 1e6  # 1/us -> 1/s
    target = 2 * args.v0 / (gap * 1e-6)
    print(f"t = {system.time:.0f} us: shear rate {rate:.2f} 1/s (2 v0/h = {target:.2f}), "
          f"max deviation from the analytic profile {np.abs(u - exact).max() / v0:.2e} v0")

    if cell is not None:
        omega = membrane_angular_velocity(cell) * 1e6  # 1/us -> 1/s
        print(f"sphere spin {omega:.2f} 1/s = {omega / (target / 2):.4f} gamma_dot/2")
    os.makedirs(args.out, exist_ok=True)
    np.savetxt(os.path.join(args.out, "profile.dat"), np.column_stack([z[inner], u, exact]),
               header="z_um u_x_sim u_x_analytic (um/us = m/s)")
    lbf.write_vtk(os.path.join(args.out, "flow.vti"))
    if not args.no_plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(4.5, 3.5))
        ax.plot(exact * 1e3, z[inner], "k-", label="analytic")
        ax.plot(u * 1e3, z[inner], "o", label="CellFlow")
        ax.set_xlabel("u_x (mm/s)")
        ax.set_ylabel("z (um)")
        ax.set_title(f"shear flow, t = {system.time:.0f} us")
        ax.legend()
        fig.tight_layout()
        fig.savefig(os.path.join(args.out, "profile.png"), dpi=120)
    print(f"wrote {args.out}/profile.dat, flow.vti" + ("" if args.no_plot else ", profile.png"))
    if cell is not None:
        return rate, target, membrane_angular_velocity(cell) * 1e6
    return rate, target


if __name__ == "__main__":
    main()
