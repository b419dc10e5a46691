"""The choke input the L1 design adapts and acts on: the opening, or the opening scaled by
the square root of the pressure drop across the choke.

With the orifice law q_choke = K_c z_c sqrt(p_choke − p_0), the opening's input gain
ω = φ K_c sqrt(p_choke − p_0) changes with the operating point (3.4x over the envelope,
docs/model.md, 'Condition (9)'). With ``input_scaling: sqrt_dp`` the controller works on
v = s z_c, s = sqrt(max(p_choke − p_0, dp_min)/dp_ref), whose gain φ K_c sqrt(dp_ref) depends
on the annulus (β_a, V_a) and the choke's K_c only. The command sent is z_c = v/s, limited in
the opening's own units; at the reference drop dp_ref, v equals the opening.
"""

from __future__ import annotations

from mpd_common.batch import clip, sqrt

SCALINGS = ("opening", "sqrt_dp")


def input_scale(p_choke, p_0: float, dp_ref: float, dp_min: float):
    """s = sqrt(max(p_choke − p_0, dp_min)/dp_ref) (dimensionless) for p_choke, p_0, dp_ref,
    dp_min in bar; floats or arrays of runs. dp_min keeps s > 0 when the choke drop vanishes
    (pump off), so z_c = v/s stays finite."""
    return sqrt(clip(p_choke - p_0, dp_min, float("inf")) / dp_ref)
