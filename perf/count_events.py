"""The rclpy events per control period of every process of the lock-step rig, and of the
bare loop (ceiling_loop.py).

``python perf/count_events.py [--duration S] [--json FILE]`` runs the recorded lock-step rig
(``paper_integrated``, ``--duration`` s sim, shipped parameters, the plan's processes: a
recorded run's one observer) and then the bare three-process loop for as many control
periods, every process under this script's counting wrapper; it prints the table of events
per control period (50 ms sim) per node and writes it, with its commit, machine, date and
command (:func:`mpd_rig.provenance.provenance`), to ``--json`` (default
docs/results/events/events.json, the figures of docs/performance.md).

The wrapper (``count_events.py --node OUT ROLE [args ...]``) runs a node's main with rclpy's
Python entry points counted, by topic or timer: every ``Publisher.publish`` (parameter
events, diagnostics and alarms included), every message a subscription's callback takes (the
/clock of a sim-time node's time source included) or a polled subscription takes, every timer
callback (by period and clock: ROS time follows /clock, steady is wall), every service call,
every log line that is emitted (each goes out on /rosout), and the executor's
``spin_once`` calls (its wake-ups: one per event dispatched or timeout). At its exit it
writes the counts as JSON. Counting costs CPU itself: the rig's speed figures come from
bench_lockstep.py, not from these runs. Events before time starts (discovery, the observer's
start-up gate) are counted too: divided by the periods of a 100 s run they are below 0.01.
"""

from __future__ import annotations

import collections
import importlib
import json
import sys
from pathlib import Path

_MAINS = {"plant": "mpd_plant_sim.node", "estimator": "mpd_estimator.node",
          "controller": "mpd_l1_controller.node", "monitor": "mpd_rig.observers.monitor",
          "recorder": "mpd_rig.observers.recorder"}
_BARE = ("plant", "estimator", "controller")
PERIOD = 0.05  # s sim, the control period
SCENARIO = "paper_integrated"


def _install(counts: collections.Counter) -> None:
    """Count rclpy's events in this process (see the module docstring)."""
    from mpd_common.ros import main as ros_main
    from mpd_common.ros.polled import PolledSubscription
    from rclpy.clock import ClockType
    from rclpy.experimental import EventsExecutor
    from rclpy.impl.rcutils_logger import RcutilsLogger
    from rclpy.node import Node
    from rclpy.publisher import Publisher

    publish = Publisher.publish

    def counted_publish(self, msg) -> None:
        counts[f"publish {self.topic_name}"] += 1
        publish(self, msg)

    subscribe = Node.create_subscription

    def counted_subscription(self, msg_type, topic, callback, qos_profile, **kw):
        sub = None

        def counted(msg) -> None:
            counts[f"take {sub.topic_name if sub is not None else topic}"] += 1
            callback(msg)

        sub = subscribe(self, msg_type, topic, counted, qos_profile, **kw)
        return sub

    timer = Node.create_timer

    def counted_timer(self, period, callback, callback_group=None, clock=None, **kw):
        kind = (clock or self.get_clock()).clock_type
        name = "wall" if kind == ClockType.STEADY_TIME else (
            "sim" if self.get_parameter("use_sim_time").value else "ros")
        key = f"timer {period:g} s {name}"

        def counted() -> None:
            counts[key] += 1
            callback()

        return timer(self, period, counted, callback_group, clock, **kw)

    service = Node.create_service

    def counted_service(self, srv_type, srv_name, callback, **kw):
        def counted(request, response):
            counts[f"service {srv_name}"] += 1
            return callback(request, response)
        return service(self, srv_type, srv_name, counted, **kw)

    take = PolledSubscription.take

    def counted_take(self):
        for item in take(self):
            counts[f"take {self._handle.get_topic_name()} (polled)"] += 1
            yield item

    class CountedExecutor:
        """The EventsExecutor (a C++ object here), its spin_once calls counted."""

        def __init__(self, **kw) -> None:
            self._executor = EventsExecutor(**kw)

        def spin_once(self, timeout_sec=None) -> None:
            counts["executor wake-up (spin_once)"] += 1
            self._executor.spin_once(timeout_sec=timeout_sec)

        def __getattr__(self, name: str):
            return getattr(self._executor, name)

    log = RcutilsLogger.log

    def counted_log(self, message, severity, **kw) -> bool:
        emitted = log(self, message, severity, **kw)
        if emitted:
            counts["log line (/rosout)"] += 1
        return emitted

    Publisher.publish = counted_publish
    Node.create_subscription = counted_subscription
    Node.create_timer = counted_timer
    Node.create_service = counted_service
    PolledSubscription.take = counted_take
    ros_main.EventsExecutor = CountedExecutor  # the executor every rig main makes
    RcutilsLogger.log = counted_log


