"""The workspace builds with colcon into the layout a ROS 2 user gets.

The ament_python packages: `colcon build` (default isolated install, plain copies) of a clean
copy of them and of config/ in a temporary folder, on .venv as the underlay: executables in
install/<pkg>/lib/<pkg>/ (where `ros2 run` and launch_ros look), share/<pkg>/package.xml, the
config and launch files, the ament index; and the install space, sourced, runs its own
packages and finds their config by the ament index.

mpd_interfaces (ament_cmake): not built again here. scripts/setup_env.sh has built it from
src/ with colcon (merged install into .venv, the underlay above); a CMake package installs the
same tree under any prefix, so its manifest, ament index entry and messages are checked under
.venv as colcon installed them (its colcon package marker, the files equal to src/'s), and
the overlay's `mpd_interfaces.msg` is the underlay's. Not covered: the isolated layout's
per-package environment hooks of mpd_interfaces (colcon and ament_cmake's, no file of ours).
"""

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.ros  # a colcon build of the workspace
ROOT = Path(__file__).resolve().parent.parent
#: built by this test: every package of src/ but mpd_interfaces
PYTHON_PACKAGES = ("mpd_common", "mpd_plant_sim", "mpd_estimator", "mpd_l1_controller",
                   "mpd_rig")
UNDERLAY = Path(sys.prefix)  # .venv: the ROS 2 wheels and the set-up's colcon install of src/


def console_scripts(pkg: str) -> list[str]:
    """The console scripts a package's setup.py declares (none for an ament_cmake one)."""
    setup = ROOT / "src" / pkg / "setup.py"
    if not setup.exists():
        return []
    text = setup.read_text()
    block = re.search(r"'console_scripts':\s*\[(.*?)\]", text, re.S)
    return re.findall(r"'([\w-]+) = [\w.]+:\w+'", block.group(1)) if block else []


@pytest.fixture(scope="module")
def install(tmp_path_factory):
    """The isolated install space of the ament_python packages, built on the underlay."""
    ws = tmp_path_factory.mktemp("ws")
    ignore = shutil.ignore_patterns("build", "*.egg-info", "__pycache__", ".*_cache")
    for pkg in PYTHON_PACKAGES:
        shutil.copytree(ROOT / "src" / pkg, ws / "src" / pkg, ignore=ignore)
    shutil.copytree(ROOT / "config", ws / "config", ignore=ignore)
    env = {**os.environ, "AMENT_PREFIX_PATH": str(UNDERLAY), "CMAKE_PREFIX_PATH": str(UNDERLAY)}
    out = subprocess.run(
        [str(UNDERLAY / "bin" / "colcon"), "--log-base", "log", "build"],
        cwd=ws, env=env, capture_output=True, text=True, timeout=1200)
    assert out.returncode == 0, out.stdout[-4000:] + out.stderr[-4000:]
    install = ws / "install"
    built = sorted(p.name for p in install.iterdir() if p.is_dir())
    assert built == sorted(PYTHON_PACKAGES), built
    return install


def in_install(install: Path, command: str) -> subprocess.CompletedProcess:
    """Run a shell command after sourcing the install space, as a ROS user does."""
    env = {k: v for k, v in os.environ.items()
           if k not in ("MPD_CONFIG_DIR", "PYTHONPATH", "AMENT_PREFIX_PATH")}
    env["AMENT_PREFIX_PATH"] = str(UNDERLAY)
    return subprocess.run(["sh", "-c", f". {install}/setup.sh && {command}"], env=env,
                          capture_output=True, text=True, timeout=120)


@pytest.mark.timeout(1500)
@pytest.mark.parametrize("pkg", ("mpd_interfaces",) + PYTHON_PACKAGES)
def test_each_package_installs_its_manifest_index_entry_and_executables(install, pkg):
    # mpd_interfaces: its colcon install in the underlay (module docstring)
    prefix = UNDERLAY if pkg == "mpd_interfaces" else install / pkg
    if pkg == "mpd_interfaces":
        assert (UNDERLAY / "share" / "colcon-core" / "packages" / pkg).is_file()
        assert (prefix / "share" / pkg / "package.xml").read_text() \
            == (ROOT / "src" / pkg / "package.xml").read_text()
    assert (prefix / "share" / pkg / "package.xml").is_file()
    assert (prefix / "share" / "ament_index" / "resource_index" / "packages" / pkg).is_file()
    scripts = console_scripts(pkg)
    if pkg in ("mpd_plant_sim", "mpd_estimator", "mpd_l1_controller", "mpd_rig"):
        assert scripts, f"{pkg} declares no console scripts"
    for name in scripts:
        exe = prefix / "lib" / pkg / name
        assert exe.is_file() and os.access(exe, os.X_OK), exe
        assert not (prefix / "bin" / name).exists(), f"{name} also in bin/"


@pytest.mark.timeout(1500)
def test_config_launch_file_and_messages_are_installed(install):
    config = install / "mpd_rig" / "share" / "mpd_rig" / "config"
    for name in ("well.yaml", "plant.yaml", "estimator.yaml", "controller.yaml"):
        assert (config / name).is_file(), name
    assert (config / "scenarios" / "paper_integrated.yaml").is_file()
    assert (install / "mpd_rig" / "share" / "mpd_rig" / "launch" / "rig.launch.py").is_file()
    assert (install / "mpd_common" / "share" / "mpd_common" / "config" / "well.yaml").read_text() \
        == (ROOT / "config" / "well.yaml").read_text()
    # the messages of src/mpd_interfaces/msg, as the underlay's colcon install has them
    installed = UNDERLAY / "share" / "mpd_interfaces" / "msg"
    messages = sorted((ROOT / "src" / "mpd_interfaces" / "msg").glob("*.msg"))
    assert "TopsideFrame.msg" in [m.name for m in messages]
    for msg in messages:
        assert (installed / msg.name).read_text() == msg.read_text(), msg.name


@pytest.mark.timeout(1500)
def test_the_install_space_runs_its_own_packages_and_finds_config_by_the_ament_index(install):
    out = in_install(install, "python -c 'import mpd_plant_sim, mpd_interfaces.msg as m; "
                              "m.TopsideFrame(); print(mpd_plant_sim.__file__); print(m.__file__)'")
    assert out.returncode == 0, out.stderr
    own, messages = out.stdout.splitlines()
    assert own.startswith(str(install / "mpd_plant_sim")), out.stdout
    assert messages.startswith(str(UNDERLAY)), out.stdout  # the underlay's mpd_interfaces
    out = in_install(install, f"{install}/mpd_rig/lib/mpd_rig/mpd-scenario path paper_integrated")
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == str(install / "mpd_rig" / "share" / "mpd_rig" / "config" /
                                     "scenarios" / "paper_integrated.yaml")
    out = in_install(install, "python -c 'from mpd_common.well import default_well_file; "
                              "print(default_well_file())'")
    assert out.stdout.strip() == str(install / "mpd_common" / "share" / "mpd_common" / "config" /
                                     "well.yaml"), out.stderr
