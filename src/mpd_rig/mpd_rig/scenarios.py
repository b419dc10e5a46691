"""Finding and loading the shipped scenario files with every node's parameter specs."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import yaml
from mpd_common import yamlio
from mpd_common.scenario import Scenario, ScenarioError, load_scenario
from mpd_estimator.specs import SPECS as ESTIMATOR_SPECS
from mpd_l1_controller.specs import SPECS as CONTROLLER_SPECS
from mpd_plant_sim.specs import SPECS as PLANT_SPECS

NODE_SPECS = {"plant": PLANT_SPECS, "estimator": ESTIMATOR_SPECS,
              "controller": CONTROLLER_SPECS}


def config_dir() -> Path:
    """The rig's config folder: $MPD_CONFIG_DIR, the installed share folder, or the source tree."""
    env = os.environ.get("MPD_CONFIG_DIR")
    candidates = [Path(env)] if env else []
    candidates.append(Path(sys.prefix) / "share" / "mpd_rig" / "config")
    candidates.extend(parent / "config" for parent in Path(__file__).resolve().parents)
    for candidate in candidates:
        if (candidate / "scenarios").is_dir():
            return candidate
    raise FileNotFoundError("cannot find the rig's config folder (set MPD_CONFIG_DIR)")


def scenario_names() -> list[str]:
    """Names of the shipped scenarios."""
    return sorted(p.stem for p in (config_dir() / "scenarios").glob("*.yaml"))


def scenario_path(name_or_path: str) -> Path:
    """Path of a scenario given by name (shipped) or as a path to a YAML file."""
    path = Path(name_or_path)
    if path.suffix in (".yaml", ".yml") or path.exists():
        return path
    path = config_dir() / "scenarios" / f"{name_or_path}.yaml"
    if not path.exists():
        raise ScenarioError(f"unknown scenario {name_or_path!r}; known: "
                            f"{', '.join(scenario_names())}")
    return path


def node_parameters(node: str, path: str | Path | None = None) -> dict[str, object]:
    """A node's parameter file (``config/<node>.yaml``, ROS form), validated against its specs.

    The section is ``/**/<node>`` (any namespace, as the shipped files write it) or ``<node>``.
    """
    path = Path(path) if path else config_dir() / f"{node}.yaml"
    try:
        data = yamlio.load(path.read_text(encoding="utf-8")) or {}
    except (OSError, yaml.YAMLError) as exc:
        raise ScenarioError(f"{path}: cannot read parameter file: {exc}") from None
    try:
        key = next(k for k in (f"/**/{node}", node, f"/{node}") if k in data)
        params = dict(data[key]["ros__parameters"])
    except (StopIteration, KeyError, TypeError):
        raise ScenarioError(f"{path}: expected /**/{node}: ros__parameters: {{...}}") from None
    specs = NODE_SPECS[node]
    out = {}
    for name, value in params.items():
        if name == "use_sim_time":
            continue
        if name not in specs:
            raise ScenarioError(f"{path}: {node}.ros__parameters.{name}: unknown parameter")
        try:
            out[name] = specs[name].validate(value)
        except ValueError as exc:
            raise ScenarioError(f"{path}: {node}.ros__parameters.{name}: {exc}") from None
    return out


def get_scenario(name_or_path: str) -> Scenario:
    """Load and fully validate a scenario (structure and every node's parameter values)."""
    return load_scenario(scenario_path(name_or_path), NODE_SPECS)
