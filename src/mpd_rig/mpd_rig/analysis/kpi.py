"""Benchmark-style KPIs of a run's time series, per set-point segment and for the whole run.

Pure numpy (no rclpy): works on the columns of :data:`mpd_rig.timeseries.COLUMNS` as written by
``mpd-sim`` and ``mpd-monitor`` (bar, m³/s, s, opening in [0, 1]) and on the columns a recorded
bag is assembled into.

The scores follow the MPD choke-control benchmark of El-Agroudi, Brastein, Kaasa and Imsland
(its scripts' KPIs), with the set-point in p_bit instead of the choke pressure:

* rise time: the benchmark's is the time after the step until p_bit first reaches 90 % of the
  step (:attr:`SegmentKPI.time_to_90`); :attr:`SegmentKPI.rise_time` is the classic 10-90 %
  time between the first crossings of 10 % and 90 % of the step;
* settling time: time after the step after which p_bit stays within 5 % of the step size;
* maximum overshoot beyond the target in the step's window;
* RMSE, maximum signed error, IAE, ISE and ITAE of the set-point error e = p_bit − r;
* actuator effort: the integral of |choke velocity| (travel) and of |choke acceleration|.

Segments. The run is split at every change of the set-point r and at the given event times;
a segment is [t_start, t_end) (the last one ends with the last sample). Boundaries that follow
one another within ``merge_within`` seconds are merged into the first of them, so an event and
the set-point change it causes one control instant later make one boundary, and a rate-limited
set-point ramp (r changes at every control instant) is one step whose target is the value r
reaches in the segment.

Integrals. Samples are held (zero-order hold, as the sampled signals are): sample k stands for
[t_k, t_{k+1}), so ∫ f dt = Σ f_k (t_{k+1} − t_k), the last sample of the run has weight 0, and
the segments' integrals add up to the run's. Travel and effort sum the differences of
consecutive valid samples; a difference counts in the segment of the later sample (a held
signal changes at the first sample showing the new value).

Gaps. A NaN sample (for example u_c and r before the controller's first command in a ROS
recording, or p_bit_est before the estimator's first estimate) is left out of the KPIs that use
that column, and :attr:`SegmentKPI.skipped` counts the samples left out per group. A KPI with
no valid sample at all is NaN; it is never a number computed from nothing. A column that is not
there at all makes its KPIs NaN and is listed in :attr:`RunKPI.missing_columns`; the required
columns (t, r, p_bit) missing, or a time column that does not strictly increase, raise
ValueError.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass, field

import numpy as np
from mpd_common.units import LPM_PER_M3S

#: columns without which no KPI can be computed.
REQUIRED_COLUMNS = ("t", "r", "p_bit")
#: columns of the other KPIs; a missing one makes its KPIs NaN (see RunKPI.missing_columns).
OPTIONAL_COLUMNS = ("p_bit_est", "q_bit", "q_bit_est", "u_c", "z_c", "saturated")
#: the groups of :attr:`SegmentKPI.skipped`: which KPIs a NaN sample was left out of.
SKIP_GROUPS = ("error", "p_bit_est", "q_bit_est", "u_c", "z_c", "saturated")
_NAN = math.nan


@dataclass(frozen=True)
class SegmentKPI:
    """The KPIs of one segment [t_start, t_end) of a run, or of the whole run.

    Step KPIs (rise_time, time_to_90, overshoot, and settling_time of a step) are NaN when the
    segment does not start with a set-point step (``step == 0``) and for the whole run.
    """

    #: segment number from 0; −1 for the whole run
    index: int
    #: what starts it: "start", "r" (set-point change), "event", "r+event"; "total" for the run
    cause: str
    #: start time (s)
    t_start: float
    #: end time (s): the next segment's start, or the last sample's time for the last one
    t_end: float
    #: samples in the segment
    n_samples: int
    #: level the step starts from (bar): the set-point before the segment; for the first
    #: segment the initial p_bit if it differs from r by initial_step_min; else NaN
    r_before: float
    #: set-point at the end of the segment (bar); NaN for the whole run
    r_target: float
    #: the step r_target − r_before (bar); 0.0 without a step; NaN for the whole run
    step: float
    #: half-width of the settling band (bar): max(band_fraction·|step|, band_min)
    band: float
    #: 10-90 % rise time (s): from the first time p_bit reaches r_before + 0.1·step to the
    #: first time it reaches r_before + 0.9·step (linearly interpolated between samples); NaN
    #: without a step or if 90 % is never reached in the segment
    rise_time: float
    #: the benchmark's rise time (s): from t_start until p_bit first reaches 90 % of the step
    time_to_90: float
    #: settling time (s), the benchmark's: from t_start until |p_bit − r_target| enters the
    #: band for the last time (interpolated between the last sample outside and the next); 0 if
    #: never outside; NaN if still outside at the end of the segment, or if the band is 0
    settling_time: float
    #: p_bit is inside the band at the end of the segment
    settled: bool
    #: maximum overshoot beyond the target in the step's direction (bar, >= 0):
    #: max(0, max over the segment of (p_bit − r_target)·sign(step)); NaN without a step
    overshoot: float
    #: steady-state error (bar): mean of p_bit − r over the samples of the last 10 % of the
    #: segment (or of its last ss_window seconds)
    steady_state_error: float
    #: IAE = ∫|p_bit − r| dt (bar·s)
    iae: float
    #: ISE = ∫(p_bit − r)² dt (bar²·s)
    ise: float
    #: ITAE = ∫(t − t_start)|p_bit − r| dt (bar·s²)
    itae: float
    #: RMSE = sqrt(ISE / time covered by valid samples) (bar)
    rmse: float
    #: maximum signed error: the value of p_bit − r of largest magnitude, with its sign (bar)
    max_error: float
    #: max |p_bit_est − p_bit| (bar)
    max_p_est_error: float
    #: max |q_bit_est − q_bit| (l/min)
    max_q_est_error: float
    #: choke travel ∫|du_c/dt| dt = Σ|u_c(k+1) − u_c(k)| of the command (openings: 1 is a full
    #: stroke); the benchmark's first actuator-effort score
    u_c_travel: float
    #: ∫|dz_c/dt| dt of the measured opening z_c (openings)
    z_c_travel: float
    #: ∫|d²u_c/dt²| dt (1/s), the benchmark's second actuator-effort score, on the command's
    #: own grid (RunKPI.command_period): Σ|v(j+1) − v(j)|, v(j) = Δu_c / Δt between instants
    u_c_effort: float
    #: ∫|d²z_c/dt²| dt of the measured opening (1/s), on the sample grid
    z_c_effort: float
    #: time with the `saturated` column set (s): the control law asked for an opening outside
    #: [u_min, u_max]; NaN samples are skipped
    time_saturated: float
    #: fraction of the time (of valid u_c samples) with u_c at u_min or u_max (0..1)
    fraction_at_limits: float
    #: NaN samples left out, per group of SKIP_GROUPS: "error" (p_bit or r NaN: the error and
    #: step KPIs), "p_bit_est", "q_bit_est", "u_c", "z_c", "saturated"
    skipped: dict[str, int] = field(default_factory=dict)

    @property
    def has_step(self) -> bool:
        """Whether the segment starts with a set-point step."""
        return bool(np.isfinite(self.step) and self.step != 0.0)

    def to_dict(self) -> dict:
        """Plain types for JSON: NaN becomes None."""
        return jsonable(asdict(self))


@dataclass(frozen=True)
class RunKPI:
    """The KPIs of a run: per segment, for the whole run, and the settings they used."""

    #: one per segment, in time order
    segments: list[SegmentKPI]
    #: the whole run as one window (its step KPIs are NaN; ITAE counts from the run's start)
    total: SegmentKPI
    #: settling band as a fraction of the step size
    band_fraction: float
    #: smallest settling band (bar)
    band_min: float
    #: sample grid of u_c used for u_c_effort (s)
    command_period: float
    #: (u_min, u_max) of fraction_at_limits (opening)
    u_limits: tuple[float, float]
    #: the event times given (s)
    event_times: list[float]
    #: segment start times (s)
    boundaries: list[float]
    #: optional columns not in the data (their KPIs are NaN)
    missing_columns: list[str]

    @property
    def steps(self) -> list[SegmentKPI]:
        """The segments that start with a set-point step."""
        return [s for s in self.segments if s.has_step]

    def to_dict(self) -> dict:
        """Plain types for JSON: NaN becomes None."""
        return jsonable({
            "segments": [asdict(s) for s in self.segments], "total": asdict(self.total),
            "band_fraction": self.band_fraction, "band_min": self.band_min,
            "command_period": self.command_period, "u_limits": list(self.u_limits),
            "event_times": self.event_times, "boundaries": self.boundaries,
            "missing_columns": self.missing_columns})


def jsonable(x):
    """Plain JSON types of nested dicts, lists and numbers: NaN and inf become None."""
    if isinstance(x, dict):
        return {k: jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [jsonable(v) for v in x]
    if isinstance(x, bool | int | str) or x is None:
        return x
    if isinstance(x, float | np.floating):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, np.integer | np.bool_):
        return x.item()
    raise TypeError(f"not JSON-able: {type(x).__name__}")


# ------------------------------------------------------------------------ input and segments

def _columns(data: Mapping[str, np.ndarray]) -> tuple[dict[str, np.ndarray], list[str]]:
    """The columns as float arrays of one length; raise ValueError on unusable input."""
    missing = [c for c in REQUIRED_COLUMNS if c not in data]
    if missing:
        raise ValueError(f"missing required column(s) {', '.join(missing)} "
                         f"(have: {', '.join(data) or 'none'})")
    cols: dict[str, np.ndarray] = {}
    for name in (*REQUIRED_COLUMNS, *OPTIONAL_COLUMNS):
        if name in data:
            a = np.asarray(data[name], dtype=float)
            if a.ndim != 1:
                raise ValueError(f"column {name} must be one-dimensional, has shape {a.shape}")
            cols[name] = a
    n = len(cols["t"])
    bad = [f"{k} ({len(v)})" for k, v in cols.items() if len(v) != n]
    if bad:
        raise ValueError(f"columns differ in length: t has {n} samples, {', '.join(bad)}")
    if n < 2:
        raise ValueError(f"need at least 2 samples, got {n}")
    t = cols["t"]
    if not np.all(np.isfinite(t)):
        raise ValueError(f"t has {int(np.sum(~np.isfinite(t)))} non-finite values")
    dt = np.diff(t)
    if not np.all(dt > 0.0):
        k = int(np.argmax(~(dt > 0.0)))
        raise ValueError(f"t must increase strictly: t[{k}] = {t[k]!r}, "
                         f"t[{k + 1}] = {t[k + 1]!r}")
    return cols, [c for c in OPTIONAL_COLUMNS if c not in cols]


def segment_starts(t: np.ndarray, r: np.ndarray, event_times: Iterable[float] = (),
                   merge_within: float = 1.0) -> list[tuple[int, str]]:
    """Sample indices where segments start, with their cause ("start", "r", "event", ...).

    A set-point change is a sample whose r differs from the last finite r before it (NaN
    samples of r are neither changes nor end a segment). An event at time te starts a segment
    at the first sample at or after te (1 µs tolerance); events at or before the first sample
    or at or after the last one are ignored. Boundaries within ``merge_within`` seconds of the
    previous boundary of a cluster join that cluster, which starts at its first boundary (the
    run's start is a cluster of its own).
    """
    t = np.asarray(t, dtype=float)
    r = np.asarray(r, dtype=float)
    n = len(t)
    marks: list[tuple[int, str]] = []
    finite = np.nonzero(np.isfinite(r))[0]
    if len(finite) > 1:
        rv = r[finite]
        changed = np.nonzero(rv[1:] != rv[:-1])[0] + 1
        marks += [(int(finite[k]), "r") for k in changed]
    for te in event_times:
        te = float(te)
        if not math.isfinite(te) or te <= t[0] or te >= t[-1]:
            continue
        marks.append((int(np.searchsorted(t, te - 1e-6, side="left")), "event"))
    marks = sorted((k, c) for k, c in marks if 0 < k < n - 1)
    starts: list[tuple[int, set[str]]] = [(0, {"start"})]
    last: int | None = None  # the latest boundary of the current cluster
    for k, cause in marks:
        if last is not None and t[k] - t[last] <= merge_within:
            starts[-1][1].add(cause)
        else:
            starts.append((k, {cause}))
        last = k
    out = []
    for k, causes in starts:
        out.append((k, "start" if "start" in causes else "+".join(
            c for c in ("r", "event") if c in causes)))
    return out


# ------------------------------------------------------------------------ the KPIs

def _first_reach(t: np.ndarray, p: np.ndarray, level: float, sign: float) -> float:
    """First time sign·(p − level) >= 0, linearly interpolated (p without NaN); NaN if never."""
    hit = np.nonzero(sign * (p - level) >= 0.0)[0]
    if not len(hit):
        return _NAN
    j = int(hit[0])
    if j == 0:
        return float(t[0])
    return float(t[j - 1] + (level - p[j - 1]) / (p[j] - p[j - 1]) * (t[j] - t[j - 1]))


def settling_time(t: np.ndarray, e: np.ndarray, band: float):
    """The settling time, the one definition of the project (mpd-kpi, the paper claims,
    Monte Carlo, mpd-benchmark): the time at which |e| last enters [−band, band],
    interpolated between the last sample outside and the next; t[0] if e is never outside;
    NaN if it is outside at the end. ``e`` of shape (K,) gives a float, of shape (K, N) one
    value per run (column). NaN samples count as inside."""
    t = np.asarray(t, dtype=float)
    e = np.asarray(e, dtype=float)
    e2 = e.reshape(len(t), -1)
    outside = np.abs(e2) > band
    last = len(t) - 1 - np.argmax(outside[::-1], axis=0)
    nxt = np.minimum(last + 1, len(t) - 1)
    cols = np.arange(e2.shape[1])
    e_j, e_n = e2[last, cols], e2[nxt, cols]
    with np.errstate(divide="ignore", invalid="ignore"):
        cross = t[last] + (np.copysign(band, e_j) - e_j) / (e_n - e_j) * (t[nxt] - t[last])
    when = np.where(~outside.any(axis=0), t[0], np.where(last == len(t) - 1, _NAN, cross))
    return float(when[0]) if e.ndim == 1 else when


def iae(t: np.ndarray, e: np.ndarray):
    """IAE = ∫|e| dt with held samples (sample k stands for [t_k, t_{k+1}), the module's
    integrals): a float for e of shape (K,), one per run for (K, N)."""
    w = np.diff(np.asarray(t, dtype=float))
    e = np.abs(np.asarray(e, dtype=float))[:-1]
    out = np.tensordot(w, e, axes=(0, 0))
    return float(out) if e.ndim == 1 else out


def _settling(t: np.ndarray, e: np.ndarray, band: float) -> tuple[float, bool]:
    """(settling_time, inside the band at the end) for e without NaN."""
    if not len(e):
        return _NAN, False
    return settling_time(t, e, band), bool(abs(e[-1]) <= band)


def _travel_and_effort(t: np.ndarray, x: np.ndarray, owner: np.ndarray,
                       index: np.ndarray, n_seg: int) -> tuple[np.ndarray, np.ndarray]:
    """Per segment Σ|Δx| and Σ|Δv| of the valid samples (t, x) at sample indices ``index``.

    Each difference is counted in the segment of the latest sample it uses: |x_j+1 − x_j| in
    that of sample j+1, |v_j+1 − v_j| in that of sample j+2. A held signal changes at the
    sample that first shows the new value, so the command's jump at a set-point step belongs
    to the step's segment, not to the one before.
    """
    travel = np.zeros(n_seg)
    effort = np.zeros(n_seg)
    if len(x) >= 2:
        dx = np.diff(x)
        np.add.at(travel, owner[index[1:]], np.abs(dx))
        if len(x) >= 3:
            v = dx / np.diff(t)
            np.add.at(effort, owner[index[2:]], np.abs(np.diff(v)))
    return travel, effort


def infer_command_period(t: np.ndarray, u: np.ndarray) -> float:
    """The sample grid of a held command: the shortest time between two changes of u.

    Falls back to the median sample step when u changes fewer than twice.
    """
    ok = np.isfinite(u)
    tv, uv = t[ok], u[ok]
    dt = float(np.median(np.diff(t)))
    changes = tv[1:][uv[1:] != uv[:-1]]
    if len(changes) < 2:
        return dt
    gaps = np.diff(changes)
    gaps = gaps[gaps > 0.5 * dt]
    if not len(gaps):
        return dt
    # whole number of samples, so float noise of the time stamps does not matter
    return float(max(1, round(float(gaps.min()) / dt)) * dt)


def _on_grid(t: np.ndarray, u: np.ndarray, period: float) -> np.ndarray:
    """Indices of the valid samples of u on the grid t_ref + j·period (t_ref: first change)."""
    ok = np.nonzero(np.isfinite(u))[0]
    if len(ok) < 2:
        return ok
    uv = u[ok]
    ch = np.nonzero(uv[1:] != uv[:-1])[0]
    t_ref = t[ok[ch[0] + 1]] if len(ch) else t[ok[0]]
    x = (t[ok] - t_ref) / period
    tol = 0.25 * float(np.median(np.diff(t))) / period
    return ok[np.abs(x - np.round(x)) <= tol]


@dataclass(frozen=True)
class _Run:
    """What every window of one run shares: the columns, the hold weights, the segments'
    sample owners and the actuator sums per segment."""

    t: np.ndarray
    r: np.ndarray
    p: np.ndarray
    col: dict[str, np.ndarray]  #: p_bit and every optional column (NaN where missing)
    w: np.ndarray  #: zero-order hold weights t_{k+1} − t_k, 0 for the last sample
    travel: dict[str, np.ndarray]  #: Σ|Δx| per segment, for x = u_c, z_c
    effort: dict[str, np.ndarray]  #: Σ|Δv| per segment, for x = u_c, z_c
    missing: list[str]


def _actuator_sums(t: np.ndarray, u: np.ndarray, z: np.ndarray, owner: np.ndarray,
                   n_seg: int, command_period: float
                   ) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Travel and effort of u_c and z_c per segment (they need samples across segment
    boundaries): u_c's travel on its valid samples, its effort on its own grid, z_c's both on
    the sample grid."""
    ui = _on_grid(t, u, command_period)
    u_idx = np.nonzero(np.isfinite(u))[0]
    u_travel, _ = _travel_and_effort(t[u_idx], u[u_idx], owner, u_idx, n_seg)
    _, u_effort = _travel_and_effort(t[ui], u[ui], owner, ui, n_seg)
    zi = np.nonzero(np.isfinite(z))[0]
    z_travel, z_effort = _travel_and_effort(t[zi], z[zi], owner, zi, n_seg)
    return {"u_c": u_travel, "z_c": z_travel}, {"u_c": u_effort, "z_c": z_effort}


def _error_kpis(e: np.ndarray, ts: np.ndarray, ws: np.ndarray, t_start: float, t_end: float,
                ss_window: float | None) -> dict[str, float]:
    """IAE, ISE, ITAE, RMSE, the maximum signed error and the steady-state error of the
    set-point error e (bar) without NaN at the times ts with hold weights ws."""
    if not len(e):
        return dict.fromkeys(("iae", "ise", "itae", "rmse", "max_error",
                              "steady_state_error"), _NAN)
    t_valid = float(ws.sum())
    ise = float(np.sum(e ** 2 * ws))
    span = ss_window if ss_window is not None else 0.1 * (t_end - t_start)
    late = ts >= t_end - span
    return {"iae": float(np.sum(np.abs(e) * ws)), "ise": ise,
            "itae": float(np.sum((ts - t_start) * np.abs(e) * ws)),
            "rmse": math.sqrt(ise / t_valid) if t_valid > 0.0 else _NAN,
            "max_error": float(e[np.argmax(np.abs(e))]),
            "steady_state_error": float(np.mean(e[late])) if late.any() else _NAN}


def _max_abs_diff(a: np.ndarray, b: np.ndarray, scale: float = 1.0) -> tuple[float, int]:
    """(max |a − b|·scale over the samples where both are finite, samples left out)."""
    d = a - b
    good = np.isfinite(d)
    return (float(np.max(np.abs(d[good]))) * scale if good.any() else _NAN,
            int(np.sum(~good)))


def _actuator_kpis(run: _Run, sl: slice, index: int, u_limits: tuple[float, float],
                   limit_tol: float, skipped: dict[str, int]) -> dict[str, float]:
    """Travel, effort, time saturated and the fraction at the limits of a window; records the
    samples left out in ``skipped``. index −1 sums the segments (the whole run)."""
    ws = run.w[sl]
    out: dict[str, float] = {}
    for name in ("u_c", "z_c"):
        ok = np.isfinite(run.col[name][sl])
        skipped[name] = int(np.sum(~ok))
        none = name in run.missing or not ok.any()
        travel, effort = run.travel[name], run.effort[name]
        out[f"{name}_travel"] = _NAN if none else float(
            travel[index] if index >= 0 else travel.sum())
        out[f"{name}_effort"] = _NAN if none else float(
            effort[index] if index >= 0 else effort.sum())
    us, sat = run.col["u_c"][sl], run.col["saturated"][sl]
    u_ok, sat_ok = np.isfinite(us), np.isfinite(sat)
    skipped["saturated"] = int(np.sum(~sat_ok))
    out["time_saturated"] = float(np.sum(ws[sat_ok & (sat > 0.5)])) if sat_ok.any() else _NAN
    t_u = float(np.sum(ws[u_ok]))
    at_lim = u_ok & ((us <= u_limits[0] + limit_tol) | (us >= u_limits[1] - limit_tol))
    out["fraction_at_limits"] = float(np.sum(ws[at_lim])) / t_u if t_u > 0.0 else _NAN
    return out


def _step_kpis(tv: np.ndarray, pv: np.ndarray, t_start: float, step_info: tuple,
               band_fraction: float, band_min: float) -> dict[str, object]:
    """Rise time, time to 90 %, settling, overshoot and the band of a window's step, from
    its valid samples (tv, pv); step_info is (r_before, r_target, step)."""
    r_before, r_target, step = step_info
    out = {"rise_time": _NAN, "time_to_90": _NAN, "settling_time": _NAN, "overshoot": _NAN,
           "settled": False,
           "band": max(band_fraction * abs(step), band_min) if np.isfinite(step) else _NAN}
    if not (np.isfinite(step) and len(pv)):
        return out
    if step != 0.0:
        sign = math.copysign(1.0, step)
        t10 = _first_reach(tv, pv, r_before + 0.1 * step, sign)
        t90_abs = _first_reach(tv, pv, r_before + 0.9 * step, sign)
        out["rise_time"] = t90_abs - t10
        out["time_to_90"] = t90_abs - t_start
        out["overshoot"] = max(0.0, float(np.max(sign * (pv - r_target))))
    band = out["band"]
    if band > 0.0:
        t_in, out["settled"] = _settling(tv, pv - r_target, band)
        out["settling_time"] = t_in - t_start
    else:
        out["settled"] = bool(np.abs(pv[-1] - r_target) <= band)
    return out


def _window(run: _Run, i0: int, i1: int, index: int, cause: str, step_info: tuple, *,
            band_fraction: float, band_min: float, ss_window: float | None,
            u_limits: tuple[float, float], limit_tol: float) -> SegmentKPI:
    """The KPIs of samples [i0, i1) as segment ``index`` (−1: the whole run)."""
    n = len(run.t)
    sl = slice(i0, i1)
    ts, ws = run.t[sl], run.w[sl]
    t_start = float(ts[0])
    t_end = float(run.t[i1]) if i1 < n else float(run.t[-1])
    e = run.p[sl] - run.r[sl]
    ok = np.isfinite(e)
    skipped = {"error": int(np.sum(~ok))}
    errors = _error_kpis(e[ok], ts[ok], ws[ok], t_start, t_end, ss_window)
    max_p_est, skipped["p_bit_est"] = _max_abs_diff(run.col["p_bit_est"][sl], run.p[sl])
    max_q_est, skipped["q_bit_est"] = _max_abs_diff(run.col["q_bit_est"][sl],
                                                    run.col["q_bit"][sl], LPM_PER_M3S)
    actuator = _actuator_kpis(run, sl, index, u_limits, limit_tol, skipped)
    steps = _step_kpis(ts[ok], run.p[sl][ok], t_start, step_info, band_fraction, band_min)
    r_before, r_target, step = step_info
    return SegmentKPI(
        index=index, cause=cause, t_start=t_start, t_end=t_end, n_samples=i1 - i0,
        r_before=r_before, r_target=r_target, step=step, **steps, **errors,
        max_p_est_error=max_p_est, max_q_est_error=max_q_est, **actuator, skipped=skipped)


def _step_info(r: np.ndarray, p: np.ndarray, i: int, i0: int, i1: int,
               initial_step_min: float) -> tuple[float, float, float]:
    """(r_before, r_target, step) of segment i of samples [i0, i1) (SegmentKPI)."""
    r_seg = r[i0:i1][np.isfinite(r[i0:i1])]
    r_target = float(r_seg[-1]) if len(r_seg) else _NAN
    if i == 0:
        p_seg = p[i0:i1][np.isfinite(p[i0:i1])]
        r_before = float(p_seg[0]) if len(p_seg) else _NAN
        if not abs(r_target - r_before) >= initial_step_min:
            r_before = _NAN
    else:
        r_prev = r[:i0][np.isfinite(r[:i0])]
        r_before = float(r_prev[-1]) if len(r_prev) else _NAN
    step = r_target - r_before if np.isfinite(r_before) else 0.0
    if not np.isfinite(r_target):
        step = _NAN
    return r_before, r_target, step


def compute_kpis(data: Mapping[str, np.ndarray], event_times: Iterable[float] = (), *,
                 band_fraction: float = 0.05, band_min: float = 0.0,
                 ss_window: float | None = None, merge_within: float = 1.0,
                 initial_step_min: float = 1.0, u_limits: tuple[float, float] = (0.0, 1.0),
                 limit_tol: float = 1e-9, command_period: float | None = None) -> RunKPI:
    """KPIs of a run per segment and in total (definitions: the module and SegmentKPI).

    data: columns t (s), r, p_bit (bar) required; p_bit_est (bar), q_bit, q_bit_est (m³/s),
    u_c, z_c (opening), saturated (0/1) optional. event_times (s) also start segments.
    band_fraction, band_min (bar): settling band max(band_fraction·|step|, band_min).
    ss_window (s): window of the steady-state error (default: the last 10 % of the segment).
    merge_within (s): boundaries this close join the previous boundary.
    initial_step_min (bar): the first segment counts as a step from the initial p_bit to its
    set-point when they differ by at least this (the paper's runs start at 320 bar with r = 340).
    u_limits, limit_tol: command limits of fraction_at_limits.
    command_period (s): the grid of u_c for u_c_effort (default: inferred from its changes).
    """
    if not (band_fraction >= 0.0 and math.isfinite(band_fraction)):
        raise ValueError(f"band_fraction must be >= 0, got {band_fraction}")
    if not (band_min >= 0.0 and math.isfinite(band_min)):
        raise ValueError(f"band_min must be >= 0 bar, got {band_min}")
    if ss_window is not None and not ss_window > 0.0:
        raise ValueError(f"ss_window must be positive, got {ss_window}")
    if command_period is not None and not command_period > 0.0:
        raise ValueError(f"command_period must be positive, got {command_period}")
    cols, missing = _columns(data)
    events = [float(te) for te in event_times]
    t, r, p = cols["t"], cols["r"], cols["p_bit"]
    n = len(t)
    nan_col = np.full(n, _NAN)
    col = {"p_bit": p, **{c: cols.get(c, nan_col) for c in OPTIONAL_COLUMNS}}

    starts = segment_starts(t, r, events, merge_within)
    n_seg = len(starts)
    bounds = [k for k, _ in starts] + [n]
    owner = np.repeat(np.arange(n_seg), np.diff(bounds))
    u = col["u_c"]
    if command_period is None:
        command_period = infer_command_period(t, u) if np.isfinite(u).any() else \
            float(np.median(np.diff(t)))
    travel, effort = _actuator_sums(t, u, col["z_c"], owner, n_seg, command_period)
    run = _Run(t, r, p, col, np.append(np.diff(t), 0.0), travel, effort, missing)
    settings = {"band_fraction": band_fraction, "band_min": band_min, "ss_window": ss_window,
                "u_limits": u_limits, "limit_tol": limit_tol}

    segments = [_window(run, i0, bounds[i + 1], i, cause,
                        _step_info(r, p, i, i0, bounds[i + 1], initial_step_min), **settings)
                for i, (i0, cause) in enumerate(starts)]
    total = _window(run, 0, n, -1, "total", (_NAN, _NAN, _NAN), **settings)
    return RunKPI(segments=segments, total=total, band_fraction=band_fraction,
                  band_min=band_min, command_period=float(command_period),
                  u_limits=(float(u_limits[0]), float(u_limits[1])), event_times=events,
                  boundaries=[float(t[k]) for k, _ in starts], missing_columns=missing)
