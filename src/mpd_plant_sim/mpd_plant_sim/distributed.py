"""Distributed hydraulics: 1-D isothermal single-phase flow in the drill string and the annulus.

Per path (drill string d, annulus a) the well file's lumped numbers give the geometry
(units bar, m, m³, s; ρ in bar·s²/m², M = ρ L/A in bar·s²/m³):

    L = sqrt(M V / ρ) (measured length),  A = V / L,  c = sqrt(β / ρ) (wave speed),

and the flow obeys the mass balance (A/β) ∂p/∂t = −∂q/∂x and the momentum balance
(ρ/A) ∂q/∂t = −∂p/∂x − (F/L) q|q| ± ρ g h/L along the path's measured depth x (the
inclination is uniform: the path drops h_bit over L; + down the drill string, − up the
annulus). Friction per metre F/L makes the total F q|q|, the lumped eq. (1)'s.

Staggered grid, N cells of length Δx = L/N per path. Pressure nodes at the cell ends x = jΔx,
j = 0..N−1 of the drill string (j = 0: the pump, at the surface) and the same on the annulus
(its top node: the choke); a flow per cell, with the cell's inertance M/N, friction F/N and
head ρ g h/N. A node holds the compliance of the half cells on either side (V/(N β) per cell):
the surface node half a cell; the bit has no volume of its own, its two half cells are held by
the lowest node of each path (1.5 cells; for N = 1 the one node of a path holds its whole V/β,
as in eq. (1)). So the last drill-string cell and the first annulus cell carry one flow,
q_bit, through a bit cell of inertance (M_d + M_a)/N, with the reservoir flow q_res entering
the annulus at the bit. Along the circulation path the state is one chain

    X = [P_0, Q_0, P_1, Q_1, ..., Q_{2N-2}, P_{2N-1}]   (4N − 1 entries)

with P_0 = p_pump, P_{N−1} the lowest drill-string node, Q_{N−1} = q_bit, P_N the lowest
annulus node, P_{2N−1} = p_choke, and every entry obeys dX_i/dt = w_i (X_{i−1} − X_{i+1}) +
its sources (X_{−1} = q_pump, X_{4N−1} = the flow leaving the top of the annulus). With N = 1
the chain is [p_pump, q_bit, p_choke] and these are eqs. (1a), (1b) and (1c)+(1d) term by term.

Time integration: classic RK4, as the lumped plant, at the plant's step h = dt/substeps. On
the lossless grid the highest mode is below 2 c/Δx and RK4 is stable on the imaginary axis up
to |λ h| = 2√2, so the grid needs the Courant number c h/Δx < √2 (refused otherwise); its
damping of a mode of frequency ω is (ω h)⁶/144 per step.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from mpd_common.batch import clip, largest

from .hydraulics import orifice_root, p_bit_algebraic
from .params import Inputs, PlantParams

#: the Courant number c h/Δx above which RK4 on the staggered grid is unstable
COURANT_LIMIT = math.sqrt(2.0)
#: RK4's weights of the stage sums h/2 k_1, h/2 k_2, h k_3, h k_4
_RK4_WEIGHTS = np.array([1.0 / 3.0, 2.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0])


def path_geometry(M, V, rho):
    """(L, A) of a flow path from its lumped M (bar·s²/m³), V (m³), ρ (bar·s²/m²): L = sqrt(M V/ρ)
    (m), A = V/L (m²)."""
    length = np.sqrt(M * V / rho)
    return length, V / length


def courant(params: PlantParams, h: float) -> float:
    """The largest Courant number c h/Δx of both paths (the worst run of a batch) at step h (s):
    c/Δx = N sqrt(β/ρ)/L = N sqrt(β/(M V))."""
    n = params.segments
    return largest(np.maximum(n * h * np.sqrt(params.beta_d / (params.M_d * params.V_d)),
                              n * h * np.sqrt(params.beta_a / (params.M_a * params.V_a))))


def check_courant(params: PlantParams, h: float) -> None:
    """Raise ValueError if the grid of ``params`` is unstable at the step h (s)."""
    cfl = courant(params, h)
    if not cfl < COURANT_LIMIT:
        raise ValueError(
            f"distributed plant unstable: Courant number c h/Δx = {cfl:.3f} at step "
            f"h = {h:g} s with {params.segments} segments; RK4 on the staggered grid needs it "
            f"below √2 = {COURANT_LIMIT:.3f}: use fewer segments, a smaller dt or more substeps")


class Profiles(NamedTuple):
    """Pressure (bar) and flow (m³/s) along both paths, against measured depth (m).

    Drill string top to bit, annulus bit to top; the pressures include the bit's (eq. (6) per
    cell); a flow is its cell's, placed at the cell's middle."""

    x_p_d: np.ndarray
    p_d: np.ndarray
    x_q_d: np.ndarray
    q_d: np.ndarray
    x_p_a: np.ndarray
    p_a: np.ndarray
    x_q_a: np.ndarray
    q_a: np.ndarray


class _OneRun:
    """One run's rates as one product A φ of the features φ = [x, q|q| of every cell,
    (q_bit + q_res)|q_bit + q_res|, q_choke (1e), u, 1], and its RK4 step on preallocated
    buffers: each stage's product is taken with A scaled by the stage's step, so that the
    next stage's state is one sum."""

    def __init__(self, a: np.ndarray, m: int, n2: int, q_res, K_c, p_0) -> None:
        self.a = a
        size = m + 3
        self.phi = np.zeros(a.shape[1])
        self.phi[-1] = 1.0
        self.x = self.phi[:size]  # the state at which the rates are taken
        self.q = self.phi[1:m:2]  # the cells' flows
        self.qq = self.phi[size:size + n2]  # their q|q|
        self.i_bit, self.i_ann, self.i_choke, self.i_u = n2, size + n2, size + n2 + 1, \
            size + n2 + 2  # q_bit, the bit cell's annulus q|q|, q_choke, u in φ
        self.i_p_choke, self.i_z = m - 1, m
        self.q_res, self.K_c, self.p_0 = q_res, K_c, p_0
        self.s = np.empty((4, size))  # the stages' rates times their steps
        self.s_rows = tuple(self.s)
        self.h = math.nan
        self.a_half = self.a_full = a

    def _features(self) -> None:
        """φ's nonlinear entries from its state part."""
        phi = self.phi
        np.abs(self.q, out=self.qq)
        np.multiply(self.qq, self.q, out=self.qq)
        q_ann = phi.item(self.i_bit) + self.q_res
        phi[self.i_ann] = q_ann * abs(q_ann)
        phi[self.i_choke] = self.K_c * clip(phi.item(self.i_z), 0.0, 1.0) * orifice_root(
            phi.item(self.i_p_choke) - self.p_0)  # (1e)

    def rates(self, x: np.ndarray, u) -> np.ndarray:
        """dX/dt at x with the actuator input u."""
        self.x[:] = x
        self.phi[self.i_u] = u
        self._features()
        return self.a @ self.phi

    def advance(self, x: np.ndarray, u, h: float, steps: int) -> np.ndarray:
        """x after ``steps`` RK4 steps of h (s) with u held: the stage sums h/2 k_1, h/2 k_2,
        h k_3, h k_4 and x + (s_1 + 2 s_2 + s_3)/3 + s_4/6."""
        if h != self.h:
            self.h, self.a_half, self.a_full = h, 0.5 * h * self.a, h * self.a
        y, phi, a_half, a_full, features = self.x, self.phi, self.a_half, self.a_full, \
            self._features
        s1, s2, s3, s4 = self.s_rows
        phi[self.i_u] = u
        for _ in range(steps):
            y[:] = x
            features()
            np.dot(a_half, phi, out=s1)
            np.add(x, s1, out=y)
            features()
            np.dot(a_half, phi, out=s2)
            np.add(x, s2, out=y)
            features()
            np.dot(a_full, phi, out=s3)
            np.add(x, s3, out=y)
            features()
            np.dot(a_full, phi, out=s4)
            x = x + np.dot(_RK4_WEIGHTS, self.s)
        return x


