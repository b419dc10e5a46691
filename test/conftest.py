"""Fixtures of the repository-level tests: a distinct ROS_DOMAIN_ID per test, rig processes."""

import itertools
import os
import time
from pathlib import Path

import pytest
import rclpy
from mpd_rig.processes.launcher import RigProcesses
from mpd_rig.scenarios import get_scenario
from rclpy.experimental import EventsExecutor

#: pytest-xdist's worker (gwN) of this process and how many there are: worker N takes every
#: domain N modulo the count, so concurrent tests of two workers never share one
_WORKER = int(os.environ.get("PYTEST_XDIST_WORKER", "gw0").removeprefix("gw"))
_WORKERS = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1"))
#: the run's base domain: ROS_DOMAIN_ID, else from the pid of the run (xdist: its controller's)
_RUN_PID = os.getppid() if "PYTEST_XDIST_WORKER" in os.environ else os.getpid()
_BASE = int(os.environ.get("ROS_DOMAIN_ID", str(_RUN_PID % 100))) % 100
_COUNTER = itertools.count(1)


def _test_domains() -> range:
    """The domains the tests of this run take: MPD_TEST_DOMAINS ("FIRST-LAST", within 101-200;
    scripts/test.sh gives its two concurrent phases disjoint ranges), else 101-200."""
    text = os.environ.get("MPD_TEST_DOMAINS", "101-200")
    first, _, last = text.partition("-")
    domains = range(int(first), int(last or first) + 1)
    if not domains or domains[0] < 101 or domains[-1] > 200:
        raise pytest.UsageError(f"MPD_TEST_DOMAINS must be FIRST-LAST within 101-200, got {text!r}")
    if len(domains) % _WORKERS:  # else two workers' counters would meet on one domain
        raise pytest.UsageError(f"MPD_TEST_DOMAINS {text!r}: {len(domains)} domains do not "
                                f"divide among {_WORKERS} workers")
    return domains


_DOMAINS = _test_domains()


@pytest.fixture
def domain_id() -> int:
    """A ROS domain of this test alone, in the run's range (101..200): the run's base domain
    plus this worker's own counter (offsets base + N, base + N + workers, ... for worker N)."""
    return _DOMAINS[(_BASE + next(_COUNTER) * _WORKERS + _WORKER) % len(_DOMAINS)]


@pytest.fixture
def rig(tmp_path, domain_id):
    """A factory of RigProcesses in this test's folder and domain; all stopped at the end."""
    made = []

    def make(sub: str = "", **kwargs) -> RigProcesses:
        r = RigProcesses(tmp_path / sub if sub else tmp_path, domain_id, **kwargs)
        made.append(r)
        return r

    yield make
    for r in made:
        r.stop_all()


@pytest.fixture
def ros(domain_id):
    """An rclpy node of the test itself, in the test's domain, with an executor."""
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain_id)
    node = rclpy.create_node("tester", context=context)
    executor = EventsExecutor(context=context)
    executor.add_node(node)
    yield node, executor
    executor.shutdown()
    node.destroy_node()
    rclpy.try_shutdown(context=context)


@pytest.fixture
def spin_until(ros):
    """``spin_until(predicate, what, timeout=120)``: spin the test node until predicate()."""
    _, executor = ros

    def spin(predicate, what: str, timeout: float = 120.0) -> None:
        deadline = time.monotonic() + timeout
        while not predicate():
            assert time.monotonic() < deadline, f"timed out waiting for {what}"
            executor.spin_once(timeout_sec=0.05)

    return spin


@pytest.fixture
def scenario_file(tmp_path):
    """paper_integrated shortened to 36 s (its bounds start at 35 s), as a scenario file."""
    shipped = Path(get_scenario("paper_integrated").path).read_text(encoding="utf-8")
    path = tmp_path / "short.yaml"
    path.write_text(shipped.replace("duration: 100.0", "duration: 36.0"), encoding="utf-8")
    assert get_scenario(str(path)).duration == 36.0
    return path
