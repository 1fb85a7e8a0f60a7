"""Domain decomposition over MPI (Debian's Open MPI): the fluid on 2 ranks
gives the fluid on 1 rank bit for bit, whichever axis is split; getters agree
on every rank; an error on one rank reaches all of them.

Each case runs `mpiexec -n 2 --oversubscribe` on a script of mpi_scripts/
(as root with --allow-run-as-root, as in CI containers)."""

import json
import os
import re
import shutil
import subprocess
import sys

import h5py
import numpy as np
import pytest

HERE = os.path.dirname(__file__)
SCRIPTS = os.path.join(HERE, "mpi_scripts")

pytestmark = pytest.mark.skipif(shutil.which("mpiexec") is None,
                                reason="mpiexec (Debian's openmpi-bin) not installed")


def run(script, ranks, *args, timeout=120, check=True):
    """Runs scripts/<script> on `ranks` ranks (without mpiexec for 1)."""
    command = [sys.executable, os.path.join(SCRIPTS, script), *map(str, args)]
    env = dict(os.environ)
    if ranks > 1:
        launcher = ["mpiexec", "-n", str(ranks), "--oversubscribe"]
        if os.geteuid() == 0:
            launcher.append("--allow-run-as-root")
        # a preloaded sanitizer runtime is for the ranks, not for mpiexec
        preload = env.pop("LD_PRELOAD", None)
        if preload:
            launcher += ["-x", f"LD_PRELOAD={preload}"]
        command = launcher + command
    return subprocess.run(command, env=env, capture_output=True, text=True, timeout=timeout,
                          check=check)


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    out = str(tmp_path_factory.mktemp("serial") / "fluid")
    run("fluid.py", 1, out, "[1, 1, 1]")
    with open(out + ".vti", "rb") as f, h5py.File(out + ".h5", "r") as h5:
        snapshot = {key: h5[f"step_203/{key}"][()] for key in ("velocity", "density")}
        return dict(np.load(out + "_0.npz"), vti=f.read(), snapshot=snapshot)


@pytest.mark.parametrize("grid", [[2, 1, 1], [1, 2, 1], [1, 1, 2], [3, 1, 1], [2, 2, 1]],
                         ids=["x", "y", "z", "3x", "2x2y"])
def test_fluid_on_several_ranks_is_bit_identical(serial, grid, tmp_path):
    # The update of a node depends on its 19 neighbours only, and the halo
    # exchange copies values: the fields agree bit for bit. With 3 ranks
    # along an axis the two neighbours differ, and 2 x 2 ranks carry edges
    # and corners through a second rank. The totals and the wall force are
    # sums over the ranks, in another order: round-off, 1e-13 of the value
    # (measured 2e-16).
    ranks = int(np.prod(grid))
    out = str(tmp_path / "fluid")
    result = run("fluid.py", ranks, out, json.dumps(grid))
    assert result.stdout.count("done") == 1  # rank 0 prints, the others do not
    ranks = [dict(np.load(f"{out}_{r}.npz")) for r in range(ranks)]
    for rank in ranks:
        assert list(rank["grid"]) == grid and int(rank["ranks"]) == len(ranks)
        for key in ("velocity", "density", "population"):
            assert np.array_equal(rank[key], serial[key]), key
        for key in ("mass", "momentum", "wall_force"):
            np.testing.assert_allclose(rank[key], serial[key], rtol=1e-13,
                                       atol=1e-13 * np.abs(serial[key]).max(), err_msg=key)
    assert np.abs(serial["velocity"]).max() > 5e-3  # the fluid moves (wall 0.01)
    with open(out + ".vti", "rb") as f:  # gathered by rank 0: the same file
        assert f.read() == serial["vti"]
    with h5py.File(out + ".h5", "r") as h5:  # and the same fields as the getters
        for key in ("velocity", "density"):
            assert np.array_equal(h5[f"step_203/{key}"][()], serial["snapshot"][key]), key
            assert np.array_equal(h5[f"step_203/{key}"][()], serial[key]), key


def error_messages(tmp_path, case):
    """The error each of 2 ranks caught in errors.py's ``case``."""
    out = str(tmp_path / "err")
    run("errors.py", 2, out, case)
    messages = []
    for r in range(2):
        with open(f"{out}_{r}.json") as f:
            messages.append(json.load(f)["error"])
    return messages


