"""The simulation system: box, time step, fluid and integrator."""

import sys
import time

import numpy as np

from . import _cellflow, mpi, stability
from ._params import parse, vector3, real, integer
from .lb import LBFluid
from .particles import ParticleList
from .thermostat import Thermostat
from .interactions import NonBondedInteractions, Constraints


class System:
    """A periodic simulation box.

    Parameters
    ----------
    box_l : 3 floats
        Box lengths (length units).
    time_step : float
        Integrator time step; an LB fluid steps every ``tau / time_step`` steps.
    """

    def __init__(self, **kwargs):
        p = parse("System", kwargs, required=("box_l", "time_step"))
        self._core = _cellflow.System(vector3("System", "box_l", p["box_l"]),
                                      real("System", "time_step", p["time_step"]))
        self._lb = None
        self.integrator = Integrator(self)
        self.part = ParticleList(self)
        self.thermostat = Thermostat(self)
        self._thermostat = self.thermostat  # kept when a layer replaces the attribute
        self.non_bonded_inter = NonBondedInteractions(self)
        self.constraints = Constraints(self)
        self.cell_system = CellSystem(self)
        self.cells = []  # the OifCell objects, indexed by cell id
        self._outputs = []  # trajectory writers, see cellflow.io
        self.stability_check_interval = 50_000
        #: False skips the checks of cellflow.stability (for studies beyond
        #: them; the core's per-particle check stays).
        self.stability_check = True
        self._stability = (None, None)  # (settings checked, step of the check)

    @property
    def stability_check_interval(self):
        """Steps between two checks of the explicit step's stability (see
        :mod:`cellflow.stability`); a run also checks when it starts after
        the set-up changed (particles added, positions, masses, types,
        frictions, cells, interactions, thermostat, time step; not
        velocities or external forces) since the last check."""
        return self._stability_check_interval

    @stability_check_interval.setter
    def stability_check_interval(self, value):
        self._stability_check_interval = integer("System", "stability_check_interval", value,
                                                 minimum=1)

    def _check_stability(self):
        core = self._core
        if core.n_particles == 0 or not self.stability_check:
            self._stability = (None, None)   # check again when it is back on
            return
        fluid = self._lb
        # the core counts the changes of the set-up (positions, masses, types,
        # cells, frictions, ...: System::set_up_version): no copy of the
        # particles' arrays here, which took longer than a step of 400 RBCs
        settings = (self.time_step, repr(self._thermostat.lb), repr(self._thermostat.langevin),
                    len(self.cells), core.set_up_version,
                    None if fluid is None else (id(fluid), fluid.agrid, fluid.density))
        checked, step = self._stability
        if settings == checked and core.steps - step < self._stability_check_interval:
            return
        stability.check(self)
        self._stability = (settings, core.steps)

    @property
    def box_l(self):
        """Box lengths (3,), fixed when the system is made."""
        return np.array(self._core.box_l)

    @property
    def time_step(self):
        """Integrator time step. It may change between runs; with a fluid, the
        fluid's ``tau`` must stay a multiple of it (otherwise ``ValueError``,
        and the old step is kept)."""
        return self._core.time_step

    @time_step.setter
    def time_step(self, value):
        self._core.time_step = real("System", "time_step", value)

    @property
    def time(self):
        """Simulated time."""
        return self._core.time

    def analysis_energy(self):
        """Energies: ``bonded`` (membrane), ``nonbonded`` (soft-sphere and
        membrane-contact repulsion), ``kinetic``. Collective under MPI: every
        rank calls it (the ranks share the membrane contacts)."""
        core = self._core
        parts = self.part.all()
        kinetic = 0.5 * float(np.sum(parts.mass[:, None] * parts.v ** 2)) if len(parts) else 0.0
        return {"bonded": core.bonded_energy(),
                "nonbonded": core.nonbonded_energy() + core.membrane_contact_energy(),
                "kinetic": kinetic}

    @property
    def lb(self):
        """The LB fluid (an :class:`cellflow.lb.LBFluid`), or None."""
        return self._lb

    @lb.setter
    def lb(self, fluid):
        if fluid is None:
            self._core.lb = None
            if self._lb is not None:
                self._lb._core = None
            self._lb = None
            return
        if not isinstance(fluid, LBFluid):
            raise ValueError(f"System: 'lb' must be a cellflow.lb.LBFluid (got {fluid!r})")
        if fluid._core is not None:
            raise ValueError("System: this LBFluid is attached to a system already")
        core = fluid._attach(self._core.box_l)
        self._core.lb = core  # validates tau against time_step
        if self._lb is not None:
            self._lb._core = None
        fluid._core = core
        self._lb = fluid


