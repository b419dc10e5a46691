"""YAML as the rig reads it: PyYAML's safe loader with YAML 1.2 floats.

PyYAML implements YAML 1.1, where ``1e9`` or ``2e-5`` (no dot) are strings; YAML 1.2, rcl's
parameter-file parser and every user read them as numbers. One loader for every file, event
value and command-line value keeps them the same number on every path.
"""

from __future__ import annotations

import re

import yaml

_FLOAT_12 = re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?(?:[eE][-+]?[0-9]+)?
    |[-+]?\.[0-9_]+(?:[eE][-+]?[0-9]+)?
    |[-+]?\.(?:inf|Inf|INF)
    |\.(?:nan|NaN|NAN))$""", re.X)


#: libyaml's parser where PyYAML has it (about ten times faster); the resolution below is
#: PyYAML's own Python code on either parser
_SafeLoader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


class Loader(_SafeLoader):
    """Safe loader whose floats follow YAML 1.2 (``1e9`` is 1000000000.0, ``340`` stays int)."""


Loader.yaml_implicit_resolvers = {k: [r for r in v if r[0] != "tag:yaml.org,2002:float"]
                                  for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()}
Loader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_12,
                             list("-+0123456789."))  # appended: the int resolver is tried first


def load(text: str):
    """Parse one YAML document (a file's text or a single value)."""
    return yaml.load(text, Loader=Loader)  # noqa: S506 (a SafeLoader subclass)


def compose(text: str) -> yaml.Node | None:
    """The document's node tree, with the same resolution as :func:`load`."""
    return yaml.compose(text, Loader=Loader)
