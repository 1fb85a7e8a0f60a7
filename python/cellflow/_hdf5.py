"""Checks of HDF5 files and datasets read back that may be damaged."""

import itertools
import math
import os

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


def _chunk_lookup(dset, index):
    """A function from a chunk's corner to its (address, size, filter mask),
    the address None for a chunk not stored: from ``index`` (the chunks of
    the dataset found by :func:`walk`) or, without one, from HDF5 (whose
    lookup costs a time that grows with the number of chunks)."""
    if index is not None:
        return lambda corner: index.get(tuple(corner), (None, 0, 0))

    def lookup(corner):
        info = dset.id.get_chunk_info_by_coord(corner)
        return info.byte_offset, info.size, info.filter_mask
    return lookup


def dataset_index(indexes, dset):
    """The chunks of ``dset`` in ``indexes`` (from :func:`require_intact`), or None."""
    import h5py
    if indexes is None:
        return None
    return indexes.get(h5py.h5o.get_info(dset.id).addr, {})


def chunk_problem(dset, file_size, rows=None, index=None):
    """What is wrong with the storage of a chunked dataset, or None.

    HDF5 reads a chunk that its index cannot find as fill values (zeros), and
    a chunk whose filter mask or filter pipeline is damaged without its
    checksum: both would give wrong values without an error. So every chunk must be there, in place, with
    all filters applied; and an uncompressed dataset cannot be larger than the
    file (a damaged count would otherwise allocate it). Its numbers must be
    stored as the writers store them (type_problem). ``rows``: check only
    the first ``rows`` entries along the first axis (the complete frames of a
    trajectory; the datasets may hold a partly written one beyond them).
    ``index``: the dataset's chunks as :func:`walk` found them (see
    :func:`_chunk_lookup`)."""
    problem = type_problem(dset)
    if problem is not None:
        return problem
    values = math.prod(dset.shape)  # (h5py's dset.size overflows on a damaged shape)
    if values == 0:
        return None
    if values * dset.dtype.itemsize > file_size:
        return f"claims {dset.shape} values, more than the file holds"
    if dset.chunks is None:
        return "not stored in chunks"
    shape = dset.shape if rows is None else (min(rows, dset.shape[0]),) + dset.shape[1:]
    expected = int(np.prod([-(-n // c) for n, c in zip(shape, dset.chunks)]))
    found = len(index) if index is not None else dset.id.get_num_chunks()
    if found < expected:
        return f"{found} of its {expected} chunks found"
    # Every chunk of the index must be found by its own coordinates, at a
    # place of its own: a damaged key hides a chunk (its values read as fill
    # values) or shadows another one (read in its place). Stored
    # uncompressed, a chunk holds its values plus 4 bytes of Fletcher-32: a
    # chunk of another size was written with a filter the dataset has lost.
    lookup = _chunk_lookup(dset, index)
    stored = int(np.prod(dset.chunks)) * dset.dtype.itemsize + (4 if dset.fletcher32 else 0)
    places = set()
    for corner in itertools.product(*(range(0, n, c) for n, c in zip(dset.shape, dset.chunks))):
        address, size, mask = lookup(corner)
        if address is None:
            if all(k < n for k, n in zip(corner, shape)):
                return f"the chunk at {corner} is missing"
            continue  # beyond the complete rows: a frame not written yet
        if mask != 0:
            return f"the chunk at {corner} skips its checksum"
        if size != stored:
            return f"the chunk at {corner} holds {size} bytes, not {stored}"
        if address in places:
            return f"the chunk at {corner} is another chunk's"
        places.add(address)
    if len(places) != found:
        return f"{found - len(places)} of its {found} chunks are not where their index says"
    return None


def stored_rows(dset, rows, index=None):
    """How many of the first ``rows`` entries along the first axis of a
    chunked dataset have all their chunks stored, and whether a stored chunk
    follows a missing one. A writer killed between extending a dataset and
    writing its new frame leaves missing chunks at the end (an unfinished
    frame); a missing chunk before stored ones is damage. ``index``: as in
    :func:`chunk_problem`."""
    if rows == 0 or dset.chunks is None:
        return rows, False
    lookup = _chunk_lookup(dset, index)
    c0 = dset.chunks[0]
    others = [range(0, n, c) for n, c in zip(dset.shape[1:], dset.chunks[1:])]
    complete, hole = None, False
    for k in range(-(-rows // c0)):
        present = all(lookup((k * c0,) + corner)[0] is not None
                      for corner in itertools.product(*others))
        if not present and complete is None:
            complete = k * c0
        elif present and complete is not None:
            hole = True
            break
    return (rows if complete is None else complete), hole


_SIGNATURE = b"\x89HDF\r\n\x1a\n"


def group_problem(path):
    """The first sign of damage in the structures of the HDF5 file at
    ``path``, or None. CellFlow's files have the format of HDF5 1.6
    (superblock version 0), whose metadata carry no checksum, and libhdf5
    1.10 trusts what it finds there: test_fuzz found local heap sizes and
    B-tree addresses that crash the process, and layout messages and header
    continuations that kill it with SIGFPE or a segfault. So the readers walk
    the file here first, from the superblock through each group's object
    header and its entry's cache (HDF5 reads both): the groups' B-trees,
    symbol nodes and local heaps, and each dataset's layout and chunk
    B-tree. A structure that is missing, does not fit in the file, is met
    twice, or holds keys HDF5's search would miss is refused, and so are
    values that share bytes with a structure or with other values. Files of
    other superblock versions are left to HDF5 (2 and 3 carry checksums)."""
    return walk(path)[0]


def walk(path):
    """(:func:`group_problem`, the chunks of the file's chunked datasets by
    the address of the dataset's object header: a dict from a chunk's corner
    to its address, size and filter mask; None for a file not walked)."""
    import mmap
    with open(os.fspath(path), "rb") as fh:
        if os.fstat(fh.fileno()).st_size < 96:
            return None, None  # too short for a superblock: HDF5 refuses it itself
        with mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ) as data:
            w = _GroupWalk(data)
            problem = w.problem()
            return problem, (w.indexes if w.walked else None)


def require_intact(path, error, what):
    """Raises ``error`` ("<what> <path>: damaged (...)") if the existing
    file at ``path`` fails :func:`group_problem`; a missing file passes.
    Returns the chunks found (see :func:`walk`), or None."""
    path = os.fspath(path)
    if not os.path.isfile(path):
        return None
    try:
        problem, indexes = walk(path)
    except OSError as e:
        raise error(f"{what} {path}: cannot be read ({e.strerror})") from None
    if problem is not None:
        raise error(f"{what} {path}: damaged ({problem})")
    return indexes


class _GroupWalk:
    """The walk of :func:`group_problem` over a superblock-0 file (HDF5
    File Format Specification: the version 0 superblock, symbol table
    entries, version-1 object headers and their symbol table, dataspace,
    datatype and layout (version 3) messages, v1 B-trees of group nodes and
    of chunks, symbol table nodes and local heaps)."""

    def __init__(self, data):
        self.data, self.size = data, len(data)
        self.problems, self.seen, self.nodes = [], set(), set()
        self.spans = []  # (first byte, end, what, values?): the structures and values met
        self.indexes = {}  # per dataset (its header's address): its chunks by corner
        self.walked = False  # a file of the format walked here

    def u(self, offset, n):
        return int.from_bytes(self.data[offset:offset + n], "little")

    def problem(self):
        data = self.data
        start = next((s for s in (0, 512, 1024, 2048, 4096) if s + 96 <= self.size
                      and data[s:s + 8] == _SIGNATURE), None)
        if start is None or data[start + 8] != 0:
            return None  # not found (HDF5 says so), or not version 0
        self.so, self.sl = data[start + 13], data[start + 14]
        if self.so != 8 or self.sl != 8:
            return None  # not written by CellFlow's HDF5 (8-byte addresses)
        self.leaf_k, self.node_k = self.u(start + 16, 2), self.u(start + 18, 2)
        # the writers make no free-space or driver information block (HDF5
        # 1.10 could not flush a file that names one, and crashed at exit:
        # test_fuzz, seed 13)
        if self.u(start + 32, 8) != 2**64 - 1 or self.u(start + 48, 8) != 2**64 - 1:
            self.problems.append("the superblock names a free-space or driver information "
                                 "block, which the writers do not make")
            return self.problems[0]
        self.base = start  # HDF5 takes the superblock's place as the base address
        self.walked = True
        self.span(start, 96, "the superblock")
        self.entry(start + 56, depth=0)  # the root group's symbol table entry
        if not self.problems:
            self.overlaps()
        return self.problems[0] if self.problems else None

    def span(self, offset, length, what, values=False):
        """Notes ``length`` bytes at file ``offset`` as a structure, or as a
        dataset's values."""
        self.spans.append((offset, offset + length, what, values))

    def overlaps(self):
        """Values that share bytes with a structure or with other values: a
        damaged chunk address (a chunk read from a node's unused, zeroed
        part passes its checksum: Fletcher-32 of zeros is 0)."""
        end, last, last_values = 0, None, False
        for first, stop, what, values in sorted(self.spans):
            if first < end and (values or last_values):
                self.problems.append(f"{what} overlap {last}")
                return
            if stop > end:
                end, last, last_values = stop, what, values

    def at(self, address, length, what):
        """The file offset of ``length`` bytes at ``address``, or None (noted)."""
        offset = self.base + address
        if offset + length > self.size:
            self.problems.append(f"{what} at {address} lies past the end of the file")
            return None
        return offset

    def entry(self, offset, depth):
        """A symbol table entry: a group's B-tree and heap, from its object
        header and from the entry's cache, if it has one (HDF5 reads both)."""
        if depth > 32 or self.problems:
            return
        messages = self.messages(self.u(offset + 8, 8))
        tables = [self.symbol_table(messages)]
        if tables[0] is None:  # not a group: a dataset, whose layout HDF5 reads on opening it
            self.layout(messages, self.u(offset + 8, 8))
        if self.u(offset + 16, 4) == 1:
            tables.append((self.u(offset + 24, 8), self.u(offset + 32, 8)))
        for table in tables:
            if table is not None and table not in self.seen:
                self.seen.add(table)
                self.heap(table[1])
                self.tree(table[0], depth)

    def messages(self, address):
        """The messages (type, offset of the body, size) of the version-1
        object header at ``address``, with its continuation blocks; empty if
        there is none we read there."""
        offset = self.base + address
        if offset + 16 > self.size or self.data[offset] != 1:
            return []
        found, blocks, visited = [], [(offset + 16, self.u(offset + 8, 4))], 0
        self.span(offset, 16, f"the object header at {address}")
        while blocks and visited < 64:
            begin, length = blocks.pop()
            visited += 1
            end = min(begin + length, self.size)
            self.span(begin, end - begin, f"the object header at {address}")
            p = begin
            while p + 8 <= end:
                kind, size = self.u(p, 2), self.u(p + 2, 2)
                body = p + 8
                if body + size > end:
                    break
                if self.data[p + 4] & ~0x05:  # flags: HDF5 writes constant (1) and
                    # do-not-share (4) in this format, no shared, shareable or unknown
                    # message (a dataspace marked shareable crashed the appender:
                    # test_fuzz, seed 91)
                    self.problems.append(f"the object header at {address} holds a message "
                                         f"with flags {self.data[p + 4]}, which the writers do "
                                         "not set")
                    return found
                found.append((kind, body, size))
                if kind == 0x10 and size >= 16:  # continuation
                    block = self.at(self.u(body, 8), self.u(body + 8, 8),
                                    f"the continuation of the object header at {address}")
                    if block is None:  # (HDF5 follows it: a segfault in test_fuzz)
                        return found
                    blocks.append((block, self.u(body + 8, 8)))
                p = body + size
        return found

    def symbol_table(self, messages):
        """(B-tree, heap) of a group's symbol table message, or None (a
        dataset, or not a header we read)."""
        return next(((self.u(body, 8), self.u(body + 8, 8)) for kind, body, size in messages
                     if kind == 0x11 and size >= 16), None)

    def layout(self, messages, address):
        """A dataset's storage layout (message version 3, as HDF5 1.10 writes
        for this format) against its dataspace: libhdf5 divides by the chunk
        sizes and trusts the layout class (a damaged one killed the process
        with SIGFPE in test_fuzz)."""
        space = self.dataspace(messages)
        rank = None if space is None else len(space)
        element = next((self.u(body + 4, 4) for kind, body, size in messages
                        if kind == 0x03 and size >= 8), None)
        filters = self.filters(messages)
        for kind, body, size in messages:
            if kind != 0x08:
                continue
            where = f"the dataset at {address}"
            if size < 2 or self.data[body] != 3:
                self.problems.append(f"{where} has a layout message of a version HDF5 1.10 "
                                     "does not write here")
                return
            layout_class = self.data[body + 1]
            if layout_class == 2:  # chunked: dimensionality, index address, sizes
                dims = self.data[body + 2] if size >= 3 else 0
                if size < 3 + 8 + 4 * dims or rank is None or dims != rank + 1:
                    self.problems.append(f"{where} has a chunk layout that does not fit "
                                         f"its dataspace")
                    return
                chunk = [self.u(body + 11 + 4 * k, 4) for k in range(dims)]
                if min(chunk) == 0:
                    self.problems.append(f"{where} has chunks of size 0")
                elif chunk[-1] != element or any(c > m for c, m in zip(chunk, space) if m):
                    # (a chunk wider than a fixed dimension: a segfault on reading)
                    self.problems.append(f"{where} has chunks of {chunk[:-1]} values of "
                                         f"{chunk[-1]} bytes, which do not fit it")
                elif self.u(body + 3, 8) != 2**64 - 1:  # chunks written
                    # stored uncompressed: its values, with Fletcher-32's 4 bytes if
                    # it has that filter (id 3); other filters: any size
                    sizes = None if filters - {3} else {math.prod(chunk) + 4 * (3 in filters)}
                    self.chunk_tree(self.u(body + 3, 8), chunk, sizes, where,
                                    self.indexes.setdefault(address, {}), depth=0)
            elif layout_class == 1:  # contiguous: address and size
                if size < 18:
                    self.problems.append(f"{where} has a truncated layout")
                elif self.u(body + 2, 8) != 2**64 - 1:
                    offset = self.at(self.u(body + 2, 8), self.u(body + 10, 8),
                                     f"the values of {where}")
                    if offset is not None:
                        self.span(offset, self.u(body + 10, 8), f"the values of {where}", True)
            elif layout_class == 0:  # compact: the values in the message
                if size < 4 or 4 + self.u(body + 2, 2) > size:
                    self.problems.append(f"{where} has a compact layout larger than its message")
            else:
                self.problems.append(f"{where} has an unknown layout class {layout_class}")

    def dataspace(self, messages):
        """The largest extent of each dimension of a dataspace message of
        version 1 (0: unlimited; the current extent where none is given), or
        None (no such message)."""
        for kind, body, size in messages:
            if kind != 0x01 or size < 8 or self.data[body] != 1:
                continue
            rank, has_max = self.data[body + 1], self.data[body + 2] & 1
            if size < 8 + 8 * rank * (1 + has_max):
                return None
            at = body + 8 + 8 * rank if has_max else body + 8
            return [0 if self.u(at + 8 * k, 8) == 2**64 - 1 else self.u(at + 8 * k, 8)
                    for k in range(rank)]
        return None

    def filters(self, messages):
        """The ids of the filters in a dataset's filter pipeline message
        (version 1: a name padded to 8 bytes and client data padded to
        pairs of 4-byte values after each 8-byte description)."""
        for kind, body, size in messages:
            if kind != 0x0B or size < 8 or self.data[body] != 1:
                continue
            ids, p, end = set(), body + 8, body + size
            for _ in range(self.data[body + 1]):
                if p + 8 > end:
                    break
                name, values = self.u(p + 2, 2), self.u(p + 6, 2)
                ids.add(self.u(p, 2))
                p += 8 + -(-name // 8) * 8 + 4 * (values + values % 2)
            return ids
        return set()

    def chunk_tree(self, address, chunk, sizes, where, index, depth, bounds=None):
        """A v1 B-tree node of the chunks of a dataset (``chunk``: the chunk
        sizes, the element size last), and the chunks below it. A key holds
        a chunk's size, its filter mask and its offsets; HDF5 finds a chunk
        by a binary search over the keys, so they must rise from key to key,
        and a child's keys must lie between the two keys around it in its
        parent; a chunk's offsets are multiples of the chunk sizes (0 for
        the element). ``sizes``: the sizes a stored chunk may have (None:
        any). The chunks go to ``index``."""
        dims = len(chunk)
        if depth > 32 or self.problems or not self.visit(address, f"a chunk node of {where}"):
            return
        offset = self.at(address, 24, f"a chunk node of {where}")
        if offset is None:
            return
        if self.data[offset:offset + 4] != b"TREE" or self.data[offset + 4] != 1:
            self.problems.append(f"no chunk B-tree node of {where} at {address}")
            return
        level, used, key = self.data[offset + 5], self.u(offset + 6, 2), 8 + 8 * dims
        if used > 2 * 32:  # 2 K children at most (K: HDF5's default of 32 for chunk trees)
            self.problems.append(f"the chunk node of {where} at {address} claims {used} children")
            return
        if self.at(address, 24 + used * (key + 8) + key, f"a chunk node of {where}") is None:
            return
        # HDF5 allocates a node for 2 K children: a chunk address damaged into
        # its unused (zeroed) part must overlap it
        self.span(offset, min(24 + 64 * (key + 8) + key, self.size - offset),
                  f"a chunk node of {where}")
        entry = [offset + 24 + k * (key + 8) for k in range(used + 1)]
        keys = [tuple(self.u(e + 8 + 8 * d, 8) for d in range(dims)) for e in entry]
        if any(a >= b for a, b in zip(keys, keys[1:])) or \
                (bounds is not None and (keys[0] < bounds[0] or keys[-1] > bounds[1])) or \
                any(k[-1] != 0 or any(o % c for o, c in zip(k, chunk)) for k in keys[:-1]):
            self.problems.append(f"the chunk node of {where} at {address} has keys out of order "
                                 "or off the grid of chunks")
            return
        for k in range(used):
            child = self.u(entry[k] + key, 8)
            if level > 0:
                self.chunk_tree(child, chunk, sizes, where, index, depth + 1,
                                (keys[k], keys[k + 1]))
                continue
            size = self.u(entry[k], 4)
            if sizes is not None and size not in sizes:
                self.problems.append(f"a chunk of {where} holds {size} bytes, not {min(sizes)}")
                return
            chunk = self.at(child, size, f"a chunk of {where}")
            if chunk is None:
                return
            self.span(chunk, size, f"the values of {where}", True)
            index[keys[k][:-1]] = (child, size, self.u(entry[k] + 4, 4))

    def heap(self, address):
        offset = self.at(address, 32, "a local heap")
        if offset is None:
            return
        if self.data[offset:offset + 4] != b"HEAP":
            self.problems.append(f"no local heap at {address}")
            return
        size, data_address = self.u(offset + 8, 8), self.u(offset + 24, 8)
        if size > self.size or self.base + data_address + size > self.size:
            self.problems.append(f"the local heap at {address} claims {size} bytes at "
                                 f"{data_address}, past the end of the file")
            return
        self.span(offset, 32, f"the local heap at {address}")
        self.span(self.base + data_address, size, f"the local heap at {address}")

    def visit(self, address, what):
        """False (noted) if the node at ``address`` was met before: the tree
        of a group holds each node once, and a loop would never end."""
        if address in self.nodes:
            self.problems.append(f"{what} at {address} is met twice (a loop)")
            return False
        self.nodes.add(address)
        return True

    def tree(self, address, depth):
        """A v1 B-tree node of a group, and the symbol nodes below it."""
        if depth > 32 or self.problems or not self.visit(address, "the B-tree node"):
            return
        offset = self.at(address, 24, "a B-tree node")
        if offset is None:
            return
        if self.data[offset:offset + 4] != b"TREE" or self.data[offset + 4] != 0:
            self.problems.append(f"no group B-tree node at {address}")
            return
        level, used = self.data[offset + 5], self.u(offset + 6, 2)
        if used > 2 * (self.node_k if level > 0 else self.leaf_k) or \
                self.at(address, 24 + 8 + 16 * used, "a B-tree node") is None:
            self.problems.append(f"the B-tree node at {address} claims {used} children")
            return
        self.span(offset, min(24 + 8 + 32 * self.node_k, self.size - offset),
                  f"the B-tree node at {address}")  # allocated for 2 K children
        for k in range(used):
            child = self.u(offset + 24 + 8 + 16 * k, 8)
            if level > 0:
                self.tree(child, depth + 1)
            else:
                self.symbols(child, depth)

    def symbols(self, address, depth):
        """A symbol table node: the entries of one group's members."""
        if self.problems or not self.visit(address, "the symbol node"):
            return
        offset = self.at(address, 8, "a symbol node")
        if offset is None:
            return
        if self.data[offset:offset + 4] != b"SNOD":
            self.problems.append(f"no symbol node at {address}")
            return
        count = self.u(offset + 6, 2)
        if count > 2 * self.leaf_k or self.at(address, 8 + 40 * count, "a symbol node") is None:
            self.problems.append(f"the symbol node at {address} claims {count} entries")
            return
        self.span(offset, min(8 + 80 * self.leaf_k, self.size - offset),
                  f"the symbol node at {address}")  # allocated for 2 K entries
        for k in range(count):
            self.entry(offset + 8 + 40 * k, depth + 1)
