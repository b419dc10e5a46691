"""The rig's processes in one table: which nodes, from which package, with which parameter
files and arguments, in which start order.

``scripts/run_rig.sh`` (through ``mpd-rig-plan``), the Python launcher used by the tests and
the speed suite (:class:`mpd_rig.processes.launcher.RigProcesses`) and ``launch/rig.launch.py``
all start the
rig from :func:`plan`, so there is one launcher's worth of knowledge, not three. Pure: no
rclpy, no processes.
"""

from __future__ import annotations

import shlex
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path

from mpd_l1_controller.designs import design_values

from ..observers.live import parse_address
from ..observers.readiness import NO_STATE_OPTION
from ..scenarios import config_dir


@dataclass(frozen=True)
class RigNode:
    """One process of the rig."""

    name: str  #: node and process name
    package: str  #: the ROS package whose lib/<package>/ holds the executable
    executable: str  #: console script
    observer: bool  #: monitor or recorder: no parameter file


#: every process, in start order: the plant last, so it starts time once the others are up;
#: one observer per run: the recorder of a recorded run writes the time series too, a run
#: without recording has the monitor
NODES = (RigNode("estimator", "mpd_estimator", "estimator_node", False),
         RigNode("controller", "mpd_l1_controller", "controller_node", False),
         RigNode("monitor", "mpd_rig", "mpd-monitor", True),
         RigNode("recorder", "mpd_rig", "mpd-record", True),
         RigNode("plant", "mpd_plant_sim", "plant_node", False))
MODES = ("lockstep", "free")


