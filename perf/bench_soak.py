"""Soak: memory of every rig process over a long run (lock-step, then free-running x1).

The full rig (plant, estimator, controller, the monitor writing its CSV, the recorder writing
a bag split into files of ``--split-hours`` of sim time) runs ``--hours`` of sim time in
lock-step, then ``--x1-minutes`` free-running at time_scale 1. Every ``--period`` wall
seconds the resident set (VmRSS, and RssAnon, of /proc/PID/status) of each process is sampled
against the sim time the plant reports on mpd/rig_status (a node in this process). Per
process: RSS after the warm-up (5 % of the run), at the end, and the slope (least squares over
the second half) in MB per simulated hour; target < 1 MB/h for plant, estimator, controller
and monitor. The recorder's growth is compared with what the MCAP writer keeps in memory for
the summary (one chunk index per chunk, a chunk per wall second at the writer's 1 s flush).

Not in run_all.py's default set (24 h of sim time is about an hour of wall time): run it as
``run_all.py --only soak`` or directly, e.g. ``bench_soak.py --hours 1 --x1-minutes 2``.
"""

from __future__ import annotations

import math
import re
import signal
import time
from dataclasses import dataclass, field
from pathlib import Path

from benchlib import (
    check_alive,
    check_exit,
    emit,
    figure,
    issues_note,
    log,
    log_issues,
    next_domain,
    parser,
    run_dir,
    run_window,
)

SCENARIO = "paper_integrated"
NODES = ("plant", "estimator", "controller", "monitor", "recorder")
BOUNDED = ("plant", "estimator", "controller", "monitor")  # the < 1 MB/h target
TARGET_SLOPE = 1.0  # MB per simulated hour
WARMUP = 0.05  # of the run's sim time: RSS "at start" is taken after it
MB = 1024.0 * 1024.0


# ----- sampling ------------------------------------------------------------------------------


def rss_kb(pid: int) -> tuple[int, int] | None:
    """(VmRSS, RssAnon) of a process in kB, None once it is gone."""
    try:
        text = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return None
    values = dict(re.findall(r"^(VmRSS|RssAnon):\s+(\d+) kB", text, re.MULTILINE))
    if "VmRSS" not in values:  # a zombie has no memory lines
        return None
    return int(values["VmRSS"]), int(values.get("RssAnon", 0))


class SimClock:
    """The rig's sim time as its plant reports it (mpd/rig_status, once a wall second)."""

    def __init__(self, domain_id: int) -> None:
        import rclpy
        from mpd_common.ros import topics
        from mpd_interfaces.msg import RigStatus
        from rclpy.experimental import EventsExecutor

        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node("soak_bench", context=self.context)
        self.executor = EventsExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.sim_time = math.nan  # s
        self.node.create_subscription(RigStatus, topics.RIG_STATUS.name, self._on_status,
                                      topics.RIG_STATUS.qos)

    def _on_status(self, m) -> None:
        self.sim_time = m.sim_time

    def spin(self, seconds: float) -> None:
        """Take status messages for ``seconds`` of wall time."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=min(0.1, max(0.0, end - time.monotonic())))

    def close(self) -> None:
        import rclpy

        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


@dataclass
class Sample:
    wall: float  # s, monotonic
    sim: float  # s
    rss: dict[str, tuple[int, int] | None]  # kB (VmRSS, RssAnon) per process


@dataclass
class MemoryPoller:
    """Samples the RSS of the rig's processes every ``period`` wall seconds."""

    rig: object
    clock: SimClock
    period: float
    samples: list[Sample] = field(default_factory=list)

    def wait(self, name: str, timeout: float) -> int:
        """Sample until process ``name`` exits (TimeoutError after ``timeout``); its code."""
        deadline = time.monotonic() + timeout
        proc = self.rig.procs[name]
        last_log = 0.0
        while proc.poll() is None:
            if time.monotonic() > deadline:
                raise TimeoutError(f"{name} still running after {timeout} s; log tail:\n"
                                   f"{self.rig.log(name)[-2000:]}")
            self.clock.spin(self.period)
            s = Sample(time.monotonic(), self.clock.sim_time,
                       {n: rss_kb(self.rig.procs[n].pid) for n in NODES})
            self.samples.append(s)
            if s.wall - last_log > 60.0:
                last_log = s.wall
                log(f"soak: sim {s.sim / 3600.0:.3f} h, RSS MB " + ", ".join(
                    f"{n} {v[0] / 1024.0:.1f}" for n, v in s.rss.items() if v))
        return proc.wait()

    def running(self) -> list[Sample]:
        """The samples taken while the run went (sim time known, every process alive)."""
        return [s for s in self.samples if math.isfinite(s.sim) and s.sim > 0.0
                and all(v is not None for v in s.rss.values())]


