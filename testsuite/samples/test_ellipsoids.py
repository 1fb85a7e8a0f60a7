"""The ellipsoid sample, shortened to one ellipsoid of Table 2 in axial flow."""

from sample_loader import load


def test_formula_14_gives_the_prolate_the_error_of_the_sphere(tmp_path):
    # Table 2 row 5 (prolate, 622 nodes, a = 3, b = 4.5) with xi from formula
    # (14) against the reference sphere at xi_ref = 1.82, both in the same
    # periodic 40 um box: formula (14) transfers xi if both miss their
    # targets by about the same. Measured: sphere +10.70%, prolate +7.03%
    # (difference -3.7%; the paper's Table 3 has up to 4%). Bound 6%.
    sample = load("ellipsoids")
    assert abs(sample.meshes.spheroid_surface(3.0, 4.5) - 152.26) < 0.005  # Table 2's S
    ref, results = sample.main(["--only", "5", "--flows", "axial", "--out", str(tmp_path)])
    (row, flow, r), = results
    assert r.converged and ref.converged
    assert abs(r.relative_error - ref.relative_error) < 0.06
    assert (tmp_path / "table3.md").exists()
