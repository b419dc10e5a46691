"""Starting the rig's node processes from Python (tests, perf/), with guaranteed cleanup.

The small part of ros2 launch the rig needs: each node is a separate process with its own
log file, all on one ROS_DOMAIN_ID with discovery kept on localhost, and every process is
stopped (SIGTERM, then SIGKILL) when the block ends, also when it ends by an exception. The
processes and their arguments come from :mod:`mpd_rig.processes.rig_plan`, as for ``run_rig.sh`` and
``launch/rig.launch.py``.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path

from ..scenarios import scenario_path
from .rig_plan import RigRun, namespace_args


def executable(name: str) -> str:
    """The path of a console script: in ``lib/<pkg>/`` of this environment's prefix or of an
    ament prefix (where colcon installs it and ``ros2 run`` looks), beside the running python,
    else the bare name for a PATH lookup."""
    ament = os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep)
    prefixes = [sys.prefix, *filter(None, ament)]
    for prefix in dict.fromkeys(prefixes):
        for candidate in sorted(Path(prefix, "lib").glob(f"mpd_*/{name}")):
            if os.access(candidate, os.X_OK):
                return str(candidate)
    path = Path(sys.executable).parent / name
    return str(path) if path.exists() else name


class RigProcesses:
    """The plant, estimator and controller (and optional helpers) as child processes."""

    def __init__(self, workdir: str | Path, domain_id: int, scenario: str | None = None,
                 params: Mapping[str, Mapping[str, object]] | None = None,
                 wait_for: Sequence[str] = ("estimator", "controller", "monitor"),
                 namespace: str = "", controller_command: Sequence[str] = (),
                 hosts: Mapping[str, Sequence[str]] | None = None,
                 env: Mapping[str, str] | None = None) -> None:
        """``hosts`` maps a process name to the command prefix that runs it on its host (e.g.
        ``ip netns exec NS``); ``env`` adds to or overrides the processes' environment (e.g.
        ROS_STATIC_PEERS for discovery across hosts)."""
        self.workdir = Path(workdir)
        (self.workdir / "logs").mkdir(parents=True, exist_ok=True)
        self.env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id),
                        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1")
        self.env.update(env or {})
        self.hosts = {k: tuple(v) for k, v in (hosts or {}).items()}
        self.scenario_file = str(scenario_path(scenario).resolve()) if scenario else ""
        self.params = {k: dict(v) for k, v in (params or {}).items()}
        self.wait_for = ",".join(wait_for)
        self.namespace = "/" + namespace.strip("/") if namespace.strip("/") else ""
        self.controller_command = tuple(controller_command)  #: a controller of your own
        self.procs: dict[str, subprocess.Popen] = {}

    def ros_args(self) -> list[str]:
        """Remappings that put a process into this rig's namespace, its own /clock included."""
        return namespace_args(self.namespace)

    def run_plan(self, csv: str | None = None, bag: str | None = None,
                 bag_split: Sequence[str] = ()) -> RigRun:
        """This rig as a :class:`RigRun` (the table every launcher starts from)."""
        return RigRun(self.scenario_file, namespace=self.namespace, csv=csv, bag=bag,
                      bag_split=bag_split, params=self.params,
                      wait_for=[n for n in self.wait_for.split(",") if n],
                      controller_command=self.controller_command)

    def _observer_args(self) -> list[str]:
        """The monitor's and the recorder's ROS arguments (only the remappings)."""
        return ["--ros-args", *self.ros_args()] if self.namespace else []

    def _node_argv(self, node: str) -> list[str]:
        run = self.run_plan()
        entry = next(n for n in run.started() if n.name == node)
        return [executable(entry.executable), *run.arguments(entry)]

    def start(self, name: str, argv: Sequence[str], host: str | None = None
              ) -> subprocess.Popen:
        """Start a process (its own process group) on the host of ``host`` (default: of
        ``name``), output to logs/NAME.log."""
        log = (self.workdir / "logs" / f"{name}.log").open("w")
        prefix = self.hosts.get(host or name, ())
        proc = subprocess.Popen([*prefix, *argv], cwd=self.workdir, env=self.env, stdout=log,
                                stderr=subprocess.STDOUT, start_new_session=True)
        log.close()
        self.procs[name] = proc
        return proc

    def start_node(self, node: str, label: str | None = None) -> subprocess.Popen:
        """Start one of plant, estimator, controller with its config and parameters.

        ``label`` names the process and its log (default: the node), e.g. for a restart.
        """
        return self.start(label or node, self._node_argv(node), host=node)

    def start_recorder(self, bag: str = "bag", name: str = "recorder",
                       topics: Sequence[str] = ()) -> None:
        """The bag recorder (all rig topics unless ``topics``), writing the folder ``bag``."""
        argv = [executable("mpd-record"), bag, "--name", name]
        if topics:
            argv += ["--topics", *topics]
        self.start(name, argv + self._observer_args())

    def start_rig(self, csv: str | None = "timeseries.csv", bag: str | None = None) -> None:
        """Estimator, controller, the run's observer, then the plant (:meth:`RigRun.plan`'s
        order): the monitor writing ``csv``, or with a bag the recorder writing both (put
        "recorder" in wait_for instead of "monitor")."""
        plan = self.run_plan(csv, bag).plan()
        for node, arguments in plan:
            self.start(node.name, [executable(node.executable), *arguments])

    def log(self, name: str) -> str:
        """The log of a process so far."""
        path = self.workdir / "logs" / f"{name}.log"
        return path.read_text(errors="replace") if path.exists() else ""

    def wait(self, name: str, timeout: float) -> int:
        """Wait for a process to exit; raise TimeoutError (with its log tail) if it does not."""
        try:
            return self.procs[name].wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            raise TimeoutError(f"{name} still running after {timeout} s; log tail:\n"
                               f"{self.log(name)[-2000:]}") from None

    def alive(self, name: str) -> bool:
        """True while the process runs."""
        return self.procs[name].poll() is None

    def stop(self, name: str, sig: int = signal.SIGTERM, timeout: float = 10.0) -> int:
        """Signal a process group and wait; SIGKILL if it does not exit in time."""
        proc = self.procs[name]
        _terminate([proc], sig, timeout)
        return proc.wait()

    def stop_all(self, timeout: float = 10.0) -> None:
        """Stop every process still running: SIGTERM to all at once (a node may wait up to
        5 s at shutdown for subscribers to acknowledge its last messages: in parallel, not
        one after the other), then SIGKILL what has not exited within ``timeout``."""
        _terminate(list(self.procs.values()), signal.SIGTERM, timeout)

    def __enter__(self) -> RigProcesses:
        return self

    def __exit__(self, *exc) -> None:
        self.stop_all()


def _terminate(procs: Sequence[subprocess.Popen], sig: int, timeout: float) -> None:
    """Send ``sig`` to the process group of each process still running, then wait for them
    all together; SIGKILL the groups of those still running after ``timeout`` s."""
    running = [p for p in procs if p.poll() is None]
    for proc in running:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, sig)
    deadline = time.monotonic() + timeout
    for proc in running:
        try:
            proc.wait(timeout=max(0.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


def wait_until(predicate, timeout: float, what: str, period: float = 0.05) -> None:
    """Poll ``predicate`` until true; raise TimeoutError naming ``what``."""
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            raise TimeoutError(f"timed out after {timeout} s waiting for {what}")
        time.sleep(period)
