"""Boundary shapes (signed distance > 0 outside, where the fluid is).

``direction=-1`` inverts a shape: ``Cylinder(..., direction=-1)`` is a tube
(everything outside the radius is solid). :class:`Union` joins shapes;
:class:`Inverted` takes the complement of any shape.
"""

import numpy as np

from . import _cellflow
from ._params import parse, vector3, real, integer


class Shape:
    """Base class; ``distance(pos)`` and ``is_inside(pos)`` accept one position."""

    _core = None

    def distance(self, pos):
        """Signed distance from ``pos`` (3 floats) to the surface: > 0 outside,
        where the fluid is; <= 0 inside the solid."""
        return self._core.distance(vector3(type(self).__name__, "pos", pos))

    def is_inside(self, pos):
        """Whether ``pos`` is in the solid (``distance(pos) <= 0``)."""
        return self._core.is_inside(vector3(type(self).__name__, "pos", pos))

    def __repr__(self):
        args = ", ".join(f"{k}={v!r}" for k, v in self._params.items())
        return f"{type(self).__name__}({args})"


def _direction(obj, value):
    value = integer(obj, "direction", value)
    if value not in (1, -1):
        raise ValueError(f"{obj}: 'direction' must be +1 or -1 (got {value})")
    return value


class Wall(Shape):
    """Half-space ``normal . x < dist`` is solid (ESPResSo's Wall).

    Parameters: ``normal`` (3-vector, normalised internally), ``dist`` (length).
    """

    def __init__(self, **kwargs):
        p = parse("Wall", kwargs, required=("normal", "dist"))
        self._params = {"normal": vector3("Wall", "normal", p["normal"]),
                        "dist": real("Wall", "dist", p["dist"])}
        self._core = _cellflow.Wall(self._params["normal"], self._params["dist"])


class Sphere(Shape):
    """Sphere of ``radius`` around ``center``; ``direction=-1`` makes the outside solid."""

    def __init__(self, **kwargs):
        p = parse("Sphere", kwargs, required=("center", "radius"), optional={"direction": 1})
        self._params = {"center": vector3("Sphere", "center", p["center"]),
                        "radius": real("Sphere", "radius", p["radius"]),
                        "direction": _direction("Sphere", p["direction"])}
        self._core = _cellflow.Sphere(*self._params.values())


class Cylinder(Shape):
    """Circular cylinder; ``length`` is the full length (default: infinite).

    ``direction=-1`` gives a tube: the fluid is inside the radius.
    """

    def __init__(self, **kwargs):
        p = parse("Cylinder", kwargs, required=("center", "axis", "radius"),
                  optional={"length": np.inf, "direction": 1})
        self._params = {"center": vector3("Cylinder", "center", p["center"]),
                        "axis": vector3("Cylinder", "axis", p["axis"]),
                        "radius": real("Cylinder", "radius", p["radius"]),
                        "length": real("Cylinder", "length", p["length"], allow_inf=True),
                        "direction": _direction("Cylinder", p["direction"])}
        self._core = _cellflow.Cylinder(*self._params.values())


class Rhomboid(Shape):
    """Parallelepiped with edges ``a``, ``b``, ``c`` from ``corner`` (a box if orthogonal)."""

    def __init__(self, **kwargs):
        p = parse("Rhomboid", kwargs, required=("corner", "a", "b", "c"),
                  optional={"direction": 1})
        self._params = {k: vector3("Rhomboid", k, p[k]) for k in ("corner", "a", "b", "c")}
        self._params["direction"] = _direction("Rhomboid", p["direction"])
        self._core = _cellflow.Rhomboid(*self._params.values())


class Union(Shape):
    """Solid wherever any of ``shapes`` is."""

    def __init__(self, **kwargs):
        p = parse("Union", kwargs, required=("shapes",))
        shapes = list(p["shapes"])
        if not shapes or not all(isinstance(s, Shape) for s in shapes):
            raise ValueError("Union: 'shapes' must be a non-empty list of cellflow shapes")
        self._params = {"shapes": shapes}
        self._core = _cellflow.Union([s._core for s in shapes])


class Inverted(Shape):
    """The complement of ``shape``."""

    def __init__(self, **kwargs):
        p = parse("Inverted", kwargs, required=("shape",))
        if not isinstance(p["shape"], Shape):
            raise ValueError(f"Inverted: 'shape' must be a cellflow shape (got {p['shape']!r})")
        self._params = {"shape": p["shape"]}
        self._core = _cellflow.Inverted(p["shape"]._core)
