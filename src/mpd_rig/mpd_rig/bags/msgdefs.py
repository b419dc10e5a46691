"""Full ROS 2 message definitions (``ros2msg``), as rosbag2 stores them in MCAP schemas.

The text of the type's ``.msg`` file, followed by every type it depends on (depth first, each
once), each after a line of 80 ``=`` and ``MSG: pkg/Type``. The ``.msg`` files are found in
the ``share/<pkg>/msg`` folders of the ament prefixes (``AMENT_PREFIX_PATH``).
"""

from __future__ import annotations

import os
import re
import sys
from pathlib import Path

PRIMITIVES = {"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
              "int32", "uint32", "int64", "uint64", "string", "wstring"}
SEPARATOR = "=" * 80
_FIELD = re.compile(r"^\s*([A-Za-z0-9_/]+)(?:\[[^\]]*\])?(?:<=\d+)?\s+[A-Za-z0-9_]+")


def _prefixes() -> list[Path]:
    paths = [Path(p) for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    paths.append(Path(sys.prefix))
    return paths


def msg_file(type_name: str) -> Path:
    """The .msg file of ``pkg/msg/Type`` (or ``pkg/Type``); FileNotFoundError if none."""
    pkg, _, name = type_name.replace("/msg/", "/").partition("/")
    for prefix in _prefixes():
        path = prefix / "share" / pkg / "msg" / f"{name}.msg"
        if path.exists():
            return path
    raise FileNotFoundError(f"no .msg file for {type_name} in the ament prefixes")


def _dependencies(pkg: str, text: str) -> list[str]:
    deps = []
    for line in text.splitlines():
        m = _FIELD.match(line.split("#", 1)[0])
        if not m:
            continue
        ftype = m.group(1)
        if ftype in PRIMITIVES:
            continue
        if "/" not in ftype:
            ftype = f"{pkg}/{ftype}"
        deps.append(ftype.replace("/msg/", "/"))
    return deps


def full_definition(type_name: str) -> str:
    """The concatenated definition of ``pkg/msg/Type`` with its dependencies."""
    root = type_name.replace("/msg/", "/")
    parts: list[str] = []
    seen = {root}

    def visit(name: str, is_root: bool) -> None:
        text = msg_file(name).read_text(encoding="utf-8")
        if not is_root:
            parts.append(f"{SEPARATOR}\nMSG: {name}\n{text}")
        else:
            parts.append(text)
        pkg = name.split("/")[0]
        for dep in _dependencies(pkg, text):
            if dep not in seen:
                seen.add(dep)
                visit(dep, False)

    visit(root, True)
    return "\n".join(p.rstrip("\n") for p in parts) + "\n"


def message_class(type_name: str):
    """The Python class of ``pkg/msg/Type``."""
    import importlib

    pkg, _, name = type_name.replace("/msg/", "/").partition("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)
