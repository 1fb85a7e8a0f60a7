"""The threaded cell side: results that do not depend on the number of
threads, the Verlet pair list against all pairs, the typed stability error."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

import cellflow
from cellflow.oif import OifCell, OifCellType, meshes

# A suspension big enough that every particle loop is shared among threads
# (more than 2048 particles): 12 spheres of 393 nodes in a periodic 30^3 box,
# coupled, with soft-sphere contacts and a driven fluid, for 40 steps (nodes
# cross lattice planes, so the stencil numbering is rebuilt on the way).
SCRIPT = r"""
import json, sys
import numpy as np
import cellflow
from cellflow.oif import OifCell, OifCellType, meshes
s = cellflow.System(box_l=[30.0] * 3, time_step=0.1)
lbf = cellflow.lb.LBFluid(agrid=1.0, tau=0.1, density=1.0, kinematic_viscosity=1.5,
                          ext_force_density=[2e-3, 1e-3, 0.0])
s.lb = lbf
t = OifCellType(system=s, mesh=meshes.sphere(393, 3.0), ks=0.05, kb=0.01, kal=0.05,
                kag=1.0, kv=1.0)
rng = np.random.default_rng(3)
for i in range(12):
    centre = [7.5 + 15 * (i % 2), 5 + 10 * ((i // 2) % 3), 7.5 + 15 * (i // 6)]
    OifCell(cell_type=t, particle_type=0, origin=centre, particle_mass=1.0,
            rotate=rng.uniform(0, 6.28, 3))
s.part.all().v = rng.normal(0, 0.02, (len(s.part.all()), 3))
s.non_bonded_inter[0, 0].soft_sphere.set_params(a=1e-4, n=1.2, cutoff=1.5)
s.thermostat.set_lb(LB_fluid=lbf, gamma=1.0)
s.integrator.run(40)
p = s.part.all()
print(json.dumps({"pos": p.pos.tolist(), "v": p.v.tolist(), "f": p.f.tolist(),
                  "fluid": lbf[:, :, 15].velocity.tolist(),
                  "threads": cellflow._cellflow.omp_max_threads()}))
"""


def run_with_threads(threads):
    env = dict(os.environ, OMP_NUM_THREADS=str(threads))
    out = subprocess.run([sys.executable, "-c", SCRIPT], env=env, check=True,
                         capture_output=True, text=True)
    result = {k: np.array(v) for k, v in json.loads(out.stdout).items()}
    assert result["threads"] == threads
    return result


@pytest.fixture(scope="module")
def runs():
    return {threads: run_with_threads(threads) for threads in (1, 2)}


def test_two_runs_with_the_same_threads_are_bit_identical(runs):
    again = run_with_threads(2)
    for key in ("pos", "v", "f", "fluid"):
        assert np.array_equal(runs[2][key], again[key]), key


def test_one_and_two_threads_agree_to_the_last_bit(runs):
    # Every threaded loop writes its own items, or sums each node's and each
    # particle's contributions in a fixed order (particle order for the
    # spreading, partner index for the contacts): the bound is 0, not round-off.
    assert np.abs(runs[1]["f"]).max() > 1e-5  # contacts and coupling act
    for key in ("pos", "v", "f", "fluid"):
        assert np.array_equal(runs[1][key], runs[2][key]), key


def test_verlet_list_forces_equal_all_pairs_while_particles_move():
    # Heavy free particles drifting through each other with a soft-sphere
    # interaction: the listed forces equal the O(N^2) sum over minimum images
    # (to round-off of the summation order) after a drift of less than half
    # the skin, with no rebuild although pairs came into range, and after a
    # longer drift, with rebuilds.
    box, n = 6.0, 250
    a, expo, cutoff, offset, skin = 1e-3, 1.5, 0.9, 0.0, 0.4  # offset 0: never an overlap
    rng = np.random.default_rng(5)
    pos = []
    while len(pos) < n:  # no pair closer than offset + 0.1
        x = rng.uniform(0, box, 3)
        d = np.array(pos) - x if pos else np.zeros((0, 3))
        d -= box * np.round(d / box)
        if not len(d) or np.linalg.norm(d, axis=1).min() > offset + 0.1:
            pos.append(x)
    s = cellflow.System(box_l=[box] * 3, time_step=0.01)
    p = s.part.add(pos=np.array(pos), v=rng.uniform(-1, 1, (n, 3)), mass=np.full(n, 1e9))
    s.non_bonded_inter[0, 0].soft_sphere.set_params(a=a, n=expo, cutoff=cutoff, offset=offset)
    s.cell_system.skin = skin

    def pairs_and_forces(x):
        d = x[:, None, :] - x[None, :, :]
        d -= box * np.round(d / box)
        r = np.linalg.norm(d, axis=2)
        np.fill_diagonal(r, np.inf)
        inside = r < cutoff + offset
        mag = np.where(inside, expo * a * np.abs(r - offset) ** (-expo - 1), 0.0)
        return inside, ((mag / r)[:, :, None] * d).sum(axis=1)

    s.integrator.run(0)
    assert s.cell_system.pair_list_builds == 1
    start_pairs, f = pairs_and_forces(p.pos)
    assert np.abs(p.f).max() > 0
    assert np.allclose(p.f, f, rtol=0, atol=1e-12 * np.abs(f).max())
    # each particle drifts by at most sqrt(3) * 0.01 * 10 = 0.17 < skin/2
    s.integrator.run(10)
    assert s.cell_system.pair_list_builds == 1
    pairs, f = pairs_and_forces(p.pos)
    assert (pairs & ~start_pairs).sum() > 0  # pairs that came into range
    assert np.allclose(p.f, f, rtol=0, atol=1e-12 * np.abs(f).max())
    s.integrator.run(30)
    assert s.cell_system.pair_list_builds > 1
    _, f = pairs_and_forces(p.pos)
    assert np.allclose(p.f, f, rtol=0, atol=1e-12 * np.abs(f).max())
    p.pos = p.pos  # setting particles by hand forgets the list
    s.integrator.run(0)
    builds = s.cell_system.pair_list_builds
    s.integrator.run(0)
    assert s.cell_system.pair_list_builds == builds
    with pytest.raises(ValueError, match="skin"):
        s.cell_system.skin = -1.0


def test_too_large_friction_raises_the_typed_stability_error():
    s = cellflow.System(box_l=[8.0] * 3, time_step=0.1)
    lbf = cellflow.lb.LBFluid(agrid=1.0, tau=0.1, density=1.0, kinematic_viscosity=1.5)
    s.lb = lbf
    s.part.add(pos=[4.0, 4.0, 4.0], mass=0.25)
    s.thermostat.set_lb(LB_fluid=lbf, gamma=6.0)
    # 6 * 0.1 * (1/0.25 + (8/27)/1) = 2.578 >= 2; 2 is reached with m = 1/(2/0.6 - 8/27) = 0.329
    with pytest.raises(cellflow.StabilityError, match=r"2\.5777.*at least 0\.3292"):
        s.integrator.run(1)
    assert issubclass(cellflow.StabilityError, ValueError)
    s.thermostat.set_lb(LB_fluid=lbf, gamma=1.0)
    s.integrator.run(1)  # a parameter mistake is not reported as instability
    with pytest.raises(ValueError) as err:
        s.thermostat.set_lb(LB_fluid=lbf, gamma=-1.0)
    assert not isinstance(err.value, cellflow.StabilityError)
