"""H5MD trajectories and checkpoint/restart."""

import os

import h5py
import numpy as np
import pytest

import cellflow
from cellflow import checkpoint
from cellflow.oif import OifCell, OifCellType, meshes


def make_system(thermal=True):
    """A fluid with a wall and a moving wall, two cells of two types (one with
    the gradient area forces), a free particle between them, repulsion, a constraint, Langevin noise and the
    LB coupling with a per-type friction: every part of the state."""
    s = cellflow.System(box_l=[12.0, 12.0, 14.0], time_step=0.05)
    lbf = cellflow.lb.LBFluid(agrid=1.0, tau=0.1, density=1.0, kinematic_viscosity=1.0,
                              ext_force_density=[1e-4, 0, 0])
    s.lb = lbf
    lbf.add_boundary(cellflow.shapes.Wall(normal=[0, 0, 1], dist=1.0))
    lbf.add_boundary(cellflow.shapes.Wall(normal=[0, 0, -1], dist=-13.0), velocity=[0.05, 0, 0])
    sphere = OifCellType(system=s, mesh=meshes.sphere(42, 2.0), ks=0.5, kb=0.1, kal=0.1,
                         kag=1.0, kv=2.0, area_forces="gradient")
    rbc = OifCellType(system=s, mesh=meshes.red_blood_cell(141, diameter=5.0), ks=0.5, kb=0.05,
                      kv=1.0)
    OifCell(cell_type=sphere, particle_type=0, origin=[3.5, 6, 7], particle_mass=0.5)
    s.part.add(pos=[6.0, 6.0, 7.0], v=[0.01, 0, 0], type=2)
    OifCell(cell_type=rbc, particle_type=1, origin=[8.5, 6, 7], rotate=[0.3, 0, 0])
    s.non_bonded_inter[0, 1].soft_sphere.set_params(a=1e-4, n=1.2, cutoff=0.8)
    s.constraints.add(shape=cellflow.shapes.Wall(normal=[0, 0, 1], dist=1.0), particle_type=9)
    s.non_bonded_inter[0, 9].soft_sphere.set_params(a=1e-4, n=1.2, cutoff=1.0)
    if thermal:
        s.thermostat.set_langevin(kT=1e-6, gamma=0.1, seed=5)
    s.thermostat.set_lb(LB_fluid=lbf, gamma=1.0)
    s.thermostat.set_lb_friction(particle_type=1, gamma=0.7)
    return s


def state(system):
    parts = system.part.all()
    pop = system.lb._core.raw_state()[0]
    return parts.pos, parts.v, parts.f, pop, system.time


@pytest.mark.parametrize("steps", [40, 42])  # the fluid (tau = 2 dt) in either layout
def test_restart_continues_bit_for_bit(tmp_path, steps):
    a = make_system()
    a.integrator.run(steps)
    path = tmp_path / "run.chk"
    checkpoint.save(a, path)
    a.integrator.run(60)
    b = checkpoint.load(path)
    assert b.time == pytest.approx(steps * 0.05)
    assert len(b.cells) == 2 and len(b.part) == 42 + 1 + 141
    b.integrator.run(60)
    for x, y in zip(state(a), state(b)):
        assert np.array_equal(x, y)


def test_killed_save_keeps_the_previous_checkpoint(tmp_path, monkeypatch):
    s = make_system(thermal=False)
    path = tmp_path / "run.chk"
    checkpoint.save(s, path)
    before = path.read_bytes()
    s.integrator.run(10)

    def die(*args, **kwargs):
        raise KeyboardInterrupt("killed during the save")
    monkeypatch.setattr(h5py.Group, "create_dataset", die)
    with pytest.raises(KeyboardInterrupt):
        checkpoint.save(s, path)
    monkeypatch.undo()
    assert path.read_bytes() == before
    assert [p for p in os.listdir(tmp_path) if p != "run.chk"] == []  # no temporary left
    assert checkpoint.load(path).time == 0.0


