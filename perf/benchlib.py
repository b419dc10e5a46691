"""Shared helpers of the speed suite's scripts: figures, machine description, rig runs, /proc CPU.

Every script builds a list of figures ``{name: {"value", "unit", "note"}}``, prints
them as a table and, with ``--json PATH``, writes them for ``run_all.py`` to collect. They are
measurements, not tests: a script exits non-zero only when something breaks (a node dies,
a run times out), never because a target was missed (that is said in the figure's note).

A/B against a baseline (``--baseline DIR``, a built checkout of other code with its own
``.venv``): the benchmark runs each of its rig runs twice, on this checkout's installed rig
(in this process) and on the baseline's (the same script and function, started by
:func:`run_on` under the baseline's python and environment, so the baseline's launcher,
nodes and config are used with this checkout's measurement logic), alternating A, B, A, B so
both share the machine's conditions. The baseline's figures are named ``NAME.baseline``; the
table prints them beside this checkout's, with the ratio this / baseline.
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
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BENCH = ROOT / "perf"
RESULTS = BENCH / "results"
RUNS = RESULTS / "runs"  # rig work folders (logs, CSVs) of the last benchmark run

Figures = dict[str, dict[str, object]]
BASELINE = ".baseline"  # suffix of a baseline's figure names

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


def ratio(value: object, base: object) -> str:
    """``value / base`` for the table, '' when either is not a number or base is 0."""
    numbers = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in (value, base))
    return f"{value / base:.3g}" if numbers and base != 0 else ""


def table(figs: Figures) -> str:
    """The figures as an aligned text table (notes on the same line).

    A figure ``NAME.baseline`` whose ``NAME`` is present is printed beside it (columns
    baseline and ratio = NAME / baseline), with the parts of its note ("; "-separated) that
    NAME's note lacks on the next line.
    """
    if not figs:
        return "(no figures)"
    paired = {n for n in figs if n + BASELINE in figs}
    w = max(len(n) for n in figs)
    if not paired:
        lines = [f"{'figure':<{w}}  {'value':>10}  {'unit':<10}  note",
                 f"{'-' * w}  {'-' * 10}  {'-' * 10}  {'-' * 40}"]
        for name, f in figs.items():
            lines.append(f"{name:<{w}}  {fmt_value(f['value']):>10}  {str(f['unit']):<10}  "
                         f"{f['note']}")
        return "\n".join(lines)
    lines = [f"{'figure':<{w}}  {'value':>10}  {'baseline':>10}  {'ratio':>6}  {'unit':<10}  "
             "note", f"{'-' * w}  {'-' * 10}  {'-' * 10}  {'-' * 6}  {'-' * 10}  {'-' * 40}"]
    pad = " " * (w + 44)
    for name, f in figs.items():
        if name.endswith(BASELINE) and name[:-len(BASELINE)] in paired:
            continue
        if name not in paired:
            lines.append(f"{name:<{w}}  {fmt_value(f['value']):>10}  {'':>10}  {'':>6}  "
                         f"{str(f['unit']):<10}  {f['note']}")
            continue
        b = figs[name + BASELINE]
        lines.append(f"{name:<{w}}  {fmt_value(f['value']):>10}  {fmt_value(b['value']):>10}  "
                     f"{ratio(f['value'], b['value']):>6}  {str(f['unit']):<10}  {f['note']}")
        own = set(str(f["note"]).split("; "))
        differ = [part for part in str(b["note"]).split("; ") if part not in own]
        if differ:
            lines.append(f"{pad}baseline: {'; '.join(differ)}")
    return "\n".join(lines)


def parser(description: str, baseline: bool = False) -> argparse.ArgumentParser:
    """Argument parser with the common ``--json`` option; ``baseline``: also ``--baseline DIR``
    and the internal ``--call`` of :func:`run_on` (see :func:`serve_call`)."""
    p = argparse.ArgumentParser(description=description)
    p.add_argument("--json", type=Path, help="also write the figures to this JSON file")
    if baseline:
        p.add_argument("--baseline", type=Path, metavar="DIR",
                       help="also run on the rig installed in DIR/.venv (a built checkout, "
                            "e.g. of the landed code) and report it beside this one")
        p.add_argument("--call", help=argparse.SUPPRESS)  # internal, see run_on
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


def recorded_observers(rig) -> list[str]:
    """The observer processes ``rig``'s launcher starts for a recorded run (``start_rig(bag=
    ...)``), in start order: the recorder alone (one observer), or the monitor and the recorder
    on code from before the one observer (a baseline)."""
    return [n.name for n in rig.run_plan("timeseries.csv", "bag").started() if n.observer]


def end_observers(rig, timeout: float) -> float | None:
    """After the plant's exit: wait for the run's observer that writes the time series (the
    monitor where there is one, else the recorder) to end by itself, then stop the others with
    SIGTERM (a recorder beside a monitor records until stopped); RuntimeError on an exit
    other than 0. The wall time the writer took to end, None if it hung (its C stacks saved
    by :func:`wait_or_dump`; the caller decides)."""
    started = [n for n in ("monitor", "recorder") if n in rig.procs]
    writer = started[0]
    t0 = time.monotonic()
    code = wait_or_dump(rig, writer, timeout)
    if code is None:
        return None
    check_exit(rig, writer, code)
    took = time.monotonic() - t0
    for name in started[1:]:
        check_exit(rig, name, rig.stop(name, signal.SIGTERM))
    return took


def check_alive(rig, names: Iterable[str]) -> None:
    for name in names:
        if not rig.alive(name):
            raise RuntimeError(f"{name} died during the run; log tail:\n{rig.log(name)[-3000:]}")


# ----- CPU of processes from /proc -------------------------------------------------------------

_TICK = os.sysconf("SC_CLK_TCK")


class BusyLoad:
    """``n`` busy-loop processes (one core each) for the length of a ``with`` block: other
    load on the machine, as a test suite running beside a run puts on it."""

    def __init__(self, n: int) -> None:
        if n < 0:
            raise ValueError(f"the number of busy loops must be >= 0, got {n}")
        self.n = n
        self.procs: list[subprocess.Popen] = []

    def __enter__(self) -> BusyLoad:
        self.procs = [subprocess.Popen([sys.executable, "-c", "while True: pass"])
                      for _ in range(self.n)]
        return self

    def __exit__(self, *exc: object) -> None:
        for proc in self.procs:
            proc.kill()
        for proc in self.procs:
            proc.wait()
        self.procs = []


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
    running: bool  # the plant had logged 'starting time', not yet its 'duration ... reached'
    busy: float  # machine_busy_seconds()


@dataclass
class CpuPoller:
    """Samples utime+stime of the rig's processes every ``period`` while waiting for one."""

    rig: object
    names: Sequence[str]
    period: float = 0.2
    samples: list[CpuSample] = field(default_factory=list)

    def sample(self) -> CpuSample:
        plant = self.rig.log("plant")
        running = "starting time" in plant and " reached" not in plant
        s = CpuSample(time.monotonic(), {n: cpu_seconds(self.rig.procs[n].pid)
                                         for n in self.names}, running, machine_busy_seconds())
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
        last sample before it logged 'duration ... reached' at which every process was still
        alive (so start-up imports, discovery and shutdown are not counted). Also returns the
        window's wall length.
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
    from mpd_rig.processes.launcher import executable

    args = rig._node_argv(node)[1:]  # the launcher's own arguments, without its executable
    if profile is not None:
        return [sys.executable, str(BENCH / "profile_node.py"), str(profile), node, *args]
    if executor == "events":
        return [executable(f"{node}_node"), *args]
    return [sys.executable, str(BENCH / "st_node.py"), node, *args]


