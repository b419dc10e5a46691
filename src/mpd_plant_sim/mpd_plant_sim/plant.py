"""The simulated well: eq. (1) with actuator F(s), input delay, integrated by fixed-step RK4.

With ``params.model == "distributed"`` the hydraulics are those of
:mod:`mpd_plant_sim.distributed` (pressure waves on a staggered grid), with the same choke,
actuator, input delay, excitation and measurements."""

from __future__ import annotations

import math
from dataclasses import astuple, dataclass, fields
from typing import NamedTuple

import numpy as np
from mpd_common.batch import all_finite, clip
from mpd_common.excitation import Excitation

from .delay import InputDelay
from .distributed import DistributedHydraulics, Profiles
from .hydraulics import choke_flow, orifice_root, p_bit_algebraic, steady_state
from .params import Inputs, PlantParams


@dataclass(frozen=True)
class PlantState:
    """State of eq. (1) and F(s): pressures (bar), flow (m³/s), opening and its rate (1/s).

    Floats for one run, arrays of shape (N,) for a batch of N runs.
    """

    p_pump: float
    p_choke: float
    q_bit: float
    z_c: float
    z_c_dot: float


class Topside(NamedTuple):
    """Top-side measurements: pressures (bar), flows (m³/s), actual choke opening."""

    p_pump: float
    p_choke: float
    q_pump: float
    q_choke: float
    q_back: float
    z_c: float


