"""Repository-wide pytest hooks: keep the .venv install of src/ in sync before tests import it,
and keep the tests that need ROS out of the fast tier.

The ament_python packages are installed NON-editable into .venv (their data files must land in
.venv/share), so after an edit in src/ a plain `python -m pytest` would test the old installed
copy. This runs scripts/setup_env.sh first (about 0.1 s when nothing changed, a second or two
when a package changed). scripts/test.sh has already run it and sets MPD_ENV_SYNCED=1; set
MPD_ENV_SYNCED=1 yourself to skip it.

The ``ros`` marker: a test that starts rclpy, ROS processes or a rig, or builds the workspace
with colcon. ``scripts/test.sh --fast`` runs the others (``-m "not ros"``). A test that takes
a ROS domain (the ``domain_id`` fixture, which every rig and test node of test/conftest.py
uses) is marked so here; any other test runs with rclpy refused in its process and an invalid
ROS_DOMAIN_ID in its environment, so one that starts rclpy or a node without the marker fails
(in both tiers) instead of slipping into the fast one.

The ``offline`` fixture: the offline runs several test files repeat with the same inputs,
each computed once per session.
"""

import contextlib
import os
import pathlib
import subprocess
import types

import pytest

_ROOT = pathlib.Path(__file__).resolve().parent


def pytest_sessionstart(session):
    if os.environ.get("MPD_ENV_SYNCED") == "1":
        return
    result = subprocess.run(
        ["bash", str(_ROOT / "scripts" / "setup_env.sh"), "--no-recreate"],
        capture_output=True,
        text=True,
        check=False,
    )
    if result.returncode != 0:
        raise pytest.UsageError(
            "scripts/setup_env.sh failed:\n" + result.stdout[-3000:] + result.stderr[-3000:]
        )
    reporter = session.config.pluginmanager.get_plugin("terminalreporter")
    if reporter is not None:
        for line in result.stdout.splitlines():
            if "up to date" not in line:
                reporter.write_line(line)
    os.environ["MPD_ENV_SYNCED"] = "1"


#: the ROS_DOMAIN_ID of a test not marked ros: a node it starts fails, naming the cause
NO_ROS_DOMAIN = "none-in-a-test-not-marked-ros"


def pytest_itemcollected(item):
    """A test taking a ROS domain is marked ros (before -m selects)."""
    if "domain_id" in getattr(item, "fixturenames", ()):
        item.add_marker(pytest.mark.ros)


def _refuse_rclpy(*args, **kwargs):
    raise RuntimeError("this test starts rclpy: mark it @pytest.mark.ros (or give it the "
                       "domain_id fixture), it is no test of scripts/test.sh --fast")


@contextlib.contextmanager
def _without_ros():
    """rclpy refused in this process and an invalid ROS_DOMAIN_ID for the processes started."""
    from rclpy.context import Context

    init = Context.init
    domain = os.environ.get("ROS_DOMAIN_ID")
    Context.init = _refuse_rclpy
    os.environ["ROS_DOMAIN_ID"] = NO_ROS_DOMAIN
    try:
        yield
    finally:
        Context.init = init
        if domain is None:
            os.environ.pop("ROS_DOMAIN_ID", None)
        else:
            os.environ["ROS_DOMAIN_ID"] = domain


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """A test not marked ros whose failure names ROS_DOMAIN_ID is told why."""
    report = (yield).get_result()
    if report.failed and item.get_closest_marker("ros") is None \
            and "ROS_DOMAIN_ID" in str(report.longrepr):
        report.sections.append(("ros marker", f"ROS_DOMAIN_ID was {NO_ROS_DOMAIN!r}: this "
                                "test started a ROS node; mark it @pytest.mark.ros"))


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    """Set-up, call and tear-down of a test not marked ros run without ROS."""
    if item.get_closest_marker("ros") is not None:
        yield
        return
    with _without_ros():
        yield


class OfflineRuns:
    """Offline runs (mpd_rig.offline) shared by the tests of a session, each computed once per
    scenario and controller overrides (``controller`` keywords, as ``--set controller.*``).
    Results are read-only: a test cannot change what another one reads."""

    def __init__(self) -> None:
        self._cache: dict = {}

    def _once(self, what: str, name: str, controller: dict, compute):
        key = (what, name, tuple(sorted(controller.items())))
        if key not in self._cache:
            self._cache[key] = compute()
        return self._cache[key]

    def run(self, name: str, **controller) -> types.MappingProxyType:
        """The columns of scenario ``name`` run offline (``simulate(...).data``)."""
        from mpd_rig.offline.simulation import simulate
        from mpd_rig.scenarios import get_scenario

        def compute():
            data = simulate(get_scenario(name), {"controller": controller}).data
            for column in data.values():
                column.flags.writeable = False
            return types.MappingProxyType(data)

        return self._once("run", name, controller, compute)

    def reservoir_step(self, name: str, **controller):
        """mpd_rig.design.adaptation.reservoir_step of scenario ``name`` (a named tuple)."""
        from mpd_rig.design.adaptation import reservoir_step

        return self._once("reservoir_step", name, controller,
                          lambda: reservoir_step(name, controller))

    def plugging_fraction(self, **controller) -> float:
        """mpd_rig.design.adaptation.plugging_fraction of these controller values."""
        from mpd_rig.design.adaptation import plugging_fraction

        return self._once("plugging_fraction", "", controller,
                          lambda: plugging_fraction(controller))


@pytest.fixture(scope="session")
def offline() -> OfflineRuns:
    """The session's shared offline runs (:class:`OfflineRuns`)."""
    return OfflineRuns()
