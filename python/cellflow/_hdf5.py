"""Checks of HDF5 datasets read back from files that may be damaged."""

import itertools

import numpy as np


def type_problem(dset):
    """What is wrong with how a dataset stores its numbers, or None.

    HDF5 converts a stored number by its precision and bit offset, which the
    numpy dtype does not show: a damaged precision reads as other numbers
    without an error (0 bits: zeros). The writers store native types."""
    import h5py
    if dset.dtype.kind in "iuf" and not dset.id.get_type().equal(h5py.h5t.py_create(dset.dtype)):
        return f"its {dset.dtype} values are stored in a layout the writer does not make"
    return None


def chunk_problem(dset, file_size, rows=None):
    """What is wrong with the storage of a chunked dataset, or None.

    HDF5 reads a chunk that its index cannot find as fill values (zeros), and
    a chunk whose filter mask or filter pipeline is damaged without its
    checksum: both would give wrong values without an error. So every chunk must be there, in place, with
    all filters applied; and an uncompressed dataset cannot be larger than the
    file (a damaged count would otherwise allocate it). Its numbers must be
    stored as the writers store them (type_problem). ``rows``: check only
    the first ``rows`` entries along the first axis (the complete frames of a
    trajectory; the datasets may hold a partly written one beyond them)."""
    problem = type_problem(dset)
    if problem is not None:
        return problem
    if dset.size == 0:
        return None
    if int(dset.size) * dset.dtype.itemsize > file_size:
        return f"claims {dset.shape} values, more than the file holds"
    if dset.chunks is None:
        return "not stored in chunks"
    shape = dset.shape if rows is None else (min(rows, dset.shape[0]),) + dset.shape[1:]
    expected = int(np.prod([-(-n // c) for n, c in zip(shape, dset.chunks)]))
    found = dset.id.get_num_chunks()
    if found < expected:
        return f"{found} of its {expected} chunks found"
    # Look every chunk up by its coordinates, as a read does. Stored
    # uncompressed, a chunk holds its values plus 4 bytes of Fletcher-32: a
    # chunk of another size was written with a filter the dataset has lost.
    stored = int(np.prod(dset.chunks)) * dset.dtype.itemsize + (4 if dset.fletcher32 else 0)
    for corner in itertools.product(*(range(0, n, c) for n, c in zip(shape, dset.chunks))):
        info = dset.id.get_chunk_info_by_coord(corner)
        if info.byte_offset is None or info.filter_mask != 0:
            return f"the chunk at {corner} is missing or skips its checksum"
        if info.size != stored:
            return f"the chunk at {corner} holds {info.size} bytes, not {stored}"
    return None


def stored_rows(dset, rows):
    """How many of the first ``rows`` entries along the first axis of a
    chunked dataset have all their chunks stored, and whether a stored chunk
    follows a missing one. A writer killed between extending a dataset and
    writing its new frame leaves missing chunks at the end (an unfinished
    frame); a missing chunk before stored ones is damage."""
    if rows == 0 or dset.chunks is None:
        return rows, False
    c0 = dset.chunks[0]
    others = [range(0, n, c) for n, c in zip(dset.shape[1:], dset.chunks[1:])]
    complete, hole = None, False
    for k in range(-(-rows // c0)):
        present = all(dset.id.get_chunk_info_by_coord((k * c0,) + corner).byte_offset is not None
                      for corner in itertools.product(*others))
        if not present and complete is None:
            complete = k * c0
        elif present and complete is not None:
            hole = True
            break
    return (rows if complete is None else complete), hole
