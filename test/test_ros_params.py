"""Node parameters through the standard parameter services, as `ros2 param` uses them."""

import functools
import subprocess
import time

import pytest
from mpd_common.ros import topics
from mpd_estimator.specs import SPECS as ESTIMATOR_SPECS
from mpd_interfaces.msg import AppliedChange as AppliedChangeMsg
from mpd_l1_controller.designs import DESIGNS
from mpd_l1_controller.specs import SPECS as CONTROLLER_SPECS
from mpd_plant_sim.specs import SPECS as PLANT_SPECS
from mpd_rig.cli.ros_client import ask, set_parameters
from mpd_rig.processes.launcher import executable
from rcl_interfaces.msg import ParameterType
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient

TIMEOUT = 30.0


def call(executor, send):
    """The answer to ``send()``, a parameter service request (sent again if lost)."""
    return ask(executor, send, TIMEOUT, "parameter service")


@pytest.fixture
def idle_rig(rig):
    # a rig whose time never starts: the plant waits for a node that does not exist
    r = rig(params={"plant": {"wait_for": "estimator,controller,nobody",
                              "start_timeout": 600.0}})
    for node in ("estimator", "controller", "plant"):
        r.start_node(node)
    return r


def clients(ros, names):
    node, executor = ros
    out = {}
    for name in names:
        c = AsyncParameterClient(node, name)
        assert c.wait_for_services(timeout_sec=TIMEOUT), f"/{name} parameter services"
        out[name] = c
    return out


def test_parameters_are_declared_with_descriptors(ros, idle_rig):
    node, executor = ros
    cs = clients(ros, ("plant", "estimator", "controller"))
    for name, specs in (("plant", PLANT_SPECS), ("estimator", ESTIMATOR_SPECS),
                        ("controller", CONTROLLER_SPECS)):
        listed = set(call(executor, cs[name].list_parameters).result.names)
        assert set(specs) | {"use_sim_time"} <= listed, name
    (d,) = call(executor, lambda: cs["plant"].describe_parameters(["q_pump"])).descriptors
    assert d.type == ParameterType.PARAMETER_DOUBLE and "[m^3/s]" in d.description
    assert (d.floating_point_range[0].from_value, d.floating_point_range[0].to_value) == (0.0,
                                                                                        0.1)
    (d,) = call(executor, lambda: cs["plant"].describe_parameters(["dt"])).descriptors
    assert d.read_only
    (d,) = call(executor, lambda: cs["controller"].describe_parameters(["law"])).descriptors
    assert "piecewise_constant" in d.description
    (v,) = call(executor, lambda: cs["plant"].get_parameters(["use_sim_time"])).values
    assert v.bool_value is True