class DistributedHydraulics:
    """The grid's coefficients for one set of parameters and inputs, its RK4 step, p_bit and
    the profiles. State X: the chain (4N − 1), then z_c, ż_c and the volume V_out (m³) that
    left through the choke since the start; (4N + 2,) for one run, (4N + 2, B) for a batch
    of B runs (``shape`` (B,): the coefficients take the batch's shape)."""

    def __init__(self, params: PlantParams, inputs: Inputs, h: float,
                 shape: tuple[int, ...] = ()) -> None:
        check_courant(params, h)
        n = params.segments
        p, i = params, inputs
        self.n = n
        self.size = 4 * n - 1
        self.params, self.inputs = p, i
        ones = np.ones(np.broadcast(np.empty(shape), *(np.asarray(v) for v in (
            p.beta_d, p.beta_a, p.V_d, p.V_a, p.M_d, p.M_a, p.F_d, p.F_a, p.rho_d,
            p.rho_a, p.h_bit))).shape)
        w = np.empty((self.size,) + ones.shape)
        share = np.ones(n)  # each node's compliance in cells, from the surface down
        share[0] -= 0.5  # the surface node holds the upper half of its cell
        share[-1] += 0.5  # the lowest node also holds the bit's half cell (N = 1: 1 cell)
        share = share.reshape((n,) + (1,) * ones.ndim)
        w[0:2 * n:2] = n * p.beta_d / p.V_d / share * ones  # drill-string nodes: 1/compliance
        w[2 * n::2] = n * p.beta_a / p.V_a / share[::-1] * ones  # annulus nodes, bit up
        w[1:2 * n - 1:2] = n / p.M_d * ones  # drill-string cells: 1/inertance
        w[2 * n + 1::2] = n / p.M_a * ones  # annulus cells
        w[2 * n - 1] = n / p.M * ones  # the bit cell: (1c)+(1d)
        self.w = w
        q = w[1::2]
        fric = np.empty_like(q)
        fric[:n] = p.F_d / n * ones
        fric[n:] = p.F_a / n * ones
        self.wf = q * fric  # friction rate per q|q|; the bit cell's annulus part is apart
        self.wf_bit = w[2 * n - 1] * p.F_a / n
        gh = p.g * p.h_bit / n
        head = np.empty_like(q)
        head[:n] = p.rho_d * gh * ones
        head[n:] = -p.rho_a * gh * ones
        head[n - 1] = (p.rho_d - p.rho_a) * gh * ones
        self.wg = q * head  # hydrostatic rate of each cell
        self.res = w[2 * n] * i.q_res  # the reservoir flow into the lowest annulus node
        self.q_pump, self.q_res, self.K_c, self.p_0 = i.q_pump, i.q_res, p.K_c, p.p_0
        self.in_top = i.q_back - i.Va_dot  # flows into the top annulus node besides the choke
        wn = p.actuator_wn
        self.wn2, self.two_zeta_wn = wn * wn, 2.0 * p.actuator_zeta * wn
        n2, ca, cd = 2 * n - 1, p.M_d / p.M, p.M_a / p.M  # eq. (6): the bit cell's weights
        self._bit = (ca, cd, ca * p.F_a / n, cd * p.F_d / n,
                     (ca * p.rho_a + cd * p.rho_d) * gh)
        self._one = self._fused_part(n2) if ones.shape == () else None

    def _fused_part(self, n2: int) -> _OneRun:
        """One run: the rates' matrix over the features (:class:`_OneRun`), the same terms as
        the batch's slices (whose runs each have their own coefficients)."""
        m, w, n = self.size, self.w, self.n
        size, cells = m + 3, 2 * n - 1
        fa, qc, u, one = size + cells, size + cells + 1, size + cells + 2, size + cells + 3
        a = np.zeros((size, one + 1))
        i = np.arange(m)
        a[i[1:], i[1:] - 1] = w[1:]  # the chain's coupling w_i (X_{i−1} − X_{i+1})
        a[i[:-1], i[:-1] + 1] = -w[:-1]
        a[1:m:2, one] = self.wg  # the constant rates: heads, pump, top inflows, reservoir
        a[0, one] += w[0] * self.q_pump
        a[m - 1, one] += w[m - 1] * self.in_top
        a[2 * n, one] += self.res  # N = 1: the top annulus node too
        a[m - 1, qc] = -w[m - 1]
        a[i[1:m:2], size + np.arange(cells)] = -self.wf
        a[n2, fa] = -self.wf_bit
        a[m, m + 1] = 1.0  # F(s)
        a[m + 1, m] = -self.wn2
        a[m + 1, m + 1] = -self.two_zeta_wn
        a[m + 1, u] = self.wn2
        a[m + 2, qc] = 1.0  # the volume out through the choke
        return _OneRun(a, m, n2, self.q_res, self.K_c, self.p_0)

    def lift(self, p_pump, p_choke, q_bit, z_c, z_c_dot) -> np.ndarray:
        """A state from the lumped one: pressures linear in the cell index between p_pump,
        p_bit (eq. (6)) and p_choke, drill-string flows q_bit, annulus flows q_bit + q_res
        (the grid's steady state when the lumped state is an equilibrium; exact for N = 1)."""
        n = self.n
        p_bit = p_bit_algebraic(p_pump, p_choke, q_bit, self.inputs.q_res, self.params)
        shape = np.broadcast(*(np.asarray(v) for v in (p_pump, p_choke, q_bit, z_c, z_c_dot,
                                                          self.w[0]))).shape
        x = np.empty((self.size + 3,) + shape)
        s = (np.arange(n, dtype=float) / n).reshape((n,) + (1,) * len(shape))
        x[0:2 * n:2] = p_pump + s * (p_bit - p_pump)
        x[2 * n:self.size:2] = p_bit + (s + 1.0 / n) * (p_choke - p_bit)
        x[1:2 * n:2] = q_bit
        x[2 * n + 1:self.size:2] = q_bit + self.inputs.q_res
        x[self.size] = z_c
        x[self.size + 1] = z_c_dot
        x[self.size + 2] = 0.0
        return x

    def rates(self, x: np.ndarray, u) -> np.ndarray:
        """dX/dt at state x with the actuator input u (opening)."""
        if self._one is not None:
            return self._one.rates(x, u)
        m, n2 = self.size, 2 * self.n - 1
        z, z_dot = x[m], x[m + 1]
        q_choke = self.K_c * clip(z, 0.0, 1.0) * orifice_root(x[m - 1] - self.p_0)  # (1e)
        flows = x[1:m:2]
        loss = np.abs(flows)
        loss *= flows
        loss *= self.wf
        q_ann = x[n2] + self.q_res
        d = np.empty_like(x)
        chain = d[:m]
        np.subtract(x[:m - 2], x[2:m], out=chain[1:-1])
        chain[0] = self.q_pump - x[1]
        chain[-1] = x[m - 2] + self.in_top - q_choke
        chain *= self.w
        np.subtract(self.wg, loss, out=loss)
        chain[1::2] += loss
        d[n2] -= self.wf_bit * q_ann * abs(q_ann)
        d[n2 + 1] += self.res
        d[m] = z_dot
        d[m + 1] = self.wn2 * (u - z) - self.two_zeta_wn * z_dot
        d[m + 2] = q_choke
        return d

    def advance(self, x: np.ndarray, u, h: float, steps: int) -> np.ndarray:
        """x after ``steps`` RK4 steps of h (s) with the input u held."""
        h2, h6 = 0.5 * h, h / 6.0
        if self._one is not None:
            return self._one.advance(x, u, h, steps)
        f = self.rates
        for _ in range(steps):
            a = f(x, u)
            b = f(x + h2 * a, u)
            c = f(x + h2 * b, u)
            d = f(x + h * c, u)
            x = x + h6 * (a + 2.0 * (b + c) + d)
        return x

    def p_bit(self, x: np.ndarray):
        """Bottomhole pressure (bar): eq. (6) on the bit cell, between its two nodes (one run:
        a Python float)."""
        n = self.n
        ca, cd, fa, fd, head = self._bit
        at = x.item if x.ndim == 1 else x.__getitem__
        q_bit = at(2 * n - 1)
        q_ann = q_bit + self.q_res
        return (ca * at(2 * n) + cd * at(2 * n - 2) + fa * q_ann * abs(q_ann)
                - fd * q_bit * abs(q_bit) + head)

    def stored(self, x: np.ndarray):
        """Σ compliance × pressure over the nodes (m³·bar/bar = m³): the mud the grid holds
        beyond its volume at 0 bar; its rate is every inflow minus the choke's."""
        return (x[:self.size:2] / self.w[::2]).sum(axis=0)

    def profiles(self, x: np.ndarray) -> Profiles:
        """Pressure and flow along both paths (one run: x of shape (4N + 2,))."""
        p, n, m = self.params, self.n, self.size
        l_d, _ = path_geometry(p.M_d, p.V_d, p.rho_d)
        l_a, _ = path_geometry(p.M_a, p.V_a, p.rho_a)
        j = np.arange(n + 1, dtype=float) / n
        mid = (np.arange(n, dtype=float) + 0.5) / n
        p_bit = self.p_bit(x)
        q_a = np.concatenate(([x[2 * n - 1] + self.inputs.q_res], x[2 * n + 1:m:2]))
        return Profiles(j * l_d, np.append(x[0:2 * n:2], p_bit), mid * l_d, x[1:2 * n:2].copy(),
                        (1.0 - j) * l_a, np.insert(x[2 * n:m:2], 0, p_bit), (1.0 - mid) * l_a,
                        q_a)
