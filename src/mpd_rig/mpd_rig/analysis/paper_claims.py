"""The paper's Section 5 claims as checks on a run's time series (offline or ROS).

Each check returns :class:`Claim` records: what is claimed, what was measured, and whether
it holds. The same checks run on the offline simulation and on recorded ROS runs.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np
from mpd_common.units import m3s_to_lpm

from .kpi import settling_time

Data = Mapping[str, np.ndarray]


@dataclass(frozen=True)
class Claim:
    """One checked statement."""

    text: str
    measured: float
    limit: float
    holds: bool

    def __str__(self) -> str:
        return f"[{'ok' if self.holds else 'FAIL'}] {self.text}: {self.measured:.4g} " \
               f"(limit {self.limit:g})"


def _max_abs(x: np.ndarray) -> float:
    return float(np.max(np.abs(x))) if len(x) else 0.0


def settle_time(t: np.ndarray, p: np.ndarray, r, band: float):
    """The settling time of p into r ± band (s), :func:`mpd_rig.analysis.kpi.settling_time` (the one
    definition): a float for p of shape (K,), one per run for p of shape (K, N) (r broadcast
    against p); NaN if p is outside the band at the end."""
    return settling_time(t, np.asarray(p) - r, band)


def estimation(d: Data, after: float = 5.0) -> list[Claim]:
    """|p̄_bit − p_bit| < 1 bar and |q̄_bit − q_bit| < 15 l/min after the first 5 s."""
    late = d["t"] >= after
    ep = _max_abs((d["p_bit_est"] - d["p_bit"])[late])
    eq = _max_abs(m3s_to_lpm(d["q_bit_est"] - d["q_bit"])[late])
    return [Claim(f"max |p_est - p_bit| after {after:g} s (bar)", ep, 1.0, ep < 1.0),
            Claim(f"max |q_est - q_bit| after {after:g} s (l/min)", eq, 15.0, eq < 15.0)]


def set_point_340(d: Data) -> list[Claim]:
    """Within ±1 bar of 340 by 25 s, ±0.1 bar from 60 s, overshoot at most 1 bar."""
    t, p = d["t"], d["p_bit"]
    e25 = _max_abs(p[t >= 25.0] - 340.0)
    e60 = _max_abs(p[t >= 60.0] - 340.0)
    over = float(p.max() - 340.0)
    return [Claim("max |p_bit - 340| from 25 s (bar)", e25, 1.0, e25 <= 1.0),
            Claim("max |p_bit - 340| from 60 s (bar)", e60, 0.1, e60 <= 0.1),
            Claim("overshoot (bar)", over, 1.0, over <= 1.0),
            Claim("settling to +/-1 bar (s), paper about 15 s",
                  settle_time(t, p, 340.0, 1.0), 25.0, settle_time(t, p, 340.0, 1.0) <= 25.0)]


def _bang_bang(u: np.ndarray) -> bool:
    """The opening reaches both of its limits, 0 and 1, in this window."""
    return len(u) > 0 and float(u.min()) <= 1e-9 and float(u.max()) >= 1.0 - 1e-9


def delay_unmodified(d: Data) -> list[Claim]:
    """Unstable: an oscillation of more than 1 bar that does not decay. The peak-to-peak over
    the last 100 s is at least that over the 100 s before mid-run (0.1 % for the sampling of
    the peaks), or, when the run has the opening u_c, both windows are a limit cycle at the
    opening limits (u_c reaches 0 and 1 in each: the saturation, not a decay, sets its
    amplitude). On ``paper_delay_unmodified`` the check means the same at any run length of
    450 s or more (offline from 450 s to 1200 s, and 2400 s); at 400 s the window before
    mid-run still holds the first swings' overshoot, so shorter runs are refused."""
    t, p = d["t"], d["p_bit"]
    end = float(t[-1])
    if end < 450.0:
        raise ValueError(f"delay_unmodified needs a run of at least 450 s, got {end:g} s")
    in_late, in_mid = t >= end - 100.0, (t >= end / 2.0 - 100.0) & (t < end / 2.0)
    late, mid = float(np.ptp(p[in_late])), float(np.ptp(p[in_mid]))
    ratio = late / mid if mid > 0.0 else float("inf")
    u = d.get("u_c")
    limit_cycle = u is not None and _bang_bang(u[in_late]) and _bang_bang(u[in_mid])
    return [Claim("p_bit peak-to-peak over the last 100 s (bar), must exceed", late, 1.0,
                  late > 1.0),
            Claim("last 100 s over the 100 s before mid-run, peak-to-peak ratio, at least "
                  "(or a limit cycle at the opening limits in both)", ratio, 0.999,
                  ratio >= 0.999 or limit_cycle)]


def delay_compensated(d: Data) -> list[Claim]:
    """Within ±1 bar of 340 from 40 s to the end of the run."""
    e = _max_abs(d["p_bit"][d["t"] >= 40.0] - 340.0)
    return [Claim("max |p_bit - 340| from 40 s (bar)", e, 1.0, e <= 1.0)]


def steps(d: Data) -> list[Claim]:
    """The three +20 bar step responses, normalised, differ by less than 0.05."""
    t, p = d["t"], d["p_bit"]
    segs = [(p[(t >= s) & (t < s + 50.0)] - before) / 20.0
            for s, before in ((0.0, 320.0), (50.0, 340.0), (100.0, 360.0))]
    n = min(len(s) for s in segs)
    worst = max(_max_abs(a[:n] - b[:n]) for a in segs for b in segs)
    return [Claim("max difference of the normalised step responses", worst, 0.05,
                  worst < 0.05)]


def pump_drop(d: Data) -> list[Claim]:
    """|p_bit − 340| at most 5 bar after the drop at 40 s, within ±1 bar within 25 s of it."""
    t, p = d["t"], d["p_bit"]
    dev = _max_abs(p[t >= 40.0] - 340.0)
    back = _max_abs(p[t >= 65.0] - 340.0)
    return [Claim("max |p_bit - 340| after the drop (bar)", dev, 5.0, dev <= 5.0),
            Claim("max |p_bit - 340| from 65 s (bar)", back, 1.0, back <= 1.0)]


CHECKS: dict[str, list[Callable[[Data], list[Claim]]]] = {
    "paper_decoupled": [set_point_340, estimation],
    "paper_integrated": [set_point_340, estimation],
    "paper_delay_unmodified": [delay_unmodified, estimation],
    "paper_delay_compensated": [delay_compensated, estimation],
    "paper_steps": [steps, estimation],
    "paper_pump_drop": [pump_drop, estimation],
}


def check(name: str, data: Data) -> list[Claim]:
    """All claims of a paper scenario on a run's data (empty for other scenarios)."""
    return [c for f in CHECKS.get(name, []) for c in f(data)]