def test_sets_are_validated_with_reasons(ros, idle_rig):
    node, executor = ros
    refused: list[AppliedChangeMsg] = []
    node.create_subscription(AppliedChangeMsg, topics.REFUSED.name, refused.append,
                             topics.REFUSED.qos)
    cs = clients(ros, ("plant", "estimator", "controller"))

    answers = []  # (node, parameter, the reason the caller got) of every refusal

    def set_one(name, param, value):
        (res,) = set_parameters(executor, cs[name], [Parameter(param, value=value)], TIMEOUT,
                                name)
        if not res.successful:
            answers.append((name, param, res.reason))
        return res

    res = set_one("plant", "q_pump", 0.5)
    assert not res.successful and "out of range" in res.reason
    res = set_one("plant", "dt", 0.02)
    assert not res.successful and "read-only" in res.reason
    res = set_one("estimator", "gamma_1", 900.0)
    assert not res.successful and "unstable" in res.reason
    res = set_one("controller", "omega_max", -10.0)  # below omega_min: inconsistent bounds
    assert not res.successful and "omega bounds" in res.reason
    res = set_one("controller", "law", "euler")
    assert not res.successful and res.reason.endswith("got 'euler'")
    res = set_one("plant", "q_pump", 0)  # an integer for a double
    assert not res.successful and "Wrong parameter type" in res.reason
    res = set_one("plant", "time_mode", "free")  # read-only, of the node's own parameters
    assert not res.successful and "read-only" in res.reason
    res = set_one("plant", "q_pmup", 1.0)  # a name never declared: named, the nearest too
    assert res.reason == ("parameter 'q_pmup' is not declared by /plant; did you mean q_pump? "
                          "(ros2 param list /plant)"), res.reason
    # every refusal, rclpy's own (range, type, read-only) and the cores', is published once
    # on /mpd/refused_changes, with the reason the caller got
    expected = [("plant", "q_pump", "out of range"), ("plant", "dt", "read-only"),
                ("estimator", "gamma_1", "unstable"), ("controller", "omega_max", "omega bounds"),
                ("controller", "law", "got 'euler'"), ("plant", "q_pump", "Wrong parameter type"),
                ("plant", "time_mode", "read-only"), ("plant", "q_pmup", "not declared")]
    spin = time.monotonic() + TIMEOUT
    while len(refused) < len(expected) and time.monotonic() < spin:
        executor.spin_once(timeout_sec=0.1)
    executor.spin_once(timeout_sec=0.5)  # and no second report of any of them
    got = [(m.node, m.parameter, m.reason) for m in refused]
    assert len(got) == len(expected) and not any(m.accepted for m in refused), got
    for want in expected:
        assert len([g for g in got if g[:2] == want[:2] and want[2] in g[2]]) == 1, (want, got)
    assert sorted(got) == sorted(answers)  # the very text the caller got
    assert "refused plant.q_pump at t=0.000s: Parameter q_pump out of range" \
        in idle_rig.log("plant")
    for name, param, value in (("plant", "q_pump", 0.004), ("controller", "r", 350.0),
                               ("estimator", "telemetry_correction", False)):
        assert set_one(name, param, value).successful
        (v,) = call(executor, functools.partial(cs[name].get_parameters, [param])).values
        got = {ParameterType.PARAMETER_DOUBLE: v.double_value,
               ParameterType.PARAMETER_BOOL: v.bool_value}[v.type]
        assert got == value
    assert "applied t=0.000s plant.q_pump: 0.01 -> 0.004 (parameter)" in idle_rig.log("plant")
    assert "refused" in idle_rig.log("estimator")


def test_mpd_param_and_mpd_event_command_line(idle_rig):
    def cli(*args):
        return subprocess.run([executable(args[0]), *args[1:]], capture_output=True, text=True,
                              env=idle_rig.env, timeout=120)

    out = cli("mpd-param", "describe", "/plant", "q_pump")
    assert out.returncode == 0 and "Range: [0.0, 0.1]" in out.stdout, out.stderr
    out = cli("mpd-param", "set", "/plant", "q_back", "0")  # an integer for a double: sent as 0.0
    assert out.returncode == 0, out.stderr
    out = cli("mpd-param", "get", "/plant", "q_back")
    assert out.stdout.strip() == "Double value is: 0.0"
    out = cli("mpd-param", "set", "/plant", "q_pump", "0.5")
    assert out.returncode == 1 and "out of range" in out.stderr
    out = cli("mpd-param", "get", "/plant", "no_such")
    assert out.returncode == 1 and "no parameter" in out.stderr
    out = cli("mpd-param", "list", "/controller")
    assert "  gamma_sigma" in out.stdout.splitlines()
    out = cli("mpd-event", "plant", "q_pmp", "0.01")
    assert out.returncode == 1 and "unknown parameter" in out.stderr, out.stdout + out.stderr
    out = cli("mpd-event", "controller", "r", "350.0", "--at", "30")
    assert out.returncode == 0 and "at t = 30 s" in out.stdout, out.stderr


def test_a_parameter_file_with_the_replaced_gamma_c_is_refused_at_start(rig):
    # rclpy would ignore an undeclared parameter silently; the node refuses to start instead
    r = rig(params={"controller": {"gamma_c": 0.004}})
    r.start_node("controller")
    assert r.wait("controller", TIMEOUT) != 0
    log = r.log("controller")
    assert "gamma_c" in log and "gamma_omega, gamma_theta, gamma_sigma" in log, log


