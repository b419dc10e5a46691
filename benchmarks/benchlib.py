"""Shared helpers of the benchmark scripts: figures, machine description, rig runs, /proc CPU.

Every benchmark script builds a list of figures ``{name: {"value", "unit", "note"}}``, prints
them as a table and, with ``--json PATH``, writes them for ``run_all.py`` to collect. They are
measurements, not tests: a script exits non-zero only when something breaks (a node dies,
a run times out), never because a target was missed (that is said in the figure's note).
"""

from __future__ import annotations

import argparse
import datetime
import itertools
import json
import math
import os
import platform
import re
import statistics
import sys
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BENCH = ROOT / "benchmarks"
RESULTS = BENCH / "results"
RUNS = RESULTS / "runs"  # rig work folders (logs, CSVs) of the last benchmark run

Figures = dict[str, dict[str, object]]

# ----- figures -------------------------------------------------------------------------------


def figure(figs: Figures, name: str, value: float | int | str | None, unit: str,
           note: str = "") -> None:
    """Add one figure; NaN/inf become None (JSON has no NaN)."""
    if isinstance(value, float) and not math.isfinite(value):
        value = None
    figs[name] = {"value": value, "unit": unit, "note": note}


def fmt_value(value: object) -> str:
    """A figure's value for the table: 4 significant digits for floats."""
    if value is None:
        return "n/a"
    if isinstance(value, float):
        if value != 0.0 and (abs(value) >= 1e6 or abs(value) < 1e-3):
            return f"{value:.3e}"
        return f"{value:.4g}"
    return str(value)


def table(figs: Figures) -> str:
    """The figures as an aligned text table (notes on the same line)."""
    if not figs:
        return "(no figures)"
    w = max(len(n) for n in figs)
    lines = [f"{'figure':<{w}}  {'value':>10}  {'unit':<10}  note",
             f"{'-' * w}  {'-' * 10}  {'-' * 10}  {'-' * 40}"]
    for name, f in figs.items():
        lines.append(f"{name:<{w}}  {fmt_value(f['value']):>10}  {str(f['unit']):<10}  "
                     f"{f['note']}")
    return "\n".join(lines)


def parser(description: str) -> argparse.ArgumentParser:
    """Argument parser with the common ``--json`` option."""
    p = argparse.ArgumentParser(description=description)
    p.add_argument("--json", type=Path, help="also write the figures to this JSON file")
    return p


def emit(figs: Figures, json_path: Path | None) -> None:
    """Print the figures; write them as JSON if asked."""
    print(table(figs), flush=True)
    if json_path is not None:
        json_path.parent.mkdir(parents=True, exist_ok=True)
        json_path.write_text(json.dumps(figs, indent=2) + "\n", encoding="utf-8")


def log(msg: str) -> None:
    """A progress line on stderr (the figures go to stdout)."""
    print(f"[bench] {msg}", file=sys.stderr, flush=True)


def median(values: Sequence[float]) -> float:
    return statistics.median(values) if values else math.nan


def percentile(values: Sequence[float], q: float) -> float:
    """Linear-interpolation percentile (q in 0..100), NaN when empty."""
    if not values:
        return math.nan
    v = sorted(values)
    pos = (len(v) - 1) * q / 100.0
    lo = math.floor(pos)
    hi = min(lo + 1, len(v) - 1)
    return v[lo] + (v[hi] - v[lo]) * (pos - lo)


# ----- machine -------------------------------------------------------------------------------


def machine() -> dict[str, object]:
    """CPU model, cores, python, OS and load average now."""
    model = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        load = [float(x) for x in Path("/proc/loadavg").read_text().split()[:3]]
    except OSError:
        load = []
    return {
        "cpu": model,
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "implementation": platform.python_implementation(),
        "os": f"{platform.system()} {platform.release()}",
        "loadavg_1_5_15": load,
    }


def now_iso() -> str:
    return datetime.datetime.now(datetime.UTC).astimezone().isoformat(timespec="seconds")


# ----- rig runs ------------------------------------------------------------------------------

