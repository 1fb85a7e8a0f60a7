"""The tank-treading sample, shortened to one strain unit."""

from sample_loader import load


def test_cell_stretches_turns_and_its_membrane_slows_to_tank_treading(tmp_path):
    # At 200 1/s the cell starts as a disk in the shear plane spinning with
    # the flow (gamma_dot/2 = 100 rad/s). After one strain unit (5 ms) it is
    # stretched (measured D = 0.41), turned toward the flow (32 deg, from
    # 45) and its membrane is slowing down toward tank-treading (measured
    # 84 rad/s over 4-5 ms; 42.6 rad/s = 0.21 gamma_dot after 6 strain units,
    # Tran-Son-Tay et al.: 0.22). Bounds: D > 0.3, inclination 25-40 deg,
    # frequency below 0.9 gamma_dot/2 and above the tank-treading value.
    sample = load("rbc_shear")
    (rate, f, angle, d), = sample.main(["--strain", "1", "--no-plot", "--out", str(tmp_path)])
    assert d > 0.3
    assert 25 < angle < 40
    assert 0.2 * rate < f < 0.9 * rate / 2
