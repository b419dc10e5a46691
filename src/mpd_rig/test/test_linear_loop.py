"""The linearised loop's transfer through the Schur form against a direct solve."""

import numpy as np
from mpd_l1_controller.params import L1Params
from mpd_rig.analysis.linear_loop import _SampledLoop, loop_model


def test_the_schur_transfer_equals_the_solve_at_each_frequency():
    params = L1Params()
    f = np.geomspace(0.01, 1.0, 37)
    A, B, C = _SampledLoop(params, 0.1, 340.0, 0.05, None, None, None, 0.01).jacobians()
    g = np.array([C @ np.linalg.solve(np.exp(2j * np.pi * fk * 0.05) * np.eye(len(B)) - A, B)
                  for fk in f])
    model = loop_model(params, 0.1, estimator=None)
    assert np.allclose(model.transfer(f), g, rtol=1e-9, atol=0.0)
    assert np.allclose(model.loop(f), -g / (1.0 + g), rtol=1e-9, atol=0.0)
    assert model.poles().neutral == 2
