"""Particles (membrane nodes and free point masses), ESPResSo style.

``system.part.add(pos=..., ...)`` adds one particle (``pos`` a 3-vector) or
many (``pos`` an (n, 3) array) and returns a :class:`ParticleSlice`;
``system.part.all()`` and ``system.part.by_ids(ids)`` give slices whose
properties are numpy arrays: ``pos`` (n, 3), ``v``, ``f`` (total force of the
last force calculation), ``ext_force``, ``mass`` (n,), ``type`` (n,), ``fix``
(n, 3) booleans, ``cell`` (n,) the id of the cell a node belongs to (-1 for
free particles). Positions are not folded into the box.
"""

import numpy as np

from ._params import ParameterError, parse, real, integer


def _rows(obj, name, value, n):
    """An (n, 3) float array from one 3-vector (broadcast) or n of them."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"{obj}: '{name}' must be 3-vectors (got {value!r})") from None
    if arr.shape == (3,):
        arr = np.tile(arr, (n, 1))
    if arr.shape != (n, 3):
        raise ParameterError(f"{obj}: '{name}' must be a 3-vector or an ({n}, 3) array "
                             f"(got shape {arr.shape})")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"{obj}: '{name}' must be finite")
    return np.ascontiguousarray(arr)


def _column(obj, name, value, n, kind):
    arr = np.asarray(value)
    if arr.ndim == 0:
        arr = np.full(n, arr)
    if arr.shape != (n,):
        raise ParameterError(f"{obj}: '{name}' must be a number or {n} numbers "
                             f"(got shape {arr.shape})")
    if kind is int:
        if arr.dtype.kind not in "iu":
            raise ParameterError(f"{obj}: '{name}' must be integers (got {value!r})")
        return [integer(obj, name, x) for x in arr]
    return [real(obj, name, x) for x in arr]


def _fix_bits(obj, value, n):
    arr = np.asarray(value, dtype=bool)
    if arr.shape == (3,):
        arr = np.tile(arr, (n, 1))
    if arr.shape != (n, 3):
        raise ParameterError(f"{obj}: 'fix' must be 3 booleans or an ({n}, 3) array")
    return [int(b[0]) | int(b[1]) << 1 | int(b[2]) << 2 for b in arr]


class ParticleSlice:
    """A set of particles; its properties get and set numpy arrays."""

    def __init__(self, system, ids):
        self._system = system
        # (a range's items are ints already: list() is 5x faster than the loop)
        self._ids = list(ids) if isinstance(ids, range) else [int(i) for i in ids]

    @property
    def id(self):
        """Particle ids (n,)."""
        return np.array(self._ids, dtype=int)

    def __len__(self):
        return len(self._ids)

    def _core(self):
        return self._system._core

    def _vec(name, doc):
        def get(self):
            return getattr(self._core(), "get_" + name)(self._ids)

        def set_(self, value):
            getattr(self._core(), "set_" + name)(
                self._ids, _rows("Particles", name, value, len(self._ids)))
        return property(get, set_, doc=doc)

    pos = _vec("pos", "Positions (n, 3), length units, not folded.")
    v = _vec("v", "Velocities (n, 3).")
    ext_force = _vec("ext_force", "Constant external force on each particle (n, 3).")
    del _vec

    @property
    def f(self):
        """Total force (n, 3) of the last force calculation (read-only)."""
        return self._core().get_f(self._ids)

    @property
    def mass(self):
        """Masses (n,); assign one number or n of them."""
        return np.array(self._core().get_mass(self._ids))

    @mass.setter
    def mass(self, value):
        self._core().set_mass(self._ids, _column("Particles", "mass", value, len(self), float))

    @property
    def type(self):
        """Particle types (n,), integers >= 0; they select the interactions and
        the per-type LB friction. Assign one integer or n of them."""
        return np.array(self._core().get_int(self._ids, "type"), dtype=int)

    @type.setter
    def type(self, value):
        self._core().set_type(self._ids, _column("Particles", "type", value, len(self), int))

    @property
    def fix(self):
        """(n, 3) booleans: fixed coordinates keep their position and velocity."""
        bits = np.array(self._core().get_int(self._ids, "fix"), dtype=int)
        return np.stack([(bits >> k) & 1 for k in range(3)], axis=1).astype(bool)

    @fix.setter
    def fix(self, value):
        self._core().set_fix(self._ids, _fix_bits("Particles", value, len(self)))

    @property
    def cell(self):
        """Id of the cell each particle belongs to (n,), -1 for free particles
        (read-only)."""
        return np.array(self._core().get_int(self._ids, "cell"), dtype=int)


class _Removed:
    """The nodes of a cell that ``part.clear()`` removed: any use is an error."""

    def __getattr__(self, name):
        raise RuntimeError("this OifCell was removed by system.part.clear()")

    def __len__(self):
        raise RuntimeError("this OifCell was removed by system.part.clear()")


class ParticleList:
    """``system.part``: adds and selects particles."""

    def __init__(self, system):
        self._system = system

    def __len__(self):
        return self._system._core.n_particles

    def add(self, **kwargs):
        """Add particles: ``pos`` (3-vector or (n, 3)), optional ``v``, ``mass``
        (default 1), ``type`` (default 0), ``ext_force``, ``fix``."""
        p = parse("Particles.add", kwargs, required=("pos",),
                  optional={"v": (0., 0., 0.), "mass": 1.0, "type": 0,
                            "ext_force": None, "fix": None})
        pos = np.asarray(p["pos"], dtype=float)
        n = 1 if pos.shape == (3,) else (pos.shape[0] if pos.ndim == 2 else -1)
        if n < 1:
            raise ParameterError(f"Particles.add: 'pos' must be a 3-vector or an (n, 3) array "
                                 f"(got shape {pos.shape})")
        # parse everything before adding anything: a bad value adds nothing
        ext = None if p["ext_force"] is None else _rows("Particles.add", "ext_force",
                                                          p["ext_force"], n)
        fix = None if p["fix"] is None else _fix_bits("Particles.add", p["fix"], n)
        core = self._system._core
        first = core.add_particles(_rows("Particles.add", "pos", pos, n),
                                   _rows("Particles.add", "v", p["v"], n),
                                   _column("Particles.add", "mass", p["mass"], n, float),
                                   _column("Particles.add", "type", p["type"], n, int))
        new = ParticleSlice(self._system, range(first, first + n))
        if ext is not None:
            core.set_ext_force(new._ids, ext)
        if fix is not None:
            core.set_fix(new._ids, fix)
        return new

    def all(self):
        """All particles, as a :class:`ParticleSlice`."""
        return ParticleSlice(self._system, range(len(self)))

    def clear(self):
        """Remove every particle and every cell (``OifCell`` objects of this
        system become invalid); the next particle gets id 0 again.
        Interactions, constraints, the thermostat and the fluid stay."""
        if self._system._outputs:
            raise ValueError("Particles.clear: close the trajectory writers of this system "
                             "first (they refer to its particles)")
        self._system._core.clear_particles()
        for cell in self._system.cells:
            cell.nodes = _Removed()
        self._system.cells = []

    def by_ids(self, ids):
        """The particles with the given ids (an integer or a sequence), as a
        :class:`ParticleSlice` in that order."""
        ids = np.atleast_1d(np.asarray(ids))
        if ids.ndim != 1 or (ids.size and ids.dtype.kind not in "iu"):
            raise ParameterError(f"Particles.by_ids: 'ids' must be integers (got {ids!r})")
        return ParticleSlice(self._system, [integer("Particles.by_ids", "ids", i, minimum=0)
                                            for i in ids])
