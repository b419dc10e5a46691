"""Run a rig node under cProfile and write its profile when it exits.

``python profile_node.py OUT_PREFIX plant|estimator|controller|monitor|recorder [args ...]``
writes ``OUT_PREFIX.prof`` (pstats) and ``OUT_PREFIX.txt`` (the 25 functions with the most
cumulative and the most own time). The profiler's clock is the main thread's CPU time
(``time.thread_time``, s): time spent blocked (waiting in the executor for a message, for
acknowledgements, preempted by other processes) does not count, so the figures show where
the thread's CPU goes; the middleware's own threads are not profiled. Benchmark use only: the
installed node's code, parameters and shutdown are unchanged; only the profiler is around
its main().
"""

from __future__ import annotations

import cProfile
import importlib
import io
import pstats
import sys
import time

_MAINS = {"plant": "mpd_plant_sim.node", "estimator": "mpd_estimator.node",
          "controller": "mpd_l1_controller.node", "monitor": "mpd_rig.observers.monitor",
          "recorder": "mpd_rig.observers.recorder"}


def report(profile: cProfile.Profile, limit: int = 25) -> str:
    """The profile's top functions by cumulative and by own time, as text."""
    out = io.StringIO()
    stats = pstats.Stats(profile, stream=out)
    stats.sort_stats("cumulative").print_stats(limit)
    stats.sort_stats("tottime").print_stats(limit)
    return out.getvalue()


def main() -> int:
    if len(sys.argv) < 3 or sys.argv[2] not in _MAINS:
        print(f"usage: profile_node.py OUT_PREFIX {{{','.join(_MAINS)}}} [args ...]",
              file=sys.stderr)
        return 2
    prefix, name = sys.argv[1], sys.argv[2]
    module = importlib.import_module(_MAINS[name])
    args = sys.argv[3:]
    sys.argv = [f"{name}_node", *args]
    profile = cProfile.Profile(time.thread_time)
    try:
        code = profile.runcall(module.main, args if name in ("monitor", "recorder") else None)
    finally:
        profile.dump_stats(f"{prefix}.prof")
        with open(f"{prefix}.txt", "w", encoding="utf-8") as f:
            f.write(report(profile))
    return code


if __name__ == "__main__":
    sys.exit(main())