def test_a_node_started_without_use_sim_time_sets_it(idle_rig, ros):
    # the stale-data timers must run on the plant's clock; a wall-clock node would flap alarms
    node, executor = ros
    idle_rig.start("estimator2", [executable("estimator_node"), "--ros-args", "-r",
                                  "__node:=estimator2", "-p", "use_sim_time:=false"])
    client = AsyncParameterClient(node, "estimator2")
    assert client.wait_for_services(timeout_sec=TIMEOUT)
    (value,) = call(executor, lambda: client.get_parameters(["use_sim_time"])).values
    assert value.bool_value is True
    assert "use_sim_time was false: set to true" in idle_rig.log("estimator2")


@pytest.mark.parametrize(("topic", "writer", "reader"), [
    ("/mpd/choke_command", "controller", "plant"),
    ("/mpd/estimate", "estimator", "controller"),
    ("/mpd/truth", "plant", "controller")])
def test_the_loop_takes_no_history_the_observers_may(rig, ros, topic, writer, reader):
    # the writer keeps a history for an observer matched late, but a node of the loop
    # started again must not receive the (up to 2000) frames or commands of an earlier run:
    # its subscription is volatile, as `ros2 topic info -v` shows
    from rclpy.qos import DurabilityPolicy

    node, executor = ros
    # the controller reads the truth only when it is fed back (decoupled)
    feedback = "truth" if topic == "/mpd/truth" else "estimate"
    r = rig(params={"plant": {"wait_for": "estimator,controller,nobody"},
                    "controller": {"feedback": feedback}})
    for name in ("estimator", "controller", "plant"):
        r.start_node(name)
    deadline = time.monotonic() + TIMEOUT
    while True:
        subs = {i.node_name: i for i in node.get_subscriptions_info_by_topic(topic)}
        pubs = {i.node_name: i for i in node.get_publishers_info_by_topic(topic)}
        if reader in subs and writer in pubs:
            break
        assert time.monotonic() < deadline, f"{reader} or {writer} never appeared on {topic}"
        executor.spin_once(timeout_sec=0.1)
    assert subs[reader].qos_profile.durability == DurabilityPolicy.VOLATILE
    assert pubs[writer].qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL


def test_the_controller_starts_from_its_named_design(ros, rig, tmp_path):
    # the design -p names wins over the scenario's, a gain -p or the scenario gives wins over
    # the design's; without -p the scenario's design; design is read-only once started
    node, executor = ros
    scenario = tmp_path / "design.yaml"
    scenario.write_text("name: design\nduration: 10.0\ninitial:\n  controller: "
                        "{design: paper, tau_0: 0.5}\n")
    chosen = rig("a", scenario=str(scenario), namespace="a",
                 params={"controller": {"design": "gentle", "k": -0.12}})
    scenarios = rig("b", scenario=str(scenario), namespace="b")
    bad = rig("c", namespace="c", params={"controller": {"design": "fast"}})
    for r in (chosen, scenarios, bad):
        r.start_node("controller")
    names = ["design", "a_m", "k", "lead_tau", "tau_0"]

    def values(name):
        client = AsyncParameterClient(node, name)
        assert client.wait_for_services(timeout_sec=TIMEOUT), name
        got = call(executor, functools.partial(client.get_parameters, names)).values
        return client, [v.string_value or v.double_value for v in got]

    client, got = values("/a/controller")
    gentle, paper = DESIGNS["gentle"].values, DESIGNS["paper"].values
    assert got == ["gentle", gentle["a_m"], -0.12, gentle["lead_tau"], 0.5]
    _, got = values("/b/controller")
    assert got == ["paper", paper["a_m"], paper["k"], paper["lead_tau"], 0.5]
    (d,) = call(executor, lambda: client.describe_parameters(["design"])).descriptors
    assert d.read_only and "one of: default, aggressive_9, gentle, paper" in d.description
    (res,) = set_parameters(executor, client, [Parameter("design", value="paper")], TIMEOUT,
                            "controller")
    assert not res.successful and "read-only" in res.reason
    log = chosen.log("controller")
    assert "controller design gentle (from parameter file or -p)" in log
    assert "from parameter file or -p: k -0.12" in log and "from scenario: tau_0 0.5" in log
    assert "controller design paper (from scenario)" in scenarios.log("controller")
    assert bad.wait("controller", TIMEOUT) != 0
    assert ("unknown design 'fast'; the designs are: default, aggressive_9, gentle"
            in bad.log("controller"))
