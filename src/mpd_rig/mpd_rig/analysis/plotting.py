"""Paper-style figures of a run: p_bit, p̄_bit and r; q_bit and q̄_bit; u_c and z_c."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path

import numpy as np
from mpd_common.units import m3s_to_lpm


def plot_run(path: str | Path, data: Mapping[str, np.ndarray], title: str = "",
             event_times: Iterable[float] = ()) -> None:
    """Render the three paper panels to a PNG file; events are marked by dotted lines."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = data["t"]
    fig, axes = plt.subplots(3, 1, figsize=(9, 9), sharex=True, constrained_layout=True)
    ax = axes[0]
    ax.plot(t, data["p_bit"], label="p_bit")
    ax.plot(t, data["p_bit_est"], "--", label="p̄_bit (estimate)")
    ax.plot(t, data["r"], ":", color="k", label="r")
    ax.set_ylabel("pressure (barg)")
    ax.legend(loc="lower right")
    ax = axes[1]
    ax.plot(t, m3s_to_lpm(data["q_bit"]), label="q_bit")
    ax.plot(t, m3s_to_lpm(data["q_bit_est"]), "--", label="q̄_bit (estimate)")
    ax.set_ylabel("flow (l/min)")
    ax.legend(loc="lower right")
    ax = axes[2]
    ax.plot(t, data["u_c"], label="u_c (command)")
    ax.plot(t, data["z_c"], "--", label="z_c (opening)")
    ax.set_ylabel("choke opening")
    ax.set_xlabel("time (s)")
    ax.set_ylim(-0.02, 1.02)
    ax.legend(loc="upper right")
    for ax in axes:
        ax.grid(True, alpha=0.4)
        for te in event_times:
            ax.axvline(te, color="grey", linestyle=":", linewidth=1)
    if title:
        fig.suptitle(title)
    fig.savefig(path, dpi=100)
    plt.close(fig)


def plot_profiles(path: str | Path, profiles: Mapping[str, np.ndarray], title: str = "",
                  snapshots: int = 6) -> None:
    """The distributed plant's pressures along the well: profiles at a few times (left) and
    the change from the first sample along the circulation path over time (right)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = profiles["t"]
    fig, (left, right) = plt.subplots(1, 2, figsize=(13, 6), constrained_layout=True)
    for k in np.unique(np.linspace(0, len(t) - 1, snapshots).round().astype(int)):
        line, = left.plot(profiles["p_d"][k], profiles["x_p_d"], label=f"t = {t[k]:.1f} s")
        left.plot(profiles["p_a"][k], profiles["x_p_a"], "--", color=line.get_color())
    left.invert_yaxis()
    left.set_xlabel("pressure (barg): drill string solid, annulus dashed")
    left.set_ylabel("measured depth (m)")
    left.legend(loc="lower left", fontsize=8)
    left.grid(True, alpha=0.4)
    x_d, x_a = profiles["x_p_d"], profiles["x_p_a"]
    path_x = np.concatenate((x_d, x_d[-1] + (x_a[0] - x_a[1:])))  # pump, bit, choke
    p = np.concatenate((profiles["p_d"], profiles["p_a"][:, 1:]), axis=1)
    change = p - p[0]
    top = max(float(np.abs(change).max()), 1e-9)
    image = right.pcolormesh(t, path_x, change.T, cmap="RdBu_r", vmin=-top, vmax=top,
                             shading="nearest")
    right.axhline(x_d[-1], color="k", linewidth=0.8, linestyle=":")
    right.invert_yaxis()
    right.set_xlabel("time (s)")
    right.set_ylabel("along the flow path (m): pump at 0, bit dotted, choke at the end")
    fig.colorbar(image, ax=right, label="pressure change from the first sample (bar)")
    if title:
        fig.suptitle(title)
    fig.savefig(path, dpi=100)
    plt.close(fig)
