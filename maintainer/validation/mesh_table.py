"""Table of CellFlow's generated meshes: the paper's reference sphere, the six
ellipsoids of its Table 2 and the Evans-Fung red blood cell.

    ./build/cellflow maintainer/validation/mesh_table.py

Prints n, triangles, surface S and volume V against the exact smooth shape,
and the mesh quality (edge-length spread, smallest angle). Paste into notes.
"""

import math

from cellflow.oif import meshes
from scipy.integrate import quad


def evans_fung(diameter=7.82):
    """Surface and volume of the Evans-Fung shape (numerical quadrature)."""
    r0 = diameter / 2
    c0, c2, c4 = (c * r0 / 3.91 for c in (0.81, 7.83, -4.39))

    def half(x):
        return 0.5 * math.sqrt(1 - x * x) * (c0 + c2 * x * x + c4 * x ** 4)

    def dhalf(x, h=1e-7):
        return (half(min(x + h, 1)) - half(x - h)) / (min(x + h, 1) - (x - h))

    volume = 2 * quad(lambda x: 2 * math.pi * x * r0 * r0 * half(x), 0, 1)[0]
    # surface of revolution z(r): 2 pi r sqrt(1 + z'^2) dr (z' singular at the rim:
    # integrate in the arc parameter x = sin(t))
    surface = 2 * quad(lambda t: 2 * math.pi * r0 * math.sin(t) * math.sqrt(
        (r0 * math.cos(t)) ** 2 + (dhalf(math.sin(t)) * math.cos(t)) ** 2), 0, math.pi / 2,
        limit=200)[0]
    return surface, volume


def main():
    rows = [("sphere r=4", meshes.sphere(393, 4.0), 4 * math.pi * 16, 4 / 3 * math.pi * 64)]
    for kind, n, a, b in (("oblate", 594, 3, 1.5), ("oblate", 130, 4, 1), ("oblate", 1026, 6, 1.5),
                          ("prolate", 130, 5, 8.75), ("prolate", 622, 3, 4.5),
                          ("prolate", 986, 6, 10.5)):
        rows.append((f"{kind} a={a} b={b}", meshes.spheroid(a, b, n_nodes=n),
                     meshes.spheroid_surface(a, b), 4 / 3 * math.pi * a * a * b))
    s_rbc, v_rbc = evans_fung()
    for n in (374, 393):
        rows.append((f"RBC D=7.82", meshes.red_blood_cell(n), s_rbc, v_rbc))
    print("| mesh | n | triangles | S | S exact | V | V exact | edge CV | min angle |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, (nodes, triangles), s_exact, v_exact in rows:
        p = meshes.mesh_properties(nodes, triangles)
        print(f"| {name} | {p['n_nodes']} | {p['n_triangles']} | {p['surface']:.2f} | "
              f"{s_exact:.2f} | {p['volume']:.2f} | {v_exact:.2f} | {p['edge_length_cv']:.3f} | "
              f"{p['min_angle_deg']:.1f} |")


if __name__ == "__main__":
    main()
