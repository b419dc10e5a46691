"""limit_command: saturation to [u_min, u_max] first, then the rate limit around u_prev."""

import numpy as np
import pytest
from mpd_l1_controller.limits import limit_command

CASES = [  # u_wanted, u_prev, (u_new, saturated, rate_limited), with u in [0.1, 0.9], ±0.05
    (0.52, 0.5, (0.52, False, False)),  # inside both limits: passed through
    (0.6, 0.5, (0.55, False, True)),  # too fast upwards
    (0.4, 0.5, (0.45, False, True)),  # too fast downwards
    (1.5, 0.88, (0.9, True, False)),  # saturated, the clamped value within the rate
    (-0.3, 0.12, (0.1, True, False)),
    (1.5, 0.5, (0.55, True, True)),  # both: saturated, then the rate cuts further
    (-0.3, 0.5, (0.45, True, True)),
]


@pytest.mark.parametrize("u_wanted, u_prev, expected", CASES)
def test_saturation_then_rate_limit(u_wanted, u_prev, expected):
    u_new, saturated, rate_limited = limit_command(u_wanted, u_prev, 0.1, 0.9, 0.05)
    assert u_new == pytest.approx(expected[0], abs=1e-15)
    assert (saturated, rate_limited) == expected[1:]


def test_a_batch_of_runs_is_limited_run_by_run():
    wanted = np.array([c[0] for c in CASES])
    prev = np.array([c[1] for c in CASES])
    u_new, saturated, rate_limited = limit_command(wanted, prev, 0.1, 0.9, 0.05)
    np.testing.assert_allclose(u_new, [c[2][0] for c in CASES], atol=1e-15)
    np.testing.assert_array_equal(saturated, [c[2][1] for c in CASES])
    np.testing.assert_array_equal(rate_limited, [c[2][2] for c in CASES])