# ----- A/B: this checkout and a baseline -------------------------------------------------------


@dataclass(frozen=True)
class Side:
    """Whose installed rig a run uses: this checkout's (``root`` None) or a baseline's."""

    root: Path | None = None

    @property
    def suffix(self) -> str:
        """Suffix of figure names and run folders: '' or '.baseline'."""
        return "" if self.root is None else BASELINE

    @property
    def label(self) -> str:
        return "this" if self.root is None else "baseline"


def checked_baseline(path: Path) -> Path:
    """``path`` resolved; FileNotFoundError unless it is a built checkout (.venv, env.sh)."""
    root = path.resolve()
    for need in (root / ".venv" / "bin" / "python", root / "scripts" / "env.sh"):
        if not need.exists():
            raise FileNotFoundError(f"baseline {root}: no {need} (not a built checkout? run "
                                    "its scripts/setup_env.sh)")
    return root


def sides(baseline: Path | None) -> list[Side]:
    """This checkout, then the baseline if given."""
    return [Side()] if baseline is None else [Side(), Side(checked_baseline(baseline))]


# a venv's own variables; the ROS wheels' bootstrapper (a .pth of the venv) re-executes python
# with LD_LIBRARY_PATH set for its venv unless _ROS_WHEELS_BOOTSTRAP_COMPLETE says it did
_OWN_VARS = ("VIRTUAL_ENV", "MPD_ROOT", "MPD_VENV", "MPD_CONFIG_DIR", "PYTHONPATH", "PYTHONHOME",
             "_ROS_WHEELS_BOOTSTRAP_COMPLETE")
