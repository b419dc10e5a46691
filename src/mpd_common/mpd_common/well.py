"""The well description (``config/well.yaml``): the one source of the values the nodes share.

The file holds the well and the rig: drill string and annulus, depth, choke and actuator, the
pressure window, the sample time, the nominal operating point and the sensors' envelope. A
node's parameter table names, in its ``WELL`` map, which of its parameters take their default
from which entry (``"beta_d": "drill_string.beta"``). A value given anywhere else (parameter
file, scenario, ``-p``) is an explicit override, and the caller reports it.
"""

from __future__ import annotations

import contextlib
import math
import sys
from collections.abc import Mapping
from pathlib import Path

import yaml
from ament_index_python.packages import get_package_share_directory

from . import yamlio
from .parameters import ParamSpec, Value

#: every entry of a well file, as section.key (or key), with its unit
ENTRIES: dict[str, str] = {
    **{f"{part}.{key}": unit for part in ("drill_string", "annulus")
       for key, unit in (("beta", "bar"), ("volume", "m^3"), ("M", "bar s^2/m^3"),
                         ("F", "bar s^2/m^6"), ("rho", "bar s^2/m^2"))},
    "h_bit": "m", "g": "m/s^2",
    "choke.K_c": "m^3/s/sqrt(bar)", "choke.p_0": "bar", "choke.actuator_wn": "rad/s",
    "choke.actuator_zeta": "",
    "window.p_pore": "bar", "window.p_frac": "bar",
    "sample_time": "s",
    "operating_point.q_pump": "m^3/s", "operating_point.q_back": "m^3/s",
    "operating_point.q_res": "m^3/s", "operating_point.p_bit_0": "bar",
    "operating_point.r": "bar",
    "sensors.p_envelope_min": "bar", "sensors.p_envelope_max": "bar", "sensors.q_max": "m^3/s",
    "sensors.flow_tolerance": "m^3/s", "sensors.future_tolerance": "s",
}

WELL_FILE_SPEC = ParamSpec("well_file", "", "the well description whose values are this node's "
                           "defaults (given none or '': the one installed with mpd_common, "
                           "whose path the parameter then shows)", read_only=True)

Well = dict[str, float]


class WellError(ValueError):
    """A well file that cannot be read or does not describe a well."""


def default_well_file() -> Path:
    """The installed well file, ``share/mpd_common/config/well.yaml`` (ament index, else the
    running environment's prefix)."""
    with contextlib.suppress(LookupError, ValueError):  # PackageNotFoundError: a KeyError
        return Path(get_package_share_directory("mpd_common")) / "config" / "well.yaml"
    return Path(sys.prefix) / "share" / "mpd_common" / "config" / "well.yaml"


def _flatten(data: Mapping, prefix: str = "") -> dict[str, object]:
    out: dict[str, object] = {}
    for key, value in data.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            out.update(_flatten(value, name + "."))
        else:
            out[name] = value
    return out


def load_well(path: str | Path) -> Well:
    """Read and check a well file: every entry of :data:`ENTRIES` once, each a finite number.

    Raises WellError naming the file and every problem found."""
    path = Path(path)
    try:
        data = yamlio.load(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        raise WellError(f"{path}: cannot read the well file: {exc}") from None
    if not isinstance(data, Mapping):
        raise WellError(f"{path}: expected a mapping of well entries, got {type(data).__name__}")
    flat = _flatten(data)
    problems = [f"missing entry {key}" for key in ENTRIES if key not in flat]
    problems += [f"unknown entry {key}" for key in flat if key not in ENTRIES]
    for key, value in flat.items():
        if key in ENTRIES and (isinstance(value, bool) or not isinstance(value, int | float)
                               or not math.isfinite(value)):
            problems.append(f"{key} must be a finite number, got {value!r}")
    if problems:
        raise WellError(f"{path}: " + "; ".join(problems))
    return {key: float(flat[key]) for key in ENTRIES}


def well_defaults(well: Well, mapping: Mapping[str, str], specs: Mapping[str, ParamSpec],
                  source: str | Path = "well file") -> dict[str, Value]:
    """A node's parameter defaults from the well: ``mapping`` is parameter -> entry, each
    value checked against the parameter's spec (WellError names the entry if it fails)."""
    out: dict[str, Value] = {}
    for name, entry in mapping.items():
        try:
            out[name] = specs[name].validate(well[entry])
        except ValueError as exc:
            raise WellError(f"{source}: {entry} (the parameter {name}): {exc}") from None
    return out


def overrides(values: Mapping[str, Value], defaults: Mapping[str, Value]
              ) -> dict[str, tuple[Value, Value]]:
    """The well-owned parameters whose value differs from the well: name -> (value, well's)."""
    return {name: (values[name], well) for name, well in defaults.items()
            if name in values and values[name] != well}
