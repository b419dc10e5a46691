"""package.xml dependencies match what each package imports (rosdep keys for PyPI modules)."""

import ast
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("mpd_common", "mpd_plant_sim", "mpd_estimator", "mpd_l1_controller", "mpd_rig")
#: the rosdep key of each non-ROS module (mcap has none of its own: mcap-ros2-support's pip
#: key installs it)
KEYS = {"numpy": "python3-numpy", "scipy": "python3-scipy", "yaml": "python3-yaml",
        "matplotlib": "python3-matplotlib", "mcap": "mcap-ros2-support",
        "mcap_ros2": "mcap-ros2-support", "hypothesis": "python3-hypothesis",
        "pytest": "python3-pytest", "rosbags": "python3-rosbags-pip",
        "grimp": "python3-grimp-pip", "foxglove": "python3-foxglove-sdk-pip",
        "tornado": "python3-tornado"}
#: used without an import: pytest plugins the suite's configuration loads
PLUGINS = {"python3-pytest-timeout"}
LOCAL = {"test", "conftest", "benchlib", "netlab",  # netlab: test/hosts/netlab.py
         "foxglove_client"}  # test/tools/foxglove_client.py


def imported(paths) -> set[str]:
    """rosdep keys / ROS packages of the modules imported by these files."""
    names = set()
    for path in paths:
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                names |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names.add(node.module.split(".")[0])
    names -= set(sys.stdlib_module_names) | LOCAL | {"setuptools"}
    return {KEYS.get(n, n) for n in names}


def declared(pkg: str) -> tuple[set[str], set[str]]:
    root = ET.parse(ROOT / "src" / pkg / "package.xml").getroot()
    return ({e.text for e in root.iter("exec_depend")}, {e.text for e in root.iter("test_depend")})


@pytest.mark.parametrize("pkg", PACKAGES)
def test_exec_and_test_dependencies_are_exactly_the_imports(pkg):
    exec_deps, test_deps = declared(pkg)
    code = imported((ROOT / "src" / pkg / pkg).rglob("*.py")) - {pkg}
    assert exec_deps == code, f"declared but not imported: {sorted(exec_deps - code)}; " \
                              f"imported but not declared: {sorted(code - exec_deps)}"
    tests = imported((ROOT / "src" / pkg / "test").rglob("*.py")) - {pkg} - exec_deps
    extra = test_deps - tests - PLUGINS
    if pkg == "mpd_rig":  # the composing package also declares what the suite in test/ needs
        tests |= imported([*(ROOT / "test").glob("*.py"), *(ROOT / "test" / "tools").glob("*.py"),
                            ROOT / "conftest.py"]) - exec_deps \
            - set(PACKAGES) - {"mpd_interfaces"}
        extra = test_deps - tests - PLUGINS
    assert tests <= test_deps, f"tests import undeclared {sorted(tests - test_deps)}"
    assert not extra, f"declared test dependencies not imported: {sorted(extra)}"
