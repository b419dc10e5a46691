"""The L1 adaptive controller (eqs. 10-12) with saturation, rate limit and Remark 2's delay."""

from __future__ import annotations

import math
from collections import deque
from typing import NamedTuple

import numpy as np
from mpd_common.batch import clip, exp, is_batch

from .adaptive_laws import make_law
from .limits import limit_command
from .params import L1Params


class ControlOutput(NamedTuple):
    """One control step: the command and what the controller believed when computing it.

    Floats for one run, arrays for a batch. A PI step carries NaN in the L1 fields.
    """

    u_c: float  #: commanded choke opening in [u_min, u_max]
    saturated: bool  #: the control law asked for an opening outside [u_min, u_max]
    rate_limited: bool  #: the change was cut by the rate limit
    p_hat: float  #: predictor state p̂_bit after the update at this sample (bar)
    omega_hat: float  #: ω̂ (bar/s per unit opening)
    theta_hat: float  #: θ̂ (1/s)
    sigma_hat: float  #: σ̂ (bar/s)
    eta_hat: float  #: η̂ (bar/s)


class L1Controller:
    """Bottomhole-pressure L1 controller sampled at T (s).

    Control law (12) with D(s) = 1/s: u̇_c = −k (η̂ − k_g r), η̂ = ω̂ u_c + θ̂ p̄_bit + σ̂.
    η̂ is affine in u_c, so the law is a first-order system in u_c that is stepped exactly
    over T (pole k ω̂ > 0). The integrator state *is* the command: it is clamped to
    [u_min, u_max] and rate limited before it is stored, so it never winds up, and the
    predictor sees the opening actually commanded. With τ_0 > 0 the predictor and ω̂'s
    regressor use u_c(t − τ_0) (Remark 2) while η̂ uses u_c(t): the predictor then models the
    delay and the loop through η̂ sees the undelayed command, as a Smith predictor does.
    Fed arrays (a batch of runs), it steps every run at once; τ_0 may then be an array too.
    """

    def __init__(self, params: L1Params, T: float) -> None:
        if not (T > 0.0 and math.isfinite(T)):
            raise ValueError(f"controller sample time must be positive, got {T}")
        self.params = params
        self.T = T
        self.law = make_law(params, T)
        if is_batch(params.tau_0):
            self.n_delay = np.rint(params.tau_0 / T).astype(int)
            n_max = int(self.n_delay.max())
            self._lag = (n_max - self.n_delay, np.arange(len(self.n_delay)))
        else:
            self.n_delay = n_max = round(params.tau_0 / T)
            self._lag = None
        self._n_max = n_max
        self.u_c = 0.0
        self._history: deque = deque(maxlen=n_max + 1)
        self.initialised = False

    def reset(self, p_fb: float, u_c: float, r: float) -> None:
        """Bumpless (re)start at the fed-back pressure p_fb (bar) and current opening u_c."""
        p = self.params
        self.u_c = clip(u_c, p.u_min, p.u_max)
        if self._lag is not None:
            self.u_c = np.broadcast_to(self.u_c, self._lag[1].shape).astype(float)
        self._history = deque([self.u_c] * (self._n_max + 1), maxlen=self._n_max + 1)
        self.law.reset(p_fb, self.u_c, r)
        self.initialised = True

    def _delayed(self):
        """u_c(t − τ_0): the command n_delay samples ago (each run's own in a batch)."""
        if self._lag is None:
            return self._history[0]
        return np.array(self._history)[self._lag]

    def step(self, p_fb: float, r: float) -> ControlOutput:
        """One control step from the fed-back bottomhole pressure p_fb and set-point r (bar)."""
        if not self.initialised:
            raise RuntimeError("L1Controller.step called before reset()")
        p, T, law = self.params, self.T, self.law
        # (11): adaptive laws from p̃ at this sample, regressor u_c(t − τ_0)
        law.update(p_fb, self._delayed(), r)
        # (12): u̇ = −k (ω u + rest), exact over T, then saturation and rate limit
        omega_u, rest = law.control_terms(p_fb, r)
        lam = p.k * omega_u
        u_inf = -rest / omega_u
        u_wanted = u_inf + (self.u_c - u_inf) * exp(-lam * T)
        u_new, saturated, rate_limited = limit_command(u_wanted, self.u_c, p.u_min, p.u_max,
                                                       p.rate_limit * T)
        self.u_c = u_new
        self._history.append(u_new)
        # (10) / Remark 2: predictor over [t, t + T] with u_c(t − τ_0)
        law.predict(p_fb, self._delayed(), r)
        return ControlOutput(u_new, saturated, rate_limited, law.p_hat, law.omega_hat,
                             law.theta_hat, law.sigma_hat, law.eta(u_new, p_fb))
