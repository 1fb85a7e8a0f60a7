"""The D3Q19 lattice-Boltzmann fluid.

Scheme: MRT collision in the mode basis of ESPResSo 4.x (Dünweg, Schiller & Ladd,
Phys. Rev. E 76, 036704, 2007), which the paper's friction values were
calibrated on:

* shear modes relax with ``gamma_shear = 1 - 2/(6 nu_lu + 1)``, the bulk
  mode with ``gamma_bulk = 1 - 2/(9 nu_b,lu + 1)`` (``gamma_bulk = 0``, i.e.
  ``nu_b = agrid**2/(9 tau)``, when ``bulk_viscosity`` is not given, as in
  ESPResSo), the nine ghost modes are set to zero;
* body forces enter in mode space (Guo forcing), the equilibrium is built
  from ``j + F/2``;
* the fluid velocity is ``u = (sum_i n_i c_i + F/2) / rho``.

Lattice units: ``nu_lu = nu tau / agrid**2``, ``rho_lu = rho agrid**3``,
``u_lu = u tau / agrid``; nodes sit at ``(i + 1/2) agrid``. Boundaries use
half-way link bounce-back (the wall lies half-way between a fluid and a
solid node) with Ladd's moving-wall term.

The lattice itself is created when the fluid is attached to a system
(``system.lb = lbf``), because it needs the box.
"""

import warnings

import numpy as np

from . import _cellflow
from ._params import parse, vector3, real
from .shapes import Shape


class LBAccuracyWarning(UserWarning):
    """LB parameters inside the accepted range but near where the scheme stops
    being accurate (a lattice viscosity below 1e-3, a body force that passes
    the Mach guard within 100 steps)."""


