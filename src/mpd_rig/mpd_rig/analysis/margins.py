"""Stability margins from data (benchmark T6/T7) and from the linearised loop.

The loop is broken at the plant input, where the scenario's excitation d is added to the
controller's command u_c before the input delay and the actuator F(s): the plant's input is
u = u_c + d. The loop transfer follows the negative-feedback convention,

    L = −U_c / U,   S = U / D = 1 / (1 + L),

estimated from the recorded d, u_c with d as the reference (cross-spectra, which closed-loop
data need): L = −S_{d,u_c} / S_{d,u}, the spectra averaged over boxcar segments (Welch's
estimate without window or overlap). A multisine is analysed over whole periods after a
settling period, one segment per period, so the spectra at its lines are exact DFT bins; a
chirp in one segment that holds the whole sweep and the decay after it. The
analytic loop is :func:`mpd_rig.analysis.linear_loop.loop_transfer` for the same parameters: the
plant, estimator and controller cores linearised at the set-point, with the 20 Hz ZOH, the input
delay and the estimator in it, at z = e^{j2πfT}.

Margins (:func:`margins`), from the frequency response on its grid (interpolated linearly in
log f between points), with ∠L unwrapped continuously from the lowest frequency (whose phase
is taken in (−360°, 0]), so the grid must resolve the phase (steps well below 180°):

- GM = −20 log10 |L| at the phase crossover (∠L = −180° − 360° m) with the smallest |GM|.
- PM_i = 180° + ∠L(f_i) at each gain crossover f_i (|L| = 1). At the first crossover where
  |L| falls through 1 it is the classical phase margin (Skogestad & Postlethwaite,
  *Multivariable Feedback Control*, 2nd ed., 2005, §2.4.3). Negative there, ∠L has passed
  −180° − 360° m while |L| > 1: the Nyquist curve encircles −1 and the loop (without
  open-loop poles in the right half-plane) is unstable; PM is then that number. Otherwise PM
  is the least angular distance of L(f_i) from −1 over all crossovers, |PM_i| with PM_i
  folded into [−180°, 180°): a later crossover, where |L| has come back above 1 after ∠L
  passed −360°, counts by where it lies on the unit circle, not by the turns of its phase.
- The time-delay margin (the same section: θ_max = PM/ω_c, on every crossover): the
  smallest extra loop delay Δ that brings some crossover onto −1,
  ∠L(f_i) − 360° f_i Δ = −180° − 360° m, i.e. min over i of (PM_i mod 360°) / (360° f_i)
  (s); 0 when the loop is already unstable.
- S_max = max |S| over the grid.

Pure: no rclpy.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from mpd_common.excitation import Excitation
from mpd_common.scenario import Scenario

from ..offline.simulation import Rig, SimResult
from ..timeseries import EXCITATION_COLUMN
from .linear_loop import loop_transfer


@dataclass(frozen=True)
class LoopResponse:
    """The loop transfer L = −U_c/U at the plant input on a frequency grid."""

    f: np.ndarray  #: frequencies (Hz), increasing
    L: np.ndarray  #: complex loop transfer
    coherence: np.ndarray | None = None  #: γ² of d and u (identified responses only)

    @property
    def S(self) -> np.ndarray:
        """The sensitivity at the plant input, 1/(1 + L) = U/D."""
        return 1.0 / (1.0 + self.L)


@dataclass(frozen=True)
class Margins:
    """Stability margins of a loop transfer (benchmark T6/T7); NaN where no crossing is in
    the band (GM inf when ∠L never reaches −180°)."""

    gm_db: float  #: gain margin (dB); < 0: a gain decrease of that much destabilises
    f_gm: float  #: its phase-crossover frequency (Hz)
    pm_deg: float  #: phase margin (degrees); < 0: the loop is unstable
    f_c: float  #: the gain-crossover frequency it is read at (Hz)
    delay_margin: float  #: time-delay margin, the smallest destabilising extra delay (s)
    s_max: float  #: peak sensitivity max |1/(1 + L)|
    f_s_max: float  #: where it peaks (Hz)

    def __str__(self) -> str:
        return (f"GM {self.gm_db:6.2f} dB at {self.f_gm:.4f} Hz, PM {self.pm_deg:6.2f} deg at "
                f"{self.f_c:.4f} Hz, delay margin {self.delay_margin:6.3f} s, S_max "
                f"{self.s_max:.3f} ({20 * math.log10(self.s_max):.2f} dB) at "
                f"{self.f_s_max:.4f} Hz")


@dataclass(frozen=True)
class MarginCriteria:
    """The robustness a design is held to at T6/T7 (defaults: the shipped criteria).

    S_max ≤ 2 alone implies GM ≥ 20 log10(S_max/(S_max − 1)) = 6.02 dB and PM ≥
    2 asin(1/(2 S_max)) = 29°; PM ≥ 35° and the delay margin above 1 s (a 1 s unmodelled
    input delay) are asked for on their own.
    """

    s_max: float = 2.0  #: peak sensitivity, at most
    gm_db: float = 6.0  #: gain margin (dB), at least
    pm_deg: float = 35.0  #: phase margin (degrees), at least
    delay_margin: float = 1.0  #: time-delay margin (s), above

    def check(self, m: Margins) -> dict[str, str]:
        """The criteria ``m`` misses, name → what was found (empty: it passes). A margin not
        found in the band (NaN) misses."""
        rows = (("S_max", m.s_max, m.s_max <= self.s_max, "", f"> {self.s_max:g}"),
                ("GM", m.gm_db, m.gm_db >= self.gm_db, " dB", f"< {self.gm_db:g} dB"),
                ("PM", m.pm_deg, m.pm_deg >= self.pm_deg, "°", f"< {self.pm_deg:g}°"),
                ("delay margin", m.delay_margin, m.delay_margin > self.delay_margin, " s",
                 f"≤ {self.delay_margin:g} s"))
        return {name: f"{name} not found in the band" if math.isnan(value)
                else f"{name} {value:.3g}{unit} {bound}"
                for name, value, ok, unit, bound in rows if not ok}

    def verdict(self, m: Margins) -> str:
        """``pass``, or ``fail:`` and the criteria missed."""
        missed = self.check(m)
        return "pass" if not missed else "fail: " + ", ".join(missed)

    def __str__(self) -> str:
        return (f"S_max ≤ {self.s_max:g}, GM ≥ {self.gm_db:g} dB, PM ≥ {self.pm_deg:g}°, "
                f"delay margin > {self.delay_margin:g} s")


CRITERIA = MarginCriteria()  #: the criteria the benchmark states beside T6/T7


def _crossings(y: np.ndarray) -> list[tuple[int, float]]:
    """Where y crosses zero between grid points: (index i, fraction a in [0, 1))."""
    out = []
    for i in range(len(y) - 1):
        if y[i] == 0.0 or y[i] * y[i + 1] < 0.0:
            out.append((i, y[i] / (y[i] - y[i + 1])))
    return out


def margins(response: LoopResponse) -> Margins:
    """GM, PM, the time-delay margin and S_max of a frequency response (module docstring)."""
    lf = np.log(response.f)
    gain = np.log(np.abs(response.L))
    phase = np.degrees(np.unwrap(np.angle(response.L)))
    phase -= 360.0 * math.ceil(phase[0] / 360.0)  # ∠L at the lowest frequency in (−360, 0]

    def at(values: np.ndarray, i: int, a: float) -> float:
        return float(values[i] + a * (values[i + 1] - values[i]))

    crossovers = [(math.exp(at(lf, i, a)), at(phase, i, a) + 180.0, gain[i] > gain[i + 1])
                  for i, a in _crossings(gain)]  # (f_i, PM_i, |L| falls through 1)
    first = next(((f, pm_i) for f, pm_i, falls in crossovers if falls), None)
    if not crossovers:
        pm, f_c, delay = math.nan, math.nan, math.nan
    elif first is not None and first[1] < 0.0:
        (f_c, pm), delay = first, 0.0
    else:
        pm, f_c = min((abs((pm_i + 180.0) % 360.0 - 180.0), f) for f, pm_i, _ in crossovers)
        delay = min(math.radians(pm_i % 360.0) / (2.0 * math.pi * f)
                    for f, pm_i, _ in crossovers)
    gm, f_gm = math.inf, math.nan
    levels = range(math.floor((phase.min() + 180.0) / 360.0),
                   math.ceil((phase.max() + 180.0) / 360.0) + 1)
    for m in levels:
        for i, a in _crossings(phase - (360.0 * m - 180.0)):
            gm_i = -20.0 * at(gain, i, a) / math.log(10.0)
            if abs(gm_i) < abs(gm):
                gm, f_gm = gm_i, math.exp(at(lf, i, a))
    s = np.abs(response.S)
    k = int(np.argmax(s))
    return Margins(gm, f_gm, pm, f_c, delay, float(s[k]), float(response.f[k]))


def response(t: np.ndarray, d: np.ndarray, u: np.ndarray, y: np.ndarray,
             excitation: Excitation, settle: float | None = None
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The frequency response Y/U = S_{d,y}/S_{d,u} with the excitation d as the reference,
    from records sampled at the times t (s, uniform): (f in Hz, Y/U, γ² of d and u), at the
    multisine's lines or in the chirp's band.

    A multisine is analysed over the whole periods after ``settle`` (s, default one period)
    from its start, one boxcar window per period; a chirp over one boxcar window from its
    start to ``settle`` (s, default 1/f_min) after the sweep, so that the response to the
    whole sweep is in the record (γ² is then 1 by construction).
    """
    t, d, u, y = (np.asarray(a, dtype=float) for a in (t, d, u, y))
    dt = float(t[1] - t[0])
    if not np.allclose(np.diff(t), dt, rtol=0.0, atol=1e-6):
        raise ValueError("the record must be sampled uniformly")
    if excitation.kind == "multisine":
        begin = excitation.start + (excitation.P if settle is None else settle)
        end = min(excitation.end, float(t[-1]))
        per = round(excitation.P / dt)
        n = int((end - begin + 0.5 * dt) // excitation.P) * per
    else:
        begin = excitation.start
        end = excitation.end + (1.0 / excitation.f_min if settle is None else settle)
        n = per = round((end - begin) / dt)
    i0 = int(np.searchsorted(t, begin - 0.5 * dt))
    if n < per or per < 2 or i0 + n > len(t):
        raise ValueError(f"the record (to t = {t[-1]:g} s) holds no whole analysis window of "
                         f"{per * dt:g} s from t = {begin:g} s")
    seg = slice(i0, i0 + n)
    if not np.any(d[seg]):
        raise ValueError("the record holds no excitation in its analysis window")
    f = np.fft.rfftfreq(per, dt)
    D, U, Y = (np.fft.rfft(x[seg].reshape(-1, per), axis=1) for x in (d, u, y))
    s_dd, s_uu = np.mean(np.abs(D) ** 2, axis=0), np.mean(np.abs(U) ** 2, axis=0)
    s_du, s_dy = np.mean(D.conj() * U, axis=0), np.mean(D.conj() * Y, axis=0)
    if excitation.kind == "multisine":
        keep = np.isin(np.rint(f * excitation.P), np.rint(excitation.lines * excitation.P))
    else:
        keep = (f >= excitation.f_min) & (f <= excitation.f_max)
    coherence = np.abs(s_du[keep]) ** 2 / (s_dd[keep] * s_uu[keep])
    return f[keep], s_dy[keep] / s_du[keep], coherence


def identify(t: np.ndarray, u_c: np.ndarray, d: np.ndarray, excitation: Excitation,
             settle: float | None = None) -> LoopResponse:
    """L = −U_c/U from a recorded run: sample times t (s), the command u_c and the
    excitation d added to it (openings), U = U_c + D (:func:`response`)."""
    u_c, d = np.asarray(u_c, dtype=float), np.asarray(d, dtype=float)
    f, h, coherence = response(t, d, u_c + d, u_c, excitation, settle)
    return LoopResponse(f, -h, coherence)


def identify_run(result: SimResult | Mapping[str, np.ndarray], excitation: Excitation,
                 settle: float | None = None) -> LoopResponse:
    """:func:`identify` on a run's columns: t, u_c and u_exc. Without ``u_exc`` (a run of
    the ROS rig, whose messages do not carry it) d is the excitation's own d(t); then u_c + d
    must stay within the valve's travel [0, 1], where the plant clamps it."""
    data = result.data if isinstance(result, SimResult) else result
    t, u_c = np.asarray(data["t"]), np.asarray(data["u_c"])
    if EXCITATION_COLUMN in data:
        d = np.asarray(data[EXCITATION_COLUMN])
    else:
        d = excitation.value(t)
        if np.any(u_c + d < 0.0) or np.any(u_c + d > 1.0):
            raise ValueError("u_c + d leaves [0, 1]: the plant clamped it; the record needs "
                             f"its {EXCITATION_COLUMN} column")
    return identify(t, u_c, d, excitation, settle)


def analytic_response(scenario: Scenario, f: np.ndarray,
                      overrides: Mapping[str, Mapping[str, object]] | None = None
                      ) -> LoopResponse:
    """The linearised loop's L at f (Hz) for the parameters a run of ``scenario`` (with
    ``overrides``) starts with, at its set-point r; the estimator in the loop unless the
    controller feeds back the truth. The telemetry correction is not modelled."""
    rig = Rig(scenario, overrides)
    plant, est, ctl = rig.plant, rig.estimator, rig.controller
    if abs(est.T - plant.plant.dt) > 1e-12:
        raise ValueError(f"the linearised loop needs the estimator at the plant's sample time "
                         f"{plant.plant.dt} s, got {est.T} s")
    estimator = est.estimator.params if ctl.params["feedback"] == "estimate" else None
    L = loop_transfer(ctl.controller.params, float(plant.value("tau")), f, ctl.r_eff, ctl.T,
                      plant.plant.params, plant.plant.inputs, estimator, plant.plant.dt)
    return LoopResponse(np.asarray(f, dtype=float), L)
