"""Thermostats: ``system.thermostat.set_langevin(kT=, gamma=, seed=)``."""

from ._params import parse, real, integer


class Thermostat:
    """Langevin thermostat for runs without a fluid (ESPResSo's ``set_langevin``).

    Each particle feels F = -gamma v + sqrt(2 gamma kT / dt) xi (xi standard
    normal), with v at the half step as in ESPResSo. ``kT = 0`` gives pure
    damping. ``gamma`` has units of friction (mass/time); the explicit step
    needs gamma dt / m < 2, checked when the run starts. The noise is a hash of
    (seed, step, particle, component): runs are reproducible.
    """

    def __init__(self, system):
        self._system = system
        self._langevin = None

    def set_langevin(self, **kwargs):
        p = parse("Thermostat.set_langevin", kwargs, required=("kT", "gamma"),
                  optional={"seed": 0})
        kT = real("Thermostat.set_langevin", "kT", p["kT"])
        gamma = real("Thermostat.set_langevin", "gamma", p["gamma"])
        seed = integer("Thermostat.set_langevin", "seed", p["seed"], minimum=0)
        self._system._core.set_langevin(kT, gamma, seed)
        self._langevin = {"kT": kT, "gamma": gamma, "seed": seed}

    @property
    def langevin(self):
        """The Langevin parameters as a dict, or None."""
        return None if self._langevin is None else dict(self._langevin)

    def turn_off(self):
        self._system._core.clear_langevin()
        self._langevin = None