def test_bad_checkpoints_are_named(tmp_path):
    s = make_system(thermal=False)
    path = tmp_path / "run.chk"
    checkpoint.save(s, path)
    with pytest.raises(checkpoint.CheckpointError, match="nope.chk: no such file"):
        checkpoint.load(tmp_path / "nope.chk")
    data = path.read_bytes()
    (tmp_path / "short.chk").write_bytes(data[: len(data) // 2])
    with pytest.raises(checkpoint.CheckpointError, match="short.chk: (not a readable|damaged)"):
        checkpoint.load(tmp_path / "short.chk")
    (tmp_path / "text.chk").write_text("hello")
    with pytest.raises(checkpoint.CheckpointError, match="text.chk: not a readable HDF5"):
        checkpoint.load(tmp_path / "text.chk")
    with h5py.File(tmp_path / "other.h5", "w") as f:
        f["x"] = 1
    with pytest.raises(checkpoint.CheckpointError, match="not a CellFlow checkpoint"):
        checkpoint.load(tmp_path / "other.h5")
    with h5py.File(path, "r+") as f:
        f.attrs["version"] = 99
    with pytest.raises(checkpoint.CheckpointError, match="does not match its SHA-256"):
        checkpoint.load(path)  # changed after the save
    checkpoint._seal(path)  # as a future CellFlow would have written it
    with pytest.raises(checkpoint.CheckpointError, match="format version 99"):
        checkpoint.load(path)
    with pytest.raises(checkpoint.CheckpointError, match="folder .* does not exist"):
        checkpoint.save(s, tmp_path / "missing" / "run.chk")


def test_corrupt_data_is_detected(tmp_path):
    # overwrite bytes inside the population dataset: the file's SHA-256 (and
    # the dataset's Fletcher-32, which alone could not tell 0x0000 from 0xFFFF)
    # no longer match
    s = make_system(thermal=False)
    s.integrator.run(5)
    path = tmp_path / "run.chk"
    checkpoint.save(s, path)
    with h5py.File(path, "r") as f:
        offset = f["lb/populations"].id.get_offset() if f["lb/populations"].chunks is None else \
            f["lb/populations"].id.get_chunk_info(0).byte_offset
    raw = bytearray(path.read_bytes())
    for k in range(64):
        raw[offset + 100 + k] = 0x5A
    path.write_bytes(bytes(raw))
    with pytest.raises(checkpoint.CheckpointError, match="damaged"):
        checkpoint.load(path)


def test_h5md_trajectory(tmp_path):
    s = make_system(thermal=False)
    path = tmp_path / "traj.h5"
    traj = cellflow.io.H5mdTrajectory(s, path, every=10)
    s.integrator.run(25)
    s.integrator.run(5)
    assert traj.frames == 4  # steps 0, 10, 20, 30
    with h5py.File(path, "r") as f:
        assert list(f["h5md"].attrs["version"]) == [1, 1]
        assert f["particles/all/position/value"].shape == (4, len(s.part), 3)
        assert list(f["particles/all/position/step"][:]) == [0, 10, 20, 30]
        assert np.allclose(f["particles/all/position/time"][:], [0, 0.5, 1.0, 1.5])
        assert np.array_equal(f["particles/all/position/value"][-1], s.part.all().pos)
        assert np.array_equal(f["particles/all/force/value"][-1], s.part.all().f)
        assert np.array_equal(f["particles/all/cell"][:], s.part.all().cell)
        assert np.array_equal(f["particles/all/species"][:], s.part.all().type)
        assert np.allclose(f["particles/all/box/edges"][:], s.box_l)
    traj.close()
    # append after a restart continues the same file
    again = cellflow.io.H5mdTrajectory(s, path, every=10, mode="a")
    s.integrator.run(10)
    assert again.frames == 5
    again.close()


def written_trajectory(tmp_path, steps):
    """A system and the trajectory (every 10 steps) of its first ``steps`` steps."""
    s = make_system(thermal=False)
    path = tmp_path / "traj.h5"
    traj = cellflow.io.H5mdTrajectory(s, path, every=10)
    s.integrator.run(steps)
    traj.close()
    return s, path


def test_h5md_damaged_group_structures_are_refused_before_hdf5_reads_them(tmp_path):
    # libhdf5 1.10 crashes the process on a local heap whose size is 2^64 - 1
    # (malloc) and on a group whose B-tree address is undefined (a segfault;
    # both found by test_fuzz). The readers walk the groups first: both are
    # refused with the file's name, by the reader, the appender and the
    # checkpoint loader alike. The intact file passes the walk.
    from cellflow._hdf5 import group_problem
    from cellflow.io import TrajectoryError, read_trajectory
    s, path = written_trajectory(tmp_path, 20)
    good = path.read_bytes()
    assert group_problem(path) is None
    heap = good.index(b"HEAP", 1000)  # a group below the root
    with h5py.File(path, "r") as f:  # the header of particles/all/force: its symbol table message
        header = h5py.h5o.get_info(f["particles/all/force"].id).addr
    for offset, what in ((heap + 8, "the local heap at"), (header + 24, "a B-tree node at")):
        data = bytearray(good)
        data[offset:offset + 8] = (2 ** 64 - 1).to_bytes(8, "little")
        path.write_bytes(bytes(data))
        assert what in group_problem(path)
        with pytest.raises(TrajectoryError, match=f"traj.h5: damaged \\({what}"):
            read_trajectory(path)
        with pytest.raises(TrajectoryError, match="damaged"):
            cellflow.io.H5mdTrajectory(s, path, every=10, mode="a")


def time_layout(path):
    """The file offset of the layout message of particles/all/position/time
    (version 3, chunked, 2 dimensions: the frame and the element size) and
    the address of its chunk B-tree."""
    with h5py.File(path, "r") as f:
        header = h5py.h5o.get_info(f["particles/all/position/time"].id).addr
    data = path.read_bytes()
    layout = data.index(b"\x03\x02\x02", header, header + 300)
    return layout, int.from_bytes(data[layout + 3:layout + 11], "little")


def test_h5md_damaged_layout_is_refused_before_hdf5_opens_the_dataset(tmp_path):
    # A layout message whose version byte reads 1 instead of 3 kills libhdf5
    # 1.10 with SIGFPE when it opens the dataset (test_fuzz, seed 10; a
    # layout class damaged along with four other bytes did so at seed 8).
    # The walk refuses it before HDF5 opens the dataset, naming the dataset's
    # header, and so it does chunks of size 0 and a dimensionality that does
    # not fit the dataspace (which HDF5 1.10 refuses itself, as "chunk
    # dimension must be positive"). The intact file reads.
    from cellflow.io import TrajectoryError, read_trajectory
    s, path = written_trajectory(tmp_path, 20)
    good = path.read_bytes()
    layout, _ = time_layout(path)
    for offset, value, what in ((layout, 1, "layout message of a version"),
                                (layout + 11, 0, "chunks of size 0"),
                                (layout + 2, 3, "chunk layout that does not fit")):
        data = bytearray(good)
        data[offset] = value
        path.write_bytes(bytes(data))
        with pytest.raises(TrajectoryError, match=f"traj.h5: damaged \\(the dataset at .* {what}"):
            read_trajectory(path)
    path.write_bytes(good)
    assert len(read_trajectory(path)["time"]) == 3


def test_h5md_message_flag_the_writers_do_not_set_is_refused(tmp_path):
    # The flags of position/time's dataspace message damaged from 0 to 0x40
    # ("shareable"): the reader read on, and the appender, which opens the
    # file for writing, crashed the process (test_fuzz, seed 91). HDF5 sets
    # no flag but "constant" and "do not share" in this format, so both
    # refuse it first.
    from cellflow.io import TrajectoryError, read_trajectory
    s, path = written_trajectory(tmp_path, 20)
    with h5py.File(path, "r") as f:
        header = h5py.h5o.get_info(f["particles/all/position/time"].id).addr
    data = bytearray(path.read_bytes())
    assert data[header + 16:header + 18] == b"\x01\x00" and data[header + 20] == 0  # dataspace
    data[header + 20] = 0x40
    path.write_bytes(bytes(data))
    with pytest.raises(TrajectoryError, match="traj.h5: damaged \\(the object header at .* "
                                              "holds a message with flags 64"):
        read_trajectory(path)
    with pytest.raises(TrajectoryError, match="flags 64"):
        cellflow.io.H5mdTrajectory(s, path, every=10, mode="a")


def test_h5md_damaged_chunk_index_is_refused(tmp_path):
    # Two kinds of damage to the chunk B-tree of position/time that read as
    # wrong values without an error (test_fuzz, seeds 3 and 6): the last
    # chunk's key overwritten with the key before it (its frame reads the
    # last frame's time, the last frame looks unwritten), and a count of
    # children raised (the lookup misses the chunk and reads fill values).
    # The walk refuses both (HDF5's binary search needs rising keys), and so
    # do HDF5's own lookups of every chunk, which a file not walked gets.
    from cellflow._hdf5 import chunk_problem
    from cellflow.io import TrajectoryError, read_trajectory
    s, path = written_trajectory(tmp_path, 20)  # frames at steps 0, 10, 20: 3 chunks
    good = path.read_bytes()
    _, tree = time_layout(path)
    assert good[tree:tree + 4] == b"TREE" and good[tree + 4] == 1  # a leaf of chunk keys
    assert int.from_bytes(good[tree + 6:tree + 8], "little") == 3
    # after the node's 24 bytes, keys and children alternate; a key holds the
    # chunk's size, its filter mask and its offsets (the frame, the element)
    key, child = 4 + 4 + 2 * 8, 8
    last = tree + 24 + 2 * (key + child) + 8  # the frame of the third key
    assert int.from_bytes(good[last:last + 8], "little") == 2
    for offset, value, hdf5_says in ((last, 1, "the chunk at (2,) is missing"),
                                     (tree + 6, 4, "1 of its 4 chunks are not where their index says")):
        data = bytearray(good)
        data[offset] = value
        path.write_bytes(bytes(data))
        with pytest.raises(TrajectoryError, match="traj.h5: damaged \\(the chunk node of the "
                                                  "dataset at .* has keys out of order"):
            read_trajectory(path)
        with h5py.File(path, "r") as f:
            assert chunk_problem(f["particles/all/position/time"], len(data)) == hdf5_says


def test_h5md_damaged_addresses_are_refused(tmp_path):
    # A chunk address moved into the unused, zeroed part of a chunk node (its
    # zeros pass Fletcher-32: test_fuzz, seed 9), an object header whose
    # continuation address is undefined (HDF5 follows it: a segfault, seed
    # 15), a superblock that names a driver information block (HDF5 opens
    # the file for appending but cannot close it, and crashes at exit: seed
    # 13), and an extent whose number of values overflows 64 bits (h5py's
    # size turns negative: seed 20) are refused, each with the file's name.
    from cellflow.io import TrajectoryError, read_trajectory
    s, path = written_trajectory(tmp_path, 20)
    good = path.read_bytes()
    with h5py.File(path, "r") as f:
        cell = h5py.h5o.get_info(f["particles/all/cell"].id).addr
        box = h5py.h5o.get_info(f["particles/all/box"].id).addr
    cell_layout = good.index(b"\x03\x02\x02", cell, cell + 300)
    cell_tree = int.from_bytes(good[cell_layout + 3:cell_layout + 11], "little")
    _, time_tree = time_layout(path)
    chunk = cell_tree + 24 + 24  # the address of the cell chunk, after its key
    assert good[box + 16:box + 18] == b"\x10\x00"  # the box group continues its header
    for offset, address, what in (
            (chunk, time_tree + 1000, "the values of the dataset at .* overlap a chunk node"),
            (box + 24, 2 ** 64 - 1, "the continuation of the object header at .* lies past"),
            (48, 2 ** 40, "the superblock names a free-space or driver information block")):
        data = bytearray(good)
        data[offset:offset + 8] = address.to_bytes(8, "little")
        path.write_bytes(bytes(data))
        with pytest.raises(TrajectoryError, match=f"traj.h5: damaged \\({what}"):
            read_trajectory(path)
        with pytest.raises(TrajectoryError, match=f"traj.h5: damaged \\({what}"):
            cellflow.io.H5mdTrajectory(s, path, every=10, mode="a")
    path.write_bytes(good)
    with h5py.File(path, "r+") as f:
        value = f["particles/all/velocity/value"]
        value.resize((2 ** 61 + 3,) + value.shape[1:])
    with pytest.raises(TrajectoryError, match="velocity/value: claims .* more than the file holds"):
        read_trajectory(path)


def test_walk_passes_intact_files_of_other_layouts_and_filters(tmp_path):
    # The walk must not refuse an intact file that CellFlow did not write
    # (a user's file that CellObservables appends to): compressed and
    # shuffled chunks of any size, contiguous values, several levels of
    # chunk B-tree (200 chunks: more than one node of 64). Each of its
    # datasets' chunks is found.
    from cellflow._hdf5 import walk
    path = tmp_path / "foreign.h5"
    with h5py.File(path, "w", libver="earliest") as f:
        f.create_dataset("gzip", data=np.arange(1000.), chunks=(100,), compression="gzip")
        f.create_dataset("shuffle", data=np.arange(1000.), chunks=(100,), shuffle=True,
                         fletcher32=True)
        f.create_dataset("many", data=np.arange(2000.), chunks=(10,), fletcher32=True)
        f.create_dataset("contiguous", data=np.arange(10.))
    problem, indexes = walk(path)
    assert problem is None
    assert sorted(len(chunks) for chunks in indexes.values()) == [10, 10, 200]


def test_h5md_dataset_claiming_too_many_frames_is_refused_on_append(tmp_path):
    # One dataset whose extent says 2^62 frames (the others intact): HDF5
    # would visit every chunk of it to shrink it on append, for ever (found
    # by test_fuzz); the appender refuses it, as the reader does.
    from cellflow.io import TrajectoryError, read_trajectory
    s, path = written_trajectory(tmp_path, 20)
    with h5py.File(path, "r+") as f:
        f["particles/all/force/time"].resize((2 ** 62,))
    with pytest.raises(TrajectoryError, match=r"force/time: claims \(4611686018427387904,\)"):
        read_trajectory(path)
    with pytest.raises(ValueError, match=r"a dataset claims 4611686018427387904 frames"):
        cellflow.io.H5mdTrajectory(s, path, every=10, mode="a")


def test_h5md_unfinished_frame_is_dropped(tmp_path):
    # A writer killed between extending the datasets and writing the frame
    # (test_faults hits this now and then) leaves a last frame whose chunks
    # are missing: reading returns the frames before it, and appending
    # continues the file. Made here by extending some datasets by hand.
    from cellflow.io import read_trajectory
    s, path = written_trajectory(tmp_path, 30)
    with h5py.File(path, "r+") as f:  # every dataset one frame longer, nothing written
        for element in ("position", "velocity", "force"):
            for name in ("value", "step", "time"):
                dset = f[f"particles/all/{element}/{name}"]
                dset.resize(dset.shape[0] + 1, axis=0)
        assert f["particles/all/position/step"][-1] < 0  # the fill value
    frames = read_trajectory(path)
    assert list(frames["step"]) == [0, 10, 20, 30]
    again = cellflow.io.H5mdTrajectory(s, path, every=10, mode="a")
    s.integrator.run(10)
    again.close()
    assert list(read_trajectory(path)["step"]) == [0, 10, 20, 30, 40]


def test_h5md_last_frame_at_the_fill_value_is_dropped(tmp_path):
    # A writer killed within its last frame can leave it at the fill value
    # (NaN) although its chunks are stored (seen in CI: test_faults' kill
    # after 0.02 s): reading drops that frame. The same in an earlier frame
    # is damage.
    from cellflow.io import TrajectoryError, read_trajectory
    _, path = written_trajectory(tmp_path, 30)
    with h5py.File(path, "r+") as f:
        f["particles/all/velocity/value"][-1] = np.nan
    assert list(read_trajectory(path)["step"]) == [0, 10, 20]
    with h5py.File(path, "r+") as f:
        f["particles/all/velocity/value"][1] = np.nan
    with pytest.raises(TrajectoryError, match="non-finite"):
        read_trajectory(path)


def stale_end_of_allocation(path, lost):
    """Damage a closed trajectory as a writer killed while HDF5 flushed its
    last frame can: the superblock's end of allocation (EOA; version 0
    superblock, byte 40) at the last position chunk, whose bytes are zeroed
    if ``lost`` (they did not reach the disk). Returns the file's size."""
    import struct
    with h5py.File(path, "r") as f:
        dset = f["particles/all/position/value"]
        info = max((dset.id.get_chunk_info(i) for i in range(dset.id.get_num_chunks())),
                   key=lambda c: c.byte_offset)
    data = bytearray(path.read_bytes())
    assert data[8] == 0 and struct.unpack("<Q", data[40:48])[0] == len(data)  # v0, EOA = end
    data[40:48] = struct.pack("<Q", info.byte_offset)
    if lost:
        data[info.byte_offset:info.byte_offset + info.size] = bytes(info.size)
    path.write_bytes(bytes(data))
    return len(data)


def position_chunk_offsets(path, first_frame):
    with h5py.File(path, "r") as f:
        dset = f["particles/all/position/value"]
        return [c.byte_offset for c in (dset.id.get_chunk_info(i)
                                        for i in range(dset.id.get_num_chunks()))
                if c.chunk_offset[0] >= first_frame]


def appended_from(path, step):
    """The trajectory after a system at ``step`` appends 10 steps to it."""
    from cellflow.io import read_trajectory
    b = make_system(thermal=False)
    b.integrator.run(step)
    again = cellflow.io.H5mdTrajectory(b, path, every=10, mode="a")
    b.integrator.run(10)
    again.close()
    return read_trajectory(path)


def test_h5md_frame_past_a_stale_end_of_allocation(tmp_path):
    # A writer killed while HDF5 flushed a frame (seen in CI under load, and
    # in 1 of 120 kills of maintainer-style stress runs) leaves the chunks of
    # that frame past the EOA that the superblock records: HDF5 refuses to
    # read them ("addr overflow"), and would allocate new data over them and
    # over anything else that flush wrote. Reading returns the frames before
    # it; appending moves the EOA to the file's end and writes after it.
    from cellflow.io import read_trajectory
    _, path = written_trajectory(tmp_path, 30)
    reference = read_trajectory(path)
    size = stale_end_of_allocation(path, lost=False)
    frames = read_trajectory(path)
    assert list(frames["step"]) == [0, 10, 20]
    assert np.array_equal(frames["position"], reference["position"][:3])
    appended = appended_from(path, 30)
    assert list(appended["step"]) == [0, 10, 20, 30, 40]
    assert np.array_equal(appended["position"][:4], reference["position"])
    assert max(position_chunk_offsets(path, 3)) >= size  # new frames after the old end


def test_h5md_frame_lost_in_a_flush_is_dropped_on_append(tmp_path):
    # As above, and the last frame's position chunk never reached the disk
    # (zeros, which pass Fletcher-32). An appender continuing after that
    # frame (at step 40) drops it, as read_trajectory does, and keeps the
    # frames before it.
    from cellflow.io import read_trajectory
    _, path = written_trajectory(tmp_path, 30)
    reference = read_trajectory(path)
    stale_end_of_allocation(path, lost=True)
    appended = appended_from(path, 40)
    assert list(appended["step"]) == [0, 10, 20, 40, 50]
    assert np.array_equal(appended["position"][:3], reference["position"][:3])


def test_h5md_damaged_number_layout_is_refused(tmp_path):
    # HDF5 converts stored numbers by their precision, which numpy's dtype
    # does not show: a damaged precision (found by fuzzing: 32 -> 0 bits)
    # read the cell indices as zeros without an error. Made here by storing
    # the cell indices as 16-bit-precision int32.
    from cellflow.io import TrajectoryError, read_trajectory
    _, path = written_trajectory(tmp_path, 10)
    assert len(read_trajectory(path)["step"]) == 2
    with h5py.File(path, "r+") as f:
        group = f["particles/all"]
        cell = group["cell"][()]
        del group["cell"]
        narrow = h5py.h5t.NATIVE_INT32.copy()
        narrow.set_precision(16)
        space = h5py.h5s.create_simple(cell.shape)
        plist = h5py.h5p.create(h5py.h5p.DATASET_CREATE)
        plist.set_chunk(cell.shape)
        plist.set_fletcher32()
        dset = h5py.h5d.create(group.id, b"cell", narrow, space, plist)
        dset.write(h5py.h5s.ALL, h5py.h5s.ALL, cell)
    with pytest.raises(TrajectoryError, match="cell: its int32 values are stored in a layout"):
        read_trajectory(path)


def test_h5md_damaged_number_class_is_refused(tmp_path):
    # A datatype's class byte damaged from float to integer (test_fuzz, seed
    # 64) is a consistent integer type: position/time read as the integers
    # of the doubles' bits. The reader knows what the writer stores.
    from cellflow.io import TrajectoryError, read_trajectory
    _, path = written_trajectory(tmp_path, 10)
    with h5py.File(path, "r") as f:
        header = h5py.h5o.get_info(f["particles/all/position/time"].id).addr
    data = bytearray(path.read_bytes())
    # the datatype message: type 3, 24 bytes (a float's), flags 1 (constant), then its body
    datatype = data.index(b"\x03\x00\x18\x00\x01\x00\x00\x00", header, header + 300) + 8
    assert data[datatype] == 0x11  # version 1, class 1 (floating point)
    data[datatype] = 0x10  # class 0 (integer)
    path.write_bytes(bytes(data))
    with pytest.raises(TrajectoryError, match="position/time: u?int64 values, where the writer "
                                              "stores float64"):
        read_trajectory(path)


def test_h5md_species_damaged_past_their_checksum_are_refused(tmp_path):
    # Eight 0xff bytes over the last type and the Fletcher-32 checksum of
    # the species chunk pass the checksum (it cannot tell the words 0x0000
    # and 0xffff apart) and read the last type as -1 (test_fuzz, seeds 39,
    # 56 and 68): types are >= 0, so the reader refuses it.
    from cellflow.io import H5mdTrajectory, TrajectoryError, read_trajectory
    s = cellflow.System(box_l=[5.0, 5.0, 5.0], time_step=0.1)
    s.part.add(pos=np.random.default_rng(0).random((20, 3)) * 5)  # all of type 0
    path = tmp_path / "traj.h5"
    H5mdTrajectory(s, path, every=1).close()
    with h5py.File(path, "r") as f:
        species = f["particles/all/species"]
        assert species[-1] == 0
        info = species.id.get_chunk_info(0)
    data = bytearray(path.read_bytes())
    end = info.byte_offset + info.size
    data[end - 8:end] = b"\xff" * 8
    path.write_bytes(bytes(data))
    with h5py.File(path, "r") as f:  # HDF5 reads it without an error
        assert f["particles/all/species"][-1] == -1
    with pytest.raises(TrajectoryError, match="traj.h5: damaged \\(a particle type below 0"):
        read_trajectory(path)


def test_h5md_bad_paths_fail_before_the_run(tmp_path):
    s = make_system(thermal=False)
    with pytest.raises(ValueError, match="folder .* does not exist"):
        cellflow.io.H5mdTrajectory(s, tmp_path / "no" / "traj.h5")
    (tmp_path / "traj.h5").write_text("precious")
    with pytest.raises(ValueError, match="exists already"):
        cellflow.io.H5mdTrajectory(s, tmp_path / "traj.h5")
    assert (tmp_path / "traj.h5").read_text() == "precious"
    with pytest.raises(ValueError, match="not an HDF5 file"):
        cellflow.io.H5mdTrajectory(s, tmp_path / "traj.h5", mode="a")
    other = cellflow.System(box_l=[10.0] * 3, time_step=0.1)
    other.part.add(pos=[1, 1, 1])
    cellflow.io.H5mdTrajectory(other, tmp_path / "other.h5").close()
    bigger = cellflow.System(box_l=[11.0] * 3, time_step=0.1)
    bigger.part.add(pos=[1, 1, 1])
    with pytest.raises(ValueError, match="another box"):
        cellflow.io.H5mdTrajectory(bigger, tmp_path / "other.h5", mode="a")


def test_shape_observables_of_known_shapes():
    import math
    s = cellflow.System(box_l=[40.0] * 3, time_step=0.1)
    sphere = OifCell(cell_type=OifCellType(system=s, mesh=meshes.sphere(393, 4.0)),
                     particle_type=0, origin=[10, 10, 10])
    # the gyration tensor of nodes on a sphere is R^2/3: D = 0, semi-axes R
    a, _ = sphere.principal_axes()
    assert np.allclose(a, 4.0, rtol=0.01)
    assert sphere.taylor_deformation() < 0.01
    # an ellipsoid turned by 30 degrees about y in the x-z plane: x -> (cos, -sin)
    ell_type = OifCellType(system=s, mesh=meshes.ellipsoid((3.0, 1.0, 1.0), 400))
    ell = OifCell(cell_type=ell_type, particle_type=0, origin=[25, 25, 25],
                  rotate=[0, math.radians(30), 0])
    plain = OifCell(cell_type=ell_type, particle_type=0, origin=[25, 25, 25])
    assert abs(plain.inclination_angle(0, 2)) < 0.1  # the mesh is nearly symmetric
    assert ell.inclination_angle(0, 2) == pytest.approx(plain.inclination_angle(0, 2) - 30.0,
                                                        abs=1e-9)
    # D = (3 - 1)/(3 + 1) for the smooth ellipsoid; the node estimate within 5%
    assert ell.taylor_deformation(plane=(0, 2)) == pytest.approx(0.5, rel=0.05)


def test_cell_observables_and_lb_snapshots(tmp_path):
    s = make_system(thermal=False)
    obs = cellflow.io.CellObservables(s, tmp_path / "cells.h5", every=10)
    s.integrator.run(30)
    obs.close()
    with h5py.File(tmp_path / "cells.h5", "r") as f:
        assert list(f["cells/1/step"][:]) == [0, 10, 20, 30]
        assert f["cells/0/center"].shape == (4, 3)
        assert np.allclose(f["cells/1/volume"][-1], s.cells[1].volume())
    cellflow.io.write_lb_snapshot(s.lb, tmp_path / "lb.h5")
    with h5py.File(tmp_path / "lb.h5", "r") as f:
        assert f["step_15/velocity"].shape == (12, 12, 14, 3)
    with pytest.raises(ValueError, match="snapshot 'step_15' already"):
        cellflow.io.write_lb_snapshot(s.lb, tmp_path / "lb.h5")


def test_review_regressions(tmp_path):
    # a boundary in use keeps its velocity (the core cannot follow a change)
    s = make_system(thermal=False)
    with pytest.raises(ValueError, match="velocity of a boundary in use"):
        s.lb.boundaries[1].velocity = [0, 0.03, 0]
    # an empty system has nothing to write, and no half-made file is left
    empty = cellflow.System(box_l=[5.0] * 3, time_step=0.1)
    with pytest.raises(ValueError, match="no particles"):
        cellflow.io.H5mdTrajectory(empty, tmp_path / "e.h5")
    assert not (tmp_path / "e.h5").exists()
    # bad axes are refused before anything is registered
    with pytest.raises(ValueError, match="'flow_axis' must be <= 2"):
        cellflow.io.CellObservables(s, tmp_path / "c.h5", flow_axis=5)
    assert s._outputs == []
    # appending after a restart drops the frames written after the checkpoint
    traj = cellflow.io.H5mdTrajectory(s, tmp_path / "t.h5", every=10)
    s.integrator.run(10)
    checkpoint.save(s, tmp_path / "run.chk")
    s.integrator.run(20)
    traj.close()
    b = checkpoint.load(tmp_path / "run.chk")
    again = cellflow.io.H5mdTrajectory(b, tmp_path / "t.h5", every=10, mode="a")
    b.integrator.run(20)
    again.close()
    with h5py.File(tmp_path / "t.h5", "r") as f:
        assert list(f["particles/all/position/step"][:]) == [0, 10, 20, 30]
        assert [x.decode() for x in f["particles/all/box"].attrs["boundary"]] == ["periodic"] * 3