class CellSystem:
    """How short-range pairs are found (``system.cell_system``, as in ESPResSo).

    Pairs of particles closer than the largest soft-sphere range plus
    ``skin`` are kept in a Verlet list, rebuilt when a particle has moved more
    than ``skin / 2`` since. The membrane contact keeps the pieces of two
    cells (node and triangle, edge and edge) closer than its range plus
    ``skin`` (by default a quarter of its range), and searches again when the
    pieces of two cells may have moved by more than ``skin`` relative to each
    other: cells that flow along together keep their candidates. The forces
    do not depend on the skin; a larger skin means fewer searches and longer
    lists.
    """

    def __init__(self, system):
        self._system = system

    @property
    def skin(self):
        """Verlet skin (length units); by default a quarter of the largest pair range."""
        return self._system._core.skin()

    @skin.setter
    def skin(self, value):
        value = real("cell_system", "skin", value)
        if value < 0:
            raise ValueError(f"cell_system: 'skin' must be >= 0 (got {value})")
        self._system._core.set_skin(value)

    @property
    def pair_list_builds(self):
        """How often the Verlet list has been built so far."""
        return self._system._core.pair_list_builds()

    @property
    def contact_searches(self):
        """How often the membrane contact has searched its candidates so far."""
        return self._system._core.contact_searches()

    @property
    def local_particles(self):
        """How many particles this rank worked on in the last run: on several
        ranks its own (the cells whose centroid its block holds, the free
        particles in it) and ghost copies of the others' that come within
        reach of them or of its lattice nodes; on one rank all of them."""
        return self._system._core.held_particles()

    @property
    def distributions(self):
        """How often the particles have been distributed over the ranks (at
        the start of a run after a change, and when one has moved by more
        than half a lattice spacing since the last time); 0 on one rank."""
        return self._system._core.distributions()


class Integrator:
    """Time integration; ``run(steps)`` advances the whole system."""

    def __init__(self, system):
        self._system = system

    def run(self, steps, progress=False, chunk=None):
        """Advance by ``steps`` time steps (the loop runs in C++).
        ``run(0)`` only recomputes the forces (``system.part.all().f``).

        With ``progress=True`` a line with the step count and the speed is
        printed to stderr about every two seconds. Long runs are done in
        chunks so that Ctrl-C stops them between two chunks.
        """
        steps = integer("Integrator.run", "steps", steps, minimum=0)
        core = self._system._core
        if chunk is None:
            chunk = 1000
        chunk = integer("Integrator.run", "chunk", chunk, minimum=1)
        start = time.perf_counter()
        last = start
        done = 0
        if steps == 0:
            core.integrate(0)  # brings the forces up to date
        outputs = self._system._outputs
        while done < steps:
            self._system._check_stability()
            n = min(chunk, steps - done)
            for out in outputs:  # stop at the next output step
                n = min(n, out.every - core.steps % out.every)
            core.integrate(n)
            done += n
            for out in outputs:
                if core.steps % out.every == 0:
                    out._write()
            now = time.perf_counter()
            if progress and mpi.is_root and (now - last > 2.0 or done == steps):
                rate = done / (now - start)
                eta = (steps - done) / rate if rate > 0 else float("inf")
                print(f"  step {done}/{steps}  {rate:.0f} steps/s  eta {eta:.0f} s",
                      file=sys.stderr, flush=True)
                last = now