def slope(xs: list[float], ys: list[float]) -> float:
    """Least-squares slope dy/dx (NaN with fewer than 3 points)."""
    n = len(xs)
    if n < 3:
        return math.nan
    mx, my = sum(xs) / n, sum(ys) / n
    sxx = sum((x - mx) ** 2 for x in xs)
    if sxx == 0.0:
        return math.nan
    return sum((x - mx) * (y - my) for x, y in zip(xs, ys, strict=True)) / sxx


@dataclass
class Growth:
    start: float  # MB, after the warm-up
    end: float  # MB
    slope: float  # MB per sim hour, VmRSS, second half
    anon_slope: float  # MB per sim hour, RssAnon, second half


def growth(samples: list[Sample], name: str, duration: float) -> Growth:
    """One process's RSS after the warm-up, at the end, and its slopes over the second half."""
    after = [s for s in samples if s.sim >= WARMUP * duration]
    if len(after) < 3:
        raise RuntimeError(f"only {len(after)} memory samples after the warm-up: run too short "
                           f"for --period")
    half = [s for s in after if s.sim >= 0.5 * duration]
    hours = [s.sim / 3600.0 for s in half]
    return Growth(after[0].rss[name][0] / 1024.0, after[-1].rss[name][0] / 1024.0,
                  slope(hours, [s.rss[name][0] / 1024.0 for s in half]),
                  slope(hours, [s.rss[name][1] / 1024.0 for s in half]))


# ----- the bag's chunk indexes ---------------------------------------------------------------


@dataclass
class BagSummary:
    files: int
    megabytes: float
    chunks: int
    index_bytes: int  # serialized chunk index records, all files
    channels: int  # of the file with the most


def bag_summary(bag: Path) -> BagSummary:
    """Files, size and chunk indexes (count, serialized bytes) of a recorded bag."""
    from mcap.data_stream import RecordBuilder
    from mcap.reader import make_reader
    from mpd_rig.bags.bagio import bag_files

    files = bag_files(bag)
    chunks = index_bytes = channels = 0
    for path in files:
        with path.open("rb") as f:
            summary = make_reader(f).get_summary()
        if summary is None:
            raise RuntimeError(f"{path}: no MCAP summary (the recorder did not close it)")
        for index in summary.chunk_indexes:
            builder = RecordBuilder()
            index.write(builder)
            index_bytes += len(builder.end())
        chunks += len(summary.chunk_indexes)
        channels = max(channels, len(summary.channels))
    size = sum(p.stat().st_size for p in files)
    return BagSummary(len(files), size / MB, chunks, index_bytes, channels)


def index_memory(channels: int, n: int = 2000) -> float:
    """Python heap bytes of one MCAP ChunkIndex with ``channels`` message index offsets (as the
    writer keeps one per chunk until the file is finished)."""
    import tracemalloc

    from mcap.records import ChunkIndex

    tracemalloc.start()
    before = tracemalloc.get_traced_memory()[0]
    kept = [ChunkIndex(chunk_length=10**6 + i, chunk_start_offset=10**9 + i, compression="",
                       compressed_size=10**6 + i, message_end_time=10**15 + i,
                       message_index_length=10**4 + i, message_start_time=10**15 + i,
                       message_index_offsets={c: 10**9 + i + c for c in range(1, channels + 1)},
                       uncompressed_size=10**6 + i) for i in range(n)]
    used = tracemalloc.get_traced_memory()[0] - before
    tracemalloc.stop()
    del kept
    return used / n


# ----- one run -------------------------------------------------------------------------------


@dataclass
class Run:
    mode: str
    duration: float  # s sim
    wall: float  # s
    samples: list[Sample]
    rows: int  # monitor CSV rows
    late: int | None  # the monitor's late values
    bag: BagSummary
    issues: list[str]


def _count(text: str, pattern: str) -> int | None:
    m = re.search(pattern, text)
    return int(m[1]) if m else None


def soak_run(mode: str, duration: float, split: float, period: float) -> Run:
    """One run of the full rig with monitor (CSV) and recorder (split bag), RSS sampled."""
    from mpd_rig.processes.launcher import RigProcesses, executable

    plant = {"time_mode": mode, "duration": duration, "time_scale": 1.0}
    domain = next_domain()
    rig = RigProcesses(run_dir(f"soak_{mode}"), domain, scenario=SCENARIO,
                       params={"plant": plant}, wait_for=NODES[1:])
    clock = SimClock(domain)
    try:
        with rig:
            rig.start_node("estimator")
            rig.start_node("controller")
            rig.start("monitor", [executable("mpd-monitor"), "--quiet", "--csv",
                                  "timeseries.csv", *rig._observer_args()])
            rig.start("recorder", [executable("mpd-record"), "bag", "--name", "recorder",
                                   "--max-bag-duration", repr(split), *rig._observer_args()])
            rig.start_node("plant")
            poller = MemoryPoller(rig, clock, period)
            timeout = (duration if mode == "free" else duration / 5.0) + 600.0
            check_exit(rig, "plant", poller.wait("plant", timeout))
            wall = run_window(rig.log("plant"))
            check_exit(rig, "monitor", rig.wait("monitor", 120.0))
            check_alive(rig, ("estimator", "controller", "recorder"))
            check_exit(rig, "recorder", rig.stop("recorder", signal.SIGTERM, timeout=120.0))
            rig.stop_all()
            issues = log_issues(rig)
            monitor_log = rig.log("monitor")
    finally:
        clock.close()
    rows = _count(monitor_log, r"wrote (\d+) samples")
    if rows is None:
        raise RuntimeError(f"the monitor did not write its CSV; log tail:\n{monitor_log[-2000:]}")
    return Run(mode, duration, wall, poller.running(), rows,
               _count(monitor_log, r"(\d+) late values"), bag_summary(rig.workdir / "bag"),
               issues)


