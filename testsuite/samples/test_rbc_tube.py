"""The RBC-in-a-tube sample, shortened to 0.5 ms."""

from sample_loader import load


def test_cell_is_carried_and_starts_a_parachute(tmp_path):
    # After 0.5 ms (5000 steps) the cell moves with the flow: faster than the
    # mean and slower than the centre-line velocity 2 u_mean of Poiseuille
    # flow (measured 1.16 u_mean); its rim trails its centre (parachute
    # depth measured +0.29 um, +0.70 um at 3 ms; a rigid disk would stay at
    # 0, a cell drifting backwards would give < 0); kv = 0.9 holds the volume
    # (measured 0.9999 V0).
    sample = load("rbc_tube")
    depth, speed = sample.main(["--time", "0.5", "--no-plot", "--out", str(tmp_path)])
    assert 1.0 < speed < 2.0
    assert depth > 0.15
