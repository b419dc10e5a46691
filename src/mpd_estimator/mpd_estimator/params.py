"""Parameters of the estimator (eqs. 2-5): trusted drill-string data, gains, filters, bounds."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace


@dataclass(frozen=True)
class EstimatorParams:
    """Estimator parameters. Units: bar, m³, m³/s, s (as the plant's PlantParams).

    Only drill-string parameters appear (Remark 1): they are measured reliably on a rig.
    Gains: k1 (m³/s per bar), k2 (bar per m³/s), gamma_1 (m³/s² per bar),
    gamma_2 (bar/s per m³/s); filter bandwidths c1, c2 (rad/s).
    """

    beta_d: float = 14000.0
    V_d: float = 28.3
    M_d: float = 5700.0
    F_d: float = 165000.0
    rho_d: float = 1250e-5
    h_bit: float = 2000.0
    g: float = 9.8
    # defaults: from_bandwidth(omega_1=20, omega_2=10, zeta=0.7), rounded
    k1: float = 0.0566
    gamma_1: float = 0.8086
    k2: float = 79800.0
    gamma_2: float = 570000.0
    c1: float = 20.0
    c2: float = 20.0
    q_bit_min: float = -0.01  #: projection bound on q̂_bit (m³/s)
    q_bit_max: float = 0.1
    zeta_min: float = 0.0  #: projection bound on ζ̂ (bar)
    zeta_max: float = 2000.0
    proj_eps: float = 0.1  #: relative width of the projection boundary layer

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not math.isfinite(value):
                raise ValueError(f"estimator parameter {f.name} must be finite, got {value}")
        for name in ("beta_d", "V_d", "M_d", "F_d", "rho_d", "h_bit", "g",
                     "k1", "gamma_1", "k2", "gamma_2", "c1", "c2"):
            if getattr(self, name) <= 0.0:
                raise ValueError(f"estimator parameter {name} must be positive, "
                                 f"got {getattr(self, name)}")
        if not self.q_bit_min < self.q_bit_max:
            raise ValueError("q_bit_min must be below q_bit_max")
        if not self.zeta_min < self.zeta_max:
            raise ValueError("zeta_min must be below zeta_max")
        if not 0.0 < self.proj_eps < 1.0:
            raise ValueError(f"proj_eps must be in (0, 1), got {self.proj_eps}")

    @classmethod
    def from_bandwidth(cls, omega_1: float, omega_2: float, zeta: float = 0.7,
                       **kwargs: float) -> EstimatorParams:
        """Gains that place the error poles of (2)-(3) at s² + 2ζω s + ω² (ω in rad/s).

        Loop 1 ((2a), (3a)): (V_d/β_d) e₁' = −k1 e₁ − q̃, q̂' = Γ₁ e₁, so
        k1 = 2ζω₁ V_d/β_d and Γ₁ = ω₁² V_d/β_d. Loop 2 ((2b), (3b)): M_d e₂' = −k2 e₂ − ζ̃,
        ζ̂' = Γ₂ e₂, so k2 = 2ζω₂ M_d and Γ₂ = ω₂² M_d.
        """
        base = cls(**kwargs)
        cd = base.V_d / base.beta_d
        return replace(base, k1=2 * zeta * omega_1 * cd, gamma_1=omega_1 ** 2 * cd,
                       k2=2 * zeta * omega_2 * base.M_d, gamma_2=omega_2 ** 2 * base.M_d)

    def replace(self, **changes: float) -> EstimatorParams:
        """Return a copy with some parameters changed (validated)."""
        return replace(self, **changes)
