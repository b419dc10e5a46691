"""Run every script of the speed suite, print one table with the machine description, write
latest.json.

``python perf/run_all.py [--only offline,lockstep,...] [--out FILE]`` (scripts/bench.sh
sets up the environment first). Each script runs as its own process (progress on
stderr); a script that fails is reported as an ``<name>.error`` figure and makes the exit
status 1, the others still run. Missed targets are not errors: the notes say so.
JSON: ``{"date": ..., "machine": {...}, "figures": {name: {"value", "unit", "note"}}}``.

A/B: ``--baseline DIR`` (a built checkout of other code, e.g. of the landed code, with its own
.venv) or ``--baseline-ref REF`` (makes one: ``git worktree add --detach build/baseline-REF``,
reused while it holds REF's commit, set up by its own scripts/setup_env.sh) passes
``--baseline DIR`` to the scripts of AB (lock-step, free-running scale, latency, CPU,
start-up).
Each of them runs this checkout's script logic on both rigs, run by run alternately (see
benchlib.run_on): the baseline's own benchmark scripts are not used, since they measure other
things (e.g. its lock-step benchmark ran without the observers, 100 s); only its installed
launcher, nodes and config are. Its figures come as ``NAME.baseline``, printed beside
``NAME`` with the ratio.
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import time
from collections import deque
from pathlib import Path

from benchlib import (
    BENCH,
    RESULTS,
    ROOT,
    RUNS,
    checked_baseline,
    figure,
    fmt_value,
    foreign_env,
    machine,
    now_iso,
    table,
)

BENCHMARKS = {
    "offline": "bench_offline.py",
    "lockstep": "bench_lockstep.py",
    "free_scale": "bench_free_scale.py",
    "latency": "bench_latency.py",
    "cpu": "bench_cpu.py",
    "recorder": "bench_recorder.py",
    "startup": "bench_startup.py",
    "montecarlo": "bench_montecarlo.py",
    "benchmark": "bench_benchmark.py",
}
#: run only when named in --only (long)
OPTIONAL = {
    "soak": "bench_soak.py",
    "designs": "bench_l1_designs.py",
    "search": "search_l1_designs.py",
    "live": "bench_lockstep.py",
}
#: optional names that run a script with arguments of their own, and keep only the figures
#: under a prefix (the live view's cost: the lock-step runs with and without it, of which the
#: speed figures stay those of ``lockstep``, measured without it)
VARIANTS = {"live": (["--live", "--no-profile", "--repeats", "3"], "lockstep.live.")}
#: the scripts that take --baseline
AB = ("lockstep", "free_scale", "latency", "cpu", "startup")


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


def run_one(name: str, script: str, parts: Path, extra: list[str]
            ) -> tuple[dict, str | None, float]:
    """Run one benchmark script (with the arguments ``extra``); its figures, an error text
    (or None), its wall time."""
    out = parts / f"{name}.json"
    out.unlink(missing_ok=True)
    t0 = time.monotonic()
    proc = subprocess.Popen([sys.executable, str(BENCH / script), "--json", str(out), *extra],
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


def git_out(*args: str, cwd: Path = ROOT) -> str:
    """The output of a git command; SystemExit with its error if it fails."""
    proc = subprocess.run(["git", *args], cwd=cwd, capture_output=True, text=True, timeout=120)
    if proc.returncode != 0:
        raise SystemExit(f"git {' '.join(args)} failed: {proc.stderr.strip()}")
    return proc.stdout.strip()


def make_baseline(ref: str) -> Path:
    """A built checkout of git ``ref``: build/baseline-<ref> (a detached worktree, reused
    while it holds ref's commit), set up by its own scripts/setup_env.sh (network for PyPI
    on the first run)."""
    commit = git_out("rev-parse", "--verify", f"{ref}^{{commit}}")
    path = ROOT / "build" / f"baseline-{re.sub(r'[^A-Za-z0-9._-]', '-', ref)}"
    if path.exists():
        head = git_out("rev-parse", "HEAD", cwd=path)
        if head != commit:
            raise SystemExit(f"{path} holds {head[:10]}, not {ref} = {commit[:10]}; remove it "
                             f"(git worktree remove --force {path}) to make it again")
        print(f"[bench] baseline {ref}: reusing {path}", file=sys.stderr, flush=True)
    else:
        print(f"[bench] baseline {ref}: git worktree add {path}", file=sys.stderr, flush=True)
        git_out("worktree", "add", "--detach", str(path), commit)
    print(f"[bench] baseline {ref}: {path}/scripts/setup_env.sh ...", file=sys.stderr,
          flush=True)
    code = subprocess.run(["bash", str(path / "scripts" / "setup_env.sh")], cwd=path,
                          env=foreign_env(), stdout=sys.stderr).returncode
    if code != 0:
        raise SystemExit(f"{path}/scripts/setup_env.sh failed with exit {code}")
    return path


def describe_baseline(path: Path) -> str:
    """'DIR at COMMIT' (+ a note when its src/ or config/ differ from that commit)."""
    head = git_out("rev-parse", "--short", "HEAD", cwd=path)
    dirty = git_out("status", "--porcelain", "--", "src", "config", cwd=path)
    return f"{path} at {head}" + (" + uncommitted changes in src/ or config/" if dirty else "")


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--only", type=lambda s: [x.strip() for x in s.split(",") if x.strip()],
                   default=list(BENCHMARKS), help=f"subset of {','.join(BENCHMARKS)} "
                   f"(default: all of them), or of the optional {','.join(OPTIONAL)}")
    p.add_argument("--out", type=Path, default=RESULTS / "latest.json")
    base = p.add_mutually_exclusive_group()
    base.add_argument("--baseline", type=Path, metavar="DIR",
                      help=f"A/B: also run {','.join(AB)} on the rig built in DIR")
    base.add_argument("--baseline-ref", metavar="REF",
                      help="A/B against git REF: build/baseline-REF (worktree + setup_env.sh)")
    args = p.parse_args()
    scripts = BENCHMARKS | OPTIONAL
    unknown = [n for n in args.only if n not in scripts]
    if unknown:
        p.error(f"unknown benchmark(s) {unknown}; known: {', '.join(scripts)}")

    baseline = make_baseline(args.baseline_ref) if args.baseline_ref else args.baseline
    if baseline:
        baseline = checked_baseline(baseline)
    date = now_iso()
    mach = machine()
    mach["load_at_start"] = mach.pop("loadavg_1_5_15")
    mach["code"] = git_state()
    if baseline:
        mach["baseline"] = describe_baseline(baseline)
    parts = RUNS / "parts"
    parts.mkdir(parents=True, exist_ok=True)
    t0 = time.monotonic()
    figures: dict = {}
    errors = []
    for name in args.only:
        print(f"[bench] ===== {name} =====", file=sys.stderr, flush=True)
        extra, prefix = VARIANTS.get(name, ([], ""))
        if baseline and name in AB:
            extra = [*extra, "--baseline", str(baseline)]
        figs, error, wall = run_one(name, scripts[name], parts, extra)
        figures.update({k: v for k, v in figs.items() if k.startswith(prefix)})
        if error:
            errors.append(name)
            figure(figures, f"{name}.error", None, "", error)
        print(f"[bench] {name}: {wall:.1f} s{' (FAILED)' if error else ''}", file=sys.stderr,
              flush=True)
    total = time.monotonic() - t0
    figure(figures, "bench.total_runtime", total, "s",
           "all scripts above, this run" + (f"; FAILED: {', '.join(errors)}"
                                               if errors else ""))
    mach["load_at_end"] = machine()["loadavg_1_5_15"]

    print()
    print(f"MPD rig speed suite (perf/), {date}")
    print(f"machine: {mach['cpu']}, {mach['cores']} cores, {mach['implementation']} "
          f"{mach['python']}, {mach['os']}")
    print(f"load average (1/5/15 min): at start {mach['load_at_start']}, at end "
          f"{mach['load_at_end']} (machine shared: figures are noisy)")
    print(f"code: {mach['code']}")
    if baseline:
        print(f"baseline: {mach['baseline']} (figures NAME.baseline; ratio = NAME / baseline)")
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
