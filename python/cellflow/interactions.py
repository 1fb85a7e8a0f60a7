"""Short-range repulsion: between particle types and against constraint shapes.

ESPResSo style::

    system.non_bonded_inter[0, 0].soft_sphere.set_params(a=1e-4, n=1.2, cutoff=0.5)
    system.constraints.add(shape=tube, particle_type=10)
    system.non_bonded_inter[0, 10].soft_sphere.set_params(a=1e-3, n=1.2, cutoff=0.5)

Soft sphere: V(d) = a d^-n for 0 < d < cutoff, d = r - offset, r the distance
between two particles or from a particle to the shape's surface. Nodes of
the same cell never interact through these (their membrane keeps them
apart). A particle that gets inside a constraint or closer than ``offset`` to
another stops the run with a :class:`cellflow.SimulationError` (cells never
cross silently). Pairs are found with a Verlet list: see
``system.cell_system.skin``.
"""

import numpy as np

from ._params import ParameterError, parse, real, integer
from .shapes import Shape


class SoftSphere:
    """The soft-sphere repulsion of one pair of particle types:
    ``system.non_bonded_inter[t1, t2].soft_sphere``."""

    def __init__(self, system, types):
        self._system = system
        self._types = types

    def set_params(self, **kwargs):
        """Set V(d) = a d^-n for 0 < d < cutoff, d = r - offset: ``a``
        (energy x length^n), ``n``, ``cutoff`` (length) and optionally
        ``offset`` (length, default 0)."""
        p = parse("SoftSphere", kwargs, required=("a", "n", "cutoff"), optional={"offset": 0.0})
        self._system._core.set_soft_sphere(*self._types,
                                           *(real("SoftSphere", k, p[k])
                                             for k in ("a", "n", "cutoff", "offset")))

    def get_params(self):
        """The parameters as a dict, or None when not set."""
        return self._system._core.get_soft_sphere(*self._types)


class _Pair:
    def __init__(self, system, types):
        self.soft_sphere = SoftSphere(system, types)


class NonBondedInteractions:
    """``system.non_bonded_inter[type1, type2]``."""

    def __init__(self, system):
        self._system = system

    def __getitem__(self, key):
        if not (isinstance(key, tuple) and len(key) == 2):
            raise ParameterError("non_bonded_inter: use [type1, type2]")
        types = tuple(integer("non_bonded_inter", "type", t, minimum=0) for t in key)
        return _Pair(self._system, types)


class Constraint:
    """A shape that repels particles (through the pair interaction of its type)."""

    def __init__(self, system, index, shape, particle_type):
        self._system = system
        self._index = index
        self.shape = shape
        self.particle_type = particle_type

    def total_force(self):
        """Force of the particles on the shape during the last force calculation."""
        return np.array(self._system._core.constraint_forces()[self._index])


class Constraints:
    """``system.constraints.add(shape=, particle_type=)``."""

    def __init__(self, system):
        self._system = system
        self._list = []

    def add(self, **kwargs):
        """Add a constraint: ``shape`` (a :mod:`cellflow.shapes` shape) repels
        the particles through the soft-sphere interaction of the pair
        (particle's type, ``particle_type``). Returns the :class:`Constraint`."""
        p = parse("constraints.add", kwargs, required=("shape", "particle_type"))
        if not isinstance(p["shape"], Shape):
            raise ParameterError(f"constraints.add: 'shape' must be a cellflow.shapes shape "
                                 f"(got {p['shape']!r})")
        ptype = integer("constraints.add", "particle_type", p["particle_type"], minimum=0)
        index = self._system._core.add_constraint(p["shape"]._core, ptype)
        c = Constraint(self._system, index, p["shape"], ptype)
        self._list.append(c)
        return c

    def __iter__(self):
        return iter(self._list)

    def __len__(self):
        return len(self._list)
