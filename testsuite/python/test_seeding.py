"""Seeding cells at a hematocrit: placement inside the region, no overlaps
(periodic images included), the volume fraction reported, determinism, and
a clear refusal when random placement jams."""

import numpy as np
import pytest

import cellflow
from cellflow.oif import OifCellType, meshes, seed_cells
from cellflow.analysis import winding_numbers
from cellflow.stability import smallest_angle

RADIUS, LENGTH = 6.0, 40.0


def tube_system():
    side = 2 * RADIUS + 2.0
    system = cellflow.System(box_l=[LENGTH, side, side], time_step=0.1)
    rbc = OifCellType(system=system, mesh=meshes.red_blood_cell(141, 7.82), ks=0.006,
                      kb=0.008, kal=0.001, kag=0.5, kv=0.9)
    tube = cellflow.shapes.Cylinder(center=[LENGTH / 2, side / 2, side / 2], axis=[1, 0, 0],
                                    radius=RADIUS, direction=-1)
    return system, rbc, tube


def test_cells_fill_the_tube_without_overlap():
    system, rbc, tube = tube_system()
    cells = seed_cells(system, rbc, region=tube, hematocrit=0.1, seed=3)
    # the region's volume on the 0.5 um grid against pi R^2 L: the grid
    # resolves the circle to about h/R (8%) in area per cell row, averaging
    # out to well under 2%
    assert cells.region_volume == pytest.approx(np.pi * RADIUS ** 2 * LENGTH, rel=0.02)
    volume = sum(c.volume() for c in cells)
    assert cells.hematocrit == pytest.approx(volume / cells.region_volume, rel=1e-3)
    assert abs(cells.hematocrit - 0.1) < 0.5 * rbc.volume / cells.region_volume  # nearest count
    box = np.asarray(system.box_l)
    triangles = np.asarray(rbc.mesh_triangles)
    straddles = 0
    for i, a in enumerate(cells):
        pa = a.nodes.pos
        # every node inside the tube, at least the gap (0.5 um) from its wall
        r = np.hypot(pa[:, 1] - box[1] / 2, pa[:, 2] - box[2] / 2)
        assert r.max() < RADIUS - 0.45  # the gap less the grid's interpolation error
        folded = np.floor(pa[:, 0] / box[0])
        straddles += len(set(folded)) > 1
        for b in cells[i + 1:]:
            pb = b.nodes.pos
            shift = -box * np.round((pb.mean(0) - pa.mean(0)) / box)
            pb = pb + shift
            d = np.linalg.norm(pa[:, None] - pb[None], axis=2).min()
            assert d >= 0.5 - 1e-9
            assert not (winding_numbers(pa, pb, triangles) > 0.5).any()
    assert len(cells) >= 5
    assert straddles >= 1  # the periodic edge is crossed by some cell (seed 3)


def test_seeding_is_deterministic_for_a_seed():
    runs = []
    for seed in (7, 7, 8):
        system, rbc, tube = tube_system()
        runs.append(np.concatenate([c.nodes.pos for c in
                                    seed_cells(system, rbc, region=tube, hematocrit=0.08,
                                               seed=seed)]))
    assert np.array_equal(runs[0], runs[1])
    assert not np.array_equal(runs[0], runs[2])


def test_jammed_placement_is_refused_with_the_reached_hematocrit():
    # Random sequential addition of RBCs jams near 0.14 in 10 and 20 um tubes
    # (doc/oif.md); here (12 um, 3000 attempts) it stops at 0.099 (5 of the
    # 23 cells that 0.45 takes).
    system, rbc, tube = tube_system()
    with pytest.raises(ValueError, match=r"'hematocrit' 0.45 not reached: random placement "
                                         r"jammed at 0\.\d+ \(\d+ of 23 cells"):
        seed_cells(system, rbc, region=tube, hematocrit=0.45, seed=1, max_attempts=3000)
    assert len(system.cells) == 0  # nothing was added
    fewer = seed_cells(system, rbc, region=tube, hematocrit=0.45, seed=1, max_attempts=3000,
                       allow_fewer=True)
    assert 0.05 < fewer.hematocrit < 0.45 and len(system.cells) == len(fewer)