class LBFluid:
    """A D3Q19 LB fluid (all parameters in the user's units, e.g. :mod:`cellflow.units`).

    Parameters
    ----------
    agrid : float
        Lattice spacing (length). The box must be a multiple of it.
    tau : float
        LB time step; a multiple of the system's ``time_step``.
    density : float
        Mass density.
    kinematic_viscosity : float
        Kinematic viscosity (length**2/time); dynamic viscosity is ``density * kinematic_viscosity``.
    ext_force_density : 3 floats, optional
        Uniform body force per volume (force/length**3).
    bulk_viscosity : float, optional
        Kinematic bulk viscosity; default: ESPResSo's (``gamma_bulk = 0``).
    max_lattice_velocity : float, optional
        A run stops with :class:`cellflow.SimulationError` once a node moves
        faster than this, in lattice units (default 0.3; the speed of sound is 0.577).
    node_grid : 3 ints, optional
        Under ``mpiexec``: ranks along x, y, z (their product the number of
        ranks; 0 on an axis: chosen). Default: as even as possible (see
        :mod:`cellflow.mpi`). The results do not depend on it.
    """

    def __init__(self, **kwargs):
        p = parse("LBFluid", kwargs, required=("agrid", "tau", "density", "kinematic_viscosity"),
                  optional={"ext_force_density": (0., 0., 0.), "bulk_viscosity": None,
                            "max_lattice_velocity": 0.3, "node_grid": (0, 0, 0)})
        bulk = -1.0 if p["bulk_viscosity"] is None else real(
            "LBFluid", "bulk_viscosity", p["bulk_viscosity"])
        if p["bulk_viscosity"] is not None and bulk <= 0:
            raise ValueError(f"LBFluid: 'bulk_viscosity' must be > 0 (got {bulk})")
        self._params = _cellflow.LBParameters(
            agrid=real("LBFluid", "agrid", p["agrid"]),
            tau=real("LBFluid", "tau", p["tau"]),
            density=real("LBFluid", "density", p["density"]),
            kinematic_viscosity=real("LBFluid", "kinematic_viscosity", p["kinematic_viscosity"]),
            bulk_viscosity=bulk,
            ext_force_density=vector3("LBFluid", "ext_force_density", p["ext_force_density"]),
            max_lattice_velocity=real("LBFluid", "max_lattice_velocity",
                                      p["max_lattice_velocity"]))
        grid = np.asarray(p["node_grid"])
        if grid.shape != (3,) or not np.issubdtype(grid.dtype, np.integer) or (grid < 0).any():
            raise ValueError(
                f"LBFluid: 'node_grid' must be 3 integers >= 0 (got {p['node_grid']!r})")
        self._node_grid = [int(g) for g in grid]
        self._core = None
        self._boundaries = []
        self._warn_if_inaccurate()

    def _warn_if_inaccurate(self):
        # inside the accepted range (1e-4 <= nu_lu <= 5) but where the scheme
        # is close to its limits: say so once, with the numbers
        nu_lu = self.kinematic_viscosity * self.tau / self.agrid ** 2
        if nu_lu < 1e-3:
            warnings.warn(LBAccuracyWarning(
                f"LBFluid: kinematic_viscosity*tau/agrid^2 = {nu_lu:.2g} < 1e-3: the relaxation "
                f"time 3 nu_lu + 1/2 = {3 * nu_lu + 0.5:.4f} is within 0.003 of the stability "
                f"limit 1/2, where the scheme amplifies under-resolved gradients; a larger tau "
                f"or a smaller agrid keeps it accurate"), stacklevel=3)
        # a uniform force alone accelerates a periodic fluid by f tau / rho per step
        f = np.linalg.norm(np.asarray(self._params.ext_force_density))
        if f > 0:
            steps = (self._params.max_lattice_velocity * self.agrid / self.tau) * self.density / \
                (f * self.tau)
            if steps < 100:
                warnings.warn(LBAccuracyWarning(
                    f"LBFluid: ext_force_density {f:.3g} accelerates the fluid by "
                    f"{f * self.tau / self.density:.3g} per step: without walls it passes the "
                    f"Mach guard (max_lattice_velocity {self._params.max_lattice_velocity} "
                    f"lattice units) after {steps:.0f} steps"), stacklevel=3)

    # -- parameters ---------------------------------------------------------
    agrid = property(lambda self: self._params.agrid, doc="lattice spacing")
    tau = property(lambda self: self._params.tau, doc="LB time step")
    density = property(lambda self: self._params.density, doc="reference mass density")
    kinematic_viscosity = property(lambda self: self._params.kinematic_viscosity,
                                   doc="kinematic viscosity (length**2/time)")
    dynamic_viscosity = property(lambda self: self._params.density * self._params.kinematic_viscosity,
                                 doc="dynamic viscosity, ``density * kinematic_viscosity``")
    gamma_shear = property(lambda self: self._params.gamma_shear,
                           doc="shear relaxation factor 1 - 2/(6 nu_lu + 1)")
    gamma_bulk = property(lambda self: self._params.gamma_bulk, doc="bulk relaxation factor")

    @property
    def ext_force_density(self):
        """Uniform body force per volume (3,); it can be changed at any time."""
        if self._core is None:
            return np.array(self._params.ext_force_density)
        return np.array(self._core.ext_force_density())

    @ext_force_density.setter
    def ext_force_density(self, value):
        f = vector3("LBFluid", "ext_force_density", value)
        if self._core is None:
            p = self._params
            self._params = _cellflow.LBParameters(p.agrid, p.tau, p.density, p.kinematic_viscosity,
                                                  p.bulk_viscosity, f, p.max_lattice_velocity)
        else:
            self._core.set_ext_force_density(f)

    # -- lattice ------------------------------------------------------------
    def _attach(self, box_l):
        core = _cellflow.LBFluid(self._params, np.asarray(box_l, dtype=float), self._node_grid)
        for b in self._boundaries:
            b._register(core)
        return core

    def _require_core(self):
        if self._core is None:
            raise RuntimeError("LBFluid: attach the fluid to a system first (system.lb = lbf)")
        return self._core

    @property
    def shape(self):
        """Number of nodes along x, y, z."""
        return tuple(int(n) for n in self._require_core().shape)

    def __getitem__(self, key):
        return LBSlice(self, key)

    # -- boundaries -----------------------------------------------------------
    def add_boundary(self, shape, velocity=(0., 0., 0.)):
        """Make the nodes inside ``shape`` solid, moving with ``velocity``; returns an
        :class:`LBBoundary` whose ``get_force()`` is the force the fluid exerts on it."""
        return self.add(LBBoundary(shape=shape, velocity=velocity))

    def add(self, boundary):
        """Add an :class:`LBBoundary` (one that is not part of a fluid yet) and return it."""
        if not isinstance(boundary, LBBoundary):
            raise ValueError(f"LBFluid.add: expected an LBBoundary (got {boundary!r})")
        if boundary._fluid is not None:
            raise ValueError("LBFluid.add: this LBBoundary belongs to a fluid already")
        if self._core is not None:
            boundary._register(self._core)
        self._boundaries.append(boundary)
        return boundary

    def clear_boundaries(self):
        """Remove all boundaries: every node is fluid again."""
        for b in self._boundaries:
            b._fluid = None
        self._boundaries = []
        if self._core is not None:
            self._core.clear_boundaries()

    @property
    def boundaries(self):
        """The boundaries (a tuple of :class:`LBBoundary`), in the order they were added."""
        return tuple(self._boundaries)

    # -- whole-fluid quantities --------------------------------------------
    def total_mass(self):
        """Mass of all fluid nodes."""
        return self._require_core().total_mass()

    def total_momentum(self):
        """Momentum of all fluid nodes, with the half-step force correction."""
        return np.array(self._require_core().total_momentum())

    def get_interpolated_velocity(self, pos, half_force=False):
        """Fluid velocity at ``pos`` (a 3-vector or an (n, 3) array), trilinearly
        interpolated from the 8 nodes around it as the coupling does: j/rho of
        the current populations, boundary nodes left out. ``half_force=True``
        adds half the uniform ``ext_force_density`` over rho (the "consistent"
        scheme's time level, without the particles' own reaction)."""
        pos = np.asarray(pos, dtype=float)
        if pos.shape != (3,) and (pos.ndim != 2 or pos.shape[1] != 3):
            raise ValueError(f"LBFluid.get_interpolated_velocity: 'pos' must be a 3-vector or "
                             f"an (n, 3) array (got shape {pos.shape})")
        u = self._require_core().interpolated_velocities(pos.reshape(-1, 3), bool(half_force))
        return u[0] if pos.shape == (3,) else u

    def write_vtk(self, path):
        """Write velocity, density and boundary flags as XML ImageData (.vti) for ParaView."""
        self._require_core().write_vtk(str(path))

    @property
    def steps(self):
        """LB steps done."""
        return self._require_core().steps