def wrapped(out: Path, role: str, args: list[str]) -> int:
    """Run ``role``'s main (a rig node, or ``bare-<role>`` of ceiling_loop.py) counted; the
    counts to ``out`` at its exit."""
    counts: collections.Counter = collections.Counter()
    _install(counts)
    if role.startswith("bare-"):
        sys.path.insert(0, str(Path(__file__).resolve().parent))
        module, call = importlib.import_module("ceiling_loop"), [role[5:], *args]
    else:
        module = importlib.import_module(_MAINS[role])
        call = args if role in ("monitor", "recorder") else None
    sys.argv = [f"{role}_node", *args]
    try:
        return module.main(call)
    finally:
        out.write_text(json.dumps(dict(counts), indent=1) + "\n", encoding="utf-8")


def _kind(event: str) -> str:
    """The column of an event in the table."""
    if event.startswith("take /clock") or "/clock" in event:
        return "clock"
    if "parameter_events" in event:
        return "parameter events"
    if "diagnostics" in event or event.startswith("log line"):
        return "diagnostics and logs"
    if event.startswith("timer"):
        return "timers"
    if event.startswith("executor"):
        return "wake-ups"
    return "publishes" if event.startswith("publish") else "takes" \
        if event.startswith("take") else "other"


KINDS = ("publishes", "takes", "timers", "clock", "diagnostics and logs", "parameter events",
         "other", "wake-ups")


def per_period(counts: dict[str, int], periods: int) -> dict[str, float]:
    """Counts divided by the control periods, by event."""
    return {event: n / periods for event, n in sorted(counts.items())}


def by_kind(rates: dict[str, float]) -> dict[str, float]:
    """Events per period summed by column (:data:`KINDS`)."""
    out = dict.fromkeys(KINDS, 0.0)
    for event, rate in rates.items():
        out[_kind(event)] += rate
    return out


def rig_run(duration: float, folder: Path) -> tuple[dict[str, dict[str, int]], dict]:
    """The recorded lock-step rig, every process counted: counts by process, run figures."""
    from benchlib import (
        CpuPoller,
        check_exit,
        end_observers,
        next_domain,
        recorded_observers,
        run_window,
    )
    from mpd_rig.processes.launcher import RigProcesses

    rig = RigProcesses(folder, next_domain(), scenario=SCENARIO,
                       params={"plant": {"time_mode": "lockstep", "duration": duration}})
    rig.wait_for = ",".join(["estimator", "controller", *recorded_observers(rig)])
    plan = rig.run_plan("timeseries.csv", "bag").plan()
    names = [node.name for node, _ in plan]
    with rig:
        for node, arguments in plan:
            rig.start(node.name, [sys.executable, __file__, "--node",
                                  str(folder / f"{node.name}.counts.json"), node.name,
                                  *arguments])
        poller = CpuPoller(rig, names)
        check_exit(rig, "plant", poller.wait("plant", 600.0))
        if end_observers(rig, 60.0) is None:
            raise RuntimeError("the observer did not end after the run")
        rig.stop_all()
    shares, _ = poller.shares()
    wall = run_window(rig.log("plant"))
    return ({n: json.loads((folder / f"{n}.counts.json").read_text()) for n in names},
            {"wall": wall, "cpu": shares})


