"""PI choke control, the industry baseline, with the L1 controller's limits and interface.

u_c = u_I + k_p e,  u_I' = (k_p / T_i) e,  e = r − p̄_bit (bar), sampled at T: the integral
is advanced by forward Euler with the current error, then the command is saturated to
[u_min, u_max] and rate limited exactly as the L1 command (:func:`limits.limit_command`).
Anti-windup by conditional integration (clamping): when the limits cut the command and the
integral step would push further into the limit, the integral is held. k_p < 0 (opening per
bar), like the L1 gain k: opening the choke lowers the pressure. A (re)start is bumpless at
any error: the integral starts at u_c − k_p e, so the first command continues from the
current opening u_c (moved only by the one integral step (k_p T / T_i) e). The runtime starts
it at rest (e = 0) at the rig's start only, so that the set-point in force then steps the
proportional term as any later set-point change does (the response measured below).

Tuning rule (SIMC, Skogestad 2003, for a lag-dominant plant treated as an integrator):
k_p = 1 / (k' (τ_c + θ)), T_i = min(τ_1, 4 (τ_c + θ)). The plant numbers come from an open-loop
step of −0.01 in opening on the nominal plant at its 340 bar equilibrium (600 l/min, the
default inputs), ``mpd_rig.design.envelope.pi_plant_step``: static gain K = −607 bar per opening,
dominant time constant τ_1 = 125 s (63 % of the final change), so k' = K/τ_1 = −4.86 bar/s
per opening (the analytic ω at that point is −4.97). Effective delay θ = 2ζ/ω_n of the
actuator F(s) (1.4 s) plus half the control period: 1.43 s. Closed-loop time constant
τ_c = 3 s: SIMC's tight setting is τ_c = θ, and 3 s keeps τ_c ≥ θ even with the extra 1 s
input delay of the Monte Carlo envelope (θ up to 2.4 s). Hence k_p = −0.0465 opening per bar
and T_i = 17.7 s (``mpd_rig.design.envelope.simc_pi``; a test checks the defaults against the rule).
On ``pi_integrated`` (nominal plant, 320 → 340 bar) it settles within ±1 bar of 340 at
14.5 s with 0.32 bar overshoot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from mpd_common.batch import clip, is_batch

from .controller import ControlOutput
from .limits import limit_command


@dataclass(frozen=True)
class PIParams:
    """PI gains and the command limits shared with the L1 controller."""

    kp: float = -0.0465  #: proportional gain (opening per bar), < 0
    ti: float = 17.7  #: integral time (s), > 0
    u_min: float = 0.0  #: command saturation (opening)
    u_max: float = 1.0
    rate_limit: float = 1.0  #: maximum command rate (opening per s)

    def __post_init__(self) -> None:
        for name in ("kp", "ti", "u_min", "u_max", "rate_limit"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"PI parameter {name} must be finite")
        if self.kp >= 0.0:
            raise ValueError(f"pi_kp must be negative (the input gain is), got {self.kp}")
        if self.ti <= 0.0:
            raise ValueError(f"pi_ti must be positive, got {self.ti}")
        if not 0.0 <= self.u_min < self.u_max <= 1.0:
            raise ValueError("command limits must satisfy 0 <= u_min < u_max <= 1")
        if self.rate_limit <= 0.0:
            raise ValueError(f"rate_limit must be positive, got {self.rate_limit}")


class PIController:
    """Sampled PI choke controller with the interface of :class:`L1Controller`."""

    def __init__(self, params: PIParams, T: float) -> None:
        if not (T > 0.0 and math.isfinite(T)):
            raise ValueError(f"controller sample time must be positive, got {T}")
        self.params = params
        self.T = T
        self.u_c = 0.0
        self.u_i = 0.0
        self.initialised = False

    def reset(self, p_fb, u_c, r: float, p_choke=None) -> None:
        """Bumpless (re)start at the fed-back p_fb, set-point r (bar) and opening u_c.
        (p_choke: the L1's interface; the PI acts on the opening and does not use it.)

        The integral takes u_I = u_c − k_p e with e = r − p_fb, so that u_I + k_p e = u_c:
        a standing error does not jump the command through the proportional term, the first
        command is u_c + (k_p T / T_i) e. p_fb and u_c may be arrays (a batch of runs).
        """
        p = self.params
        self.u_c = clip(u_c, p.u_min, p.u_max)
        self.u_i = self.u_c - p.kp * (r - p_fb)
        self.initialised = True

    def state_vector(self) -> list[float]:
        """The controller's whole state (one run): the command u_c and the integral u_I."""
        return [self.u_c, self.u_i]

    def load_state_vector(self, x) -> None:
        """Set the state from :meth:`state_vector`'s layout (for linearisation); x of shape
        (2, R) sets a batch of R runs."""
        self.u_c, self.u_i = (v if is_batch(v) else float(v) for v in x)
        self.initialised = True

    def step(self, p_fb, r: float, p_choke=None) -> ControlOutput:
        """One control step from the fed-back p_fb and set-point r (bar); p_choke unused."""
        if not self.initialised:
            raise RuntimeError("PIController.step called before reset()")
        p = self.params
        e = r - p_fb
        u_i = self.u_i + p.kp * self.T / p.ti * e
        u_wanted = u_i + p.kp * e
        u_new, saturated, rate_limited = limit_command(u_wanted, self.u_c, p.u_min, p.u_max,
                                                       p.rate_limit * self.T)
        # clamping: hold the integral while the limits cut the command and it pushes outward
        winding = (u_wanted - u_new) * (u_i - self.u_i) > 0.0
        if is_batch(winding):
            self.u_i = np.where(winding, self.u_i, u_i)
        elif not winding:
            self.u_i = u_i
        self.u_c = u_new
        nan = math.nan
        return ControlOutput(u_new, saturated, rate_limited, nan, nan, nan, nan, nan)
