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
