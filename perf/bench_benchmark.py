"""The seven-test benchmark's own cost: wall time of ``mpd-benchmark`` for one controller,
offline (ours, L1) and in the ROS rig in lock-step (the example controller node).

Targets: under 5 minutes offline, under 15 minutes in lock-step, on this machine.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time

from benchlib import ROOT, emit, figure, log, parser

TARGETS = {"offline": 300.0, "lockstep": 900.0}


def timed(controller: str, out: str) -> float:
    """Wall seconds of one ``mpd-benchmark`` run over all seven tests (error if it fails)."""
    t0 = time.perf_counter()
    run = subprocess.run([os.path.join(sys.prefix, "lib", "mpd_rig", "mpd-benchmark"),
                          "--controller", controller, "--out", out],
                         capture_output=True, text=True, timeout=3600)
    if run.returncode != 0:
        raise RuntimeError(f"mpd-benchmark {controller} failed:\n{run.stderr[-2000:]}")
    return time.perf_counter() - t0


def measure() -> dict:
    figs: dict = {}
    example = f"example={sys.executable} {ROOT / 'examples' / 'pi_controller.py'}"
    with tempfile.TemporaryDirectory() as tmp:
        for kind, controller in (("offline", "l1"), ("lockstep", example)):
            log(f"benchmark: mpd-benchmark --controller {controller.split('=')[0]} "
                f"({kind}) ...")
            wall = timed(controller, os.path.join(tmp, kind))
            target = TARGETS[kind]
            verdict = "target met" if wall < target else "TARGET MISSED"
            figure(figs, f"benchmark.seven_tests.{kind}", wall, "s",
                   f"all seven tests (T1-T7), one controller ({controller.split('=')[0]}); "
                   f"target < {target:g} s: {verdict}")
    return figs


def main() -> int:
    args = parser(__doc__.splitlines()[0]).parse_args()
    emit(measure(), args.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