def ros_value(value: object) -> str:
    """A parameter value as ``-p name:=value`` text (floats stay floats: ROS reads "100" as
    an integer)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def namespace_args(namespace: str) -> list[str]:
    """Remappings that put a process into a rig's namespace, its own /clock included
    (/clock is an absolute name: two rigs in one domain must not share it)."""
    ns = namespace.strip("/")
    if not ns:
        return []
    return ["-r", f"__ns:=/{ns}", "-r", f"/clock:=/{ns}/clock"]


@dataclass
class RigRun:
    """What one run of the rig is: scenario, time mode, observers, parameter files."""

    scenario_file: str = ""
    mode: str | None = None  #: lockstep or free (None: the plant's parameter file decides)
    scale: float | None = None  #: free-running speed (None: as in the parameter file)
    duration: float | None = None  #: sim s (None: as in the parameter file)
    namespace: str = ""
    csv: str | None = "timeseries.csv"  #: the observer's CSV (None: none, no monitor)
    quiet: bool = True  #: the observer prints no progress
    bag: str | None = None  #: the recorder's bag folder (None: no recorder, the monitor)
    bag_split: Sequence[str] = ()  #: mpd-record options, e.g. ("--max-bag-duration", "3600")
    params_files: Mapping[str, str] = field(default_factory=dict)  #: node -> file
    params: Mapping[str, Mapping[str, object]] = field(default_factory=dict)  #: -p values
    wait_for: Sequence[str] | None = None  #: the plant's wait_for (None: the started nodes)
    well_file: str | None = None  #: the well description of every node (None: config's)
    #: the command line of a controller of your own, started in place of ours (README, "Bring
    #: your own controller"); () = ours
    controller_command: Sequence[str] = ()
    #: the named design of our controller (``-p design:=NAME``; "": the scenario's, else the
    #: default)
    design: str = ""
    #: the live view of the run's observer (the one writing the CSV), ``[HOST:]PORT``
    #: (``--live``; "": none)
    live: str = ""

    def __post_init__(self) -> None:
        if self.mode is not None and self.mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {self.mode!r}")
        for name in ("scale", "duration"):
            value = getattr(self, name)
            if value is not None and not (isinstance(value, (int, float)) and value > 0.0
                                          and value < float("inf")):
                raise ValueError(f"{name} must be a positive number, got {value!r}")
        unknown = set(self.params_files) - {n.name for n in NODES if not n.observer}
        if unknown:
            raise ValueError(f"parameter files for unknown nodes {sorted(unknown)}")
        if self.design:
            if self.controller_command:
                raise ValueError("a design is for the rig's own controller, not for a "
                                 "controller command of your own")
            design_values(self.design)  # a ValueError names the known designs
        if self.live:
            parse_address(self.live)  # a ValueError says what an address is
            if self.csv is None:
                raise ValueError("the live view is served by the observer that writes the "
                                 "time series: it needs one (a csv)")

    def started(self) -> list[RigNode]:
        """The processes of this run, in start order (an external controller as the
        controller, its command's first word as the executable)."""
        skip = {"recorder"} if self.bag is None else {"monitor"}
        if self.csv is None:
            skip.add("monitor")
        nodes = [n for n in NODES if n.name not in skip]
        if self.controller_command:
            nodes = [RigNode("controller", "", self.controller_command[0], False)
                     if n.name == "controller" else n for n in nodes]
        return nodes

    def arguments(self, node: RigNode) -> list[str]:
        """The command-line arguments of one process (after its executable)."""
        ros = namespace_args(self.namespace)
        # a controller of your own need not publish a ControllerState: observers do not wait
        no_state = [NO_STATE_OPTION] if self.controller_command else []
        if node.observer:
            args = [str(self.bag), *self.bag_split] if node.name == "recorder" else []
            args += no_state
            if self.csv is not None:
                args += ["--csv", str(self.csv)] + (["--quiet"] if self.quiet else [])
                if self.controller_command:  # r of the progress line, without a state
                    args += ["--well", self.well_file or str(config_dir() / "well.yaml")]
                    args += ["--scenario", self.scenario_file] if self.scenario_file else []
                args += ["--live", self.live] if self.live else []
            return args + (["--ros-args", *ros] if ros else [])
        values = dict(self.params.get(node.name, {}))
        values.setdefault("well_file", self.well_file or str(config_dir() / "well.yaml"))
        if self.scenario_file:
            values.setdefault("scenario_file", self.scenario_file)
        if node.name == "controller" and self.design:
            values.setdefault("design", self.design)
        if node.name == "plant":
            for name, value in (("time_mode", self.mode), ("time_scale", self.scale),
                                ("duration", self.duration)):
                if value is not None:
                    values.setdefault(name, float(value) if name != "time_mode" else value)
            values.setdefault("wait_for", ",".join(self.awaited()))
        if node.name == "controller" and self.controller_command:
            # its own parameters only (ours would be ignored or refused), named "controller"
            # for the plant's wait_for and the events, on the plant's clock
            values.setdefault("use_sim_time", True)
            file = self.params_files.get("controller")
            args = [*self.controller_command[1:], "--ros-args", *ros, "-r", "__node:=controller"]
            args += ["--params-file", file] if file else []
        else:
            params_file = self.params_files.get(node.name) or \
                str(config_dir() / f"{node.name}.yaml")
            args = ["--ros-args", *ros, "--params-file", params_file]
        for name, value in values.items():
            args += ["-p", f"{name}:={ros_value(value)}"]
        return args

    def awaited(self) -> list[str]:
        """The nodes the plant waits for before it starts time."""
        if self.wait_for is not None:
            return list(self.wait_for)
        return [n.name for n in self.started() if n.name != "plant"]

    def follower(self) -> str | None:
        """The observer that writes the time series and ends by itself once the run is over
        (the recorder of a recorded run, else the monitor; None: no time series)."""
        if self.csv is None:
            return None
        return "monitor" if self.bag is None else "recorder"

    def plan(self) -> list[tuple[RigNode, list[str]]]:
        """Every process of the run with its arguments, in start order."""
        return [(node, self.arguments(node)) for node in self.started()]


def run_folder(out: str, scenario: str, now: datetime) -> Path:
    """The run folder of a launch: ``out`` if given (ValueError if it holds anything: a run
    would mix with an earlier one's files, or the recorder refuse its bag), else a new
    ``runs/<date>_<time>_<scenario>`` below the working directory, as ``run_rig.sh`` makes."""
    if out:
        folder = Path(out).resolve()
        if folder.exists() and (not folder.is_dir() or any(folder.iterdir())):
            raise ValueError(f"out:={out}: {folder} is not an empty folder; give a new or "
                             "empty one, or no out:= for a new folder per run")
        return folder
    base = Path("runs", f"{now:%Y%m%d_%H%M%S}_{scenario}").resolve()
    folder, n = base, 1
    while folder.exists():  # two launches within one second
        n += 1
        folder = base.with_name(f"{base.name}_{n}")
    return folder


def launch_run(values: Mapping[str, str], now: datetime | None = None) -> RigRun:
    """The run that ``launch/rig.launch.py`` starts, from its launch arguments (text):
    scenario, mode, scale, namespace, duration ("" = the scenario's), record, out ("" = a new
    folder, :func:`run_folder`), well ("" = the installed config's), controller ("" = ours,
    else a command line), design ("" = the scenario's, else the default) and live ("" = no
    live view, else ``[HOST:]PORT``)."""
    from ..scenarios import get_scenario, scenario_path

    scenario = scenario_path(values["scenario"]).resolve()
    duration = float(values["duration"]) if values["duration"] else \
        float(get_scenario(str(scenario)).duration)
    record = values["record"].strip().lower()
    if record not in ("true", "false"):
        raise ValueError(f"record must be true or false, got {values['record']!r}")
    out = run_folder(values["out"], scenario.stem, now or datetime.now())
    well = values.get("well", "")
    return RigRun(str(scenario), values["mode"], float(values["scale"]), duration,
                  values["namespace"], str(out / "timeseries.csv"), False,
                  str(out / "bag") if record == "true" else None,
                  well_file=str(Path(well).resolve()) if well else None,
                  controller_command=shlex.split(values.get("controller", "")),
                  design=values.get("design", ""), live=values.get("live", ""))


#: s: how long a process that ended by itself with exit 0 before the plant may wait for the
#: plant's exit 0 (the run's end) before it counts as dead (as in ``run_rig.sh``)
END_WAIT = 30.0


class ProcessDiedError(RuntimeError):
    """A process of the run died: the run is over, with an error."""


@dataclass
class RunWatch:
    """``run_rig.sh``'s rules for the exits of a run's processes, for ``rig.launch.py``.

    Any exit other than 0 is a death, at any time before the run's end. The plant's exit 0
    is the run's end; the follower (:meth:`RigRun.follower`: the observer that writes the
    time series, which exits by itself once the plant has gone) ends the launch (without
    one, the plant's exit does). Another process that ends by itself with exit 0 (a
    controller of your own that stops on the end-of-run status, the follower) while the plant
    still runs is done only if the plant ends within :data:`END_WAIT` s.
    """

    names: Sequence[str]  #: the processes of the run
    follower: str | None = "monitor"  #: the observer that ends by itself (None: none)
    ended: set[str] = field(default_factory=set)  #: those that exited 0
    over: bool = False  #: the launch is stopping the rest: exits no longer count

    @property
    def plant_ended(self) -> bool:
        """The plant has exited 0: the run is over."""
        return "plant" in self.ended

    def exited(self, name: str, returncode: int) -> str:
        """What an exit means: "end" (stop the others, the run is complete), "wait"
        (:meth:`check` after :data:`END_WAIT` s) or "" (nothing to do); ProcessDiedError on a
        death."""
        if self.over:
            return ""
        if returncode != 0:
            self.over = True
            raise ProcessDiedError(f"{name} died (exit {returncode}); the run is stopped")
        self.ended.add(name)
        if self.plant_ended and (self.follower in self.ended
                                 or self.follower not in self.names):
            self.over = True
            return "end"
        return "" if self.plant_ended else "wait"

    def stopping(self) -> None:
        """The launch is shutting down (the run's end, a death, Ctrl-C): exits from now on
        are the stop's."""
        self.over = True

    def check(self, name: str) -> None:
        """ProcessDiedError unless the plant has ended since ``name`` ended with exit 0."""
        if not (self.over or self.plant_ended):
            self.over = True
            raise ProcessDiedError(f"{name} ended (exit 0) but the plant did not end the run "
                                   f"within {END_WAIT:g} s; the run is stopped")