def bare_run(periods: int, folder: Path) -> tuple[dict[str, dict[str, int]], dict]:
    """The bare loop, every process counted: counts by process, run figures."""
    from benchlib import CpuPoller, check_exit, next_domain, run_window
    from mpd_rig.processes.launcher import RigProcesses

    rig = RigProcesses(folder, next_domain())
    with rig:
        for role in ("estimator", "controller", "plant"):
            extra = ["--periods", str(periods)] if role == "plant" else []
            rig.start(role, [sys.executable, __file__, "--node",
                             str(folder / f"{role}.counts.json"), f"bare-{role}", *extra])
        poller = CpuPoller(rig, _BARE)
        check_exit(rig, "plant", poller.wait("plant", 600.0))
        rig.stop_all()
    shares, _ = poller.shares()
    return ({n: json.loads((folder / f"{n}.counts.json").read_text()) for n in _BARE},
            {"wall": run_window(rig.log("plant")), "cpu": shares})


def table(result: dict) -> str:
    """The events per control period as a markdown table (rig rows, then the bare loop's)."""
    head = "| process | " + " | ".join(KINDS) + " | CPU ms per period |"
    lines = [head, "|" + "---|" * (len(KINDS) + 2)]
    for side in ("rig", "bare"):
        run = result[side]
        for name, rates in run["per_period"].items():
            kinds = by_kind(rates)
            cpu = run["cpu_ms_per_period"][name]
            label = name if side == "rig" else f"bare {name}"
            lines.append(f"| {label} | " + " | ".join(f"{kinds[k]:.2f}" for k in KINDS)
                         + f" | {cpu:.2f} |")
    return "\n".join(lines)


def measure(duration: float) -> dict:
    from benchlib import log, run_dir

    periods = round(duration / PERIOD)
    log(f"count_events: the recorded lock-step rig, {duration:g} s sim, counted ...")
    rig_counts, rig = rig_run(duration, run_dir("count_events_rig"))
    log(f"count_events: the bare loop, {periods} periods, counted ...")
    bare_counts, bare = bare_run(periods, run_dir("count_events_bare"))
    out = {}
    for side, counts, run in (("rig", rig_counts, rig), ("bare", bare_counts, bare)):
        out[side] = {
            "per_period": {n: per_period(c, periods) for n, c in counts.items()},
            "cpu_ms_per_period": {n: 1e3 * share * run["wall"] / periods
                                  for n, share in run["cpu"].items()},
            "rtf_counted": periods * PERIOD / run["wall"]}
    out["periods"] = periods
    return out


def main() -> int:
    if len(sys.argv) > 3 and sys.argv[1] == "--node":
        return wrapped(Path(sys.argv[2]), sys.argv[3], sys.argv[4:])
    import argparse

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from benchlib import ROOT
    from mpd_rig.provenance import provenance

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=100.0, help="s sim of the rig run")
    p.add_argument("--json", type=Path, default=ROOT / "docs" / "results" / "events" /
                   "events.json", help="the results file")
    args = p.parse_args()
    if not 10.0 <= args.duration <= 3600.0:
        p.error("--duration must be 10..3600 s")
    result = measure(args.duration)
    result["provenance"] = {**provenance(), "command": " ".join(
        ["python perf/count_events.py", *sys.argv[1:]])}
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(result, indent=1) + "\n", encoding="utf-8")
    print(table(result))
    for side in ("rig", "bare"):
        for name, rates in result[side]["per_period"].items():
            print(f"\n{side} {name}: " + ", ".join(f"{e} {r:.2f}" for e, r in rates.items()
                                                   if r >= 0.005))
    print(f"\nwrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