def _axis_indices(key, n, axis):
    """Node indices along one axis, and whether the axis is kept in the result."""
    if isinstance(key, slice):
        return list(range(*key.indices(n))), True
    if isinstance(key, (bool, np.bool_)) or not isinstance(key, (int, np.integer)):
        raise IndexError(f"LBFluid: node index along {axis} must be an integer or a slice "
                         f"(got {key!r})")
    i = int(key)
    if not -n <= i < n:
        raise IndexError(f"LBFluid: node index {i} along {axis} is out of range [0, {n})")
    return [i % n], False


class LBSlice:
    """One node or a block of nodes: ``lbf[i, j, k]``, ``lbf[:, :, 5]``, ...

    ``velocity``, ``density``, ``population`` and ``is_boundary`` are numpy
    arrays whose leading axes are the sliced ones (an integer index drops its
    axis, as in numpy). ``velocity`` and ``density`` can be assigned: the nodes
    are set to the equilibrium of the new value (the other one kept).
    """

    def __init__(self, fluid, key):
        core = fluid._require_core()
        if not isinstance(key, tuple) or len(key) != 3:
            raise IndexError("LBFluid: index with three node indices or slices, e.g. lbf[1, 2, 3] "
                             "or lbf[:, :, 5]")
        n = core.shape
        parts = [_axis_indices(k, int(n[a]), "xyz"[a]) for a, k in enumerate(key)]
        self._core = core
        self._idx = [p[0] for p in parts]
        self._kept = [p[1] for p in parts]
        if any(len(ix) == 0 for ix in self._idx):
            raise IndexError("LBFluid: the slice selects no node")

    def _shape(self, arr, components):
        shape = [len(ix) for ix, keep in zip(self._idx, self._kept) if keep]
        if components > 1:
            shape.append(components)
        out = arr.reshape(shape)
        return out if out.ndim else out[()]

    @property
    def velocity(self):
        """Fluid velocity of the nodes (..., 3): (sum_i n_i c_i + F/2) / rho, the
        wall velocity on boundary nodes. Assigning sets the nodes to the
        equilibrium of the new velocity at their current density."""
        return self._shape(self._core.velocity(*self._idx), 3)

    @velocity.setter
    def velocity(self, value):
        count = np.prod([len(ix) for ix in self._idx])
        u = np.broadcast_to(np.asarray(value, dtype=float),
                            self._shape(np.zeros((count, 3)), 3).shape).reshape(-1, 3)
        rho = self._core.density(*self._idx).reshape(-1, 1)
        self._core.set_density_velocity(*self._idx, np.hstack([rho, u]))

    @property
    def density(self):
        """Mass density of the nodes. Assigning sets the nodes to the
        equilibrium of the new density at their current velocity."""
        return self._shape(self._core.density(*self._idx), 1)

    @density.setter
    def density(self, value):
        count = np.prod([len(ix) for ix in self._idx])
        rho = np.broadcast_to(np.asarray(value, dtype=float),
                              self._shape(np.zeros(count), 1).shape).reshape(-1, 1)
        u = self._core.velocity(*self._idx).reshape(-1, 3)
        self._core.set_density_velocity(*self._idx, np.hstack([rho, u]))

    @property
    def population(self):
        """The 19 pre-collision populations of the nodes (..., 19) in density
        units (they sum to the density), in ESPResSo's order of the
        velocities. Assigning sets them as given."""
        return self._shape(self._core.population(*self._idx), 19)

    @population.setter
    def population(self, value):
        count = np.prod([len(ix) for ix in self._idx])
        pop = np.broadcast_to(np.asarray(value, dtype=float),
                              self._shape(np.zeros((count, 19)), 19).shape)
        self._core.set_population(*self._idx, pop.reshape(-1, 19))

    @property
    def is_boundary(self):
        """True for solid (boundary) nodes."""
        return self._shape(self._core.is_boundary(*self._idx), 1).astype(bool)


