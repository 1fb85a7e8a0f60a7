"""The viscosity sample (Table 4)."""

from sample_loader import load


def test_table4_frictions_give_the_same_relative_drag(tmp_path):
    # Stokes drag is linear in eta and the coupling force in xi, so with xi
    # proportional to eta (Table 4: xi/eta = 1.1837, 1.1846, 1.1800 um) the
    # terminal velocity misses its target by the same relative error in every
    # row, up to the 0.4% spread of xi/eta times the sensitivity ~0.35 and the
    # lattice's dependence on nu (measured: +11.88, +11.92, +12.05%). Bound 1%.
    sample = load("viscosity")
    rows = sample.main(["--out", str(tmp_path)])
    errors = [err for _, _, err, _ in rows]
    assert max(errors) - min(errors) < 0.01
    assert all(0.05 < e < 0.2 for e in errors)
