"""Switching the telemetry correction on or off mid-run blends it in or out, no step."""

import numpy as np
import pytest
from mpd_estimator.runtime import EstimatorRuntime
from mpd_plant_sim.params import Inputs, PlantParams
from mpd_plant_sim.plant import Plant
from mpd_plant_sim.telemetry import MudPulseTelemetry

DT = 0.01  # sample time (s)
TAU = 5.0  # telemetry_blend_time (s)


class _BiasedRig:
    """A steady plant whose drill string differs from the trusted model: p̄_bit 1.6 bar low."""

    def __init__(self, correction: bool) -> None:
        self.plant = Plant(PlantParams(F_d=165000 * 1.2, rho_d=1250e-5 * 1.02), Inputs())
        self.rt = EstimatorRuntime({"telemetry_blend_time": TAU,
                                    "telemetry_correction": correction})
        self.tel = MudPulseTelemetry(10.0, 3.0)
        self.k = 0

    def run(self, seconds: float) -> tuple[np.ndarray, np.ndarray]:
        """Advance; the published p̄_bit and the applied correction of each sample (bar)."""
        rows = []
        for _ in range(round(seconds / DT)):
            t, plant = self.k * DT, self.plant
            y = plant.topside()
            words = [(w.sample_time, w.p_bit)
                     for w in self.tel.update(t, plant.p_bit, plant.q_bit, y.q_pump)]
            e = self.rt.process(t, y.p_pump, y.q_pump, words).estimate
            rows.append((e.p_bit, e.correction))
            plant.step()
            self.k += 1
        out = np.array(rows)
        return out[:, 0], out[:, 1]


def _assert_blended(p_bit, correction, before, goal, bias):
    """No sample steps p̄_bit by 5 % of the bias; 95 % of the way to goal after about 3 τ."""
    steps = np.abs(np.diff(np.concatenate(([before], p_bit))))
    assert steps.max() < 0.05 * abs(bias)
    gone = np.abs(correction - goal) / abs(bias)  # fraction of the bias still to go
    n = round(3.0 * TAU / DT)  # samples in 3 blend times
    assert gone[round(0.9 * n)] > 0.05 and gone[round(1.1 * n)] <= 0.05


def test_enabling_blends_the_correction_in_and_disabling_blends_it_out():
    rig = _BiasedRig(correction=False)
    p_bit, correction = rig.run(40.0)  # telemetry words arrive while the correction is off
    assert np.all(correction == 0.0)  # off from the start: the paper's estimate exactly
    bias = rig.plant.p_bit - p_bit[-1]  # true minus uncorrected p̄_bit: the correction needed
    assert bias == pytest.approx(1.6, abs=0.05)
    rig.rt.set_parameter("telemetry_correction", True)
    on_p, on_c = rig.run(30.0)
    _assert_blended(on_p, on_c, p_bit[-1], bias, bias)
    assert on_p[-1] == pytest.approx(rig.plant.p_bit, abs=0.05)  # the bias is removed
    rig.rt.set_parameter("telemetry_correction", False)
    off_p, off_c = rig.run(30.0)
    _assert_blended(off_p, off_c, on_p[-1], 0.0, bias)
    assert rig.plant.p_bit - off_p[-1] == pytest.approx(bias, abs=0.05)  # biased again
