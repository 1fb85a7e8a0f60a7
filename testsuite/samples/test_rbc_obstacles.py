"""The RBC-between-obstacles sample, shortened to the passage through the gap."""

from sample_loader import load


def test_higher_friction_stretches_the_cell_more_in_the_gap(tmp_path):
    # The paper's Figure 5: with its friction 1.56 the cell is more elongated
    # between the obstacles than with 0.8 (more force from the slow fluid at
    # the obstacles and the fast fluid in the gap reaches the membrane).
    # Measured (5 ms run): largest length/height 1.627 against 1.388, both
    # centres passing at 2.1 ms. Bound: a difference of at least 0.1, and the
    # cells must have reached the gap (length/height > 1.2, from 0.34).
    sample = load("rbc_obstacles")
    results = sample.main(["--time", "2.2", "--no-plot", "--out", str(tmp_path)])
    stretched = results[1.56][2]
    loose = results[0.8][2]
    assert loose > 1.2
    assert stretched > loose + 0.1