def test_error_on_one_rank_is_raised_on_all(tmp_path):
    # Only rank 1 holds nodes that break the Mach guard; both ranks raise
    # SimulationError with the same message, naming a node of rank 1's half
    # (x >= 4) and the rank.
    messages = error_messages(tmp_path, "unstable")
    assert messages[0] == messages[1]
    node = re.search(r"node \((\d+), (\d+), (\d+)\)", messages[0])
    assert node and int(node.group(1)) >= 4 and "found by rank 1 of 2" in messages[0]


def test_coupled_particle_in_a_boundary_of_one_rank_is_raised_on_all(tmp_path):
    # Only the ranks whose blocks a particle's stencil touches build it, so
    # only rank 1 finds that the particle has no fluid node around it; both
    # ranks raise its SimulationError (without the shared check rank 0 would
    # run on into the next collective and wait there)
    messages = error_messages(tmp_path, "solid")
    assert messages[0] == messages[1]
    assert re.search(r"particle at +7 +2 +0\.5 has no fluid node around it", messages[0])


def test_lattice_state_refused_by_rank_zero_is_raised_on_all(tmp_path):
    # set_lattice_state: rank 0 checks the state it holds and sends each rank
    # its block; a state it refuses must stop the others too, with its message
    messages = error_messages(tmp_path, "lattice")
    assert messages[0] == messages[1]
    assert "populations" in messages[0] and "19 values per node" in messages[0]


def test_membrane_crossing_found_by_one_rank_is_raised_on_all(tmp_path):
    # Each rank evaluates the contacts of the cells it holds: the last two
    # of fourteen cells overlap, and only rank 1 holds them (it owns them, and
    # they are too far from rank 0's cells to be its ghosts). Both ranks
    # raise SimulationError with rank 1's message.
    messages = error_messages(tmp_path, "crossing")
    assert messages[0] == messages[1]
    assert "(cell 12) has crossed the membrane of cell 13" in messages[0]
    assert messages[0].endswith("[found by rank 1 of 2]")
    # with the first pair overlapping too, both ranks find a crossing: the
    # lowest rank's (rank 0's, the first in cell order, as one rank reports)
    messages = error_messages(tmp_path, "crossings")
    assert messages[0] == messages[1]
    assert "(cell 0) has crossed the membrane of cell 1" in messages[0]
    assert messages[0].endswith("[found by rank 0 of 2]")


@pytest.fixture(scope="module")
def serial_cell(tmp_path_factory):
    out = str(tmp_path_factory.mktemp("serial") / "cell")
    run("cell.py", 1, out, "[1, 1, 1]")
    return dict(np.load(out + "_0.npz"))


@pytest.mark.parametrize("grid", [[2, 1, 1], [1, 1, 2]], ids=["x", "z"])
def test_coupled_cell_across_ranks_is_bit_identical(serial_cell, grid, tmp_path):
    # A 42-node cell carried by the flow across the rank boundary three
    # times along x (or four along z) in 1000 steps. The rank whose block
    # holds its centroid owns it; the other holds ghost copies of the nodes
    # within reach of its block, and none when it is far (along x).
    # Each stencil node's velocity comes from the rank that owns it, each
    # rank spreads onto its own nodes, the ghost gets its forces from the
    # owner: positions, velocities, forces and the fluid agree bit for bit,
    # also after velocities were set with a coupling force pending.
    out = str(tmp_path / "cell")
    run("cell.py", 2, out, json.dumps(grid))
    start = np.array([7.0, 4.2, 3.9])
    assert (np.abs(serial_cell["origin"] - start) > [20, -1, 12]).all()  # the cell travelled
    for r in range(2):
        rank = dict(np.load(f"{out}_{r}.npz"))
        for key in ("pos", "v", "f", "velocity", "volume"):
            assert np.array_equal(rank[key], serial_cell[key]), key
        # the cell was distributed again as it moved (once per lattice
        # spacing or so: it travels 44 along x and z), and along x it was
        # away from each rank for a while (the boxes are 8 wide, the cell 4)
        assert rank["distributions"] > 10
        held = rank["held"]
        assert held.max() == 42
        if grid[0] == 2:  # and near the other block, only its nodes near it
            assert held.min() == 0 and ((held > 0) & (held < 42)).any()
        # fluid + particle momentum P + F dt/2 is conserved on 2 ranks as on
        # one (before the velocities set at the end): round-off of 500 LB
        # steps of sums over 1024 nodes, measured 1.1e-11 (1 rank) and
        # 1.9e-11 (2 ranks) against |P| = 598; a lost stencil contribution
        # would change it by ~1e-3
        momentum = rank["momentum"]
        scale = np.linalg.norm(momentum[0])
        assert np.abs(momentum - momentum[0]).max() < 1e-12 * scale


