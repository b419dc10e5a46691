"""The packages' layer contracts (pyproject.toml, ``[tool.importlinter]``), on the installed
packages: ``lint-imports`` keeps every contract, the contract of the cores lists every module of
the node packages that does not reach ROS, every module of mpd_rig is in a layer of its
sub-packages, and the rig's offline side lists every sub-package of mpd_rig that reaches no ROS."""

from __future__ import annotations

import functools
import subprocess
import sys
import tomllib
from pathlib import Path

import grimp
import pytest

ROOT = Path(__file__).resolve().parents[1]
CONFIG = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"]
CONTRACTS = {c["id"]: c for c in CONFIG["contracts"]}
#: the packages whose pure modules are cores (mpd_rig composes them; its modules may use ROS)
NODE_PACKAGES = ("mpd_common", "mpd_plant_sim", "mpd_estimator", "mpd_l1_controller")


def test_lint_imports_keeps_every_contract():
    lint = Path(sys.executable).parent / "lint-imports"
    run = subprocess.run([str(lint), "--no-cache"], cwd=ROOT, capture_output=True, text=True,
                         timeout=300)
    assert run.returncode == 0, run.stdout + run.stderr
    for contract in CONTRACTS.values():
        assert f"{contract['name']} KEPT" in run.stdout, run.stdout


@pytest.fixture(scope="module")
def graph() -> grimp.ImportGraph:
    return grimp.build_graph(*CONFIG["root_packages"], include_external_packages=True)


def _reaches_ros(graph: grimp.ImportGraph, module: str) -> bool:
    ros = CONTRACTS["cores"]["forbidden_modules"]
    return any(graph.chain_exists(module, target, as_packages=True) for target in ros
               if target in graph.modules and not target.startswith(module + "."))


def test_every_module_that_reaches_no_ros_is_a_listed_core(graph):
    cores = set(CONTRACTS["cores"]["source_modules"])
    reaches_ros = functools.partial(_reaches_ros, graph)

    modules = {m for package in NODE_PACKAGES for m in graph.find_descendants(package)
               if not m.startswith("mpd_common.ros")}
    pure = {m for m in modules if not reaches_ros(m)}
    assert pure - cores == set(), "pure modules missing from the 'cores' contract"
    assert cores - modules == set(), "the 'cores' contract lists modules that do not exist"
    assert cores & {m for m in modules if reaches_ros(m)} == set()


def _rig_parts(graph: grimp.ImportGraph) -> set[str]:
    """mpd_rig's sub-packages and root modules (mpd_rig.cli, mpd_rig.timeseries, ...)."""
    return {".".join(m.split(".")[:2]) for m in graph.find_descendants("mpd_rig")}


def test_every_module_of_the_rig_is_in_a_layer(graph):
    contract = CONTRACTS["rig-layers"]
    layers = {f"{contract['containers'][0]}.{name.strip()}" for layer in contract["layers"]
              for name in layer.split("|")}
    assert _rig_parts(graph) - layers == set(), "mpd_rig modules outside every layer"
    assert layers - _rig_parts(graph) == set(), "the layers name modules that do not exist"


def test_the_rig_s_offline_side_is_every_part_that_reaches_no_ros(graph):
    pure = {part for part in _rig_parts(graph)
            if not any(_reaches_ros(graph, m) for m in graph.find_descendants(part) | {part})}
    assert pure == set(CONTRACTS["rig-offline"]["source_modules"])
