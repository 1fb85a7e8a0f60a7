"""The friction-calibration sample, shortened to one xi of the Figure 2 scan."""

import pytest

from sample_loader import load


def test_both_experiments_see_the_same_drag(tmp_path):
    # The paper's reference sphere at its xi_ref = 1.82 in a periodic 32 um box.
    # Terminal velocity (F0 = 0.4 nN) and balancing force (v0 = 0.01 m/s) are
    # one Stokes problem in two frames: the drag coefficients F0/v_inf and
    # F_A/v0 agree (measured 158.6 and 158.7 nN s/m; bound 1%). Against
    # Stokes with Hasimoto's correction (177.4) this xi drags too little:
    # measured v_inf +11.9% (bound +5% .. +20%); see doc/coupling.md for why
    # the paper's 200 um closed box needed less friction.
    sample = load("friction_calibration")
    out = sample.main(["--scan", "1.82", "--no-calibrate", "--no-plot", "--out", str(tmp_path)])
    tv, bf = out["scan"][0]
    assert tv.converged and bf.converged
    c_tv = 0.4 / tv.value
    c_bf = bf.value / 0.01
    assert c_tv == pytest.approx(c_bf, rel=0.01)
    assert 0.05 < tv.relative_error < 0.20