class Plant:
    """Kaasa's MPD hydraulics (eq. 1) with choke actuator z_c = F(s) e^{−τs} u_c.

    States p_pump (1a), p_choke (1b), q_bit ((1c)+(1d)), and the actuator's z_c, ż_c. The
    command u_c is held between calls (ZOH) and delayed by τ. An ``excitation`` d (benchmark
    T6/T7, none by default) is added to the command before the delay: the actuator's input is
    clip(u_c(t − τ) + d(t − τ), 0, 1), d sampled at the plant samples and held over each step.
    :meth:`step` advances by ``dt`` with ``substeps`` classic RK4 steps. The hydraulic modes
    of the paper's well are at most about 0.3 rad/s and the fastest eigenvalue of the
    linearised plant is the actuator's, about 1 rad/s (|λ h| ≈ 0.01 at h = 10 ms), far inside
    RK4's accuracy region; see the step-halving test and ``docs/model.md``. The distributed
    model (``params.model``) starts from ``state`` lifted onto its grid
    (:meth:`DistributedHydraulics.lift`) and steps its own state by the same RK4.
    """

    def __init__(self, params: PlantParams, inputs: Inputs, dt: float = 0.01,
                 substeps: int = 1, tau: float = 0.0, state: PlantState | None = None,
                 t0: float = 0.0, excitation: Excitation | None = None) -> None:
        if not (dt > 0.0 and math.isfinite(dt)):
            raise ValueError(f"plant sample time dt must be positive, got {dt}")
        if substeps < 1:
            raise ValueError(f"substeps must be >= 1, got {substeps}")
        self._params = params
        self._inputs = inputs
        self._f = None
        self.dt = dt
        self.substeps = substeps
        self.t0 = t0
        self.k = 0
        if state is None:
            state = self.equilibrium(320.0, params, inputs)
        self._grid: DistributedHydraulics | None = None
        if params.distributed:
            self._shape = np.broadcast(*(np.asarray(v) for v in (  # a batch's, or ()
                *astuple(state), tau, *(getattr(params, f.name) for f in fields(params)
                                        if f.name not in ("model", "segments"))))).shape
            self._grid = self._hydraulics(params, inputs)
            self._x = self._grid.lift(state.p_pump, state.p_choke, state.q_bit, state.z_c,
                                      state.z_c_dot)
        else:
            self._x = [state.p_pump, state.p_choke, state.q_bit, state.z_c, state.z_c_dot]
        self.u_c = state.z_c
        self.delay = InputDelay(tau, state.z_c)
        self.excitation = excitation

    @property
    def excitation(self) -> Excitation | None:
        """The test signal added to the command before the input delay (None: none)."""
        return self._excitation

    @excitation.setter
    def excitation(self, excitation: Excitation | None) -> None:
        if excitation is not None and excitation.f_max >= 0.5 / self.dt:
            raise ValueError(f"excitation f_max = {excitation.f_max} Hz must be below the "
                             f"plant's Nyquist frequency {0.5 / self.dt:g} Hz")
        self._excitation = excitation

    def input_excitation(self) -> float:
        """What the excitation adds to the held command at the current time (opening), after
        the clamp to the valve's travel: clip(u_c + d(t), 0, 1) − u_c (0 without one)."""
        if self._excitation is None:
            return 0.0
        return clip(self.u_c + self._excitation.value(self.t), 0.0, 1.0) - self.u_c

    @staticmethod
    def equilibrium(p_bit: float, params: PlantParams, inputs: Inputs) -> PlantState:
        """Steady state at p_bit (bar) with q_bit = q_pump, actuator at rest."""
        p_pump, p_choke, z_c = steady_state(p_bit, inputs.q_pump, inputs, params)
        return PlantState(p_pump, p_choke, inputs.q_pump, z_c, 0.0)

    @property
    def t(self) -> float:
        """Current sim time t0 + k dt (s), without accumulated rounding."""
        return self.t0 + self.k * self.dt

    def _hydraulics(self, params: PlantParams, inputs: Inputs) -> DistributedHydraulics:
        return DistributedHydraulics(params, inputs, self.dt / self.substeps, self._shape)

    def _at(self, i: int):
        """Distributed model: entry i of the state, a Python float for one run (a batch's
        row as it is)."""
        return self._x.item(i) if self._shape == () else self._x[i]

    @property
    def grid(self) -> DistributedHydraulics | None:
        """The distributed hydraulics (None for the lumped model)."""
        return self._grid

    @property
    def state(self) -> PlantState:
        """Current state (distributed: its p_pump, p_choke, q_bit and the actuator's)."""
        if self._grid is not None:
            m, at = self._grid.size, self._at
            return PlantState(at(0), at(m - 1), at(2 * self._grid.n - 1), at(m), at(m + 1))
        return PlantState(*self._x)

    def state_vector(self) -> np.ndarray:
        """The whole dynamic state (one run): lumped, [p_pump, p_choke, q_bit, z_c, ż_c];
        distributed, the grid's chain (4N − 1 pressures and flows) and z_c, ż_c (without the
        volume counted out through the choke)."""
        if self._grid is not None:
            return np.array(self._x[:self._grid.size + 2], dtype=float)
        return np.array(self._x, dtype=float)

    def load_state_vector(self, x) -> None:
        """Set the state from :meth:`state_vector`'s layout (bar, m³/s, opening, 1/s)."""
        x = np.asarray(x, dtype=float)
        size = len(self.state_vector())
        if x.shape != (size,):
            raise ValueError(f"plant state vector needs {size} entries, got shape {x.shape}")
        if self._grid is not None:
            self._x = np.append(x, self._x[self._grid.size + 2])
        else:
            self._x = [float(v) for v in x]

    def set_command(self, u_c: float) -> None:
        """Apply a new choke command (clamped to [0, 1]) from the current time on."""
        if not all_finite(u_c):
            raise ValueError(f"choke command must be finite, got {u_c}")
        self.u_c = clip(u_c, 0.0, 1.0)
        self.delay.push(self.t, self.u_c)

    @property
    def params(self) -> PlantParams:
        """Physical parameters (changing them takes effect at the next step)."""
        return self._params

    @params.setter
    def params(self, params: PlantParams) -> None:
        if params.distributed != self._params.distributed or (
                params.distributed and params.segments != self._params.segments):
            raise ValueError("the plant's model and segments are fixed at its start")
        if self._grid is not None:
            self._grid = self._hydraulics(params, self._inputs)
        self._params = params
        self._f = None

    @property
    def inputs(self) -> Inputs:
        """Exogenous flows (changing them takes effect at the next step)."""
        return self._inputs

    @inputs.setter
    def inputs(self, inputs: Inputs) -> None:
        if self._grid is not None:
            self._grid = self._hydraulics(self._params, inputs)
        self._inputs = inputs
        self._f = None

    def step(self) -> None:
        """Advance the plant by dt (s) with the delayed command held over the step (RK4)."""
        u = self.delay.value(self.t)
        if self._excitation is not None:  # added before the delay: d(t − τ)
            u = clip(u + self._excitation.value(self.t - self.delay.tau), 0.0, 1.0)
        if self._grid is not None:
            x = self._grid.advance(self._x, u, self.dt / self.substeps, self.substeps)
            if not np.isfinite(x).all():
                raise FloatingPointError(f"plant state became non-finite at t = {self.t:.3f} s")
            self._x = x
            self.k += 1
            return
        f = self._f or self._derivative_function()
        self._f = f
        h = self.dt / self.substeps
        h2 = 0.5 * h
        h6 = h / 6.0
        x0, x1, x2, x3, x4 = self._x
        for _ in range(self.substeps):
            a0, a1, a2, a3, a4 = f(x0, x1, x2, x3, x4, u)
            b0, b1, b2, b3, b4 = f(x0 + h2 * a0, x1 + h2 * a1, x2 + h2 * a2, x3 + h2 * a3,
                                   x4 + h2 * a4, u)
            c0, c1, c2, c3, c4 = f(x0 + h2 * b0, x1 + h2 * b1, x2 + h2 * b2, x3 + h2 * b3,
                                   x4 + h2 * b4, u)
            d0, d1, d2, d3, d4 = f(x0 + h * c0, x1 + h * c1, x2 + h * c2, x3 + h * c3,
                                   x4 + h * c4, u)
            x0 += h6 * (a0 + 2.0 * (b0 + c0) + d0)
            x1 += h6 * (a1 + 2.0 * (b1 + c1) + d1)
            x2 += h6 * (a2 + 2.0 * (b2 + c2) + d2)
            x3 += h6 * (a3 + 2.0 * (b3 + c3) + d3)
            x4 += h6 * (a4 + 2.0 * (b4 + c4) + d4)
        x = [x0, x1, x2, x3, x4]
        if not all_finite(x0 + x1 + x2 + x3 + x4):
            raise FloatingPointError(f"plant state became non-finite at t = {self.t:.3f} s: {x}")
        self._x = x
        self.k += 1

    def _derivative_function(self):
        """Right-hand side of eq. (1) and F(s) as a closure f(x0..x4, u) over the parameters."""
        p = self.params
        i = self.inputs
        cd = p.beta_d / p.V_d
        ca = p.beta_a / p.V_a
        inv_m = 1.0 / p.M
        gh_diff = (p.rho_d - p.rho_a) * p.g * p.h_bit
        wn2 = p.actuator_wn ** 2
        two_zeta_wn = 2.0 * p.actuator_zeta * p.actuator_wn
        q_pump, q_in_ann = i.q_pump, i.q_res + i.q_back - i.Va_dot
        q_res, F_a, F_d, K_c, p_0 = i.q_res, p.F_a, p.F_d, p.K_c, p.p_0

        def f(p_pump, p_choke, q_bit, z, zdot, u):
            q_choke = K_c * clip(z, 0.0, 1.0) * orifice_root(p_choke - p_0)
            q_ann = q_bit + q_res
            return (
                cd * (q_pump - q_bit),                                       # (1a)
                ca * (q_bit + q_in_ann - q_choke),                           # (1b)
                inv_m * (p_pump - p_choke - F_a * q_ann * abs(q_ann)         # (1c)+(1d)
                         - F_d * q_bit * abs(q_bit) + gh_diff),
                zdot,                                                        # F(s)
                wn2 * (u - z) - two_zeta_wn * zdot,
            )

        return f

    @property
    def opening(self):
        """Actual choke opening z_c clamped to the valve's travel [0, 1]."""
        if self._grid is None:
            return clip(self._x[3], 0.0, 1.0)
        return clip(self._at(self._grid.size), 0.0, 1.0)

    def topside(self) -> Topside:
        """Top-side measurements at the current time."""
        if self._grid is None:
            p_pump, p_choke = self._x[0], self._x[1]
        else:
            p_pump, p_choke = self._at(0), self._at(self._grid.size - 1)
        z_c = self.opening
        i = self._inputs
        return Topside(p_pump, p_choke, i.q_pump, choke_flow(z_c, p_choke, self._params),
                       i.q_back, z_c)

    @property
    def q_bit(self) -> float:
        """Flow through the bit (m³/s)."""
        if self._grid is not None:
            return self._at(2 * self._grid.n - 1)
        return self._x[2]

    @property
    def p_bit(self) -> float:
        """Bottomhole pressure (bar), eq. (6) (distributed: on the bit cell)."""
        x = self._x
        if self._grid is not None:
            return self._grid.p_bit(x)
        return p_bit_algebraic(x[0], x[1], x[2], self.inputs.q_res, self.params)

    def profiles(self) -> Profiles:
        """Distributed model, one run: pressure and flow along both paths now."""
        if self._grid is None:
            raise ValueError("profiles need the distributed model (plant parameter model)")
        return self._grid.profiles(self._x)
