"""SI <-> simulation units.

A :class:`Units` object fixes the simulation's unit of length, time and mass
(in metres, seconds and kilograms); every other unit follows from them. The
paper's natural system is ``PAPER = Units(length=1e-6, time=1e-6, mass=1e-15)``
(um, us, pg): then density 1025 kg/m^3 -> 1.025, dynamic viscosity
1.5375 mPa s -> 1.5375, force 1 nN -> 1, friction 1 nN s/m -> 1,
velocity 1 m/s -> 1, stiffness 1 mN/m -> 1, node mass 0.25 pg -> 0.25.

Example::

    from cellflow.units import PAPER as u
    rho = u.density(1025.0)             # kg/m^3 -> 1.025
    eta = u.dynamic_viscosity(1.5375e-3)  # Pa s -> 1.5375
    nu = eta / rho                      # 1.5 um^2/us
    F0 = u.force(0.4e-9)                # N -> 0.4
    u.to_si(0.00345, "velocity")        # -> 0.00345 m/s
"""

from ._params import ParameterError, real

# exponents (length, time, mass) of each named quantity
DIMENSIONS = {
    "length": (1, 0, 0),
    "area": (2, 0, 0),
    "volume": (3, 0, 0),
    "time": (0, 1, 0),
    "mass": (0, 0, 1),
    "velocity": (1, -1, 0),
    "acceleration": (1, -2, 0),
    "density": (-3, 0, 1),
    "dynamic_viscosity": (-1, -1, 1),
    "kinematic_viscosity": (2, -1, 0),
    "force": (1, -2, 1),
    "force_density": (-2, -2, 1),
    "friction": (0, -1, 1),
    "stiffness": (0, -2, 1),       # N/m, membrane stretching moduli ks, kal, kag
    "bending": (2, -2, 1),          # N m = J, bending modulus kb
    "energy": (2, -2, 1),
    "pressure": (-1, -2, 1),        # Pa, also kv in N/m^2
    "shear_rate": (0, -1, 0),
    "frequency": (0, -1, 0),
    "flow_rate": (3, -1, 0),
}


class Units:
    """A unit system given by its length, time and mass units in SI (m, s, kg)."""

    def __init__(self, length, time, mass):
        self.length_unit = real("Units", "length", length)
        self.time_unit = real("Units", "time", time)
        self.mass_unit = real("Units", "mass", mass)
        for name, value in (("length", length), ("time", time), ("mass", mass)):
            if not float(value) > 0:
                raise ParameterError(f"Units: '{name}' must be > 0 (got {value!r})")

    def scale(self, quantity):
        """SI value of one simulation unit of ``quantity`` (e.g. 'force' -> 1e-9 for PAPER)."""
        try:
            l, t, m = DIMENSIONS[quantity]
        except KeyError:
            raise ParameterError(f"Units: unknown quantity {quantity!r}; known: "
                                 f"{', '.join(sorted(DIMENSIONS))}") from None
        return self.length_unit ** l * self.time_unit ** t * self.mass_unit ** m

    def to_sim(self, value, quantity):
        """Convert an SI value of ``quantity`` into simulation units."""
        return value / self.scale(quantity)

    def to_si(self, value, quantity):
        """Convert a simulation value of ``quantity`` into SI."""
        return value * self.scale(quantity)

    def __getattr__(self, quantity):
        # u.density(1025.0) == u.to_sim(1025.0, "density")
        if quantity in DIMENSIONS:
            return lambda value: self.to_sim(value, quantity)
        raise AttributeError(quantity)

    def __repr__(self):
        return f"Units(length={self.length_unit!r}, time={self.time_unit!r}, mass={self.mass_unit!r})"


#: The paper's system: micrometre, microsecond, picogram (1e-15 kg).
PAPER = Units(length=1e-6, time=1e-6, mass=1e-15)
