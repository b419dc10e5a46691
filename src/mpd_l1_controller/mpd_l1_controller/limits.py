"""The command limits every choke controller applies: saturation, then the rate limit."""

from __future__ import annotations

from mpd_common.batch import clip


def limit_command(u_wanted, u_prev, u_min: float, u_max: float, max_du: float):
    """(u_new, saturated, rate_limited): u_wanted clamped to [u_min, u_max], then to ±max_du
    (opening per sample) around the previous command u_prev; floats or arrays of runs."""
    u_sat = clip(u_wanted, u_min, u_max)
    u_new = clip(u_sat, u_prev - max_du, u_prev + max_du)
    return u_new, u_sat != u_wanted, u_new != u_sat
