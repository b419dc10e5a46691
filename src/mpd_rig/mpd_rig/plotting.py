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