def test_free_particles_on_two_ranks_are_bit_identical(tmp_path):
    # Forty free particles with Langevin noise, pushed against two walls
    # (z = 1 and 9, one in each rank's half) and against each other. Each
    # rank integrates its own and ghost copies of those within reach; the
    # noise of a particle is that of its id, its pair forces are summed in
    # the order of its partners' ids, and each rank adds its own particles'
    # forces on the walls, summed over the ranks at the end (another order:
    # round-off, 1e-13 of the force; measured 0 here).
    run("free.py", 1, str(tmp_path / "s"))
    run("free.py", 2, str(tmp_path / "p"))
    serial = dict(np.load(str(tmp_path / "s_0.npz")))
    assert np.abs(serial["walls"][:, 2]).min() > 1.0  # both walls are pushed
    for r in range(2):
        rank = dict(np.load(f"{tmp_path}/p_{r}.npz"))
        for key in ("pos", "v", "f"):
            assert np.array_equal(rank[key], serial[key]), key
        assert np.allclose(rank["walls"], serial["walls"], rtol=0, atol=1e-13 * 40)
        # once the particles have left the middle, each rank holds those
        # near its wall only (the others are 4 apart through the periodic
        # box, beyond the range and the margin, 1 each)
        assert 0 < rank["held"][-1] < 40


def test_contact_across_ranks_is_bit_identical(tmp_path):
    # Two cells pressed together across the rank boundary, and one more in
    # each half that the other rank does not hold: each rank evaluates the
    # contacts of its own cells with every cell it holds (a pair of two
    # ghosts is left out), and the ghosts get their forces from the owners.
    run("contact.py", 1, str(tmp_path / "s"))
    run("contact.py", 2, str(tmp_path / "p"))
    serial = dict(np.load(str(tmp_path / "s_0.npz")))
    assert serial["contact"] > 0.  # the pressed cells are in contact
    for r in range(2):
        rank = dict(np.load(f"{tmp_path}/p_{r}.npz"))
        for key in ("pos", "v", "f", "contact", "volume"):
            assert np.array_equal(rank[key], serial[key]), key
        assert (rank["held"] == 3 * 42).all()  # its two cells and a ghost


@pytest.fixture(scope="module")
def serial_cells(tmp_path_factory):
    runs = {}

    def get(scheme):  # one serial run per coupling scheme
        if scheme not in runs:
            out = str(tmp_path_factory.mktemp("serial") / "cells")
            run("cells.py", 1, out, "[1, 1, 1]", scheme)
            runs[scheme] = dict(np.load(out + "_0.npz"))
        return runs[scheme]
    return get


@pytest.mark.parametrize("grid, scheme", [([2, 1, 1], "espresso"), ([1, 1, 2], "espresso"),
                                          ([3, 1, 1], "espresso"), ([2, 1, 2], "espresso"),
                                          ([2, 1, 2], "consistent")],
                         ids=["x", "z", "3x", "xz", "xz-consistent"])
def test_membrane_forces_split_over_ranks_are_bit_identical(serial_cells, grid, scheme,
                                                            tmp_path):
    # Three cells (42, 92 and 30 nodes) and a free particle with an external
    # force: each rank computes the membranes of its cells (contiguous ids;
    # with 3 ranks the middle one has none), and every rank gets each force
    # from the rank that computed it (Communicator::share_owned; rank 0 keeps
    # the free particle's force, which comes first: the owners are in rank
    # order and the forces are gathered in place). A cell that its rank
    # leaves out, or a force taken from the wrong rank, loses forces.
    # Two of the cells are in membrane contact: each rank searches the
    # contacts of its share of the cells and evaluates a share of the
    # candidates, and both are joined in rank order (a rank that kept only
    # its own would lose forces).
    # Each coupling force is computed by one rank, the owner of the lowest
    # node of the particle's stencil, and shared from it likewise (owners
    # mixed in runs, packed and unpacked run by run); its
    # stencil reaches into the next blocks (on the 2 x 1 x 2 grid, also into
    # the diagonal one), whose owners send the values of their first layers.
    # A value not sent, or a force taken from the wrong rank, changes the
    # trajectories.
    # The interpolated velocities at the end (get_interpolated_velocity, one
    # rank each and a sum) are those of one rank on every rank.
    reference = serial_cells(scheme)
    assert reference["free"][1] > 1.5  # the free particle moved along its force (by ~1)
    assert reference["contact"] > 0.  # the pressed cells are in contact
    out = str(tmp_path / "cells")
    ranks = int(np.prod(grid))
    run("cells.py", ranks, out, json.dumps(grid), scheme)
    for r in range(ranks):
        rank = dict(np.load(f"{out}_{r}.npz"))
        for key in ("pos", "v", "f", "velocity", "volume", "contact", "u"):
            assert np.array_equal(rank[key], reference[key]), key