def test_bad_input_is_named():
    system, rbc, tube = tube_system()
    with pytest.raises(ValueError, match="'hematocrit' must be in"):
        seed_cells(system, rbc, region=tube, hematocrit=1.2)
    with pytest.raises(ValueError, match="'region' must be a cellflow shape"):
        seed_cells(system, rbc, region="tube", hematocrit=0.1)
    solid = cellflow.shapes.Sphere(center=[1, 1, 1], radius=100.0)  # everything solid
    with pytest.raises(ValueError, match="no volume"):
        seed_cells(system, rbc, region=solid, hematocrit=0.1)
    with pytest.raises(ValueError, match="'initial_scale' must be in"):
        seed_cells(system, rbc, region=tube, hematocrit=0.1, initial_scale=0.5)
    with pytest.raises(ValueError, match="'initial_scale' must be in"):
        seed_cells(system, rbc, region=tube, hematocrit=0.1, grow=True, initial_scale=1.5)
    with pytest.raises(ValueError, match="growth_stages"):
        seed_cells(system, rbc, region=tube, hematocrit=0.1, grow=True, growth_stages=0)
    assert len(system.cells) == 0


@pytest.mark.long_run
def test_growth_reaches_the_hematocrit_of_blood():
    # 0.45, where random addition jams at 0.10 (above): 23 cells placed at
    # scale 0.48 and inflated in 40 stages (14 s on two threads). Measured:
    # volumes 0.983-0.998 V0, surfaces 0.963-1.016 S0, nodes up to 5.78 um
    # from the axis of the 6 um tube; the smallest triangle angle is 0.61
    # degrees (44 relaxed): pressed membranes lose edges (doc/oif.md).
    system, rbc, tube = tube_system()
    cells = seed_cells(system, rbc, region=tube, hematocrit=0.45, seed=1, grow=True)
    assert len(cells) == 23 and cells.hematocrit == pytest.approx(0.45, abs=0.01)
    assert cells.initial_scale == pytest.approx((0.05 / 0.45) ** (1 / 3))
    box = np.asarray(system.box_l)
    triangles = np.asarray(rbc.mesh_triangles)
    assert cells.smallest_angle == min(smallest_angle(c.nodes.pos, triangles) for c in cells)
    for i, a in enumerate(cells):
        pa = a.nodes.pos
        # inside the tube (the wall's repulsion reaches 0.5 um in)
        assert np.hypot(pa[:, 1] - box[1] / 2, pa[:, 2] - box[2] / 2).max() < RADIUS
        # the cells start within 3% of their volume, so that the suspension
        # has the hematocrit asked for to 3%
        assert abs(a.volume() / rbc.volume - 1) < 0.03
        for b in cells[i + 1:]:
            pb = b.nodes.pos
            pb = pb - box * np.round((pb.mean(0) - pa.mean(0)) / box)
            assert not (winding_numbers(pa, pb, triangles) > 0.5).any()
            assert not (winding_numbers(pb, pa, triangles) > 0.5).any()


def test_growth_scales_each_cell_with_its_reference_shape():
    # Six 141-node RBCs at Ht 0.02 in a 28 um tube (hardly touching), grown
    # from half size. Each cell is scaled with its reference, so its mesh
    # keeps its shape: smallest triangle angle 39.6 degrees (46.7 relaxed).
    # Switching the reference alone (the first design) inflated the
    # membranes unevenly and left 0.35 degrees; 30 separates the two.
    side, radius = 30.0, 14.0
    system = cellflow.System(box_l=[LENGTH, side, side], time_step=0.1)
    rbc = OifCellType(system=system, mesh=meshes.red_blood_cell(141, 7.82), ks=0.006,
                      kb=0.008, kal=0.001, kag=0.5, kv=0.9)
    tube = cellflow.shapes.Cylinder(center=[LENGTH / 2, side / 2, side / 2], axis=[1, 0, 0],
                                    radius=radius, direction=-1)
    cells = seed_cells(system, rbc, region=tube, hematocrit=0.02, seed=2, grow=True,
                       initial_scale=0.5)
    assert len(cells) == 6 and cells.initial_scale == 0.5
    assert cells.smallest_angle > 30.0
    for cell in cells:
        assert abs(cell.volume() / rbc.volume - 1) < 0.01