# ----- figures -------------------------------------------------------------------------------


def run_figures(figs: dict, tag: str, run: Run, split: float) -> None:
    """The figures of one run under ``soak.<tag>.``."""
    hours = run.duration / 3600.0
    expected = int(round(run.duration / 0.01)) + 1
    figure(figs, f"soak.{tag}.rtf", run.duration / run.wall, "x",
           f"{hours:g} h sim in {run.wall:.0f} s wall ('starting time' to 'duration reached'), "
           f"{SCENARIO}, full rig with monitor and recorder" + issues_note(run.issues))
    figure(figs, f"soak.{tag}.csv_rows", run.rows, "rows",
           f"monitor CSV (streamed); expected {expected}"
           + ("" if run.rows == expected else ": ROWS MISSING OR EXTRA")
           + f"; late values {run.late if run.late is not None else 'n/a'}")
    for name in NODES:
        g = growth(run.samples, name, run.duration)
        figure(figs, f"soak.{tag}.{name}.rss_start", g.start, "MB",
               f"VmRSS at {100 * WARMUP:g} % of the run")
        figure(figs, f"soak.{tag}.{name}.rss_end", g.end, "MB", "VmRSS at the end")
        if name in BOUNDED:
            met = g.slope < TARGET_SLOPE
            note = (f"VmRSS, least squares over the second half ({len(run.samples)} samples in "
                    f"all); RssAnon {g.anon_slope:+.3f} MB/h; target < {TARGET_SLOPE:g} MB/h: "
                    f"{'met' if met else 'TARGET MISSED'}")
        else:
            note = (f"VmRSS, second half; RssAnon {g.anon_slope:+.3f} MB/h; growth over the "
                    f"run {g.end - g.start:+.1f} MB (see soak.{tag}.recorder.index_memory)")
        figure(figs, f"soak.{tag}.{name}.slope", g.slope, "MB/h", note)
    bag = run.bag
    figure(figs, f"soak.{tag}.bag_files", bag.files, "files",
           f"bag split every {split:g} s of sim time; {bag.megabytes:.0f} MB in all")
    per_index = index_memory(bag.channels)
    figure(figs, f"soak.{tag}.recorder.index_memory", bag.chunks * per_index / MB, "MB",
           f"{bag.chunks} chunks ({bag.chunks / hours:.0f} per sim h), serialized chunk "
           f"indexes {bag.index_bytes / 1024:.0f} kB; in the writer's heap about "
           f"{per_index:.0f} B each (tracemalloc), kept until its file is finished (and, "
           f"while BagWriter.files holds the finished files' writers, after that): compare "
           f"with the recorder's growth")


def measure(hours: float, x1_minutes: float, split_hours: float, period: float) -> dict:
    figs: dict = {}
    split = split_hours * 3600.0
    for tag, mode, duration in (("lockstep", "lockstep", hours * 3600.0),
                                ("x1", "free", x1_minutes * 60.0)):
        if duration <= 0.0:
            continue
        log(f"soak: {tag} run, {duration / 3600.0:g} h of sim time ...")
        run = soak_run(mode, duration, split, period)
        run_figures(figs, tag, run, split)
    return figs


def main() -> int:
    p = parser(__doc__.splitlines()[0])
    p.add_argument("--hours", type=float, default=24.0,
                   help="sim time of the lock-step run [h] (0: skip it)")
    p.add_argument("--x1-minutes", type=float, default=10.0,
                   help="sim (= wall) time of the free-running x1 run [min] (0: skip it)")
    p.add_argument("--split-hours", type=float, default=1.0,
                   help="bag file split (mpd-record --max-bag-duration) [h of sim time]")
    p.add_argument("--period", type=float, default=2.0, help="RSS sampling period [s wall]")
    args = p.parse_args()
    if args.hours < 0 or args.x1_minutes < 0 or args.split_hours <= 0 or args.period <= 0:
        p.error("--hours and --x1-minutes must be >= 0, --split-hours and --period > 0")
    emit(measure(args.hours, args.x1_minutes, args.split_hours, args.period), args.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
