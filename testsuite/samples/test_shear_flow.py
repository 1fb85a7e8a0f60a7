"""The shear-flow sample, shortened: start-up against the analytic series and
the steady shear rate 2 v0 / h of the paper's Section 9 cell."""

import numpy as np
import pytest

from sample_loader import load


def test_startup_matches_series_solution():
    sample = load("shear_flow")
    system, lbf, gap, v0 = sample.build(v0_si=0.002)
    system.integrator.run(20)  # 2 us: nu t / h^2 = 0.05, far from steady
    nz = lbf.shape[2]
    z = (np.arange(1, nz - 1) + 0.5) * lbf.agrid
    u = lbf[0, 0, 1:-1].velocity[:, 0]
    exact = sample.couette_startup((z - lbf.agrid) / gap, system.time, lbf.kinematic_viscosity,
                                   gap, v0)
    assert np.abs(u - (2 * (z - lbf.agrid) / gap - 1) * v0).max() > 0.05 * v0  # still transient
    # 10 nodes across the gap: O(dx^2, dt) error of the start-up, measured 0.46% of v0;
    # a viscosity off by 10% shifts the analytic profile by 1.5% of v0
    assert np.abs(u - exact).max() < 0.01 * v0


def test_steady_shear_rate(tmp_path):
    sample = load("shear_flow")
    rate, target = sample.main(["--steps", "3000", "--out", str(tmp_path), "--no-plot"])
    assert target == pytest.approx(200.0)
    # the linear Couette profile is exact on the lattice: converged to 1e-6
    assert rate == pytest.approx(target, rel=1e-6)
    assert (tmp_path / "flow.vti").exists() and (tmp_path / "profile.dat").exists()


def test_sphere_spins_at_half_the_shear_rate(tmp_path):
    # Jeffery: a torque-free sphere in simple shear rotates at gamma_dot / 2.
    # Between walls 20 um apart (R / half-gap = 0.4) and with a staircase
    # lattice of 2 um it spins a little slower: measured 0.983 gamma_dot/2
    # after 300 us (0.980 after 600 us; 0.988 with half the friction, since a
    # freely rotating body needs little force from the fluid). Bound: 0.95 to
    # 1.0; a coupling with a wrong sign or velocity level would be far off.
    sample = load("shear_flow")
    rate, target, omega = sample.main(["--steps", "3000", "--sphere", "--out", str(tmp_path),
                                       "--no-plot"])
    assert 0.95 < omega / (target / 2) < 1.0
