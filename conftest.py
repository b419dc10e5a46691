"""Repository-wide pytest hook: keep the .venv install of src/ in sync before tests import it.

The ament_python packages are installed NON-editable into .venv (their data files must land in
.venv/share), so after an edit in src/ a plain `python -m pytest` would test the old installed
copy. This runs scripts/setup_env.sh first (about 0.1 s when nothing changed, a second or two
when a package changed). scripts/test.sh has already run it and sets MPD_ENV_SYNCED=1; set
MPD_ENV_SYNCED=1 yourself to skip it.
"""

import os
import pathlib
import subprocess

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


#: the files that take longest on a worker (2026-12-24, two workers, seconds of their tests in
#: the fresh-clone CI): pytest-xdist's --dist loadfile hands files out in collection order as
#: workers come free, so these go first and the two workers finish close together
_LONGEST_FIRST = (
    "test/test_rig_ros.py",  # about 350
    "test/test_montecarlo.py",  # about 280
    "test/test_colcon_workspace.py",  # about 215
    "test/test_montecarlo_dask.py",  # about 130
    "test/test_benchmark.py",  # about 130
    "test/test_external_controller.py",  # about 130
    "test/test_montecarlo_store.py",
    "test/test_paper_offline.py",
    "test/test_bags.py",
    "test/test_ros_events.py",
    "test/test_condition_9.py",
    "test/test_adaptation_offline.py",
    "test/test_monitor_streaming.py",
    "test/test_run_rig.py",
)


def pytest_collection_modifyitems(session, config, items):
    """On xdist workers, the longest files first (each file's tests keep their order)."""
    if "PYTEST_XDIST_WORKER" not in os.environ:
        return
    missing = [path for path in _LONGEST_FIRST if not (_ROOT / path).exists()]
    if missing:
        raise pytest.UsageError(f"conftest.py _LONGEST_FIRST names missing files: {missing}")
    rank = {path: i for i, path in enumerate(_LONGEST_FIRST)}

    def key(item):
        path = pathlib.Path(str(item.path)).resolve().relative_to(_ROOT).as_posix()
        return rank.get(path, len(rank))

    items.sort(key=key)
