"""Unit conventions of the rig: the paper's units (bar, m³, m³/s, s) and field conversions."""

#: litres per minute in one m³/s.
LPM_PER_M3S = 60_000.0


def lpm_to_m3s(q_lpm: float) -> float:
    """Convert a flow rate from l/min to m³/s."""
    return q_lpm / LPM_PER_M3S


def m3s_to_lpm(q_m3s: float) -> float:
    """Convert a flow rate from m³/s to l/min."""
    return q_m3s * LPM_PER_M3S