def test_rank_zero_writes_and_its_errors_reach_every_rank(tmp_path):
    from cellflow.io import read_trajectory
    out, path = str(tmp_path / "err"), str(tmp_path / "run.h5")
    run("errors.py", 2, out, "writers", path)
    results = []
    for r in range(2):
        with open(f"{out}_{r}.json") as f:
            results.append(json.load(f))
    assert [r["frames"] for r in results] == [4, 4]  # steps 0, 10, 20, 30
    assert all("exists" in r["error"] for r in results)
    assert results[1]["error"].endswith("[raised on rank 0]")
    assert len(read_trajectory(path)["step"]) == 4  # one writer: an intact file


def test_checkpoint_unreadable_on_one_rank_fails_on_all(tmp_path):
    # Every rank reads the checkpoint and the rebuild is collective: a rank
    # that cannot read it (here: another path) must stop the others too.
    out = str(tmp_path / "err")
    run("errors.py", 2, out, "checkpoint", str(tmp_path))
    errors = []
    for r in range(2):
        with open(f"{out}_{r}.json") as f:
            errors.append(json.load(f).get("error", ""))
    assert "cannot be read on another rank" in errors[0]
    assert "missing.chk: no such file" in errors[1]


def test_uncaught_exception_ends_every_rank(tmp_path):
    # rank 0 waits in a collective that rank 1 never reaches: the uncaught
    # exception on rank 1 must end the run with its message, not hang
    result = run("errors.py", 2, str(tmp_path / "err"), "uncaught", timeout=60, check=False)
    assert result.returncode != 0
    assert "rank 1 of 2" in result.stderr and "an error on rank 1 only" in result.stderr


@pytest.mark.parametrize("grid, message", [([3, 1, 1], "does not fit 2 ranks"),
                                           ([1, 1, 2], "need at least as many nodes")])
def test_bad_rank_grid_is_a_value_error(grid, message, tmp_path):
    out = str(tmp_path / "err")
    run("errors.py", 2, out, "grid", json.dumps(grid))
    for r in range(2):
        with open(f"{out}_{r}.json") as f:
            assert message in json.load(f)["error"]


@pytest.mark.parametrize("steps", [40, 42])  # the fluid (tau = 2 dt) in either layout
def test_checkpoint_of_two_ranks_restarts_on_two_and_on_one(steps, tmp_path):
    # The checkpoint holds the whole lattice node by node, in no rank's
    # layout. Saved on 2 ranks split along x, then 60 more steps; loaded on 2
    # ranks (split along z, the default grid) and on 1 rank, then the same 60
    # steps: particles and fluid agree bit for bit with the uninterrupted
    # run. The wall force is a sum over the links of each rank, in another
    # order on another grid: round-off (1e-12 of its size).
    path = str(tmp_path / "run.chk")
    run("checkpoint.py", 2, str(tmp_path / "a"), "save", path, "[2, 1, 1]", steps)
    run("checkpoint.py", 2, str(tmp_path / "b"), "load", path)
    run("checkpoint.py", 1, str(tmp_path / "c"), "load", path)
    reference = dict(np.load(str(tmp_path / "a_0.npz")))
    assert list(reference["grid"]) == [2, 1, 1]
    assert np.abs(reference["population"]).max() > 0
    # rank 0 gathers the lattice and writes it; rank 1 holds only its block
    assert reference["held"] == 19 * 16 * 8 * 10
    assert dict(np.load(str(tmp_path / "a_1.npz")))["held"] == 0
    for name, ranks, grid in (("a", 2, [2, 1, 1]), ("b", 2, [1, 1, 2]), ("c", 1, [1, 1, 1])):
        for r in range(ranks):
            result = dict(np.load(str(tmp_path / f"{name}_{r}.npz")))
            assert list(result["grid"]) == grid
            for key in ("pos", "v", "f", "population"):
                assert np.array_equal(result[key], reference[key]), (name, r, key)
            scale = np.abs(reference["wall_force"]).max()
            assert scale > 0
            np.testing.assert_allclose(result["wall_force"], reference["wall_force"], rtol=0,
                                       atol=1e-12 * scale)
