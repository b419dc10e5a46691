"""Offline batch simulation: the three runtimes in one process, in the rig's step order.

Per plant sample k at t_k (the same order the ROS nodes follow in lock-step):

1. plant: changes due at t_k, measurement y_k, true p_bit, telemetry words arriving at t_k;
2. estimator: changes due, those telemetry words, then the estimate from y_k;
3. controller: changes due, and at control instants the command u_k from the estimate
   (or the true p_bit in decoupled mode);
4. plant: u_k applied (after the input delay) and the plant integrated to t_{k+1}.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field

import numpy as np
from mpd_common.changes import AppliedChange
from mpd_common.scenario import Scenario
from mpd_estimator.runtime import EstimatorRuntime, EstimatorStep
from mpd_l1_controller.designs import Resolution, resolve
from mpd_l1_controller.runtime import ControllerRuntime, ControllerStep
from mpd_plant_sim.runtime import PlantRuntime, PlantSample

from ..scenarios import config_parameters
from ..timeseries import COLUMNS, EXCITATION_COLUMN

#: distributed plant: sim time between the pressure and flow profiles recorded (s)
PROFILE_PERIOD = 0.1


@dataclass
class SimResult:
    """A finished run: one array per column (and ``u_exc`` if the scenario has an
    excitation), every applied change and, on the distributed plant, the profiles along both
    flow paths every PROFILE_PERIOD: ``t`` (K,), ``p_d``, ``p_a`` (K, N + 1; bar), ``q_d``,
    ``q_a`` (K, N; m³/s) and their measured depths ``x_p_d``, ``x_p_a``, ``x_q_d``, ``x_q_a``
    (m; drill string from the surface to the bit, annulus from the bit up, see
    :class:`mpd_plant_sim.distributed.Profiles`)."""

    scenario: Scenario
    data: dict[str, np.ndarray]
    changes: list[AppliedChange] = field(default_factory=list)
    profiles: dict[str, np.ndarray] | None = None

    def __getitem__(self, column: str) -> np.ndarray:
        return self.data[column]


class Rig:
    """The three runtimes wired in the rig's step order.

    Parameters come, in increasing precedence, from the well file and the node parameter
    files (``config/well.yaml``, ``config/<node>.yaml``, the same files the ROS nodes load;
    :func:`~mpd_rig.scenarios.config_parameters`), the scenario's ``initial``
    section, and ``overrides`` (the command line's ``--design`` and ``--set``). The
    controller's named ``design`` is the one ``overrides`` name, else the parameter file's,
    else the scenario's, else the default; it gives every value of its parameters that no
    layer gives (:attr:`controller_resolution` says where each came from). ``batch`` makes
    the rig a batch of N runs: per node, the parameters that differ between runs as arrays of
    shape (N,) (plant physics and tau, controller tau_0); every other parameter and every
    scenario event is shared.
    """

    def __init__(self, scenario: Scenario,
                 overrides: Mapping[str, Mapping[str, object]] | None = None,
                 use_config: bool = True,
                 batch: Mapping[str, Mapping[str, object]] | None = None) -> None:
        overrides = dict(overrides or {})
        unknown = sorted(set(overrides) - {"plant", "estimator", "controller"})
        if unknown:
            raise KeyError(f"unknown node {unknown[0]!r}; expected plant, estimator, controller")
        config, initial, command = "config", f"scenario {scenario.name}", "command line"
        layers = {node: [(config, config_parameters(node) if use_config else {}),
                         (initial, scenario.initial.get(node, {})),
                         (command, overrides.get(node, {}))]
                  for node in ("plant", "estimator", "controller")}
        params = {node: {n: v for _, values in layer for n, v in values.items()}
                  for node, layer in layers.items()}
        #: the controller's values and where each came from (its design's under the rest)
        self.controller_resolution: Resolution = resolve(layers["controller"],
                                                         (command, config, initial))
        params["controller"] = self.controller_resolution.values
        batch = dict(batch or {})
        if set(batch) - {"plant", "controller"}:
            raise KeyError(f"batch values only for plant and controller, got {sorted(batch)}")
        self.plant = PlantRuntime(params["plant"], batch=batch.get("plant", {}),
                                  excitation=scenario.excitation)
        self.estimator = EstimatorRuntime(params["estimator"])
        self.controller = ControllerRuntime(params["controller"], batch.get("controller", {}))
        runtimes = {"plant": self.plant, "estimator": self.estimator,
                    "controller": self.controller}
        for event in scenario.events:
            runtimes[event.node].schedule.add(event.t, event.node, event.parameter, event.value,
                                              event.ramp_time, "scenario")
        self.scenario = scenario

    @property
    def samples(self) -> int:
        """Number of plant samples of the scenario's duration (both ends included)."""
        return int(round(self.scenario.duration / self.plant.plant.dt)) + 1

    def steps(self) -> Iterator[tuple[PlantSample, EstimatorStep | None, ControllerStep]]:
        """Step through the scenario; each sample is yielded after its command was applied
        and before the plant integrates to the next sample. While the plant's
        ``topside_dropout`` is on no sample reaches the estimator (None is yielded) and the
        controller holds the last opening, as the nodes do."""
        plant, estimator, controller = self.plant, self.estimator, self.controller
        for _ in range(self.samples):
            s = plant.begin_step()
            if plant.topside_lost:  # no sample reaches the estimator: the opening is held
                est = None
                ctl = ControllerStep((), controller.hold(s.t) if controller.u_c is not None
                                     else None)
            else:
                est = estimator.process(s.t, s.topside.p_pump, s.topside.q_pump,
                                        [(w.sample_time, w.p_bit) for w in s.telemetry])
                e = est.estimate
                ctl = controller.process(s.t, e.p_bit if e.valid else math.nan, s.p_bit,
                                         s.topside.z_c, s.topside.p_choke)
            if ctl.command is not None:
                plant.command(ctl.command.u_c)
            yield s, est, ctl
            plant.end_step()

    def run(self) -> SimResult:
        """Simulate the scenario's duration and return the time series."""
        rows = []
        exciting = self.scenario.excitation is not None
        excitation: list[float] = []
        changes: list[AppliedChange] = []
        held = (np.nan,) * 9
        lost = (np.nan,) * 4
        plant = self.plant.plant
        every = (max(1, int(round(PROFILE_PERIOD / plant.dt)))
                 if plant.grid is not None and not self.plant.batch else 0)
        profiles: list = []
        for s, est, ctl in self.steps():
            if every and s.step % every == 0:
                profiles.append((s.t, plant.profiles()))
            changes.extend(s.applied + ctl.applied)
            if est is None:
                est_cols = lost
            else:
                e = est.estimate
                est_cols = (e.p_bit, e.q_bit, e.raw.zeta, e.correction)
                changes.extend(est.applied)
            cmd = ctl.command
            if cmd is not None:
                o = cmd.output
                held = ((cmd.r, cmd.u_c, o.p_hat, o.omega_hat, o.theta_hat, o.sigma_hat,
                         o.eta_hat, float(o.saturated), float(cmd.mode)) if o is not None else
                        (cmd.r, cmd.u_c, *held[2:8], float(cmd.mode)))
            y = s.topside
            rows.append((s.t, held[0], s.p_bit, est_cols[0], s.q_bit, est_cols[1], held[1],
                         y.z_c, y.q_pump, y.p_choke, y.p_pump, y.q_choke, y.q_back,
                         *est_cols[2:], *held[2:]))
            if exciting:
                excitation.append(self.plant.input_excitation())
        out = np.array(rows, dtype=float)
        data = {c: out[:, i] for i, c in enumerate(COLUMNS)}
        if exciting:
            data[EXCITATION_COLUMN] = np.array(excitation, dtype=float)
        return SimResult(self.scenario, data, changes, _stack_profiles(profiles) if every
                         else None)


def _stack_profiles(samples: list) -> dict[str, np.ndarray]:
    """The recorded (t, Profiles) as arrays: depths once, values per sample."""
    first = samples[0][1]
    out = {"t": np.array([t for t, _ in samples])}
    for name in first._fields:
        if name.startswith("x_"):
            out[name] = getattr(first, name)
        else:
            out[name] = np.array([getattr(p, name) for _, p in samples])
    return out


def simulate(scenario: Scenario,
             overrides: Mapping[str, Mapping[str, object]] | None = None) -> SimResult:
    """Run a scenario offline with optional per-node parameter overrides."""
    return Rig(scenario, overrides).run()
