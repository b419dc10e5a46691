"""The linearised sampled loop: plant (eq. 1, F(s), input delay) and controller (L1 or PI),
exactly as the cores step them, linearised numerically around an equilibrium. The plant's
state is its whole :meth:`~mpd_plant_sim.plant.Plant.state_vector`: on the distributed
plant every node and cell of the grid, so the acoustic modes are in the loop.

One control period T maps the loop's state z_k to z_{k+1}, in the rig's step order: at each
10 ms plant sample the estimator (eqs. 2-5) steps on the top-side measurement; at the first
sample of the period the controller steps on p̄_bit (or, with ``estimator=None``, on the
true p_bit: decoupled feedback); its command enters the plant through a shift register of
past commands (the input delay), and the plant integrates the period with the delayed command
held. As in the plant's delay line, a command sent at t reaches the plant at its first sample
at or after t + τ: a delay of s = ⌈τ/dt⌉ samples, n = s // (T/dt) whole periods and m the
rest; with m > 0 the command of n + 1 periods ago acts for the first m samples of a period
and that of n periods ago for the others (the register then holds n + 1 commands). The
Jacobian of that map, by central differences on the cores themselves, has the loop's
discrete poles as eigenvalues: the loop is locally
stable when all lie inside the unit circle. Two poles sit at z = 1 exactly: at an
equilibrium the prediction error is zero, and the combinations of ω̂, θ̂, σ̂ that leave η̂
unchanged (u δω̂ + p δθ̂ + δσ̂ = 0) are neutral; they are reported apart and left out of the
stability verdict.

The loop transfer at the plant input (benchmark T6/T7) comes from the same map with an
additive input d_k at the command: the opening entering the delay register is u_c,k + d_k,
held over the period (the 20 Hz ZOH), while the controller keeps its own u_c,k. Linearised,
z_{k+1} = A z_k + B d_k and u_c,k = C z_k, so U_c/D = C (zI − A)⁻¹ B, U/D = 1 + U_c/D and
L = −U_c/U, the loop of the negative-feedback convention: S = U/D = 1/(1 + L).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from mpd_estimator.estimator import BottomholeEstimator
from mpd_estimator.params import EstimatorParams
from mpd_l1_controller.controller import L1Controller
from mpd_l1_controller.params import L1Params
from mpd_l1_controller.pi import PIController, PIParams
from mpd_plant_sim.params import Inputs, PlantParams
from mpd_plant_sim.plant import Plant, PlantState


@dataclass(frozen=True)
class LoopPoles:
    """The discrete poles of the linearised sampled loop at one operating point."""

    poles: np.ndarray  #: eigenvalues of the one-period map (complex)
    T: float  #: control period (s)

    @property
    def neutral(self) -> int:
        """How many poles sit at z = 1 (the adaptive parameters' neutral directions)."""
        return int(np.sum(np.abs(self.poles - 1.0) < _NEUTRAL))

    @property
    def _active(self) -> np.ndarray:
        return self.poles[np.abs(self.poles - 1.0) >= _NEUTRAL]

    @property
    def radius(self) -> float:
        """Largest |z| of the other poles: above 1 the loop is unstable."""
        return float(np.max(np.abs(self._active)))

    @property
    def dominant(self) -> complex:
        """The pole of largest modulus (neutral ones left out)."""
        active = self._active
        return complex(active[np.argmax(np.abs(active))])

    @property
    def frequency(self) -> float:
        """Its frequency (rad/s): arg(z)/T."""
        return abs(float(np.angle(self.dominant))) / self.T

    def __str__(self) -> str:
        z = self.dominant
        verdict = "unstable" if self.radius > 1.0 else "stable"
        return (f"|z| = {self.radius:.5f} at {self.frequency:.3f} rad/s ({z.real:.5f} "
                f"{z.imag:+.5f}j), {verdict}; {self.neutral} neutral poles at z = 1")


_NOMINAL_ESTIMATOR = EstimatorParams()
_NEUTRAL = 1e-6  #: |z − 1| below which a pole counts as neutral
_ESTIMATOR_STATE = ("xi_1", "xi_2", "q_bit_hat", "zeta_hat", "q_bit_bar", "zeta_bar")


class _SampledLoop:
    """The loop's one-period map at the equilibrium p_bit (bar): z_k, d_k → z_{k+1}, u_c,k."""

    def __init__(self, controller: L1Params | PIParams, tau: float, p_bit: float, T: float,
                 plant: PlantParams | None, inputs: Inputs | None,
                 estimator: EstimatorParams | None, dt: float) -> None:
        self.plant, self.inputs = plant or PlantParams(), inputs or Inputs()
        if not (math.isfinite(tau) and tau >= 0.0):
            raise ValueError(f"the input delay must be finite and >= 0 s, got {tau}")
        self.p_bit, self.T, self.dt, self.steps = p_bit, T, dt, round(T / dt)
        if abs(self.steps * dt - T) > 1e-12:
            raise ValueError(f"the control period {T} s must be a whole number of plant "
                             f"samples dt = {dt} s")
        samples = max(math.ceil((tau - 1e-9) / dt), 0)  # the plant's delay line (delay.py)
        self.m_delay = samples % self.steps  #: samples of a period under the older command
        self.n_delay = samples // self.steps + (self.m_delay > 0)  #: commands in the register
        eq = Plant.equilibrium(p_bit, self.plant, self.inputs)
        self.ctl = (PIController(controller, T) if isinstance(controller, PIParams)
                    else L1Controller(controller, T))
        self.ctl.reset(p_bit, eq.z_c, p_bit, eq.p_choke)  # p_choke: an L1 with sqrt_dp
        self.est = BottomholeEstimator(estimator, dt) if estimator is not None else None
        x_est: list[float] = []
        if self.est is not None:
            self.est.reset(eq.p_pump, self.inputs.q_pump)
            x_est = [getattr(self.est, name) for name in _ESTIMATOR_STATE]
        self.eq = eq
        x_plant = list(Plant(self.plant, self.inputs, state=eq, dt=dt).state_vector())
        self.z0 = np.array(x_plant + x_est + [eq.z_c] * self.n_delay + self.ctl.state_vector(),
                           dtype=float)
        self.n_p, self.n_e = len(x_plant), len(x_est)
        z1, _ = self.step(self.z0)
        if np.max(np.abs(z1 - self.z0)) > 1e-6:
            raise ValueError("the operating point is not an equilibrium of the sampled loop")

    def step(self, z: np.ndarray, d: float | np.ndarray = 0.0
             ) -> tuple[np.ndarray, float | np.ndarray]:
        """One control period from state z with d added to the command: (z_next, u_c). A
        batch of states (z of shape (n, R), d of R) steps as R runs at once."""
        n_p, n_e, est, ctl, inputs = self.n_p, self.n_e, self.est, self.ctl, self.inputs
        if z.ndim == 2:  # a batch of lumped states (jacobians)
            model = Plant(self.plant, inputs, state=PlantState(*z[:n_p]), dt=self.dt)
        else:
            model = Plant(self.plant, inputs, state=self.eq, dt=self.dt)
            model.load_state_vector(z[:n_p])
        for name, value in zip(_ESTIMATOR_STATE, z[n_p:n_p + n_e], strict=False):
            setattr(est, name, value if z.ndim == 2 else float(value))
        queue = list(z[n_p + n_e:n_p + n_e + self.n_delay])  # past inputs, oldest first
        ctl.load_state_vector(z[n_p + n_e + self.n_delay:])
        u_c = 0.0
        for j in range(self.steps):
            p_fb = (est.step(model.state.p_pump, inputs.q_pump).p_bit if est is not None
                    else model.p_bit)
            if j == 0:
                u_c = ctl.step(p_fb, self.p_bit, model.state.p_choke).u_c
                queue.append(u_c + d)
                model.set_command(queue[0] if self.m_delay else queue.pop(0))  # τ ago
            elif j == self.m_delay:  # the next command's delay has passed
                queue.pop(0)
                model.set_command(queue[0])
            model.step()
        x_est_new = [getattr(est, name) for name in _ESTIMATOR_STATE] if est is not None else []
        if z.ndim == 2:  # scalars (a state no run moved) broadcast to the batch
            x = model.state
            rows = [x.p_pump, x.p_choke, x.q_bit, x.z_c, x.z_c_dot] + x_est_new + queue \
                + ctl.state_vector()
            return np.array([np.broadcast_to(v, z.shape[1:]) for v in rows], dtype=float), u_c
        return np.array(list(model.state_vector()) + x_est_new + queue + ctl.state_vector(),
                        dtype=float), u_c

    def jacobians(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """A = ∂z_{k+1}/∂z_k, B = ∂z_{k+1}/∂d_k, C = ∂u_c,k/∂z_k by central differences, the
        2n + 2 perturbed periods stepped as one batch."""
        z0, n = self.z0, len(self.z0)
        h = 1e-6 * np.maximum(1.0, np.abs(z0))
        runs = np.repeat(z0[:, None], 2 * n + 2, axis=1)
        i = np.arange(n)
        runs[i, 2 * i] += h
        runs[i, 2 * i + 1] -= h
        d = np.zeros(2 * n + 2)
        d[-2:] = 1e-6, -1e-6
        if self.plant.model == "kaasa":  # the lumped plant steps the batch at once
            z1, u1 = self.step(runs, d)
        else:  # the distributed plant's state is a grid: one period at a time
            steps = [self.step(runs[:, j], float(d[j])) for j in range(runs.shape[1])]
            z1 = np.column_stack([z_j for z_j, _ in steps])
            u1 = np.array([u_j for _, u_j in steps])
        A = (z1[:, 0:2 * n:2] - z1[:, 1:2 * n:2]) / (2.0 * h)
        C = (u1[0:2 * n:2] - u1[1:2 * n:2]) / (2.0 * h)
        B = (z1[:, -2] - z1[:, -1]) / 2e-6
        return A, B, C


@dataclass(frozen=True)
class LoopModel:
    """The linearised sampled loop z_{k+1} = A z_k + B d_k, u_c,k = C z_k (one period T)."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    T: float  #: control period (s)

    def poles(self) -> LoopPoles:
        """The loop's discrete poles, the eigenvalues of A."""
        return LoopPoles(np.linalg.eigvals(self.A), self.T)

    def transfer(self, f: np.ndarray) -> np.ndarray:
        """U_c/D = C (zI − A)⁻¹ B at frequencies f (Hz), z = e^{j2πfT}: with the complex Schur
        form A = Q R Q^H (backward stable, also where A is defective, as at its neutral
        poles), (zI − R) y = Q^H B by back substitution for every z at once, U_c/D = C Q y."""
        z = np.exp(2j * np.pi * np.atleast_1d(np.asarray(f, dtype=float)) * self.T)
        R, Q = self._schur
        b, c = Q.conj().T @ self.B, self.C @ Q
        n = len(b)
        y = np.empty((n, len(z)), dtype=complex)
        for i in range(n - 1, -1, -1):
            y[i] = (b[i] + R[i, i + 1:] @ y[i + 1:]) / (z - R[i, i])
        return c @ y

    @functools.cached_property
    def _schur(self) -> tuple[np.ndarray, np.ndarray]:
        return scipy.linalg.schur(self.A, output="complex")

    def loop(self, f: np.ndarray) -> np.ndarray:
        """The loop transfer L = −U_c/U at the plant input at f (Hz)."""
        g = self.transfer(f)
        return -g / (1.0 + g)

    def sensitivity(self, f: np.ndarray) -> np.ndarray:
        """S = U/D = 1 + U_c/D = 1/(1 + L) at f (Hz)."""
        return 1.0 + self.transfer(f)


def loop_model(controller: L1Params | PIParams, tau: float, p_bit: float = 340.0,
               T: float = 0.05, plant: PlantParams | None = None, inputs: Inputs | None = None,
               estimator: EstimatorParams | None = _NOMINAL_ESTIMATOR, dt: float = 0.01
               ) -> LoopModel:
    """The loop with input delay tau (s) linearised at the equilibrium p_bit (bar); the
    estimator in the feedback path unless ``estimator`` is None."""
    A, B, C = _SampledLoop(controller, tau, p_bit, T, plant, inputs, estimator, dt).jacobians()
    return LoopModel(A, B, C, T)


def loop_poles(controller: L1Params | PIParams, tau: float, p_bit: float = 340.0,
               T: float = 0.05, plant: PlantParams | None = None, inputs: Inputs | None = None,
               estimator: EstimatorParams | None = _NOMINAL_ESTIMATOR, dt: float = 0.01
               ) -> LoopPoles:
    """Poles of the loop (the arguments of :func:`loop_model`)."""
    return loop_model(controller, tau, p_bit, T, plant, inputs, estimator, dt).poles()


def loop_transfer(controller: L1Params | PIParams, tau: float, f: np.ndarray,
                  p_bit: float = 340.0, T: float = 0.05, plant: PlantParams | None = None,
                  inputs: Inputs | None = None,
                  estimator: EstimatorParams | None = _NOMINAL_ESTIMATOR, dt: float = 0.01
                  ) -> np.ndarray:
    """The loop transfer L = −U_c/U at the plant input at frequencies f (Hz), z = e^{j2πfT}
    (the other arguments of :func:`loop_model`)."""
    return loop_model(controller, tau, p_bit, T, plant, inputs, estimator, dt).loop(f)
