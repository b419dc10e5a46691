"""A Monte Carlo study's partial results on disk: its manifest and one file per finished chunk.

Folder layout: ``manifest.json`` (the study's identity, :func:`study_identity`) and
``chunk_<index>.npz`` per finished chunk (its plants and per-run metrics), each written to a
temporary name and renamed, so a killed study leaves only whole files. A study resumes from
the folder only if its identity is the same; every stored chunk is checked against its own
plants, drawn again from its seed.

The code version (:func:`code_version`) is the installed mpd_rig version and a SHA-256 over the
Python sources of the five mpd packages a study runs and the rig's configuration files
(``config/*.yaml``: the well and node parameter files; a scenario's contents are part of the
identity themselves): any change there, an update or an edit, makes a stored study another.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import importlib
import importlib.metadata
import json
import os
import zipfile
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import BinaryIO

import numpy as np
from mpd_common.scenario import Scenario

from ..scenarios import config_dir
from .study import (
    CONTROLLERS,
    DRAWN,
    METRICS,
    RANGES,
    Bounds,
    ChunkResult,
    Settings,
    draw_chunk,
)

FORMAT = 2  #: version of the folder layout and file contents
MANIFEST = "manifest.json"
PACKAGES = ("mpd_common", "mpd_plant_sim", "mpd_estimator", "mpd_l1_controller", "mpd_rig")


class StoreError(Exception):
    """Partial results that cannot be used; the message says which file and why."""


@functools.cache
def code_version() -> str:
    """``mpd_rig <version> sha256:<16 hex>`` of the installed code and configuration files."""
    digest = hashlib.sha256()
    files = []
    for package in PACKAGES:
        root = Path(importlib.import_module(package).__file__).parent
        files += [(f"{package}/{p.relative_to(root).as_posix()}", p)
                  for p in sorted(root.rglob("*.py"))]
    files += [(f"config/{p.name}", p) for p in sorted(config_dir().glob("*.yaml"))]
    for name, path in files:
        digest.update(name.encode() + b"\0" + path.read_bytes() + b"\0")
    return f"mpd_rig {importlib.metadata.version('mpd_rig')} sha256:{digest.hexdigest()[:16]}"


def study_identity(scenario: Scenario, n: int, seed: int, chunk: int, bounds: Bounds,
                   settings: Settings) -> dict:
    """What makes a study the same one: scenario (name and contents), N, seed, chunk size,
    draw ranges, the settings (delay error range, run length, oscillation bound), bounds and
    code version (as JSON reads it back)."""
    contents = {k: v for k, v in dataclasses.asdict(scenario).items() if k != "path"}
    scenario_hash = hashlib.sha256(json.dumps(contents, sort_keys=True, default=repr).encode())
    identity = {"format": FORMAT, "scenario": scenario.name,
                "scenario_sha256": scenario_hash.hexdigest(), "runs": n, "seed": seed,
                "chunk": chunk, "ranges": RANGES, **settings.as_dict(),
                "bounds": dataclasses.asdict(bounds), "code_version": code_version()}
    return json.loads(json.dumps(identity))


def _differences(stored: Mapping, current: Mapping) -> str:
    """The keys whose values differ, with both values."""
    keys = [*current, *(k for k in stored if k not in current)]
    return "; ".join(f"{k}: {stored.get(k)!r} there, {current.get(k)!r} here"
                     for k in keys if stored.get(k) != current.get(k))


class StudyStore:
    """The folder of one study's partial results: created, or checked to be this study's."""

    def __init__(self, folder: Path, identity: Mapping) -> None:
        self.folder = folder
        self.identity = dict(identity)
        manifest = folder / MANIFEST
        if manifest.exists():
            try:
                stored = json.loads(manifest.read_text(encoding="utf-8"))
            except (OSError, UnicodeDecodeError, ValueError) as exc:
                raise StoreError(f"{manifest}: unreadable manifest ({exc}); remove {folder} "
                                 f"to start the study again") from None
            if not isinstance(stored, dict):
                raise StoreError(f"{manifest}: not a study manifest; remove {folder} to start "
                                 f"the study again")
            if stored != self.identity:
                raise StoreError(f"{folder} holds partial results of another study "
                                 f"({_differences(stored, self.identity)}); remove it or "
                                 f"write elsewhere")
        else:
            if any(folder.glob("chunk_*.npz")):
                raise StoreError(f"{folder}: chunk files without {MANIFEST}; remove them to "
                                 f"start the study again")
            folder.mkdir(parents=True, exist_ok=True)
            self._write(manifest, lambda f: f.write(json.dumps(self.identity, indent=1)
                                                    .encode() + b"\n"))

    def path(self, index: int) -> Path:
        """The file of chunk ``index``."""
        return self.folder / f"chunk_{index:06d}.npz"

    def save(self, index: int, result: ChunkResult) -> None:
        """Store a finished chunk (whole or not at all)."""
        arrays = {f"plants.{k}": v for k, v in result.plants.items()}
        arrays |= {f"{c}.{k}": v for c, m in result.runs.items() for k, v in m.items()}
        self._write(self.path(index), lambda f: np.savez(f, **arrays))

    def load(self, index: int, seed: np.random.SeedSequence, size: int, chunk: int,
             tau_0_error: tuple[float, float]) -> ChunkResult | None:
        """Chunk ``index`` if it is stored (None if not), checked to hold its own plants."""
        path = self.path(index)
        if not path.exists():
            return None
        try:
            with np.load(path, allow_pickle=False) as data:
                arrays = {k: data[k] for k in data.files}
        except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
            raise StoreError(f"{path}: unreadable chunk file ({exc}); remove it to run that "
                             f"chunk again") from None
        expected = {f"plants.{k}" for k in DRAWN} | {f"{c}.{k}" for c in CONTROLLERS
                                                      for k in METRICS}
        plants = draw_chunk(seed, size, chunk, tau_0_error)
        if set(arrays) != expected or any(v.shape != (size,) for v in arrays.values()):
            why = "not the arrays of a chunk of this study"
        elif not all(np.array_equal(arrays[f"plants.{k}"], v) for k, v in plants.items()):
            why = "its plants are not those of this study's chunk"
        else:
            return ChunkResult(plants, {c: {k: arrays[f"{c}.{k}"] for k in METRICS}
                                        for c in CONTROLLERS})
        raise StoreError(f"{path}: {why}; remove it to run that chunk again")

    @staticmethod
    def _write(path: Path, write: Callable[[BinaryIO], object]) -> None:
        """Write a file under a temporary name, then rename it into place."""
        tmp = path.with_name(path.name + ".tmp")
        with open(tmp, "wb") as f:
            write(f)
        os.replace(tmp, path)