_PATH_VARS = ("PATH", "AMENT_PREFIX_PATH", "CMAKE_PREFIX_PATH", "LD_LIBRARY_PATH")


def foreign_env() -> dict[str, str]:
    """This process's environment without this checkout's .venv (for another checkout's
    scripts: its env.sh or setup_env.sh then adds its own)."""
    venv = ROOT / ".venv"
    env = {k: v for k, v in os.environ.items() if k not in _OWN_VARS}
    for var in _PATH_VARS:
        if var in env:
            kept = [p for p in env[var].split(":") if p and not Path(p).is_relative_to(venv)]
            if kept:
                env[var] = ":".join(kept)
            else:
                del env[var]
    return env


_side_envs: dict[Path, dict[str, str]] = {}


def side_env(root: Path) -> dict[str, str]:
    """The runtime environment of the checkout ``root``: :func:`foreign_env` after sourcing
    its scripts/env.sh (computed once)."""
    if root not in _side_envs:
        out = subprocess.run(["bash", "-c", 'source "$1/scripts/env.sh" && env -0', "env.sh",
                              str(root)], env=foreign_env(), capture_output=True, text=True,
                             check=True, timeout=30)
        _side_envs[root] = dict(item.split("=", 1) for item in out.stdout.split("\0")
                                if "=" in item)
    return _side_envs[root]


def run_on(side: Side, func: Callable[..., dict], **kwargs: object) -> dict:
    """``func(**kwargs)`` (its result a JSON-serializable dict) on ``side``'s rig.

    This checkout: called here. A baseline: the script defining ``func`` is started under
    the baseline's ``.venv/bin/python`` with its environment (``--call``, see
    :func:`serve_call`), so ``func`` imports the baseline's launcher and starts its nodes
    (its console scripts, config and scenarios), while the measurement is this checkout's
    code; the child's output goes to stderr. RuntimeError if it fails.
    """
    if side.root is None:
        return func(**kwargs)
    script = Path(sys.modules[func.__module__].__file__)
    request = json.dumps({"func": func.__name__, "kwargs": kwargs})
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "result.json"
        code = subprocess.run([str(side.root / ".venv" / "bin" / "python"), str(script),
                               "--call", request, "--json", str(out)], cwd=ROOT,
                              env=side_env(side.root), stdout=sys.stderr).returncode
        if code != 0:
            raise RuntimeError(f"baseline {func.__name__}({kwargs}) failed with exit {code} "
                               "(its output is above)")
        return json.loads(out.read_text(encoding="utf-8"))


def serve_or_measure(args: argparse.Namespace, scope: dict[str, object],
                     measure: Callable[[], Figures]) -> int:
    """The body of an A/B benchmark's main(): the child side of :func:`run_on` when called
    with ``--call``, otherwise ``measure()`` printed (and written to ``--json``)."""
    if args.call:
        return serve_call(args, scope)
    emit(measure(), args.json)
    return 0


def serve_call(args: argparse.Namespace, scope: dict[str, object]) -> int:
    """The child side of :func:`run_on`: ``scope[func](**kwargs)`` of ``--call``, its result
    written to ``--json``."""
    request = json.loads(args.call)
    result = scope[request["func"]](**request["kwargs"])
    args.json.write_text(json.dumps(result), encoding="utf-8")
    return 0
