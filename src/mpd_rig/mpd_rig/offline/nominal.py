"""The nominal plant, inputs and estimator model of the rig's configuration: the well file and
the node parameter files, as the nodes start with them. Monte Carlo draws its plants around
these, and the design numbers (:mod:`mpd_rig.design.envelope`) are computed for them."""

from __future__ import annotations

from dataclasses import fields

from mpd_estimator.params import EstimatorParams
from mpd_plant_sim.params import Inputs, PlantParams

from ..scenarios import config_parameters


def _build(cls: type, node: str):
    values = config_parameters(node)
    return cls(**{f.name: _typed(f.default, values[f.name]) for f in fields(cls)
                  if f.name in values})


def _typed(default: object, value: object) -> object:
    """A configured value as its field takes it: the plant's model and segments as they
    are, every other as a float."""
    return value if isinstance(default, str | int) else float(value)


def plant_params() -> PlantParams:
    """The configured plant physics (well file, then config/plant.yaml)."""
    return _build(PlantParams, "plant")


def inputs() -> Inputs:
    """The configured flows at the nominal operating point."""
    return _build(Inputs, "plant")


def estimator_params() -> EstimatorParams:
    """The configured estimator model and gains (well file, then config/estimator.yaml)."""
    return _build(EstimatorParams, "estimator")
