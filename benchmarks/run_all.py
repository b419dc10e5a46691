"""Run every benchmark, print one table with the machine description, write latest.json.

``python benchmarks/run_all.py [--only offline,lockstep,...] [--out FILE]`` (scripts/bench.sh
sets up the environment first). Each benchmark runs as its own process (progress on
stderr); a benchmark that fails is reported as an ``<name>.error`` figure and makes the exit
status 1, the others still run. Missed targets are not errors: the notes say so.
JSON: ``{"date": ..., "machine": {...}, "figures": {name: {"value", "unit", "note"}}}``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from collections import deque
from pathlib import Path

from benchlib import BENCH, RESULTS, ROOT, RUNS, figure, fmt_value, machine, now_iso, table

BENCHMARKS = {
    "offline": "bench_offline.py",
    "lockstep": "bench_lockstep.py",
    "free_scale": "bench_free_scale.py",
    "latency": "bench_latency.py",
    "cpu": "bench_cpu.py",
    "recorder": "bench_recorder.py",
    "montecarlo": "bench_montecarlo.py",
}


def git_state() -> str:
    def git(*args: str) -> str:
        try:
            return subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True,
                                  check=True, timeout=10).stdout.strip()
        except (OSError, subprocess.SubprocessError):
            return ""

    head = git("rev-parse", "--short", "HEAD") or "unknown"
    dirty = git("status", "--porcelain", "--", "src", "config")
    return head + (" + uncommitted changes in src/ or config/" if dirty else "")


def run_one(name: str, script: str, parts: Path) -> tuple[dict, str | None, float]:
    """Run one benchmark script; its figures, an error text (or None), its wall time."""
    out = parts / f"{name}.json"
    out.unlink(missing_ok=True)
    t0 = time.monotonic()
    proc = subprocess.Popen([sys.executable, str(BENCH / script), "--json", str(out)],
                            cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True)
    tail: deque[str] = deque(maxlen=15)
    assert proc.stderr is not None
    for line in proc.stderr:
        sys.stderr.write(line)
        tail.append(line.rstrip())
    code = proc.wait()
    wall = time.monotonic() - t0
    figs = json.loads(out.read_text()) if out.exists() else {}
    error = None
    if code != 0:
        last = [t for t in tail if t.strip()]
        error = f"exit {code}: " + " | ".join(last[-3:])
    return figs, error, wall


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--only", type=lambda s: [x.strip() for x in s.split(",") if x.strip()],
                   default=list(BENCHMARKS), help=f"subset of {','.join(BENCHMARKS)}")
    p.add_argument("--out", type=Path, default=RESULTS / "latest.json")
    args = p.parse_args()
    unknown = [n for n in args.only if n not in BENCHMARKS]
    if unknown:
        p.error(f"unknown benchmark(s) {unknown}; known: {', '.join(BENCHMARKS)}")

    date = now_iso()
    mach = machine()
    mach["load_at_start"] = mach.pop("loadavg_1_5_15")
    mach["code"] = git_state()
    parts = RUNS / "parts"
    parts.mkdir(parents=True, exist_ok=True)
    t0 = time.monotonic()
    figures: dict = {}
    errors = []
    for name in args.only:
        print(f"[bench] ===== {name} =====", file=sys.stderr, flush=True)
        figs, error, wall = run_one(name, BENCHMARKS[name], parts)
        figures.update(figs)
        if error:
            errors.append(name)
            figure(figures, f"{name}.error", None, "", error)
        print(f"[bench] {name}: {wall:.1f} s{' (FAILED)' if error else ''}", file=sys.stderr,
              flush=True)
    total = time.monotonic() - t0
    figure(figures, "bench.total_runtime", total, "s",
           "all benchmarks above, this run" + (f"; FAILED: {', '.join(errors)}"
                                               if errors else ""))
    mach["load_at_end"] = machine()["loadavg_1_5_15"]

    print()
    print(f"MPD rig benchmarks, {date}")
    print(f"machine: {mach['cpu']}, {mach['cores']} cores, {mach['implementation']} "
          f"{mach['python']}, {mach['os']}")
    print(f"load average (1/5/15 min): at start {mach['load_at_start']}, at end "
          f"{mach['load_at_end']} (machine shared: figures are noisy)")
    print(f"code: {mach['code']}")
    print()
    print(table(figures))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    doc = {"date": date, "machine": mach, "figures": figures}
    args.out.write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")
    print()
    print(f"wrote {args.out.relative_to(ROOT) if args.out.is_relative_to(ROOT) else args.out}"
          f" ({len(figures)} figures, total {fmt_value(total)} s)")
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