class LBBoundary:
    """A solid region of the fluid (``shape``), moving with ``velocity``.

    The velocity enters through Ladd's moving-wall bounce-back: the wall
    itself does not move (a translating plate in its own plane, a rotating
    cylinder about its axis, ...). ``get_force()`` is the force the fluid
    exerted on the boundary during the last LB step (momentum exchange).
    """

    def __init__(self, **kwargs):
        p = parse("LBBoundary", kwargs, required=("shape",), optional={"velocity": (0., 0., 0.)})
        if not isinstance(p["shape"], Shape):
            raise ValueError(f"LBBoundary: 'shape' must be a cellflow shape (got {p['shape']!r})")
        self.shape = p["shape"]
        self._velocity = vector3("LBBoundary", "velocity", p["velocity"])
        self._fluid = None
        self._index = None

    @property
    def velocity(self):
        """Wall velocity (fixed once the boundary is part of a fluid)."""
        return self._velocity.copy()

    @velocity.setter
    def velocity(self, value):
        if self._fluid is not None:
            raise ValueError("LBBoundary: the velocity of a boundary in use cannot change; "
                             "clear the boundaries and add them again")
        self._velocity = vector3("LBBoundary", "velocity", value)

    def _register(self, core):
        self._index = core.add_boundary(self.shape._core, self._velocity)
        self._fluid = core

    def get_force(self):
        """Force (3,) the fluid exerted on the boundary during the last LB step."""
        if self._fluid is None:
            raise RuntimeError("LBBoundary: not part of a fluid attached to a system")
        return np.array(self._fluid.boundary_force(self._index))