# Domains 201..232 (the highest Fast DDS allows): the test suite uses 1..200, so a benchmark
# never shares a domain with a test run of the other engineer on this machine.
_DOMAIN_LO, _DOMAIN_N = 201, 32
_domains = itertools.count(int(os.environ.get("MPD_BENCH_DOMAIN_OFFSET", os.getpid())))


def next_domain() -> int:
    """A fresh ROS_DOMAIN_ID for the next run (cycles through 201..232)."""
    return _DOMAIN_LO + next(_domains) % _DOMAIN_N


def run_dir(name: str) -> Path:
    """An empty work folder ``results/runs/NAME`` for one rig run."""
    path = RUNS / name
    if path.exists():
        for p in sorted(path.rglob("*"), reverse=True):
            p.unlink() if p.is_file() or p.is_symlink() else p.rmdir()
    path.mkdir(parents=True, exist_ok=True)
    return path


_LOG_LINE = re.compile(r"^\[(?P<level>[A-Z]+)\] \[(?P<t>\d+\.\d+)\] \[(?P<node>[^\]]+)\]: "
                       r"(?P<msg>.*)$")


def log_time(text: str, contains: str) -> float | None:
    """Epoch time of the first ``[LEVEL] [epoch] [node]: ...`` line containing ``contains``."""
    for line in text.splitlines():
        m = _LOG_LINE.match(line)
        if m and contains in m["msg"]:
            return float(m["t"])
    return None


def run_window(plant_log: str) -> float:
    """Wall seconds from the plant's 'starting time' to its 'duration ... reached' line."""
    t0 = log_time(plant_log, "all nodes matched: starting time")
    t1 = log_time(plant_log, "reached")
    if t0 is None or t1 is None:
        raise RuntimeError("plant log lacks the start or end line:\n" + plant_log[-2000:])
    return t1 - t0


def log_issues(rig, names: Iterable[str] | None = None) -> list[str]:
    """Every WARN/ERROR line (and Python tracebacks) in the rig's logs, prefixed by process."""
    out = []
    for name in names or list(rig.procs):
        for line in rig.log(name).splitlines():
            if line.startswith(("[WARN]", "[ERROR]", "[FATAL]", "Traceback")) or (
                    "Error" in line and not line.startswith("[INFO]")):
                out.append(f"{name}: {line.strip()[:200]}")
    return out


def issues_note(issues: Sequence[str], limit: int = 3) -> str:
    """Short text for a note: how many log issues, and the first few."""
    if not issues:
        return ""
    uniq = list(dict.fromkeys(re.sub(r"\[\d+\.\d+\] ", "", i) for i in issues))
    more = f" (+{len(uniq) - limit} more)" if len(uniq) > limit else ""
    return f"; LOG ISSUES ({len(issues)}): " + " | ".join(uniq[:limit]) + more


def check_exit(rig, name: str, code: int) -> None:
    """Raise with the log tail when a process did not exit 0."""
    if code != 0:
        raise RuntimeError(f"{name} exited with {code}; log tail:\n{rig.log(name)[-3000:]}")


def wait_or_dump(rig, name: str, timeout: float) -> int | None:
    """Wait for a process; if it hangs, save its threads' C stacks (gdb) and return None.

    The stacks go to ``<workdir>/<name>_hang_gdb.txt`` (when gdb is installed); the caller
    decides whether the run is still usable. The process is left for ``stop_all``.
    """
    import shutil
    import subprocess

    try:
        return rig.wait(name, timeout)
    except TimeoutError:
        pid = rig.procs[name].pid
        gdb = shutil.which("gdb")
        if gdb:
            try:
                out = subprocess.run([gdb, "-p", str(pid), "-batch", "-ex",
                                      "thread apply all bt"], capture_output=True, text=True,
                                     timeout=60)
                (rig.workdir / f"{name}_hang_gdb.txt").write_text(out.stdout + out.stderr)
            except (OSError, subprocess.TimeoutExpired):
                pass
        return None


def check_alive(rig, names: Iterable[str]) -> None:
    for name in names:
        if not rig.alive(name):
            raise RuntimeError(f"{name} died during the run; log tail:\n{rig.log(name)[-3000:]}")


