"""``ros2 launch mpd_rig rig.launch.py [scenario:=NAME] [mode:=lockstep|free] [scale:=N]
[namespace:=NS] [duration:=S] [record:=true|false] [out:=DIR] [well:=FILE]
[controller:=CMD] [design:=NAME] [live:=[HOST:]PORT]``: the whole rig.

For users on a full ROS 2 install (launch and launch_ros); ``scripts/run_rig.sh`` stays the
primary start. Both start what :mod:`mpd_rig.processes.rig_plan` lists, in its order and
with its arguments (one table of nodes, parameter files and start order), so the two cannot
drift. Each node is a launch_ros ``Node`` of its package (``lib/<package>/<executable>``);
the arguments carry the parameter files, the scenario and the namespace remappings. As with
``run_rig.sh`` (:class:`mpd_rig.processes.rig_plan.RunWatch` holds its rules), the launch
ends with the run: once the run's observer (the recorder of a recorded run, else the
monitor) has written the end of the run every other process is stopped; when a process dies,
the others are stopped (the bag closed) and ``ros2 launch`` exits 1, naming it. Without
``out:=`` each launch writes a new folder ``runs/<date>_<time>_<scenario>``; an ``out:=``
folder that is not empty is refused before anything starts.
"""

from __future__ import annotations

from pathlib import Path

from launch import LaunchDescription
from launch.actions import (
    DeclareLaunchArgument,
    EmitEvent,
    ExecuteProcess,
    LogInfo,
    OpaqueFunction,
    RegisterEventHandler,
    TimerAction,
)
from launch.event_handlers import OnProcessExit, OnShutdown
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from mpd_l1_controller.designs import DESIGNS
from mpd_rig.processes.rig_plan import END_WAIT, RunWatch, launch_run
from mpd_rig.scenarios import DEFAULT_SCENARIO

ARGUMENTS = {
    "scenario": (DEFAULT_SCENARIO, "scenario name or YAML file (mpd-scenario list)"),
    "mode": ("lockstep", "time mode: lockstep or free"),
    "scale": ("1.0", "free-running speed, sim seconds per wall second"),
    "namespace": ("", "run the rig under /NS, with its own /NS/clock"),
    "duration": ("", "sim seconds to run (default: the scenario's duration)"),
    "record": ("true", "record a bag in the run folder"),
    "out": ("", "run folder: timeseries.csv and bag/, new or empty (default: a new "
            "runs/<date>_<time>_<scenario>)"),
    "well": ("", "the well description of every node (default: the installed well.yaml)"),
    "controller": ("", "command line of a controller node of your own, started in place of "
                   "ours (README: Bring your own controller)"),
    "design": ("", f"named design of our controller: {', '.join(DESIGNS)} (default: the "
               "scenario's, else default)"),
    "live": ("", "serve the run to Foxglove as it goes, a Foxglove WebSocket server on "
             "[HOST:]PORT (HOST default 127.0.0.1; config/foxglove_layout.json plots it; "
             "default: no live view)"),
}


def _nodes(context):
    values = {name: LaunchConfiguration(name).perform(context) for name in ARGUMENTS}
    run = launch_run(values)  # a bad argument or a used out:= folder: an error, nothing starts
    folder = Path(run.csv).parent
    folder.mkdir(parents=True, exist_ok=True)
    actions = {node.name: Node(package=node.package, executable=node.executable,
                               name=node.name, arguments=arguments, output="screen")
               if node.package else
               ExecuteProcess(cmd=[node.executable, *arguments], name=node.name, output="screen")
               for node, arguments in run.plan()}
    watch = RunWatch(list(actions), run.follower())

    def on_exit(name):
        def handle(event, _context):
            verdict = watch.exited(name, event.returncode)  # raises when a process died
            if verdict == "end":
                return [EmitEvent(event=Shutdown(reason=f"the run ended ({name} exited)"))]
            if verdict == "wait":
                return [TimerAction(period=END_WAIT, actions=[
                    OpaqueFunction(function=lambda _c: watch.check(name))])]
            return None
        return handle

    ends = [RegisterEventHandler(OnProcessExit(target_action=action, on_exit=on_exit(name)))
            for name, action in actions.items()]
    stop = RegisterEventHandler(OnShutdown(on_shutdown=lambda _e, _c: watch.stopping()))
    return [LogInfo(msg=f"run folder {folder}"), stop, *ends, *actions.values()]


def generate_launch_description() -> LaunchDescription:
    declared = [DeclareLaunchArgument(name, default_value=default, description=text)
                for name, (default, text) in ARGUMENTS.items()]
    return LaunchDescription([*declared, OpaqueFunction(function=_nodes)])