# ----- CPU of processes from /proc -------------------------------------------------------------

_TICK = os.sysconf("SC_CLK_TCK")


def cpu_seconds(pid: int) -> float | None:
    """utime + stime of a process (all its threads) in seconds, None once it is gone."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    fields = stat[stat.rindex(")") + 2:].split()  # after "pid (comm) "
    state = fields[0]
    if state in ("Z", "X"):  # exited, not reaped yet: counters are final but treat as gone
        return None
    return (int(fields[11]) + int(fields[12])) / _TICK  # fields 14, 15 of proc(5)


def machine_busy_seconds() -> float:
    """CPU seconds the whole machine has been busy (all cores; /proc/stat, not idle/iowait)."""
    try:
        fields = Path("/proc/stat").read_text().splitlines()[0].split()[1:]
    except OSError:
        return math.nan
    ticks = [int(x) for x in fields[:8]]  # user nice system idle iowait irq softirq steal
    return (sum(ticks) - ticks[3] - ticks[4]) / _TICK


@dataclass
class CpuSample:
    t: float
    cpu: dict[str, float | None]
    running: bool  # the plant had logged 'starting time' at this sample
    busy: float  # machine_busy_seconds()


@dataclass
class CpuPoller:
    """Samples utime+stime of the rig's processes every ``period`` while waiting for one."""

    rig: object
    names: Sequence[str]
    period: float = 0.2
    samples: list[CpuSample] = field(default_factory=list)

    def sample(self) -> CpuSample:
        started = "starting time" in self.rig.log("plant")
        s = CpuSample(time.monotonic(), {n: cpu_seconds(self.rig.procs[n].pid)
                                         for n in self.names}, started, machine_busy_seconds())
        self.samples.append(s)
        return s

    def wait(self, name: str, timeout: float) -> int:
        """Poll until process ``name`` exits (TimeoutError after ``timeout``); its exit code."""
        deadline = time.monotonic() + timeout
        proc = self.rig.procs[name]
        while proc.poll() is None:
            if time.monotonic() > deadline:
                raise TimeoutError(f"{name} still running after {timeout} s; log tail:\n"
                                   f"{self.rig.log(name)[-2000:]}")
            self.sample()
            time.sleep(self.period)
        return proc.wait()

    def _window(self) -> tuple[CpuSample, CpuSample] | None:
        run = [s for s in self.samples if s.running and all(v is not None
                                                           for v in s.cpu.values())]
        return (run[0], run[-1]) if len(run) >= 2 else None

    def shares(self) -> tuple[dict[str, float], float]:
        """CPU share of each process (fraction of one core) over the running window.

        The window runs from the first sample after the plant logged 'starting time' to the
        last sample at which every process was still alive (so start-up imports and
        discovery are not counted). Also returns the window's wall length.
        """
        w = self._window()
        if w is None:
            return {n: math.nan for n in self.names}, 0.0
        a, b = w
        wall = b.t - a.t
        return {n: (b.cpu[n] - a.cpu[n]) / wall for n in self.names}, wall

    def other_load(self) -> float:
        """Cores busy with everything but these processes over the running window.

        Other users of the machine, this benchmark's parent, the kernel: the noise indicator.
        """
        w = self._window()
        if w is None:
            return math.nan
        a, b = w
        ours = sum(b.cpu[n] - a.cpu[n] for n in self.names)
        return max(0.0, (b.busy - a.busy - ours) / (b.t - a.t))


# ----- executables -----------------------------------------------------------------------------


def node_argv(rig, node: str, executor: str = "events", profile: Path | None = None
              ) -> list[str]:
    """Command line of a rig node; ``executor='single'`` runs it under st_node.py;
    ``profile`` (a path prefix) runs it under cProfile (profile_node.py)."""
    from mpd_rig.launcher import executable

    args = rig._node_args(node)  # the launcher's own parameter assembly
    if profile is not None:
        return [sys.executable, str(BENCH / "profile_node.py"), str(profile), node, *args]
    if executor == "events":
        return [executable(f"{node}_node"), *args]
    return [sys.executable, str(BENCH / "st_node.py"), node, *args]

